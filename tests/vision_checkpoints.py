"""Random-weight checkpoints in openpoints' official format, for tests of the official-checkpoint paths."""

from __future__ import annotations

from pathlib import Path

import torch

from phygrasp.features import vision


def official_checkpoints(cfg: dict, out: Path) -> dict:
    """Random-weight official-format checkpoints ({"model": state_dict} .pth, ShapeNetPart's 50-part
    and ModelNet40's 40-class heads) of ``cfg``'s models in ``out``; returns ``cfg`` pointing at them."""
    resolved = vision.resolve_cfg(cfg)
    torch.manual_seed(2)
    paths = {}
    for kind, n_classes in (("seg", 50), ("cls", 40)):
        model = vision.build_model(resolved[f"{kind}_model"], n_classes)
        torch.save({"model": model.state_dict()}, Path(out) / f"{kind}.pth")
        paths[f"{kind}_checkpoint"] = str(Path(out) / f"{kind}.pth")
    return {**cfg, **paths}
