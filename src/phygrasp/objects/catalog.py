"""A shard of objects (data_v0 folders or mesh files) -> per-part PLY meshes + rows of the objects
table (and rejects)."""

from __future__ import annotations

import json
import logging
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pyarrow as pa

from phygrasp.objects import meshes as mesh_files
from phygrasp.objects.partnet import ObjectRejected, SegmentedObject, read_object, read_splits, snake_case
from phygrasp.rng import shard_members, stable_hash
from phygrasp.schemas import OBJECTS, REJECTS

log = logging.getLogger(__name__)
STAGE = "objects"


def select_objects(
    categories_by_id: dict[str, str], categories: list[str] | None, per_category: int, seed: int
) -> list[str]:
    """The ids to use of ``categories_by_id`` (id -> snake_case category, "" = unknown): at most
    ``per_category`` per category (a seeded, order-independent choice), only ``categories`` when
    given. Ids of unknown category are always kept, so that the reader records them as rejects."""
    wanted = {snake_case(c) for c in categories} if categories else None
    by_category: dict[str, list[str]] = {}
    for object_id, category in sorted(categories_by_id.items()):
        if category and wanted is not None and category not in wanted:
            continue
        by_category.setdefault(category, []).append(object_id)
    chosen = []
    for category, ids in by_category.items():
        ids = sorted(ids, key=lambda i: stable_hash(seed, "objects", i))
        chosen += ids if category == "" else ids[:per_category]
    return sorted(chosen)


def list_objects(root: Path, categories: list[str] | None, per_category: int, seed: int) -> list[str]:
    """The anno_ids to use of the data_v0 folders under ``root`` (:func:`select_objects`); folders
    whose meta.json cannot be read are kept, so that the reader records them as rejects."""
    categories_by_id = {}
    for folder in Path(root).iterdir():
        if not folder.is_dir():
            continue
        try:
            category = snake_case(json.loads((folder / "meta.json").read_text())["model_cat"])
        except (OSError, ValueError, KeyError, TypeError, AttributeError):
            category = ""  # unreadable: always listed, rejected later with its reason
        categories_by_id[folder.name] = category
    return select_objects(categories_by_id, categories, per_category, seed)


def tabulate_objects(
    ids: list[str],
    read: Callable[[str], SegmentedObject],
    out_dir: Path,
    mesh_subdir: str,
    source: str,
    splits: dict[str, str],
    progress=None,
) -> tuple[pa.Table, pa.Table]:
    """``read`` each id, write its parts as ``out_dir/mesh_subdir/<object_id>/<i>.ply`` and return
    (objects rows, rejects rows). An object ``read`` rejects becomes a reject; nothing else is affected."""
    out_dir = Path(out_dir)
    rows, rejects = [], []
    for n, anno_id in enumerate(ids):
        try:
            obj = read(anno_id)
        except ObjectRejected as exc:
            log.warning("reject %s: %s", anno_id, exc)
            rejects.append({"id": anno_id, "stage": STAGE, "reason": exc.reason, "detail": exc.detail})
            continue
        mesh_dir = out_dir / mesh_subdir / obj.object_id
        mesh_dir.mkdir(parents=True, exist_ok=True)
        paths = []
        for i, part in enumerate(obj.parts):
            rel = f"{mesh_subdir}/{obj.object_id}/{i:02d}.ply"
            part.mesh.export(out_dir / rel)
            paths.append(rel)
        vertices = np.concatenate([p.mesh.vertices for p in obj.parts])
        lo, hi = vertices.min(0), vertices.max(0)
        rows.append(
            {
                "object_id": obj.object_id,
                "category": obj.category,
                "source": source,
                "model_id": obj.model_id,
                "split": splits.get(obj.object_id),
                "scale": obj.scale,
                "n_parts": len(obj.parts),
                "part_names": [p.name for p in obj.parts],
                "part_mesh_paths": paths,
                "part_watertight": [p.watertight for p in obj.parts],
                "part_volume_method": [p.volume_method for p in obj.parts],
                "part_volume": [p.volume for p in obj.parts],
                "part_centroid": [p.centroid.tolist() for p in obj.parts],
                "part_unit_inertia": [p.unit_inertia.ravel().tolist() for p in obj.parts],
                "part_area": [float(p.mesh.area) for p in obj.parts],
                "bounds_min": lo.tolist(),
                "extents": (hi - lo).tolist(),
            }
        )
        if progress:
            progress(n + 1, len(ids))
    return (pa.Table.from_pylist(rows, schema=OBJECTS), pa.Table.from_pylist(rejects, schema=REJECTS))


def build_objects(
    root: Path,
    anno_ids: list[str],
    out_dir: Path,
    mesh_subdir: str,
    real_size: dict[str, float],
    default_real_size: float,
    source: str,
    progress=None,
) -> tuple[pa.Table, pa.Table]:
    """:func:`tabulate_objects` of the data_v0 folders ``root/<anno_id>`` (generated or PartNet)."""
    root = Path(root)
    return tabulate_objects(
        anno_ids,
        lambda anno_id: read_object(root / anno_id, real_size, default_real_size),
        out_dir,
        mesh_subdir,
        source,
        read_splits(root),
        progress,
    )


def read_shard(
    root: Path,
    shard: int,
    n_shards: int,
    out_table: Path,
    out_rejects: Path,
    meshes_dir: Path,
    categories,
    per_category: int,
    real_size: dict,
    default_real_size: float,
    source: str,
    seed: int,
    meshes: dict | None = None,
) -> dict:
    """The ``read_objects`` job: one shard of the listed objects -> table, rejects, meshes. ``root``
    holds data_v0 folders, or mesh files when ``source`` is "meshes" (``meshes``: the
    objects.meshes settings)."""
    from phygrasp.schemas import write_table

    out_table = Path(out_table)
    if source == "meshes":
        entries = mesh_files.list_entries(root, meshes["manifest"])
        ids = select_objects({i: e.category for i, e in entries.items()}, categories, per_category, seed)
        read = lambda i: mesh_files.read_object(entries[i], meshes, real_size, default_real_size)  # noqa: E731
        splits = {}
    else:
        ids = list_objects(root, categories, per_category, seed)
        read = lambda i: read_object(Path(root) / i, real_size, default_real_size)  # noqa: E731
        splits = read_splits(root)
    ids = shard_members(ids, shard, n_shards)
    objects_dir = out_table.parent
    subdir = Path(meshes_dir).resolve().relative_to(objects_dir.resolve()).as_posix()
    Path(meshes_dir).mkdir(parents=True, exist_ok=True)
    table, rejects = tabulate_objects(
        ids,
        read,
        objects_dir,
        subdir,
        source,
        splits,
        progress=lambda i, n: i % 50 == 0 and log.info("read %d/%d objects", i, n),
    )
    write_table(table, out_table, OBJECTS)
    write_table(rejects, out_rejects, REJECTS)
    return {"objects": table.num_rows, "rejects": rejects.num_rows, "listed": len(ids)}
