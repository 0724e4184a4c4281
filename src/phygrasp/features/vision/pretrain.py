"""Pretraining the segmenter and the classifier on the training split's own labels."""

from __future__ import annotations

import json
import logging
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import torch
import torch.nn.functional as F

from phygrasp.allocator import huge_pages_for_large_tensors
from phygrasp.determinism import DeterministicTorch
from phygrasp.features._openpoints import AttrDict
from phygrasp.features.vision.models import (
    build_model,
    category_ids,
    clouds_arrays,
    is_part_segmenter,
    load_official,
    model_inputs,
    part_vocabulary,
    point_labels,
    point_subsets,
    resolve_cfg,
    seg_input,
)
from phygrasp.rng import rng_for, stable_hash

log = logging.getLogger(__name__)

# --- pretraining -----------------------------------------------------------------------------


def _augment(
    xyz: np.ndarray, normals: np.ndarray, rng: np.random.Generator, cfg: dict
) -> tuple[np.ndarray, np.ndarray]:
    """Anisotropic scaling (normals transformed by the inverse, renormalised) and clipped jitter."""
    lo, hi = cfg["scale_range"]
    s = rng.uniform(lo, hi, size=(xyz.shape[0], 1, 3)).astype(np.float32)
    jitter = np.clip(rng.normal(0.0, cfg["jitter_sigma"], size=xyz.shape), -cfg["jitter_clip"], cfg["jitter_clip"])
    n = normals / s
    n /= np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-9)
    return (xyz * s + jitter * np.abs(xyz).max()).astype(np.float32), n.astype(np.float32)


def seg_miou(pred: np.ndarray, gt: np.ndarray, categories: list[str], vocab: list[tuple[str, str]]) -> dict:
    """ShapeNetPart-style part mIoU: per object, IoU of each part label of its category (1 when a
    part is absent from both prediction and truth), averaged; then the mean over objects of each
    category, and the mean of those (``cat_miou``) and over all objects (``ins_miou``)."""
    by_cat: dict[str, list[float]] = {}
    for k, cat in enumerate(categories):
        ious = []
        for lab in [i for i, (c, _) in enumerate(vocab) if c == cat]:
            inter = np.sum((pred[k] == lab) & (gt[k] == lab))
            union = np.sum((pred[k] == lab) | (gt[k] == lab))
            ious.append(1.0 if union == 0 else inter / union)
        by_cat.setdefault(cat, []).append(float(np.mean(ious)))
    per_cat = {c: float(np.mean(v)) for c, v in by_cat.items()}
    return {
        "cat_miou": float(np.mean(list(per_cat.values()))) if per_cat else float("nan"),
        "ins_miou": float(np.mean([x for v in by_cat.values() for x in v])) if by_cat else float("nan"),
        "per_category_miou": per_cat,
    }


def _category_rows(data: dict, rows) -> torch.Tensor | None:
    """Category ids (len(rows), 1) of ``data``'s objects ``rows`` for a part segmenter; None when
    ``data`` has none (an unconditioned segmenter)."""
    ids = data.get("category_ids")
    return None if ids is None else ids[rows]


def _train(
    model, kind: str, data: dict, targets: np.ndarray, cfg: dict, seed: int, log_metric, seg_mask: torch.Tensor | None
) -> list[float]:
    """Train ``model`` (``kind`` 'seg' or 'cls') for ``cfg['epochs']``; returns the epoch losses."""
    opt = torch.optim.AdamW(model.parameters(), lr=cfg["lr"], weight_decay=cfg["weight_decay"])
    n = len(data["ids"])
    steps = cfg["epochs"] * -(-n // cfg["batch_size"])
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=max(1, steps))
    per_pass, losses, step = cfg["points_per_pass"], [], 0
    for epoch in range(cfg["epochs"]):
        model.train()
        t0 = time.perf_counter()
        order = rng_for(seed, "pretrain_vision", kind, "order", epoch).permutation(n)
        total = 0.0
        for start in range(0, n, cfg["batch_size"]):
            batch = order[start : start + cfg["batch_size"]]
            if len(batch) < 2:  # BatchNorm needs two samples
                continue
            picks, xyz, nrm = [], [], []
            for k in batch:
                rng = rng_for(seed, "pretrain_vision", kind, epoch, data["ids"][k])
                sel = rng.choice(data["xyz"].shape[1], per_pass, replace=False)
                a, b = _augment(data["xyz"][k : k + 1, sel], data["normals"][k : k + 1, sel], rng, cfg)
                picks.append(sel), xyz.append(a), nrm.append(b)
            pos, seg_x, cls_x = model_inputs(np.concatenate(xyz), np.concatenate(nrm), cfg["input_up_axis"])
            if kind == "seg":
                logits = model(seg_input(pos, seg_x, _category_rows(data, batch)))
                logits = logits.masked_fill(~seg_mask[batch], -1e4) if seg_mask is not None else logits
                y = torch.from_numpy(np.stack([targets[k][s] for k, s in zip(batch, picks)]))
            else:
                logits = model(AttrDict(pos=pos, x=cls_x))
                y = torch.from_numpy(targets[batch])
            loss = F.cross_entropy(logits, y)
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            step += 1
            total += float(loss.detach()) * len(batch)
        losses.append(total / n)
        log.info("pretrain %s epoch %d loss %.4f (%.1f s)", kind, epoch, losses[-1], time.perf_counter() - t0)
        if log_metric is not None:
            log_metric(f"pretrain_{kind}_loss", losses[-1], epoch)
            log_metric(f"pretrain_{kind}_epoch_s", time.perf_counter() - t0, epoch)
    return losses


