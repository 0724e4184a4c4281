"""Force-check benchmark of issue 3, on real candidate pairs of generated objects with sampled
materials (the pipeline's own generator, reader and material sampler), in one run:

  (a) ours: screened per-wrench clarabel SOCPs, one ForceChecker.check per instance
  (b) one cvxpy problem built and solved per pair, as the authors did (a random subset, timed
      and extrapolated to pairs/s; agreement reported on that subset)
  (c) ours with one thread (threadpoolctl limits BLAS/OpenMP pools to 1)
  (d) ours, force-aware (issue 38): the check, then which candidates hold at some squeeze up to
      max_force and the squeeze interval of every one that does (docs/force-model.md §5.1-5.2)
  (e) as (d), but the intervals of a random subset of up to max_pairs admissible candidates per
      instance only, as labelling keeps them: what the force-aware labels cost per candidate

plus ours without screens (every SOCP solved) as a cross-check, and end-to-end labelling time
per instance (single thread), with and without the force-aware labels, projected to the paper's
193,856 instances.

    .venv/bin/python bench/bench_force_check.py [--pairs 6000] [--cvxpy-n 300] [--per-category 2] [--configs 3]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))

from test_grasps_helpers import CvxpyForceCheck  # noqa: E402

from phygrasp.grasps import DEFAULT_PARAMS, label_instances, sample_clouds  # noqa: E402
from phygrasp.grasps.candidates import CODE, PENDING, sample_candidates  # noqa: E402
from phygrasp.grasps.force_aware import admissible, fill_intervals  # noqa: E402
from phygrasp.grasps.forces import ForceChecker, disturbance_gravities  # noqa: E402
from phygrasp.grasps.geometry import PartUnion  # noqa: E402
from phygrasp.grasps.labels import STAGE, label_instances_force_aware  # noqa: E402
from phygrasp.gripper import Gripper  # noqa: E402
from phygrasp.materials import load_materials, sample_instances  # noqa: E402
from phygrasp.objects import load_parts  # noqa: E402
from phygrasp.objects.catalog import build_objects  # noqa: E402
from phygrasp.objects.generator import generate_dataset  # noqa: E402
from phygrasp.rng import rng_for  # noqa: E402
from phygrasp.schemas import GRASP_REASONS  # noqa: E402

PAPER_INSTANCES = 193_856
SEED = 0


def dataset(tmp: Path, per_category: int, configs: int):
    ids = generate_dataset(tmp / "data_v0", None, per_category, SEED)
    objects, _ = build_objects(tmp / "data_v0", ids, tmp / "objects", "meshes", {}, 0.2, "synthetic")
    return objects, sample_instances(objects, load_materials(), configs, SEED), tmp / "objects"


def candidate_groups(objects, instances, objects_dir, gripper, n_pairs: int):
    """Per instance, the candidates that reach the force check (as labelling draws them), until
    at least ``n_pairs`` pairs; instances taken in a seeded random order over categories."""
    rows = {r["object_id"]: r for r in objects.to_pylist()}
    unions, groups, total = {}, [], 0
    insts = instances.to_pylist()
    for j in np.random.default_rng(SEED).permutation(len(insts)):
        inst = insts[j]
        oid = inst["object_id"]
        if oid not in unions:
            unions[oid] = PartUnion(load_parts(objects_dir, rows[oid]))
        fr, fm = np.asarray(inst["part_friction"]), np.asarray(inst["part_max_force"])
        c = sample_candidates(
            unions[oid],
            DEFAULT_PARAMS["n_samples"],
            fr,
            np.asarray(inst["part_preference"]),
            gripper,
            rng_for(SEED, STAGE, inst["instance_id"]),
        )
        ok = c.code == PENDING
        parts = np.stack([c.part1[ok], c.part2[ok]], axis=1).astype(np.int64)
        groups.append(
            {
                "args": (c.p1[ok], c.n1[ok], c.p2[ok], c.n2[ok], c.axis[ok], fr[parts], fm[parts]),
                "mass": inst["mass"],
                "com": np.asarray(inst["com"]),
            }
        )
        total += int(ok.sum())
        if total >= n_pairs:
            break
    return groups, total


def run_ours(groups, checker):
    """(seconds, codes, solves) for all groups, decisions only (margins are for kept pairs)."""
    t0 = time.perf_counter()
    codes, solves = [], 0
    for g in groups:
        r = checker.check(*g["args"], g["mass"], g["com"], margins=False)
        codes.append(r.code)
        solves += r.n_solves
    return time.perf_counter() - t0, np.concatenate(codes), solves


def run_force_aware(groups, checker):
    """(seconds, admissible candidates) for all groups: the check, the admissible set and every
    admissible candidate's interval (labelling solves only a kept subset's: an upper bound)."""
    t0 = time.perf_counter()
    n_admissible = 0
    for g in groups:
        r = checker.check(*g["args"], g["mass"], g["com"], margins=False)
        adm = admissible(checker, r)
        fill_intervals(checker, r, adm, np.arange(len(adm.index)))
        n_admissible += len(adm.index)
    return time.perf_counter() - t0, n_admissible


def run_force_aware_labelling(groups, checker, n_keep: int):
    """(seconds, admissible candidates) as labelling pays for them: the check, the admissible set
    and the interval of a random subset of up to ``n_keep`` (``max_pairs``) admissible candidates."""
    rng = np.random.default_rng(SEED)
    t0 = time.perf_counter()
    n_admissible = 0
    for g in groups:
        r = checker.check(*g["args"], g["mass"], g["com"], margins=False)
        adm = admissible(checker, r)
        keep = rng.permutation(len(adm.index))[:n_keep]
        fill_intervals(checker, r, adm, np.sort(keep))
        n_admissible += len(adm.index)
    return time.perf_counter() - t0, n_admissible


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--pairs", type=int, default=6000)
    ap.add_argument("--cvxpy-n", type=int, default=300)
    ap.add_argument("--per-category", type=int, default=2)
    ap.add_argument("--configs", type=int, default=3)
    args = ap.parse_args()
    gripper = Gripper()
    grav = disturbance_gravities(DEFAULT_PARAMS["gravity"], DEFAULT_PARAMS["disturbance_tilt_deg"])

    with tempfile.TemporaryDirectory() as tmp:
        objects, instances, objects_dir = dataset(Path(tmp), args.per_category, args.configs)
        groups, n = candidate_groups(objects, instances, objects_dir, gripper, args.pairs)
        print(
            f"{n} candidate pairs from {len(groups)} instances ({objects.num_rows} generated objects, 17 categories); K={len(grav)} wrenches, F={gripper.grip_force} N"
        )

        t_a, codes, solves_a = run_ours(groups, ForceChecker(gripper, grav))
        with threadpool_limits(limits=1):
            t_c, codes_c, _ = run_ours(groups, ForceChecker(gripper, grav))
        t_full, codes_full, solves_full = run_ours(groups, ForceChecker(gripper, grav, screen=False))
        t_d, n_admissible = run_force_aware(groups, ForceChecker(gripper, grav))
        t_e, _ = run_force_aware_labelling(groups, ForceChecker(gripper, grav), DEFAULT_PARAMS["max_pairs"])

        flat = [(g, j) for g in groups for j in range(len(g["args"][0]))]
        pick = np.sort(np.random.default_rng(SEED).choice(len(flat), size=min(args.cvxpy_n, len(flat)), replace=False))
        ref = CvxpyForceCheck(gripper, grav, compiled=False)
        t0 = time.perf_counter()
        ref_codes = []
        for i in pick:
            g, j = flat[i]
            p1, n1, p2, n2, axis, mu, fmax = (a[j] for a in g["args"])
            ref_codes.append(
                ref.decide(
                    {
                        "p1": p1,
                        "n1": n1,
                        "p2": p2,
                        "n2": n2,
                        "axis": axis,
                        "mu": mu,
                        "fmax": fmax,
                        "mass": g["mass"],
                        "com": g["com"],
                    }
                )[0]
            )
        t_b = time.perf_counter() - t0
        ours_sub = np.array([GRASP_REASONS[c] for c in codes[pick]])
        ref_codes = np.array(ref_codes)

        clouds = sample_clouds(objects, objects_dir, 2048, SEED)
        with threadpool_limits(limits=1):
            _, _, s = label_instances(instances, objects, objects_dir, clouds, gripper, {}, SEED)
            *_, s_force = label_instances_force_aware(instances, objects, objects_dir, clouds, gripper, {}, SEED)

    feas = codes == CODE["feasible"]
    rate_a, rate_b, rate_c = n / t_a, len(pick) / t_b, n / t_c
    print(f"{'path':<44}{'pairs':>7}{'s':>9}{'pairs/s':>10}  agreement (feasible or not)")
    print(f"{'(a) ours: screens + per-wrench clarabel':<44}{n:>7}{t_a:>9.3f}{rate_a:>10.0f}  -  ({solves_a} solves)")
    print(
        f"{'(b) cvxpy, one problem per pair':<44}{len(pick):>7}{t_b:>9.3f}{rate_b:>10.1f}  {np.mean((ours_sub == 'feasible') == (ref_codes == 'feasible')):.4f} with (a) on these {len(pick)} (reason codes {np.mean(ours_sub == ref_codes):.4f})"
    )
    print(f"{'(c) ours, 1 thread':<44}{n:>7}{t_c:>9.3f}{rate_c:>10.0f}  {np.mean(codes_c == codes):.4f} with (a)")
    print(
        f"{'    ours without screens (every SOCP)':<44}{n:>7}{t_full:>9.3f}{n / t_full:>10.0f}  {np.mean((codes_full == CODE['feasible']) == feas):.4f} with (a) ({solves_full} solves)"
    )
    print(
        f"{'(d) ours, force-aware (+ every interval)':<44}{n:>7}{t_d:>9.3f}{n / t_d:>10.0f}  -  ({n_admissible} admissible)"
    )
    print(
        f"{'(e) ours, force-aware as labelling (+ kept)':<44}{n:>7}{t_e:>9.3f}{n / t_e:>10.0f}  -  (intervals of up to {DEFAULT_PARAMS['max_pairs']} per instance)"
    )
    print(
        f"ratio (a)/(b) = {rate_a / rate_b:.0f}x   (c)/(b) = {rate_c / rate_b:.0f}x   (d)/(b) = {n / t_d / rate_b:.0f}x   (e)/(b) = {n / t_e / rate_b:.0f}x   "
        f"feasible share {feas.mean():.3f}"
    )
    per = s["wall_time_s"] / s["n_instances"]
    print(
        f"labelling, 1 thread: {s['n_instances']} instances x {DEFAULT_PARAMS['n_samples']} samples in {s['wall_time_s']:.1f} s = {per:.3f} s/instance "
        f"({s['n_solves'] / s['n_instances']:.0f} solves, solver {s['solve_time_s'] / s['n_instances']:.3f} s); labelled {s['n_labelled']}, rejected {s['n_rejected']} {s['reject_reasons']}"
    )
    per_force = s_force["wall_time_s"] / s_force["n_instances"]
    print(
        f"labelling with the force-aware labels, 1 thread: {per_force:.3f} s/instance (x{per_force / per:.2f}); "
        f"force-labelled {s_force['n_force_labelled']}, of them {s_force['n_force_only']} only at another force"
    )
    print(
        f"projected: {PAPER_INSTANCES} instances x {per:.3f} s = {PAPER_INSTANCES * per / 3600:.2f} core-hours "
        f"(target <= 8); with the force-aware labels {PAPER_INSTANCES * per_force / 3600:.2f}"
    )
    print("candidate codes:", {k: v for k, v in s["reason_counts"].items() if v})


if __name__ == "__main__":
    main()
