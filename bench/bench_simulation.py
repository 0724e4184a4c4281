"""Benchmark the PyBullet grasp harness: trials/s on one core with the full lift protocol.

Generates a few synthetic objects (phygrasp.objects), reads them back as part meshes, samples one
material instance each (phygrasp.materials) and shoots antipodal-looking contact pairs (a surface
point and the exit of the ray along its inward normal). Prints the per-phase split:

    load       objects table row -> part meshes (load_parts)
    decompose  per-part convex decomposition, cold (coacd; cached on disk afterwards) and warm
    simulate   simulate_pairs with a warm cache: world build + close + settle + lift + hold

and trials/s per core = trials / simulate CPU seconds of this single-threaded process (CPU time,
not wall time, so that other jobs sharing the cores do not distort it; wall time is printed too).

    .venv/bin/python bench/bench_simulation.py [--pairs 20] [--instances 2] [--categories mug hammer ...]
"""

from __future__ import annotations

import argparse
import collections
import tempfile
import time
from pathlib import Path

import numpy as np
import trimesh

from phygrasp.gripper import Gripper
from phygrasp.materials import load_materials, sample_instance
from phygrasp.objects import load_parts
from phygrasp.objects.catalog import build_objects
from phygrasp.objects.generator import generate_object, write_object
from phygrasp.rng import rng_for
from phygrasp.simulation import simulate_pairs
from phygrasp.simulation.decomposition import convex_parts
from phygrasp.simulation.trial import options


def contact_pairs(parts: list[trimesh.Trimesh], n: int, seed: int) -> np.ndarray:
    """Up to ``n`` antipodal-looking pairs: a random surface point and where the ray along its
    inward normal leaves the surface, kept when the exit normal is within 20 deg of the ray."""
    mesh = trimesh.util.concatenate(parts)
    points, faces = trimesh.sample.sample_surface(mesh, 20 * n, seed=seed)
    inward = -mesh.face_normals[faces]
    hits, rays, tris = mesh.ray.intersects_location(points + 1e-4 * inward, inward, multiple_hits=False)
    keep = np.einsum("ij,ij->i", mesh.face_normals[tris], inward[rays]) > np.cos(np.radians(20))
    keep &= np.linalg.norm(hits - points[rays], axis=1) > 0.005
    return np.stack([points[rays], hits], 1)[keep][:n]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--categories", nargs="+", default=["mug", "hammer", "banana", "pill_bottle", "bottle", "knife"])
    ap.add_argument("--pairs", type=int, default=20, help="pairs per object")
    ap.add_argument("--instances", type=int, default=2, help="material instances per object")
    ap.add_argument("--force-base", type=float, default=10.0, help="fragility limit = base ** level (N)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--agreement", action="store_true", help="simulate analytical positives and negatives instead")
    ap.add_argument("--normals", action="store_true", help="agreement: pass the labels' contact normals")
    args = ap.parse_args()
    if args.agreement:
        return agreement(args)

    gripper = Gripper()
    cfg = options({})
    wall = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        table = make_objects(tmp, args.categories, [0], args.seed)
        materials = load_materials()
        rows = table.to_pylist()

        t_load = t_cold = t_warm = t_sim = 0.0
        reasons, durations, n_trials = collections.Counter(), collections.defaultdict(list), 0
        print(f"{'object':22s} parts hulls  cold_s  trials  sim_s  trials/s  reasons")
        for row in rows:
            start = time.process_time()
            parts = load_parts(tmp / "objects", row)
            t_load += time.process_time() - start
            start = time.process_time()
            files = convex_parts(parts, row["object_id"], tmp / "cache", cfg)
            cold = time.process_time() - start
            start = time.process_time()
            convex_parts(parts, row["object_id"], tmp / "cache", cfg)
            t_warm += time.process_time() - start
            t_cold += cold
            hulls = sum(f.read_text().count("\no ") + 1 for f in files)

            pairs = contact_pairs(
                parts, args.pairs, int(rng_for(args.seed, "bench", row["object_id"]).integers(1 << 31))
            )
            results, sim = [], 0.0
            for k in range(args.instances):
                instance = sample_instance(row, k, materials, args.seed, True, 0.0, args.force_base)
                start = time.process_time()
                results += simulate_pairs(parts, instance, pairs, gripper, cfg, tmp / "cache")
                sim += time.process_time() - start
            t_sim += sim
            n_trials += len(results)
            counts = collections.Counter(r["reason"] for r in results)
            reasons.update(counts)
            for r in results:
                durations[r["reason"]].append(r["duration_s"])
            print(
                f"{row['object_id']:22s} {len(parts):5d} {hulls:5d} {cold:7.2f} {len(results):7d} {sim:6.2f} "
                f"{len(results) / sim:9.1f}  {dict(counts)}"
            )

    steps = round(
        (cfg["close_time"] + cfg["settle_time"] + cfg["lift_time"] + cfg["hold_time"] + cfg["shake_time"])
        / cfg["time_step"]
    )
    print(
        f"\nprotocol: {steps} steps of {cfg['time_step']:.5f} s, {cfg['solver_iterations']} solver iterations, "
        f"lift {cfg['lift_height']} m"
    )
    print(
        f"phases: load {t_load:.2f} s | decompose cold {t_cold:.2f} s (warm {t_warm * 1e3:.1f} ms) | "
        f"simulate {t_sim:.2f} s for {n_trials} trials"
    )
    print(
        "mean trial duration by reason: "
        + ", ".join(f"{k} {1e3 * np.mean(v):.1f} ms (n={len(v)})" for k, v in sorted(durations.items()))
    )
    print(f"trials/s per core (simulate phase, warm cache): {n_trials / t_sim:.1f}  (target >= 20)")
    success = durations.get("success", [])
    if success:
        print(f"full-protocol (successful) trials alone: {1 / np.mean(success):.1f} trials/s by wall clock")
    print(f"wall clock for the whole benchmark: {time.perf_counter() - wall:.1f} s")
    print(f"trials/s per core including load + cold decomposition: {n_trials / (t_sim + t_load + t_cold):.1f}")


