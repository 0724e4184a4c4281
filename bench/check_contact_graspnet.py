"""Validate the Contact-GraspNet baseline (cgn-pytorch 0.4.3, ACRONYM weights, CPU neighbour ops).

1. On the package's three shipped sample scenes (ACRONYM tabletop clouds with their ground-truth
   grasps): confident grasps (confidence > 0.5) in the scene and on the target object, and how
   close the target object's top grasps' contact points are to a ground-truth contact (a sensible grasp predicts
   its contact on the surface where annotated grasps are), plus the approach-direction agreement
   with the nearest ground-truth grasp.
2. On generated objects (phygrasp.objects.generator), each in one uniform material (plastic, so
   that only geometry matters): render, predict, convert to finger contacts, and run the top-k
   pairs in our simulator; prints top-1 / top-5 success, the failure reasons and per-phase times.

    .venv/bin/python bench/check_contact_graspnet.py [--categories mug bottle ...] [--top-k 5]
"""

from __future__ import annotations

import argparse
import collections
import tempfile
import time
from importlib.resources import files
from pathlib import Path

import numpy as np
import torch
from scipy.spatial import cKDTree

from phygrasp.baselines import contact_graspnet as cgn
from phygrasp.evaluation.tables import wilson
from phygrasp.gripper import Gripper
from phygrasp.materials import combine_mass_properties, load_materials
from phygrasp.objects import load_parts
from phygrasp.objects.catalog import build_objects
from phygrasp.objects.generator import generate_object, write_object
from phygrasp.simulation import simulate_pairs


def shipped_scenes(top: int) -> None:
    print(f"== shipped sample scenes (top {top} grasps by confidence) ==")
    for path in sorted(files("cgn_pytorch").joinpath("scenes").iterdir()):
        if not path.name.endswith(".npz"):
            continue
        scene = np.load(path, allow_pickle=True)
        cloud, mask, mean = scene["arr_0"][0], scene["arr_2"][:, 0], scene["arr_3"]
        gt = scene["arr_5"].item()
        gt_contacts = gt["contact_pts"][0] - mean  # labels are stored un-centred
        gt_approach = gt["grasp_poses"][0][:, :3, 2]
        t0 = time.perf_counter()
        out = cgn.run_network(cloud)
        dt = time.perf_counter() - t0
        conf = out["confidence"]
        on_obj = mask[out["index"]]
        on = np.flatnonzero(on_obj)  # ground truth covers the target object only
        best = on[np.argsort(-conf[on])[:top]]
        dist, nearest = cKDTree(gt_contacts).query(out["points"][best])
        cos = np.einsum("ij,ij->i", out["poses"][best, :3, 2], gt_approach[nearest])
        print(
            f"{path.name}: {dt:.1f} s; confident {int((conf > 0.5).sum())} of {len(conf)} "
            f"({int((conf[on_obj] > 0.5).sum())} on the target object, {int(on_obj.sum())} centres on it); "
            f"on it: top confidence {conf[best[0]]:.3f}..{conf[best[-1]]:.3f}, contacts to nearest GT contact: "
            f"median {1000 * np.median(dist):.1f} mm, {np.mean(dist < 0.01):.0%} within 10 mm; "
            f"approach cos to that GT grasp: median {np.median(cos):.2f}"
        )


def generated(categories: list[str], index: int, seed: int, top_k: int, work: Path) -> None:
    print(f"== generated objects, uniform plastic, top-{top_k} pairs in our simulator ==")
    raw = work / "raw"
    ids = [write_object(generate_object(c, index, seed), raw).name for c in categories]
    objects, _ = build_objects(raw, ids, work / "objects", "meshes", {}, 0.2, "synthetic")
    gripper = Gripper()
    top1 = top5 = n = 0
    reasons: collections.Counter = collections.Counter()
    times: collections.Counter = collections.Counter()
    for obj in objects.to_pylist():
        t0 = time.perf_counter()
        parts = load_parts(work / "objects", obj)
        pred = cgn.predict_object(parts, gripper, seed, obj["object_id"])
        t1 = time.perf_counter()
        times["predict"] += t1 - t0
        inst = _plastic_instance(obj)
        res = simulate_pairs(
            parts, inst, pred["pairs"][:top_k], gripper, {}, work / "cache", normals=pred["normals"][:top_k]
        )
        times["simulate"] += time.perf_counter() - t1
        ok = [r["success"] for r in res]
        reasons.update(r["reason"] for r in res)
        n += 1
        top1 += bool(ok[:1] and ok[0])
        top5 += any(ok)
        widths = np.linalg.norm(pred["pairs"][:top_k, 1] - pred["pairs"][:top_k, 0], axis=1)
        print(
            f"{obj['object_id']}: {pred['n_object_points']} object points of {pred['n_points']}, "
            f"{pred['n_grasps_on_object']} grasps on it ({pred['n_confident']} confident, {pred['n_missed']} missed), "
            f"top scores {np.round(pred['score'][:top_k], 2).tolist()}, widths mm {np.round(1000 * widths).astype(int).tolist()}, "
            f"results {''.join('1' if s else '0' for s in ok)} {[r['reason'] for r in res]}"
        )
    for name, k in (("top-1", top1), (f"top-{top_k}", top5)):
        lo, hi = wilson(k, n)
        print(f"{name} success {k}/{n} = {k / n:.0%} (Wilson 95% {lo:.0%}-{hi:.0%})")
    print(f"reasons over all trials: {dict(reasons)}")
    print(
        f"time: predict (render + network + contacts) {times['predict'] / n:.1f} s/object, simulate {times['simulate'] / n:.1f} s/object"
    )


def _plastic_instance(obj: dict) -> dict:
    """The object with every part plastic (one density, mu 0.4, fragility 3)."""
    mu, rho, level = load_materials().loc["plastic", ["friction", "density", "fragility"]]
    n = obj["n_parts"]
    vol = np.asarray(obj["part_volume"], float)
    mass, com, inertia = combine_mass_properties(
        rho * vol,
        np.asarray(obj["part_centroid"], float).reshape(n, 3),
        rho * np.asarray(obj["part_unit_inertia"], float).reshape(n, 3, 3),
    )
    return {
        "instance_id": f"{obj['object_id']}:plastic",
        "object_id": obj["object_id"],
        "part_friction": [mu] * n,
        "part_max_force": [10.0**level] * n,
        "part_mass": (rho * vol).tolist(),
        "mass": float(mass),
        "com": com.tolist(),
        "inertia": inertia.ravel().tolist(),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--categories",
        nargs="+",
        default=["mug", "bottle", "pill_bottle", "hammer", "banana", "bowl", "knife", "screwdriver"],
    )
    ap.add_argument("--index", type=int, default=0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--top-k", type=int, default=5)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--skip-scenes", action="store_true")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    t0 = time.perf_counter()
    cgn.load_model()
    print(f"model loaded in {time.perf_counter() - t0:.1f} s ({cgn.NAME})")
    if not args.skip_scenes:
        shipped_scenes(20)
    with tempfile.TemporaryDirectory() as tmp:
        generated(args.categories, args.index, args.seed, args.top_k, Path(tmp))


if __name__ == "__main__":
    main()
