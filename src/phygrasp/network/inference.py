"""Grasp-pair inference with a trained bridge network.

Per instance: predict the affordance map and embeddings on the whole cloud; take anchors from the
top of the map by greedy non-maximum suppression (each new anchor at least ``anchor_spacing``
from the chosen ones, ``n_anchors`` of them); for each anchor, the partner is the pair classifier's
best point among the admissible ones:

- not in the anchor's neighbourhood: |p_j - p_i| >= max(min_distance, gripper.min_width);
- not on the anchor's surface: n_i . n_j < -cos(opposing_normal_deg), i.e. the outward normals
  roughly oppose, as the two faces a parallel gripper squeezes do (the paper's named failure is
  two points on one surface);
- within the gripper: |p_j - p_i| <= gripper.max_width.

The match probability is the sigmoid of the classifier's logit averaged over both finger orders
(a grasp (i, j) is the grasp (j, i)). A pair's score is that probability times the mean predicted
affordance of its two points. Pairs are ranked by score; a pair whose two points both lie within
``anchor_spacing`` of an already ranked pair's (in either order) is a duplicate and skipped; the
first ``top_k`` are kept, one per anchor, hence spread over anchors.
"""

from __future__ import annotations

import logging
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pyarrow as pa
import torch

from phygrasp.gripper import Gripper
from phygrasp.network.checkpoint import load_checkpoint
from phygrasp.network.data import BridgeData, DeviceInputs
from phygrasp.network.model import BridgeNet

log = logging.getLogger(__name__)

DEFAULTS = {
    "checkpoint": "best",  # best | last
    "n_anchors": 20,
    "top_k": 5,
    "min_distance": 0.01,  # m
    "opposing_normal_deg": 45.0,
    "anchor_spacing": 0.01,  # m
    "batch_size": 16,
}


def resolve_cfg(cfg: dict | None) -> dict:
    """``DEFAULTS`` updated with ``cfg``; unknown keys are refused."""
    unknown = set(cfg or {}) - set(DEFAULTS)
    if unknown:
        raise ValueError(f"unknown inference config keys {sorted(unknown)}")
    return {**DEFAULTS, **(cfg or {})}


def pick_device(device: str) -> torch.device:
    """``auto`` = CUDA when present, else CPU."""
    return torch.device("cuda" if device == "auto" and torch.cuda.is_available() else "cpu" if device == "auto" else device)


def build_model(variant: str, dims: dict, arch: dict) -> BridgeNet:
    """A bridge network of ``variant`` for input ``dims`` and layer sizes ``arch``."""
    return BridgeNet(dims["d_language"], dims["d_global"], dims["d_local"], variant, **arch)


def load_model(model_dir: Path, which: str = "best", device: str | torch.device = "cpu") -> tuple[BridgeNet, dict]:
    """The model stored in ``model_dir/<which>.safetensors`` (eval mode) and its metadata."""
    tensors, meta = load_checkpoint(Path(model_dir) / f"{which}.safetensors", str(device))
    model = build_model(meta["variant"], meta["dims"], meta["arch"])
    model.load_state_dict({k[len("model."):]: v for k, v in tensors.items() if k.startswith("model.")})
    return model.to(device).eval(), meta


@torch.no_grad()
def predict_points(model: BridgeNet, inputs: DeviceInputs, indices: np.ndarray, batch_size: int, embeddings: bool = True) -> Iterator[tuple[np.ndarray, torch.Tensor, torch.Tensor | None]]:
    """Yield (batch indices, affordance (B, P), embeddings (B, P, E) or None) over the whole cloud
    of each instance in ``indices``."""
    for start in range(0, len(indices), batch_size):
        batch = indices[start : start + batch_size]
        point = model.point_features(*inputs.gather(batch))
        yield batch, model.affordance(point), model.embed(point) if embeddings else None


def anchors_nms(affordance: np.ndarray, xyz: np.ndarray, n: int, spacing: float) -> np.ndarray:
    """Up to ``n`` point indices, highest affordance first, each >= ``spacing`` from earlier ones."""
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


def admissible_partners(anchors: np.ndarray, xyz: np.ndarray, normals: np.ndarray, cfg: dict, gripper: Gripper) -> np.ndarray:
    """(A, P) mask of the partners each anchor may pair with (module docstring's three rules)."""
    dist = np.linalg.norm(xyz[anchors][:, None, :] - xyz[None, :, :], axis=2)
    opposed = normals[anchors] @ normals.T < -np.cos(np.deg2rad(cfg["opposing_normal_deg"]))
    return (dist >= max(cfg["min_distance"], gripper.min_width)) & (dist <= gripper.max_width) & opposed


