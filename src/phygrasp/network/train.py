"""Training the bridge network: one variant, deterministic with a seed, resumable.

Each step takes ``batch_size`` training instances; per instance ``points_per_instance`` uniform
cloud points for L_g and ``pairs_per_instance`` positive and negative labelled pairs for L_emb and
L_match (``phygrasp.network.data.sample_batch``), drawn from ``rng_for(seed, "bridge", ...)`` keyed
on the epoch and step, so a resumed run draws what an uninterrupted one would. The three losses are
balanced by Automatic Weighted Loss; Adam with OneCycle. After each epoch the same losses on a fixed
sample of the validation split give the validation objective (the AWL total at the current sigmas)
and the pair ranking AUC (a positive pair's logit above a negative's, within the instance).

Checkpoints (``phygrasp.network.checkpoint``): ``last.safetensors`` (model, AWL, optimizer, and the
scheduler and history in its metadata) after every epoch, ``best.safetensors`` (model) whenever
the validation objective improves. The final metrics add the validation pair-ranking AUC per
negative reason group (``pair_auc_by_group``: do positives outrank the force failures, the pad
collisions, the non-antipodal and the too-wide pairs?). A rerun with the same variant, seed, config and data resumes
after the last saved epoch; anything else (or an unreadable checkpoint) restarts from scratch.
"""

from __future__ import annotations

import copy
import json
import logging
import math
import time
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np
import torch

from phygrasp.allocator import retain_freed_memory
from phygrasp.config import NETWORK_WORKFLOW_KEYS, defaults
from phygrasp.determinism import DeterministicTorch
from phygrasp.metrics import affordance_metrics_batch
from phygrasp.network.checkpoint import load_checkpoint, optimizer_tensors, restore_optimizer, save_checkpoint
from phygrasp.network.data import BridgeData, DeviceInputs, sample_batch
from phygrasp.network.inference import build_model, pick_device, predict_points
from phygrasp.network.losses import AutomaticWeightedLoss, affordance_loss, embedding_loss, match_loss
from phygrasp.network.model import BridgeNet
from phygrasp.rng import rng_for

log = logging.getLogger(__name__)

ARCH_KEYS = ("hidden", "code", "fused", "local_width", "embedding")
LOSS_NAMES = ("L_g", "L_emb", "L_match")
# the network section's training keys (the schema documents each)
DEFAULTS = {k: v for k, v in defaults("network").items() if k not in NETWORK_WORKFLOW_KEYS}


def resolve_cfg(cfg: dict | None) -> dict:
    """``DEFAULTS`` updated with ``cfg``; unknown keys are refused."""
    unknown = set(cfg or {}) - set(DEFAULTS)
    if unknown:
        raise ValueError(f"unknown network config keys {sorted(unknown)}")
    return {**DEFAULTS, **copy.deepcopy(cfg or {})}


def batch_losses(
    model: BridgeNet, inputs: DeviceInputs, data: BridgeData, batch: np.ndarray, rng: np.random.Generator, cfg: dict
) -> tuple[list[torch.Tensor], torch.Tensor]:
    """[L_g, L_emb, L_match] on one sampled batch, and the (B,) pair ranking AUC per instance
    (nan where an instance lacks positives or negatives)."""
    k, q = cfg["points_per_instance"], cfg["pairs_per_instance"]
    sample = sample_batch(data, batch, rng, k, q)
    points = sample["points"]
    feats = model.point_features(*inputs.gather(batch, points))
    b = torch.from_numpy(batch).to(inputs.device)
    target = inputs.affordance[b[:, None], torch.from_numpy(points[:, :k]).to(inputs.device)]
    l_g = affordance_loss(model.affordance(feats.at(slice(None, k))), target)
    # pos first, pos second, neg first, neg second
    e = model.embed(feats.at(slice(k, None))).reshape(len(batch), 4, q, -1)
    e_i, e_j = torch.cat([e[:, 0], e[:, 2]], 1), torch.cat([e[:, 1], e[:, 3]], 1)
    label = torch.cat([torch.ones(len(batch), q), torch.zeros(len(batch), q)], 1).to(inputs.device)
    weight = torch.from_numpy(sample["pair_weight"]).to(inputs.device)
    l_emb = embedding_loss(e_i, e_j, label, weight, cfg["delta_p"], cfg["delta_n"], cfg["lambda_pos"])
    logits = model.pair_logits(e_i, e_j)
    l_match = match_loss(logits, label, weight)
    with torch.no_grad():
        pos, neg = logits[:, :q, None], logits[:, None, q:]
        auc = ((pos > neg).float() + 0.5 * (pos == neg).float()).mean((1, 2))
        auc = torch.where(weight[:, 0] * weight[:, q] > 0, auc, torch.nan)
    return [l_g, l_emb, l_match], auc


