"""The README's picture of one test instance with every method's top-1 grasp
(phygrasp.evaluation.grasp_figure): which instance, which pair is drawn, what the legend says."""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pytest
from PIL import Image

from phygrasp.config import defaults
from phygrasp.evaluation import figures, grasp_figure
from phygrasp.gripper import Gripper
from phygrasp.schemas import CLOUDS, RANKED_PAIRS, SIM_TRIALS, SPLITS


def splits_of(hard: dict[str, bool]) -> pa.Table:
    """Test instances ``hard`` (id -> in the hard set) and one training instance."""
    ids = [*hard, "train:0"]
    return pa.table(
        {
            "instance_id": ids,
            "object_id": [i.split(":")[0] for i in ids],
            "split": ["test"] * len(hard) + ["train"],
            "hard": [*hard.values(), False],
            "judge_answer": [None] * len(ids),
            "judge_backend": [None] * len(ids),
            "judge_score": [None] * len(ids),
            "judge_reply": [None] * len(ids),
        },
        schema=SPLITS,
    )


def trials(rows: list[tuple[str, int, str]], method: str = "m") -> pa.Table:
    """SIM_TRIALS of (instance id, rank, reason) rows."""
    return pa.Table.from_pylist(
        [
            {
                "instance_id": iid,
                "method": method,
                "rank": rank,
                "success": reason == "success",
                "reason": reason,
                "max_force_per_part": [1.0],
                "lift_height": 0.1,
                "grip_force": 20.0,
                "duration_s": 0.01,
            }
            for iid, rank, reason in rows
        ],
        schema=SIM_TRIALS,
    )


def pairs(rows: list[tuple[str, int, list, list, list, list]]) -> pa.Table:
    """RANKED_PAIRS of (instance id, rank, p1, p2, n1, n2) rows."""
    keys = ["instance_id", "rank", "p1", "p2", "n1", "n2"]
    return pa.Table.from_pylist([{**dict(zip(keys, r)), "score": 1.0} for r in rows], schema=RANKED_PAIRS)


HARD = {f"o{k}:0": k % 2 == 0 for k in range(6)}  # o0, o2, o4 hard


def test_the_instance_is_the_first_of_the_comparisons_that_every_method_simulated():
    splits = splits_of(HARD)
    shown = figures.figure_instances(splits, 2, seed=0)
    everything = [(i, 0, "success") for i in HARD]
    # every method ran everywhere: the affordance comparison's first instance
    assert grasp_figure.figure_instance(splits, {"a": trials(everything)}, 2, 0) == shown[0]
    # a method that missed it: the comparison's next instance
    fewer = [row for row in everything if row[0] != shown[0]]
    assert grasp_figure.figure_instance(splits, {"a": trials(everything), "b": trials(fewer)}, 2, 0) == shown[1]
    # none of the comparison's: the first other test instance every method ran, hard ones first
    only = [row for row in everything if row[0] not in shown]
    assert set(shown) < {"o0:0", "o2:0", "o4:0"}  # two of the three hard ones: the third comes next
    expected = next(i for i in ["o0:0", "o2:0", "o4:0"] if i not in shown)
    assert grasp_figure.figure_instance(splits, {"a": trials(everything), "b": trials(only)}, 2, 0) == expected
    # past the hard set: the general test set by id
    general = [row for row in everything if not HARD[row[0]]][1:]
    assert grasp_figure.figure_instance(splits, {"a": trials(everything), "b": trials(general)}, 2, 0) == "o3:0"
    # a rank-1 trial alone is no top-1 trial; nothing every method ran: the comparison's first
    late = [(i, 1, "success") for i in HARD]
    assert grasp_figure.figure_instance(splits, {"a": trials(everything), "b": trials(late)}, 2, 0) == shown[0]


