"""Grasp pairs for one user-supplied object and sentence (the paper's use on scanned objects).

Pipeline: read a mesh or point cloud (OBJ/PLY/STL/OFF/GLB; the geometries of a multi-part file
are merged), bring it to metres and z-up (``phygrasp.objects.frames``, as the ``meshes`` object
source does), turn it into the cloud the networks were trained on (a mesh: area-uniform surface
samples with outward face normals, as ``phygrasp.grasps.geometry.PartUnion.sample``; a point
cloud: PCA normals over the k nearest neighbours, oriented away from the centroid, subsampled or
padded to ``n_points``), then
the trained PointNeXt features (``phygrasp.features.vision.extract_vision``), the sentence's LM
feature (``phygrasp.features.language``, same model and layer as the training features), and the
bridge network's pair inference (``phygrasp.network.inference.predict_pairs`` on a one-instance
``BridgeData``), and, where the variant has a force head (``phygrasp.network.force_head``), the
grip force of each pair (else the gripper's fixed force). Output: ranked pairs as JSON and a PNG
of the predicted affordance map.

Point coordinates in the output are in the INPUT file's frame and units; widths are in metres
(the gripper's unit). The output's ``assumed`` says in words which units, up axis, size and parts
were taken.
"""

from __future__ import annotations

import hashlib
import json
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import trimesh

from phygrasp.config import defaults
from phygrasp.gripper import Gripper
from phygrasp.network.checkpoint import TrainedModels
from phygrasp.objects.frames import Frame, object_frame
from phygrasp.objects.meshes import load_geometries
from phygrasp.rng import rng_for

log = logging.getLogger(__name__)

NORMAL_NEIGHBOURS = 16
DEFAULT_N_POINTS = defaults("grasps")["n_points"]  # used when the results hold no clouds
GRASPABLE_EXTENT_M = (
    0.02,
    2.0,
)  # m; a largest extent below a finger pad (2 cm) or above furniture suggests wrong units


@dataclass
class Geometry:
    """An input file as read: a mesh (``faces`` set) or a point cloud (``faces`` None), in the
    file's own coordinates and units."""

    vertices: np.ndarray  # (V, 3) float64
    faces: np.ndarray | None  # (F, 3) int64
    digest: str  # content hash of the file (keys all randomness)
    names: list[str]  # the file's geometries that were merged


def load_geometry(path: Path) -> Geometry:
    """Read a mesh or point cloud (``phygrasp.objects.meshes.load_geometries``): the triangle
    geometries of a file (OBJ groups, glTF nodes) are concatenated; a file with vertices but no
    faces is a point cloud."""
    path = Path(path)
    digest = hashlib.blake2b(path.read_bytes(), digest_size=8).hexdigest()
    geoms = load_geometries(path)
    meshes = [(name, g) for name, g in geoms if isinstance(g, trimesh.Trimesh) and len(g.faces)]
    if meshes:
        mesh = trimesh.util.concatenate([g for _, g in meshes]) if len(meshes) > 1 else meshes[0][1]
        return Geometry(
            np.asarray(mesh.vertices, np.float64), np.asarray(mesh.faces, np.int64), digest, [n for n, _ in meshes]
        )
    points = [(name, np.asarray(g.vertices, np.float64)) for name, g in geoms if len(getattr(g, "vertices", []))]
    if not points:
        raise ValueError(f"{path}: no vertices")
    return Geometry(np.concatenate([v for _, v in points]), None, digest, [n for n, _ in points])


def assumptions(geom: Geometry, frame: Frame) -> dict[str, str]:
    """What the prediction took the file to be, in words: units, up axis, size (metres, z-up; with a
    warning outside ``GRASPABLE_EXTENT_M``) and parts."""
    extents = np.ptp(geom.vertices @ frame.rotation.T, axis=0) * frame.scale
    size = " x ".join(f"{e:.3g}" for e in extents) + " m (x, y, z)"
    lo, hi = GRASPABLE_EXTENT_M
    if not lo <= extents.max() <= hi:
        size += f"; largest extent outside {lo:g}-{hi:g} m: check --units, or give --size"
    n, names = len(geom.names), ", ".join(geom.names)
    if geom.faces is None:
        parts = f"a point cloud ({names}; no faces), normals by PCA over {NORMAL_NEIGHBOURS} neighbours"
    else:
        parts = f"{n} geometr{'y' if n == 1 else 'ies'} ({names}){' merged into one surface' if n > 1 else ''}"
    parts += "; the networks take no part labels"
    return {"units": frame.units, "up": frame.up, "size": size, "parts": parts}


