import numpy as np
import pyarrow as pa
import pytest
from test_grasps_helpers import box_parts, hammer_parts, instance, tables, write_object

from phygrasp.grasps import label_instances, render_affordance_maps, sample_clouds
from phygrasp.grasps.affordance import KERNEL_RADIUS, affordance_map, smooth_map, smoothing_kernel
from phygrasp.grasps.candidates import CODE
from phygrasp.grasps.labels import NEGATIVE_GROUPS, _subset, cloud_arrays, negative_subset
from phygrasp.gripper import Gripper
from phygrasp.schemas import CLOUDS, GRASP_REASONS, GRASPS, REJECTS, read_table, write_table

PARAMS = {"n_samples": 300, "max_pairs": 40, "min_positives": 10, "disturbance_tilt_deg": 10.0}
N_POINTS = 512


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("objects")
    box = write_object(tmp, "box", box_parts(), ["body"])
    hammer = write_object(tmp, "hammer", hammer_parts(), ["head", "handle"])
    ghost = {**box, "object_id": "ghost", "part_mesh_paths": ["ghost/missing.ply"]}
    insts = [
        instance(box, 0, [0.4], [1400], [1e3]),
        instance(box, 1, [0.05], [50000], [1e5]),  # 12 kg and slippery: nothing holds at 20 N
        instance(hammer, 0, [0.45, 0.4], [7850, 700], [1e5, 1e3]),  # heavy steel head
        instance(hammer, 1, [0.4, 0.4], [1400, 700], [10.0, 1e3], preference=[0.2, 0.8]),  # fragile light head
        instance(ghost, 0, [0.4], [1400], [1e3]),
        {**instance(box, 2, [0.4], [1400], [1e3]), "mass": float("nan")},
    ]
    objects, instances = tables([box, hammer, ghost], insts)
    clouds = sample_clouds(objects, tmp, N_POINTS, seed=7)
    seen = []
    grasps, rejects, summary = label_instances(
        instances, objects, tmp, clouds, Gripper(), PARAMS, seed=7, progress=lambda d, t: seen.append((d, t))
    )
    return {
        "tmp": tmp,
        "objects": objects,
        "instances": instances,
        "clouds": clouds,
        "grasps": grasps,
        "rejects": rejects,
        "summary": summary,
        "progress": seen,
    }


def rows(table):
    return {r["instance_id"]: r for r in table.to_pylist()}


def test_clouds(data, tmp_path):
    clouds = data["clouds"]
    assert clouds.schema.equals(CLOUDS, check_metadata=True)
    assert clouds.column("object_id").to_pylist() == ["box", "hammer"]  # the ghost is left out
    xyz, nrm, part = cloud_arrays(clouds)["hammer"]
    assert xyz.shape == (N_POINTS, 3) and set(np.unique(part)) == {0, 1}
    np.testing.assert_allclose(np.linalg.norm(nrm, axis=1), 1.0, rtol=1e-6)
    again = sample_clouds(data["objects"].slice(1, 1), data["tmp"], N_POINTS, seed=7)  # same points alone
    np.testing.assert_array_equal(cloud_arrays(again)["hammer"][0], xyz)
    other = sample_clouds(data["objects"].slice(1, 1), data["tmp"], N_POINTS, seed=8)
    assert not np.allclose(cloud_arrays(other)["hammer"][0], xyz)
    write_table(clouds, tmp_path / "c.parquet", CLOUDS)
    assert read_table(tmp_path / "c.parquet", CLOUDS).equals(clouds)


def test_rejects_and_summary(data):
    rej = {r["id"]: r for r in data["rejects"].to_pylist()}
    assert data["rejects"].schema.equals(REJECTS, check_metadata=True)
    assert rej.keys() == {"box:1", "box:2", "ghost:0"}
    assert rej["box:2"]["reason"] == "bad_instance"
    assert rej["box:1"]["reason"] == "too_few_positives" and rej["box:1"]["stage"] == "grasps"
    assert "grip_force_exceeded=" in rej["box:1"]["detail"]
    assert rej["ghost:0"]["reason"] == "bad_geometry"
    s = data["summary"]
    assert (s["n_instances"], s["n_labelled"], s["n_rejected"]) == (6, 3, 3)
    assert sum(s["reason_counts"].values()) == 4 * PARAMS["n_samples"]  # all but the ghost and NaN mass
    assert s["n_solves"] > 0 and s["solves_per_s"] > 0
    assert sum(s["solver_statuses"].values()) == s["n_solves"] and s["solver_statuses"]["Solved"] > 0
    assert data["progress"][-1] == (6, 6)


