"""The counterfactual language test: each test instance fed its sibling's text (another instance of
the same object) or the neutral sentence, and the steering table built from the simulated trials,
the predicted maps and the top-1 pairs."""

from __future__ import annotations

import random
from dataclasses import replace

import numpy as np
import pandas as pd
import pyarrow as pa
import pytest

from phygrasp.evaluation.steering import (
    PART_COLUMNS,
    steering_metrics,
    steering_rows,
    write_steering,
)
from phygrasp.evaluation.tables import wilson
from phygrasp.network.counterfactual import (
    UNPAIRED,
    counterfactual_data,
    data_siblings,
    sibling_map,
    with_language,
)
from phygrasp.network.data import BridgeData
from phygrasp.network.synthetic import make_tables
from phygrasp.schemas import INSTANCES, PREDICTED_AFFORDANCE, PREDICTIONS, SIM_TRIALS

# --- sibling_map -----------------------------------------------------------------------------

OBJECTS = {"a": 3, "b": 2, "c": 1, "d": 5}  # object -> instances; c's instance is alone


def _ids(objects=OBJECTS):
    ids = [f"{o}:{k}" for o, n in objects.items() for k in range(n)]
    return ids, [i.split(":")[0] for i in ids]


def test_sibling_map_is_a_derangement_within_each_object_and_leaves_singletons_out():
    ids, objs = _ids()
    for seed in range(20):
        m = sibling_map(ids, objs, seed)
        assert set(m) == set(ids) - {"c:0"}
        for o, n in OBJECTS.items():
            if n < 2:
                continue
            mine = sorted(i for i in m if i.startswith(f"{o}:"))
            assert all(m[i] != i for i in mine)  # no instance is its own sibling
            assert all(m[i].split(":")[0] == o for i in mine)  # a sibling of the same object
            assert sorted(m[i] for i in mine) == mine  # a permutation of the object's instances
    assert sibling_map(ids, objs, 0)["b:0"] == "b:1" and sibling_map(ids, objs, 0)["b:1"] == "b:0"


def test_sibling_map_is_order_independent_and_per_object():
    ids, objs = _ids()
    pairs = list(zip(ids, objs))
    random.Random(1).shuffle(pairs)
    shuffled = sibling_map([p[0] for p in pairs], [p[1] for p in pairs], 7)
    assert shuffled == sibling_map(ids, objs, 7)
    # an object's draw is its own: leaving another object out changes none of its siblings
    alone_ids, alone_objs = _ids({"d": 5})
    assert sibling_map(alone_ids, alone_objs, 7) == {k: v for k, v in shuffled.items() if k.startswith("d:")}


def test_sibling_map_depends_on_the_seed():
    ids, objs = _ids()
    maps = {tuple(sibling_map(ids, objs, seed).items()) for seed in range(10)}
    assert len(maps) > 1
    assert sibling_map(ids, objs, 3) == sibling_map(ids, objs, 3)


def test_sibling_map_refuses_misaligned_or_duplicate_ids():
    with pytest.raises(ValueError, match="object ids"):
        sibling_map(["a:0", "a:1"], ["a"], 0)
    with pytest.raises(ValueError, match="duplicate"):
        sibling_map(["a:0", "a:0"], ["a", "a"], 0)


# --- with_language / counterfactual_data ------------------------------------------------------


@pytest.fixture(scope="module")
def data() -> BridgeData:
    """Two test objects of three instances each; obj0009's first two moved to val, so its third
    is alone in the test set."""
    t = make_tables(n_objects=10, configs=3, n_points=64, d_global=8, d_language=12, max_pairs=6, seed=5)
    d = BridgeData.from_tables(t["vision"], t["language"], t["grasps"], t["splits"], t["clouds"], t["neutral"])
    split = d.split.copy()
    split[[d.instance_ids.index("obj0009:0"), d.instance_ids.index("obj0009:1")]] = "val"
    return replace(d, split=split)


