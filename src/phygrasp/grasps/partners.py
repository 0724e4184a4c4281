"""Torch-free pair geometry of grasp-pair inference: the anchors, the partners an anchor may pair
with, and the diverse top-k. PhyGrasp's inference (``phygrasp.network.inference``) scores these
pairs with the network; the learning-free controls (``phygrasp.baselines.check_controls``) with
no learning. P = cloud points, A = anchors, n = candidate pairs.

    resolve_cfg(cfg)                                          -> the inference config (DEFAULTS filled)
    unchecked(cfg)                                            -> cfg with the pair check off
    cloud_check(xyz (P, 3), normals (P, 3), cfg, gripper)     -> CloudPairCheck or None
    anchors_nms(score (P,), xyz (P, 3), n, spacing)           -> (<= n,) point indices
    pick_anchors(score (P,), xyz (P, 3), cfg, check)          -> (<= n_anchors,) point indices
    admissible_partners(anchors (A,), xyz, normals, cfg, gripper, check)
                                                              -> (A, P) bool mask
    diverse_top(xyz (P, 3), i (n,), j (n,), score (n,), k, spacing)
                                                              -> (<= k,) indices into the pairs

A partner j of anchor i is admissible when (``cfg`` = the inference config):

- it is not in the anchor's neighbourhood: |p_j - p_i| >= max(min_distance, gripper.min_width);
- it is not on the anchor's surface: n_i . n_j < -cos(opposing_normal_deg);
- it is within the gripper: |p_j - p_i| <= gripper.max_width;
- with ``pair_check.enabled``, the pair passes the cloud-only check (``phygrasp.grasps.pair_check``),
  and anchors are taken only among points where a pad fits (``pick_anchors``).
"""

from __future__ import annotations

import numpy as np

from phygrasp.config import defaults
from phygrasp.grasps.pair_check import CloudPairCheck
from phygrasp.gripper import Gripper

DEFAULTS = defaults("inference")  # the schema documents each key


def resolve_cfg(cfg: dict | None) -> dict:
    """``DEFAULTS`` updated with ``cfg``; unknown keys are refused."""
    unknown = set(cfg or {}) - set(DEFAULTS)
    if unknown:
        raise ValueError(f"unknown inference config keys {sorted(unknown)}")
    out = {**DEFAULTS, **(cfg or {})}
    out["pair_check"] = {**DEFAULTS["pair_check"], **out["pair_check"]}
    return out


def unchecked(cfg: dict) -> dict:
    """``cfg`` with the pair check disabled: the fallback of an instance on which no pair passes."""
    return {**cfg, "pair_check": {**cfg["pair_check"], "enabled": False}}


def cloud_check(xyz: np.ndarray, normals: np.ndarray, cfg: dict, gripper: Gripper) -> CloudPairCheck | None:
    """The cloud-only pair check of ``cfg['pair_check']`` on one cloud, or None when disabled."""
    c = cfg["pair_check"]
    return CloudPairCheck(xyz, normals, gripper, c["antipodal_deg"], c["pad_tolerance"]) if c["enabled"] else None


def anchors_nms(affordance: np.ndarray, xyz: np.ndarray, n: int, spacing: float) -> np.ndarray:
    """Up to ``n`` point indices, highest ``affordance`` (P,) first, each >= ``spacing`` from
    earlier ones (``xyz`` (P, 3))."""
    suppressed = np.zeros(len(affordance), bool)
    chosen: list[int] = []
    for c in np.argsort(-affordance, kind="stable"):
        if suppressed[c]:
            continue
        chosen.append(int(c))
        if len(chosen) == n:
            break
        suppressed |= np.linalg.norm(xyz - xyz[c], axis=1) < spacing
    return np.array(chosen, np.int64)


def pick_anchors(score: np.ndarray, xyz: np.ndarray, cfg: dict, check: CloudPairCheck | None) -> np.ndarray:
    """``anchors_nms`` of ``score`` (P,) with ``cfg``'s n_anchors and anchor_spacing; with a
    ``check``, only among the points where a pad fits (none where no pad fits anywhere)."""
    anchor_map = score if check is None else np.where(check.pad_clear, score, -np.inf)
    anchors = anchors_nms(anchor_map, xyz, cfg["n_anchors"], cfg["anchor_spacing"])
    return anchors if check is None else anchors[check.pad_clear[anchors]]


def admissible_partners(
    anchors: np.ndarray,
    xyz: np.ndarray,
    normals: np.ndarray,
    cfg: dict,
    gripper: Gripper,
    check: CloudPairCheck | None = None,
) -> np.ndarray:
    """(A, P) mask of the partners each of ``anchors`` (A,) may pair with on the cloud ``xyz``,
    ``normals`` (P, 3) (the module docstring's rules; the pair check where ``check`` is given)."""
    dist = np.linalg.norm(xyz[anchors][:, None, :] - xyz[None, :, :], axis=2)
    opposed = normals[anchors] @ normals.T < -np.cos(np.deg2rad(cfg["opposing_normal_deg"]))
    mask = (dist >= max(cfg["min_distance"], gripper.min_width)) & (dist <= gripper.max_width) & opposed
    if check is not None:
        mask &= check.valid_mask(anchors[:, None], np.arange(len(xyz))[None, :])
    return mask


def diverse_top(xyz: np.ndarray, i: np.ndarray, j: np.ndarray, score: np.ndarray, k: int, spacing: float) -> np.ndarray:
    """Indices of up to ``k`` of the pairs (i, j) (n,) of points of ``xyz`` (P, 3), best ``score``
    (n,) first. First pass: a pair is taken only if neither of its points is within ``spacing`` of a
    point of a taken pair; second pass fills up with the rest, skipping only pairs whose two points
    both repeat a taken pair's (either order). O(n k) time and O(n) memory: each taken pair
    blocks the candidates near it."""
    order = np.argsort(-score, kind="stable")
    ends = np.stack([xyz[i], xyz[j]], axis=1)[order]  # (n, 2, 3), best first
    taken = np.zeros(len(order), bool)
    shares = np.zeros(len(order), bool)  # shares a point neighbourhood with a taken pair
    duplicate = np.zeros(len(order), bool)  # both points repeat a taken pair's
    keep: list[int] = []
    for blocked in (shares, duplicate):
        while len(keep) < k:
            free = ~(taken | blocked)
            if not free.any():
                break
            c = int(np.argmax(free))
            taken[c] = True
            keep.append(c)
            near = np.linalg.norm(ends[:, :, None, :] - ends[c][None, None, :, :], axis=-1) < spacing  # (n, 2, 2)
            shares |= near.any(axis=(1, 2))
            duplicate |= (near[:, 0, 0] & near[:, 1, 1]) | (near[:, 0, 1] & near[:, 1, 0])
    return order[np.array(keep, np.int64)]
