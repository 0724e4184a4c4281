import numpy as np
import pytest
import trimesh
from test_grasps_helpers import HANDLE_RADIUS, HEAD_CENTER, HEAD_EXTENTS, box_parts, hammer_parts

from phygrasp.grasps.candidates import CODE, PENDING, antipodal, pads_fit, sample_candidates, tangent_basis, trace_pairs
from phygrasp.grasps.geometry import PartUnion, group_last
from phygrasp.gripper import Gripper
from phygrasp.rng import rng_for


def test_area_uniform_sampling_with_outward_normals():
    ext = np.array([0.3, 0.1, 0.02])  # faces of very different areas
    union = PartUnion(box_parts(ext))
    xyz, nrm, part, _ = union.sample(20000, np.random.default_rng(1))
    # every point on the face its normal names, normals unit and outward
    np.testing.assert_allclose(np.linalg.norm(nrm, axis=1), 1.0)
    axis = np.abs(nrm).argmax(1)
    np.testing.assert_allclose(np.abs(xyz[np.arange(len(xyz)), axis]), ext[axis] / 2, atol=1e-12)
    assert np.all(np.sign(xyz[np.arange(len(xyz)), axis]) == np.sign(nrm[np.arange(len(xyz)), axis]))
    # the share of points per face pair follows area
    areas = np.array([ext[1] * ext[2], ext[0] * ext[2], ext[0] * ext[1]]) * 2
    share = np.bincount(axis, minlength=3) / len(axis)
    np.testing.assert_allclose(share, areas / areas.sum(), atol=0.01)
    assert np.all(part == 0)


def test_inverted_part_gets_outward_normals():
    box = box_parts()[0]
    inverted = trimesh.Trimesh(box.vertices, box.faces[:, ::-1], process=False)
    union = PartUnion([inverted])
    xyz, nrm, _, _ = union.sample(500, np.random.default_rng(0))
    assert np.all(np.einsum("ij,ij->i", xyz, nrm) > 0)


def test_part_weighted_sampling_ignores_area():
    union = PartUnion(hammer_parts())
    _, _, part, _ = union.sample(20000, np.random.default_rng(2), part_weights=[0.2, 0.8])
    assert abs(np.mean(part == 1) - 0.8) < 0.01
    _, _, part, _ = union.sample(2000, np.random.default_rng(2), part_weights=[0.0, 1.0])
    assert np.all(part == 1)
    with pytest.raises(ValueError):
        union.sample(10, np.random.default_rng(2), part_weights=[0.0, 0.0])


def test_group_last():
    groups = np.array([0, 0, 1, 1, 1, 3])
    keys = np.array([1.0, 5.0, 2.0, 9.0, 3.0, 1.0])
    mask = np.array([True, True, True, False, True, True])
    np.testing.assert_array_equal(group_last(groups, keys, mask, 4), [1, 4, -1, 5])


def test_antipodal_uses_each_contacts_friction():
    axis = np.array([[1.0, 0, 0]])
    tilt = np.deg2rad(30)  # p2's normal 30 degrees off the axis
    n2 = np.array([[np.cos(tilt), np.sin(tilt), 0]])
    n1 = np.array([[-1.0, 0, 0]])
    assert antipodal(axis, n1, n2, 0.1, 0.6)[0]  # tan 30 = 0.577 < 0.6
    assert not antipodal(axis, n1, n2, 0.6, 0.5)[0]  # p2's own friction too low
    assert not antipodal(-axis, n1, n2, 0.6, 0.6)[0]  # wrong direction


