"""The force head (issue 38): the grip force of a grasp pair, predicted from a trained bridge
network's features and trained on the force-aware labels (docs/force-model.md §5.2).

    load_force_data(vision, language, force, splits, clouds, neutral)     -> ForceData
    train_force_head(bridge_dir, data, cfg, target_factor, seed, out_dir)  -> metrics
    predict_forces(bridge_dir, head_dir, data, index, i, j, max_force)     -> (n,) N

The bridge network is frozen, so its grasp choice (Tables I-IV) does not move: per pair (i, j)
the head reads the object code (language and global vision fused), the standardised language
feature through a branch of its own, the two points' embeddings, normalised xyz and normals, and
outputs log N, averaged over both finger orders. It is trained into the pair's admissible
interval [s_min, end] shrunk by ``target_factor`` at both ends: from the force Table V's oracle
squeezes with (``grasps.force_aware.oracle_force``) to end / target_factor. The loss is the Huber
loss of the distance (log N) outside that interval, zero inside: any force that holds with a
margin and crushes nothing is right, so where the features leave the pair's s_min uncertain the
head can aim high inside a wide interval (why not a regression onto the oracle's force:
docs/method.md "Force-aware grasping"). The checkpoint kept is the epoch of least validation loss.

The data are the force-labelled instances (FORCE_GRASPS) with a language feature. An instance in
SPLITS keeps its split; one that is not (20 N holds too few of its candidates) takes its object's
split when all the object's instances in SPLITS share one (test and its spare count as one), and
is unused otherwise.
"""

from __future__ import annotations

import json
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import torch
import torch.nn.functional as F
from torch import nn

from phygrasp.config import defaults
from phygrasp.determinism import DeterministicTorch
from phygrasp.grasps.force_aware import oracle_force
from phygrasp.network.checkpoint import load_checkpoint, save_checkpoint
from phygrasp.network.data import BridgeData, DeviceInputs
from phygrasp.network.inference import load_model, pick_device
from phygrasp.network.model import BridgeNet, mlp
from phygrasp.rng import rng_for

log = logging.getLogger(__name__)

DEFAULTS = {k: v for k, v in defaults("network")["force_head"].items() if k != "variants"}
HUBER_BETA = 0.1  # in log N: quadratic within ~10 % of the target, linear beyond
CHECKPOINT = "head.safetensors"


@dataclass
class ForceData:
    """Force-labelled instances as bridge inputs (positives only) and each positive's interval."""

    bridge: BridgeData  # pos_pairs: the admissible pairs kept per instance
    s_min: np.ndarray  # (M_pos,) N, the least squeeze of each pair
    end: np.ndarray  # (M_pos,) N, min(s_max, max_force)

    def targets(self, factor: float) -> tuple[np.ndarray, np.ndarray]:
        """(M_pos,) each, N: the interval [lo, hi] each pair's force is trained into, the admissible
        one shrunk by ``factor`` at both ends (lo = the oracle's force; hi >= lo)."""
        lo = oracle_force(self.s_min, self.end, factor)
        return lo, np.maximum(self.end / factor, lo)


def force_splits(splits: pa.Table, force: pa.Table) -> pa.Table:
    """SPLITS rows for the instances of ``force`` (FORCE_GRASPS), as the module docstring says."""
    from phygrasp.language.splits import SPARE
    from phygrasp.schemas import SPLITS

    known = {r["instance_id"]: r for r in splits.select(["instance_id", "object_id", "split", "hard"]).to_pylist()}
    object_splits: dict[str, set[str]] = {}
    for r in known.values():
        object_splits.setdefault(r["object_id"], set()).add("test" if r["split"] == SPARE else r["split"])
    rows = {k: [] for k in ("instance_id", "object_id", "split", "hard")}
    for iid, oid in zip(force.column("instance_id").to_pylist(), force.column("object_id").to_pylist()):
        own = known.get(iid)
        shared = object_splits.get(oid, set())
        split = own["split"] if own else next(iter(shared)) if len(shared) == 1 else "unused"
        for key, value in zip(rows, (iid, oid, split, bool(own and own["hard"]))):
            rows[key].append(value)
    n = len(rows["instance_id"])
    judge = {name: [None] * n for name in SPLITS.names if name.startswith("judge_")}
    return pa.Table.from_pydict({**rows, **judge}, schema=SPLITS)


