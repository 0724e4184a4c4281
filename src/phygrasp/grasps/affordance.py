"""Grasp affordance maps on a point cloud: a normalised sum of isotropic Gaussians centred on the
positive contacts (paper §III-B, Fig. 6 left). sigma = sigma_rel x the object's bounding-box
diagonal, so the map does not depend on the object's absolute size (the authors used sigma = 0.1
on ~1 m objects, i.e. ~10 % of the size; our default 0.05 keeps neighbouring parts apart)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.distance import cdist


def affordance_map(points: np.ndarray, contacts: np.ndarray, sigma: float, chunk: int = 1024) -> np.ndarray:
    """Per point of ``points`` (P, 3): sum over ``contacts`` (C, 3) of exp(-d^2 / (2 sigma^2)),
    divided by its maximum, so values lie in [0, 1]; all zeros when there are no contacts."""
    if sigma <= 0:
        raise ValueError(f"sigma must be positive, got {sigma}")
    out = np.zeros(len(points))
    for start in range(0, len(contacts), chunk):
        d2 = cdist(points, contacts[start : start + chunk], "sqeuclidean")  # exact differences, one C loop
        np.multiply(d2, -0.5 / sigma**2, out=d2)
        out += np.exp(d2, out=d2).sum(axis=1)
    peak = out.max() if out.size else 0.0
    return (out / peak if peak > 0 else out).astype(np.float32)
