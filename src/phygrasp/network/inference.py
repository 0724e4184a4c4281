"""Grasp-pair inference with a trained bridge network.

Per instance: predict the affordance map and embeddings on the whole cloud; average the map over
the cloud with a Gaussian of ``map_smoothing_rel`` x the cloud's diagonal (``grasps.affordance.
smooth_map``; the ground truth is itself a sum of Gaussians, and the raw per-point map is noisier);
take anchors from the
top of the map by greedy non-maximum suppression (each new anchor at least ``anchor_spacing``
from the chosen ones, ``n_anchors`` of them); for each anchor, the partner is the pair classifier's
best point among the admissible ones (the torch-free geometry is ``phygrasp.grasps.partners``,
shared with the learning-free controls of ``phygrasp.baselines.check_controls``):

- not in the anchor's neighbourhood: |p_j - p_i| >= max(min_distance, gripper.min_width);
- not on the anchor's surface: n_i . n_j < -cos(opposing_normal_deg), i.e. the outward normals
  roughly oppose, as the two faces a parallel gripper squeezes do (the paper's named failure is
  two points on one surface);
- within the gripper: |p_j - p_i| <= gripper.max_width;
- with ``pair_check.enabled`` (the default), the pair passes the cloud-only validity check
  (``phygrasp.grasps.pair_check``: width, antipodality within ``antipodal_deg``, pad fit), and
  anchors are taken only among points where a pad fits; an instance on which no pair passes
  falls back to the unchecked choice (logged), as a grasp that may fail beats none. The same
  check filters the learned baselines' pairs (``phygrasp.evaluation.methods.check_pairs``).

The match probability is the sigmoid of the classifier's logit averaged over both finger orders
(a grasp (i, j) is the grasp (j, i)); ``partner_candidates`` > 0 scores only that many admissible
partners nearest the anchor in embedding space (faster; 0 = all, the authors' argmax). A pair's
score is that probability times the mean predicted affordance of its two points. The top_k
(``diverse_top``), one pair per anchor: best score first, preferring pairs that share no point
neighbourhood (``anchor_spacing``) with a chosen pair, then filling with any pair that is not a
repeat of a chosen one; ``rank`` is that selection order (rank 0 = the best score).
"""

from __future__ import annotations

import functools
import logging
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pyarrow as pa
import torch

from phygrasp.grasps.affordance import smooth_map, smoothing_kernel
from phygrasp.grasps.partners import (
    admissible_partners,
    cloud_check,
    diverse_top,
    pick_anchors,
    resolve_cfg,
    unchecked,
)
from phygrasp.gripper import Gripper
from phygrasp.network.checkpoint import load_checkpoint
from phygrasp.network.data import BridgeData, DeviceInputs
from phygrasp.network.model import BridgeNet

log = logging.getLogger(__name__)


def pick_device(device: str) -> torch.device:
    """``auto`` = CUDA when present, else CPU."""
    return torch.device(
        "cuda" if device == "auto" and torch.cuda.is_available() else "cpu" if device == "auto" else device
    )


def build_model(variant: str, dims: dict, arch: dict) -> BridgeNet:
    """A bridge network of ``variant`` for input ``dims`` and layer sizes ``arch``."""
    return BridgeNet(dims["d_language"], dims["d_global"], dims["d_local"], variant, **arch)


def load_model(model_dir: Path, which: str = "best", device: str | torch.device = "cpu") -> tuple[BridgeNet, dict]:
    """The model stored in ``model_dir/<which>.safetensors`` (eval mode) and its metadata."""
    tensors, meta = load_checkpoint(Path(model_dir) / f"{which}.safetensors", str(device))
    model = build_model(meta["variant"], meta["dims"], meta["arch"])
    model.load_state_dict({k[len("model.") :]: v for k, v in tensors.items() if k.startswith("model.")})
    return model.to(device).eval(), meta


@torch.no_grad()
def predict_points(
    model: BridgeNet, inputs: DeviceInputs, indices: np.ndarray, batch_size: int, embeddings: bool = True
) -> Iterator[tuple[np.ndarray, torch.Tensor, torch.Tensor | None]]:
    """Yield (batch indices, affordance (B, P), embeddings (B, P, E) or None) over the whole cloud
    of each instance in ``indices``."""
    for start in range(0, len(indices), batch_size):
        batch = indices[start : start + batch_size]
        point = model.point_features(*inputs.gather(batch))
        yield batch, model.affordance(point), model.embed(point) if embeddings else None


