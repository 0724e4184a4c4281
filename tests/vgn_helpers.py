"""Synthetic scenes for the VGN tests: boxes with geometric pair labels."""

import numpy as np
import pyarrow as pa
import trimesh

from phygrasp.schemas import vec3
from phygrasp.vgn.tsdf import Volume, build_tsdf


def box(extents, offset=(0.0, 0.0, 0.0)):
    m = trimesh.creation.box(extents=extents)
    m.apply_translation(np.asarray(offset) + np.asarray(extents) / 2)
    return m


def box_pairs(extents, offset, rng, n=200):
    """Pairs across each axis of a box through random interior points: positive across the axes
    narrower than 8 cm, negative across the others (too wide)."""
    ext, lo = np.asarray(extents), np.asarray(offset)
    pos, neg = [], []
    for axis in range(3):
        c = lo + rng.uniform(0.2, 0.8, (n, 3)) * ext
        p1, p2 = c.copy(), c.copy()
        p1[:, axis], p2[:, axis] = lo[axis], lo[axis] + ext[axis]
        (pos if ext[axis] < 0.08 else neg).append((p1, p2))
    cat = lambda xs, i: np.concatenate([x[i] for x in xs]) if xs else np.zeros((0, 3))
    return (cat(pos, 0), cat(pos, 1)), (cat(neg, 0), cat(neg, 1))


SCENES = {
    "a": ((0.04, 0.12, 0.10), (0.0, 0.0, 0.0)),
    "b": ((0.12, 0.05, 0.09), (0.01, -0.02, 0.0)),
    "c": ((0.10, 0.11, 0.03), (-0.03, 0.0, 0.02)),
    "d": ((0.06, 0.13, 0.12), (0.0, 0.0, 0.0)),
}


def scenes(seed=0, names=tuple(SCENES)):
    """(volumes, parts per object, GRASPS-like table, SPLITS-like table): every scene in train and val."""
    rng = np.random.default_rng(seed)
    volumes, parts, rows, split_rows = {}, {}, [], []
    for name in names:
        ext, off = SCENES[name]
        mesh = box(ext, off)
        parts[name] = [mesh]
        volumes[name] = Volume(*build_tsdf([mesh]))
        (pp1, pp2), (np1, np2) = box_pairs(ext, off, rng)
        rows.append({"instance_id": f"{name}:0", "object_id": name, "pos_p1": pp1.tolist(), "pos_p2": pp2.tolist(),
                     "neg_p1": np1.tolist(), "neg_p2": np2.tolist()})
        split_rows.append({"instance_id": f"{name}:0", "object_id": name, "split": "train"})
        split_rows.append({"instance_id": f"{name}:1", "object_id": name, "split": "val"})
        rows.append({**rows[-1], "instance_id": f"{name}:1"})
    schema = pa.schema([("instance_id", pa.string()), ("object_id", pa.string())]
                       + [(f"{k}_{p}", pa.list_(vec3)) for k in ("pos", "neg") for p in ("p1", "p2")])
    return volumes, parts, pa.Table.from_pylist(rows, schema=schema), pa.Table.from_pylist(split_rows)
