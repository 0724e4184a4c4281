"""The cloud-only pair check: its three tests, the baselines' filter, and the network's use of it."""

import numpy as np
import pyarrow as pa
import pytest
import trimesh

from phygrasp.evaluation.methods import check_pairs
from phygrasp.grasps.pair_check import CHECK_REASONS, CloudPairCheck
from phygrasp.gripper import Gripper
from phygrasp.schemas import CLOUDS, RANKED_PAIRS

GRIPPER = Gripper(max_width=0.14, contact_radius=0.01)


def box_cloud(extents, n=3000, seed=0):
    mesh = trimesh.creation.box(extents=extents)
    xyz, faces = trimesh.sample.sample_surface_even(mesh, n, seed=seed)
    return xyz, mesh.face_normals[faces]


def nearest(xyz, point):
    return int(np.linalg.norm(xyz - point, axis=1).argmin())


def test_box_faces_width_and_antipodality():
    xyz, nrm = box_cloud([0.06, 0.06, 0.06])
    check = CloudPairCheck(xyz, nrm, GRIPPER, antipodal_deg=15.0)
    left, right, top = (nearest(xyz, p) for p in ([-0.03, 0, 0], [0.03, 0, 0], [0, 0, 0.03]))
    off_axis = nearest(xyz, [0.03, 0.025, 0.0])  # right face, but the axis leaves the cone (~40 deg)
    code = check.reasons(np.array([left, left, left]), np.array([right, top, off_axis]))
    assert [CHECK_REASONS[c] for c in code] == ["valid", "not_antipodal", "not_antipodal"]
    assert check.valid_mask(np.array([left]), np.array([right])).tolist() == [True]
    wide_xyz, wide_nrm = box_cloud([0.2, 0.05, 0.05])
    wide = CloudPairCheck(wide_xyz, wide_nrm, GRIPPER)
    ends = [nearest(wide_xyz, [-0.1, 0, 0]), nearest(wide_xyz, [0.1, 0, 0])]
    assert CHECK_REASONS[wide.reasons(np.array([ends[0]]), np.array([ends[1]]))[0]] == "too_wide"


def test_pad_that_meets_a_wall_is_a_pad_collision():
    # a floor z = 0 (normal +z) with a wall x = 0.005 rising from it (normal -x): a 1 cm pad
    # touching the floor at the origin overlaps the wall; one touching it 4 cm away does not
    g = np.linspace(-0.05, 0.05, 41)
    floor = np.array([[x, y, 0.0] for x in g for y in g if x < 0.005])
    wall = np.array([[0.005, y, z] for y in g for z in np.linspace(0.0025, 0.05, 20)])
    xyz = np.vstack([floor, wall])
    nrm = np.vstack([np.tile([0, 0, 1.0], (len(floor), 1)), np.tile([-1.0, 0, 0], (len(wall), 1))])
    check = CloudPairCheck(xyz, nrm, GRIPPER, pad_tolerance=0.0005)
    assert not check.pad_clear[nearest(xyz, [0.0025, 0, 0])]
    assert check.pad_clear[nearest(xyz, [-0.04, 0, 0])]
    # a looser tolerance admits the overlap
    assert CloudPairCheck(xyz, nrm, GRIPPER, pad_tolerance=0.01).pad_clear.all()


def ranked(instance_id, p1, p2):
    n = len(p1)
    return pa.Table.from_pydict(
        {
            "instance_id": [instance_id] * n,
            "rank": list(range(n)),
            "p1": p1,
            "p2": p2,
            "n1": [[1.0, 0, 0]] * n,
            "n2": [[-1.0, 0, 0]] * n,
            "score": np.linspace(1, 0, n).tolist(),
        },
        schema=RANKED_PAIRS,
    )


