"""The acceptance cases of issue 3 on real meshes, through ray tracing and the force check:
cube face-centre grasps, glass versus steel, the steel-headed hammer, and degenerate rays."""

import numpy as np
import pytest
import trimesh
from test_grasps_helpers import HEAD_CENTER, hammer_parts, soft_finger_gamma

from phygrasp.grasps.candidates import CODE, PENDING, sample_candidates, trace_pairs
from phygrasp.grasps.forces import ForceChecker, disturbance_gravities
from phygrasp.grasps.geometry import PartUnion
from phygrasp.gripper import Gripper
from phygrasp.rng import rng_for
from phygrasp.schemas import GRASP_REASONS

G0 = 9.81
# the materials table's values (friction, density kg/m^3, max normal force 10^fragility N)
WOOD, GLASS, STEEL = (0.40, 700.0, 1e3), (0.50, 2500.0, 10.0), (0.45, 7850.0, 1e5)
CUBE = 0.05


def grasp(union, p1, n1, v, parts_mu, parts_fmax, mass, com, gripper=Gripper(), tilt=10.0, **kw):
    """Trace one closing direction from p1 and force-check it: (reason, least squeeze s*)."""
    c = trace_pairs(
        union,
        np.atleast_2d(p1).astype(float),
        np.atleast_2d(n1).astype(float),
        np.zeros(1, np.int16) if union.n_parts == 1 else kw.pop("part1"),
        np.atleast_2d(v) / np.linalg.norm(v),
        parts_mu,
        gripper,
    )
    if c.code[0] != PENDING:
        return GRASP_REASONS[c.code[0]], np.nan
    parts = np.array([[c.part1[0], c.part2[0]]])
    mu, fmax = np.asarray(parts_mu)[parts], np.asarray(parts_fmax)[parts]
    r = ForceChecker(gripper, disturbance_gravities(G0, tilt), **kw).check(
        c.p1, c.n1, c.p2, c.n2, c.axis, mu, fmax, mass, com
    )
    return GRASP_REASONS[r.code[0]], r.squeeze[0]


def cube(material, gripper=Gripper(), v=(1.0, 0.0, 0.0), mu=None):
    """The 5 cm cube grasped at the centre of its -x face along ``v``."""
    f, rho, fmax = material
    union = PartUnion([trimesh.creation.box(extents=[CUBE] * 3)])
    return grasp(
        union,
        [-CUBE / 2, 0, 0],
        [-1.0, 0, 0],
        v,
        [f if mu is None else mu],
        [fmax],
        rho * CUBE**3,
        np.zeros(3),
        gripper,
    )


def test_cube_through_opposite_face_centres():
    code, s = cube(WOOD)
    assert code == "feasible"
    m = WOOD[1] * CUBE**3  # gravity tilted 10 degrees along the axis is the worst wrench (force-model.md §6)
    np.testing.assert_allclose(
        s, m * G0 * (np.cos(np.radians(10)) / (2 * WOOD[0]) + np.sin(np.radians(10)) / 2), rtol=1e-6
    )
    tilted = (np.cos(np.radians(15)), 0.0, np.sin(np.radians(15)))  # 15 deg < atan(0.4) = 21.8 deg
    assert cube(WOOD, v=tilted)[0] == "feasible"
    # mu -> 0.05 (friction angle 2.9 deg): the tilted axis leaves the cone; straight through, the
    # same friction cannot carry a steel cube at 20 N (s* = m g / (2 mu) = 96 N)
    assert cube(WOOD, v=tilted, mu=0.05)[0] == "not_antipodal"
    assert cube(STEEL, mu=0.05)[0] == "grip_force_exceeded"


def test_glass_is_crushed_where_steel_holds():
    """At the gripper's 20 N squeeze each finger presses >= 20 N on the part: a 10 N glass cube is
    rejected for fragility, the same cube in steel (3x heavier) is held; a gentle 8 N gripper
    holds the glass, since 8 N plus the shake's extra push stays under 10 N."""
    assert cube(GLASS)[0] == "fragility_exceeded"
    assert cube(STEEL)[0] == "feasible"
    assert cube(GLASS, gripper=Gripper(grip_force=8.0))[0] == "feasible"


def hammer():
    parts = hammer_parts()
    union = PartUnion(parts)
    vol = np.array([p.volume for p in parts])
    mass_parts = np.array([STEEL[1], WOOD[1]]) * vol
    com = (mass_parts[:, None] * np.array([p.center_mass for p in parts])).sum(0) / mass_parts.sum()
    return union, mass_parts.sum(), com


def side_grasp(union, x, part, mass, com, gripper, tilt=10.0, z=0.0205, fmax=(STEEL[2], WOOD[2])):
    """Close along +y at (x, z): p1 is the first surface hit coming from -y."""
    hits = union.cast(np.array([[x, 0.0, z]]), np.array([[0.0, 1.0, 0.0]]))
    first = np.argmin(hits.t)
    assert hits.part[first] == part
    return grasp(
        union,
        hits.location[first],
        hits.normal[first],
        -hits.normal[first],
        [STEEL[0], WOOD[0]],
        list(fmax),
        mass,
        com,
        gripper,
        tilt,
        part1=np.array([part], np.int16),
    )


