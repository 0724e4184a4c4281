"""Every benchmark in one run, one table: measured rates side by side and a paper-scale projection.

    .venv/bin/python bench/run_all.py [--ci] [--out bench/RESULTS.md]

Runs bench_force_check, bench_simulation, bench_features, bench_training, bench_tracking and bench_allocator at modest sizes (one
after the other, so they do not compete for the cores), times `snakemake -n` on
configs/paper-scale.yaml, and with --ci the whole workflow on tests/ten_objects.yaml in a temporary
folder (minutes). Writes the rates as markdown, then the whole paper-scale DAG
(configs/paper-scale.yaml) in core-hours, rule by rule, scaled from the default run's own benchmark
files (phygrasp.projection; the benchmarks' small inputs would overstate start-up), then the
default run's time profile (results/tables/time_profile.md from the profile_run rule, else
computed here from the benchmark files and the newest Snakemake log).
"""

from __future__ import annotations

import argparse
import json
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
from phygrasp.projection import dry_run_job_counts, project, projection_table, run_units, target_units

REPO = Path(__file__).resolve().parents[1]
BENCH = REPO / "bench"
PAPER = REPO / "configs" / "paper-scale.yaml"
ANALYSES = REPO / "configs" / "analyses.yaml"  # the analyses that retrain the network, which PAPER leaves out


def run(args: list[str], timeout: float = 3600) -> tuple[str, float]:
    """(stdout, wall seconds) of one command, which must succeed."""
    env = os.environ | {
        "HF_HUB_OFFLINE": "1",
        "PYTHONPATH": os.pathsep.join(filter(None, [str(REPO / "src"), os.environ.get("PYTHONPATH")])),
    }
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
    return {
        "ours": number(r"\(a\) ours: screens.*?\s+\d+\s+[\d.]+\s+([\d.]+)", out),
        "ours_1t": number(r"\(c\) ours, 1 thread\s+\d+\s+[\d.]+\s+([\d.]+)", out),
        "cvxpy": number(r"\(b\) cvxpy, one problem per pair\s+\d+\s+[\d.]+\s+([\d.]+)", out),
        "force_aware": number(r"\(d\) ours, force-aware \(\+ every interval\)\s+\d+\s+[\d.]+\s+([\d.]+)", out),
        "force_aware_kept": number(r"\(e\) ours, force-aware as labelling \(\+ kept\)\s+\d+\s+[\d.]+\s+([\d.]+)", out),
        "s_per_instance": number(r"= ([\d.]+) s/instance", out),
        "s_per_instance_force": number(r"force-aware labels, 1 thread: ([\d.]+) s/instance", out),
    }


def simulation() -> dict:
    categories = ["mug", "hammer", "banana", "bottle"]
    out = bench("bench_simulation.py", "--pairs", "10", "--instances", "1", "--categories", *categories)
    return {
        "warm": number(r"trials/s per core \(simulate phase, warm cache\): ([\d.]+)", out),
        "cold_s_per_object": number(r"decompose cold ([\d.]+) s", out) / len(categories),
    }


def features() -> dict:
    out = bench("bench_features.py", "--objects", "8", "--instances", "32", "--threads", "2")
    parts = {r["part"]: r for r in map(json.loads, filter(None, out.strip().splitlines()))}
    return {
        "vision": parts["vision"]["objects_per_s"],
        "vision_threads": parts["vision"]["threads"],
        "vision_rss": parts["vision"]["peak_rss_mb"],
        "language": parts["language"]["instances_per_s"],
        "language_threads": parts["language"]["threads"],
        "language_rss": parts["language"]["peak_rss_mb"],
    }


def training() -> dict:
    out = bench("bench_training.py", "--objects", "16", "--configs", "4", "--epochs", "1")
    r = json.loads(out[out.index("{") :])
    return {"wall": r["train_loop_instances_per_s"], "per_cpu_s": r["instances_per_cpu_s"], "rss": r["peak_rss_mb"]}


def tracking() -> dict:
    return json.loads(bench("bench_tracking.py", "--repeats", "5").strip().splitlines()[-1])


def allocator() -> dict:
    return json.loads(bench("bench_allocator.py", "--repeats", "3").strip().splitlines()[-1])


def snakemake(workdir: Path, *args: str) -> tuple[str, float]:
    return run(
        [
            sys.executable,
            "-m",
            "snakemake",
            "--snakefile",
            str(REPO / "workflow" / "Snakefile"),
            "--directory",
            str(workdir),
            *args,
        ]
    )


def config(*overrides: Path) -> dict:
    """config.yaml with ``overrides`` merged over it in order (as --configfile does), validated."""
    from snakemake.utils import update_config

    from phygrasp.config import validate

    cfg = yaml.safe_load((REPO / "config.yaml").read_text())
    for path in overrides:
        update_config(cfg, yaml.safe_load(path.read_text()))
    return validate(cfg)


