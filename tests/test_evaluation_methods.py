"""Evaluation methods: the analytical order, the physics-blind instance and ranking, the
predictions adapter, and evaluate's trial rows (on generated objects' fragile-body twins)."""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pytest

from phygrasp.baselines import analytical
from phygrasp.evaluation import methods
from phygrasp.evaluation.tables import instance_success
from phygrasp.grasps import label_instances, sample_clouds
from phygrasp.gripper import Gripper
from phygrasp.materials import load_materials
from phygrasp.materials.challenge import challenge_instances
from phygrasp.objects.catalog import build_objects
from phygrasp.objects.generator import generate_object, write_object
from phygrasp.schemas import FORCED_PAIRS, PREDICTIONS, RANKED_PAIRS, SIM_TRIALS

PARAMS = {"n_samples": 300}


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    """One banana, hammer and pill bottle, the normal (:1000) and the challenging (:1001) twin of
    their fragile-body pattern and the heavy-end challenging twin (:3001), with clouds and labels."""
    root = tmp_path_factory.mktemp("eval")
    ids = [write_object(generate_object(c, 900, 0), root / "raw").name for c in ("banana", "hammer", "pill_bottle")]
    objects, _ = build_objects(root / "raw", ids, root / "objects", "meshes", {}, 0.2, "synthetic")
    instances = challenge_instances(objects, load_materials(), 1, Gripper().grip_force, 0)
    instances = instances.filter(pa.compute.is_in(instances.column("config_index"), pa.array([1000, 1001, 3001])))
    clouds = sample_clouds(objects, root / "objects", 512, 0)
    grasps, _, _ = label_instances(instances, objects, root / "objects", clouds, Gripper(), PARAMS, 0)
    return {"root": root, "objects": objects, "instances": instances, "clouds": clouds, "grasps": grasps}


def _rows(table: pa.Table, iid: str) -> list[dict]:
    return sorted((r for r in table.to_pylist() if r["instance_id"] == iid), key=lambda r: r["rank"])


def test_analytical_is_a_seeded_permutation_of_the_positives(world):
    grasps = world["grasps"]
    a, b, c = (analytical.analytical(grasps, s) for s in (0, 0, 1))
    assert a.schema.equals(RANKED_PAIRS, check_metadata=True)
    for i, iid in enumerate(grasps.column("instance_id").to_pylist()):
        pos = {tuple(p) for p in grasps.column("pos_p1")[i].as_py()}
        ranked = _rows(a, iid)
        assert [r["rank"] for r in ranked] == list(range(len(pos)))
        assert {tuple(r["p1"]) for r in ranked} == pos  # every positive exactly once
        assert ranked == _rows(b, iid)  # same seed, same order
    first = [r["p1"] for r in _rows(a, grasps.column("instance_id")[0].as_py())]
    assert first != [r["p1"] for r in _rows(c, grasps.column("instance_id")[0].as_py())]
    assert first != grasps.column("pos_p1")[0].as_py()  # not the labeller's (sorted) order


def test_blind_instance_uniform_friction_no_limit_geometric_com(world):
    objects = {r["object_id"]: r for r in world["objects"].to_pylist()}
    for inst in world["instances"].to_pylist():
        obj = objects[inst["object_id"]]
        blind = analytical.blind_instance(inst, obj)
        assert blind["part_friction"] == [0.5] * obj["n_parts"]
        assert min(blind["part_max_force"]) >= 1e9
        volume = np.asarray(obj["part_volume"])
        centroid = volume @ np.asarray(obj["part_centroid"]) / volume.sum()
        np.testing.assert_allclose(blind["com"], centroid, atol=1e-12)
        assert blind["mass"] == pytest.approx(inst["mass"])
    heavy = (
        world["instances"]
        .filter(pa.compute.equal(world["instances"].column("instance_id"), "hammer-0900:3001"))
        .to_pylist()[0]
    )
    assert (
        np.linalg.norm(np.subtract(analytical.blind_instance(heavy, objects[heavy["object_id"]])["com"], heavy["com"]))
        > 0.02
    )


