"""Small synthetic bridge-network inputs with a learnable signal, for tests and the benchmark.

Objects are trimesh boxes and cylinders (5-15 cm), split into a bottom part 0 and a top part 1 at
mid-height. Clouds are area-uniform surface samples with face normals. Local features are a fixed
random projection of (xyz, normal, part) plus noise; global features a projection of the extents
plus noise. Each object has a few "configurations" (instances): the language feature encodes which
part is preferred, the positives are antipodal pairs (opposed normals along the closing line,
within the gripper width) whose anchor lies on the preferred part, the negatives random pairs that
are not, and the affordance map is the Gaussian map of the positive contacts. The tables follow the
real schemas (VISION_FEATURES, LANGUAGE_FEATURES, GRASPS, SPLITS, CLOUDS).
"""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import trimesh

from phygrasp.grasps.affordance import affordance_map
from phygrasp.rng import rng_for
from phygrasp.schemas import CLOUDS, GRASP_REASONS, GRASPS, LANGUAGE_FEATURES, SPLITS, VISION_FEATURES


def _cloud(kind: str, rng: np.random.Generator, n_points: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """xyz, normals, part_index of a random box or cylinder standing on z = 0."""
    if kind == "box":
        mesh = trimesh.creation.box(extents=rng.uniform(0.03, 0.12, 3))
    else:
        mesh = trimesh.creation.cylinder(radius=rng.uniform(0.015, 0.05), height=rng.uniform(0.05, 0.15), sections=24)
    mesh.apply_translation([0.0, 0.0, -mesh.bounds[0, 2]])
    xyz, faces = trimesh.sample.sample_surface(mesh, n_points, seed=rng)
    normals = mesh.face_normals[faces]
    part = (xyz[:, 2] > 0.5 * mesh.bounds[1, 2]).astype(np.int16)
    return xyz.astype(np.float32), normals.astype(np.float32), part


def antipodal_pairs(
    xyz: np.ndarray, normals: np.ndarray, anchors: np.ndarray, max_width: float, cos_tol: float = np.cos(np.deg2rad(12))
) -> np.ndarray:
    """(M, 2) pairs (anchor, partner): the partner is the nearest point whose normal and the
    closing line both oppose the anchor's normal within the tolerance."""
    d = xyz[None, :, :] - xyz[anchors][:, None, :]
    dist = np.linalg.norm(d, axis=2)
    u = d / np.maximum(dist, 1e-9)[..., None]
    ok = (
        (np.einsum("apk,ak->ap", u, -normals[anchors]) > cos_tol)
        & (np.einsum("apk,pk->ap", u, normals) > cos_tol)
        & (dist > 1e-3)
        & (dist <= max_width)
    )
    dist = np.where(ok, dist, np.inf)
    partner = dist.argmin(axis=1)
    has = np.isfinite(dist[np.arange(len(anchors)), partner])
    return np.stack([anchors[has], partner[has]], axis=1)


def _list_column(values: np.ndarray, inner) -> pa.Array:
    """A list<inner> column of (n, D) values."""
    n, d = values.shape[0], int(np.prod(values.shape[1:]))
    return pa.ListArray.from_arrays(
        np.arange(0, n * d + 1, max(d, 1), dtype=np.int32), pa.array(values.reshape(-1), inner)
    )


def _vec_lists(arrays: list[np.ndarray], width: int, inner) -> pa.Array:
    """list<fixed_size_list<inner, width>> column of ragged (m_k, width) arrays."""
    flat = np.concatenate([a.reshape(-1, width) for a in arrays]) if arrays else np.zeros((0, width))
    offsets = np.concatenate([[0], np.cumsum([len(a) for a in arrays])]).astype(np.int32)
    return pa.ListArray.from_arrays(
        offsets, pa.FixedSizeListArray.from_arrays(pa.array(flat.reshape(-1), inner), width)
    )


def make_tables(
    n_objects: int = 6,
    configs: int = 2,
    n_points: int = 256,
    d_global: int = 32,
    d_language: int = 24,
    d_local: int = 64,
    max_pairs: int = 40,
    max_width: float = 0.14,
    seed: int = 0,
    val_fraction: float = 0.2,
    test_fraction: float = 0.2,
) -> dict[str, pa.Table]:
    """Tables {vision, language, grasps, splits, clouds} plus the (D_l,) neutral feature under
    "neutral" (a NumPy array). Objects are split train/val/test; test instances alternate hard."""
    rng = rng_for(seed, "synthetic_bridge")
    proj_local = rng.normal(size=(7, d_local)).astype(np.float32)
    proj_global = rng.normal(size=(3, d_global)).astype(np.float32)
    proj_lang = rng.normal(size=(2, d_language)).astype(np.float32)
    objs, clouds, glob, local = [], [], [], []
    n_test, n_val = round(n_objects * test_fraction), round(n_objects * val_fraction)
    rows: dict[str, list] = {k: [] for k in ("iid", "oid", "lang", "pos", "neg", "aff", "split", "hard")}
    for o in range(n_objects):
        oid = f"obj{o:04d}"
        r = rng_for(seed, "synthetic_bridge", oid)
        xyz, nrm, part = _cloud("box" if o % 2 == 0 else "cylinder", r, n_points)
        feat_in = np.concatenate([xyz / 0.1, nrm, part[:, None].astype(np.float32) * 2 - 1], axis=1)
        local.append(np.tanh(feat_in @ proj_local + 0.1 * r.normal(size=(n_points, d_local))).astype(np.float16))
        glob.append((np.ptp(xyz, axis=0) / 0.1) @ proj_global + 0.1 * r.normal(size=d_global).astype(np.float32))
        objs.append(oid), clouds.append((xyz, nrm, part))
        anchors = r.choice(n_points, min(n_points, 4 * max_pairs), replace=False)
        pairs = antipodal_pairs(xyz, nrm, anchors, max_width)
        split = "test" if o >= n_objects - n_test else "val" if o >= n_objects - n_test - n_val else "train"
        for c in range(configs):
            preferred = c % 2
            pos = pairs[part[pairs[:, 0]] == preferred][:max_pairs]
            rand = r.integers(0, n_points, size=(4 * max_pairs, 2))
            is_pos = np.isin(rand[:, 0] * n_points + rand[:, 1], pos[:, 0] * n_points + pos[:, 1])
            neg = np.concatenate([pairs[part[pairs[:, 0]] != preferred][: max_pairs // 2], rand[~is_pos]])[:max_pairs]
            contacts = xyz[pos.reshape(-1)] if len(pos) else np.zeros((0, 3), np.float32)
            rows["iid"].append(f"{oid}:{c}"), rows["oid"].append(oid)
            rows["lang"].append(proj_lang[preferred] + 0.1 * r.normal(size=d_language))
            rows["pos"].append(pos), rows["neg"].append(neg)
            rows["aff"].append(
                affordance_map(
                    xyz.astype(np.float64),
                    contacts.astype(np.float64),
                    0.1 * float(np.linalg.norm(np.ptp(xyz, axis=0))),
                )
            )
            rows["split"].append(split), rows["hard"].append(split == "test" and c % 2 == 1)
    return {
        "vision": _vision_table(objs, np.stack(glob), np.stack(local)),
        "clouds": _clouds_table(objs, clouds),
        "language": pa.Table.from_pydict(
            {
                "instance_id": rows["iid"],
                "feature": _list_column(np.stack(rows["lang"]).astype(np.float32), pa.float32()),
            },
            schema=LANGUAGE_FEATURES,
        ),
        "grasps": _grasps_table(rows, clouds, objs),
        "splits": pa.Table.from_pydict(
            {
                "instance_id": rows["iid"],
                "object_id": rows["oid"],
                "split": rows["split"],
                "hard": rows["hard"],
                "judge_answer": [None] * len(rows["iid"]),
                "judge_backend": [None] * len(rows["iid"]),
                "judge_score": [None] * len(rows["iid"]),
                "judge_reply": [None] * len(rows["iid"]),
            },
            schema=SPLITS,
        ),
        "neutral": (0.5 * (proj_lang[0] + proj_lang[1])).astype(np.float32),
    }


def _vision_table(objs: list[str], glob: np.ndarray, local: np.ndarray) -> pa.Table:
    n, p, c = local.shape
    inner = pa.ListArray.from_arrays(
        np.arange(0, n * p * c + 1, c, dtype=np.int32), pa.array(local.reshape(-1), pa.float16())
    )
    return pa.Table.from_pydict(
        {
            "object_id": objs,
            "global": _list_column(glob.astype(np.float32), pa.float32()),
            "local": pa.ListArray.from_arrays(np.arange(0, n * p + 1, p, dtype=np.int32), inner),
        },
        schema=VISION_FEATURES,
    )


def _clouds_table(objs: list[str], clouds: list) -> pa.Table:
    return pa.Table.from_pydict(
        {
            "object_id": objs,
            "xyz": _vec_lists([c[0] for c in clouds], 3, pa.float32()),
            "normals": _vec_lists([c[1] for c in clouds], 3, pa.float32()),
            "part_index": pa.array([c[2].tolist() for c in clouds], pa.list_(pa.int16())),
        },
        schema=CLOUDS,
    )


def _grasps_table(rows: dict, clouds: list, objs: list[str]) -> pa.Table:
    cloud_of = dict(zip(objs, clouds))
    cols: dict[str, object] = {"instance_id": rows["iid"], "object_id": rows["oid"]}
    for prefix in ("pos", "neg"):
        pairs = [p.astype(np.int32).reshape(-1, 2) for p in rows[prefix]]
        xyz = [cloud_of[o][0] for o in rows["oid"]]
        nrm = [cloud_of[o][1] for o in rows["oid"]]
        part = [cloud_of[o][2] for o in rows["oid"]]
        cols[f"{prefix}_index"] = _vec_lists(pairs, 2, pa.int32())
        cols[f"{prefix}_p1"] = _vec_lists([x[p[:, 0]].astype(np.float64) for x, p in zip(xyz, pairs)], 3, pa.float64())
        cols[f"{prefix}_p2"] = _vec_lists([x[p[:, 1]].astype(np.float64) for x, p in zip(xyz, pairs)], 3, pa.float64())
        cols[f"{prefix}_n1"] = _vec_lists([n[p[:, 0]] for n, p in zip(nrm, pairs)], 3, pa.float32())
        cols[f"{prefix}_n2"] = _vec_lists([n[p[:, 1]] for n, p in zip(nrm, pairs)], 3, pa.float32())
        cols[f"{prefix}_part"] = _vec_lists([q[p] for q, p in zip(part, pairs)], 2, pa.int16())
        cols[f"{prefix}_width"] = pa.array(
            [np.linalg.norm(x[p[:, 1]] - x[p[:, 0]], axis=1).tolist() for x, p in zip(xyz, pairs)],
            pa.list_(pa.float32()),
        )
    n = len(rows["iid"])
    cols["pos_margin"] = pa.array([[2.0] * len(p) for p in rows["pos"]], pa.list_(pa.float32()))
    # the default 20 N grip: s_min = 20 / margin; s_max a part limit above it
    cols["pos_squeeze_min"] = pa.array([[10.0] * len(p) for p in rows["pos"]], pa.list_(pa.float32()))
    cols["pos_squeeze_max"] = pa.array([[40.0] * len(p) for p in rows["pos"]], pa.list_(pa.float32()))
    cols["neg_reason"] = pa.array([["not_antipodal"] * len(p) for p in rows["neg"]], pa.list_(pa.string()))
    cols["affordance"] = _list_column(np.stack(rows["aff"]).astype(np.float32), pa.float32())
    counts = [
        {r: 0 for r in GRASP_REASONS} | {"feasible": len(p), "not_antipodal": len(q)}
        for p, q in zip(rows["pos"], rows["neg"])
    ]
    cols["reason_counts"] = counts
    cols["n_candidates"] = [len(p) + len(q) for p, q in zip(rows["pos"], rows["neg"])]
    cols["n_positive"] = [len(p) for p in rows["pos"]]
    cols["n_solves"] = [0] * n
    cols["solve_time_s"] = [0.0] * n
    cols["label_time_s"] = [0.0] * n
    return pa.Table.from_pydict(cols, schema=GRASPS)