def test_baseline_pairs_are_filtered_in_order_and_reranked():
    xyz, nrm = box_cloud([0.06, 0.06, 0.06])
    clouds = pa.Table.from_pydict(
        {"object_id": ["box"], "xyz": [xyz.tolist()], "normals": [nrm.tolist()], "part_index": [[0] * len(xyz)]},
        schema=CLOUDS,
    )
    # the contacts lie 1 mm off the cloud (a method's own surface estimate): they snap to it
    p1 = [[-0.031, 0, 0], [-0.031, 0, 0], [0, -0.031, 0.01], [0, 0, 0.031]]
    p2 = [[0.031, 0, 0.03], [0.031, 0, 0], [0, 0.031, 0.01], [0, 0, -0.031]]
    pairs = pa.concat_tables([ranked("box:0", p1, p2), ranked("box:1", p1[:1], p2[:1])])
    kept, counts = check_pairs(
        pairs, clouds, {"box:0": "box", "box:1": "box"}, {"antipodal_deg": 15.0, "pad_tolerance": 0.0005}, GRIPPER
    )
    assert kept.schema.equals(RANKED_PAIRS)
    rows = kept.to_pylist()
    # box:0 keeps its pairs 1, 2, 3 in order; box:1, none of whose pairs passes, keeps them all
    assert [(r["instance_id"], r["rank"]) for r in rows] == [("box:0", 0), ("box:0", 1), ("box:0", 2), ("box:1", 0)]
    assert [r["score"] for r in rows[:3]] == pytest.approx([2 / 3, 1 / 3, 0.0])
    assert counts == {"valid": 3, "too_wide": 0, "too_narrow": 0, "not_antipodal": 2, "pad_collision": 0}
    # a method with no pair on the shard (a challenge set that keeps no twin) checks nothing
    none, counts = check_pairs(pairs.slice(0, 0), clouds, {}, {"antipodal_deg": 15.0, "pad_tolerance": 0.0005}, GRIPPER)
    assert none.num_rows == 0 and none.schema.equals(RANKED_PAIRS) and sum(counts.values()) == 0


# --- every decision at its boundary, from both sides, on hand-built clouds -------------------------
# Contact i sits at the origin, contact j on the +x axis, so the closing axis is +x and the width is
# x_j exactly; the expected answers follow from the geometry by hand, not from the code under test.

NARROW = Gripper(max_width=0.1, min_width=0.01, contact_radius=0.01)
R, TOL, DEG = 0.01, 0.0005, 15.0  # pad radius, pad tolerance, antipodal half-angle used below
EPS = 1e-5  # m, a step far above float error and far below any other distance in these clouds


def two_contacts(xj, ni=(-1.0, 0, 0), nj=(1.0, 0, 0), extra=(), gripper=NARROW):
    """(reason, valid) of the pair i = point 0 at the origin, j = point 1 at ``xj``, in a cloud of
    those two and the ``extra`` points (normal +z; they only ever obstruct a pad)."""
    xyz = np.array([(0.0, 0, 0), xj, *extra], float).reshape(-1, 3)
    nrm = np.array([ni, nj, *[(0, 0, 1.0)] * len(extra)], float)
    check = CloudPairCheck(xyz, nrm, gripper, antipodal_deg=DEG, pad_tolerance=TOL)
    i, j = np.array([0]), np.array([1])
    return CHECK_REASONS[check.reasons(i, j)[0]], bool(check.valid_mask(i, j)[0])


def tilted(theta_deg, sign=1.0, plane=1):
    """A unit normal at ``theta_deg`` from ``sign`` * x, tilted towards axis ``plane`` (y or z)."""
    n = np.zeros(3)
    n[0], n[plane] = sign * np.cos(np.deg2rad(theta_deg)), np.sin(np.deg2rad(theta_deg))
    return tuple(n)


def test_max_width_is_inclusive_and_a_hair_beyond_is_too_wide():
    # |(0.1, 0, 0) - 0| is 0.1 exactly in floating point, so "at the limit" is exact
    assert two_contacts((0.1, 0, 0)) == ("valid", True)
    assert two_contacts((0.1 - 1e-4, 0, 0)) == ("valid", True)
    assert two_contacts((0.1 + 1e-4, 0, 0)) == ("too_wide", False)


