"""Learning-free controls (Table I): PhyGrasp's partner rules and cloud-only pair check without the
network, to measure what the learned map and pair classifier add over them. Both read only the
object's cloud (CLOUDS) and the inference config; P = cloud points, A = anchors, n = pairs.

    check_random(instance_ids, instance_object, clouds, inference_cfg, gripper, seed)   -> RANKED_PAIRS
    check_centroid(instance_ids, instance_object, clouds, inference_cfg, gripper, seed) -> RANKED_PAIRS

- ``check_random``: per instance, with ``rng_for(seed, "check_random", instance_id)``: anchors by
  non-maximum suppression of uniform random scores over the points where a pad fits
  (``partners.pick_anchors``: n_anchors, anchor_spacing, as inference); each anchor's partner drawn
  uniformly among its admissible partners (``partners.admissible_partners``, pair check included);
  the pairs (one per anchor) ranked by ``partners.diverse_top`` on a uniform random score per pair,
  which is the score column.
- ``check_centroid``: per object (its instances repeat its pairs; ``seed`` is unused): every point
  where a pad fits is an anchor, its partner the admissible one whose pair's midpoint is nearest the
  centroid (mean xyz) of the cloud; score = minus that distance; ``diverse_top`` ranks them, so
  rank 0 is the passing pair whose midpoint is nearest the centroid. Anchors go in chunks of
  ``CHUNK``: O(CHUNK P) memory.

Both keep inference's top_k and, where no pair passes the check, fall back as inference does to the
unchecked rules (``partners.unchecked``: anchors among all points, no check; logged). An instance
with no admissible pair even then gets no rows.
"""

from __future__ import annotations

import functools
import logging
from collections.abc import Mapping, Sequence
from typing import NamedTuple

import numpy as np
import pyarrow as pa

from phygrasp.baselines.ranked import append_pairs, empty_rows, ranked_table, vecs
from phygrasp.grasps.pair_check import CloudPairCheck
from phygrasp.grasps.partners import (
    admissible_partners,
    cloud_check,
    diverse_top,
    pick_anchors,
    resolve_cfg,
    unchecked,
)
from phygrasp.gripper import Gripper
from phygrasp.rng import rng_for

log = logging.getLogger(__name__)

CHUNK = 128  # anchors per admissibility mask in check_centroid