def _untouched(a: BridgeData, b: BridgeData):
    for name in ("global_feat", "local_feat", "xyz", "normals", "affordance", "instance_object", "hard"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.instance_ids == b.instance_ids and a.object_ids == b.object_ids


def test_data_siblings_pairs_the_test_instances_of_one_object(data):
    siblings = data_siblings(data, 0)
    assert set(siblings) == {"obj0008:0", "obj0008:1", "obj0008:2"}  # obj0009:2 is alone


def test_with_language_sibling_replaces_exactly_the_mapped_rows(data):
    before = data.language.copy()
    siblings = {"obj0008:0": "obj0008:2", "obj0008:2": "obj0008:0"}  # obj0008:1 left as it is
    out = with_language(data, "sibling", siblings)
    index = {i: k for k, i in enumerate(data.instance_ids)}
    for iid, k in index.items():
        expected = before[index[siblings[iid]]] if iid in siblings else before[k]
        np.testing.assert_array_equal(out.language[k], expected)
    assert not np.array_equal(before[index["obj0008:0"]], before[index["obj0008:2"]])  # a real change
    np.testing.assert_array_equal(data.language, before)  # the input is not modified
    assert np.array_equal(out.split, data.split)
    _untouched(out, data)


def test_with_language_neutral_broadcasts_the_neutral_feature_on_the_mapped_rows(data):
    siblings = data_siblings(data, 0)
    out = with_language(data, "neutral", siblings)
    mapped = np.isin(data.instance_ids, list(siblings))
    assert np.all(out.language[mapped] == data.neutral[None, :])
    np.testing.assert_array_equal(out.language[~mapped], data.language[~mapped])
    _untouched(out, data)
    with pytest.raises(ValueError, match="neutral"):
        with_language(replace(data, neutral=None), "neutral", siblings)


def test_with_language_own_is_the_data_and_bad_inputs_are_refused(data):
    assert with_language(data, "own", data_siblings(data, 0)) is data
    with pytest.raises(ValueError, match="unknown text"):
        with_language(data, "other", {})
    with pytest.raises(ValueError, match="not in the data"):
        with_language(data, "sibling", {"obj0008:0": "obj9999:0"})
    with pytest.raises(ValueError, match="another object"):
        with_language(data, "sibling", {"obj0008:0": "obj0009:2"})


def test_counterfactual_data_predicts_the_instances_with_a_sibling_only(data):
    out = counterfactual_data(data, "sibling", 0)
    siblings = data_siblings(data, 0)
    assert [data.instance_ids[k] for k in out.indices("test")] == sorted(siblings)
    assert out.split[data.instance_ids.index("obj0009:2")] == UNPAIRED
    keep = data.split != "test"
    assert np.array_equal(out.split[keep], data.split[keep])  # train / val untouched
    index = {i: k for k, i in enumerate(data.instance_ids)}
    for iid, sib in siblings.items():
        np.testing.assert_array_equal(out.language[index[iid]], data.language[index[sib]])
    assert counterfactual_data(data, "own", 0) is data


# --- steering_rows ----------------------------------------------------------------------------

GENERAL = ["o1:0", "o1:1", "o2:0", "o2:1"]  # the test instances with a sibling; o3:0 is alone
SPLITS = pd.DataFrame(
    {
        "instance_id": [*GENERAL, "o3:0", "o4:0", "o4:1"],
        "object_id": ["o1", "o1", "o2", "o2", "o3", "o4", "o4"],
        "split": ["test"] * 5 + ["train"] * 2,
        "hard": [False, True, False, False, True, False, False],  # hard with a sibling: o1:1 only
    }
)
PART_INDEX = {"o1": [0, 0, 1, 1], "o2": [0, 1, 2, 2], "o3": [0, 0, 0, 0]}
INSTANCE_ROWS = [  # fragility and preference per part
    ("o1:0", [1, 3], True, [0.2, 0.8]),  # most fragile 0, preferred 1
    ("o1:1", [3, 1], False, [0.1, 0.9]),  # most fragile 1, no preference (part_preference is ignored)
    ("o2:0", [2, 2, 4], True, [0.1, 0.1, 0.8]),  # fragility tied: left out; preferred 2
    ("o2:1", [4, 1, 4], True, [0.5, 0.3, 0.2]),  # most fragile 1, preferred 0
    ("o3:0", [1, 2, 3], True, [1.0, 0.0, 0.0]),
]


def _trials(outcomes: dict[str, list[int]]) -> pa.Table:
    """instance -> the ranks that succeeded (every rank 0..4 gets a trial)."""
    return pa.Table.from_pylist(
        [
            {
                "instance_id": i,
                "method": "m",
                "rank": r,
                "success": r in wins,
                "reason": "success" if r in wins else "slipped",
                "max_force_per_part": [1.0],
                "lift_height": 0.1,
                "grip_force": 20.0,
                "duration_s": 0.01,
            }
            for i, wins in outcomes.items()
            for r in range(5)
        ],
        schema=SIM_TRIALS,
    )


def _pairs(top: dict[str, list[tuple[int, int]]]) -> pa.Table:
    """instance -> (i, j) per rank."""
    rows = [
        {
            "instance_id": iid,
            "rank": rank,
            "i": i,
            "j": j,
            "p1": [0.0, 0.0, 0.0],
            "p2": [0.01, 0.0, 0.0],
            "n1": [-1.0, 0.0, 0.0],
            "n2": [1.0, 0.0, 0.0],
            "width": 0.01,
            "affordance_i": 0.5,
            "affordance_j": 0.5,
            "match_prob": 0.5,
            "score": 0.25,
        }
        for iid, ranked in top.items()
        for rank, (i, j) in enumerate(ranked)
    ]
    return pa.Table.from_pylist(rows, schema=PREDICTIONS)


def _maps(per_instance: dict[str, list[float]]) -> pa.Table:
    return pa.Table.from_pylist(
        [{"instance_id": i, "affordance": m} for i, m in per_instance.items()], schema=PREDICTED_AFFORDANCE
    )


OWN_MAPS = {"o1:0": [1, 0, 0, 0], "o1:1": [1, 1, 0, 0], "o2:0": [0, 0, 1, 1], "o2:1": [0, 0, 1, 1], "o3:0": [1] * 4}
OWN_MAPS |= {"o4:0": [1] * 4, "o4:1": [1] * 4}  # training instances: never paired
SIBLING_MAPS = {"o1:0": [0, 1, 0, 0], "o1:1": [1, 1, 0, 0], "o2:0": [0, 0, 0, 1], "o2:1": [0, 0, 1, 1]}
TRUTH = {"o1:0": [1, 0, 0, 0], "o1:1": [0, 0, 0, 1], "o2:0": [1, 1, 1, 1], "o2:1": [1, 1, 0, 0], "o3:0": [1] * 4}


def _inputs(sibling_maps=SIBLING_MAPS, instance_rows=INSTANCE_ROWS):
    trials = {
        "matched": _trials({"o1:0": [0], "o1:1": [3], "o2:0": [0], "o2:1": [], "o3:0": [0]}),
        "sibling": _trials({"o2:1": [0]}),
        "neutral": _trials({}),
        "no_language": _trials({i: [0] for i in GENERAL}),
    }
    pairs = {
        # o1:0's rank 1 would touch part 1: only rank 0 counts
        "matched": _pairs({"o1:0": [(0, 1), (2, 3)], "o1:1": [(2, 3)], "o2:0": [(0, 3)], "o2:1": [(1, 2)]}),
        "sibling": _pairs({"o1:0": [(2, 3)], "o1:1": [(0, 1)], "o2:1": [(0, 3)]}),  # o2:0: no pair
        "neutral": _pairs({}),
        "no_language": _pairs({"o1:0": [(0, 2)]}),
    }
    maps = {"matched": _maps(OWN_MAPS), "sibling": _maps(sibling_maps), "neutral": _maps({i: [1] * 4 for i in GENERAL})}
    truth = pa.table({"instance_id": list(TRUTH), "affordance": pa.array(list(TRUTH.values()), pa.list_(pa.float32()))})
    instances = pa.Table.from_pylist(
        [dict(zip(PART_COLUMNS, r)) for r in instance_rows],
        schema=pa.schema([INSTANCES.field(c) for c in PART_COLUMNS]),
    )
    clouds = pa.table(
        {"object_id": list(PART_INDEX), "part_index": pa.array(list(PART_INDEX.values()), pa.list_(pa.int16()))}
    )
    return trials, pairs, maps, truth, SPLITS, instances, clouds


@pytest.fixture(scope="module")
def rows() -> pd.DataFrame:
    return steering_rows(*_inputs(), seed=0, top_k=5)


def _get(rows, section, key, subset, measure):
    got = rows[(rows.section == section) & (rows.key == key) & (rows.set == subset) & (rows.measure == measure)]
    assert len(got) == 1, (section, key, subset, measure)
    return got.iloc[0]


@pytest.mark.parametrize(
    "key, subset, measure, k, n",
    [
        ("matched", "general", "top1", 2, 4),  # o3:0's success is not counted: it has no sibling
        ("matched", "general", "top5", 3, 4),
        ("matched", "hard", "top1", 0, 1),
        ("matched", "hard", "top5", 1, 1),
        ("sibling", "general", "top1", 1, 4),
        ("neutral", "general", "top5", 0, 4),
        ("no_language", "general", "top1", 4, 4),
        ("no_language", "hard", "top5", 1, 1),
    ],
)
def test_success_rates_over_the_instances_with_a_sibling(rows, key, subset, measure, k, n):
    r = _get(rows, "success", key, subset, measure)
    lo, hi = wilson(k, n)
    assert (r.k, r.n) == (k, n)
    assert r.value == pytest.approx(100.0 * k / n)
    assert (r.lo, r.hi) == (pytest.approx(100 * float(lo)), pytest.approx(100 * float(hi)))


@pytest.mark.parametrize(
    "key, subset, value",
    [
        ("own_vs_sibling", "general", (0 + 1 + 0.5 + 1) / 4),
        ("own_vs_sibling", "hard", 1.0),
        ("own_vs_neutral", "general", (0.25 + 0.5 + 0.5 + 0.5) / 4),
        ("truth_vs_sibling", "general", (0 + 0 + 0.5 + 0.5) / 4),
        ("truth_vs_sibling", "hard", 0.0),
    ],
)
def test_map_shift_is_the_mean_sim_between_the_two_maps(rows, key, subset, value):
    r = _get(rows, "map_shift", key, subset, "mean_sim")
    assert r.value == pytest.approx(value)
    assert r.n == (4 if subset == "general" else 1)


@pytest.mark.parametrize(
    "key, measure, k, n",
    [
        # own most fragile: o1:0 -> 0, o1:1 -> 1, o2:1 -> 1; o2:0's tie is left out
        ("matched", "own_fragile", 3, 3),
        ("matched", "own_preferred", 1, 3),  # o1:0 -> 1, o2:0 -> 2, o2:1 -> 0; o1:1 has none
        ("matched", "sibling_fragile", 0, 3),  # o1:0 -> 1, o1:1 -> 0, o2:0 -> 1 (own tied); o2:1's sibling tied
        ("matched", "sibling_preferred", 3, 3),  # o1:1 -> 1, o2:0 -> 0, o2:1 -> 2
        ("sibling", "own_fragile", 0, 3),
        ("sibling", "own_preferred", 2, 3),
        ("sibling", "sibling_fragile", 2, 3),  # o2:0 has no pair: it touches nothing
        ("sibling", "sibling_preferred", 1, 3),
        ("neutral", "own_fragile", 0, 3),
        ("no_language", "own_fragile", 1, 3),
        ("no_language", "own_preferred", 1, 3),
        ("no_language", "sibling_fragile", 1, 3),
        ("no_language", "sibling_preferred", 0, 3),
    ],
)
def test_part_shares_of_the_top1_pair(rows, key, measure, k, n):
    r = _get(rows, "parts", key, "general", measure)
    assert (r.k, r.n) == (k, n)
    assert r.value == pytest.approx(100.0 * k / n)


def test_part_shares_on_the_hard_set(rows):
    assert (_get(rows, "parts", "matched", "hard", "own_fragile")[["k", "n"]] == [1, 1]).all()
    assert _get(rows, "parts", "matched", "hard", "own_preferred").n == 0  # o1:1 has no preference
    assert np.isnan(_get(rows, "parts", "matched", "hard", "own_preferred").value)
    assert (_get(rows, "parts", "matched", "hard", "sibling_preferred")[["k", "n"]] == [1, 1]).all()


def test_the_siblings_part_counts_only_where_it_is_not_the_instances_own():
    same = {  # o2:0 now as fragile as o2:1 (part 1), o1:1 preferring part 1 as o1:0 does
        "o2:0": ("o2:0", [4, 1, 4], True, [0.1, 0.1, 0.8]),
        "o1:1": ("o1:1", [3, 1], True, [0.2, 0.8]),
    }
    rows = steering_rows(*_inputs(instance_rows=[same.get(r[0], r) for r in INSTANCE_ROWS]), seed=0, top_k=5)
    # sibling's most fragile: o1:0 -> 1, o1:1 -> 0 (o2:0 and o2:1 share part 1); preferred: o2:0 -> 0, o2:1 -> 2
    assert (_get(rows, "parts", "matched", "general", "sibling_fragile")[["k", "n"]] == [0, 2]).all()
    assert (_get(rows, "parts", "matched", "general", "sibling_preferred")[["k", "n"]] == [2, 2]).all()
    assert _get(rows, "parts", "matched", "general", "own_fragile").n == 4  # no tie left


def test_sibling_maps_of_other_instances_are_refused():
    with pytest.raises(ValueError, match="another seed"):
        steering_rows(*_inputs({**SIBLING_MAPS, "o3:0": [1] * 4}), seed=0, top_k=5)
    with pytest.raises(ValueError, match="another seed"):
        steering_rows(*_inputs({k: v for k, v in SIBLING_MAPS.items() if k != "o2:1"}), seed=0, top_k=5)


def test_write_steering_writes_every_row_and_a_captioned_section_each(rows, tmp_path):
    csv, md = write_steering(rows, tmp_path / "tables" / "steering")
    assert csv.name == "steering.csv" and md.name == "steering.md"
    back = pd.read_csv(csv)
    assert len(back) == len(rows) and set(back.section) == {"success", "map_shift", "parts"}
    text = md.read_text()
    assert text.count("## ") == 3
    for heading in text.split("## ")[1:]:
        caption = heading.split("\n\n")[1]
        assert caption and not caption.startswith("|")  # a one-line caption above each table
    assert "either contact" in text
    assert "50.0 [" in text and "(2/4)" in text  # matched text, general top-1
    assert "0.625 (4)" in text  # own vs sibling's text, general mean SIM


def test_steering_metrics_name_every_finite_value(rows):
    metrics = steering_metrics(rows)
    assert metrics["steering.success.matched.general.top1"] == pytest.approx(50.0)
    assert metrics["steering.map_shift.own_vs_sibling.general.mean_sim"] == pytest.approx(0.625)
    assert "steering.parts.matched.hard.own_preferred" not in metrics  # NaN: no instance


def test_the_sibling_text_map_is_the_siblings_own_map(tmp_path):
    """The same object and model, fed the sibling's feature: the sibling's own prediction, row for
    row, under the instance's id; with the neutral sentence, one map per object."""
    from phygrasp.network import predict_pairs, train_bridge

    t = make_tables(
        n_objects=6, configs=2, n_points=128, d_global=8, d_language=12, max_pairs=12, seed=4, test_fraction=0.5
    )
    d = BridgeData.from_tables(t["vision"], t["language"], t["grasps"], t["splits"], t["clouds"], t["neutral"])
    small = {"epochs": 1, "batch_size": 4, "points_per_instance": 16, "pairs_per_instance": 4, "hidden": 32}
    small |= {"code": 16, "fused": 8, "local_width": 8, "embedding": 8}
    train_bridge("full", d, small, seed=0, out_dir=tmp_path, device="cpu")
    cfg = {"top_k": 3, "n_anchors": 8}
    own = _predicted(predict_pairs(tmp_path, d, "test", cfg, device="cpu"))
    siblings = data_siblings(d, 0)
    assert len(siblings) == 6
    sib = _predicted(predict_pairs(tmp_path, counterfactual_data(d, "sibling", 0), "test", cfg, device="cpu"))
    assert sorted(sib) == sorted(siblings)
    for iid, other in siblings.items():
        np.testing.assert_allclose(sib[iid], own[other], rtol=1e-5, atol=1e-6)
    neutral = _predicted(predict_pairs(tmp_path, counterfactual_data(d, "neutral", 0), "test", cfg, device="cpu"))
    for iid, other in siblings.items():
        np.testing.assert_allclose(neutral[iid], neutral[other], rtol=1e-5, atol=1e-6)
    assert not all(np.allclose(own[i], own[s]) for i, s in siblings.items())  # the texts do differ


def _predicted(result) -> dict[str, np.ndarray]:
    maps = result[1]
    return dict(zip(maps.column("instance_id").to_pylist(), map(np.asarray, maps.column("affordance").to_pylist())))