def default_run_peak(root: Path) -> tuple[float, str] | None:
    """Largest max_rss (MiB) of any job of a finished run and that job, from its benchmark files."""
    jobs = read_benchmarks(root).dropna(subset=["max_rss"]) if root.is_dir() else None
    if jobs is None or jobs.empty:
        return None
    top = jobs.loc[jobs["max_rss"].idxmax()]
    return float(top["max_rss"]), f"{top['job']} ({len(jobs)} jobs)"


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``), else the machine type."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return f"{platform.machine()} {line.split(':', 1)[1].strip()}"
    except OSError:
        pass
    return platform.machine()


def paper_scale_projection(benchmarks: Path, paper_jobs: dict[str, int], analyses_jobs: dict[str, int]) -> str:
    """The paper-scale DAG (``paper_jobs``: its dry run's {rule: jobs}; ``analyses_jobs``: with
    ANALYSES) in core-hours, from the default run whose benchmark files are under
    ``benchmarks`` (its tables beside them)."""
    results = benchmarks.parent
    jobs = read_benchmarks(benchmarks) if benchmarks.is_dir() else None
    if jobs is None or jobs.empty or not (results / "splits" / "splits.parquet").is_file():
        return f"**The paper-scale DAG in core-hours**: no finished default run under {results}.\n"
    here = run_units(results, config())
    there = target_units(config(PAPER), here)
    training = jobs[jobs.rule == "train_bridge"]
    with_analyses = (
        "With the language-choice comparison and the data-scaling curve switched on "
        "(`--configfile configs/paper-scale.yaml configs/analyses.yaml`): "
    )
    unmeasured = sorted(set(analyses_jobs) - set(paper_jobs) - set(jobs.rule))
    return (
        f"**The paper-scale DAG in core-hours** (configs/paper-scale.yaml), from the run's {len(jobs)} jobs "
        "(its default targets' and those of any analyses run over it). "
        f"Its training ran {here.train_epochs * len(training) / training.cpu_time.sum():.0f} instance-epochs per CPU-second "
        f"over its {len(training)} train_bridge jobs (validation, checkpoints and start-up included).\n\n"
        + projection_table(project(jobs, here, there, paper_jobs), here, there)
        + "\n"
        + with_analyses
        + (
            f"not projected: the run has no jobs of {', '.join(unmeasured)} to scale "
            "(switch the analyses on over it, configs/analyses.yaml).\n"
            if unmeasured
            else f"**{project(jobs, here, there, analyses_jobs).core_h_target.sum():,.1f}** core-h.\n"
        )
    )


def time_profile(benchmarks: Path) -> str:
    """The time profile of the run whose benchmark files are under ``benchmarks`` (its results/
    folder's parent holds its .snakemake/log): the profile_run rule's table, else one computed here.
    The rule's table, when it is this repository's, comes between generated-block markers naming it,
    so that `python scripts/sync_readme.py` keeps bench/RESULTS.md's copy current with the latest
    default run; one computed here, or another folder's, is not marked."""
    results = benchmarks.parent
    written = results / "tables" / "time_profile.md"  # by the profile_run rule
    if written.is_file():
        text = written.read_text()
        if not written.resolve().is_relative_to(REPO):
            return text
        source, body = written.resolve().relative_to(REPO).as_posix(), text.rstrip("\n")
        return f"<!-- BEGIN generated: {source} -->\n{body}\n<!-- END generated -->\n"
    try:
        profile = load_profile(benchmarks, log_to_profile(results.parent))
    except FileNotFoundError as missing:
        return f"**Time profile of the run**: no run found ({missing}).\n"
    return profile_table(profile, f"computed by bench/run_all.py: no {written}")


