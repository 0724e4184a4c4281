"""What MLflow tracking costs one job, side by side: the job's spool record (phygrasp.tracking.JobRun,
as every job now tracks) against opening the sqlite store from the job (import mlflow, a client,
create_run, params, metrics, set_terminated: what every job did before the spool).

    .venv/bin/python bench/bench_tracking.py [--repeats 5]

Each variant runs in a fresh interpreter, as a Snakemake job does, after numpy, pandas and pyarrow
are imported (every job imports them anyway); the CPU seconds counted are the tracking's alone.
Prints one JSON line: the median CPU-s per job of each variant and their ratio.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

PRELUDE = "import time, numpy, pandas, pyarrow\nt0 = time.process_time()\n"
PARAMS = {"configs_per_object": 8, "label": {"n_samples": 400, "mu_floor": 0.1}}
SPOOL = (
    PRELUDE
    + f"""
from phygrasp.tracking import JobRun
run = JobRun("label_grasps", {{"shard": "0"}}, {PARAMS!r})
run.log_metrics({{"instances": 12, "pairs": 4000}})
run.end("FINISHED")
print(time.process_time() - t0)
"""
)
STORE = (
    PRELUDE
    + f"""
import os
from mlflow.entities import Metric, Param
from mlflow.tracking import MlflowClient
from phygrasp.tracking import flatten
client = MlflowClient(tracking_uri=os.environ["PHYGRASP_MLFLOW_URI"])
run_id = client.create_run(os.environ["PHYGRASP_MLFLOW_EXPERIMENT"], tags={{"stage": "label_grasps"}}).info.run_id
client.log_batch(run_id, params=[Param(k, v) for k, v in flatten({PARAMS!r}).items()])
client.log_batch(run_id, metrics=[Metric("instances", 12.0, 0, 0), Metric("pairs", 4000.0, 0, 0)])
client.set_terminated(run_id, status="FINISHED")
print(time.process_time() - t0)
"""
)


def cpu_seconds(code: str, env: dict) -> float:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True).stdout
    return float(out.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    from phygrasp import tracking

    with tempfile.TemporaryDirectory() as tmp:
        tracking.start_invocation(Path(tmp) / "mlflow.db", "bench", {"seed": 0}, repo=Path(tmp))
        env = dict(os.environ)
        spool = [cpu_seconds(SPOOL, env) for _ in range(args.repeats)]
        store = [cpu_seconds(STORE, env) for _ in range(args.repeats)]
        written, kept = tracking.end_invocation("FINISHED")
    assert (written, kept) == (args.repeats, 0), (written, kept)
    s, d = statistics.median(spool), statistics.median(store)
    print(json.dumps({"spool_cpu_s_per_job": s, "store_cpu_s_per_job": d, "ratio": d / s, "repeats": args.repeats}))


if __name__ == "__main__":
    main()
