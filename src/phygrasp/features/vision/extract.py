"""Local and global features of every object from the pretrained (or official) models, and
their Parquet files."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
import pyarrow as pa
import torch

from phygrasp.allocator import retain_freed_memory
from phygrasp.determinism import DeterministicTorch
from phygrasp.features.vision.models import (
    build_model,
    category_ids,
    clouds_arrays,
    global_features,
    is_part_segmenter,
    load_official,
    local_features,
    model_inputs,
    point_subsets,
    resolve_cfg,
)
from phygrasp.rng import rng_for

log = logging.getLogger(__name__)

# --- extraction ------------------------------------------------------------------------------


def vision_meta(checkpoint_dir: Path | None, cfg: dict) -> dict:
    """What ``load_vision`` builds the models from and extraction feeds them with (seg_model,
    cls_model, points_per_pass, input_up_axis): ``pretrain_vision``'s ``vision_config.json`` in
    ``checkpoint_dir``, or, when it is None, ``cfg`` (official checkpoints). Reads no weights."""
    cfg = resolve_cfg(cfg)
    if checkpoint_dir is None:
        if not (cfg["seg_checkpoint"] and cfg["cls_checkpoint"]):
            raise ValueError("extract_vision: no checkpoint_dir and no seg_checkpoint/cls_checkpoint in the config")
        return {key: cfg[key] for key in ("seg_model", "cls_model", "points_per_pass", "input_up_axis")}
    meta = json.loads((Path(checkpoint_dir) / "vision_config.json").read_text())
    meta.setdefault("input_up_axis", "z")  # folders written before the key existed were trained on z-up inputs
    return meta


def load_vision(checkpoint_dir: Path | None, cfg: dict) -> tuple[torch.nn.Module, torch.nn.Module, dict]:
    """Segmenter and classifier in eval mode from ``pretrain_vision``'s output folder, or, when
    ``checkpoint_dir`` is None, from the official checkpoints named in ``cfg``; and their
    ``vision_meta``."""
    from safetensors.torch import load_file

    cfg = resolve_cfg(cfg)
    meta = vision_meta(checkpoint_dir, cfg)
    if checkpoint_dir is None:
        models = []
        for kind in ("seg", "cls"):
            state = torch.load(cfg[f"{kind}_checkpoint"], map_location="cpu", weights_only=True)
            state = state.get("model", state.get("state_dict", state))
            head = [v for k, v in state.items() if k.endswith("weight") and ("head" in k or "prediction" in k)]
            model = build_model(meta[f"{kind}_model"], head[-1].shape[0] if head else 2)
            load_official(model, cfg[f"{kind}_checkpoint"])
            models.append(model.eval())
        return models[0], models[1], meta
    checkpoint_dir = Path(checkpoint_dir)
    seg = build_model(meta["seg_model"], len(meta["part_vocabulary"]))
    cls = build_model(meta["cls_model"], len(meta["categories"]))
    seg.load_state_dict(load_file(str(checkpoint_dir / "seg.safetensors")))
    cls.load_state_dict(load_file(str(checkpoint_dir / "cls.safetensors")))
    return seg.eval(), cls.eval(), meta


@torch.no_grad()
def extract_vision(
    clouds: pa.Table, checkpoint_dir: Path | None, cfg: dict, seed: int = 0, categories: dict[str, str] | None = None
) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Per-object features: global (n, D_g) float32, local (n, P, C_local) float16, object_ids.
    C_local is the segmenter decoder's out_channels (its encoder width: 64 for ``pointnext_s``,
    32 for ``pointnext_s_partseg``, or ``seg_width``). A part segmenter needs ``categories``
    (object_id -> category, mapped through ``seg_category_ids``); others ignore it. Inputs are
    in the frame of ``vision_meta``'s ``input_up_axis`` (the folder's recorded one, else ``cfg``'s).
    Deterministic: the point subsets are keyed on (seed, object_id)."""
    cfg = resolve_cfg(cfg)
    retain_freed_memory()  # every pass allocates the same buffers (phygrasp.allocator)
    seg, cls, meta = load_vision(checkpoint_dir, cfg)
    ids, xyz, normals, _ = clouds_arrays(clouds)
    seg_ids = None
    if is_part_segmenter(seg):
        unknown = [oid for oid in ids if oid not in (categories or {})]
        if unknown:
            raise ValueError(
                f"extract_vision: the part segmenter needs each object's category; none given for {unknown[:5]} (+{max(0, len(unknown) - 5)})"
            )
        seg_ids = category_ids([categories[oid] for oid in ids], cfg["seg_category_ids"], seg.decoder.num_classes)
    per_pass = int(meta["points_per_pass"])
    glob, local = [], np.empty((len(ids), xyz.shape[1], seg.decoder.out_channels), np.float16)
    with DeterministicTorch(seed, cfg["threads"]):
        step = max(1, cfg["extract_batch_size"] * per_pass // xyz.shape[1])
        for s in range(0, len(ids), step):
            subsets = [
                point_subsets(xyz.shape[1], per_pass, rng_for(seed, "extract_vision", oid)) for oid in ids[s : s + step]
            ]
            sel_xyz = np.concatenate([xyz[s + k][sub] for k, sub in enumerate(subsets)])
            sel_nrm = np.concatenate([normals[s + k][sub] for k, sub in enumerate(subsets)])
            pos, seg_x, cls_x = model_inputs(sel_xyz, sel_nrm, meta["input_up_axis"])
            pass_ids = (
                None
                if seg_ids is None
                else torch.cat([seg_ids[s + k].expand(len(sub), 1) for k, sub in enumerate(subsets)])
            )
            f_loc = local_features(seg, pos, seg_x, pass_ids).transpose(1, 2).numpy()  # (passes, per_pass, C)
            f_glob = global_features(cls, pos, cls_x).numpy()
            row = 0
            for k, sub in enumerate(subsets):
                m = len(sub)
                local[s + k, sub.reshape(-1)] = f_loc[row : row + m].reshape(-1, f_loc.shape[-1])
                glob.append(f_glob[row : row + m].mean(0))
                row += m
    return np.stack(glob).astype(np.float32), local, ids


# --- artefacts -------------------------------------------------------------------------------


def write_vision_features(
    path, object_ids: list[str], global_feat: np.ndarray, local_feat: np.ndarray, **parquet_kwargs
) -> None:
    """One VISION_FEATURES shard (one row per object; local rows aligned with the cloud's points).
    Row groups default to 64 objects (a row is ~256 KB at 2048 x 64 float16)."""
    from phygrasp.schemas import VISION_FEATURES, write_table

    n, p, c = local_feat.shape
    g = np.ascontiguousarray(global_feat, np.float32)
    offsets = lambda count, width: np.arange(0, count * width + 1, width, dtype=np.int32)  # noqa: E731
    glob = pa.ListArray.from_arrays(offsets(n, g.shape[1]), pa.array(g.reshape(-1)))
    rows = pa.ListArray.from_arrays(
        offsets(n * p, c), pa.array(np.ascontiguousarray(local_feat, np.float16).reshape(-1))
    )
    local = pa.ListArray.from_arrays(offsets(n, p), rows)
    table = pa.table({"object_id": pa.array(object_ids, pa.string()), "global": glob, "local": local})
    write_table(table, path, VISION_FEATURES, **{"row_group_size": 64, **parquet_kwargs})


def read_vision_features(path) -> tuple[list[str], np.ndarray, np.ndarray]:
    """object_ids, global (n, D_g) float32, local (n, P, D_l) float16 of a VISION_FEATURES shard."""
    from phygrasp.schemas import VISION_FEATURES, read_table

    table = read_table(path, VISION_FEATURES)
    n = table.num_rows
    glob = np.asarray(table.column("global").combine_chunks().flatten(), np.float32).reshape(n, -1)
    local_col = table.column("local").combine_chunks()
    p = len(local_col[0]) if n else 0
    local = np.asarray(local_col.flatten().flatten(), np.float16).reshape(n, p, -1)
    return table.column("object_id").to_pylist(), glob, local
