"""Pair validity from the observed cloud only (points + outward normals), for learned methods.

The labeller screens candidates on the exact mesh (docs/force-model.md §1); a method that predicts
pairs from a point cloud has only the cloud. ``CloudPairCheck`` applies the same three geometric
tests to it, with every contact taken as its nearest cloud point and that point's normal, so that
every learned method is checked on the same evidence:

- width: ``gripper.min_width <= |x_j - x_i| <= gripper.max_width`` (else ``too_wide`` /
  ``too_narrow``);
- antipodality: the closing axis a = (x_j - x_i) / |x_j - x_i| lies within ``antipodal_deg`` of
  both inward normals, -a . n_i >= cos and a . n_j >= cos (else ``not_antipodal``). The default,
  15 deg, is inside the friction cone of the least-friction material of the bundled table
  (mu 0.3: 16.7 deg), so the test holds whatever the material;
- pad fit (§1.6 on the cloud): a pad (sphere of ``gripper.contact_radius`` r) touching point i has
  its centre at x_i + r n_i; another cloud point closer than r - ``pad_tolerance`` to it means the
  pad cannot touch at x_i alone (else ``pad_collision``). The cloud is sparser than the mesh (a
  ~5 mm spacing on our objects), so the test can only miss surface between samples; a negative
  tolerance demands clearance beyond the pad's radius to make up for it.

Reason codes are tested in the order width, antipodality, pad fit (the first failure is reported).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from phygrasp.config import defaults
from phygrasp.gripper import Gripper

CHECK_REASONS = ("valid", "too_wide", "too_narrow", "not_antipodal", "pad_collision")
DEFAULTS = {
    k: v for k, v in defaults("inference", "pair_check").items() if k != "enabled"
}  # the schema documents each key


class CloudPairCheck:
    """The three tests on one object's cloud ``xyz`` (P, 3) with outward unit ``normals`` (P, 3)."""

    def __init__(
        self,
        xyz: np.ndarray,
        normals: np.ndarray,
        gripper: Gripper,
        antipodal_deg: float = DEFAULTS["antipodal_deg"],
        pad_tolerance: float = DEFAULTS["pad_tolerance"],
    ):
        self.xyz = np.asarray(xyz, np.float64)
        self.normals = np.asarray(normals, np.float64)
        self.gripper = gripper
        self.cos = float(np.cos(np.deg2rad(antipodal_deg)))
        self.tree = cKDTree(self.xyz)
        r = gripper.contact_radius
        # the nearest cloud point to each pad centre other than the one it touches (that one lies
        # exactly r away, so it would refuse every contact under a negative tolerance)
        distance, index = self.tree.query(self.xyz + r * self.normals, k=2)
        clearance = np.where(index[:, 0] == np.arange(len(self.xyz)), distance[:, 1], distance[:, 0])
        self.pad_clear = clearance >= r - pad_tolerance  # (P,) a pad fits at each cloud point

    def nearest(self, points: np.ndarray) -> np.ndarray:
        """(n,) index of the cloud point nearest each of ``points`` (n, 3)."""
        return self.tree.query(np.asarray(points, np.float64).reshape(-1, 3))[1].astype(np.int64)

    def antipodal_mask(self, i: np.ndarray, j: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(width (...), antipodal (...) bool) of cloud-index pairs ``i``, ``j`` (broadcast)."""
        d = self.xyz[j] - self.xyz[i]
        width = np.linalg.norm(d, axis=-1)
        axis = d / np.maximum(width, 1e-12)[..., None]
        ok = (-np.sum(axis * self.normals[i], -1) >= self.cos) & (np.sum(axis * self.normals[j], -1) >= self.cos)
        return width, ok

    def valid_mask(self, i: np.ndarray, j: np.ndarray) -> np.ndarray:
        """Whether each cloud-index pair (i, j) (broadcast) passes all three tests."""
        width, anti = self.antipodal_mask(i, j)
        fits = (width >= self.gripper.min_width) & (width <= self.gripper.max_width)
        return fits & anti & self.pad_clear[i] & self.pad_clear[j]

    def reasons(self, i: np.ndarray, j: np.ndarray) -> np.ndarray:
        """(n,) index into CHECK_REASONS of each cloud-index pair (first failed test)."""
        i, j = np.asarray(i, np.int64), np.asarray(j, np.int64)
        width, anti = self.antipodal_mask(i, j)
        code = np.zeros(len(i), np.int8)
        pads = self.pad_clear[i] & self.pad_clear[j]
        for name, failed in (
            ("pad_collision", ~pads),
            ("not_antipodal", ~anti),
            ("too_narrow", width < self.gripper.min_width),
            ("too_wide", width > self.gripper.max_width),
        ):  # last assignment wins: width first
            code[failed] = CHECK_REASONS.index(name)
        return code

    def check_contacts(self, p1: np.ndarray, p2: np.ndarray) -> np.ndarray:
        """CHECK_REASONS index of contact pairs given as points (n, 3), snapped to the cloud."""
        return self.reasons(self.nearest(p1), self.nearest(p2))
