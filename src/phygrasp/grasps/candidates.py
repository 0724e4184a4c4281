"""Two-finger grasp candidates by ray shooting, with geometric screening (docs/force-model.md §1).

For each sample p1 (part drawn by grasp preference, area-uniform within the part) an approach
direction v is drawn inside p1's friction cone, v ∝ -n1 + r (cos θ t1 + sin θ t2), r ~ U[0, μ1],
θ ~ U[0, 2π). The line through p1 along v is cast through the union of the parts:

- p2 is the FARTHEST hit ahead of p1 whose outward normal points along v (an exit of the union):
  the second finger closes from outside along -v and touches the last surface the line leaves.
  Hits in between (overlapping parts, interior faces, cavities) lie inside the jaw and are ignored.
- p1 must touch air on the finger side: if the nearest hit behind p1 is an ENTRY (normal against
  v), p1 lies inside another part's material (overlapping/flush parts) -> ``interior_contact``.
- If the farthest hit ahead is not such an exit: ``grazing`` when it is tangential (|n·v| <= 0.02),
  else ``bad_exit`` (an entry that never exits: an open or inverted mesh). No hit ahead of p1 at
  all: ``no_exit_hit``.
Hits within ``1e-5 x`` the bounding-box diagonal of p1 are p1's own (or coincident) faces.

Then Nguyen's antipodal test with each contact's own part friction (the closing axis inside both
friction cones), the gripper's width range, and the pad fit: a pad (a sphere of the gripper's
``contact_radius``) touching the surface at p with outward normal n has its centre at p + r n;
if the surface comes closer than r - ``pad_tolerance`` to that centre anywhere else (a groove
narrower than the pad, a thin rim, a neighbouring part) the pad cannot touch at p alone:
``pad_collision``. The simulator's pads are exactly such spheres (phygrasp.simulation.gripper_sim).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from phygrasp.grasps.geometry import PartUnion, group_last
from phygrasp.gripper import Gripper
from phygrasp.schemas import GRASP_REASONS

CODE = {name: i for i, name in enumerate(GRASP_REASONS)}  # one code per candidate
PENDING = -1  # passed every geometric test; awaits the force check

GRAZING_COS = 0.02  # |n·v| below this: a tangential hit, neither entry nor exit
SELF_HIT_REL = 1e-5  # hits closer than this x diagonal to p1 are p1's own face


def tangent_basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents (t1, t2) with (n, t1, t2) right-handed orthonormal, for unit rows n."""
    helper = np.where(np.abs(n[:, :1]) < 0.9, np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 1.0, 0.0]]))
    t1 = np.cross(n, helper)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    return t1, np.cross(n, t1)


def antipodal(axis, n1, n2, mu1, mu2, tol: float = 1e-9) -> np.ndarray:
    """Nguyen's two-contact test: the closing axis (unit, from p1 to p2) lies within the friction
    cone at p1 (about the inward normal -n1) and -axis within the cone at p2 (about -n2)."""
    cos1 = 1.0 / np.sqrt(1.0 + np.asarray(mu1) ** 2)
    cos2 = 1.0 / np.sqrt(1.0 + np.asarray(mu2) ** 2)
    c1 = -np.einsum("ij,ij->i", axis, n1)
    c2 = np.einsum("ij,ij->i", axis, n2)
    return (c1 >= cos1 - tol) & (c2 >= cos2 - tol)


def pads_fit(union: PartUnion, p1, n1, p2, n2, radius: float, tolerance: float) -> np.ndarray:
    """Whether both pads (spheres of ``radius``) touching at p1, p2 (outward normals n1, n2)
    stay at least ``radius - tolerance`` from the surface everywhere."""
    centres = np.concatenate([p1 + radius * n1, p2 + radius * n2])
    clear = union.surface_distance(centres) >= radius - tolerance
    return clear[: len(p1)] & clear[len(p1) :]


@dataclass
class Candidates:
    """Candidate pairs of one instance (arrays over candidates). ``n1``/``n2`` are outward unit
    normals, ``axis`` the unit closing direction p1 -> p2, ``code`` an index into GRASP_REASONS or
    PENDING; p2-side fields are NaN / -1 where the ray found no usable exit."""

    p1: np.ndarray
    n1: np.ndarray
    part1: np.ndarray
    p2: np.ndarray
    n2: np.ndarray
    part2: np.ndarray
    axis: np.ndarray
    width: np.ndarray
    code: np.ndarray