def make_objects(root: Path, categories, indices, seed: int):
    """Generated objects (generator index ``indices`` per category) written and read back under
    ``root``: the OBJECTS table, meshes under ``root / "objects"``."""
    for category in categories:
        for index in indices:
            write_object(generate_object(category, index, seed), root / "data_v0")
    ids = sorted(p.name for p in (root / "data_v0").iterdir())
    return build_objects(root / "data_v0", ids, root / "objects", "meshes", {}, 1.0, "synthetic")[0]


def labelled_pairs(objects, root: Path, instances: int, n_pairs: int, seed: int, force_base: float, gripper):
    """Analytical labels of ``instances`` seeded material instances per object (uniform
    preference): (labelled count, rejected count, [(parts, instance, label, pairs (k, 2, 3),
    normals (k, 2, 3), reasons)]) with at most ``n_pairs`` positives ("pos", reason "feasible")
    and negatives ("neg", their reason codes) per labelled instance."""
    import pyarrow as pa

    from phygrasp.grasps import label_instances, sample_clouds
    from phygrasp.schemas import INSTANCES

    materials = load_materials()
    rows = [
        sample_instance(r, k, materials, seed, True, 0.0, force_base)
        for r in objects.to_pylist()
        for k in range(instances)
    ]
    table = pa.Table.from_pylist(
        [{**r, "part_preference": [1.0 / len(r["part_mass"])] * len(r["part_mass"])} for r in rows], schema=INSTANCES
    )
    clouds = sample_clouds(objects, root / "objects", 2048, seed)
    grasps, rejects, _ = label_instances(table, objects, root / "objects", clouds, gripper, {}, seed)
    by_id, obj_rows = {r["instance_id"]: r for r in rows}, {r["object_id"]: r for r in objects.to_pylist()}
    items = []
    for g in grasps.to_pylist():
        inst = by_id[g["instance_id"]]
        parts = load_parts(root / "objects", obj_rows[inst["object_id"]])
        for label in ("pos", "neg"):
            k = min(n_pairs, len(g[f"{label}_p1"]))
            pairs, normals = (
                np.stack([np.asarray(g[f"{label}_{a}1"][:k]), np.asarray(g[f"{label}_{a}2"][:k])], 1) for a in "pn"
            )
            why = g["neg_reason"][:k] if label == "neg" else ["feasible"] * k
            items.append((parts, inst, label, pairs, normals, why))
    return len(grasps), len(rejects), items


def agreement(args) -> None:
    """Analytical positives vs negatives in simulation (issue 7's agreement check), per reason."""
    gripper, cfg = Gripper(), options({})
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        objects = make_objects(tmp, args.categories, [0], args.seed)
        n_labelled, n_rejected, items = labelled_pairs(
            objects, tmp, args.instances, args.pairs, args.seed, args.force_base, gripper
        )
        tally = collections.defaultdict(collections.Counter)
        for parts, inst, label, pairs, normals, why in items:
            results = simulate_pairs(parts, inst, pairs, gripper, cfg, tmp / "cache", normals if args.normals else None)
            for reason, result in zip(why, results):
                tally[(label, reason)][result["reason"]] += 1
        print(f"{n_labelled} labelled instances, {n_rejected} rejected")
        for (label, reason), counts in sorted(tally.items()):
            n = sum(counts.values())
            print(f"{label:8s} {reason:22s} n={n:4d} sim success {counts['success'] / n:6.1%}  {dict(counts)}")


if __name__ == "__main__":
    main()