def test_physics_blind_ranks_by_margin_and_ignores_materials(world):
    w = world
    pairs, _, maps = analytical.physics_blind(
        w["instances"], w["objects"], w["root"] / "objects", w["clouds"], Gripper(), PARAMS, 0
    )
    for iid in set(pairs.column("instance_id").to_pylist()):
        score = [r["score"] for r in _rows(pairs, iid)]
        assert score == sorted(score, reverse=True) and min(score) >= 1.0
    assert set(maps.column("instance_id").to_pylist()) == set(pairs.column("instance_id").to_pylist())
    assert all(max(m) == pytest.approx(1.0) for m in maps.column("affordance").to_pylist())
    # blind to materials but the mass: the overripe banana gives the same pairs as a firm banana of its mass
    firm = (
        w["instances"].filter(pa.compute.equal(w["instances"].column("instance_id"), "banana-0900:1000")).to_pylist()[0]
    )
    overripe = (
        w["instances"].filter(pa.compute.equal(w["instances"].column("instance_id"), "banana-0900:1001")).to_pylist()[0]
    )
    # the total mass is all a shape-only planner keeps of the materials
    firm["instance_id"], firm["config_index"], firm["mass"] = overripe["instance_id"], 1001, overripe["mass"]
    disguised, _, _ = analytical.physics_blind(
        pa.Table.from_pylist([firm], schema=w["instances"].schema),
        w["objects"],
        w["root"] / "objects",
        w["clouds"],
        Gripper(),
        PARAMS,
        0,
    )
    assert _rows(disguised, "banana-0900:1001") == _rows(pairs, "banana-0900:1001")
    assert len(_rows(pairs, "banana-0900:1001")) > 0


def test_from_predictions_renumbers_ranks_per_instance():
    rows = [
        {
            "instance_id": iid,
            "rank": rank,
            "i": 0,
            "j": 1,
            "p1": [k, 0, 0],
            "p2": [k, 1, 0],
            "n1": [-1, 0, 0],
            "n2": [1, 0, 0],
            "width": 1.0,
            "affordance_i": 0.5,
            "affordance_j": 0.5,
            "match_prob": 0.9,
            "score": 1.0 - rank / 10,
        }
        for k, (iid, rank) in enumerate([("b", 3), ("a", 0), ("b", 1), ("a", 2)])
    ]
    out = methods.from_predictions(pa.Table.from_pylist(rows, schema=PREDICTIONS))
    assert out.schema.equals(RANKED_PAIRS, check_metadata=True)
    assert out.column("instance_id").to_pylist() == ["a", "a", "b", "b"]
    assert out.column("rank").to_pylist() == [0, 1, 0, 1]
    assert [p[0] for p in out.column("p1").to_pylist()] == [1, 3, 2, 0]


def test_trials_are_split_method_major_over_shards(tmp_path):
    from phygrasp.schemas import write_table

    names, shards = ["analytical", "vgn"], 3
    paths = []
    for m in names:  # the rules' order: every shard of a method, then the next method's
        for s in range(shards):
            row = {"instance_id": f"{m}:{s}", "method": m, "rank": 0, "success": True, "reason": "success"}
            row |= {"max_force_per_part": [1.0], "lift_height": 0.1, "grip_force": 20.0, "duration_s": 0.01}
            paths.append(tmp_path / f"{m}-{s}.parquet")
            write_table(pa.Table.from_pylist([row], schema=SIM_TRIALS), paths[-1], SIM_TRIALS)
    trials = methods.read_method_trials(paths, names)
    assert list(trials) == names
    for m in names:
        assert trials[m].column("instance_id").to_pylist() == [f"{m}:{s}" for s in range(shards)]
    with pytest.raises(ValueError, match="5 trial files"):
        methods.read_method_trials(paths[:-1], names)