def sphere_cloud(n: int = 400, radius: float = 0.03) -> pa.Table:
    """A Fibonacci sphere: points and outward normals."""
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = np.pi * (1 + 5**0.5) * k
    normals = np.column_stack([np.sqrt(1 - z * z) * np.cos(phi), np.sqrt(1 - z * z) * np.sin(phi), z])
    return pa.table(
        {
            "object_id": ["o0"],
            "xyz": [(radius * normals).astype(np.float32).tolist()],
            "normals": [normals.astype(np.float32).tolist()],
            "part_index": [[0] * n],
        },
        schema=CLOUDS,
    )


def test_the_pair_drawn_is_the_one_simulated_after_the_pair_check():
    clouds = sphere_cloud()
    xyz = np.asarray(clouds.column("xyz")[0].as_py())
    nrm = np.asarray(clouds.column("normals")[0].as_py())
    top, bottom, side = int(np.argmax(xyz[:, 2])), int(np.argmin(xyz[:, 2])), int(np.argmax(xyz[:, 0]))
    table = pairs(
        [
            # ranked first, but not antipodal: its fingers push the same way
            ("o0:0", 0, xyz[top].tolist(), xyz[side].tolist(), nrm[top].tolist(), nrm[side].tolist()),
            ("o0:0", 1, xyz[top].tolist(), xyz[bottom].tolist(), nrm[top].tolist(), nrm[bottom].tolist()),
            ("o1:0", 0, xyz[top].tolist(), xyz[side].tolist(), nrm[top].tolist(), nrm[side].tolist()),
        ]
    )
    gripper, check = Gripper.from_config(defaults("gripper")), defaults("inference", "pair_check")
    owner = {"o0:0": "o0"}
    unchecked = grasp_figure.simulated_pairs(table, "o0:0", clouds, owner, None, gripper)
    assert unchecked.column("rank").to_pylist() == [0, 1]
    checked = grasp_figure.simulated_pairs(table, "o0:0", clouds, owner, check, gripper)
    assert checked.num_rows == 1 and checked.column("rank").to_pylist() == [0]
    assert np.allclose(checked.column("p2")[0].as_py(), xyz[bottom], atol=1e-6)


def test_the_legend_names_every_method_and_its_outcome(tmp_path):
    clouds = sphere_cloud()
    xyz = clouds.column("xyz")[0].as_py()
    n = len(xyz)
    one = pairs([("o0:0", 0, xyz[0], xyz[-1], [0, 0, 1], [0, 0, -1])])
    none = one.slice(0, 0)
    method_pairs = {"analytical": one, "vgn": one, "contact_graspnet": none, "phygrasp": none}
    method_trials = {
        "analytical": trials([("o0:0", 0, "success"), ("o0:0", 1, "broke")]),
        "vgn": trials([("o0:0", 0, "collision_on_approach")]),
        "contact_graspnet": trials([]),
        "phygrasp": trials([("o1:0", 0, "success")]),
    }
    top1 = grasp_figure.top1_grasps(method_pairs, method_trials, "o0:0", {"contact_graspnet": False})
    assert [t.method for t in top1] == list(method_pairs)
    labels = [grasp_figure.grasp_label(t) for t in top1]
    assert labels == [
        "Analytical (upper bound): success",
        "VGN (retrained on our data): failed, collision on approach",
        "Contact-GraspNet (ACRONYM weights): not run on this object (it is evaluated on a subset of the test objects)",
        "PhyGrasp: no pair (a failure in the tables)",
    ]
    assert np.allclose(top1[0].p1, xyz[0]) and top1[2].p1 is None
    with pytest.raises(ValueError, match="no rank-0 pair"):
        grasp_figure.top1_grasps({"vgn": none}, method_trials, "o0:0", {})
    maps = {"Ground truth": np.linspace(0, 1, n), "Predicted": np.full(n, 0.5)}
    path = grasp_figure.render_grasps_on_map(clouds, "o0", maps, top1, "o0:0", tmp_path / "grasps.png")
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and Image.open(path).size[0] > 800