def test_grasp_rows_are_consistent(data, tmp_path):
    g = data["grasps"]
    assert g.schema.equals(GRASPS, check_metadata=True)
    write_table(g, tmp_path / "g.parquet", GRASPS)
    assert read_table(tmp_path / "g.parquet", GRASPS).equals(g)
    xyz_of = {k: v[0] for k, v in cloud_arrays(data["clouds"]).items()}
    for r in g.to_pylist():
        counts = r["reason_counts"]
        assert list(counts) == list(GRASP_REASONS) and sum(counts.values()) == r["n_candidates"] == PARAMS["n_samples"]
        assert r["n_positive"] == counts["feasible"] >= PARAMS["min_positives"]
        npos = len(r["pos_margin"])
        assert npos == min(r["n_positive"], PARAMS["max_pairs"]) and len(r["pos_p1"]) == len(r["pos_index"]) == npos
        assert min(r["pos_margin"]) >= 1.0 - 1e-6
        assert 0 < len(r["neg_reason"]) <= PARAMS["max_pairs"]
        assert set(r["neg_reason"]) <= {
            "force_infeasible",
            "grip_force_exceeded",
            "fragility_exceeded",
            "not_antipodal",
            "pad_collision",
            "too_wide",
        }
        xyz = xyz_of[r["object_id"]]
        for prefix in ("pos", "neg"):
            p1, p2 = np.array(r[f"{prefix}_p1"]), np.array(r[f"{prefix}_p2"])
            idx = np.array(r[f"{prefix}_index"])
            np.testing.assert_allclose(np.linalg.norm(p2 - p1, axis=1), r[f"{prefix}_width"], rtol=1e-5)
            # the referenced cloud points are the nearest ones to the exact contacts
            d = np.linalg.norm(xyz[None] - p1[:, None], axis=2)
            np.testing.assert_array_equal(idx[:, 0], d.argmin(1))
        aff = np.array(r["affordance"])
        assert aff.shape == (N_POINTS,) and aff.min() >= 0 and aff.max() == pytest.approx(1.0)


def test_labels_are_deterministic(data):
    grasps, _, _ = label_instances(
        data["instances"], data["objects"], data["tmp"], data["clouds"], Gripper(), PARAMS, seed=7
    )
    timing = ["solve_time_s", "label_time_s"]
    assert grasps.drop(timing).equals(data["grasps"].drop(timing))
    other, _, _ = label_instances(
        data["instances"].slice(2, 1), data["objects"], data["tmp"], data["clouds"], Gripper(), PARAMS, seed=7
    )
    assert other.drop(timing).equals(
        data["grasps"].filter(pa.compute.equal(data["grasps"]["instance_id"], "hammer:0")).drop(timing)
    )


def test_physics_shapes_the_labels(data):
    r = rows(data["grasps"])
    heavy = r["hammer:0"]
    # a 1.5 kg steel head: handle grasps far from it cannot resist the torque at 20 N
    parts = np.array(heavy["pos_part"])
    assert np.mean(np.all(parts == 0, axis=1)) > 0.8
    assert heavy["reason_counts"]["grip_force_exceeded"] > 0
    hammer_part = cloud_arrays(data["clouds"])["hammer"][2]
    aff = np.array(heavy["affordance"])
    assert aff[hammer_part == 0].mean() > 3 * aff[hammer_part == 1].mean()
    # a 10 N head at 20 N grip: no positive touches it, and fragility failures are negatives
    fragile = r["hammer:1"]
    assert not np.any(np.array(fragile["pos_part"]) == 0)
    assert fragile["reason_counts"]["fragility_exceeded"] > 0 and "fragility_exceeded" in fragile["neg_reason"]
    # the light plastic box is held almost everywhere the geometry allows
    box = r["box:0"]
    assert box["reason_counts"]["feasible"] > 0.5 * PARAMS["n_samples"]


def test_subset_is_random_and_bounded():
    rng = np.random.default_rng(0)
    idx = np.arange(1000)
    sel = _subset(rng, idx, 200)
    assert len(np.unique(sel)) == 200 and np.all(np.diff(sel) > 0) and sel.max() > 800 and sel.min() < 200
    np.testing.assert_array_equal(_subset(rng, idx[:5], 200), idx[:5])


