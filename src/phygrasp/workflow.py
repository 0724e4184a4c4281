"""Glue between Snakemake job scripts and the library: logging to the job's log file, the MLflow
child run, timing. A job script is then only::

    from phygrasp.workflow import job
    with job(snakemake, "sample_materials") as run:
        counts = materials.sample_shard(...)
        run.log_metrics(counts)
"""

from __future__ import annotations

import logging
import resource
import sys
import time
from contextlib import contextmanager

from phygrasp.tracking import JobRun


def setup_logging(log_path: str | None) -> None:
    """Send this process's logging (and warnings, and uncaught tracebacks) to ``log_path``."""
    handlers = [logging.FileHandler(log_path, mode="w")] if log_path else [logging.StreamHandler(sys.stderr)]
    logging.basicConfig(
        level=logging.INFO, handlers=handlers, force=True, format="%(asctime)s %(levelname)s %(name)s: %(message)s"
    )
    logging.captureWarnings(True)


@contextmanager
def job(smk, stage: str):
    """Run one Snakemake job: log to ``smk.log[0]``, track as a child run, record its wall time."""
    setup_logging(smk.log[0] if len(smk.log) else None)
    log = logging.getLogger(f"phygrasp.{stage}")
    wildcards = {k: v for k, v in smk.wildcards.items()}
    params = {k: v for k, v in smk.params.items()}
    run = JobRun(stage, tags=wildcards, params=params)
    log.info("start %s %s", stage, wildcards)
    start = time.perf_counter()
    try:
        yield run
    except BaseException:
        log.exception("%s failed", stage)
        run.end("FAILED")
        raise
    seconds, cpu = time.perf_counter() - start, process_cpu_seconds()
    log.info("done %s in %.2f s, %.2f CPU-s", stage, seconds, cpu)  # phygrasp.profile.JOB_CPU reads it
    run.log_metrics({"wall_time_s": seconds, "cpu_time_s": cpu})
    run.end("FINISHED")


def process_cpu_seconds() -> float:
    """User + system CPU seconds of this process since it started (every thread, the interpreter's
    start-up and imports included) and of the subprocesses it waited for. Exact, where Snakemake's
    ``benchmark:`` samples a job's CPU every 30 s after its first 15 s and so misses up to 30 s of
    each job's end."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def objects_input(inputs):
    """(objects table, the folder its part paths are relative to) of a job whose rule declares
    ``objects=`` (a shard's table) and ``meshes=`` (its mesh folder): ``phygrasp.objects.mesh_base``
    checks that the table's meshes are the declared ones."""
    from phygrasp.objects import mesh_base
    from phygrasp.schemas import OBJECTS, read_table

    objects = read_table(inputs.objects, OBJECTS)
    return objects, mesh_base(inputs.objects, inputs.meshes, objects)


def progress_logger(log: logging.Logger, what: str, every_s: float = 10.0):
    """A ``progress(done, total)`` callback that logs counts at most every ``every_s`` seconds."""
    last = [time.perf_counter()]

    def progress(done: int, total: int) -> None:
        now = time.perf_counter()
        if done == total or now - last[0] >= every_s:
            last[0] = now
            log.info("%d/%d %s (%.0f%%)", done, total, what, 100.0 * done / max(total, 1))

    return progress