def load_force_data(vision, language, force, splits, clouds, neutral=None) -> ForceData:
    """:class:`ForceData` from artefact paths: shard lists ``vision``, ``language`` (every
    instance's feature: the labelled and the force-only files), ``force`` (FORCE_GRASPS) and
    ``clouds``; single files ``splits`` and ``neutral``."""
    from phygrasp.features.language import read_language_features
    from phygrasp.schemas import (
        CLOUDS,
        FORCE_GRASPS,
        LANGUAGE_FEATURES,
        SPLITS,
        VISION_FEATURES,
        read_table,
        read_tables,
    )

    columns = ["instance_id", "object_id", "pos_index", "pos_squeeze_min", "pos_squeeze_max"]
    table = read_tables(force, FORCE_GRASPS, columns=columns)
    bridge = BridgeData.from_tables(
        read_tables(vision, VISION_FEATURES),
        read_tables(language, LANGUAGE_FEATURES),
        table.select(["instance_id", "object_id", "pos_index"]),
        force_splits(read_table(splits, SPLITS), table),
        read_tables(clouds, CLOUDS, columns=["object_id", "xyz", "normals"]),
        neutral_feature=read_language_features(neutral)[1][0] if neutral else None,
    )
    row = {iid: k for k, iid in enumerate(table.column("instance_id").to_pylist())}
    take = pa.array([row[iid] for iid in bridge.instance_ids], pa.int64())

    def flat(name):
        return np.asarray(table.column(name).take(take).combine_chunks().flatten(), np.float64)

    return ForceData(bridge, flat("pos_squeeze_min"), flat("pos_squeeze_max"))


class ForceHead(nn.Module):
    """log N of pairs from the bridge's (B, F) object code and (B, D_l) standardised language
    feature, (B, Q, E) embeddings at both points and (B, Q, 6) xyz + normal at both; symmetric in
    the finger order. The language gets a branch of its own (D_l -> 128 -> 64): the frozen code
    was trained to place grasps, and keeps less of the mass and fragility a force needs."""

    def __init__(self, d_language: int, fused: int, embedding: int, hidden: int):
        super().__init__()
        self.language_mlp = mlp([d_language, 128, 64], True)
        self.mlp = mlp([fused + 64 + 2 * embedding + 12, hidden, hidden, 1], False)

    def forward(self, code, language, e_i, e_j, g_i, g_j) -> torch.Tensor:
        obj = torch.cat([code, self.language_mlp(language)], -1)[:, None, :].expand(-1, e_i.shape[1], -1)
        one = self.mlp(torch.cat([obj, e_i, e_j, g_i, g_j], -1))
        two = self.mlp(torch.cat([obj, e_j, e_i, g_j, g_i], -1))
        return 0.5 * (one + two).squeeze(-1)


class PairFeatures:
    """The frozen bridge network's per-pair inputs to the head, on ``device``."""

    def __init__(self, bridge: BridgeNet, data: BridgeData, variant: str, device: torch.device):
        self.bridge, self.inputs = bridge, DeviceInputs(data, variant, device)
        self.normals = torch.as_tensor(np.ascontiguousarray(data.normals, np.float32), device=device)

    @torch.no_grad()
    def __call__(self, batch: np.ndarray, i: np.ndarray, j: np.ndarray) -> tuple[torch.Tensor, ...]:
        """Head inputs of instances ``batch`` (B,) at cloud-index pairs ``i``, ``j`` (B, Q)."""
        q = i.shape[1]
        points = np.concatenate([i, j], axis=1)
        language, *rest = self.inputs.gather(batch, points)
        point = self.bridge.point_features(language, *rest)
        e = self.bridge.embed(point)
        b = torch.from_numpy(np.asarray(batch, np.int64)).to(self.normals.device)
        obj = self.inputs.instance_object[b]
        g = torch.cat([point.xyz, self.normals[obj[:, None], torch.from_numpy(points).to(obj.device)]], -1)
        return point.code, self.bridge.norm_language(language), e[:, :q], e[:, q:], g[:, :q], g[:, q:]


