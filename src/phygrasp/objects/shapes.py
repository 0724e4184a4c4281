"""Closed, outward-wound mesh primitives for the procedural object generator.

Every solid here is a *loft*: a cyclic sequence of rings (equal point counts) joined by quad strips.
A ring collapsed to one point is a pole and closes the surface with a triangle fan. This one
construction gives solids of revolution from a closed (r, z) profile (hollow cups, rings, discs),
solid or hollow tubes swept along a 3D path (banana, handles, spouts) and prisms of star-shaped
outlines (blades). Results are watertight with consistent outward winding by construction; the
volume sign decides the orientation once, so callers need not care which way they listed points.
"""

from __future__ import annotations

import numpy as np
import trimesh

POLE_TOL = 1e-12  # m; a ring whose points all lie within this of each other is a single pole


def loft(rings: np.ndarray) -> trimesh.Trimesh:
    """Closed surface through a cyclic sequence of rings, shape (K, S, 3).

    Ring k is joined to ring k+1 (and the last to the first) by S quads. Rings collapsed to a point
    are merged into one vertex, turning their quads into a fan; quads between two poles vanish.
    """
    rings = np.asarray(rings, dtype=float)
    n_rings, sides = rings.shape[:2]
    is_pole = np.ptp(rings, axis=1).max(axis=1) < POLE_TOL
    index = np.arange(n_rings * sides).reshape(n_rings, sides)
    index[is_pole] = index[is_pole, :1]  # every point of a pole -> its first point
    k0, s0 = np.meshgrid(np.arange(n_rings), np.arange(sides), indexing="ij")
    k1, s1 = (k0 + 1) % n_rings, (s0 + 1) % sides
    a, b, c, d = index[k0, s0], index[k0, s1], index[k1, s1], index[k1, s0]
    faces = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    keep = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])
    faces = faces[keep]
    used, faces = np.unique(faces, return_inverse=True)
    mesh = trimesh.Trimesh(rings.reshape(-1, 3)[used], faces.reshape(-1, 3), process=False)
    if mesh.volume < 0:
        mesh.invert()
    return mesh


def revolve(profile, sections: int = 48) -> trimesh.Trimesh:
    """Solid of revolution about z of a closed, simple (r, z) polygon (first point not repeated).

    Points with r = 0 become poles, so a profile may touch the axis (discs, cups with a bottom) or
    stay off it (rings, open-ended shells).
    """
    profile = np.asarray(profile, dtype=float)
    theta = np.linspace(0.0, 2 * np.pi, sections, endpoint=False)
    r = np.where(profile[:, 0] < POLE_TOL, 0.0, profile[:, 0])
    rings = np.stack(
        [r[:, None] * np.cos(theta), r[:, None] * np.sin(theta), np.broadcast_to(profile[:, 1:2], (len(r), sections))],
        axis=-1,
    )
    return loft(rings)


def circle(sides: int) -> np.ndarray:
    """Unit circle outline, shape (sides, 2)."""
    t = np.linspace(0.0, 2 * np.pi, sides, endpoint=False)
    return np.column_stack([np.cos(t), np.sin(t)])


def superellipse(sides: int, power: float = 4.0) -> np.ndarray:
    """Unit rounded-square outline |x|^p + |y|^p = 1, shape (sides, 2); p=2 is a circle."""
    c = circle(sides)
    return np.sign(c) * np.abs(c) ** (2.0 / power)