def test_min_width_is_inclusive_and_a_hair_short_is_too_narrow():
    # min_width 0.01 = the pad radius: the pads' centres stay 2 cm apart, neither obstructs the other
    assert two_contacts((0.01, 0, 0)) == ("valid", True)
    assert two_contacts((0.01 + 1e-4, 0, 0)) == ("valid", True)
    assert two_contacts((0.01 - 1e-4, 0, 0)) == ("too_narrow", False)
    # with the default min_width 0 the same pair is fine
    assert two_contacts((0.01 - 1e-4, 0, 0), gripper=GRIPPER) == ("valid", True)


def test_antipodal_cone_boundary_at_contact_i_alone():
    # n_i tilted theta off -x (in the xy plane): -a . n_i = cos(theta); n_j stays exactly +x
    assert two_contacts((0.05, 0, 0), ni=tilted(DEG - 0.5, -1)) == ("valid", True)
    assert two_contacts((0.05, 0, 0), ni=tilted(DEG + 0.5, -1)) == ("not_antipodal", False)
    assert two_contacts((0.05, 0, 0), ni=tilted(DEG + 0.5, -1, plane=2)) == ("not_antipodal", False)


def test_antipodal_cone_boundary_at_contact_j_alone():
    # n_j tilted theta off +x (in the xz plane): a . n_j = cos(theta); n_i stays exactly -x
    assert two_contacts((0.05, 0, 0), nj=tilted(DEG - 0.5, plane=2)) == ("valid", True)
    assert two_contacts((0.05, 0, 0), nj=tilted(DEG + 0.5, plane=2)) == ("not_antipodal", False)
    assert two_contacts((0.05, 0, 0), nj=tilted(DEG + 0.5, plane=1)) == ("not_antipodal", False)


def test_a_normal_facing_the_other_finger_is_not_antipodal():
    # a normal along the axis but with the wrong sign (the finger would press from inside the
    # object) fails even though |a . n| = 1; at i and at j separately
    assert two_contacts((0.05, 0, 0), ni=(1.0, 0, 0)) == ("not_antipodal", False)
    assert two_contacts((0.05, 0, 0), nj=(-1.0, 0, 0)) == ("not_antipodal", False)


def test_pad_clearance_boundary_at_contact_i_alone():
    # the pad at i has its centre at x_i + r n_i = (-r, 0, 0); an obstacle d off it (along y)
    # clears the pad iff d >= r - tol. It lies > 6 cm from j's pad centre (0.06, 0, 0)
    clear, blocked = (-R, R - TOL + EPS, 0.0), (-R, R - TOL - EPS, 0.0)
    assert two_contacts((0.05, 0, 0), extra=[clear]) == ("valid", True)
    assert two_contacts((0.05, 0, 0), extra=[blocked]) == ("pad_collision", False)


def test_pad_clearance_boundary_at_contact_j_alone():
    # the pad at j has its centre at x_j + r n_j = (0.05 + r, 0, 0); the obstacle is d off it along z
    centre = np.array([0.05, 0, 0]) + R * np.array([1.0, 0, 0])
    clear, blocked = centre + [0, 0, R - TOL + EPS], centre + [0, 0, R - TOL - EPS]
    assert two_contacts((0.05, 0, 0), extra=[clear]) == ("valid", True)
    assert two_contacts((0.05, 0, 0), extra=[blocked]) == ("pad_collision", False)


def test_pad_clearance_follows_a_tilted_normal():
    # the pad centre moves with the normal: n_i 10 deg off -x puts it at r n_i, and an obstacle
    # r - tol - eps from THAT centre blocks it, while the same offset from (-r, 0, 0) would not
    ni = tilted(10.0, -1)
    centre = R * np.array(ni)
    assert two_contacts((0.05, 0, 0), ni=ni, extra=[centre + [0, 0, R - TOL - EPS]]) == ("pad_collision", False)
    assert two_contacts((0.05, 0, 0), ni=ni, extra=[centre + [0, 0, R - TOL + EPS]]) == ("valid", True)


