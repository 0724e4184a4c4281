"""The learning-free check controls: every pair passes inference's partner rules and pair check,
check_centroid's ranking is by the midpoint's distance to the centroid, check_random is seeded per
instance, and both fall back as inference does when no pair passes."""

import numpy as np
import pyarrow as pa
import pytest
import trimesh

from phygrasp.baselines import check_controls
from phygrasp.baselines.check_controls import check_centroid, check_random
from phygrasp.baselines.ranked import vecs
from phygrasp.grasps.pair_check import CloudPairCheck
from phygrasp.grasps.partners import admissible_partners, resolve_cfg
from phygrasp.gripper import Gripper
from phygrasp.schemas import CLOUDS, RANKED_PAIRS

GRIPPER = Gripper(max_width=0.14, contact_radius=0.005)
CFG = {"top_k": 5, "n_anchors": 20, "anchor_spacing": 0.01}
IDS = ["box:0", "box:1", "cyl:0"]
OWNER = {"box:0": "box", "box:1": "box", "cyl:0": "cyl"}


def cloud(mesh, n, seed):
    xyz, faces = trimesh.sample.sample_surface(mesh, n, seed=seed)
    return xyz, mesh.face_normals[faces]


@pytest.fixture(scope="module")
def clouds():
    box = cloud(trimesh.creation.box(extents=[0.06, 0.04, 0.08]), 600, 0)
    cyl = cloud(trimesh.creation.cylinder(radius=0.025, height=0.1, sections=48), 600, 1)
    return pa.Table.from_pydict(
        {
            "object_id": ["box", "cyl"],
            "xyz": [box[0].tolist(), cyl[0].tolist()],
            "normals": [box[1].tolist(), cyl[1].tolist()],
            "part_index": [[0] * 600, [0] * 600],
        },
        schema=CLOUDS,
    )


def arrays(clouds, object_id):
    k = clouds.column("object_id").to_pylist().index(object_id)
    xyz, nrm = vecs(clouds.column("xyz")[k]), vecs(clouds.column("normals")[k])
    return xyz, nrm, CloudPairCheck(xyz, nrm, GRIPPER)  # the default check, as CFG's


def indices(xyz, points):
    """The cloud index of each returned contact (the controls return cloud points exactly)."""
    d = np.linalg.norm(points[:, None, :] - xyz[None, :, :], axis=2)
    assert np.allclose(d.min(axis=1), 0, atol=1e-6)
    return d.argmin(axis=1)


def by_instance(table):
    df = table.to_pandas()
    return {iid: g.sort_values("rank") for iid, g in df.groupby("instance_id")}


@pytest.mark.parametrize("control", [check_random, check_centroid])
def test_every_pair_passes_the_check_and_the_partner_rules(clouds, control):
    table = control(IDS, OWNER, clouds, CFG, GRIPPER, seed=0)
    assert table.schema.equals(RANKED_PAIRS)
    groups = by_instance(table)
    assert set(groups) == set(IDS)
    cfg = resolve_cfg(CFG)
    for iid, g in groups.items():
        xyz, nrm, check = arrays(clouds, OWNER[iid])
        i, j = indices(xyz, np.stack(g.p1)), indices(xyz, np.stack(g.p2))
        np.testing.assert_allclose(np.stack(g.n1), nrm[i])
        np.testing.assert_allclose(np.stack(g.n2), nrm[j])
        assert check.valid_mask(i, j).all()
        assert admissible_partners(i, xyz, nrm, cfg, GRIPPER, check)[np.arange(len(i)), j].all()
        assert list(g["rank"]) == list(range(len(g))) and 1 <= len(g) <= CFG["top_k"]
        assert len(set(i.tolist())) == len(i)  # one pair per anchor


def test_check_centroid_ranks_by_the_midpoint_distance_and_its_top1_is_the_nearest_passing_pair(clouds):
    table = check_centroid(IDS, OWNER, clouds, CFG, GRIPPER, seed=0)
    groups = by_instance(table)
    cfg = resolve_cfg(CFG)
    for iid, g in groups.items():
        xyz, nrm, check = arrays(clouds, OWNER[iid])
        centre = xyz.mean(axis=0)
        # brute force over every pair: anchors where a pad fits, all partners, the check
        anchors = np.flatnonzero(check.pad_clear)
        mask = admissible_partners(anchors, xyz, nrm, cfg, GRIPPER, check)
        rows, cols = np.nonzero(mask)
        dist = np.linalg.norm(0.5 * (xyz[anchors[rows]] + xyz[cols]) - centre, axis=1)
        p1, p2 = np.stack(g.p1), np.stack(g.p2)
        own = np.linalg.norm(0.5 * (p1 + p2) - centre, axis=1)
        np.testing.assert_allclose(g.score, -own, atol=1e-12)
        assert own[0] == pytest.approx(dist.min(), abs=1e-12)
        assert np.all(np.diff(own) >= -1e-12)  # these clouds fill the top 5 in diverse_top's first pass
    # one cloud, one answer: an object's instances get the same pairs
    np.testing.assert_array_equal(np.stack(groups["box:0"].p1), np.stack(groups["box:1"].p1))