def test_hammer_handle_far_from_the_head_fails_on_torque():
    """A 0.64 kg hammer (steel head, wooden handle), 20 N grip: side grasps of the handle far
    from the COM cannot hold the moment about the closing axis, which only the pads' torsion
    resists (s* = m g d / (2 gamma), linear in the distance d); grasps near the head pass."""
    union, mass, com = hammer()
    assert com[0] == pytest.approx(0.2347, abs=5e-4)  # just outside the head's -x face
    grip = Gripper(grip_force=20.0)
    far = [0.05, 0.10, 0.15, 0.20]
    for x in far:
        assert side_grasp(union, x, 1, mass, com, grip)[0] == "grip_force_exceeded"
    assert side_grasp(union, com[0] - 0.01, 1, mass, com, grip)[0] == "feasible"  # handle, 1 cm from the COM
    assert side_grasp(union, HEAD_CENTER[0], 0, mass, com, grip)[0] == "feasible"  # across the head
    # the failure is the torque: with gravity alone, an unlimited gripper and unbreakable parts, s* grows as m g d / (2 gamma)
    strong = Gripper(grip_force=1e4, max_force=1e4)
    gamma = soft_finger_gamma(WOOD[0], strong.contact_radius)
    s = np.array([side_grasp(union, x, 1, mass, com, strong, tilt=0.0, fmax=(1e9, 1e9))[1] for x in far])
    np.testing.assert_allclose(s, mass * G0 * (com[0] - np.array(far)) / (2 * gamma), rtol=0.03)
    assert np.all(s > 20.0) and np.all(np.diff(s) < 0)


def test_degenerate_rays_get_reasons():
    ext = np.array([0.06, 0.04, 0.1])
    box = trimesh.creation.box(extents=ext)
    union = PartUnion([box])
    grip = Gripper(max_width=0.2)
    p1 = np.array(
        [
            [-0.03, 0.0, 0.0499],  # nearly along the top face: leaves through it at 0.6 deg -> grazing
            [-0.03, 0.0, 0.0],  # along -n1 through its own face at t = 0 (a self-hit) -> a valid pair
            [0.3, 0.3, 0.3],  # off the object, pointing away: nothing ahead
            [-0.03, 0.0, 0.05],  # on an edge, along the top face
            [-0.03, 0.02, 0.05],  # on a corner
        ]
    )
    n1 = np.tile([-1.0, 0.0, 0.0], (len(p1), 1))
    v = np.array([[1.0, 0.0, 0.01], [1.0, 0, 0], [1.0, 0, 0], [1.0, 0, 0], [1.0, 0, 0]])
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    c = trace_pairs(union, p1, n1, np.zeros(len(p1), np.int16), v, [0.5], grip)
    assert c.code[0] == CODE["grazing"]
    assert c.code[1] == PENDING and c.width[1] == pytest.approx(0.06) and c.p2[1, 0] == pytest.approx(0.03)
    assert c.code[2] == CODE["no_exit_hit"]
    assert np.all((c.code == PENDING) <= (c.width > 1e-3))  # never p2 = p1
    # an open mesh: a second box without its far face is entered and never left -> bad_exit
    second = trimesh.creation.box(extents=ext)
    second.apply_translation([0.1, 0, 0])
    keep = ~np.isclose(second.triangles_center[:, 0], 0.13)
    opened = trimesh.Trimesh(second.vertices, second.faces[keep], process=False)
    c = trace_pairs(PartUnion([box, opened]), p1[1:2], n1[1:2], np.zeros(1, np.int16), v[1:2], [0.5, 0.5], grip)
    assert c.code[0] == CODE["bad_exit"]


@pytest.mark.parametrize("slope, reason", [(0.015, "grazing"), (0.025, "not_antipodal")])
def test_the_grazing_limit_is_a_cosine_of_0_02_from_both_sides(slope, reason):
    """A ray from the left face just under the top face leaves through the top face with
    |n . v| = slope / sqrt(1 + slope^2): at 0.015 (<= 0.02, the documented limit) it is grazing; at
    0.025 it is a real exit, and the pair (left face, top face) is then refused by the friction cone."""
    box = trimesh.creation.box(extents=[0.06, 0.04, 0.1])
    v = np.array([[1.0, 0.0, slope]]) / np.hypot(1.0, slope)
    c = trace_pairs(
        PartUnion([box]),
        np.array([[-0.03, 0.0, 0.0499]]),
        np.array([[-1.0, 0, 0]]),
        np.zeros(1, np.int16),
        v,
        [0.5],
        Gripper(max_width=0.2),
    )
    assert GRASP_REASONS[c.code[0]] == reason


def test_inverted_normals_give_the_same_candidates():
    """A part with inverted winding gets outward normals, so the same rays give the same pairs."""
    box = trimesh.creation.box(extents=(0.06, 0.04, 0.1))
    inverted = trimesh.Trimesh(box.vertices, box.faces[:, ::-1], process=False)
    assert inverted.volume < 0
    union, flipped = PartUnion([box]), PartUnion([inverted])
    np.testing.assert_allclose(flipped.face_normals, union.face_normals, atol=1e-12)
    a = sample_candidates(union, 500, [0.5], [1.0], Gripper(), rng_for(0, "inv"))
    b = trace_pairs(flipped, a.p1, a.n1, a.part1, a.axis, [0.5], Gripper())
    np.testing.assert_array_equal(a.code, b.code)
    ok = a.code == PENDING
    assert ok.mean() > 0.5
    np.testing.assert_allclose(a.p2[ok], b.p2[ok], atol=1e-12)
    np.testing.assert_allclose(a.n2[ok], b.n2[ok], atol=1e-12)