def _sample(data: BridgeData, batch: np.ndarray, rng: np.random.Generator, q: int) -> np.ndarray:
    """(B, q) indices into pos_pairs: ``q`` positives per instance, drawn with replacement."""
    start, count = data.pos_offsets[batch], np.diff(data.pos_offsets)[batch]
    return start[:, None] + np.floor(rng.random((len(batch), q)) * count[:, None]).astype(np.int64)


def _loss(head, features, data: ForceData, batch, pick, bounds: torch.Tensor):
    """The Huber loss of each pair's distance (log N) outside its target interval, and the (B, Q)
    predictions; ``bounds`` (M_pos, 2) log N."""
    pairs = data.bridge.pos_pairs[pick]
    pred = head(*features(batch, pairs[..., 0], pairs[..., 1]))
    lo_hi = bounds[torch.from_numpy(pick).to(pred.device)]
    gap = (lo_hi[..., 0] - pred).clamp_min(0) + (pred - lo_hi[..., 1]).clamp_min(0)
    return F.smooth_l1_loss(gap, torch.zeros_like(gap), beta=HUBER_BETA), pred


@torch.no_grad()
def _evaluate(head, features, data: ForceData, indices, bounds, seed: int, cfg: dict) -> dict:
    """Validation loss, appropriate-force share (inside [s_min, end]) and mean force error (N, the
    distance to that interval) on a fixed pair sample (the same every epoch)."""
    head.eval()
    loss_sum, inside, errors = 0.0, [], []
    for s, start in enumerate(range(0, len(indices), cfg["batch_size"])):
        batch = indices[start : start + cfg["batch_size"]]
        pick = _sample(data.bridge, batch, rng_for(seed, "force_head", "val", s), cfg["pairs_per_instance"])
        loss, pred = _loss(head, features, data, batch, pick, bounds)
        force, pick = np.exp(pred.double().cpu().numpy().ravel()), pick.ravel()
        loss_sum += float(loss) * len(batch)
        error = np.maximum(np.maximum(data.s_min[pick] - force, force - data.end[pick]), 0.0)
        inside.append(error == 0)
        errors.append(error)
    return {
        "loss": loss_sum / max(len(indices), 1),
        "appropriate": float(np.mean(np.concatenate(inside))),
        "force_error_n": float(np.mean(np.concatenate(errors))),
    }