def test_first_failure_is_reported_width_then_antipodality_then_pad():
    off = tilted(30.0, plane=2)  # n_j 30 deg off the axis: not antipodal
    near_i = (-R, R - TOL - 0.001, 0.0)  # obstructs the pad at i
    assert two_contacts((0.12, 0, 0), nj=off) == ("too_wide", False)
    assert two_contacts((0.005, 0, 0), nj=off) == ("too_narrow", False)
    assert two_contacts((0.12, 0, 0), extra=[near_i]) == ("too_wide", False)
    assert two_contacts((0.005, 0, 0), extra=[near_i]) == ("too_narrow", False)
    assert two_contacts((0.05, 0, 0), nj=off, extra=[near_i]) == ("not_antipodal", False)
    assert two_contacts((0.12, 0, 0), nj=off, extra=[near_i]) == ("too_wide", False)


def test_valid_mask_agrees_with_reasons_on_random_pairs():
    # a sparse random cloud whose normals face -x on the left half and +x on the right, jittered:
    # random pairs of it hit all five outcomes, and the two code paths must agree on each
    rng = np.random.default_rng(0)
    xyz = rng.uniform([0, -0.02, -0.02], [0.12, 0.02, 0.02], (30, 3))
    nrm = np.where(xyz[:, :1] < 0.06, [[-1.0, 0, 0]], [[1.0, 0, 0]]) + rng.normal(0, 0.2, (30, 3))
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    check = CloudPairCheck(xyz, nrm, NARROW, antipodal_deg=DEG, pad_tolerance=TOL)
    i, j = rng.integers(0, 30, 2000), rng.integers(0, 30, 2000)
    code = check.reasons(i, j)
    assert (np.bincount(code, minlength=len(CHECK_REASONS)) >= 10).all()
    np.testing.assert_array_equal(check.valid_mask(i, j), code == CHECK_REASONS.index("valid"))
    # valid_mask broadcasts: the full (P, P) table matches pair by pair
    table = check.valid_mask(np.arange(30)[:, None], np.arange(30)[None, :])
    np.testing.assert_array_equal(table[i, j], code == 0)


def test_check_contacts_snaps_off_cloud_points_to_the_nearest_cloud_point():
    # cloud: i at the origin (-x), j0 on the axis (+x, antipodal with i), j1 3 cm beside it (+y)
    xyz = np.array([[0, 0, 0], [0.05, 0, 0], [0.05, 0.03, 0]], float)
    nrm = np.array([[-1.0, 0, 0], [1.0, 0, 0], [0, 1.0, 0]])
    check = CloudPairCheck(xyz, nrm, NARROW, antipodal_deg=DEG, pad_tolerance=TOL)
    p1 = [[-0.003, 0.002, -0.001], [-0.003, 0.002, -0.001], [0.002, 0.0, 0.0]]
    p2 = [[0.053, 0.012, 0.0], [0.053, 0.018, 0.0], [0.053, 0.001, 0.0]]  # nearest: j0, j1, j0
    assert check.nearest(p2).tolist() == [1, 2, 1]
    assert [CHECK_REASONS[c] for c in check.check_contacts(np.array(p1), np.array(p2))] == [
        "valid",
        "not_antipodal",
        "valid",
    ]
    # snapped, a contact 2 mm inside the object and one 3 mm outside answer as the cloud points do
    assert check.check_contacts(np.array(p1[2:]), np.array(p2[2:])).tolist() == check.reasons([0], [1]).tolist()


def test_a_negative_tolerance_demands_clearance_beyond_the_pad_but_ignores_the_touched_point():
    # two points 6 cm apart, normals facing away: each pad centre is r from its own point and
    # 6 cm + r from the other, so a pad fits under any tolerance down to -6 cm
    xyz = np.array([[0.0, 0, 0], [0.06, 0, 0]])
    nrm = np.array([[-1.0, 0, 0], [1.0, 0, 0]])
    assert CloudPairCheck(xyz, nrm, GRIPPER, pad_tolerance=-0.0005).pad_clear.tolist() == [True, True]
    assert CloudPairCheck(xyz, nrm, GRIPPER, pad_tolerance=-0.06 + 1e-4).pad_clear.all()
    assert not CloudPairCheck(xyz, nrm, GRIPPER, pad_tolerance=-0.06 - 1e-4).pad_clear.any()
