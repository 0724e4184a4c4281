"""Part-segmented objects: a synthetic generator that writes PartNet's data_v0 layout, one
reader for generated and real PartNet data, and one for folders of mesh files.

    generator.generate_dataset(...)   write synthetic objects in data_v0 layout
    partnet.read_object(...)          one data_v0 folder -> parts (z-up, metres) or a reject
    meshes.read_object(...)           one mesh file or folder of part files -> parts or a reject
    frames.object_frame(...)          units and up axis of outside mesh files (also phygrasp predict)
    catalog.build_objects(...)        a shard of objects -> per-part meshes + objects table rows
    load_parts(objects_dir, row)      the part meshes of one row of objects.parquet
"""

from __future__ import annotations

from pathlib import Path

import trimesh


def load_parts(objects_dir, row) -> list[trimesh.Trimesh]:
    """The part meshes of one object (a row of ``objects.parquet`` as a mapping), in metres, z-up."""
    base = Path(objects_dir)
    return [trimesh.load_mesh(base / rel, process=False) for rel in row["part_mesh_paths"]]