@torch.no_grad()
def evaluate(
    model: BridgeNet,
    awl: AutomaticWeightedLoss,
    inputs: DeviceInputs,
    data: BridgeData,
    indices: np.ndarray,
    seed: int,
    cfg: dict,
) -> dict:
    """Mean losses, AWL objective and pair AUC on a fixed sample (same every epoch) of ``indices``."""
    model.eval()
    sums, n, aucs = np.zeros(3), 0, []
    for s, start in enumerate(range(0, len(indices), cfg["eval_batch_size"])):
        batch = indices[start : start + cfg["eval_batch_size"]]
        losses, auc = batch_losses(model, inputs, data, batch, rng_for(seed, "bridge", "val", s), cfg)
        sums += np.array([float(x) for x in losses]) * len(batch)
        n += len(batch)
        aucs.append(auc.cpu().numpy())
    means = sums / max(n, 1)
    s2 = awl.sigma.detach().square().cpu().numpy().astype(np.float64)
    objective = float(np.sum(0.5 / s2 * means + np.log1p(s2)))
    auc_all = np.concatenate(aucs) if aucs else np.array([np.nan])
    return {
        "loss": objective,
        **dict(zip(LOSS_NAMES, means.tolist())),
        "pair_auc": float(np.nanmean(auc_all)) if np.isfinite(auc_all).any() else float("nan"),
    }


def _state_tensors(model: BridgeNet, awl: AutomaticWeightedLoss) -> dict[str, torch.Tensor]:
    return {**{f"model.{k}": v for k, v in model.state_dict().items()}, "awl.sigma": awl.sigma.detach()}


def _try_resume(path: Path, identity: dict, model, awl, opt, sched) -> dict | None:
    """The saved training state when ``path`` matches ``identity`` (weights restored), else None."""
    if not path.exists():
        return None
    try:
        tensors, meta = load_checkpoint(path)
    except Exception as exc:  # a torn or foreign file: start afresh rather than crash
        log.warning("cannot read %s (%s); training from scratch", path, exc)
        return None
    if meta.get("identity") != identity:
        log.warning("%s is from another variant, seed, config or data; training from scratch", path)
        return None
    model.load_state_dict({k[len("model.") :]: v for k, v in tensors.items() if k.startswith("model.")})
    with torch.no_grad():
        awl.sigma.copy_(tensors["awl.sigma"])
    restore_optimizer(opt, tensors, meta["optimizer_groups"])
    if sched is not None:
        sched.load_state_dict(meta["scheduler"])
    log.info("resuming after epoch %d from %s", meta["epoch"], path)
    return meta