def test_tangent_basis_orthonormal():
    n = np.random.default_rng(3).normal(size=(100, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    t1, t2 = tangent_basis(n)
    R = np.stack([n, t1, t2], axis=2)
    np.testing.assert_allclose(R.transpose(0, 2, 1) @ R, np.broadcast_to(np.eye(3), R.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(R), 1.0)


def test_box_candidates_hit_the_opposite_face():
    ext = np.array([0.06, 0.04, 0.1])
    union = PartUnion(box_parts(ext))
    c = sample_candidates(union, 400, [0.5], [1.0], Gripper(max_width=0.2), rng_for(0, "t"))
    assert np.all((c.code != CODE["no_exit_hit"]) & (c.code != CODE["bad_exit"]))
    ok = c.code == PENDING
    assert ok.mean() > 0.5
    # p2 lies on the face opposite p1 (parallel box faces), on the ray, with the opposite normal
    np.testing.assert_allclose(c.n2[ok], -c.n1[ok], atol=1e-12)
    np.testing.assert_allclose(c.p2[ok], c.p1[ok] + c.width[ok, None] * c.axis[ok], atol=1e-9)
    axis = np.abs(c.n1[ok]).argmax(1)
    np.testing.assert_allclose(np.abs(c.p2[ok][np.arange(ok.sum()), axis]), ext[axis] / 2, atol=1e-9)
    # the direction lies in p1's friction cone
    assert np.all(-np.einsum("ij,ij->i", c.axis, c.n1) >= 1 / np.sqrt(1 + 0.5**2) - 1e-12)
    # candidates leaving through a side face fail Nguyen's test (or graze it, |n.v| <= 0.02)
    others = c.code[~ok]
    assert (
        np.all(np.isin(others, [CODE["not_antipodal"], CODE["grazing"]]))
        and np.mean(others == CODE["not_antipodal"]) > 0.9
    )


def test_width_limits():
    union = PartUnion(box_parts((0.06, 0.04, 0.1)))
    c = sample_candidates(union, 400, [0.0], [1.0], Gripper(min_width=0.05, max_width=0.08), rng_for(0, "w"))
    # mu = 0: rays along the normal, widths are exactly the box extents 0.06 / 0.04 / 0.1
    width_of = {0.04: CODE["too_narrow"], 0.06: PENDING, 0.1: CODE["too_wide"]}
    for w, code in width_of.items():
        sel = np.isclose(c.width, w)
        assert sel.any() and np.all(c.code[sel] == code)


def test_hammer_union_rules():
    """Rays through the overlap of head (part 0) and handle (part 1): p2 is the far side of the
    union, never an interior face; p1 on a face buried in the other part is an interior contact."""
    union = PartUnion(hammer_parts())
    x0, z0 = HEAD_CENTER[0], HEAD_CENTER[2]
    hx, hz = HEAD_EXTENTS[0] / 2, HEAD_EXTENTS[2] / 2
    p1 = np.array(
        [
            [x0 - 0.01, 0.0, z0 + hz],  # head top, straight down through the buried handle end
            [x0 - hx, 0.0, z0],  # head's -x face where the handle enters it: inside the handle
            [x0 - 0.005, 0.0, z0 + HANDLE_RADIUS],  # handle top inside the head
            [0.10, 0.0, z0 + HANDLE_RADIUS],  # handle top, free
            [0.10, 0.0, z0 + HANDLE_RADIUS],  # same, ray tilted so it exits through the side
        ]
    )
    n1 = np.array([[0, 0, 1.0], [-1.0, 0, 0], [0, 0, 1.0], [0, 0, 1.0], [0, 0, 1.0]])
    v = -n1.copy()
    v[4] = [0.0, 0.6, -0.8]
    c = trace_pairs(union, p1, n1, np.array([0, 0, 1, 1, 1], dtype=np.int16), v, [0.45, 0.4], Gripper(max_width=0.2))
    assert c.code[0] == PENDING and c.part2[0] == 0
    np.testing.assert_allclose(c.p2[0], [x0 - 0.01, 0.0, z0 - hz], atol=1e-9)  # head bottom, not handle bottom
    np.testing.assert_allclose(c.width[0], 2 * hz, atol=1e-9)
    assert c.code[1] == CODE["interior_contact"] and c.code[2] == CODE["interior_contact"]
    assert c.code[3] == PENDING and c.part2[3] == 1
    np.testing.assert_allclose(c.width[3], 2 * HANDLE_RADIUS, atol=1e-3)  # 32-gon, exact at a vertex line
    assert c.code[4] == CODE["not_antipodal"]


def test_sampled_hammer_candidates_are_consistent():
    union = PartUnion(hammer_parts())
    c = sample_candidates(union, 3000, [0.4, 0.4], [0.0, 1.0], Gripper(max_width=0.2), rng_for(1, "h"))
    assert np.all(c.part1 == 1)
    head_face = HEAD_CENTER[0] - HEAD_EXTENTS[0] / 2
    inside = c.p1[:, 0] > head_face + 1e-6
    assert inside.any() and np.all(c.code[inside] == CODE["interior_contact"])
    assert np.all(c.code[c.p1[:, 0] < head_face - 1e-3] != CODE["interior_contact"])
    # every exit is on the union's outer surface: never strictly inside the head box
    ok = c.code == PENDING
    strictly_inside_head = np.all(np.abs(c.p2[ok] - HEAD_CENTER) < HEAD_EXTENTS / 2 - 1e-6, axis=1)
    assert ok.sum() > 100 and not strictly_inside_head.any()


def test_surface_distance_matches_exact_distance_to_a_box():
    union = PartUnion(box_parts(np.array([0.1, 0.1, 0.1])))
    points = np.random.default_rng(3).uniform(-0.1, 0.1, (200, 3))
    outside = np.linalg.norm(np.maximum(np.abs(points) - 0.05, 0.0), axis=1)
    inside = 0.05 - np.abs(points).max(axis=1)
    exact = np.where(outside > 0, outside, inside)
    # dense samples only ever overestimate, and by well under a millimetre at these distances
    assert np.all(union.surface_distance(points) >= exact - 1e-12)
    np.testing.assert_allclose(union.surface_distance(points), exact, atol=4e-4)


def test_a_pad_does_not_fit_next_to_a_wall_of_a_concave_corner():
    # an L: a floor slab and a wall standing on its left end; the pad radius is 1 cm
    floor = trimesh.creation.box([0.1, 0.1, 0.02])
    wall = trimesh.creation.box([0.02, 0.1, 0.1])
    wall.apply_translation([-0.04, 0.0, 0.06])
    union = PartUnion([floor, wall])
    up, down = np.array([[0.0, 0.0, 1.0]]), np.array([[0.0, 0.0, -1.0]])
    r = Gripper().contact_radius

    def fits(x):  # a contact on the floor's top face x from the wall's face (at x = -0.03)
        p1, p2 = np.array([[-0.03 + x, 0.0, 0.01]]), np.array([[-0.03 + x, 0.0, -0.01]])
        return bool(pads_fit(union, p1, up, p2, down, r, 0.0005)[0])

    assert fits(0.015) and fits(0.0105)
    assert not fits(0.009) and not fits(0.005)


def in_plane(angle_deg):
    """The unit vector ``angle_deg`` from +x towards +y."""
    a = np.radians(angle_deg)
    return np.array([[np.cos(a), np.sin(a), 0.0]])


@pytest.mark.parametrize("mu1, mu2", [(0.3, 0.3), (0.3, 0.8), (0.8, 0.3)])
def test_antipodal_at_each_contacts_cone_half_angle(mu1, mu2):
    """Closing axis +x; one contact's inward normal turned atan(mu_i) -+ 1 deg off the axis, the
    other's on it: inside (and only then) contact i's own cone."""
    axis = in_plane(0)
    for delta, inside in ((-1.0, True), (1.0, False)):
        half1, half2 = np.degrees(np.arctan(mu1)) + delta, np.degrees(np.arctan(mu2)) + delta
        # contact 1: inward normal -n1 at half1 from the axis; contact 2: outward normal n2 at half2
        assert antipodal(axis, -in_plane(half1), in_plane(0), mu1, mu2)[0] == inside
        assert antipodal(axis, -in_plane(0), in_plane(half2), mu1, mu2)[0] == inside


def overlapping_boxes():
    """Part 0 spans x in [-0.03, 0.01], part 1 x in [-0.01, 0.03] (16 x 10 cm in y, z): a line
    along +x from part 0's -x face leaves the union through part 1's +x face."""
    a, b = trimesh.creation.box([0.04, 0.16, 0.1]), trimesh.creation.box([0.04, 0.16, 0.1])
    a.apply_translation([-0.01, 0.0, 0.0])
    b.apply_translation([0.01, 0.0, 0.0])
    return PartUnion([a, b])


@pytest.mark.parametrize("outside", [1, 2])
def test_not_antipodal_at_each_contacts_own_part_friction(outside):
    """p1 on part 0's -x face, p2 on part 1's +x face (parallel faces, so the closing axis is
    th off both normals). The contact ``outside`` is on the slippery part (mu 0.3, cone 16.7 deg),
    the other on mu 0.8 (38.7 deg): th = 16.7 -+ 1 deg is a pair, then not_antipodal."""
    friction = [0.3, 0.8] if outside == 1 else [0.8, 0.3]
    half = np.degrees(np.arctan(0.3))
    union, grip = overlapping_boxes(), Gripper(max_width=0.2)
    p1, n1 = np.array([[-0.03, 0.0, 0.0]]), np.array([[-1.0, 0.0, 0.0]])
    codes = [
        trace_pairs(union, p1, n1, np.zeros(1, np.int16), in_plane(half + delta), friction, grip).code[0]
        for delta in (-1.0, 1.0)
    ]
    assert codes == [PENDING, CODE["not_antipodal"]]


@pytest.mark.parametrize("tilt", [0.0, 20.0])
def test_width_limits_from_both_sides(tilt):
    """A closing axis th off the normal of a 6 cm box's parallel faces spans w = 0.06 / cos th
    (th = 20 deg < atan 0.5): max_width 2 % above w is a pair and 2 % below too_wide; min_width
    2 % below w is a pair and 2 % above too_narrow."""
    union = PartUnion(box_parts((0.06, 0.16, 0.1)))
    w = 0.06 / np.cos(np.radians(tilt))
    p1, n1 = np.array([[-0.03, 0.0, 0.0]]), np.array([[-1.0, 0.0, 0.0]])

    def code(**limits):
        c = trace_pairs(union, p1, n1, np.zeros(1, np.int16), in_plane(tilt), [0.5], Gripper(**limits))
        np.testing.assert_allclose(c.width, w, rtol=1e-12)
        return c.code[0]

    assert code(max_width=1.02 * w) == PENDING and code(max_width=0.98 * w) == CODE["too_wide"]
    assert code(min_width=0.98 * w) == PENDING and code(min_width=1.02 * w, max_width=2 * w) == CODE["too_narrow"]


@pytest.mark.parametrize("pad", [1, 2])
def test_pad_collision_at_the_clearance_from_both_sides(pad):
    """The L of the concave-corner test, grasped through its 2 cm floor slab, the top contact
    (pad 1: p1 closing down; pad 2: p2, closing up) d from the wall. Its pad's centre is r = 1 cm
    above the floor and d from the wall: it fits when d >= r - tolerance = 9.5 mm. Sampled surface
    distances only overestimate (by ~0.01 mm here), so 9.8 mm fits and 9.2 mm collides."""
    floor = trimesh.creation.box([0.1, 0.1, 0.02])
    wall = trimesh.creation.box([0.02, 0.1, 0.1])
    wall.apply_translation([-0.04, 0.0, 0.06])
    union = PartUnion([floor, wall])
    grip, tolerance = Gripper(), 0.0005
    clearance = grip.contact_radius - tolerance
    z1, n1 = (0.01, [[0.0, 0.0, 1.0]]) if pad == 1 else (-0.01, [[0.0, 0.0, -1.0]])
    codes = []
    for d in (clearance + 0.0003, clearance - 0.0003):
        p1 = np.array([[-0.03 + d, 0.0, z1]])
        c = trace_pairs(union, p1, np.array(n1), np.zeros(1, np.int16), -np.array(n1), [0.5, 0.5], grip, tolerance)
        codes.append(c.code[0])
    assert codes == [PENDING, CODE["pad_collision"]]