@torch.no_grad()
def instance_pairs(model: BridgeNet, affordance: np.ndarray, emb: torch.Tensor, xyz: np.ndarray, normals: np.ndarray, cfg: dict, gripper: Gripper) -> dict[str, np.ndarray]:
    """Ranked, de-duplicated pairs of one instance: i, j, match_prob, score (at most top_k)."""
    anchors = anchors_nms(affordance, xyz, cfg["n_anchors"], cfg["anchor_spacing"])
    mask = admissible_partners(anchors, xyz, normals, cfg, gripper)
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
    keep: list[int] = []
    for k in np.argsort(-score, kind="stable"):
        near = lambda a, b: np.linalg.norm(xyz[a] - xyz[b]) < cfg["anchor_spacing"]  # noqa: E731
        if any((near(i[k], i[m]) and near(j[k], j[m])) or (near(i[k], j[m]) and near(j[k], i[m])) for m in keep):
            continue
        keep.append(int(k))
        if len(keep) == cfg["top_k"]:
            break
    keep_a = np.array(keep, np.int64)
    return {"i": i[keep_a], "j": j[keep_a], "match_prob": p[keep_a], "score": score[keep_a]}


def predict_pairs(model_dir: Path, data: BridgeData, split: str = "test", cfg: dict | None = None, gripper: Gripper | None = None, device: str = "auto") -> tuple[pa.Table, pa.Table]:
    """Ranked grasp pairs (PREDICTIONS) and predicted affordance maps (PREDICTED_AFFORDANCE) for
    every instance of ``split`` (None = all), with the checkpoint ``cfg['checkpoint']`` of
    ``model_dir``. An instance with no admissible pair gets no PREDICTIONS rows (logged)."""
    from phygrasp.schemas import PREDICTED_AFFORDANCE, PREDICTIONS

    cfg = resolve_cfg(cfg)
    gripper = gripper or Gripper()
    dev = pick_device(device)
    model, meta = load_model(model_dir, cfg["checkpoint"], dev)
    inputs = DeviceInputs(data, meta["variant"], dev)
    indices = data.indices(split)
    cols: dict[str, list] = {k: [] for k in PREDICTIONS.names}
    maps: list[np.ndarray] = []
    empty = 0
    for batch, aff, emb in predict_points(model, inputs, indices, cfg["batch_size"]):
        aff_np = aff.double().cpu().numpy()
        for row, k in enumerate(batch):
            o = data.instance_object[k]
            xyz, nrm = data.xyz[o].astype(np.float64), data.normals[o].astype(np.float64)
            pairs = instance_pairs(model, aff_np[row], emb[row], xyz, nrm, cfg, gripper)
            empty += len(pairs["i"]) == 0
            i, j = pairs["i"], pairs["j"]
            for name, values in (
                ("instance_id", [data.instance_ids[k]] * len(i)), ("rank", range(len(i))), ("i", i), ("j", j),
                ("p1", xyz[i]), ("p2", xyz[j]), ("n1", nrm[i]), ("n2", nrm[j]),
                ("width", np.linalg.norm(xyz[j] - xyz[i], axis=1)), ("affordance_i", aff_np[row, i]),
                ("affordance_j", aff_np[row, j]), ("match_prob", pairs["match_prob"]), ("score", pairs["score"]),
            ):
                cols[name].extend(values.tolist() if isinstance(values, np.ndarray) else list(values))
            maps.append(aff_np[row].astype(np.float32))
    if empty:
        log.warning("%d of %d %s instances had no admissible pair", empty, len(indices), split)
    pairs_table = pa.Table.from_pydict(cols, schema=PREDICTIONS)
    flat = np.concatenate(maps) if maps else np.zeros(0, np.float32)
    map_col = pa.ListArray.from_arrays(np.arange(0, flat.size + 1, data.n_points, dtype=np.int32), pa.array(flat))
    maps_table = pa.Table.from_pydict({"instance_id": [data.instance_ids[k] for k in indices], "affordance": map_col}, schema=PREDICTED_AFFORDANCE)
    return pairs_table, maps_table