@torch.no_grad()
def recalibrate_batchnorm(model: torch.nn.Module, kind: str, data: dict, cfg: dict, seed: int) -> None:
    """Replace BatchNorm running statistics by exact averages over one un-augmented pass of the
    training objects (one random ``points_per_pass`` subset each). A short schedule leaves the
    exponential running averages stale (measured: eval-mode category accuracy 0.54 vs 1.0 after
    this pass on the same weights), which would otherwise corrupt the extracted features."""
    norms = [m for m in model.modules() if isinstance(m, torch.nn.modules.batchnorm._BatchNorm)]
    saved = [m.momentum for m in norms]
    for m in norms:
        m.reset_running_stats()
        m.momentum = None  # cumulative average
    model.train()
    n, per_pass = len(data["ids"]), cfg["points_per_pass"]
    for start in range(0, n, cfg["batch_size"]):
        batch = range(start, min(n, start + cfg["batch_size"]))
        sel = [
            rng_for(seed, "recalibrate_batchnorm", kind, data["ids"][k]).choice(
                data["xyz"].shape[1], per_pass, replace=False
            )
            for k in batch
        ]
        pos, seg_x, cls_x = model_inputs(
            np.stack([data["xyz"][k][s] for k, s in zip(batch, sel)]),
            np.stack([data["normals"][k][s] for k, s in zip(batch, sel)]),
            cfg["input_up_axis"],
        )
        model(seg_input(pos, seg_x, _category_rows(data, list(batch))) if kind == "seg" else AttrDict(pos=pos, x=cls_x))
    for m, momentum in zip(norms, saved):
        m.momentum = momentum
    model.eval()


def _category_mask(categories: list[str], vocab: list[tuple[str, str]]) -> torch.Tensor:
    """(n, L, 1) True where part label L belongs to the object's category (ShapeNetPart practice:
    the category is known, predictions are restricted to its parts)."""
    cats = np.array([c for c, _ in vocab])
    return torch.from_numpy(np.stack([cats == c for c in categories]))[:, :, None]


def pretraining_objects(labels: pd.DataFrame, cap: int | None, seed: int) -> np.ndarray:
    """Sorted row indices of ``labels`` that pretraining learns from: its training split, or, when
    that has more than ``cap`` objects, the ``cap`` of them with the smallest seeded key per
    object id (so the subset is the same whatever the row order or shard count)."""
    train = np.flatnonzero(labels["split"].to_numpy() == "train")
    if cap is None or len(train) <= cap:
        return train
    keys = np.array([stable_hash(seed, "pretrain_objects", labels["object_id"].iat[i]) for i in train], np.uint64)
    return np.sort(train[np.argsort(keys, kind="stable")[:cap]])


