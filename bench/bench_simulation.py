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
    keep = (np.einsum("ij,ij->i", mesh.face_normals[tris], inward[rays]) > np.cos(np.radians(20)))
    keep &= np.linalg.norm(hits - points[rays], axis=1) > 0.005
    return np.stack([points[rays], hits], 1)[keep][:n]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--categories", nargs="+", default=["mug", "hammer", "banana", "pill_bottle", "bottle", "knife"])
    ap.add_argument("--pairs", type=int, default=20, help="pairs per object")
    ap.add_argument("--instances", type=int, default=2, help="material instances per object")
    ap.add_argument("--force-base", type=float, default=10.0, help="fragility limit = base ** level (N)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    gripper = Gripper()
    cfg = options({})
    wall = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for i, category in enumerate(args.categories):
            write_object(generate_object(category, 0, args.seed), tmp / "data_v0")
        ids = sorted(p.name for p in (tmp / "data_v0").iterdir())
        table, _ = build_objects(tmp / "data_v0", ids, tmp / "objects", "meshes", {}, 1.0, "synthetic")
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

            pairs = contact_pairs(parts, args.pairs, int(rng_for(args.seed, "bench", row["object_id"]).integers(1 << 31)))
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
            print(f"{row['object_id']:22s} {len(parts):5d} {hulls:5d} {cold:7.2f} {len(results):7d} {sim:6.2f} "
                  f"{len(results) / sim:9.1f}  {dict(counts)}")

    steps = round((cfg["close_time"] + cfg["settle_time"] + cfg["lift_time"] + cfg["hold_time"] + cfg["shake_time"])
                  / cfg["time_step"])
    print(f"\nprotocol: {steps} steps of {cfg['time_step']:.5f} s, {cfg['solver_iterations']} solver iterations, "
          f"lift {cfg['lift_height']} m")
    print(f"phases: load {t_load:.2f} s | decompose cold {t_cold:.2f} s (warm {t_warm * 1e3:.1f} ms) | "
          f"simulate {t_sim:.2f} s for {n_trials} trials")
    print("mean trial duration by reason: " + ", ".join(
        f"{k} {1e3 * np.mean(v):.1f} ms (n={len(v)})" for k, v in sorted(durations.items())))
    print(f"trials/s per core (simulate phase, warm cache): {n_trials / t_sim:.1f}  (target >= 20)")
    success = durations.get("success", [])
    if success:
        print(f"full-protocol (successful) trials alone: {1 / np.mean(success):.1f} trials/s by wall clock")
    print(f"wall clock for the whole benchmark: {time.perf_counter() - wall:.1f} s")
    print(f"trials/s per core including load + cold decomposition: {n_trials / (t_sim + t_load + t_cold):.1f}")


if __name__ == "__main__":
    main()