def sample_candidates(
    union: PartUnion,
    n: int,
    part_friction,
    part_preference,
    gripper: Gripper,
    rng: np.random.Generator,
    pad_tolerance: float = 0.0005,
) -> Candidates:
    """``n`` candidate pairs with geometric reason codes (see the module docstring)."""
    friction = np.asarray(part_friction, dtype=np.float64)
    p1, n1, part1, _ = union.sample(n, rng, part_preference)
    mu1 = friction[part1]
    r = rng.uniform(0.0, 1.0, n) * mu1
    theta = rng.uniform(0.0, 2.0 * np.pi, n)
    t1, t2 = tangent_basis(n1)
    v = -n1 + r[:, None] * (np.cos(theta)[:, None] * t1 + np.sin(theta)[:, None] * t2)
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    return trace_pairs(union, p1, n1, part1.astype(np.int16), v, friction, gripper, pad_tolerance)


def trace_pairs(
    union: PartUnion, p1, n1, part1, v, part_friction, gripper: Gripper, pad_tolerance: float = 0.0005
) -> Candidates:
    """Candidates for given contacts p1 (outward normals n1, parts part1) and unit closing
    directions v: find p2 along each ray and assign geometric reason codes."""
    friction = np.asarray(part_friction, dtype=np.float64)
    n = len(p1)
    mu1 = friction[part1]
    hits = union.cast(p1, v)
    eps = SELF_HIT_REL * union.diagonal
    # a sentinel hit at index -1 (t = NaN, masked out everywhere) so "no hit" (-1) indexes safely
    ray = np.r_[hits.ray, -1]
    t = np.r_[hits.t, np.nan]
    normal = np.vstack([hits.normal, np.full((1, 3), np.nan)])
    location = np.vstack([hits.location, np.full((1, 3), np.nan)])
    part = np.r_[hits.part, -1]
    ndot = np.r_[np.einsum("ij,ij->i", hits.normal, v[hits.ray]), 0.0]
    ahead, behind = t > eps, t < -eps
    i_exit = group_last(ray, t, ahead & (ndot > GRAZING_COS), n)
    i_far = group_last(ray, t, ahead, n)
    i_back = group_last(ray, t, behind, n)  # largest t behind p1 = nearest behind

    code = np.full(n, PENDING, dtype=np.int16)
    has_exit = i_exit >= 0
    t_exit = t[i_exit]
    beyond = ~has_exit | (t[i_far] > t_exit + eps)  # the finger closing along -v meets i_far first
    far_grazing = np.abs(ndot[i_far]) <= GRAZING_COS
    code[beyond & ~far_grazing] = CODE["bad_exit"]
    code[beyond & far_grazing] = CODE["grazing"]
    code[i_far < 0] = CODE["no_exit_hit"]
    code[(i_back >= 0) & (ndot[i_back] < -GRAZING_COS)] = CODE["interior_contact"]

    p2, n2, part2 = location[i_exit], normal[i_exit], part[i_exit].astype(np.int16)
    width = t_exit

    ok = code == PENDING
    mu2 = np.where(part2 >= 0, friction[np.maximum(part2, 0)], 0.0)
    anti = np.zeros(n, dtype=bool)
    anti[ok] = antipodal(v[ok], n1[ok], n2[ok], mu1[ok], mu2[ok])
    code[ok & ~anti] = CODE["not_antipodal"]
    ok &= anti
    code[ok & (width > gripper.max_width)] = CODE["too_wide"]
    code[ok & (width < gripper.min_width)] = CODE["too_narrow"]
    ok = np.flatnonzero(code == PENDING)
    code[ok[~pads_fit(union, p1[ok], n1[ok], p2[ok], n2[ok], gripper.contact_radius, pad_tolerance)]] = CODE[
        "pad_collision"
    ]
    return Candidates(p1=p1, n1=n1, part1=part1, p2=p2, n2=n2, part2=part2, axis=v, width=width, code=code)