def table(
    m: dict, ci_s: float | None, dag_s: float, shards: int, peak: tuple[float, str] | None = None
) -> list[tuple[str, str, str]]:
    """(quantity, measured, note) rows."""
    return [
        (
            "labelling pairs/s, ours (screens + clarabel)",
            f"{m['fc']['ours']:.0f}",
            f"{m['fc']['ours'] / m['fc']['cvxpy']:.0f}x the cvxpy path",
        ),
        (
            "labelling pairs/s, ours, 1 thread",
            f"{m['fc']['ours_1t']:.0f}",
            f"{m['fc']['ours_1t'] / m['fc']['cvxpy']:.0f}x the cvxpy path",
        ),
        ("labelling pairs/s, one cvxpy problem per pair", f"{m['fc']['cvxpy']:.1f}", "1x"),
        (
            "force-aware labelling pairs/s, as labelling keeps intervals (issue 38)",
            f"{m['fc']['force_aware_kept']:.0f}",
            f"{m['fc']['force_aware_kept'] / m['fc']['cvxpy']:.0f}x the cvxpy path (which decides at the grip force only)",
        ),
        (
            "force-aware pairs/s, every admissible candidate's interval",
            f"{m['fc']['force_aware']:.0f}",
            f"{m['fc']['force_aware'] / m['fc']['cvxpy']:.0f}x the cvxpy path",
        ),
        ("labelling s/instance, 1 thread (end to end)", f"{m['fc']['s_per_instance']:.3f}", ""),
        (
            "labelling s/instance with the force-aware labels, 1 thread",
            f"{m['fc']['s_per_instance_force']:.3f}",
            f"x{m['fc']['s_per_instance_force'] / m['fc']['s_per_instance']:.2f}",
        ),
        ("simulation trials/s per core (warm hulls)", f"{m['sim']['warm']:.1f}", ""),
        ("simulation: cold convex decomposition s per object", f"{m['sim']['cold_s_per_object']:.1f}", ""),
        (f"vision extraction objects/s ({m['feat']['vision_threads']} threads)", f"{m['feat']['vision']:.1f}", ""),
        (
            f"language extraction instances/s ({m['feat']['language_threads']} threads)",
            f"{m['feat']['language']:.1f}",
            "",
        ),
        ("training loop instances/s (wall, 1 thread)", f"{m['train']['wall']:.1f}", "the loop alone"),
        (
            "train_bridge instance-epochs per CPU-second (small bench)",
            f"{m['train']['per_cpu_s']:.1f}",
            "1 epoch of a few dozen instances: start-up and validation dominate; the projection below uses the default run's jobs",
        ),
        (
            "MLflow tracking CPU-s per job: spool record / opening the store",
            f"{m['track']['spool_cpu_s_per_job']:.3f} / {m['track']['store_cpu_s_per_job']:.2f}",
            f"{m['track']['ratio']:.0f}x: jobs write records, the invocation writes them into the store",
        ),
        (
            "page faults of 20 training steps: glibc's heap / retained (phygrasp.allocator)",
            f"{m['alloc']['steps']['default']['faults']:.0f} / {m['alloc']['steps']['retain']['faults']:.0f}",
            f"{m['alloc']['steps_fault_ratio']:.0f}x fewer faults; CPU-s without / with: {m['alloc']['steps_cpu_ratio']:.2f}",
        ),
        (
            "page faults of forty 64 MiB buffers: 4 KiB pages / huge pages",
            f"{m['alloc']['large']['default']['faults']:.0f} / {m['alloc']['large']['huge']['faults']:.0f}",
            f"{m['alloc']['large_fault_ratio']:.0f}x fewer faults; CPU-s without / with: {m['alloc']['large_cpu_ratio']:.2f}; "
            f"transparent_hugepage: {m['alloc']['transparent_hugepage']}",
        ),
        (f"snakemake -n on paper scale ({shards} shards), s", f"{dag_s:.1f}", "target <= 15 s"),
        (
            "CI subset end to end (tests/ten_objects.yaml, 2 cores), s",
            f"{ci_s:.0f}" if ci_s is not None else "not run (--ci)",
            "",
        ),
        (
            "peak RSS MB: vision / language / training bench",
            f"{m['feat']['vision_rss']:.0f} / {m['feat']['language_rss']:.0f} / {m['train']['rss']:.0f}",
            "limit 2048 per job",
        ),
        (
            "peak RSS MB of any job, default run (results/benchmarks)",
            f"{peak[0]:.0f}" if peak else "no run found",
            f"{peak[1]}; limit 2048" if peak else "",
        ),
    ]


def markdown(rows, header: str) -> str:
    lines = [header, "", "| quantity | measured | note |", "|---|---:|---|"]
    lines += [f"| {a} | {b} | {c} |" for a, b, c in rows]
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ci", action="store_true", help="also run the whole workflow on the CI subset (minutes)")
    ap.add_argument("--out", type=Path, default=BENCH / "RESULTS.md")
    ap.add_argument(
        "--benchmarks",
        type=Path,
        default=REPO / "results" / "benchmarks",
        help="benchmark files of a finished default run (its tables beside them: peak RSS, projection, time profile)",
    )
    args = ap.parse_args()
    m = {
        "fc": force_check(),
        "sim": simulation(),
        "feat": features(),
        "train": training(),
        "track": tracking(),
        "alloc": allocator(),
    }
    with tempfile.TemporaryDirectory() as tmp:
        dry_run, dag_s = snakemake(Path(tmp) / "dag", "-n", "--configfile", str(PAPER))
        analyses_run = snakemake(Path(tmp) / "dag-analyses", "-n", "--configfile", str(PAPER), str(ANALYSES))[0]
        ci_s = (
            snakemake(Path(tmp) / "ci", "--cores", "2", "--configfile", str(REPO / "tests" / "ten_objects.yaml"))[1]
            if args.ci
            else None
        )
    shards = config(PAPER)["shards"]
    rows = table(m, ci_s, dag_s, shards, default_run_peak(args.benchmarks))
    header = (
        f"Generated by `bench/run_all.py{' --ci' if args.ci else ''}` on {time.strftime('%Y-%m-%d')}, {cpu_model()}, "
        f"{os.cpu_count()} CPUs (shared: rates are per core where the benchmark measures CPU time; "
        "CPU-seconds differ between CPU models, so compare only numbers measured on one)."
    )
    text = "\n".join(
        [
            markdown(rows, header),
            paper_scale_projection(args.benchmarks, dry_run_job_counts(dry_run), dry_run_job_counts(analyses_run)),
            time_profile(args.benchmarks),
        ]
    )
    args.out.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
