"""Benchmark the per-part convex decomposition (coacd): CPU cost vs geometric and simulated fidelity.

Generates synthetic objects (phygrasp.objects, seed 0, --indices per category), reads them back as
part meshes and decomposes every part with each candidate setting (phygrasp.simulation.
decomposition.decompose_part, the library's path: convex parts skipped, coacd on the rest). Per
object and candidate it prints CPU seconds (process_time of this single-threaded process), parts
sent to coacd vs kept as their own hull, hulls, and the fidelity of the hulls:

    vol    sum of hull volumes / part volume (overlaps count twice; 1.0 = exact, >1 = filled concavities)
    out    how far the hulls stick out beyond the part surface: points sampled on every hull's surface
           (plus its vertices) that lie outside the part, distance to the part (mean over all
           points, 95th percentile and max, mm) and the fraction of hull area more than 1 mm out

With --agreement it labels material instances analytically (phygrasp.grasps.label_instances) and
simulates the same positives and negatives (simulate_pairs) once per candidate, tallied per label
and reason, with the two-proportion z score of each candidate's success rate vs the first one.

    OMP_NUM_THREADS=1 .venv/bin/python bench/bench_decomposition.py [--candidates previous default] [--indices 0]
    OMP_NUM_THREADS=1 .venv/bin/python bench/bench_decomposition.py --agreement --candidates previous default
"""

from __future__ import annotations

import argparse
import collections
import tempfile
import time
from pathlib import Path

import numpy as np
import trimesh
from bench_simulation import labelled_pairs, make_objects  # this folder's sibling (run as a script)

from phygrasp.objects import load_parts
from phygrasp.objects.generator import CATEGORIES
from phygrasp.simulation.decomposition import decompose_part, is_convex, settings

# the decomposition settings before 2026-12-21 (the schema's defaults since are the "default" candidate)
PREVIOUS = {"coacd_threshold": 0.05, "coacd_mcts_iterations": 20, "coacd_merge": True, "coacd_preprocess_mode": "auto"}
# decomposition config keys (the schema's); unset keys take the schema's defaults
CANDIDATES = {
    "default": {},
    "previous": PREVIOUS,
    "thr10": {**PREVIOUS, "coacd_threshold": 0.10},
    "it8": {**PREVIOUS, "coacd_mcts_iterations": 8},
    "thr08_it8": {**PREVIOUS, "coacd_threshold": 0.08, "coacd_mcts_iterations": 8},
    "thr10_it8": {**PREVIOUS, "coacd_threshold": 0.10, "coacd_mcts_iterations": 8},
    "thr10_it5_r300": {**PREVIOUS, "coacd_threshold": 0.10, "coacd_mcts_iterations": 5, "coacd_resolution": 300},
    "thr15_it8": {**PREVIOUS, "coacd_threshold": 0.15, "coacd_mcts_iterations": 8},
    "thr10_it3_r200": {**PREVIOUS, "coacd_threshold": 0.10, "coacd_mcts_iterations": 3, "coacd_resolution": 200},
    "h8_thr10_it8": {**PREVIOUS, "coacd_threshold": 0.10, "coacd_mcts_iterations": 8, "coacd_max_hulls": 8},
    "thr10_it8_nomerge": {**PREVIOUS, "coacd_threshold": 0.10, "coacd_mcts_iterations": 8, "coacd_merge": False},
    "thr10_it8_ppoff": {
        **PREVIOUS,
        "coacd_threshold": 0.10,
        "coacd_mcts_iterations": 8,
        "coacd_preprocess_mode": "off",
    },
    "thr15_it8_nomerge_ppoff": {
        "coacd_threshold": 0.15,
        "coacd_mcts_iterations": 8,
        "coacd_merge": False,
        "coacd_preprocess_mode": "off",
    },
}


def bulge(mesh: trimesh.Trimesh, hulls: list[np.ndarray], per_hull: int = 400, seed: int = 0) -> np.ndarray:
    """Distance (m) outside ``mesh`` of points on the hulls' surfaces and vertices (0 inside); area-weighted."""
    points = []
    for i, verts in enumerate(hulls):
        hull = trimesh.convex.convex_hull(verts)
        n = max(20, int(per_hull * hull.area / max(mesh.area, 1e-12) * len(hulls)))
        points += [trimesh.sample.sample_surface(hull, min(n, 4 * per_hull), seed=seed + i)[0], hull.vertices]
    points = np.concatenate(points)
    dist = trimesh.proximity.ProximityQuery(mesh).on_surface(points)[1]
    return np.where(mesh.contains(points), 0.0, dist)