def pretrain_vision(
    clouds: pa.Table, labels: pd.DataFrame, cfg: dict, seed: int, out_dir: Path, log_metric: Callable | None = None
) -> dict:
    """Train the segmenter on part labels and the classifier on categories using the TRAIN split
    only, evaluate on the test split, and write ``seg.safetensors``, ``cls.safetensors`` and
    ``vision_config.json`` to ``out_dir``. Models with an official checkpoint are loaded instead
    of trained, and not scored on the test split: their heads were trained on other labels
    (ShapeNetPart's 50 parts, ModelNet40's classes), not this part vocabulary or these categories.
    A part segmenter gets each object's ``seg_category_ids`` id. ``labels`` needs object_id,
    category, split, part_names. Returns the metrics."""
    from safetensors.torch import save_file

    huge_pages_for_large_tensors()  # its 64 MiB activations are mapped afresh at every step (phygrasp.allocator)
    cfg = resolve_cfg(cfg)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    ids, xyz, normals, part = clouds_arrays(clouds)
    labels = labels.set_index("object_id").loc[ids].reset_index()
    vocab = part_vocabulary(labels)
    categories = sorted(labels["category"].unique())
    cat_index = {c: i for i, c in enumerate(categories)}
    y_part = point_labels(labels, ids, part, vocab)
    y_cat = labels["category"].map(cat_index).to_numpy(np.int64)
    train = pretraining_objects(labels, cfg["max_pretrain_objects"], seed)
    test = np.flatnonzero(labels["split"].to_numpy() == "test")
    metrics: dict = {
        "n_train": int(len(train)),
        "n_test": int(len(test)),
        "n_part_labels": len(vocab),
        "n_categories": len(categories),
    }

    with DeterministicTorch(seed, cfg["threads"]):
        seg = build_model(cfg["seg_model"], len(vocab))
        cls = build_model(cfg["cls_model"], len(categories))
        # also when the segmenter is loaded, not trained: an unmapped category then fails now, not at extraction
        seg_ids = (
            category_ids(labels["category"].tolist(), cfg["seg_category_ids"], seg.decoder.num_classes)
            if is_part_segmenter(seg)
            else None
        )

        def subset(idx):
            return {
                "ids": [ids[i] for i in idx],
                "xyz": xyz[idx],
                "normals": normals[idx],
                "category_ids": None if seg_ids is None else seg_ids[idx],
            }

        for kind, model, ckpt, targets in (
            ("seg", seg, cfg["seg_checkpoint"], y_part),
            ("cls", cls, cfg["cls_checkpoint"], y_cat),
        ):
            if ckpt:
                load_official(model, ckpt)
                metrics[f"{kind}_source"] = str(ckpt)
                continue
            t0 = time.perf_counter()
            mask = _category_mask([labels["category"][i] for i in train], vocab) if kind == "seg" else None
            losses = _train(model, kind, subset(train), targets[train], cfg, seed, log_metric, mask)
            if losses:
                recalibrate_batchnorm(model, kind, subset(train), cfg, seed)
            metrics.update(
                {
                    f"{kind}_source": "pretrained",
                    f"{kind}_train_s": time.perf_counter() - t0,
                    f"{kind}_loss_first": losses[0] if losses else float("nan"),
                    f"{kind}_loss_last": losses[-1] if losses else float("nan"),
                }
            )
            metrics[f"{kind}_epoch_s"] = metrics[f"{kind}_train_s"] / max(1, cfg["epochs"])
        if len(test):
            unscored = [kind for kind in ("seg", "cls") if cfg[f"{kind}_checkpoint"]]
            for kind in unscored:
                log.info(
                    "test-split %s metrics skipped: its head comes from %s, trained on other labels than this dataset's",
                    kind,
                    cfg[f"{kind}_checkpoint"],
                )
            metrics.update(
                _evaluate(
                    None if "seg" in unscored else seg,
                    None if "cls" in unscored else cls,
                    subset(test),
                    y_part[test],
                    y_cat[test],
                    [labels["category"][i] for i in test],
                    vocab,
                    cfg,
                    seed,
                )
            )
    save_file({k: v.contiguous() for k, v in seg.state_dict().items()}, str(out_dir / "seg.safetensors"))
    save_file({k: v.contiguous() for k, v in cls.state_dict().items()}, str(out_dir / "cls.safetensors"))
    meta = {
        "seg_model": cfg["seg_model"],
        "cls_model": cfg["cls_model"],
        "part_vocabulary": vocab,
        "categories": categories,
        "points_per_pass": cfg["points_per_pass"],
        "input_up_axis": cfg["input_up_axis"],
        "seed": seed,
        "metrics": {k: v for k, v in metrics.items() if k != "per_category_miou"},
    }
    (out_dir / "vision_config.json").write_text(json.dumps(meta, indent=1))
    if log_metric is not None:
        for key in ("seg_cat_miou", "seg_ins_miou", "cls_accuracy"):
            if key in metrics:
                log_metric(key, metrics[key], cfg["epochs"])
    return metrics


@torch.no_grad()
def _evaluate(
    seg, cls, data: dict, y_part: np.ndarray, y_cat: np.ndarray, categories: list[str], vocab, cfg: dict, seed: int
) -> dict:
    """Test-split part mIoU (category-restricted argmax over every point) of ``seg`` and category
    accuracy of ``cls``; a model given as None is not scored."""
    mask = _category_mask(categories, vocab)
    preds, cat_pred = np.empty_like(y_part), np.empty(len(y_cat), np.int64)
    for model in (seg, cls):
        if model is not None:
            model.eval()
    for k, oid in enumerate(data["ids"]):
        subsets = point_subsets(data["xyz"].shape[1], cfg["points_per_pass"], rng_for(seed, "extract_vision", oid))
        pos, seg_x, cls_x = model_inputs(data["xyz"][k][subsets], data["normals"][k][subsets], cfg["input_up_axis"])
        if seg is not None:
            logits = seg(seg_input(pos, seg_x, _category_rows(data, [k] * len(subsets)))).masked_fill(
                ~mask[k : k + 1], -1e4
            )
            preds[k, subsets.reshape(-1)] = logits.argmax(1).reshape(-1).numpy()
        if cls is not None:
            cat_pred[k] = int(cls(AttrDict(pos=pos, x=cls_x)).softmax(-1).mean(0).argmax())
    out = {}
    if seg is not None:
        out.update({f"seg_{k}": v for k, v in seg_miou(preds, y_part, categories, vocab).items()})
    if cls is not None:
        out["cls_accuracy"] = float(np.mean(cat_pred == y_cat))
    return out
