"""The challenge set's twins (phygrasp.materials.challenge): what each pattern changes and keeps,
the paper's named examples, determinism, and which twin pairs are scored."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pyarrow as pa
import pytest

from phygrasp.materials import challenge as ch
from phygrasp.materials import load_materials
from phygrasp.objects.catalog import build_objects
from phygrasp.objects.generator import generate_object, write_object
from phygrasp.schemas import INSTANCES, REJECTS, SPLITS

GRIP = 20.0


@pytest.fixture(scope="module")
def objects(tmp_path_factory):
    root = tmp_path_factory.mktemp("challenge")
    ids = [
        write_object(generate_object(c, 7, 0), root / "raw").name for c in ("banana", "hammer", "pill_bottle", "mug")
    ]
    table, _ = build_objects(root / "raw", ids, root / "objects", "meshes", {}, 0.2, "synthetic")
    return table


@pytest.fixture(scope="module")
def instances(objects):
    return ch.challenge_instances(objects, load_materials(), 3, GRIP, seed=0)


def _pairs(instances: pa.Table):
    """(object row id, pattern, twin) -> {condition: instance row}."""
    out = {}
    for row in instances.to_pylist():
        pattern, twin, condition = ch.decode(row["config_index"])
        out.setdefault((row["object_id"], pattern, twin), {})[condition] = row
    return out


def test_every_object_gets_every_pattern_as_whole_twin_pairs(objects, instances):
    assert instances.schema.equals(INSTANCES, check_metadata=True)
    pairs = _pairs(instances)
    assert len(pairs) == objects.num_rows * len(ch.PATTERNS) * 3
    assert all(set(p) == set(ch.CONDITIONS) for p in pairs.values())
    assert instances.column("instance_id").to_pylist() == sorted(instances.column("instance_id").to_pylist())
    # far from a dataset's config indices 0..configs_per_object-1
    assert min(instances.column("config_index").to_pylist()) >= ch.CHALLENGE_BASE


def test_twins_differ_only_in_the_patterns_part(objects, instances):
    table = load_materials()
    for (oid, pattern, _), twin in _pairs(instances).items():
        normal, hard = twin["normal"], twin["challenging"]
        obj = next(o for o in objects.to_pylist() if o["object_id"] == oid)
        part = ch.pattern_part(obj, pattern)
        changed = [k for k, (a, b) in enumerate(zip(normal["part_material"], hard["part_material"])) if a != b]
        assert changed == [part], (oid, pattern)
        max_force = 10.0 ** np.asarray(hard["part_fragility"], float)
        if pattern == "fragile_body":
            assert max_force[part] < GRIP and np.delete(max_force, part).min() >= 2 * GRIP
            assert 10.0 ** normal["part_fragility"][part] >= 2 * GRIP
        elif pattern == "slippery_body":
            # just outside the table's friction range: an oiled copy of one of its materials
            assert hard["part_friction"][part] == ch.OILY_FRICTION < table.friction.min()
            assert hard["part_material"][part].removeprefix(f"{ch.OILY} ") in table.index
            assert normal["part_friction"][part] >= ch.ORDINARY_MIN
            assert max(np.delete(hard["part_friction"], part)) >= table.friction.max() - ch.GRIPPY_SPAN
        else:
            assert hard["part_density"][part] >= ch.DENSE_MIN
            assert set(np.delete(hard["part_density"], part)) == set(normal["part_density"])
            assert max(normal["part_density"]) <= ch.LIGHT_MAX
            # the heavy end pulls the centre of mass towards itself
            end = np.asarray(obj["part_centroid"], float).reshape(-1, 3)[part]
            assert np.linalg.norm(np.subtract(hard["com"], end)) < np.linalg.norm(np.subtract(normal["com"], end))
        for row in (normal, hard):  # the physics follows the materials
            assert row["mass"] == pytest.approx(sum(row["part_mass"]))
            assert not row["has_preference"]


def test_the_papers_objects_are_named_examples(objects):
    rows = {o["category"]: o for o in objects.to_pylist()}
    assert rows["banana"]["part_names"][ch.pattern_part(rows["banana"], "fragile_body")] == "body"
    assert rows["pill_bottle"]["part_names"][ch.pattern_part(rows["pill_bottle"], "slippery_body")] == "body"
    assert rows["hammer"]["part_names"][ch.pattern_part(rows["hammer"], "heavy_end")] == "head"
    # elsewhere the heavy end is never the body the shape-only grasps take
    mug = rows["mug"]
    assert ch.pattern_part(mug, "heavy_end") != int(np.argmax(mug["part_area"]))


def test_draws_are_seeded(objects, instances):
    again = ch.challenge_instances(objects, load_materials(), 3, GRIP, seed=0)
    assert again.equals(instances)
    other = ch.challenge_instances(objects, load_materials(), 3, GRIP, seed=1)
    assert other.column("part_material").to_pylist() != instances.column("part_material").to_pylist()


def test_a_table_without_a_role_is_refused():
    robust_only = load_materials().query("fragility >= 2")
    with pytest.raises(ValueError, match="no fragile material"):
        ch.material_pools(robust_only, GRIP, 10.0)


def test_decode_refuses_a_dataset_instance():
    assert ch.decode(3 * ch.CHALLENGE_BASE + 7) == ("heavy_end", 3, "challenging")
    with pytest.raises(ValueError):
        ch.decode(47)


def _twin_tables(rates: dict[tuple[int, str], float | None]):
    """Instances, grasps and rejects of one object's fragile-body twins with feasible ``rates``
    ((twin, condition) -> share of 1,000 candidates, None = rejected)."""
    rows, grasps, rejects = [], [], []
    for (twin, condition), r in rates.items():
        index = ch.CHALLENGE_BASE + 2 * twin + ch.CONDITIONS.index(condition)
        iid = f"o:{index}"
        rows.append({"instance_id": iid, "object_id": "o", "category": "mug", "config_index": index})
        if r is None:
            rejects.append({"id": iid, "stage": "grasps", "reason": "too_few_positives", "detail": None})
        else:
            grasps.append({"instance_id": iid, "n_positive": int(1000 * r), "n_candidates": 1000})
    return pa.Table.from_pylist(rows), pa.Table.from_pylist(grasps), pa.Table.from_pylist(rejects, schema=REJECTS)


def test_only_twins_whose_challenge_is_real_are_scored():
    rates = {
        (0, "normal"): 0.4,
        (0, "challenging"): 0.1,  # cut by 75 %: kept
        (1, "normal"): 0.4,
        (1, "challenging"): 0.3,  # cut by 25 %: not challenging
        (2, "normal"): 0.4,
        (2, "challenging"): None,  # nothing holds: not a benchmark case
        (3, "normal"): None,
        (3, "challenging"): 0.1,
        (4, "normal"): 0.4,
        (4, "challenging"): 0.2,  # exactly the cut: kept
    }
    twins = ch.select_twins(*_twin_tables(rates), min_cut=0.5).to_pandas().set_index(["twin", "condition"])
    assert twins.loc[(0, "challenging"), "kept"] and twins.loc[(4, "normal"), "kept"]
    assert twins.loc[(1, "normal"), "reason"] == "not_challenging"
    assert twins.loc[(2, "normal"), "reason"] == "challenging_unlabelled"
    assert twins.loc[(3, "challenging"), "reason"] == "normal_unlabelled"
    assert twins.loc[(3, "normal"), "label_reason"] == "too_few_positives"
    splits = ch.challenge_splits(ch.select_twins(*_twin_tables(rates), min_cut=0.5))
    assert splits.schema.equals(SPLITS, check_metadata=True)
    df = splits.to_pandas()
    assert sorted(df.instance_id) == ["o:1000", "o:1001", "o:1008", "o:1009"]
    assert (df.split == "test").all() and not df.hard.any()
    assert pd.isna(df.judge_answer).all()


def test_a_challenge_set_that_keeps_no_twin_reads_as_empty(tmp_path):
    # every method's rule reads its shard's instances with the kept ids: none must mean no rows, not a crash
    from phygrasp.schemas import read_tables, write_table

    rows = ch.select_twins(*_twin_tables({(0, "normal"): 0.4, (0, "challenging"): 0.4}), min_cut=0.5)
    kept = ch.challenge_splits(rows)
    assert kept.num_rows == 0
    path = tmp_path / "splits.parquet"
    write_table(
        ch.challenge_splits(ch.select_twins(*_twin_tables({(0, "normal"): 0.4, (0, "challenging"): 0.1}), 0.5)),
        path,
        SPLITS,
    )
    assert read_tables([path], SPLITS, keep_ids=kept.column("instance_id").to_pylist()).num_rows == 0
    assert read_tables([path], SPLITS, keep_ids=["o:1001"]).num_rows == 1
