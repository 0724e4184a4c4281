"""Part-segmented objects: a synthetic generator that writes PartNet's data_v0 layout, one
reader for generated and real PartNet data, and one for folders of mesh files.

    generator.generate_dataset(...)   write synthetic objects in data_v0 layout
    partnet.read_object(...)          one data_v0 folder -> parts (z-up, metres) or a reject
    meshes.read_object(...)           one mesh file or folder of part files -> parts or a reject
    frames.object_frame(...)          units and up axis of outside mesh files (also phygrasp predict)
    catalog.build_objects(...)        a shard of objects -> per-part meshes + objects table rows
    load_parts(objects_dir, row)      the part meshes of one row of objects.parquet
    mesh_base(objects_file, ...)      the folder a table's part paths are relative to, checked
                                      against the mesh folders a job declares
"""

from __future__ import annotations

import os
from pathlib import Path

import trimesh


def load_parts(objects_dir, row) -> list[trimesh.Trimesh]:
    """The part meshes of one object (a row of ``objects.parquet`` as a mapping), in metres, z-up."""
    base = Path(objects_dir)
    return [trimesh.load_mesh(base / rel, process=False) for rel in row["part_mesh_paths"]]


def mesh_base(objects_file, mesh_dirs, objects) -> Path:
    """The folder ``objects_file``'s ``part_mesh_paths`` are relative to (its own, ``schemas.OBJECTS``),
    once every part mesh of ``objects`` (its table) is found to lie in one of ``mesh_dirs`` (a folder
    or a list: the mesh folders the job declares), so a job reads only meshes it declared.
    ValueError names the first part that lies elsewhere."""
    base = Path(objects_file).parent
    dirs = [mesh_dirs] if isinstance(mesh_dirs, str | os.PathLike) else list(mesh_dirs)
    declared = [os.path.abspath(d) for d in dirs]
    for oid, paths in zip(objects.column("object_id").to_pylist(), objects.column("part_mesh_paths").to_pylist()):
        for rel in paths:
            path = os.path.abspath(base / rel)
            if not any(os.path.commonpath([path, d]) == d for d in declared):
                raise ValueError(f"object {oid}: part mesh {base / rel} is outside the declared mesh folders {dirs}")
    return base