def train_bridge(
    variant: str,
    data: BridgeData,
    cfg: dict | None,
    seed: int,
    out_dir: Path,
    log_metric: Callable | None = None,
    device: str = "auto",
) -> dict:
    """Train ``variant`` on ``data``'s train split (validation on its val split), write
    ``out_dir/{last,best}.safetensors`` (+ .json) and return the final metrics of the best
    checkpoint (also written to ``out_dir/metrics.json``). ``log_metric(key, value, step)`` receives per-epoch train/val losses."""
    cfg = resolve_cfg(cfg)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    retain_freed_memory()  # every step allocates the same buffers (phygrasp.allocator)
    dev = pick_device(device)
    all_negatives = data
    data = data.with_negatives(cfg["negative_reasons"])
    train_idx, val_idx = data.indices("train"), data.indices("val")
    if len(train_idx) == 0:
        raise ValueError("no training instances")
    arch = {k: int(cfg[k]) for k in ARCH_KEYS}
    identity = {"variant": variant, "seed": int(seed), "config": cfg, "data": data.fingerprint(), "dims": data.dims}
    steps_per_epoch = math.ceil(len(train_idx) / cfg["batch_size"])
    with DeterministicTorch(seed, cfg["threads"], dev):
        inputs = DeviceInputs(data, variant, dev)
        model = build_model(variant, data.dims, arch).to(dev)
        train_objects = torch.from_numpy(np.unique(data.instance_object[train_idx])).to(dev)
        model.fit_inputs(
            inputs.language[torch.from_numpy(train_idx).to(dev)],
            inputs.global_feat[train_objects],
            inputs.local_feat[train_objects].float(),
        )
        awl = AutomaticWeightedLoss(len(LOSS_NAMES)).to(dev)
        opt = torch.optim.Adam(
            [
                {"params": model.parameters(), "weight_decay": cfg["weight_decay"]},
                {"params": awl.parameters(), "weight_decay": 0.0},
            ],
            lr=cfg["lr"],
            foreach=True,  # the multi-tensor step: the per-tensor loop's bits at a quarter less CPU
        )
        sched = (
            torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=cfg["lr"], total_steps=cfg["epochs"] * steps_per_epoch)
            if cfg["onecycle"]
            else None
        )
        state = _try_resume(out_dir / "last.safetensors", identity, model, awl, opt, sched)
        history = state["history"] if state else []
        best = state["best"] if state else {"epoch": -1, "loss": math.inf}
        start_epoch = state["epoch"] + 1 if state else 0
        trained, train_seconds = 0, 0.0
        select_idx = val_idx if len(val_idx) else train_idx
        for epoch in range(start_epoch, cfg["epochs"]):
            model.train()
            t0 = time.perf_counter()
            order = rng_for(seed, "bridge", "order", epoch).permutation(train_idx)
            sums = np.zeros(4)
            for s, start in enumerate(range(0, len(order), cfg["batch_size"])):
                batch = order[start : start + cfg["batch_size"]]
                losses, _ = batch_losses(model, inputs, data, batch, rng_for(seed, "bridge", "batch", epoch, s), cfg)
                total = awl(losses)
                opt.zero_grad(set_to_none=True)
                total.backward()
                opt.step()
                if sched is not None:
                    sched.step()
                sums += np.array([float(x.detach()) for x in (total, *losses)]) * len(batch)
            seconds = time.perf_counter() - t0
            trained += len(order)
            train_seconds += seconds
            train = dict(zip(("loss", *LOSS_NAMES), (sums / len(order)).tolist()))
            val = evaluate(model, awl, inputs, data, select_idx, seed, cfg)
            record = {
                "epoch": epoch,
                "train": train,
                "val": val,
                "seconds": seconds,
                "lr": opt.param_groups[0]["lr"],
                "sigma": awl.sigma.detach().cpu().tolist(),
            }
            history.append(record)
            log.info(
                "%s epoch %d train %.4f val %.4f pair_auc %.3f (%.1f s)",
                variant,
                epoch,
                train["loss"],
                val["loss"],
                val["pair_auc"],
                seconds,
            )
            if log_metric is not None:
                for split, values in (("train", train), ("val", val)):
                    for key, value in values.items():
                        log_metric(f"{split}_{key}", value, epoch)
                log_metric("epoch_s", seconds, epoch)
                log_metric("lr", record["lr"], epoch)
                for name, sigma in zip(LOSS_NAMES, record["sigma"]):
                    log_metric(f"sigma_{name}", sigma, epoch)
            meta = {
                "identity": identity,
                "variant": variant,
                "dims": data.dims,
                "arch": arch,
                "config": cfg,
                "seed": int(seed),
                "epoch": epoch,
                "metrics": {"train": train, "val": val},
            }
            if val["loss"] < best["loss"]:
                best = {"epoch": epoch, "loss": val["loss"]}
                save_checkpoint(
                    out_dir / "best.safetensors", {f"model.{k}": v for k, v in model.state_dict().items()}, meta
                )
            opt_tensors, groups = optimizer_tensors(opt)
            last_meta = {
                **meta,
                "history": history,
                "best": best,
                "optimizer_groups": groups,
                "scheduler": sched.state_dict() if sched is not None else None,
            }
            save_checkpoint(out_dir / "last.safetensors", {**_state_tensors(model, awl), **opt_tensors}, last_meta)
        metrics = final_metrics(
            out_dir, all_negatives, inputs, select_idx, seed, cfg, history, best, trained, train_seconds
        )
    (out_dir / "metrics.json").write_text(json.dumps(metrics, indent=1, sort_keys=True))
    return metrics


