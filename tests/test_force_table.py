"""Table V (phygrasp.evaluation.force_table): its test set, its methods' forces, its rows, and the
heavy box that only a chosen force lifts in the simulator."""

import numpy as np
import pandas as pd
import pyarrow as pa
import pytest
from test_grasps_force_aware import PARAMS, boxes  # noqa: F401 (a fixture)

from phygrasp.evaluation import methods
from phygrasp.evaluation.force_table import FORCE_METHODS, force_methods, force_table, force_test_set
from phygrasp.grasps import label_instances_force_aware
from phygrasp.gripper import Gripper
from phygrasp.schemas import FORCE_INTERVALS, FORCE_TEST, SIM_TRIALS

CFG = {"oracle_factor": 1.2, "heuristic_safety": 2.0}


def test_the_test_set_is_the_test_objects_force_labelled_instances_capped_per_object():
    force = pa.table(
        {
            "instance_id": [f"{o}:{k}" for o in ("a", "b", "c") for k in range(5)],
            "object_id": [o for o in ("a", "b", "c") for _ in range(5)],
            "n_at_grip": [0, 3, 20, 20, 20] * 3,
            "n_crushed_at_grip": [0, 2, 0, 1, 0] * 3,
        }
    )
    splits = pa.table({"object_id": ["a", "b", "c"], "split": ["test", "train", "test_spare"]})
    test = force_test_set(force, splits, 3, seed=0)
    assert test.schema.equals(FORCE_TEST) and test.num_rows == 6  # a and c, 3 of 5 each; b is a training object
    assert set(test.column("object_id").to_pylist()) == {"a", "c"}
    assert force_test_set(force, splits, 3, seed=0).equals(test) and not force_test_set(force, splits, 3, 1).equals(
        test
    )
    rows = {r["instance_id"]: r for r in test.to_pylist()}
    for iid, r in rows.items():
        k = int(iid.split(":")[1])
        assert r["heavy"] == (k == 0) and r["fragile"] == (k in (1, 3))
    assert force_test_set(force, splits, 10, seed=0).num_rows == 10
    # evaluation.force.max_objects: every kept instance of a seeded subset of the test objects
    one = force_test_set(force, splits, 3, seed=0, max_objects=1)
    assert len(set(one.column("object_id").to_pylist())) == 1 and one.num_rows == 3
    assert set(one.column("instance_id").to_pylist()) < set(test.column("instance_id").to_pylist())
    assert force_test_set(force, splits, 3, seed=0, max_objects=2).equals(test)


@pytest.fixture(scope="module")
def labelled(boxes):  # noqa: F811
    _, _, force, _ = label_instances_force_aware(*boxes, Gripper(), PARAMS, seed=3)
    return force


def test_every_method_grasps_the_same_pair_with_its_own_force(labelled, boxes):  # noqa: F811
    chosen, intervals = force_methods(labelled, boxes[0], ["box:0", "box:1", "box:2"], Gripper(), CFG, 9.81, seed=0)
    assert intervals.schema.equals(FORCE_INTERVALS) and sorted(chosen) == sorted(FORCE_METHODS)
    oracle, fixed, heuristic = (chosen[m].to_pandas().set_index("instance_id") for m in FORCE_METHODS)
    for m in FORCE_METHODS:
        np.testing.assert_array_equal(np.stack(chosen[m].column("p1").to_pylist()), np.stack(oracle.p1.tolist()))
    span = intervals.to_pandas().set_index("instance_id")
    assert np.all(fixed.grip_force == 20.0)
    assert np.all((oracle.grip_force >= span.s_min) & (oracle.grip_force <= span.end))
    np.testing.assert_allclose(oracle.grip_force, np.minimum(1.2 * span.s_min, span.end))
    inst = boxes[0].to_pandas().set_index("instance_id")
    want = np.minimum(2.0 * inst.mass * 9.81 / (2 * inst.part_friction.map(min)), 70.0)
    np.testing.assert_allclose(heuristic.grip_force, want.loc[heuristic.index])
    assert span.loc["box:1", "s_min"] > 20.0 and span.loc["box:2", "end"] < 20.0  # heavy and fragile
    assert force_methods(labelled, boxes[0], ["box:1"], Gripper(), CFG, 9.81, 0)[1].column(
        "instance_id"
    ).to_pylist() == ["box:1"]