def profile(objects, root: Path, names: list[str]) -> None:
    print(f"{'object':20s} {'candidate':18s} cpu_s coacd/convex hulls   vol  out_mean out_p95 out_max(mm) >1mm")
    totals = collections.defaultdict(lambda: np.zeros(7))
    for row in objects.to_pylist():
        parts = load_parts(root / "objects", row)
        for name in names:
            opts = settings(CANDIDATES[name])
            start = time.process_time()
            hulls = [decompose_part(m, opts) for m in parts]
            cpu = time.process_time() - start
            n_coacd = sum(not is_convex(m, opts["convex_tolerance"]) for m in parts)
            vol = sum(trimesh.convex.convex_hull(v).volume for h in hulls for v in h) / sum(m.volume for m in parts)
            out = np.concatenate([bulge(m, h) for m, h in zip(parts, hulls)]) * 1e3
            stats = [cpu, n_coacd, sum(map(len, hulls)), vol, out.mean(), np.percentile(out, 95), out.max()]
            far = float(np.mean(out > 1.0))
            totals[name] += np.array(stats[:3] + [vol, stats[4], stats[5], far])
            print(
                f"{row['object_id']:20s} {name:18s} {cpu:5.2f} {n_coacd:5d}/{len(parts) - n_coacd:<6d} {stats[2]:5d} "
                f"{vol:5.2f} {stats[4]:8.2f} {stats[5]:7.2f} {stats[6]:7.2f}  {far:5.1%}",
                flush=True,
            )
    n = len(objects)
    base = totals[names[0]][0]
    print(f"\nper object (n={n}): candidate, cpu_s, speedup vs {names[0]}, hulls, vol, out_mean mm, out_p95 mm, >1mm")
    for name in names:
        t = totals[name] / n
        print(
            f"{name:18s} {t[0]:6.2f} {base / totals[name][0]:5.1f}x {t[2]:6.1f} {t[3]:5.2f} {t[4]:6.2f} {t[5]:6.2f} {t[6]:6.1%}"
        )
    for name in names:
        print(f"{name}: {settings(CANDIDATES[name])}")


def agreement(objects, root: Path, names: list[str], args) -> None:
    """Analytical positives vs negatives simulated under each candidate's hulls, per reason."""
    from phygrasp.gripper import Gripper
    from phygrasp.simulation import simulate_pairs

    gripper = Gripper()
    n_labelled, n_rejected, items = labelled_pairs(
        objects, root, args.instances, args.pairs, args.seed, args.force_base, gripper
    )
    tally = {name: collections.defaultdict(collections.Counter) for name in names}
    cpu = collections.Counter()
    for parts, inst, label, pairs, normals, why in items:
        for name in names:
            start = time.process_time()
            results = simulate_pairs(parts, inst, pairs, gripper, CANDIDATES[name], root / f"cache-{name}", normals)
            cpu[name] += time.process_time() - start
            for reason, result in zip(why, results):
                tally[name][(label, reason)][result["reason"]] += 1
    print(f"{n_labelled} labelled instances, {n_rejected} rejected; CPU s (decompose+simulate): {dict(cpu)}")
    print(f"{'label':4s} {'reason':20s} {'n':>4s} " + " ".join(f"{n:>18s}" for n in names) + "   z vs first")
    for key in sorted(tally[names[0]]):
        n = sum(tally[names[0]][key].values())
        rates = [tally[name][key]["success"] / n for name in names]
        z = []
        for r in rates[1:]:
            p = (rates[0] + r) / 2
            z.append((r - rates[0]) / np.sqrt(max(2 * p * (1 - p) / n, 1e-12)))
        print(
            f"{key[0]:4s} {key[1]:20s} {n:4d} "
            + " ".join(f"{r:18.1%}" for r in rates)
            + "   "
            + " ".join(f"{v:+.2f}" for v in z)
        )
    for name in names:
        print(name, {f"{a}/{b}": dict(c) for (a, b), c in sorted(tally[name].items())})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--categories", nargs="+", default=list(CATEGORIES))
    ap.add_argument("--indices", nargs="+", type=int, default=[0], help="objects per category (generator index)")
    ap.add_argument("--candidates", nargs="+", default=["previous", "default"], choices=list(CANDIDATES))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--agreement", action="store_true", help="simulate analytical labels under each candidate")
    ap.add_argument("--pairs", type=int, default=10, help="agreement: positives and negatives per instance")
    ap.add_argument("--instances", type=int, default=2, help="agreement: material instances per object")
    ap.add_argument("--force-base", type=float, default=10.0, help="fragility limit = base ** level (N)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        objects = make_objects(Path(tmp), args.categories, args.indices, args.seed)
        if args.agreement:
            agreement(objects, Path(tmp), args.candidates, args)
        else:
            profile(objects, Path(tmp), args.candidates)


if __name__ == "__main__":
    main()
