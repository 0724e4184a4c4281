"""Grasp affordance maps on a point cloud: a normalised sum of isotropic Gaussians centred on the
positive contacts (paper §III-B, Fig. 6 left). sigma = sigma_rel x the object's bounding-box
diagonal, so the map does not depend on the object's absolute size (the authors used sigma = 0.1
on ~1 m objects, i.e. ~10 % of the size; our default 0.05 keeps neighbouring parts apart).

Entry points: ``affordance_map`` (the ground truth from contacts), ``smoothing_kernel`` and
``smooth_map`` (a Gaussian average of any per-point map over the cloud, as inference applies to
the network's predicted map)."""

from __future__ import annotations

import numpy as np
from scipy import sparse
from scipy.spatial import cKDTree
from scipy.spatial.distance import cdist

KERNEL_RADIUS = 3.0  # smoothing weights are cut off beyond this many sigmas (below 1.2 % of the peak)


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


def smoothing_kernel(points: np.ndarray, sigma_rel: float) -> sparse.csr_matrix:
    """(P, P) row-stochastic weights exp(-d^2 / (2 sigma^2)) between the points of a (P, 3) cloud
    within ``KERNEL_RADIUS`` sigma of each other, sigma = ``sigma_rel`` x the cloud's
    bounding-box diagonal (each row sums to 1; a point always weighs itself)."""
    points = np.asarray(points, np.float64)
    sigma = sigma_rel * float(np.linalg.norm(np.ptp(points, axis=0)))
    if sigma <= 0:
        raise ValueError(f"smoothing needs a positive sigma, got {sigma} ({sigma_rel} x the cloud's diagonal)")
    tree = cKDTree(points)
    near = tree.sparse_distance_matrix(tree, KERNEL_RADIUS * sigma, output_type="ndarray")  # includes (i, i)
    weights = np.exp(-0.5 * (near["v"] / sigma) ** 2)
    kernel = sparse.csr_matrix((weights, (near["i"], near["j"])), shape=(len(points), len(points)))
    return sparse.diags(1.0 / np.asarray(kernel.sum(axis=1)).ravel()) @ kernel


def smooth_map(values: np.ndarray, kernel: sparse.csr_matrix) -> np.ndarray:
    """The (P,) map ``values`` averaged with a ``smoothing_kernel`` of its cloud."""
    return kernel @ np.asarray(values, np.float64)
