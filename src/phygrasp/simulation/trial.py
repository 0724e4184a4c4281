"""One grasp trial in PyBullet, and ``simulate_pairs`` over the pairs of one instance.

Protocol (times from config, PyBullet DIRECT, fixed step, fresh world per trial so a trial's result
never depends on the trials before it):

1. Refuse a pair wider than the gripper's opening (``too_wide``) or narrower than its closed width
   (``too_narrow``) without simulating.
2. Build the object (world frame = object frame) and the gripper with its pads ``clearance``
   outside the contacts along the pair axis (touching exactly at them when normals are given). Pads overlapping the object here -> ``collision_on_approach``.
3. Close (``close_time``) with gravity off at the pair's grip force (the gripper's, or the one a
   method sets for the pair, ``forces``): the object floats in place, as if on a support that is
   taken away once the squeeze is established; there is no table at any time.
4. Gravity on; settle (``settle_time``); lift the palm ``lift_height`` along a smooth cosine profile
   (``lift_time``); hold (``hold_time``); optionally shake vertically (``shake_*``).
5. Every step the contact normal forces between each pad and each part are summed (one finger's
   push on one part, over its manifold points); a part's peak load is the largest such push over
   fingers and steps, the per-contact |f_n| the labeller bounds. A peak above the part's
   ``part_max_force`` -> ``broke``. The object's COM and orientation are tracked in the palm frame;
   moving more than ``max_slip`` or turning more than ``max_rotation_deg`` from the start ->
   ``slipped``. Both end the trial at once (neither can be undone; slip is checked every
   ``CHECK_EVERY`` steps).
6. Otherwise ``success``. Exceptions or non-finite states -> ``sim_error``.

With ``stop_after_success``, the pairs after an instance's first success get steps 1-2 only: a pad
overlap is still ``collision_on_approach``, any other pair ``after_success`` (no top-k success can
depend on it, and the collision share over every rank stays what full trials give).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path

import numpy as np
import pybullet as pb
import trimesh

from phygrasp.config import DECOMPOSITION_KEYS, defaults, stage_params
from phygrasp.gripper import Gripper
from phygrasp.simulation.decomposition import convex_parts
from phygrasp.simulation.gripper_sim import build_gripper, hold_lift, palm_pose, squeeze
from phygrasp.simulation.scene import PartInertials, build_object, part_inertials

log = logging.getLogger(__name__)


# the trial keys of the workflow's simulation params (config.stage_params, with gravity)
DEFAULTS = {k: v for k, v in stage_params(defaults())["simulation"].items() if k not in DECOMPOSITION_KEYS}
CHECK_EVERY = 8  # steps between slip checks (33 ms at 240 Hz)


def options(cfg: Mapping) -> dict:
    """Trial settings from a simulation config (defaults for missing keys)."""
    return {k: type(v)(cfg.get(k, v)) for k, v in DEFAULTS.items()}


def _object_pose(client: int, body: int, local: tuple) -> tuple[np.ndarray, np.ndarray]:
    """World position and rotation of the object frame (PyBullet reports the base's inertial frame)."""
    p, q = pb.getBasePositionAndOrientation(body, physicsClientId=client)
    r = np.asarray(pb.getMatrixFromQuaternion(q)).reshape(3, 3) @ local[1].T
    return np.asarray(p) - r @ local[0], r


def _lift_profile(opts: dict) -> list[tuple[float, float]]:
    """(height, velocity) targets for every step after the close: settle, lift, hold, shake."""
    dt, h = opts["time_step"], opts["lift_height"]
    n_lift = max(1, round(opts["lift_time"] / dt))
    s = np.arange(1, n_lift + 1) / n_lift
    lift = [(h * (1 - np.cos(np.pi * x)) / 2, h * np.pi / (2 * opts["lift_time"]) * np.sin(np.pi * x)) for x in s]
    settle = [(0.0, 0.0)] * round(opts["settle_time"] / dt)
    hold = [(h, 0.0)] * round(opts["hold_time"] / dt)
    t = np.arange(1, round(opts["shake_time"] / dt) + 1) * dt
    w, a = 2 * np.pi * opts["shake_frequency"], opts["shake_amplitude"]
    shake = [(h + a * np.sin(w * x), a * w * np.cos(w * x)) for x in t]
    return settle + lift + hold + shake


def run_trial(
    client: int,
    hull_files: list[Path],
    inertials: PartInertials,
    instance: Mapping,
    p1: np.ndarray,
    p2: np.ndarray,
    gripper: Gripper,
    opts: dict,
    n1=None,
    n2=None,
    approach_only: bool = False,
) -> dict:
    """Simulate one grasp of the object at contacts ``p1``, ``p2`` (object frame; outward normals
    ``n1``, ``n2`` if known, see ``gripper_sim.pad_centres``) with ``gripper``'s grip force; one
    result row. ``approach_only``: stop after the approach check (``after_success`` where the pads
    are clear)."""
    start = time.perf_counter()
    n_parts = len(hull_files)
    peak = [0.0] * n_parts
    result = {
        "success": False,
        "reason": "sim_error",
        "max_force_per_part": peak,
        "lift_height": 0.0,
        "grip_force": gripper.grip_force,
    }
    width = float(np.linalg.norm(p2 - p1))
    if width > gripper.max_width or width < gripper.min_width:
        result["reason"] = "too_wide" if width > gripper.max_width else "too_narrow"
        return _finish(result, start)
    try:
        contacts = (p1, p2, n1, n2)
        result.update(
            _simulate(client, hull_files, inertials, instance, contacts, width, gripper, opts, peak, approach_only)
        )
    except (pb.error, RuntimeError, ValueError, FloatingPointError) as exc:
        log.warning("trial of %s failed in the simulator: %s", instance.get("instance_id"), exc)
    return _finish(result, start)


def _finish(result: dict, start: float) -> dict:
    result["max_force_per_part"] = [float(f) for f in result["max_force_per_part"]]
    result["duration_s"] = time.perf_counter() - start
    return result


def _simulate(client, hull_files, inertials, instance, contacts, width, gripper, opts, peak, approach_only) -> dict:
    pb.resetSimulation(physicsClientId=client)
    pb.setPhysicsEngineParameter(
        fixedTimeStep=opts["time_step"],
        numSolverIterations=opts["solver_iterations"],
        deterministicOverlappingPairs=1,
        physicsClientId=client,
    )
    pb.setGravity(0, 0, 0, physicsClientId=client)
    obj = build_object(client, hull_files, inertials, instance["part_friction"])
    clearance = min(opts["clearance"], (gripper.max_width - width) / 2)
    p1, p2, n1, n2 = contacts
    g = build_gripper(client, gripper, p1, p2, clearance, opts["finger_mass"], n1, n2)

    info = pb.getDynamicsInfo(obj.body, -1, physicsClientId=client)
    pb.performCollisionDetection(physicsClientId=client)
    overlap = pb.getClosestPoints(obj.body, g.body, 0.0, physicsClientId=client)
    if any(c[8] + info[11] < -opts["approach_tolerance"] for c in overlap):  # info[11]: hull margin
        return {"reason": "collision_on_approach"}
    if approach_only:
        return {"reason": "after_success"}

    local = (np.asarray(info[3]), np.asarray(pb.getMatrixFromQuaternion(info[4])).reshape(3, 3))
    com = np.asarray(instance["com"], float)
    limit = [float(f) for f in instance["part_max_force"]]
    cos_max = np.cos(np.radians(opts["max_rotation_deg"]))

    def relative():
        """The object's COM and rotation in the palm frame."""
        po, ro = _object_pose(client, obj.body, local)
        pp, rp = palm_pose(client, g)
        return rp.T @ (po + ro @ com - pp), rp.T @ ro, po

    ref_com, ref_rot, base = relative()
    n_close = round(opts["close_time"] / opts["time_step"])
    n_lift = n_close + round(opts["settle_time"] / opts["time_step"])  # first step of the lift
    profile = [None] * n_close + _lift_profile(opts)
    squeeze(client, g, gripper, opts["close_speed"])
    last = None
    for step, target in enumerate(profile):
        if step == n_close:
            pb.setGravity(0, 0, -opts["gravity"], physicsClientId=client)
        if step == n_lift:
            base = relative()[2]
        if target is not None and target != last:
            hold_lift(client, g, *target)
            last = target
        pb.stepSimulation(physicsClientId=client)
        push: dict[tuple[int, int], float] = {}  # (part, finger link) -> summed normal force
        for c in pb.getContactPoints(obj.body, g.body, physicsClientId=client):
            key = (c[3] + 1, c[4])
            push[key] = push.get(key, 0.0) + c[9]
        for (part, _), force in push.items():
            peak[part] = max(peak[part], force)
            if force > limit[part]:
                return {"reason": "broke"}
        if step % CHECK_EVERY == 0 or step == len(profile) - 1:
            rel_com, rel_rot, pos = relative()
            if not np.isfinite(rel_com).all():
                return {"reason": "sim_error"}
            moved = np.linalg.norm(rel_com - ref_com) > opts["max_slip"]
            turned = (np.trace(ref_rot.T @ rel_rot) - 1) / 2 < cos_max
            if moved or turned:
                return {"reason": "slipped", "lift_height": float(pos[2] - base[2])}
    return {"success": True, "reason": "success", "lift_height": float(relative()[2][2] - base[2])}


def simulate_pairs(
    parts: list[trimesh.Trimesh],
    instance: Mapping,
    pairs: np.ndarray,
    gripper: Gripper,
    cfg: Mapping,
    cache_dir: Path,
    normals: np.ndarray | None = None,
    stop_after_success: bool = False,
    forces: np.ndarray | None = None,
) -> list[dict]:
    """Simulate every contact pair ``pairs`` (n, 2, 3) on one instance; one result dict per pair.
    ``stop_after_success``: the pairs after the first success only get their approach checked
    (``collision_on_approach`` or ``after_success``; the module docstring says why).

    ``forces`` (n,), N: the squeeze each pair is tried with (a method that sets its own force);
    None tries every pair at ``gripper.grip_force``. A force above ``gripper.max_force`` is tried
    at max_force (the hand squeezes no harder); one that is not finite and positive is refused.

    ``normals`` (n, 2, 3), the outward surface normals at the contacts, when known (analytical
    labels have them): the pads then first touch exactly at the contacts; without them the pads
    sit on the pair axis.

    Each dict: success (bool), reason (one of ``TRIAL_REASONS``), max_force_per_part (N, per part, peak
    summed pad normal force), lift_height (m the object rose from the start of the lift to the end),
    grip_force (N, the squeeze it closed with), duration_s (wall-clock seconds of the trial).
    """
    opts = options(cfg)
    hull_files = convex_parts(parts, instance["object_id"], cache_dir, cfg)
    inertials = part_inertials(parts, instance)
    pairs = np.asarray(pairs, float).reshape(-1, 2, 3)
    normals = [(None, None)] * len(pairs) if normals is None else np.asarray(normals, float).reshape(-1, 2, 3)
    grippers = [gripper] * len(pairs) if forces is None else _grippers(gripper, forces, len(pairs), instance)
    client = pb.connect(pb.DIRECT)
    results: list[dict] = []
    try:
        for p, n, g in zip(pairs, normals, grippers):
            held = stop_after_success and any(r["success"] for r in results)
            results.append(run_trial(client, hull_files, inertials, instance, p[0], p[1], g, opts, *n, held))
        return results
    finally:
        pb.disconnect(physicsClientId=client)


def _grippers(gripper: Gripper, forces, n: int, instance: Mapping) -> list[Gripper]:
    """``gripper`` at each of the pairs' ``forces`` (n,), capped at its max_force."""
    forces = np.asarray(forces, float).reshape(-1)
    if len(forces) != n or not (np.isfinite(forces) & (forces > 0)).all():
        raise ValueError(
            f"instance {instance.get('instance_id')}: need one finite, positive grip force per pair "
            f"({n} pairs), got {forces.tolist()}"
        )
    return [replace(gripper, grip_force=float(min(f, gripper.max_force))) for f in forces]