@torch.no_grad()
def pair_auc_by_group(model: BridgeNet, data: BridgeData, predictions: Iterable) -> dict[str, float]:
    """Mean within-instance AUC (a positive's symmetrised logit above a negative's, ties 1/2) of
    every labelled positive against the negatives of each NEGATIVE_GROUPS group (``all`` = every
    negative), over the instances of ``predictions`` (``predict_points``' (batch, affordance,
    embeddings) triples) that have both; nan where none has."""
    from phygrasp.grasps.labels import NEGATIVE_GROUPS

    groups = {"all": None, **NEGATIVE_GROUPS}
    aucs: dict[str, list[float]] = {g: [] for g in groups}
    for batch, _, emb in predictions:
        for row, k in enumerate(batch):
            pos = data.pos_pairs[data.pos_offsets[k] : data.pos_offsets[k + 1]]
            neg = data.neg_pairs[data.neg_offsets[k] : data.neg_offsets[k + 1]]
            reason = data.neg_reason[data.neg_offsets[k] : data.neg_offsets[k + 1]]
            if not len(pos) or not len(neg):
                continue
            e = emb[row]
            logit = [
                (0.5 * (model.pair_logits(e[p[:, 0]], e[p[:, 1]]) + model.pair_logits(e[p[:, 1]], e[p[:, 0]])))
                .double()
                .cpu()
                .numpy()
                for p in (torch.from_numpy(pos).to(e.device), torch.from_numpy(neg).to(e.device))
            ]
            for g, codes in groups.items():
                sel = logit[1] if codes is None else logit[1][np.isin(reason, codes)]
                if len(sel):
                    diff = logit[0][:, None] - sel[None, :]
                    aucs[g].append(float(np.mean((diff > 0) + 0.5 * (diff == 0))))
    return {g: float(np.mean(v)) if v else float("nan") for g, v in aucs.items()}


def final_metrics(
    out_dir: Path,
    data: BridgeData,
    inputs: DeviceInputs,
    indices: np.ndarray,
    seed: int,
    cfg: dict,
    history: list,
    best: dict,
    trained: int,
    seconds: float,
) -> dict:
    """Metrics of the best checkpoint on ``indices`` (val): sampled losses, pair AUC and the
    whole-cloud affordance metrics; plus training throughput of this process."""
    tensors, meta = load_checkpoint(out_dir / "best.safetensors", str(inputs.device))
    model = build_model(meta["variant"], meta["dims"], meta["arch"]).to(inputs.device)
    model.load_state_dict({k[len("model.") :]: v for k, v in tensors.items() if k.startswith("model.")})
    model.eval()
    last, _ = load_checkpoint(out_dir / "last.safetensors")
    awl = AutomaticWeightedLoss(len(LOSS_NAMES)).to(inputs.device)
    with torch.no_grad():
        awl.sigma.copy_(last["awl.sigma"])
    val = evaluate(model, awl, inputs, data, indices, seed, cfg)
    maps = []

    def keeping_maps(predictions):  # one pass over the clouds gives the maps and the pair AUCs
        for batch, aff, emb in predictions:
            maps.append(aff.double().cpu().numpy())
            yield batch, aff, emb

    by_group = pair_auc_by_group(
        model, data, keeping_maps(predict_points(model, inputs, indices, cfg["eval_batch_size"]))
    )
    aff = affordance_metrics_batch(np.concatenate(maps), data.affordance[indices]) if maps else {}
    return {
        "best_epoch": best["epoch"],
        "epochs": len(history),
        **{f"val_{k}": v for k, v in val.items()},
        **{f"val_{k}": float(np.nanmean(v)) for k, v in aff.items()},
        **{f"val_pair_auc.{g}": v for g, v in by_group.items()},
        "final_train_loss": history[-1]["train"]["loss"] if history else float("nan"),
        "n_train": int(len(data.indices("train"))),
        "n_val": int(len(indices)),
        "n_parameters": int(sum(p.numel() for p in model.parameters())),
        "train_seconds": seconds,
        "train_instances_per_s": trained / seconds if seconds > 0 else float("nan"),
    }