def test_evaluate_simulates_the_top_k_of_each_instance(world):
    w = world
    inst = w["instances"].filter(
        pa.compute.is_in(w["instances"].column("instance_id"), pa.array(["pill_bottle-0900:1000", "banana-0900:1001"]))
    )
    pairs = analytical.analytical(w["grasps"], 0)
    pairs = pairs.filter(
        pa.compute.invert(pa.compute.equal(pairs.column("instance_id"), "banana-0900:1001"))
    )  # no pairs: no rows
    trials = methods.evaluate(
        pairs,
        "analytical",
        inst,
        w["objects"],
        w["root"] / "objects",
        Gripper(),
        {},
        w["root"] / "cache",
        top_k=2,
        stop_after_success=False,
    )
    assert trials.schema.equals(SIM_TRIALS, check_metadata=True)
    assert trials.column("instance_id").to_pylist() == ["pill_bottle-0900:1000"] * 2
    assert trials.column("rank").to_pylist() == [0, 1]
    assert set(trials.column("method").to_pylist()) == {"analytical"}
    assert all(
        r in ("success", "slipped", "broke", "collision_on_approach") for r in trials.column("reason").to_pylist()
    )
    assert trials.column("success").to_pylist() == [r == "success" for r in trials.column("reason").to_pylist()]


def test_stopping_after_a_success_keeps_every_top_k_success_and_collision(world):
    w = world
    pairs = analytical.analytical(w["grasps"], 0)
    inst = w["instances"].filter(pa.compute.is_in(w["instances"].column("instance_id"), pairs.column("instance_id")))
    args = (pairs, "analytical", inst, w["objects"], w["root"] / "objects", Gripper(), {}, w["root"] / "cache", 4)
    full = methods.evaluate(*args, stop_after_success=False)
    stopped = methods.evaluate(*args, stop_after_success=True)
    ids = inst.column("instance_id").to_pylist()
    for k in (1, 2, 4):
        assert (instance_success(stopped, ids, k) == instance_success(full, ids, k)).all()
    reasons = list(zip(full.column("reason").to_pylist(), stopped.column("reason").to_pylist()))
    assert any(b == "after_success" for _, b in reasons)  # the fixture has ranks after a success
    assert [a == "collision_on_approach" for a, _ in reasons] == [b == "collision_on_approach" for _, b in reasons]


def test_forced_pairs_close_at_their_own_force_and_the_trials_record_it(world):
    """FORCED_PAIRS: each pair closes at its grip_force (capped at max_force), as every trial
    records; at the gripper's own 20 N they are the RANKED_PAIRS trials bit for bit."""
    w = world
    pairs = analytical.analytical(w["grasps"], 0)
    inst = w["instances"].filter(pa.compute.is_in(w["instances"].column("instance_id"), pairs.column("instance_id")))
    args = ("analytical", inst, w["objects"], w["root"] / "objects", Gripper(), {}, w["root"] / "cache", 3)
    fixed = methods.evaluate(pairs, *args, stop_after_success=False)
    assert set(fixed.column("grip_force").to_pylist()) == {20.0}

    def forced(force):
        return pairs.append_column("grip_force", pa.array(force, pa.float64())).cast(FORCED_PAIRS)

    at_20 = methods.evaluate(forced(np.full(pairs.num_rows, 20.0)), *args, stop_after_success=False)
    assert at_20.drop(["duration_s"]).equals(fixed.drop(["duration_s"]))
    force = np.where(pairs.column("rank").to_numpy() % 2 == 0, 12.0, 95.0)
    varied = methods.evaluate(forced(force), *args, stop_after_success=False)
    want = {(r["instance_id"], r["rank"]): min(f, 70.0) for r, f in zip(pairs.to_pylist(), force)}
    assert [want[(r["instance_id"], r["rank"])] for r in varied.to_pylist()] == varied.column("grip_force").to_pylist()
    assert varied.column("reason").to_pylist() != fixed.column("reason").to_pylist()  # the force mattered
