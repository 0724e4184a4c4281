"""The PyBullet harness: friction and torsion as the analytical model has them, mass properties equal
to the instance's, the trial protocol's outcomes, determinism, and the decomposition cache."""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest
import trimesh
from test_grasps_helpers import soft_finger_gamma

from phygrasp.gripper import Gripper
from phygrasp.materials import combine_mass_properties
from phygrasp.schemas import TRIAL_REASONS
from phygrasp.simulation import decomposition, simulate_pairs
from phygrasp.simulation.decomposition import convex_parts
from phygrasp.simulation.scene import body_mass_properties, build_object, part_inertials

G = 9.81


def instance_for(parts, density, mu, max_force, object_id="obj"):
    """An instance row for ``parts`` with per-part density / friction / force limit (lists or scalars)."""
    n = len(parts)
    density, mu, max_force = (np.broadcast_to(np.asarray(v, float), (n,)) for v in (density, mu, max_force))
    masses = density * np.array([m.volume for m in parts])
    total, com, inertia = combine_mass_properties(
        masses,
        np.stack([m.center_mass for m in parts]),
        np.stack([m.moment_inertia * d for m, d in zip(parts, density)]),
    )
    return {
        "object_id": object_id,
        "instance_id": f"{object_id}:0",
        "part_friction": mu.tolist(),
        "part_max_force": max_force.tolist(),
        "part_mass": masses.tolist(),
        "mass": total,
        "com": com.tolist(),
        "inertia": inertia.ravel().tolist(),
    }


def box(extents, centre=(0, 0, 0)):
    mesh = trimesh.creation.box(extents)
    mesh.apply_translation(centre)
    return mesh


def pair(x_half, y=0.0, z=0.0):
    """Contacts on opposite x faces at (y, z), as an (1, 2, 3) array."""
    return np.array([[[-x_half, y, z], [x_half, y, z]]])


@pytest.fixture
def cube():
    return [box([0.05, 0.05, 0.05])]  # 5 cm, 0.125 kg at 1000 kg/m^3


def run(parts, inst, pairs, tmp_path, gripper=Gripper(), **cfg):
    return simulate_pairs(parts, inst, pairs, gripper, cfg, tmp_path)


# --- friction and torsion: the contact model the analytical labeller assumes ------------------------


def slide_distance(tmp_path, mu, tan_ratio, direction):
    """How far a block at friction ``mu`` slides in 1 s on a ground of friction 1 under gravity
    tilted so that tan(theta) = tan_ratio * mu, along ``direction`` (horizontal unit vector)."""
    parts = [box([0.04, 0.04, 0.02])]
    inst = instance_for(parts, 1000, mu, np.inf)
    files = convex_parts(parts, "block", tmp_path, {})
    client = pb.connect(pb.DIRECT)
    try:
        pb.setPhysicsEngineParameter(fixedTimeStep=1 / 240, numSolverIterations=150, physicsClientId=client)
        ground = pb.createMultiBody(
            0,
            pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[1, 1, 0.05], physicsClientId=client),
            -1,
            [0, 0, -0.061],
            physicsClientId=client,
        )
        pb.changeDynamics(ground, -1, lateralFriction=1.0, physicsClientId=client)
        obj = build_object(client, files, part_inertials(parts, inst), inst["part_friction"])
        pb.setGravity(0, 0, -G, physicsClientId=client)
        for _ in range(60):  # rest on the ground first
            pb.stepSimulation(physicsClientId=client)
        start = np.array(pb.getBasePositionAndOrientation(obj.body, physicsClientId=client)[0])
        theta = np.arctan(tan_ratio * mu)
        pb.setGravity(*(G * np.sin(theta) * np.asarray(direction)), -G * np.cos(theta), physicsClientId=client)
        for _ in range(240):
            pb.stepSimulation(physicsClientId=client)
        end = np.array(pb.getBasePositionAndOrientation(obj.body, physicsClientId=client)[0])
    finally:
        pb.disconnect(client)
    return float(np.linalg.norm((end - start)[:2]))