@torch.no_grad()
def instance_pairs(
    model: BridgeNet,
    affordance: np.ndarray,
    emb: torch.Tensor,
    xyz: np.ndarray,
    normals: np.ndarray,
    cfg: dict,
    gripper: Gripper,
) -> dict[str, np.ndarray]:
    """Ranked, de-duplicated pairs of one instance: i, j, match_prob, score (at most top_k)."""
    check = cloud_check(xyz, normals, cfg, gripper)
    anchors = pick_anchors(affordance, xyz, cfg, check)
    mask = admissible_partners(anchors, xyz, normals, cfg, gripper, check)
    if check is not None and not mask.any():  # nothing passes the check: the unchecked choice
        log.info("no pair passes the pair check; unchecked pairs")
        return instance_pairs(model, affordance, emb, xyz, normals, unchecked(cfg), gripper)
    if cfg["partner_candidates"] > 0 and mask.any():
        dist = torch.cdist(emb[torch.from_numpy(anchors).to(emb.device)], emb).double().cpu().numpy()
        dist[~mask] = np.inf
        keep = np.argsort(dist, axis=1, kind="stable")[:, : cfg["partner_candidates"]]
        near = np.zeros_like(mask)
        np.put_along_axis(near, keep, True, axis=1)
        mask &= near
    rows, cols = np.nonzero(mask)
    prob = np.full(mask.shape, -1.0)
    if len(rows):
        a = torch.from_numpy(anchors[rows]).to(emb.device)
        j = torch.from_numpy(cols).to(emb.device)
        logit = 0.5 * (model.pair_logits(emb[a], emb[j]) + model.pair_logits(emb[j], emb[a]))
        prob[rows, cols] = torch.sigmoid(logit).double().cpu().numpy()
    best = prob.argmax(axis=1)
    has = mask.any(axis=1)
    i, j = anchors[has], best[has]
    p = prob[has, best[has]]
    score = p * 0.5 * (affordance[i] + affordance[j])
    keep = diverse_top(xyz, i, j, score, cfg["top_k"], cfg["anchor_spacing"])
    return {"i": i[keep], "j": j[keep], "match_prob": p[keep], "score": score[keep]}


def predict_pairs(
    model_dir: Path,
    data: BridgeData,
    split: str = "test",
    cfg: dict | None = None,
    gripper: Gripper | None = None,
    device: str = "auto",
) -> tuple[pa.Table, pa.Table]:
    """Ranked grasp pairs (PREDICTIONS) and predicted affordance maps (PREDICTED_AFFORDANCE) for
    every instance of ``split`` (None = all), with the checkpoint ``cfg['checkpoint']`` of
    ``model_dir``. An instance with no admissible pair gets no PREDICTIONS rows (logged)."""
    cfg = resolve_cfg(cfg)
    gripper = gripper or Gripper()
    dev = pick_device(device)
    threads = torch.get_num_threads()
    torch.set_num_threads(cfg["threads"])
    try:
        return _predict(model_dir, data, split, cfg, gripper, dev)
    finally:
        torch.set_num_threads(threads)


def _predict(
    model_dir: Path, data: BridgeData, split: str, cfg: dict, gripper: Gripper, dev: torch.device
) -> tuple[pa.Table, pa.Table]:
    from phygrasp.schemas import PREDICTED_AFFORDANCE, PREDICTIONS

    model, meta = load_model(model_dir, cfg["checkpoint"], dev)
    inputs = DeviceInputs(data, meta["variant"], dev)
    indices = data.indices(split)
    cols: dict[str, list] = {k: [] for k in PREDICTIONS.names}
    maps: list[np.ndarray] = []
    empty = 0
    kernel = functools.lru_cache(maxsize=64)(
        lambda o: smoothing_kernel(data.xyz[o], cfg["map_smoothing_rel"])
    )  # per object: its instances share the cloud
    for batch, aff, emb in predict_points(model, inputs, indices, cfg["batch_size"]):
        aff_np = aff.double().cpu().numpy()
        for row, k in enumerate(batch):
            o = data.instance_object[k]
            xyz, nrm = data.xyz[o].astype(np.float64), data.normals[o].astype(np.float64)
            if cfg["map_smoothing_rel"] > 0:
                aff_np[row] = smooth_map(aff_np[row], kernel(o))
            pairs = instance_pairs(model, aff_np[row], emb[row], xyz, nrm, cfg, gripper)
            empty += len(pairs["i"]) == 0
            i, j = pairs["i"], pairs["j"]
            for name, values in (
                ("instance_id", [data.instance_ids[k]] * len(i)),
                ("rank", range(len(i))),
                ("i", i),
                ("j", j),
                ("p1", xyz[i]),
                ("p2", xyz[j]),
                ("n1", nrm[i]),
                ("n2", nrm[j]),
                ("width", np.linalg.norm(xyz[j] - xyz[i], axis=1)),
                ("affordance_i", aff_np[row, i]),
                ("affordance_j", aff_np[row, j]),
                ("match_prob", pairs["match_prob"]),
                ("score", pairs["score"]),
            ):
                cols[name].extend(values.tolist() if isinstance(values, np.ndarray) else list(values))
            maps.append(aff_np[row].astype(np.float32))
    if empty:
        log.warning("%d of %d %s instances had no admissible pair", empty, len(indices), split)
    pairs_table = pa.Table.from_pydict(cols, schema=PREDICTIONS)
    flat = np.concatenate(maps) if maps else np.zeros(0, np.float32)
    map_col = pa.ListArray.from_arrays(np.arange(0, flat.size + 1, data.n_points, dtype=np.int32), pa.array(flat))
    maps_table = pa.Table.from_pydict(
        {"instance_id": [data.instance_ids[k] for k in indices], "affordance": map_col}, schema=PREDICTED_AFFORDANCE
    )
    return pairs_table, maps_table