def random_pairs(
    xyz: np.ndarray, normals: np.ndarray, cfg: dict, gripper: Gripper, check: CloudPairCheck | None, rng
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(i (n,), j (n,), score (n,)) of ``check_random`` on one cloud ``xyz``, ``normals`` (P, 3),
    n <= top_k, best first; ``check`` = ``cloud_check`` of the cloud, ``rng`` the instance's."""
    anchor_score = rng.random(len(xyz))
    anchors = pick_anchors(anchor_score, xyz, cfg, check)
    mask = admissible_partners(anchors, xyz, normals, cfg, gripper, check)  # (A, P)
    if check is not None and not mask.any():  # nothing passes the check: the unchecked choice
        log.info("no pair passes the pair check; unchecked pairs")
        cfg = unchecked(cfg)
        anchors = pick_anchors(anchor_score, xyz, cfg, None)
        mask = admissible_partners(anchors, xyz, normals, cfg, gripper, None)
    has = mask.any(axis=1)
    draw = np.where(mask[has], rng.random((int(has.sum()), len(xyz))), -1.0)  # argmax: uniform over True
    i, j = anchors[has], draw.argmax(axis=1)
    score = rng.random(len(i))
    keep = diverse_top(xyz, i, j, score, cfg["top_k"], cfg["anchor_spacing"])
    return i[keep], j[keep], score[keep]


def centroid_candidates(
    xyz: np.ndarray, normals: np.ndarray, cfg: dict, gripper: Gripper, check: CloudPairCheck | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(i (n,), j (n,), distance (n,)): every anchor (the pad-clear points with a ``check``, else
    all P) that has an admissible partner, its partner j the one whose midpoint with it is nearest
    the cloud's centroid, and that distance (m)."""
    centre = xyz.mean(axis=0)
    anchors = np.arange(len(xyz)) if check is None else np.flatnonzero(check.pad_clear)
    out: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    for start in range(0, len(anchors), CHUNK):
        a = anchors[start : start + CHUNK]
        mask = admissible_partners(a, xyz, normals, cfg, gripper, check)  # (CHUNK, P)
        dist = np.linalg.norm(0.5 * (xyz[a][:, None, :] + xyz[None, :, :]) - centre, axis=2)
        dist[~mask] = np.inf
        best = dist.argmin(axis=1)
        has = mask.any(axis=1)
        out.append((a[has], best[has], dist[has, best[has]]))
    if not out:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0)
    i, j, d = (np.concatenate(c) for c in zip(*out))
    return i, j, d


def centroid_pairs(
    xyz: np.ndarray, normals: np.ndarray, cfg: dict, gripper: Gripper, check: CloudPairCheck | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(i (n,), j (n,), score (n,)) of ``check_centroid`` on one cloud (P, 3), n <= top_k, best
    first; score = minus the midpoint's distance to the centroid."""
    i, j, d = centroid_candidates(xyz, normals, cfg, gripper, check)
    if check is not None and not len(i):  # nothing passes the check: the unchecked choice
        log.info("no pair passes the pair check; unchecked pairs")
        cfg = unchecked(cfg)
        i, j, d = centroid_candidates(xyz, normals, cfg, gripper, None)
    keep = diverse_top(xyz, i, j, -d, cfg["top_k"], cfg["anchor_spacing"])
    return i[keep], j[keep], -d[keep]


def check_random(
    instance_ids: Sequence[str],
    instance_object: Mapping[str, str],
    clouds: pa.Table,
    inference_cfg: dict | None,
    gripper: Gripper,
    seed: int,
) -> pa.Table:
    """RANKED_PAIRS of ``check_random`` (module docstring) for each of ``instance_ids``, on the
    CLOUDS row of its object ``instance_object[instance_id]``, with the inference config
    ``inference_cfg`` (``resolve_cfg``)."""
    cfg = resolve_cfg(inference_cfg)
    cloud = _clouds(clouds, cfg, gripper)
    return _ranked(
        instance_ids,
        instance_object,
        cloud,
        lambda iid, c: random_pairs(c.xyz, c.normals, cfg, gripper, c.check, rng_for(seed, "check_random", iid)),
    )


def check_centroid(
    instance_ids: Sequence[str],
    instance_object: Mapping[str, str],
    clouds: pa.Table,
    inference_cfg: dict | None,
    gripper: Gripper,
    seed: int,
) -> pa.Table:
    """RANKED_PAIRS of ``check_centroid`` (module docstring), as ``check_random``; computed once per
    object and repeated for each of its instances (``seed`` is unused: nothing is drawn)."""
    cfg = resolve_cfg(inference_cfg)
    cloud = _clouds(clouds, cfg, gripper)

    @functools.lru_cache(maxsize=8)
    def per_object(object_id: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        c = cloud(object_id)
        return centroid_pairs(c.xyz, c.normals, cfg, gripper, c.check)

    return _ranked(instance_ids, instance_object, cloud, lambda iid, c: per_object(instance_object[iid]))


class Cloud(NamedTuple):
    """One object's cloud: xyz (P, 3) and outward normals (P, 3), float64, and its pair check
    (``cloud_check``; None when disabled)."""

    xyz: np.ndarray
    normals: np.ndarray
    check: CloudPairCheck | None


def _clouds(clouds: pa.Table, cfg: dict, gripper: Gripper):
    """object_id -> ``Cloud`` of its CLOUDS row (the last few kept: one object's instances are
    consecutive in sorted instance ids)."""
    row_of = {o: k for k, o in enumerate(clouds.column("object_id").to_pylist())}

    @functools.lru_cache(maxsize=8)
    def cloud(object_id: str) -> Cloud:
        k = row_of[object_id]
        xyz, normals = vecs(clouds.column("xyz")[k]), vecs(clouds.column("normals")[k])
        return Cloud(xyz, normals, cloud_check(xyz, normals, cfg, gripper))

    return cloud


def _ranked(instance_ids, instance_object, cloud, pairs_of) -> pa.Table:
    """RANKED_PAIRS of ``pairs_of(instance_id, cloud)`` -> (i, j, score) for each instance."""
    rows = empty_rows()
    empty = 0
    for iid in instance_ids:
        c = cloud(instance_object[iid])
        i, j, score = pairs_of(iid, c)
        empty += len(i) == 0
        append_pairs(rows, iid, np.stack([c.xyz[i], c.xyz[j]], 1), np.stack([c.normals[i], c.normals[j]], 1), score)
    if empty:
        log.warning("%d of %d instances had no admissible pair", empty, len(instance_ids))
    return ranked_table(rows)
