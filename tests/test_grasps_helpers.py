"""Tiny test objects for the grasps tests (no tests here): a box, and a two-part hammer whose
wooden handle runs into the steel head (overlapping parts, like PartNet), written in the
objects-table form (part meshes as .ply files) with matching instance rows."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa
import trimesh

from phygrasp.schemas import INSTANCES, OBJECTS

HEAD_CENTER = np.array([0.25, 0.0, 0.02])
HEAD_EXTENTS = np.array([0.03, 0.08, 0.03])
HANDLE_RADIUS = 0.012


def box_parts(extents=(0.06, 0.04, 0.1)) -> list[trimesh.Trimesh]:
    """One box part centred at the origin."""
    return [trimesh.creation.box(extents=extents)]


def hammer_parts() -> list[trimesh.Trimesh]:
    """[head, handle]: a 3 x 8 x 3 cm head at x = 0.25 and a 25 cm handle along x whose end
    (x in [0.235, 0.25]) lies inside the head."""
    head = trimesh.creation.box(extents=HEAD_EXTENTS)
    head.apply_translation(HEAD_CENTER)
    handle = trimesh.creation.cylinder(radius=HANDLE_RADIUS, height=0.25, sections=32)
    handle.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
    handle.apply_translation([0.125, 0.0, 0.02])
    return [head, handle]


def write_object(tmp: Path, object_id: str, parts: list[trimesh.Trimesh], names: list[str]) -> dict:
    """Write ``parts`` as .ply under ``tmp`` and return the OBJECTS row."""
    rel = []
    for name, mesh in zip(names, parts):
        path = Path(object_id) / f"{name}.ply"
        (tmp / object_id).mkdir(parents=True, exist_ok=True)
        mesh.export(tmp / path)
        rel.append(str(path))
    lo = np.min([m.bounds[0] for m in parts], axis=0)
    hi = np.max([m.bounds[1] for m in parts], axis=0)
    return {
        "object_id": object_id,
        "category": "test",
        "source": "synthetic",
        "model_id": None,
        "split": None,
        "scale": 1.0,
        "n_parts": len(parts),
        "part_names": names,
        "part_mesh_paths": rel,
        "part_watertight": [bool(m.is_watertight) for m in parts],
        "part_volume_method": ["mesh"] * len(parts),
        "part_volume": [float(m.volume) for m in parts],
        "part_centroid": [m.center_mass.tolist() for m in parts],
        "part_unit_inertia": [np.asarray(m.moment_inertia).ravel().tolist() for m in parts],
        "part_area": [float(m.area) for m in parts],
        "bounds_min": lo.tolist(),
        "extents": (hi - lo).tolist(),
    }


def instance(obj: dict, index: int, friction, density, max_force, preference=None) -> dict:
    """An INSTANCES row for ``obj`` with the given per-part values (mass and COM from volumes)."""
    n = obj["n_parts"]
    mass_parts = np.asarray(density, float) * np.asarray(obj["part_volume"])
    com = (mass_parts[:, None] * np.asarray(obj["part_centroid"])).sum(0) / mass_parts.sum()
    pref = np.ones(n) / n if preference is None else np.asarray(preference, float) / np.sum(preference)
    return {
        "instance_id": f"{obj['object_id']}:{index}",
        "object_id": obj["object_id"],
        "category": obj["category"],
        "config_index": index,
        "part_names": obj["part_names"],
        "part_material": ["test"] * n,
        "part_friction": list(map(float, friction)),
        "part_density": list(map(float, density)),
        "part_fragility": [3] * n,
        "part_max_force": list(map(float, max_force)),
        "has_preference": preference is not None,
        "part_preference": pref.tolist(),
        "part_mass": mass_parts.tolist(),
        "mass": float(mass_parts.sum()),
        "com": com.tolist(),
        "inertia": np.eye(3).ravel().tolist(),
    }


def tables(objects: list[dict], instances: list[dict]) -> tuple[pa.Table, pa.Table]:
    return pa.Table.from_pylist(objects, schema=OBJECTS), pa.Table.from_pylist(instances, schema=INSTANCES)