@pytest.mark.parametrize("mu", [0.2, 0.6])
@pytest.mark.parametrize("direction", [(1.0, 0.0), (0.6, 0.8)])
def test_effective_friction_is_the_parts_mu(tmp_path, mu, direction):
    """Bullet multiplies frictions: a part of mu on a surface of 1.0 slips exactly at tan(theta) = mu,
    whatever the slope direction (a cone, not a pyramid)."""
    assert slide_distance(tmp_path, mu, 0.9, direction) < 1e-3
    assert slide_distance(tmp_path, mu, 1.1, direction) > 0.05


def test_torsion_matches_soft_finger_model(tmp_path):
    """A horizontal bar pinched off its COM: gravity twists it about the pair axis with m g d, which
    only the pads' torsional friction 2 * gamma * F resists (gamma: the soft-finger literature's)."""
    parts = [box([0.05, 0.2, 0.05])]
    inst = instance_for(parts, 2000, 0.5, np.inf)  # 1 kg; translation holds easily (2 mu F = 20 N)
    gripper = Gripper(grip_force=20.0, contact_radius=0.01)
    d_star = 2 * soft_finger_gamma(0.5, gripper.contact_radius) * gripper.grip_force / (inst["mass"] * G)
    held = run(parts, inst, pair(0.025, y=0.7 * d_star), tmp_path, gripper)[0]
    twisted = run(parts, inst, pair(0.025, y=1.4 * d_star), tmp_path, gripper)[0]
    assert held["reason"] == "success", held
    assert twisted["reason"] == "slipped", twisted


# --- mass properties ---------------------------------------------------------------------------------


def two_part_object():
    head = box([0.04, 0.04, 0.04], centre=(0.0, 0.1, 0.02))
    handle = trimesh.creation.cylinder(radius=0.01, height=0.15)
    handle.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    handle.apply_translation([0.0, 0.0, 0.02])
    return [handle, head]


