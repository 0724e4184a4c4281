"""Grasp-pair inference: admissibility rules, ranking, output tables."""

import numpy as np
import pytest

from phygrasp.grasps.partners import admissible_partners, anchors_nms, diverse_top, resolve_cfg
from phygrasp.gripper import Gripper
from phygrasp.network import BridgeData, predict_pairs, train_bridge
from phygrasp.network.synthetic import make_tables
from phygrasp.schemas import PREDICTED_AFFORDANCE, PREDICTIONS

SMALL = {
    "epochs": 2,
    "batch_size": 4,
    "points_per_instance": 32,
    "pairs_per_instance": 8,
    "hidden": 64,
    "code": 32,
    "fused": 16,
    "local_width": 16,
    "embedding": 8,
}


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    t = make_tables(
        n_objects=6, configs=2, n_points=256, d_global=16, d_language=12, max_pairs=24, seed=4, test_fraction=0.5
    )
    data = BridgeData.from_tables(t["vision"], t["language"], t["grasps"], t["splits"], t["clouds"], t["neutral"])
    out = tmp_path_factory.mktemp("model")
    train_bridge("full", data, SMALL, seed=0, out_dir=out, device="cpu")
    return data, out


@pytest.mark.parametrize("min_distance, max_width, deg", [(0.01, 0.14, 45.0), (0.04, 0.07, 20.0)])
def test_pairs_respect_distance_gripper_and_opposing_normals(trained, min_distance, max_width, deg):
    data, out = trained
    gripper = Gripper(max_width=max_width)
    cfg = {"min_distance": min_distance, "opposing_normal_deg": deg, "top_k": 5, "n_anchors": 20}
    pairs, maps = predict_pairs(out, data, "test", cfg, gripper, device="cpu")
    assert pairs.schema.equals(PREDICTIONS) and maps.schema.equals(PREDICTED_AFFORDANCE)
    df = pairs.to_pandas()
    assert len(df) > 0
    p1, p2 = np.stack(df["p1"]), np.stack(df["p2"])
    n1, n2 = np.stack(df["n1"]), np.stack(df["n2"])
    width = np.linalg.norm(p2 - p1, axis=1)
    assert np.all(width >= min_distance) and np.all(width <= max_width)
    np.testing.assert_allclose(width, df["width"])
    assert np.all(np.sum(n1 * n2, axis=1) < -np.cos(np.deg2rad(deg)))
    index = {iid: k for k, iid in enumerate(data.instance_ids)}
    for iid, group in df.groupby("instance_id"):
        o = data.instance_object[index[iid]]
        np.testing.assert_allclose(np.stack(group["p1"]), data.xyz[o][group["i"]], rtol=1e-6)
        np.testing.assert_allclose(np.stack(group["n2"]), data.normals[o][group["j"]], rtol=1e-6)
        assert list(group["rank"]) == list(range(len(group))) and len(group) <= 5
        assert group["score"].iloc[0] == group["score"].max()  # top-1 is the best-scored pair
        assert group["i"].nunique() == len(group)  # one pair per anchor
    assert maps.num_rows == int((data.split == "test").sum())
    values = np.concatenate(maps.column("affordance").to_pylist())
    assert values.min() >= 0 and values.max() <= 1


def test_admissible_partners_rules():
    xyz = np.array([[0, 0, 0], [0.005, 0, 0], [0.05, 0, 0], [0.3, 0, 0], [0.05, 0.01, 0]], float)
    normals = np.array([[-1, 0, 0], [1, 0, 0], [1, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    cfg = resolve_cfg({"min_distance": 0.01, "opposing_normal_deg": 30.0})
    mask = admissible_partners(np.array([0]), xyz, normals, cfg, Gripper(max_width=0.14))
    # 0 itself: too close and same surface; 1: opposed but within min_distance; 2: ok;
    # 3: opposed but wider than the gripper; 4: normal perpendicular (same-surface-like)
    assert mask.tolist() == [[False, False, True, False, False]]


def test_anchor_suppression_keeps_spacing_and_order():
    xyz = np.array([[0, 0, 0], [0.001, 0, 0], [0.1, 0, 0], [0.2, 0, 0]], float)
    aff = np.array([1.0, 0.9, 0.5, 0.7])
    assert anchors_nms(aff, xyz, 3, 0.01).tolist() == [0, 3, 2]
    assert anchors_nms(aff, xyz, 2, 0.0).tolist() == [0, 1]


def test_unknown_inference_key_is_refused():
    with pytest.raises(ValueError, match="top_n"):
        resolve_cfg({"top_n": 3})


def test_diverse_top_prefers_pairs_without_shared_points():
    xyz = np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0.1, 0.1, 0], [0, 0.2, 0], [0.1, 0.2, 0]], float)
    i = np.array([0, 2, 1, 4])
    j = np.array([1, 1, 0, 5])  # pair 1 shares point 1 with pair 0; pair 2 repeats pair 0 reversed
    score = np.array([0.9, 0.8, 0.85, 0.5])
    assert diverse_top(xyz, i, j, score, 2, 0.01).tolist() == [0, 3]
    assert diverse_top(xyz, i, j, score, 3, 0.01).tolist() == [0, 3, 1]  # fill: shared point ok, repeat not


def test_pair_check_holds_for_every_predicted_pair(trained):
    from phygrasp.grasps.pair_check import CloudPairCheck

    data, out = trained
    gripper = Gripper(max_width=0.14)
    checked, _ = predict_pairs(out, data, "test", {"pair_check": {"antipodal_deg": 10.0}}, gripper, device="cpu")
    unchecked, _ = predict_pairs(out, data, "test", {"pair_check": {"enabled": False}}, gripper, device="cpu")
    index = {iid: k for k, iid in enumerate(data.instance_ids)}

    def valid(table):
        out = []
        for r in table.to_pylist():
            o = data.instance_object[index[r["instance_id"]]]
            check = CloudPairCheck(data.xyz[o], data.normals[o], gripper, antipodal_deg=10.0)
            out.append(bool(check.valid_mask(np.array([r["i"]]), np.array([r["j"]]))[0]))
        return np.array(out)

    assert checked.num_rows > 0 and valid(checked).all()
    assert not valid(unchecked).all()  # the check changes what is picked (45-deg rule alone admits more)


def test_predicted_map_is_the_smoothed_network_map(trained):
    from phygrasp.grasps.affordance import smooth_map, smoothing_kernel

    data, out = trained
    gripper = Gripper(max_width=0.14)
    _, raw = predict_pairs(out, data, "test", {"map_smoothing_rel": 0.0}, gripper, device="cpu")
    pairs, smoothed = predict_pairs(out, data, "test", {"map_smoothing_rel": 0.05}, gripper, device="cpu")
    index = {iid: k for k, iid in enumerate(data.instance_ids)}
    maps = dict(zip(smoothed.column("instance_id").to_pylist(), smoothed.column("affordance").to_pylist()))
    for iid, r in zip(raw.column("instance_id").to_pylist(), raw.column("affordance").to_pylist()):
        kernel = smoothing_kernel(data.xyz[data.instance_object[index[iid]]], 0.05)
        np.testing.assert_allclose(maps[iid], smooth_map(r, kernel), rtol=1e-5, atol=1e-7)
        assert not np.allclose(maps[iid], r)
    for row in pairs.to_pylist():  # the anchors' and partners' scores read the smoothed map
        np.testing.assert_allclose(
            [row["affordance_i"], row["affordance_j"]],
            np.asarray(maps[row["instance_id"]])[[row["i"], row["j"]]],
            rtol=1e-6,
        )