def test_affordance_map_gaussians():
    pts = np.array([[0.0, 0, 0], [0.1, 0, 0], [1.0, 0, 0]])
    m = affordance_map(pts, np.array([[0.0, 0, 0]]), sigma=0.1)
    np.testing.assert_allclose(m, [1.0, np.exp(-0.5), np.exp(-50)], rtol=1e-6)
    two = affordance_map(pts, np.array([[0.0, 0, 0], [0.0, 0, 0], [1.0, 0, 0]]), sigma=0.1)
    np.testing.assert_allclose(two[2], 0.5, rtol=1e-5)  # sums, then normalises by the max
    assert not affordance_map(pts, np.zeros((0, 3)), sigma=0.1).any()


def test_smoothing_is_a_local_gaussian_average():
    xyz = np.random.default_rng(0).random((400, 3))
    kernel = smoothing_kernel(xyz, 0.05)
    sigma = 0.05 * np.linalg.norm(np.ptp(xyz, axis=0))
    d = np.linalg.norm(xyz[:, None] - xyz[None], axis=-1)
    dense = np.where(d <= KERNEL_RADIUS * sigma, np.exp(-0.5 * (d / sigma) ** 2), 0.0)  # brute force
    values = np.random.default_rng(1).random(400)
    np.testing.assert_allclose(smooth_map(values, kernel), dense @ values / dense.sum(axis=1), rtol=1e-12)
    assert np.allclose(smooth_map(np.full(400, 0.3), kernel), 0.3)  # an average: constants stay
    spike = np.eye(400)[7]
    assert (smooth_map(spike, kernel)[d[7] > KERNEL_RADIUS * sigma] == 0).all()
    with pytest.raises(ValueError, match="positive sigma"):
        smoothing_kernel(np.zeros((5, 3)), 0.05)


def test_render_affordance_maps(data, tmp_path):
    paths = render_affordance_maps(data["grasps"], data["clouds"], tmp_path / "fig", instance_ids=["hammer:0", "nope"])
    assert [p.name for p in paths] == ["hammer_0.png"]
    assert paths[0].stat().st_size > 5000 and paths[0].read_bytes()[:4] == b"\x89PNG"


def test_screens_leave_the_labels_unchanged(data):
    """Screened labelling (the default) equals solving every SOCP, with far fewer solves."""
    full, _, s_full = label_instances(
        data["instances"], data["objects"], data["tmp"], data["clouds"], Gripper(), {**PARAMS, "screen": False}, seed=7
    )
    solver_cols = ["solve_time_s", "label_time_s", "n_solves", "pos_margin"]
    assert full.drop(solver_cols).equals(data["grasps"].drop(solver_cols))
    for a, b in zip(full.column("pos_margin").to_pylist(), data["grasps"].column("pos_margin").to_pylist()):
        np.testing.assert_allclose(a, b, rtol=1e-5)
    assert data["summary"]["n_solves"] < 0.5 * s_full["n_solves"]


def test_solver_that_never_converges_yields_no_positives(data):
    grasps, rejects, summary = label_instances(
        data["instances"],
        data["objects"],
        data["tmp"],
        data["clouds"],
        Gripper(),
        {**PARAMS, "solver_max_iter": 1},
        seed=7,
    )
    assert grasps.num_rows == 0
    assert summary["reason_counts"]["feasible"] == 0 and summary["reason_counts"]["solver_failure"] > 0
    assert set(rejects.column("reason").to_pylist()) == {"too_few_positives", "bad_geometry", "bad_instance"}


def test_negative_mix_takes_shares_and_passes_on_what_a_group_lacks():
    code = np.array(
        [CODE["force_infeasible"]] * 50
        + [CODE["pad_collision"]] * 5
        + [CODE["not_antipodal"]] * 50
        + [CODE["too_wide"]] * 50
        + [CODE["grazing"]] * 50
    )
    group_of = {c: g for g, codes in NEGATIVE_GROUPS.items() for c in codes}
    mix = {"force": 0.5, "pad_collision": 0.2, "not_antipodal": 0.2, "too_wide": 0.1}
    neg = negative_subset(np.random.default_rng(0), code, mix, 40)
    groups = [group_of[c] for c in code[neg]]
    assert len(neg) == len(set(neg)) == 40 and np.all(np.diff(neg) > 0)
    # pad_collision has 5 of its 8: the 3 missing go to the first group of the mix
    assert [groups.count(g) for g in mix] == [23, 5, 8, 4]
    # weight 0 = never a negative; ray-degeneracy codes are never negatives
    neg = negative_subset(np.random.default_rng(0), code, {**mix, "too_wide": 0.0}, 200)
    assert "too_wide" not in {group_of.get(c) for c in code[neg]} and len(neg) == 105
    assert not np.isin(code[neg], [CODE["grazing"]]).any()
