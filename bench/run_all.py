"""Every benchmark in one run, one table: measured rates side by side and a paper-scale projection.

    .venv/bin/python bench/run_all.py [--ci] [--out bench/RESULTS.md]

Runs bench_force_check, bench_simulation, bench_features and bench_training at modest sizes (one
after the other, so they do not compete for the cores), times `snakemake -n` on
configs/paper-scale.yaml, and with --ci the whole workflow on tests/ten_objects.yaml in a temporary
folder (minutes). Core-hours for the paper-scale dataset (configs/paper-scale.yaml) are each
stage's measured per-core cost times that stage's work at paper scale. Writes the table as markdown,
followed by the default run's time profile (results/tables/time_profile.md from the profile_run
rule, else computed here from the benchmark files and the newest Snakemake log).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from phygrasp.profile import load_profile, log_to_profile, profile_table, read_benchmarks

REPO = Path(__file__).resolve().parents[1]
BENCH = REPO / "bench"
PAPER = REPO / "configs" / "paper-scale.yaml"
TIME_PROFILE = REPO / "results" / "tables" / "time_profile.md"  # written by the profile_run rule
CATEGORIES = 17
LABELLED = 193_856          # the paper's instances (labelled)
PAPER_TRAIN, PAPER_TEST = 173_856, 10_000


def run(args: list[str], timeout: float = 3600) -> tuple[str, float]:
    """(stdout, wall seconds) of one command, which must succeed."""
    env = os.environ | {"HF_HUB_OFFLINE": "1", "PYTHONPATH": os.pathsep.join(filter(None, [str(REPO / "src"), os.environ.get("PYTHONPATH")]))}
    t0 = time.perf_counter()
    proc = subprocess.run(args, capture_output=True, text=True, timeout=timeout, cwd=REPO, env=env)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(args)} failed:\n{proc.stdout[-2000:]}\n{proc.stderr[-4000:]}")
    return proc.stdout, time.perf_counter() - t0


def number(pattern: str, text: str) -> float:
    found = re.search(pattern, text)
    if found is None:
        raise ValueError(f"benchmark output changed: no match for {pattern!r} in\n{text[-2000:]}")
    return float(found.group(1))


def bench(name: str, *args: str) -> str:
    print(f"running {name} {' '.join(args)}", file=sys.stderr, flush=True)
    return run([sys.executable, str(BENCH / name), *args])[0]


def force_check() -> dict:
    out = bench("bench_force_check.py", "--pairs", "1500", "--cvxpy-n", "100", "--per-category", "1", "--configs", "2")
    return {"ours": number(r"\(a\) ours: screens.*?\s+\d+\s+[\d.]+\s+([\d.]+)", out),
            "ours_1t": number(r"\(c\) ours, 1 thread\s+\d+\s+[\d.]+\s+([\d.]+)", out),
            "cvxpy": number(r"\(b\) cvxpy, one problem per pair\s+\d+\s+[\d.]+\s+([\d.]+)", out),
            "s_per_instance": number(r"= ([\d.]+) s/instance", out)}


def simulation() -> dict:
    categories = ["mug", "hammer", "banana", "bottle"]
    out = bench("bench_simulation.py", "--pairs", "10", "--instances", "1", "--categories", *categories)
    return {"warm": number(r"trials/s per core \(simulate phase, warm cache\): ([\d.]+)", out),
            "cold_s_per_object": number(r"decompose cold ([\d.]+) s", out) / len(categories)}


def features() -> dict:
    out = bench("bench_features.py", "--objects", "8", "--instances", "32", "--threads", "2")
    parts = {r["part"]: r for r in map(json.loads, filter(None, out.strip().splitlines()))}
    return {"vision": parts["vision"]["objects_per_s"], "vision_threads": parts["vision"]["threads"], "vision_rss": parts["vision"]["peak_rss_mb"],
            "language": parts["language"]["instances_per_s"], "language_threads": parts["language"]["threads"], "language_rss": parts["language"]["peak_rss_mb"]}


def training() -> dict:
    out = bench("bench_training.py", "--objects", "16", "--configs", "4", "--epochs", "1")
    r = json.loads(out[out.index("{"):])
    return {"wall": r["train_loop_instances_per_s"], "per_cpu_s": r["instances_per_cpu_s"], "rss": r["peak_rss_mb"]}


def snakemake(workdir: Path, *args: str) -> float:
    return run([sys.executable, "-m", "snakemake", "--snakefile", str(REPO / "workflow" / "Snakefile"), "--directory", str(workdir), *args])[1]


def paper_scale() -> dict:
    """Sizes of configs/paper-scale.yaml merged over config.yaml, and the work per stage."""
    from snakemake.utils import update_config

    from phygrasp.config import validate

    cfg = yaml.safe_load((REPO / "config.yaml").read_text())
    update_config(cfg, yaml.safe_load(PAPER.read_text()))
    cfg = validate(cfg)
    objects = cfg["objects"]["per_category"] * CATEGORIES
    instances = objects * cfg["materials"]["configs_per_object"]
    labelled_per_object = LABELLED / objects
    test_share = cfg["language"]["split"]["test"]
    methods = len(cfg["evaluation"]["baselines"]) + len(cfg["network"]["variants"])
    return {"objects": objects, "instances": instances, "shards": cfg["shards"], "methods": methods,
            "top_k": cfg["evaluation"]["top_k"], "epochs": cfg["network"]["epochs"],
            "test_objects": objects * (1 - (1 - test_share) ** labelled_per_object)}


def default_run_peak(root: Path) -> tuple[float, str] | None:
    """Largest max_rss (MiB) of any job of a finished run and that job, from its benchmark files."""
    jobs = read_benchmarks(root).dropna(subset=["max_rss"]) if root.is_dir() else None
    if jobs is None or jobs.empty:
        return None
    top = jobs.loc[jobs["max_rss"].idxmax()]
    return float(top["max_rss"]), f"{top['job']} ({len(jobs)} jobs)"


def time_profile(benchmarks: Path) -> str:
    """The default run's time profile: the profile_run rule's table, else one computed here from
    ``benchmarks`` and the newest Snakemake log of the repository."""
    if TIME_PROFILE.is_file():
        return TIME_PROFILE.read_text()
    try:
        profile = load_profile(benchmarks, log_to_profile(REPO))
    except FileNotFoundError as missing:
        return f"**Time profile of the run**: no run found ({missing}).\n"
    return profile_table(profile, f"computed by bench/run_all.py: no {TIME_PROFILE.relative_to(REPO)}")


def table(m: dict, p: dict, ci_s: float | None, dag_s: float, peak: tuple[float, str] | None = None) -> list[tuple[str, str, str]]:
    """(quantity, measured, paper-scale core-hours or ratio) rows."""
    trials = PAPER_TEST * p["top_k"] * p["methods"]
    sim_core_h = (trials / m["sim"]["warm"] + p["test_objects"] * m["sim"]["cold_s_per_object"]) / 3600
    rows = [
        ("labelling pairs/s, ours (screens + clarabel)", f"{m['fc']['ours']:.0f}", f"{m['fc']['ours'] / m['fc']['cvxpy']:.0f}x the cvxpy path"),
        ("labelling pairs/s, ours, 1 thread", f"{m['fc']['ours_1t']:.0f}", f"{m['fc']['ours_1t'] / m['fc']['cvxpy']:.0f}x the cvxpy path"),
        ("labelling pairs/s, one cvxpy problem per pair", f"{m['fc']['cvxpy']:.1f}", "1x"),
        ("labelling s/instance, 1 thread (end to end)", f"{m['fc']['s_per_instance']:.3f}",
         f"{p['instances'] * m['fc']['s_per_instance'] / 3600:.1f} core-h ({p['instances']:,} instances)"),
        ("simulation trials/s per core (warm hulls)", f"{m['sim']['warm']:.1f}",
         f"{sim_core_h:.1f} core-h ({trials:,} trials + {p['test_objects']:,.0f} cold decompositions of {m['sim']['cold_s_per_object']:.1f} s)"),
        (f"vision extraction objects/s ({m['feat']['vision_threads']} threads)", f"{m['feat']['vision']:.1f}",
         f"{p['objects'] * m['feat']['vision_threads'] / m['feat']['vision'] / 3600:.1f} core-h ({p['objects']:,} objects)"),
        (f"language extraction instances/s ({m['feat']['language_threads']} threads)", f"{m['feat']['language']:.1f}",
         f"{p['instances'] * m['feat']['language_threads'] / m['feat']['language'] / 3600:.1f} core-h ({p['instances']:,} instances)"),
        ("training instances/s (wall, 1 thread)", f"{m['train']['wall']:.1f}", ""),
        ("training instances per CPU-second", f"{m['train']['per_cpu_s']:.1f}",
         f"{PAPER_TRAIN * p['epochs'] * 4 / m['train']['per_cpu_s'] / 3600:.1f} core-h (4 variants x {p['epochs']} epochs x {PAPER_TRAIN:,})"),
        (f"snakemake -n on paper scale ({p['shards']} shards), s", f"{dag_s:.1f}", "target <= 15 s"),
        ("CI subset end to end (tests/ten_objects.yaml, 2 cores), s", f"{ci_s:.0f}" if ci_s is not None else "not run (--ci)", ""),
        ("peak RSS MB: vision / language / training bench", f"{m['feat']['vision_rss']:.0f} / {m['feat']['language_rss']:.0f} / {m['train']['rss']:.0f}", "limit 4096 per job"),
        ("peak RSS MB of any job, default run (results/benchmarks)", f"{peak[0]:.0f}" if peak else "no run found",
         f"{peak[1]}; limit 4096" if peak else ""),
    ]
    return rows


def markdown(rows, header: str) -> str:
    lines = [header, "", "| quantity | measured | paper scale (core-hours) / ratio |", "|---|---:|---|"]
    lines += [f"| {a} | {b} | {c} |" for a, b, c in rows]
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ci", action="store_true", help="also run the whole workflow on the CI subset (minutes)")
    ap.add_argument("--out", type=Path, default=BENCH / "RESULTS.md")
    ap.add_argument("--benchmarks", type=Path, default=REPO / "results" / "benchmarks",
                    help="benchmark files of a finished default run (peak RSS per job, time profile)")
    args = ap.parse_args()
    m = {"fc": force_check(), "sim": simulation(), "feat": features(), "train": training()}
    with tempfile.TemporaryDirectory() as tmp:
        dag_s = snakemake(Path(tmp) / "dag", "-n", "--quiet", "--configfile", str(PAPER))
        ci_s = snakemake(Path(tmp) / "ci", "--cores", "2", "--configfile", str(REPO / "tests" / "ten_objects.yaml")) if args.ci else None
    p = paper_scale()
    rows = table(m, p, ci_s, dag_s, default_run_peak(args.benchmarks))
    header = (f"Generated by `bench/run_all.py{' --ci' if args.ci else ''}` on {time.strftime('%Y-%m-%d')}, {platform.machine()}, "
              f"{os.cpu_count()} CPUs (shared: rates are per core where the benchmark measures CPU time). "
              f"Paper scale = configs/paper-scale.yaml: {p['objects']:,} objects, {p['instances']:,} sampled instances, "
              f"{PAPER_TEST:,} test instances x top-{p['top_k']} x {p['methods']} methods simulated.")
    text = markdown(rows, header) + "\n" + time_profile(args.benchmarks)
    args.out.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
