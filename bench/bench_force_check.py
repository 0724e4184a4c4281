"""Force-check throughput: clarabel with data updates vs a rebuild per candidate vs one cvxpy
problem per pair (the authors' approach), plus end-to-end labelling of a two-part hammer.

    .venv/bin/python bench/bench_force_check.py [--n 1000] [--cvxpy-n 50] [--samples 1000]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))

from phygrasp.gripper import Gripper  # noqa: E402
from phygrasp.grasps import label_instances, sample_clouds  # noqa: E402
from phygrasp.grasps.forces import ForceChecker, disturbance_gravities  # noqa: E402
from test_grasps_forces import cvxpy_reference, random_pairs  # noqa: E402
from test_grasps_helpers import hammer_parts, instance, tables, write_object  # noqa: E402


def bench_checker(n: int, tilt: float, per_call: int) -> tuple[float, int]:
    """Seconds per candidate when ``per_call`` candidates share one solver build."""
    pairs, mus, _ = random_pairs(n, seed=1)
    checker = ForceChecker(Gripper(), disturbance_gravities(9.81, tilt))
    fmax = np.full((n, 2), 1e3)
    t0 = time.perf_counter()
    solves = 0
    for start in range(0, n, per_call):
        sl = slice(start, start + per_call)
        r = checker.check(*(x[sl] for x in pairs), mus[sl], fmax[sl], 0.3, np.zeros(3))
        solves += r.n_solves
    return (time.perf_counter() - t0) / n, solves


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--cvxpy-n", type=int, default=50)
    ap.add_argument("--samples", type=int, default=1000)
    args = ap.parse_args()

    print(f"force check, {args.n} random antipodal-ish pairs (0.3 kg, both SOCPs where s* <= F)")
    for tilt in (0.0, 10.0):
        K = len(disturbance_gravities(9.81, tilt))
        upd, solves = bench_checker(args.n, tilt, args.n)
        reb, _ = bench_checker(args.n, tilt, 1)
        print(f"  K={K}: update {upd * 1e3:.3f} ms/candidate ({solves / (upd * args.n):.0f} solves/s), rebuild each {reb * 1e3:.3f} ms/candidate")

    pairs, mus, _ = random_pairs(args.cvxpy_n, seed=1)
    grip, grav = Gripper(), disturbance_gravities(9.81, 10.0)
    t0 = time.perf_counter()
    for j in range(args.cvxpy_n):
        cvxpy_reference(*(x[j] for x in pairs), mus[j], np.full(2, 1e3), 0.3, np.zeros(3), grav, grip)
    print(f"  K=5: cvxpy per pair {(time.perf_counter() - t0) / args.cvxpy_n * 1e3:.1f} ms/candidate (n={args.cvxpy_n})")

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        obj = write_object(tmp, "hammer", hammer_parts(), ["head", "handle"])
        insts = [instance(obj, i, [0.45, 0.4], [7850, 700], [1e5, 1e3], preference=[0.5, 0.5]) for i in range(4)]
        objects, instances = tables([obj], insts)
        t0 = time.perf_counter()
        clouds = sample_clouds(objects, tmp, 2048, seed=0)
        t_cloud = time.perf_counter() - t0
        _, _, s = label_instances(instances, objects, tmp, clouds, Gripper(), {"n_samples": args.samples}, seed=0)
    print(f"labelling: cloud {t_cloud * 1e3:.0f} ms/object; {s['wall_time_s'] / s['n_instances']:.3f} s/instance "
          f"({args.samples} samples, {s['n_solves'] / s['n_instances']:.0f} solves, solver {s['solve_time_s'] / s['n_instances']:.3f} s); "
          f"codes {({k: v for k, v in s['reason_counts'].items() if v})}")


if __name__ == "__main__":
    main()
