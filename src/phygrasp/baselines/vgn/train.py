"""Training VGN on our analytical labels, geometry only.

Labels per OBJECT (VGN sees no materials, so an object's instances are pooled): every positive
pair of any instance of the object in the split gives a positive grasp (centre = the contacts'
midpoint, closing axis = p1 -> p2, an approach perpendicular to it (``approach``: the one nearest
to top-down, or uniformly drawn; see network.grasp_frames), width = |p2 -
p1|); a negative pair gives a negative grasp at its midpoint's voxel unless some positive lies in
that voxel (a voxel is positive if it centres a positive pair in any instance, negative if only
negatives). Negatives whose pair has no exit point (NaN p2) are skipped. As VGN's labelled
scenes never cover empty space, ``n_background`` voxels per object farther than half the gripper's
opening from every near-surface voxel of the TSDF (where no parallel-jaw grasp can touch the
object) are added as negatives. At most ``max_positives`` / ``max_negatives`` per object are kept,
drawn with rng_for(seed, "vgn", "samples", object_id).

Each step takes ``batch_size`` objects (order from rng_for(seed, "vgn", "epoch", e)) and evaluates
VGN's loss at their labelled voxels; Adam. The model is written as ``vgn.safetensors``.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import torch
from scipy import ndimage

from phygrasp.baselines.vgn.network import VGNNet, grasp_frames, quaternions, vgn_loss
from phygrasp.baselines.vgn.tsdf import Volume
from phygrasp.config import defaults
from phygrasp.network.checkpoint import save_checkpoint
from phygrasp.rng import rng_for

log = logging.getLogger(__name__)

# vgn.train (the schema documents each key), and the gripper's opening: widths are learnt as a
# fraction of it
DEFAULTS = defaults("vgn", "train") | {"max_width": defaults("gripper")["max_width"]}
CHECKPOINT = "vgn.safetensors"


def _flat_vec3(column) -> tuple[np.ndarray, np.ndarray]:
    """A list<vec3> column as (values (N, 3), row of each value (N,))."""
    arr = column.combine_chunks() if hasattr(column, "combine_chunks") else column
    lengths = pc.list_value_length(arr).to_numpy(zero_copy_only=False)
    values = np.asarray(arr.flatten().flatten().to_numpy(zero_copy_only=False), np.float64).reshape(-1, 3)
    return values, np.repeat(np.arange(len(arr)), lengths)


def background_voxels(volume: Volume, reach: float) -> np.ndarray:
    """(n, 3) voxels farther than ``reach`` (m) from every near-surface voxel (|tsdf| < 1)."""
    dist = ndimage.distance_transform_edt(np.abs(volume.tsdf) >= 1.0) * volume.voxel_size
    return np.argwhere(dist > reach)


def object_samples(volume: Volume, p1, p2, positive, seed: int, object_id: str, cfg: dict) -> dict[str, np.ndarray]:
    """VGN samples of one object from its pooled pairs (see the module doc): ijk (n, 3) int64,
    label (n,), quat and quat_flip (n, 4), width (n,) as a fraction of ``max_width``."""
    rng = rng_for(seed, "vgn", "samples", object_id)
    r = volume.tsdf.shape[0]
    ok = np.isfinite(p1).all(1) & np.isfinite(p2).all(1) & (np.linalg.norm(p2 - p1, axis=1) > 0)
    p1, p2, positive = p1[ok], p2[ok], positive[ok]
    ijk = np.floor(volume.to_grid((p1 + p2) / 2) + 0.5).astype(np.int64)
    inside = ((ijk >= 0) & (ijk < r)).all(1)
    p1, p2, positive, ijk = p1[inside], p2[inside], positive[inside], ijk[inside]
    flat = np.ravel_multi_index(ijk.T, (r, r, r))
    neg = ~positive & ~np.isin(flat, flat[positive])
    _, first = np.unique(flat[neg], return_index=True)  # one negative per voxel
    pos_idx = np.flatnonzero(positive)
    neg_idx = np.flatnonzero(neg)[first]
    pos_idx = rng.permutation(pos_idx)[: int(cfg["max_positives"])]
    neg_idx = rng.permutation(neg_idx)[: int(cfg["max_negatives"])]
    bg = background_voxels(volume, cfg["max_width"] / 2)
    bg = bg[rng.permutation(len(bg))[: int(cfg["n_background"])]]
    keep = np.concatenate([pos_idx, neg_idx])
    rot = grasp_frames(p1[keep], p2[keep], rng, cfg["approach"]) if len(keep) else np.zeros((0, 3, 3))
    quat, flip = quaternions(rot) if len(keep) else (np.zeros((0, 4)), np.zeros((0, 4)))
    n_bg = len(bg)
    unit = np.tile([0.0, 0.0, 0.0, 1.0], (n_bg, 1))
    return {
        "ijk": np.concatenate([ijk[keep], bg]).astype(np.int64),
        "label": np.concatenate([positive[keep], np.zeros(n_bg, bool)]).astype(np.float32),
        "quat": np.concatenate([quat, unit]).astype(np.float32),
        "quat_flip": np.concatenate([flip, unit]).astype(np.float32),
        "width": np.concatenate(
            [np.linalg.norm(p2[keep] - p1[keep], axis=1) / cfg["max_width"], np.zeros(n_bg)]
        ).astype(np.float32),
    }


def build_samples(volumes: dict[str, Volume], grasps: pa.Table, splits: pa.Table, split: str, seed: int, cfg: dict):
    """(object ids, per-object samples) of the objects with instances in ``split`` and a TSDF."""
    ids = pc.filter(splits.column("instance_id"), pc.equal(splits.column("split"), split))
    rows = grasps.filter(
        pc.is_in(
            grasps.column("instance_id"), value_set=ids.combine_chunks() if hasattr(ids, "combine_chunks") else ids
        )
    )
    objects = np.asarray(rows.column("object_id").to_pylist(), dtype=object)
    arrays = {}
    for kind in ("pos", "neg"):
        a, row = _flat_vec3(rows.column(f"{kind}_p1"))
        b, _ = _flat_vec3(rows.column(f"{kind}_p2"))
        arrays[kind] = (a, b, objects[row] if len(row) else np.zeros(0, object))
    p1 = np.concatenate([arrays["pos"][0], arrays["neg"][0]])
    p2 = np.concatenate([arrays["pos"][1], arrays["neg"][1]])
    owner = np.concatenate([arrays["pos"][2], arrays["neg"][2]])
    positive = np.r_[np.ones(len(arrays["pos"][0]), bool), np.zeros(len(arrays["neg"][0]), bool)]
    out_ids, samples = [], []
    for oid in sorted(set(objects.tolist()) & volumes.keys()):
        m = owner == oid
        s = object_samples(volumes[oid], p1[m], p2[m], positive[m], seed, oid, cfg)
        if len(s["label"]):
            out_ids.append(oid)
            samples.append(s)
    missing = sorted(set(objects.tolist()) - volumes.keys())
    if missing:
        log.warning("%d %s objects have no TSDF and are skipped (e.g. %s)", len(missing), split, missing[0])
    return out_ids, samples


def _batch(volumes, ids, samples, members):
    """Stacked TSDFs and concatenated samples (with their scene index) of ``members``."""
    x = torch.from_numpy(np.stack([volumes[ids[m]].tsdf for m in members])[:, None])
    parts = {k: torch.from_numpy(np.concatenate([samples[m][k] for m in members])) for k in samples[members[0]]}
    parts["batch"] = torch.from_numpy(
        np.concatenate([np.full(len(samples[m]["label"]), b) for b, m in enumerate(members)])
    )
    return x, parts


def evaluate(model: VGNNet, volumes, ids, samples, cfg) -> dict[str, float]:
    """Loss, accuracy (quality > 0.5) and quality AUC (positives vs negatives) on ``samples``."""
    from sklearn.metrics import roc_auc_score  # here: predict_vgn imports this module and never evaluates

    model.eval()
    losses, scores, labels = [], [], []
    with torch.no_grad():
        for start in range(0, len(ids), int(cfg["batch_size"])):
            members = list(range(start, min(start + int(cfg["batch_size"]), len(ids))))
            x, s = _batch(volumes, ids, samples, members)
            pred = model(x, s["batch"], s["ijk"])
            loss, _ = vgn_loss(pred, s["label"], s["quat"], s["quat_flip"], s["width"], cfg)
            losses.append(float(loss) * len(members))
            scores.append(pred[0].numpy())
            labels.append(s["label"].numpy())
    score, label = np.concatenate(scores), np.concatenate(labels)
    auc = float(roc_auc_score(label, score)) if 0 < label.sum() < len(label) else float("nan")
    return {"loss": sum(losses) / len(ids), "accuracy": float(((score > 0.5) == (label > 0.5)).mean()), "auc": auc}


def train_vgn(
    volumes: dict[str, Volume],
    grasps: pa.Table,
    splits: pa.Table,
    cfg: dict | None,
    seed: int,
    out_dir,
    log_metric: Callable[[str, float, int], None] | None = None,
) -> dict:
    """Train on the train split's objects, report on the val split's; write ``out_dir``/vgn.safetensors.

    Returns the final metrics: train_loss, val_loss, val_accuracy, val_auc, the sample counts and
    train_time_s."""
    c = {**DEFAULTS, **(cfg or {})}
    torch.set_num_threads(int(c["threads"]))
    torch.manual_seed(seed)
    t0 = time.perf_counter()
    train_ids, train_samples = build_samples(volumes, grasps, splits, "train", seed, c)
    val_ids, val_samples = build_samples(volumes, grasps, splits, "val", seed, c)
    if not train_ids:
        raise ValueError("no training object has both a TSDF and labelled grasps")
    model = VGNNet(c["channels"])
    opt = torch.optim.Adam(model.parameters(), lr=float(c["lr"]))
    history = []
    for epoch in range(int(c["epochs"])):
        model.train()
        order = rng_for(seed, "vgn", "epoch", epoch).permutation(len(train_ids))
        total, n = 0.0, 0
        for start in range(0, len(order), int(c["batch_size"])):
            members = order[start : start + int(c["batch_size"])].tolist()
            x, s = _batch(volumes, train_ids, train_samples, members)
            loss, _ = vgn_loss(model(x, s["batch"], s["ijk"]), s["label"], s["quat"], s["quat_flip"], s["width"], c)
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss.detach()) * len(members)
            n += len(members)
        row = {"epoch": epoch, "train_loss": total / n}
        if val_ids:
            row.update({f"val_{k}": v for k, v in evaluate(model, volumes, val_ids, val_samples, c).items()})
        history.append(row)
        log.info("vgn epoch %d: %s", epoch, row)
        if log_metric:
            for k, v in row.items():
                if k != "epoch":
                    log_metric(f"vgn_{k}", float(v), epoch)
    metrics = {
        **{k: v for k, v in history[-1].items() if k != "epoch"},
        "n_train_objects": len(train_ids),
        "n_val_objects": len(val_ids),
        "n_train_positives": int(sum(s["label"].sum() for s in train_samples)),
        "n_train_samples": int(sum(len(s["label"]) for s in train_samples)),
        "train_time_s": time.perf_counter() - t0,
    }
    meta = {"config": c, "seed": seed, "metrics": metrics, "history": history}
    save_checkpoint(Path(out_dir) / CHECKPOINT, dict(model.state_dict()), meta)
    return metrics