def train_force_head(
    bridge_dir: Path,
    data: ForceData,
    cfg: dict | None,
    target_factor: float,
    seed: int,
    out_dir: Path,
    checkpoint: str = "best",
    log_metric: Callable | None = None,
    device: str = "auto",
) -> dict:
    """Train a head on ``data``'s train split over the bridge network ``bridge_dir/<checkpoint>``,
    keep the epoch of least validation loss in ``out_dir/head.safetensors`` and return its
    validation metrics (also ``out_dir/metrics.json``)."""
    cfg = {**DEFAULTS, **(cfg or {})}
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    dev = pick_device(device)
    b = data.bridge
    train_idx, val_idx = b.indices("train"), b.indices("val")
    if not len(train_idx):
        raise ValueError("no force-labelled training instances")
    select_idx = val_idx if len(val_idx) else train_idx
    bounds = torch.from_numpy(np.log(np.stack(data.targets(target_factor), axis=1))).float().to(dev)
    with DeterministicTorch(seed, cfg["threads"], dev):
        bridge, meta = load_model(bridge_dir, checkpoint, dev)
        features = PairFeatures(bridge, b, meta["variant"], dev)
        sizes = {"d_language": meta["dims"]["d_language"], **{k: meta["arch"][k] for k in ("fused", "embedding")}}
        head = ForceHead(**sizes, hidden=cfg["hidden"]).to(dev)
        opt = torch.optim.Adam(head.parameters(), lr=cfg["lr"], foreach=True)
        best, history = {"epoch": -1, "loss": math.inf}, []
        for epoch in range(cfg["epochs"]):
            head.train()
            order = rng_for(seed, "force_head", "order", epoch).permutation(train_idx)
            total = 0.0
            for s, start in enumerate(range(0, len(order), cfg["batch_size"])):
                batch = order[start : start + cfg["batch_size"]]
                pick = _sample(b, batch, rng_for(seed, "force_head", "batch", epoch, s), cfg["pairs_per_instance"])
                loss, _ = _loss(head, features, data, batch, pick, bounds)
                opt.zero_grad(set_to_none=True)
                loss.backward()
                opt.step()
                total += float(loss.detach()) * len(batch)
            val = _evaluate(head, features, data, select_idx, bounds, seed, cfg)
            history.append(
                {"epoch": epoch, "train_loss": total / len(order), **{f"val_{k}": v for k, v in val.items()}}
            )
            log.info("%s force head epoch %d: %s", meta["variant"], epoch, history[-1])
            if log_metric is not None:
                for key, value in history[-1].items():
                    if key != "epoch":
                        log_metric(f"force_{key}", value, epoch)
            if val["loss"] < best["loss"]:
                best = {"epoch": epoch, "loss": val["loss"]}
                head_meta = {
                    "variant": meta["variant"],
                    "bridge_checkpoint": checkpoint,
                    **sizes,
                    "hidden": cfg["hidden"],
                }
                save_checkpoint(out_dir / CHECKPOINT, head.state_dict(), {**head_meta, "epoch": epoch, "val": val})
    metrics = {
        "best_epoch": best["epoch"],
        **{k: v for k, v in history[best["epoch"]].items() if k.startswith("val_")},
        "n_train": int(len(train_idx)),
        "n_val": int(len(select_idx)),
        "n_train_pairs": int(sum(np.diff(b.pos_offsets)[train_idx])),
        "target_factor": float(target_factor),
    }
    (out_dir / "metrics.json").write_text(json.dumps({**metrics, "history": history}, indent=1, sort_keys=True))
    return metrics


def load_head(head_dir: Path, device) -> tuple[ForceHead, dict]:
    """The head stored in ``head_dir`` (eval mode) and its metadata."""
    tensors, meta = load_checkpoint(Path(head_dir) / CHECKPOINT, str(device))
    head = ForceHead(meta["d_language"], meta["fused"], meta["embedding"], meta["hidden"])
    head.load_state_dict(tensors)
    return head.to(device).eval(), meta


@torch.no_grad()
def predict_forces(
    bridge_dir: Path,
    head_dir: Path,
    data: BridgeData,
    index: np.ndarray,
    i: np.ndarray,
    j: np.ndarray,
    max_force: float,
    device: str = "auto",
    batch_size: int = 256,
) -> np.ndarray:
    """(n,) predicted grip force (N, at most ``max_force``) of the pairs (i[k], j[k]) of instances
    ``index`` (n,) of ``data``, with the bridge checkpoint the head was trained on."""
    dev = pick_device(device)
    head, meta = load_head(head_dir, dev)
    bridge, bridge_meta = load_model(bridge_dir, meta["bridge_checkpoint"], dev)
    if bridge_meta["variant"] != meta["variant"]:
        raise ValueError(f"force head of {meta['variant']!r} given the {bridge_meta['variant']!r} bridge network")
    features = PairFeatures(bridge, data, meta["variant"], dev)
    out = np.zeros(len(index))
    for start in range(0, len(index), batch_size):
        sl = slice(start, start + batch_size)
        pred = head(*features(np.asarray(index[sl]), np.asarray(i[sl])[:, None], np.asarray(j[sl])[:, None]))
        out[sl] = pred[:, 0].double().exp().clamp(max=max_force).cpu().numpy()
    return out