def test_check_centroid_does_not_depend_on_the_anchor_chunks(clouds, monkeypatch):
    whole = check_centroid(IDS, OWNER, clouds, CFG, GRIPPER, seed=0)
    monkeypatch.setattr(check_controls, "CHUNK", 7)
    assert check_centroid(IDS, OWNER, clouds, CFG, GRIPPER, seed=0).equals(whole)
    # every pad-clear anchor with a passing partner is a candidate, with its nearest midpoint
    xyz, nrm, check = arrays(clouds, "box")
    cfg = resolve_cfg(CFG)
    i, j, d = check_controls.centroid_candidates(xyz, nrm, cfg, GRIPPER, check)
    anchors = np.flatnonzero(check.pad_clear)
    mask = admissible_partners(anchors, xyz, nrm, cfg, GRIPPER, check)
    dist = np.linalg.norm(0.5 * (xyz[anchors][:, None] + xyz[None]) - xyz.mean(axis=0), axis=2)
    np.testing.assert_array_equal(i, anchors[mask.any(axis=1)])
    np.testing.assert_allclose(d, np.where(mask, dist, np.inf).min(axis=1)[mask.any(axis=1)], atol=1e-12)
    assert mask[np.searchsorted(anchors, i), j].all()


def test_check_random_is_seeded_per_instance(clouds):
    a = check_random(IDS, OWNER, clouds, CFG, GRIPPER, seed=0)
    assert a.equals(check_random(IDS, OWNER, clouds, CFG, GRIPPER, seed=0))
    assert not a.equals(check_random(IDS, OWNER, clouds, CFG, GRIPPER, seed=1))
    groups = by_instance(a)
    assert not np.array_equal(np.stack(groups["box:0"].p1), np.stack(groups["box:1"].p1))  # same cloud, other draw
    # the anchors keep inference's spacing and the rows are best random score first
    for g in groups.values():
        p1 = np.stack(g.p1)
        gaps = np.linalg.norm(p1[:, None] - p1[None], axis=2)[np.triu_indices(len(p1), 1)]
        assert np.all(gaps >= CFG["anchor_spacing"])
        assert g.score.iloc[0] == g.score.max() and np.all((g.score > 0) & (g.score < 1))


def test_check_random_draws_partners_uniformly_among_the_admissible_ones(clouds):
    # one anchor per instance, many instances: where the drawn partner falls in its anchor's
    # admissible set (as a share of the set, in index order) is uniform on [0, 1)
    xyz, nrm, check = arrays(clouds, "box")
    cfg = {**CFG, "n_anchors": 1, "top_k": 1}
    ids = [f"box:{k}" for k in range(300)]
    df = check_random(ids, dict.fromkeys(ids, "box"), clouds, cfg, GRIPPER, seed=0).to_pandas()
    i, j = indices(xyz, np.stack(df.p1)), indices(xyz, np.stack(df.p2))
    mask = admissible_partners(i, xyz, nrm, resolve_cfg(cfg), GRIPPER, check)
    share = np.array([np.flatnonzero(row).tolist().index(p) / row.sum() for row, p in zip(mask, j)])
    assert 0.4 < share.mean() < 0.6 and 0.15 < np.mean(share < 0.25) < 0.35


@pytest.mark.parametrize("control", [check_random, check_centroid])
def test_no_passing_pair_falls_back_to_the_unchecked_rules(clouds, control):
    # a tolerance of -1 cm demands 1.5 cm of clearance around a 5 mm pad: no point has it
    blocked = {**CFG, "pair_check": {"pad_tolerance": -0.01}}
    xyz, nrm, _ = arrays(clouds, "box")
    strict = CloudPairCheck(xyz, nrm, GRIPPER, pad_tolerance=-0.01)
    assert not strict.pad_clear.any()
    fallback = control(IDS, OWNER, clouds, blocked, GRIPPER, seed=0)
    off = control(IDS, OWNER, clouds, {**CFG, "pair_check": {"enabled": False}}, GRIPPER, seed=0)
    assert fallback.num_rows > 0 and fallback.equals(off)
    cfg = resolve_cfg(CFG)
    for iid, g in by_instance(fallback).items():
        xyz, nrm, _ = arrays(clouds, OWNER[iid])
        i, j = indices(xyz, np.stack(g.p1)), indices(xyz, np.stack(g.p2))
        assert admissible_partners(i, xyz, nrm, cfg, GRIPPER)[np.arange(len(i)), j].all()
        assert len(g) <= CFG["top_k"]