def frames(path: np.ndarray, hint=None) -> tuple[np.ndarray, np.ndarray]:
    """Rotation-minimising (normal, binormal) frames along a polyline (parallel transport).

    ``hint`` fixes the first normal (its part perpendicular to the first tangent), so that a
    non-circular section can be oriented, e.g. a flat handle lying in a chosen plane.
    """
    tangent = np.gradient(path, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    if hint is None:
        hint = np.eye(3)[np.argmin(np.abs(tangent[0]))]
    normals = np.empty_like(path)
    n = np.asarray(hint, float) - np.dot(hint, tangent[0]) * tangent[0]
    for i, t in enumerate(tangent):  # sequential by nature: each frame transports the previous one
        n = n - np.dot(n, t) * t
        n /= np.linalg.norm(n)
        normals[i] = n
    return normals, np.cross(tangent, normals)


def sweep(path, section, scale=1.0, *, inner=None, hint=None) -> trimesh.Trimesh:
    """A section outline swept along a 3D path into a closed solid.

    section: (S, 2) star-shaped outline (about its origin) in the local (normal, binormal) plane;
    scale: scalar, (n,) or (n, 2) per path point; inner: the same for a hollow tube's bore (then the
    ends are annuli), else the ends are flat caps.
    """
    path = np.asarray(path, dtype=float)
    normal, binormal = frames(path, hint)

    def rings(s):
        s = np.broadcast_to(np.asarray(s, float).reshape(-1, 1) if np.ndim(s) == 1 else s, (len(path), 2))
        local = section[None, :, :] * s[:, None, :]
        return path[:, None, :] + local[..., :1] * normal[:, None, :] + local[..., 1:] * binormal[:, None, :]

    outer = rings(scale)
    if inner is None:
        start = np.broadcast_to(path[0], outer[0].shape)
        end = np.broadcast_to(path[-1], outer[0].shape)
        return loft(np.concatenate([start[None], outer, end[None]]))
    return loft(np.concatenate([outer, rings(inner)[::-1]]))


def tube(path, radius, sides: int = 20, wall: float | None = None, hint=None) -> trimesh.Trimesh:
    """Round tube along ``path`` with per-point ``radius``; solid, or hollow with ``wall`` thickness."""
    radius = np.asarray(radius, dtype=float)
    return sweep(path, circle(sides), radius, inner=None if wall is None else radius - wall, hint=hint)


def prism(outline, z0: float, z1: float) -> trimesh.Trimesh:
    """Star-shaped (about its vertex mean) xy outline extruded from z0 to z1."""
    outline = np.asarray(outline, dtype=float)
    centre = outline.mean(axis=0)
    ring = lambda pts, z: np.column_stack([pts, np.full(len(pts), z)])  # noqa: E731
    pole = lambda z: ring(np.broadcast_to(centre, outline.shape), z)  # noqa: E731
    return loft(np.stack([pole(z0), ring(outline, z0), ring(outline, z1), pole(z1)]))


def box(lo, hi) -> trimesh.Trimesh:
    """Axis-aligned box between corners ``lo`` and ``hi``."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    mesh = trimesh.creation.box(extents=hi - lo)
    mesh.apply_translation((lo + hi) / 2)
    return mesh


def bezier(p0, p1, p2, p3, n: int = 32) -> np.ndarray:
    """Cubic Bezier curve through control points, n samples, shape (n, 3)."""
    t = np.linspace(0.0, 1.0, n)[:, None]
    pts = [np.asarray(p, float) for p in (p0, p1, p2, p3)]
    return (1 - t) ** 3 * pts[0] + 3 * (1 - t) ** 2 * t * pts[1] + 3 * (1 - t) * t**2 * pts[2] + t**3 * pts[3]


def union(*meshes: trimesh.Trimesh) -> trimesh.Trimesh:
    """Boolean union (manifold3d) of overlapping closed meshes into one closed mesh."""
    return trimesh.boolean.union(list(meshes), engine="manifold")


def transformed(mesh: trimesh.Trimesh, matrix) -> trimesh.Trimesh:
    """A copy of ``mesh`` under a rigid 4x4 transform."""
    out = mesh.copy()
    out.apply_transform(matrix)
    return out


def rotation(angle: float, axis) -> np.ndarray:
    """4x4 rotation by ``angle`` (rad) about ``axis`` through the origin."""
    return trimesh.transformations.rotation_matrix(angle, axis)


def is_solid(mesh: trimesh.Trimesh) -> bool:
    """Closed, consistently wound, outward (positive volume)."""
    return bool(mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0)
