"""Mesh files from outside the workflow: their coordinates -> metres, z-up, and what that assumed.
Shared by the ``meshes`` object source (``phygrasp.objects.meshes``) and ``phygrasp predict``.

    object_frame(vertices, paths, units, up, size)   rotation, scale to metres, and the assumptions in words

``up``: z | y | auto (y for glTF / GLB, whose specification makes +y up; z for every other format).
``units``: m | cm | mm | auto (millimetres when the bounding-box diagonal exceeds ``MM_DIAGONAL``
file units, else metres); a real ``size`` (metres, the largest bounding-box extent) overrides them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from phygrasp.objects.partnet import Y_UP_TO_Z_UP, size_scale

UNITS = {"m": 1.0, "cm": 1e-2, "mm": 1e-3}
UP_ROTATIONS = {"z": np.eye(3), "y": Y_UP_TO_Z_UP}
MM_DIAGONAL = 5.0  # units auto: a bounding-box diagonal above this many file units means millimetres
Y_UP_SUFFIXES = (".glb", ".gltf")  # glTF 2.0: "+Y is up"


@dataclass(frozen=True)
class Frame:
    """File coordinates -> object frame: ``vertices @ rotation.T * scale`` is in metres, z-up."""

    up_axis: str  # "z" | "y", the file's
    rotation: np.ndarray  # (3, 3), UP_ROTATIONS[up_axis]
    scale: float  # file units -> metres
    units: str  # what the scale assumed, in words
    up: str  # the up axis assumed, in words

    @property
    def transform(self) -> np.ndarray:
        """(4, 4) homogeneous form of ``scale * rotation``."""
        transform = np.eye(4)
        transform[:3, :3] = self.scale * self.rotation
        return transform


def object_frame(vertices: np.ndarray, paths: list[Path], units: str, up: str, size: float | None = None) -> Frame:
    """The frame of an object read from ``paths`` (its file, or its part files) with ``vertices``
    (all of them, file coordinates). ``size`` (metres) rescales instead of ``units``."""
    if up == "auto":
        gltf = all(Path(p).suffix.lower() in Y_UP_SUFFIXES for p in paths)
        axis, up_note = ("y", "y (auto: glTF is y-up by specification)") if gltf else ("z", "z (auto: not glTF)")
    else:
        axis, up_note = up, f"{up} (given)"
    if size is not None:
        if not size > 0:
            raise ValueError(f"size {size} m is not positive")
        scale = size_scale(vertices, size)
        units_note = f"rescaled x{scale:.4g}: largest extent {size:g} m"
    elif units == "auto":
        diagonal = float(np.linalg.norm(np.ptp(vertices, axis=0)))
        detected = "mm" if diagonal > MM_DIAGONAL else "m"
        scale = UNITS[detected]
        units_note = f"{detected} (auto: bounding-box diagonal {diagonal:.4g} {'>' if detected == 'mm' else '<='} {MM_DIAGONAL:g})"
    else:
        scale, units_note = UNITS[units], f"{units} (given)"
    return Frame(axis, UP_ROTATIONS[axis], scale, units_note, up_note)