@pytest.mark.parametrize("com_shift, inertia_extra", [(0, 0), (0.003, 0), (0, 0.08)])
def test_body_mass_com_inertia_equal_the_instance(tmp_path, com_shift, inertia_extra):
    """Also for instances whose COM or inertia differ from what the meshes give (e.g. a part's
    hull used as its volume upstream): the body then carries the instance's values, not the meshes'."""
    parts = two_part_object()
    inst = instance_for(parts, [700.0, 7800.0], [0.5, 0.4], np.inf)
    inst["com"] = (np.asarray(inst["com"]) + com_shift).tolist()
    inertia = np.reshape(inst["inertia"], (3, 3))
    inst["inertia"] = (inertia + inertia_extra * np.diag(np.diag(inertia)[[1, 2, 0]])).ravel().tolist()
    files = convex_parts(parts, "hammer", tmp_path, {})
    client = pb.connect(pb.DIRECT)
    try:
        obj = build_object(client, files, part_inertials(parts, inst), inst["part_friction"])
        mass, com, inertia = body_mass_properties(client, obj)
        friction = [pb.getDynamicsInfo(obj.body, link, physicsClientId=client)[1] for link in obj.links]
    finally:
        pb.disconnect(client)
    assert mass == pytest.approx(inst["mass"], rel=1e-9)
    np.testing.assert_allclose(com, inst["com"], atol=1e-9)
    np.testing.assert_allclose(inertia, np.reshape(inst["inertia"], (3, 3)), rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(friction, inst["part_friction"])


def test_heavy_head_shifts_the_com_towards_it():
    parts = two_part_object()
    steel = part_inertials(parts, instance_for(parts, [700.0, 7800.0], 0.5, np.inf))
    wood = part_inertials(parts, instance_for(parts, [700.0, 700.0], 0.5, np.inf))
    assert steel.mass @ steel.com[:, 1] / steel.mass.sum() > wood.mass @ wood.com[:, 1] / wood.mass.sum() + 0.02


# --- the trial protocol ------------------------------------------------------------------------------


def test_high_friction_box_through_centre_is_held_and_lifted(tmp_path, cube):
    result = run(cube, instance_for(cube, 1000, 0.8, np.inf), pair(0.025), tmp_path)[0]
    assert result["success"] and result["reason"] == "success"
    assert result["lift_height"] == pytest.approx(0.1, abs=0.005)
    assert result["max_force_per_part"][0] == pytest.approx(Gripper().grip_force, rel=0.05)
    assert set(result) == {"success", "reason", "max_force_per_part", "lift_height", "grip_force", "duration_s"}
    assert result["grip_force"] == Gripper().grip_force


def test_slippery_box_slips(tmp_path, cube):
    """0.125 kg needs mu >= m g / (2 F) = 0.031 at F = 20 N: 0.02 slips, 0.045 holds."""
    slippery = run(cube, instance_for(cube, 1000, 0.02, np.inf), pair(0.025), tmp_path)[0]
    assert not slippery["success"] and slippery["reason"] == "slipped"
    assert slippery["lift_height"] < 0.05
    assert run(cube, instance_for(cube, 1000, 0.045, np.inf), pair(0.025), tmp_path)[0]["success"]


def test_glass_squeezed_too_hard_breaks(tmp_path, cube):
    strong = Gripper(grip_force=40.0)
    glass = run(cube, instance_for(cube, 2500, 0.6, 10.0), pair(0.025), tmp_path, strong)[0]
    assert glass["reason"] == "broke" and not glass["success"]
    assert glass["max_force_per_part"][0] > 10.0
    assert run(cube, instance_for(cube, 2500, 0.6, 100.0), pair(0.025), tmp_path, strong)[0]["success"]


def test_fragility_is_checked_per_part(tmp_path):
    """Pinching a sturdy part next to a fragile one does not break the fragile one."""
    parts = [box([0.05, 0.05, 0.05]), box([0.05, 0.05, 0.03], centre=(0, 0, 0.04))]
    inst = instance_for(parts, 500, 0.8, [100.0, 5.0])
    low, high = run(parts, inst, np.concatenate([pair(0.025), pair(0.025, z=0.04)]), tmp_path)
    assert low["success"], low
    assert high["reason"] == "broke" and high["max_force_per_part"][1] > 5.0


def test_refusals(tmp_path, cube):
    inst = instance_for(cube, 1000, 0.8, np.inf)
    gripper = Gripper(max_width=0.04, min_width=0.01)
    wide, narrow = run(cube, inst, np.concatenate([pair(0.025), pair(0.004)]), tmp_path, gripper)
    assert wide["reason"] == "too_wide" and narrow["reason"] == "too_narrow"
    assert wide["max_force_per_part"] == [0.0] and wide["lift_height"] == 0.0
    inside = run(cube, inst, pair(0.01), tmp_path)[0]  # pads would start inside the cube
    assert inside["reason"] == "collision_on_approach"
    assert all(r in TRIAL_REASONS for r in (wide["reason"], narrow["reason"], inside["reason"]))


def test_shake_makes_a_marginal_grasp_fail(tmp_path, cube):
    inst = instance_for(cube, 1000, 0.036, np.inf)  # 16% above the static threshold 0.031
    assert run(cube, inst, pair(0.025), tmp_path)[0]["success"]
    shaken = run(cube, inst, pair(0.025), tmp_path, shake_time=1.0, shake_amplitude=0.02, shake_frequency=3.0)[0]
    assert shaken["reason"] == "slipped"  # peak acceleration 7 m/s^2 on top of g


def test_same_trial_twice_is_identical(tmp_path):
    parts = two_part_object()
    inst = instance_for(parts, [700.0, 7800.0], 0.5, np.inf)
    pairs = np.array([[[-0.01, 0.05, 0.02], [0.01, 0.05, 0.02]], [[-0.02, 0.1, 0.02], [0.02, 0.1, 0.02]]])
    first = run(parts, inst, pairs, tmp_path)
    again = run(parts, inst, pairs[::-1], tmp_path)[::-1]  # other order, other preceding trial
    for a, b in zip(first, again):
        a.pop("duration_s"), b.pop("duration_s")
        assert a == b


def test_stop_after_success_checks_only_the_approach_of_the_pairs_after_the_first_success(tmp_path):
    parts = [box([0.05, 0.05, 0.05]), box([0.05, 0.05, 0.03], centre=(0, 0, 0.04))]
    inst = instance_for(parts, 500, 0.8, [100.0, 5.0])
    fragile, sturdy, inside = pair(0.025, z=0.04), pair(0.025), pair(0.01)  # broke, held, collides
    pairs = np.concatenate([fragile, sturdy, fragile, inside, sturdy])
    full = simulate_pairs(parts, inst, pairs, Gripper(), {}, tmp_path)
    stopped = simulate_pairs(parts, inst, pairs, Gripper(), {}, tmp_path, stop_after_success=True)
    assert [r["reason"] for r in full] == ["broke", "success", "broke", "collision_on_approach", "success"]
    for a, b in zip(full[:2], stopped[:2]):  # up to the first success: the same trials
        a, b = dict(a), dict(b)
        a.pop("duration_s"), b.pop("duration_s")
        assert a == b
    assert [r["reason"] for r in stopped[2:]] == ["after_success", "collision_on_approach", "after_success"]
    assert not any(r["success"] for r in stopped[2:]) and "after_success" in TRIAL_REASONS
    assert all(r["lift_height"] == 0.0 and r["max_force_per_part"] == [0.0, 0.0] for r in stopped[2:])


def test_each_pair_closes_at_the_force_its_method_sets(tmp_path, cube):
    """A 0.25 kg cube at mu 0.1 needs F >= m g / (2 mu) = 12.3 N, and a 30 N part breaks above 30 N:
    per pair, 8 N slips, 20 N holds, 45 N breaks it; 500 N is tried at the hand's 70 N (broke,
    recorded as 70); the gripper's own force for every pair gives the same trials as that force
    set per pair."""
    inst = instance_for(cube, 2000, 0.1, 30.0)
    pairs = np.concatenate([pair(0.025)] * 4)
    results = simulate_pairs(cube, inst, pairs, Gripper(), {}, tmp_path, forces=[8.0, 20.0, 45.0, 500.0])
    assert [r["reason"] for r in results] == ["slipped", "success", "broke", "broke"]
    assert [r["grip_force"] for r in results] == [8.0, 20.0, 45.0, 70.0]
    assert results[1]["max_force_per_part"][0] == pytest.approx(20.0, rel=0.05)
    default = simulate_pairs(cube, inst, pairs[:2], Gripper(), {}, tmp_path)
    same = simulate_pairs(cube, inst, pairs[:2], Gripper(), {}, tmp_path, forces=[20.0, 20.0])
    for a, b in zip(default, same):
        a.pop("duration_s"), b.pop("duration_s")
        assert a == b


@pytest.mark.parametrize("forces", [[20.0], [20.0, np.nan], [20.0, 0.0], [20.0, -5.0]])
def test_a_force_per_pair_must_be_finite_and_positive(tmp_path, cube, forces):
    inst = instance_for(cube, 1000, 0.8, np.inf)
    with pytest.raises(ValueError, match="obj:0: need one finite, positive grip force per pair"):
        simulate_pairs(cube, inst, np.concatenate([pair(0.025)] * 2), Gripper(), {}, tmp_path, forces=forces)


# --- the outcome rules at their boundaries, each from both sides --------------------------------------
# Every threshold is set against a value worked out here, not read back from a trial.


def test_width_refusal_is_exactly_the_gripper_range(tmp_path, cube):
    """A pair exactly max_width or min_width wide is simulated (and held); 1 mm / 0.5 mm beyond is refused."""
    plate = [box([0.02, 0.05, 0.05])]
    cube_pairs, plate_pairs = np.concatenate([pair(0.025), pair(0.0255)]), np.concatenate([pair(0.01), pair(0.0095)])
    # widths 0.05 (the pads start touching: no clearance is left) and 0.051; 0.02 and 0.019
    at_max, wide = run(cube, instance_for(cube, 1000, 0.8, np.inf), cube_pairs, tmp_path, Gripper(max_width=0.05))
    at_min, narrow = run(plate, instance_for(plate, 1000, 0.8, np.inf), plate_pairs, tmp_path, Gripper(min_width=0.02))
    assert at_max["reason"] == "success" and at_min["reason"] == "success", (at_max, at_min)
    assert wide["reason"] == "too_wide" and narrow["reason"] == "too_narrow"


def approach(parts, inst, pairs, tmp_path, gripper=Gripper(), **cfg):
    """Each pair's approach check alone (``run_trial`` with ``approach_only``: nothing is stepped)."""
    from phygrasp.simulation.trial import options, run_trial

    files, inertials = convex_parts(parts, inst["object_id"], tmp_path, {}), part_inertials(parts, inst)
    client = pb.connect(pb.DIRECT)
    try:
        return [
            run_trial(client, files, inertials, inst, p[0], p[1], gripper, options(cfg), approach_only=True)["reason"]
            for p in pairs
        ]
    finally:
        pb.disconnect(client)


def test_approach_collision_is_a_pad_overlap_beyond_the_tolerance(tmp_path, cube):
    """Contacts 5 mm inside the cube's faces: pads backed off ``clearance`` c overlap it by 5 mm - c."""
    inst = instance_for(cube, 1000, 0.8, np.inf)
    for clearance, tolerance, reason in [
        (0.003, 0.0015, "collision_on_approach"),  # 2 mm overlap, 1.5 mm tolerated
        (0.003, 0.0025, "after_success"),  # 2 mm overlap, 2.5 mm tolerated
        (0.007, 0.0, "after_success"),  # the same pair, pads 2 mm clear
    ]:
        got = approach(cube, inst, pair(0.02), tmp_path, clearance=clearance, approach_tolerance=tolerance)
        assert got == [reason], (clearance, tolerance)


@pytest.mark.xfail(
    strict=True,
    reason="trial.py reads the hull margin as getDynamicsInfo(base)[11], which is 0.0 once the base part's "
    "inertial frame is off the object frame (PyBullet wraps the hull in a compound), while the hull's 1 mm margin "
    "is still in getClosestPoints' distances: touching pads read as a 1 mm overlap",
)
def test_touching_pads_are_clear_whatever_the_parts_inertial_frame(tmp_path):
    """Pads that start exactly on the faces overlap nothing, also on a box whose principal axes are
    not the object frame's (the cube's are, see the approach test above)."""
    slab = [box([0.05, 0.02, 0.05])]  # Ixx = Izz: principal axes permuted
    assert part_inertials(slab, instance_for(slab, 1000, 0.8, np.inf)).axes[0].tolist() != np.eye(3).tolist()
    reasons = approach(slab, instance_for(slab, 1000, 0.8, np.inf), pair(0.025), tmp_path, clearance=0.0)
    assert reasons == ["after_success"]


def test_a_part_breaks_when_one_pad_pushes_it_beyond_its_limit(tmp_path):
    """Once closed each pad pushes with about the grip force F: a part rated 0.8 F breaks, one rated
    1.25 F holds, whichever of the two parts is the fragile one."""
    parts = [box([0.05, 0.05, 0.05]), box([0.05, 0.05, 0.03], centre=(0, 0, 0.04))]
    f = Gripper().grip_force
    pairs = np.concatenate([pair(0.025), pair(0.025, z=0.04)])
    for limits, reasons in [([0.8 * f, 1.25 * f], ["broke", "success"]), ([1.25 * f, 0.8 * f], ["success", "broke"])]:
        results = run(parts, instance_for(parts, 500, 0.8, limits), pairs, tmp_path)
        assert [r["reason"] for r in results] == reasons, (limits, results)


def test_friction_needed_to_hold_a_box_is_m_g_over_2f(tmp_path, cube):
    """A 0.25 kg cube at F = 10 N needs mu >= m g / (2 F) = 0.123: 1.2x that holds, 0.8x slips."""
    gripper = Gripper(grip_force=10.0)
    mass = instance_for(cube, 2000, 0.5, np.inf)["mass"]
    mu_star = mass * G / (2 * gripper.grip_force)
    held = run(cube, instance_for(cube, 2000, 1.2 * mu_star, np.inf), pair(0.025), tmp_path, gripper)[0]
    dropped = run(cube, instance_for(cube, 2000, 0.8 * mu_star, np.inf), pair(0.025), tmp_path, gripper)[0]
    assert held["reason"] == "success", held
    assert dropped["reason"] == "slipped", dropped


def test_slip_and_rotation_thresholds_are_the_configured_ones(tmp_path):
    """The bar of the torsion test pinched k = 1.4 times d* off its COM swings about the pair axis
    against the pads' torsional friction tau = m g d* and stops where its energy is spent,
    m g d sin(theta) = tau theta: theta* = 78.6 deg, its COM moved 2 d sin(theta*/2) = 24 mm in the
    palm frame. A threshold 1.4x (+20 deg) above that is not reached, one 0.7x (-20 deg) below is."""
    from scipy.optimize import brentq

    parts = [box([0.05, 0.2, 0.05])]
    inst = instance_for(parts, 2000, 0.5, np.inf)
    gripper = Gripper(grip_force=20.0, contact_radius=0.01)
    d_star = 2 * soft_finger_gamma(0.5, gripper.contact_radius) * gripper.grip_force / (inst["mass"] * G)
    k = 1.4
    theta = brentq(lambda t: np.sin(t) - t / k, 0.5, np.pi)
    turn, slip = np.degrees(theta), 2 * k * d_star * np.sin(theta / 2)
    assert turn == pytest.approx(78.6, abs=0.1) and slip == pytest.approx(0.024, abs=0.0005)
    grasp = pair(0.025, y=k * d_star)
    for max_slip, max_turn, reason in [
        (1.4 * slip, turn + 20, "success"),
        (0.7 * slip, turn + 20, "slipped"),
        (1.4 * slip, turn - 20, "slipped"),
    ]:
        result = run(parts, inst, grasp, tmp_path, gripper, max_slip=max_slip, max_rotation_deg=max_turn)[0]
        assert result["reason"] == reason, (max_slip, max_turn, result)


# --- convex decomposition -------------------------------------------------------------------------


def l_shape():
    return trimesh.boolean.union([box([0.1, 0.02, 0.02], (0.04, 0, 0)), box([0.02, 0.02, 0.1], (0, 0, 0.04))])


def test_convex_part_stays_one_hull_and_concave_part_is_split(tmp_path):
    files = convex_parts([box([0.05, 0.05, 0.05]), l_shape()], "mixed", tmp_path, {})
    n_hulls = [f.read_text().count("\no ") + f.read_text().startswith("o ") for f in files]
    assert n_hulls[0] == 1 and n_hulls[1] >= 2
    client = pb.connect(pb.DIRECT)
    try:  # the L's inner corner is empty space for Bullet (a single hull would fill it)
        shape = pb.createCollisionShape(pb.GEOM_MESH, fileName=str(files[1]), physicsClientId=client)
        pb.createMultiBody(1.0, shape, physicsClientId=client)
        pb.performCollisionDetection(physicsClientId=client)
        hit = pb.rayTest([0.05, 0, 0.2], [0.05, 0, 0.015], physicsClientId=client)[0]
    finally:
        pb.disconnect(client)
    assert hit[0] == -1


def test_decomposition_is_cached_per_object_and_mesh(tmp_path, monkeypatch):
    parts = [l_shape()]
    first = convex_parts(parts, "L", tmp_path, {})
    monkeypatch.setattr(decomposition, "decompose_part", lambda *a: pytest.fail("cache miss"))
    assert convex_parts(parts, "L", tmp_path, {}) == first
    monkeypatch.undo()
    moved = parts[0].copy()
    moved.apply_translation([0.001, 0, 0])
    assert convex_parts([moved], "L", tmp_path, {})[0].parent != first[0].parent
    assert convex_parts(parts, "L", tmp_path, {"coacd_threshold": 0.2})[0].parent != first[0].parent


def test_pads_start_where_they_touch_the_labelled_contacts():
    """With normals, each pad centre sits at p + r n (backed off along the axis by the clearance),
    so a pad closing along the axis first touches the surface exactly at p."""
    from phygrasp.simulation.gripper_sim import pad_centres, pair_frame

    p1, p2 = np.array([0.0, 0.0, 0.0]), np.array([0.04, 0.01, 0.0])
    n1, n2 = np.array([-1.0, 0.3, 0.0]), np.array([1.0, 0.2, 0.1])
    frame, mid = pair_frame(p2 - p1), (p1 + p2) / 2
    c1, c2 = pad_centres(p1, p2, n1, n2, 0.01, 0.0, frame)
    np.testing.assert_allclose(frame @ c1 + mid, p1 + 0.01 * n1 / np.linalg.norm(n1), atol=1e-12)
    np.testing.assert_allclose(frame @ c2 + mid, p2 + 0.01 * n2 / np.linalg.norm(n2), atol=1e-12)
    b1, b2 = pad_centres(p1, p2, None, None, 0.01, 0.003, frame)  # on the axis, backed off
    np.testing.assert_allclose([b1, b2], [[-0.0336155, 0, 0], [0.0336155, 0, 0]], atol=1e-6)


def test_decompose_objects_fills_the_cache_once_for_every_later_trial(tmp_path, monkeypatch):
    import trimesh
    from conftest import write_partnet_object

    from phygrasp.objects import load_parts
    from phygrasp.objects.catalog import build_objects
    from phygrasp.simulation import decomposition

    body = trimesh.creation.box(extents=(0.04, 0.04, 0.1))
    cap = trimesh.creation.cylinder(radius=0.01, height=0.02)
    cap.apply_translation((0, 0, 0.06))
    tree = {
        "id": 0,
        "name": "bottle",
        "children": [{"id": 1, "name": "body", "objs": ["a"]}, {"id": 2, "name": "cap", "objs": ["b"]}],
    }
    write_partnet_object(tmp_path / "data", "b1", "Bottle", tree, {"a": body, "b": cap}, {"unit": "m"})
    objects, _ = build_objects(tmp_path / "data", ["b1"], tmp_path / "objects", "meshes", {}, 0.2, "synthetic")
    calls = []
    real = decomposition.decompose_part
    monkeypatch.setattr(decomposition, "decompose_part", lambda mesh, opts: calls.append(1) or real(mesh, opts))
    hulls = tmp_path / "hulls"
    assert decomposition.decompose_objects(objects, tmp_path / "objects", hulls, {}, object_ids=set()) == {
        "objects": 0,
        "failed": 0,
        "skipped": 1,
    }
    assert calls == [] and not hulls.exists()  # an object no trial touches is never decomposed
    assert decomposition.decompose_objects(objects, tmp_path / "objects", hulls, {}, object_ids={"b1"}) == {
        "objects": 1,
        "failed": 0,
        "skipped": 0,
    }
    assert len(calls) == 2  # one per part
    files = decomposition.convex_parts(load_parts(tmp_path / "objects", objects.to_pylist()[0]), "b1", hulls, {})
    assert len(calls) == 2 and all(f.exists() for f in files)  # the trial's lookup is a cache hit


def test_simulated_objects_are_the_objects_with_a_test_or_validation_instance():
    import pyarrow as pa

    from phygrasp.evaluation import evaluation_ids, simulated_object_ids

    splits = pa.table(
        {
            "instance_id": ["a:0", "a:1", "b:0", "c:0", "c:1"],
            "object_id": ["a", "a", "b", "c", "c"],
            "split": ["train", "test", "val", "train", "train"],
        }
    )
    assert simulated_object_ids(splits) == {"a", "b"}  # test and validation objects, never training-only ones
    assert {i.split(":")[0] for i in evaluation_ids(splits, None, 0)} <= simulated_object_ids(splits)


def test_a_capped_evaluation_set_is_whole_objects_and_grows_by_adding_objects():
    # Contact-GraspNet's subset and the challenge set's (evaluation.challenge.max_objects) are
    # prefixes of one seeded order: the smaller cap's objects are always inside the larger's
    import pyarrow as pa

    from phygrasp.evaluation import evaluation_ids

    objects = [f"o{k:02d}" for k in range(30)]
    ids = [f"{o}:{c}" for o in objects for c in range(3)]
    splits = pa.table({"instance_id": ids, "object_id": [i.split(":")[0] for i in ids], "split": ["test"] * len(ids)})
    chosen = {k: evaluation_ids(splits, k, 7) for k in (1, 5, 12, 30, None)}
    for k in (1, 5, 12):
        owners = {i.split(":")[0] for i in chosen[k]}
        assert len(owners) == k and len(chosen[k]) == 3 * k  # every instance of each chosen object
    assert set(chosen[1]) < set(chosen[5]) < set(chosen[12]) < set(chosen[30]) == set(chosen[None]) == set(ids)
    assert chosen[5] != evaluation_ids(splits, 5, 8)  # the seed draws the order