def pca_normals(xyz: np.ndarray, k: int = NORMAL_NEIGHBOURS) -> np.ndarray:
    """(P, 3) unit normals: the least-variance direction of each point's k nearest neighbours,
    flipped to point away from the cloud's centroid (right for the convex-ish scanned objects
    the paper used; a deep concavity may get inward normals)."""
    from scipy.spatial import cKDTree

    k = int(min(max(k, 3), len(xyz)))
    _, nbr = cKDTree(xyz).query(xyz, k=k)
    local = xyz[nbr] - xyz[nbr].mean(axis=1, keepdims=True)  # (P, k, 3)
    _, vecs = np.linalg.eigh(np.einsum("pki,pkj->pij", local, local))
    normals = vecs[:, :, 0]  # eigenvalues ascending
    outward = np.einsum("pi,pi->p", normals, xyz - xyz.mean(axis=0)) >= 0
    return np.where(outward[:, None], normals, -normals)


def object_cloud(
    geom: Geometry, transform: np.ndarray, n_points: int, seed: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """xyz (n_points, 3) in metres z-up, outward unit normals, and the source index of each point
    (its row among the point cloud's points; -1 for mesh samples)."""
    from phygrasp.grasps.geometry import PartUnion

    rng = rng_for(seed, "predict", "cloud", geom.digest)
    vertices = geom.vertices @ transform[:3, :3].T
    if geom.faces is not None:
        union = PartUnion([trimesh.Trimesh(vertices, geom.faces, process=False)])
        xyz, normals, _, _ = union.sample(n_points, rng)
        return xyz, normals, np.full(n_points, -1, np.int64)
    normals = pca_normals(vertices)
    n = len(vertices)
    pick = (
        rng.permutation(n)[:n_points]
        if n >= n_points
        else np.concatenate([rng.permutation(n), rng.choice(n, n_points - n)])
    )
    return vertices[pick], normals[pick], pick


def workflow_layout(results: Path, variant: str) -> TrainedModels:
    """Where the workflow writes a trained ``variant`` under ``results`` (the CLI's one map of the
    results folder; jobs get their paths from their rules): ``models/<variant>``,
    ``features/vision_model`` (absent with official checkpoints), the language features of
    training, the neutral sentence's or else the first shard's (absent before extraction), and
    the force head ``models/force/<variant>`` (absent for a variant without one)."""
    from phygrasp.network.force_head import CHECKPOINT

    results = Path(results)
    vision = results / "features" / "vision_model"
    language = results / "features" / "language"
    files = [language / "neutral.parquet"] if (language / "neutral.parquet").is_file() else []
    files = files or sorted(language.glob("shard-*.parquet"))[:1]
    head = results / "models" / "force" / variant
    return TrainedModels(
        results / "models" / variant,
        vision if vision.is_dir() else None,
        files[0] if files else None,
        head if (head / CHECKPOINT).is_file() else None,
    )


def trained_n_points(results: Path) -> int:
    """Points per cloud of the workflow's clouds (``results/clouds``), else ``DEFAULT_N_POINTS``."""
    import pyarrow.parquet as pq

    shards = sorted((results / "clouds").glob("shard-*.parquet"))
    for shard in shards:
        f = pq.ParquetFile(shard)
        if f.metadata.num_rows:
            return len(f.read_row_group(0, columns=["part_index"]).column(0)[0])
    return DEFAULT_N_POINTS


def predict(
    path: Path,
    text: str,
    results: Path = Path("results"),
    variant: str = "full",
    units: str = "auto",
    up: str = "auto",
    size: float | None = None,
    n_points: int | None = None,
    gripper: Gripper | None = None,
    inference: dict | None = None,
    vision: dict | None = None,
    language_model: str | None = None,
    layer: int | None = None,
    seed: int = 0,
    device: str = "cpu",
    category: str | None = None,
) -> dict:
    """Ranked grasp pairs for the object in ``path`` and the instruction ``text``.

    ``results``: the workflow's results folder (``features/vision_model``, ``features/language``,
    ``models/<variant>``). ``vision``: the features.vision config (only needed for official
    checkpoints, when there is no ``features/vision_model``). ``category``: the object's category,
    which a part segmenter (``seg_model: pointnext_s_partseg``) is conditioned on through
    ``seg_category_ids`` and so requires; other segmenters ignore it. ``units``, ``up``, ``size``: as
    ``phygrasp.objects.frames.object_frame``. Returns a JSON-able dict: ``pairs`` (rank, p1, p2,
    n1, n2 in the file's frame and units, width in m, score, match_prob, affordance, grip_force in
    N: the force head's, else the gripper's fixed force), the cloud
    (``xyz`` in the file's frame, ``affordance``), ``assumed`` (:func:`assumptions`) and provenance."""
    import torch

    from phygrasp.features.language import extract_language, language_setup, neutral_feature
    from phygrasp.features.vision import extract_vision, is_part_segmenter, vision_meta
    from phygrasp.network.checkpoint import read_meta
    from phygrasp.network.data import bridge_inputs
    from phygrasp.network.inference import predict_pairs
    from phygrasp.schemas import CLOUDS

    results = Path(results)
    trained = workflow_layout(results, variant)
    model_dir = trained.model
    inference = dict(inference or {})
    checkpoint = model_dir / f"{inference.get('checkpoint', 'best')}.safetensors"
    if not checkpoint.is_file():
        raise FileNotFoundError(
            f"{checkpoint}: no trained bridge network (run the workflow's train_bridge for {variant!r})"
        )
    dims = read_meta(checkpoint)["dims"]

    vision_source = trained.vision
    if category is None and is_part_segmenter(vision_meta(vision_source, vision or {})["seg_model"]):
        raise ValueError(
            "the vision segmenter is a part segmenter (seg_model pointnext_s_partseg), conditioned on the object's "
            "category: give the category (--category, a key of features.vision.seg_category_ids)"
        )

    geom = load_geometry(path)
    frame = object_frame(geom.vertices, [path], units, up, size)
    transform, scale = frame.transform, frame.scale
    assumed = assumptions(geom, frame)
    n_points = n_points or trained_n_points(results)
    xyz, normals, _ = object_cloud(geom, transform, n_points, seed)
    object_id = f"predict-{geom.digest}"
    clouds = pa.Table.from_pydict(
        {
            "object_id": [object_id],
            "xyz": [xyz.astype(np.float32).tolist()],
            "normals": [normals.astype(np.float32).tolist()],
            "part_index": [np.zeros(n_points, np.int16).tolist()],
        },
        schema=CLOUDS,
    )
    global_feat, local_feat, _ = extract_vision(
        clouds, vision_source, vision or {}, seed, categories=None if category is None else {object_id: category}
    )

    with torch.inference_mode():
        lm, tokenizer, layer, pooling = language_setup(trained.language, language_model, layer)
        lang = extract_language([text], lm, tokenizer, layer, 1, pooling)
        neutral = neutral_feature(lm, tokenizer, layer, pooling) if variant == "no_language" else None
    got = {"d_language": lang.shape[1], "d_global": global_feat.shape[1], "d_local": local_feat.shape[2]}
    if got != dims:
        raise ValueError(f"feature sizes {got} do not match the bridge network's {dims}")

    data = bridge_inputs(xyz, normals, global_feat[0], local_feat[0], lang[0], neutral)
    gripper = gripper or Gripper()
    pairs, maps = predict_pairs(model_dir, data, None, inference, gripper, device)
    if trained.force_head is not None:  # the head's force per pair, else the fixed grip force
        from phygrasp.network.force_head import predict_forces

        index = np.zeros(pairs.num_rows, np.int64)
        i, j = (pairs.column(c).to_numpy() for c in ("i", "j"))
        forces = predict_forces(model_dir, trained.force_head, data, index, i, j, gripper.max_force, device)
    else:
        forces = np.full(pairs.num_rows, gripper.grip_force)
    to_file = np.linalg.inv(transform[:3, :3])
    back = lambda a: (np.asarray(a, np.float64).reshape(-1, 3) @ to_file.T).tolist()  # noqa: E731
    rot_back = lambda a: (np.asarray(a, np.float64).reshape(-1, 3) @ (to_file * scale).T).tolist()  # noqa: E731
    p = pairs.to_pydict()
    ranked = [
        {
            "rank": int(r),
            "p1": a,
            "p2": b,
            "n1": na,
            "n2": nb,
            "width": float(w),
            "score": float(s),
            "match_prob": float(m),
            "affordance": [float(ai), float(aj)],
            "index": [int(i), int(j)],
            "grip_force": float(f),
        }
        for r, a, b, na, nb, w, s, m, ai, aj, i, j, f in zip(
            p["rank"],
            back(p["p1"]),
            back(p["p2"]),
            rot_back(p["n1"]),
            rot_back(p["n2"]),
            p["width"],
            p["score"],
            p["match_prob"],
            p["affordance_i"],
            p["affordance_j"],
            p["i"],
            p["j"],
            forces,
        )
    ]
    if len(ranked) < inference.get("top_k", 5):
        log.warning("only %d admissible pairs", len(ranked))
    return {
        "input": str(path),
        "text": text,
        "category": category,
        "variant": variant,
        "checkpoint": str(checkpoint),
        "force_head": None if trained.force_head is None else str(trained.force_head),
        "language_layer": int(layer),
        "units_scale_to_m": scale,
        "up": frame.up_axis,
        "assumed": assumed,
        "to_object_frame": transform.tolist(),
        "n_points": n_points,
        "pairs": ranked,
        "xyz": back(xyz),
        "affordance": np.asarray(maps.column("affordance")[0].values, np.float64).tolist(),
    }


def plot_prediction(result: dict, path: Path) -> None:
    """PNG: the cloud coloured by predicted affordance (3-D scatter, colour scale from the map's
    minimum to its maximum), the pairs as lines labelled by rank (best = 1)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    xyz, aff = np.asarray(result["xyz"]), np.asarray(result["affordance"])
    fig = plt.figure(figsize=(6.4, 6.4))
    ax = fig.add_subplot(projection="3d")
    sc = ax.scatter(*xyz.T, c=aff, cmap="viridis", s=4, depthshade=False)  # colours span the map's own range
    fig.colorbar(sc, ax=ax, shrink=0.6, label="predicted affordance")
    colours = plt.cm.autumn(np.linspace(0, 0.8, max(1, len(result["pairs"]))))
    for pair, colour in zip(result["pairs"], colours):
        seg = np.array([pair["p1"], pair["p2"]])
        ax.plot(*seg.T, color=colour, lw=2.5, marker="o", ms=6)
        ax.text(*seg.mean(0), str(pair["rank"] + 1), color="black", fontsize=10)
    centre, half = xyz.mean(0), 0.5 * float(np.ptp(xyz, axis=0).max())
    ax.set(
        xlim=(centre[0] - half, centre[0] + half),
        ylim=(centre[1] - half, centre[1] + half),
        zlim=(centre[2] - half, centre[2] + half),
    )
    ax.set_box_aspect((1, 1, 1))
    ax.set_title("\n".join([result["text"][i : i + 60] for i in range(0, len(result["text"]), 60)]), fontsize=9)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_prediction(result: dict, out_dir: Path) -> tuple[Path, Path]:
    """``out_dir/grasps.json`` (everything but the cloud) and ``out_dir/affordance.png``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    json_path, png_path = out_dir / "grasps.json", out_dir / "affordance.png"
    json_path.write_text(json.dumps({k: v for k, v in result.items() if k not in ("xyz", "affordance")}, indent=1))
    plot_prediction(result, png_path)
    return json_path, png_path