def test_only_a_chosen_force_lifts_the_heavy_box_and_spares_the_fragile_one(labelled, boxes, tmp_path):  # noqa: F811
    """The heavy box needs more than 20 N, the fragile one breaks at 20 N: the oracle's force,
    inside each pair's interval, holds both; the fixed 20 N drops one and crushes the other."""
    table, objects, root, _ = boxes
    chosen, _ = force_methods(labelled, table, ["box:1", "box:2"], Gripper(), CFG, 9.81, seed=0)
    args = (table, objects, root, Gripper(), {}, tmp_path, 1)
    oracle = methods.evaluate(chosen["force_oracle"], "force_oracle", *args, stop_after_success=True)
    fixed = methods.evaluate(chosen["force_fixed"], "force_fixed", *args, stop_after_success=True)
    assert oracle.column("reason").to_pylist() == ["success", "success"]
    assert fixed.column("reason").to_pylist() == ["slipped", "broke"]


def test_the_rows_count_outcomes_and_forces_per_subset():
    test = pa.table(
        {"instance_id": ["a", "b", "c", "d"], "object_id": ["o"] * 4, "heavy": [True, True, False, False]}
        | {"fragile": [False, False, True, False]},
        schema=FORCE_TEST,
    )
    intervals = pa.table(
        {"instance_id": ["a", "b", "c", "d"], "s_min": [30.0, 25.0, 2.0, 5.0], "end": [70.0] * 2 + [8.0, 60.0]}
    )
    trials = pd.DataFrame(
        {
            "instance_id": ["a", "b", "c", "d"],
            "method": "m",
            "rank": 0,
            "success": [False, True, False, True],
            "reason": ["slipped", "success", "broke", "success"],
            "max_force_per_part": [[1.0]] * 4,
            "lift_height": 0.1,
            "grip_force": [20.0, 40.0, 20.0, 20.0],
            "duration_s": 0.01,
        }
    )
    trials = pa.Table.from_pandas(trials, schema=SIM_TRIALS)
    rows = force_table({"m": trials}, {"m": intervals}, test).set_index("subset")
    assert rows.loc["all", "n"] == 4 and rows.loc["all", "success"] == 50.0 and rows.loc["all", "appropriate"] == 50.0
    assert rows.loc["heavy", "slipped"] == 50.0 and rows.loc["heavy", "force_error_n"] == 5.0  # a: 10 N short, b: 0
    assert rows.loc["fragile", "broke"] == 100.0 and rows.loc["fragile", "force_error_n"] == 12.0
    assert rows.loc["all", "mean_force_n"] == 25.0
    # a method whose pairs have no intervals gets no rate; a pair that holds at no squeeze is never appropriate
    both = force_table({"m": trials, "u": trials}, {"m": intervals}, test).set_index(["method", "subset"])
    assert np.isnan(both.loc[("u", "all"), "appropriate"]) and both.loc[("u", "all"), "success"] == 50.0
    # an instance the method found no pair for is a failure, with no force to rate
    partial = force_table({"m": trials.slice(0, 3)}, {"m": intervals}, test).set_index("subset")
    assert partial.loc["all", "n"] == 4 and partial.loc["all", "success"] == 25.0
    assert partial.loc["all", "appropriate"] == 33.3 and partial.loc["all", "mean_force_n"] == 26.67
    none = intervals.set_column(1, "s_min", pa.array([np.nan, 25.0, 2.0, 5.0]))
    rows = force_table({"m": trials}, {"m": none}, test).set_index("subset")
    assert rows.loc["heavy", "appropriate"] == 50.0 and rows.loc["heavy", "force_error_n"] == 0.0  # b only
