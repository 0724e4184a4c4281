"""Safetensors checkpoints (never pickle) written atomically.

A checkpoint is ONE file: tensors plus a JSON document in the safetensors header metadata
(config, epoch, metrics, the scheduler state and the optimizer's non-tensor state), written to a
temporary file and moved into place with ``os.replace``, so a killed job leaves either the previous
checkpoint or the new one, never a torn pair. A human-readable copy of the JSON is written next to
it (``<name>.json``) after the checkpoint itself; the file inside the checkpoint is authoritative.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import torch
from safetensors import safe_open
from safetensors.torch import load_file, save_file

META_KEY = "phygrasp"


@dataclass(frozen=True)
class TrainedModels:
    """What a trained PhyGrasp predicts with: the bridge network's folder, the vision models' folder
    (None: the config's official checkpoints), a language-features file of its training, whose
    metadata name the LM, layer and pooling (None: the configured ones), and its force head's
    folder (None: no head, grasps close at the gripper's fixed force)."""

    model: Path
    vision: Path | None
    language: Path | None
    force_head: Path | None = None


def _atomic_write_text(path: Path, text: str) -> None:
    tmp = path.with_name(f"{path.name}.tmp-{os.getpid()}")
    tmp.write_text(text)
    os.replace(tmp, path)


def save_checkpoint(path: Path, tensors: dict[str, torch.Tensor], meta: dict) -> None:
    """Write ``tensors`` and the JSON-able ``meta`` to ``path`` atomically, plus ``path``.json."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps(meta, sort_keys=True)
    tmp = path.with_name(f"{path.name}.tmp-{os.getpid()}")
    save_file({k: v.detach().contiguous().cpu() for k, v in tensors.items()}, str(tmp), metadata={META_KEY: text})
    os.replace(tmp, path)
    _atomic_write_text(path.with_suffix(".json"), json.dumps(meta, indent=1, sort_keys=True))


def read_meta(path: Path) -> dict:
    """The JSON document stored in a checkpoint's header (without loading its tensors)."""
    with safe_open(str(path), framework="pt") as f:
        return json.loads(f.metadata()[META_KEY])


def load_checkpoint(path: Path, device: str = "cpu") -> tuple[dict[str, torch.Tensor], dict]:
    """(tensors, meta) of a checkpoint written by ``save_checkpoint``."""
    return load_file(str(path), device=device), read_meta(path)


def optimizer_tensors(optimizer: torch.optim.Optimizer) -> tuple[dict[str, torch.Tensor], list[dict]]:
    """Split an optimizer's state into tensors ("optim.<param>.<key>") and JSON param groups."""
    state = optimizer.state_dict()
    tensors = {f"optim.{p}.{k}": v for p, s in state["state"].items() for k, v in s.items()}
    return tensors, state["param_groups"]


def restore_optimizer(optimizer: torch.optim.Optimizer, tensors: dict[str, torch.Tensor], groups: list[dict]) -> None:
    """Inverse of ``optimizer_tensors``."""
    state: dict[int, dict] = {}
    for name, value in tensors.items():
        if name.startswith("optim."):
            _, p, k = name.split(".", 2)
            state.setdefault(int(p), {})[k] = value
    for g in groups:
        if "betas" in g:
            g["betas"] = tuple(g["betas"])
    optimizer.load_state_dict({"state": state, "param_groups": groups})
