"""The challenge set's picture (phygrasp.evaluation.challenge_figure): which twin pair is drawn
per pattern, and that the grid of twin panels is written."""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from PIL import Image
from test_grasp_figure import pairs, sphere_cloud, trials

from phygrasp.evaluation import challenge_figure, grasp_figure
from phygrasp.materials.challenge import CHALLENGE_BASE, PATTERNS
from phygrasp.schemas import CHALLENGE_TWINS, GRASPS


def twin_rows(object_id: str, category: str, pattern: str, twin: int, kept: bool = True) -> list[dict]:
    """The CHALLENGE_TWINS rows (normal, challenging) of one twin pair."""
    base = CHALLENGE_BASE * (PATTERNS.index(pattern) + 1) + 2 * twin
    return [
        {
            "instance_id": f"{object_id}:{base + c}",
            "object_id": object_id,
            "category": category,
            "pattern": pattern,
            "twin": twin,
            "condition": condition,
            "feasible_rate": 0.4 / (1 + 3 * c),
            "label_reason": None,
            "kept": kept,
            "reason": None if kept else "not_challenging",
        }
        for c, condition in enumerate(("normal", "challenging"))
    ]


def twins_of(*pairs_: list[dict]) -> pa.Table:
    return pa.Table.from_pylist([row for pair in pairs_ for row in pair], schema=CHALLENGE_TWINS)


def test_the_named_example_is_drawn_else_the_first_kept_twin():
    twins = twins_of(
        # fragile body: a mug comes first by id, but the banana is the paper's example; its twin 1
        # is kept, its twin 0 not
        twin_rows("a_mug", "mug", "fragile_body", 0),
        twin_rows("z_banana", "banana", "fragile_body", 0, kept=False),
        twin_rows("z_banana", "banana", "fragile_body", 2),
        twin_rows("z_banana", "banana", "fragile_body", 1),
        # slippery body: no pill bottle, so the first kept pair by (object id, twin); a banana is
        # no example of this pattern
        twin_rows("b_cup", "cup", "slippery_body", 0, kept=False),
        twin_rows("c_box", "box", "slippery_body", 1),
        twin_rows("z_banana", "banana", "slippery_body", 0),
        twin_rows("c_box", "box", "slippery_body", 0),
        # heavy end: the hammer's only twin is not kept, and nothing else is: left out
        twin_rows("h_hammer", "hammer", "heavy_end", 0, kept=False),
    )
    assert challenge_figure.figure_twins(twins) == {
        "fragile_body": ("z_banana:1002", "z_banana:1003"),
        "slippery_body": ("c_box:2000", "c_box:2001"),
    }
    assert challenge_figure.figure_twins(twins.filter(pa.array([False] * twins.num_rows))) == {}


def test_the_ground_truth_maps_are_read_per_instance(tmp_path):
    # a GRASPS file of the two columns read (read_tables checks the schema's name, not its columns)
    maps = pa.array([[0.0, 0.5], [0.25, 1.0]], pa.list_(pa.float32()))
    table = pa.table({"instance_id": ["o0:1000", "o0:1001"], "affordance": maps})
    pq.write_table(table.replace_schema_metadata(GRASPS.metadata), tmp_path / "grasps.parquet")
    got = challenge_figure.read_affordance([tmp_path / "grasps.parquet"], ["o0:1001"])
    assert list(got) == ["o0:1001"] and np.allclose(got["o0:1001"], [0.25, 1.0])
    with pytest.raises(ValueError, match="o0:1002"):
        challenge_figure.read_affordance([tmp_path / "grasps.parquet"], ["o0:1001", "o0:1002"])


def test_each_methods_pairs_are_read_once_for_all_the_drawn_instances(tmp_path, monkeypatch):
    from phygrasp import schemas

    clouds = sphere_cloud()
    xyz = clouds.column("xyz")[0].as_py()
    ids = ["o0:1000", "o0:1001", "o0:1002"]
    rows = [(i, r, xyz[r], xyz[-1 - r], [0, 0, 1], [0, 0, -1]) for i in ids for r in (1, 0)]
    schemas.write_table(pairs(rows), tmp_path / "pairs.parquet", schemas.RANKED_PAIRS)
    read_tables, reads = schemas.read_tables, []

    def counted(paths, *args, **kwargs):
        reads.append(list(paths))
        return read_tables(paths, *args, **kwargs)

    monkeypatch.setattr(schemas, "read_tables", counted)
    owner = dict.fromkeys(ids[:2], "o0")  # o0:1002 is not drawn
    paths = {"analytical": [tmp_path / "pairs.parquet"]}
    got = grasp_figure.read_simulated_pairs(paths, [], list(owner), clouds, owner, {}, None)
    assert len(reads) == 1 and list(got) == ids[:2]
    for i, by_method in got.items():
        mine = by_method["analytical"]
        assert mine.column("instance_id").to_pylist() == [i, i] and mine.column("rank").to_pylist() == [0, 1]
        assert np.allclose(mine.column("p1")[0].as_py(), xyz[0])


def test_the_grid_draws_every_twin_with_its_own_legend(tmp_path):
    clouds = sphere_cloud()
    xyz = clouds.column("xyz")[0].as_py()
    n = len(xyz)
    rows, figure = {}, []
    for pattern in PATTERNS:
        panel = []
        for twin, outcome in zip(twin_rows("o0", "banana", pattern, 0), ("success", "broke")):
            iid = twin["instance_id"]
            mine = pairs([(iid, 0, xyz[0], xyz[-1], [0, 0, 1], [0, 0, -1])])
            # the ablation ranked no pair here: named in the legend, nothing drawn
            method_pairs = {"analytical": mine, "phygrasp_no_language": mine.slice(0, 0)}
            method_trials = {"analytical": trials([(iid, 0, outcome)]), "phygrasp_no_language": trials([])}
            rows[iid] = grasp_figure.top1_grasps(method_pairs, method_trials, iid, {})
            panel.append(challenge_figure.Panel(twin, np.linspace(0, 1, n), rows[iid]))
        figure.append(tuple(panel))
    assert [grasp_figure.grasp_label(t) for t in rows["o0:1001"]] == [
        "Analytical (upper bound): failed, broke",
        "w/o Language: no pair (a failure in the tables)",
    ]
    path = challenge_figure.render_twin_pairs(clouds, figure, tmp_path / "twins.png", "challenge set")
    width, height = Image.open(path).size
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and width > 1000 and height > width  # 3 rows of 2
    # a run that kept no twin pair still gets its figure, a note instead of the grid
    none = challenge_figure.render_twin_pairs(clouds, [], tmp_path / "none.png", "challenge set")
    assert Image.open(none).size[1] < height / 4
