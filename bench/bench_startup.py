"""What each workflow job pays before its work starts: the CPU seconds of a fresh interpreter that
imports what the job script imports (its module-level imports, plus ``snakemake.script``, which
Snakemake's script preamble loads), the median of a few repeats.

    .venv/bin/python bench/bench_startup.py [--repeats 3] [--benchmarks results/benchmarks]

It counts what a script imports before its job starts, not what its work imports later (a
package entry point loaded on first use, ``phygrasp.lazy``): that cost moves into the job, so a
lower figure here is a saving only where the job never needs the module.

Prints one line per script, then one JSON line: the per-script medians and, weighted by the jobs
of each script among the benchmark files of a finished run (rule -> script from
workflow/rules/*.smk), the start-up CPU seconds of that run's jobs.
"""

from __future__ import annotations

import argparse
import ast
import json
import re
import statistics
import subprocess
import sys
from collections import Counter
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SCRIPTS = REPO / "workflow" / "scripts"
RULE_SCRIPT = re.compile(r"^rule (\w+):.*?^\s+\"\.\./scripts/(\w+)\.py\"", re.M | re.S)


def script_imports(path: Path) -> str:
    """The script's module-level import statements, as source."""
    tree = ast.parse(path.read_text())
    return "\n".join(ast.unparse(n) for n in tree.body if isinstance(n, ast.Import | ast.ImportFrom))


def import_cpu_s(code: str) -> float:
    """CPU seconds of a fresh interpreter from its start to the end of ``code``."""
    probe = f"import time\n{code}\nimport snakemake.script\nprint(time.process_time())"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True, cwd=REPO).stdout
    return float(out.strip().splitlines()[-1])


def jobs_per_script(benchmarks: Path) -> Counter:
    """{script: jobs} of a finished run: its benchmark files (named <rule>[-<wildcards>].tsv)."""
    script_of = {}
    for smk in (REPO / "workflow" / "rules").glob("*.smk"):
        for block in re.split(r"(?=^rule )", smk.read_text(), flags=re.M):
            if found := RULE_SCRIPT.search(block):
                script_of[found.group(1)] = found.group(2)
    jobs = Counter()
    for tsv in benchmarks.rglob("*.tsv"):
        rule = max((r for r in script_of if tsv.stem == r or tsv.stem.startswith(f"{r}-")), key=len, default=None)
        if rule is not None:
            jobs[script_of[rule]] += 1
    return jobs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--benchmarks", type=Path, default=REPO / "results" / "benchmarks")
    args = ap.parse_args()
    per_script = {}
    for path in sorted(SCRIPTS.glob("*.py")):
        code = script_imports(path)
        per_script[path.stem] = statistics.median(import_cpu_s(code) for _ in range(args.repeats))
        print(f"{path.stem:28s} {per_script[path.stem]:6.2f} CPU-s", file=sys.stderr, flush=True)
    jobs = jobs_per_script(args.benchmarks) if args.benchmarks.is_dir() else Counter()
    run_s = sum(per_script.get(s, 0.0) * n for s, n in jobs.items())
    print(json.dumps({"per_script": per_script, "run_jobs": sum(jobs.values()), "run_startup_cpu_s": run_s}))


if __name__ == "__main__":
    main()
