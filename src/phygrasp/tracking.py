"""MLflow tracking for every stage: one parent run per ``snakemake`` invocation, one child per job.

The sqlite store is created once, by the Snakefile's ``onstart`` handler, which also opens the
parent run. Jobs never open the store: a job's run (its tags, params, metrics with their times,
artefacts and status) is a JSON record in the spool folder beside the database, and the
invocation's ``onsuccess``/``onerror`` handler writes every record into MLflow
(:func:`ingest_spool`). Importing mlflow and opening the store cost a job about 3 CPU-s, 10 % of
the default run's CPU over its ~185 jobs; a record costs milliseconds, and no two jobs ever
contend for the sqlite file. The parent run's id and the spool folder reach jobs through the
environment (``PHYGRASP_PARENT_RUN``, ``PHYGRASP_MLFLOW_SPOOL``).

Tracking is a side channel: every call here catches its own failures and reports them to the
job's log, so a broken store never loses a job's artefacts, and a record that cannot be written
into the store stays in the spool (the next invocation tries again). A job killed before it
ended lands as ``KILLED``.
"""

from __future__ import annotations

import json
import logging
import math
import os
import shutil
import subprocess
import time
import uuid
from collections.abc import Mapping
from pathlib import Path

log = logging.getLogger(__name__)

URI_ENV = "PHYGRASP_MLFLOW_URI"
PARENT_ENV = "PHYGRASP_PARENT_RUN"
EXPERIMENT_ENV = "PHYGRASP_MLFLOW_EXPERIMENT"
SPOOL_ENV = "PHYGRASP_MLFLOW_SPOOL"
SPOOL_DIR = "mlflow-spool"  # beside the database
_MAX_PARAM_LEN = 6000  # mlflow 3 param value limit
_BATCH = 100  # params per log_batch (MLflow's limit); metrics go 500 at a time (limit 1000)


def tracking_uri(db_path) -> str:
    """sqlite URI for ``db_path`` (absolute, as mlflow needs)."""
    return f"sqlite:///{Path(db_path).resolve()}"


def _client(uri: str):
    from mlflow.tracking import MlflowClient

    return MlflowClient(tracking_uri=uri)


def _now_ms() -> int:
    return int(time.time() * 1000)


def flatten(params: Mapping, prefix: str = "") -> dict[str, str]:
    """Nested config -> {"a.b.c": "value"} strings, as MLflow params."""
    out: dict[str, str] = {}
    for key, value in params.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(flatten(value, f"{name}."))
        else:
            out[name] = str(value)[:_MAX_PARAM_LEN]
    return out


def git_commit(repo: Path) -> str:
    try:
        return subprocess.run(
            ["git", "-C", str(repo), "rev-parse", "HEAD"], capture_output=True, text=True, check=True, timeout=10
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def start_invocation(db_path, experiment: str, config: Mapping, repo: Path) -> str:
    """Create the store if needed, write in what an earlier invocation left in the spool, open
    the invocation's parent run and export it to child jobs."""
    from mlflow.entities import Param, RunTag

    Path(db_path).parent.mkdir(parents=True, exist_ok=True)
    uri = tracking_uri(db_path)
    client = _client(uri)
    exp = client.get_experiment_by_name(experiment)
    # artefacts beside the database (under results/), not in ./mlruns of whatever the cwd is
    artifacts = (Path(db_path).resolve().parent / "mlflow-artifacts").as_uri()
    exp_id = exp.experiment_id if exp else client.create_experiment(experiment, artifact_location=artifacts)
    spool = Path(db_path).resolve().parent / SPOOL_DIR
    spool.mkdir(exist_ok=True)
    ingest_spool(client, spool)
    commit = git_commit(repo)
    run = client.create_run(
        exp_id,
        tags={"phygrasp.kind": "invocation", "git_commit": commit},
        run_name=f"snakemake {time.strftime('%Y-%m-%d %H:%M:%S')}",
    )
    params = [Param(k, v) for k, v in flatten(config).items()]
    for i in range(0, len(params), _BATCH):
        client.log_batch(run.info.run_id, params=params[i : i + _BATCH])
    client.log_batch(run.info.run_id, tags=[RunTag("mlflow.source.git.commit", commit)])
    os.environ.update({URI_ENV: uri, PARENT_ENV: run.info.run_id, EXPERIMENT_ENV: exp_id, SPOOL_ENV: str(spool)})
    return run.info.run_id


def end_invocation(status: str = "FINISHED") -> tuple[int, int]:
    """Write the jobs' records into the store, then close the parent run opened by
    :func:`start_invocation` (FINISHED or FAILED). Returns (records written, records kept)."""
    uri, run_id, spool = (os.environ.get(k) for k in (URI_ENV, PARENT_ENV, SPOOL_ENV))
    if not (uri and run_id):
        return 0, 0
    try:
        client = _client(uri)
        counts = ingest_spool(client, Path(spool)) if spool else (0, 0)
        client.set_terminated(run_id, status=status)
        return counts
    except Exception as exc:  # tracking must never break the run
        log.warning("MLflow: could not close parent run %s: %s", run_id, exc)
        return 0, len(list(Path(spool).glob("*.json"))) if spool else 0


def ingest_spool(client, spool: Path) -> tuple[int, int]:
    """Write every record in ``spool`` into the store, oldest first: a job's record becomes its
    child run (start and end times, tags, params, metrics at their steps and times, artefacts,
    status; one still RUNNING ended unseen and lands as KILLED), a parent record adds metrics and
    artefacts to its invocation's run. A written record leaves the spool; one that fails stays.
    Returns (written, kept)."""
    records = []
    for path in Path(spool).glob("*.json"):
        try:
            records.append((json.loads(path.read_text()), path))
        except (OSError, ValueError) as exc:  # a record cut short by a crash: keep it for a look
            log.warning("MLflow: unreadable spool record %s: %s", path, exc)
    written = kept = 0
    for record, path in sorted(records, key=lambda r: (r[0]["start_ms"], r[1].name)):
        try:
            _write_record(client, record)
        except Exception as exc:
            log.warning("MLflow: could not write %s into the store (kept in the spool): %s", path.name, exc)
            kept += 1
            continue
        path.unlink()
        shutil.rmtree(path.with_suffix(""), ignore_errors=True)
        written += 1
    return written, kept


def _write_record(client, record: dict) -> None:
    from mlflow.entities import Metric, Param

    if record["kind"] == "job":
        run_id = client.create_run(
            record["experiment_id"], start_time=record["start_ms"], tags=record["tags"], run_name=record["run_name"]
        ).info.run_id
    else:
        run_id = record["parent"]
    params = [Param(k, v) for k, v in record.get("params", {}).items()]
    for i in range(0, len(params), _BATCH):
        client.log_batch(run_id, params=params[i : i + _BATCH])
    metrics = [Metric(k, float(v), ms, step) for k, v, ms, step in record["metrics"]]
    for i in range(0, len(metrics), 5 * _BATCH):
        client.log_batch(run_id, metrics=metrics[i : i + 5 * _BATCH])
    for path in record["artifacts"]:
        client.log_artifact(run_id, path)
    if record["kind"] == "job":
        status = "KILLED" if record["status"] == "RUNNING" else record["status"]
        client.set_terminated(run_id, status=status, end_time=record.get("end_ms"))


class _Record:
    """One spool record: a JSON file (rewritten atomically on every change) and a folder holding
    copies of its artefacts, so a record stays whole whatever later happens to the outputs."""

    def __init__(self, spool: str, kind: str, **fields):
        self.path = Path(spool) / f"{kind}-{uuid.uuid4().hex}.json"
        self.data = {"kind": kind, "start_ms": _now_ms(), "metrics": [], "artifacts": [], **fields}
        self.save()

    def save(self) -> None:
        tmp = self.path.with_name(f".{self.path.name}.tmp")
        tmp.write_text(json.dumps(self.data))
        os.replace(tmp, self.path)

    def add_metrics(self, metrics: Mapping[str, float], step: int) -> None:
        now = _now_ms()
        self.data["metrics"] += [[k, float(v), now, step] for k, v in metrics.items()]

    def add_artifact(self, path) -> None:
        folder = self.path.with_suffix("")
        folder.mkdir(exist_ok=True)
        copy = folder / str(len(self.data["artifacts"])) / Path(path).name  # same names, no clash
        copy.parent.mkdir()
        shutil.copy2(path, copy)
        self.data["artifacts"].append(str(copy))


def _parent_record(**fields) -> None:
    spool, parent = os.environ.get(SPOOL_ENV), os.environ.get(PARENT_ENV)
    if not (spool and parent):
        return
    try:
        record = _Record(spool, "parent", parent=parent)
        for path in fields.get("artifacts", ()):
            record.add_artifact(path)
        record.add_metrics(fields.get("metrics", {}), 0)
        record.save()
    except Exception as exc:
        log.warning("MLflow: could not record for the parent run: %s", exc)


def log_parent_artifacts(paths) -> None:
    """Attach final artefacts (tables, figures) to the invocation's parent run."""
    _parent_record(artifacts=list(paths))


def log_parent_metrics(metrics: Mapping[str, float]) -> None:
    """Record final numbers (table cells) on the invocation's parent run, so two invocations can
    be compared in the MLflow UI without opening their children (non-finite values are left out)."""
    finite = {k: v for k, v in metrics.items() if math.isfinite(v)}
    if finite:
        _parent_record(metrics=finite)


class JobRun:
    """A child run of the invocation for one job, recorded in the spool. Without a parent in the
    environment (a job run outside Snakemake, or tracking disabled) every method is a no-op."""

    def __init__(self, stage: str, tags: Mapping[str, str] | None = None, params: Mapping | None = None):
        self.stage = stage
        self.record: _Record | None = None
        spool, parent, exp_id = (os.environ.get(k) for k in (SPOOL_ENV, PARENT_ENV, EXPERIMENT_ENV))
        if not (spool and parent and exp_id):
            log.info("MLflow tracking off for this job (no parent run in the environment)")
            return
        all_tags = {"mlflow.parentRunId": parent, "phygrasp.kind": "job", "stage": stage}
        all_tags.update({k: str(v) for k, v in (tags or {}).items()})
        fields = {
            "experiment_id": exp_id,
            "parent": parent,
            "run_name": "/".join([stage, *(str(v) for v in (tags or {}).values())]),
            "tags": all_tags,
            "params": flatten(params or {}),
            "status": "RUNNING",
        }
        self._do(lambda: setattr(self, "record", _Record(spool, "job", **fields)))

    def _do(self, change) -> None:
        try:
            change()
            if self.record is not None:
                self.record.save()
        except Exception as exc:
            log.warning("MLflow tracking failed for %s (artefacts are unaffected): %s", self.stage, exc)
            self.record = None

    def log_metrics(self, metrics: Mapping[str, float], step: int | None = None) -> None:
        if self.record is not None:
            self._do(lambda: self.record.add_metrics(metrics, step or 0))

    def log_metric(self, key: str, value: float, step: int | None = None) -> None:
        self.log_metrics({key: value}, step)

    def set_tags(self, tags: Mapping[str, str]) -> None:
        """Tags known only once the job has worked (e.g. the model that answered)."""
        if self.record is not None:
            self._do(lambda: self.record.data["tags"].update({k: str(v) for k, v in tags.items()}))

    def log_artifact(self, path) -> None:
        if self.record is not None:
            self._do(lambda: self.record.add_artifact(path))

    def end(self, status: str) -> None:
        if self.record is not None:
            self._do(lambda: self.record.data.update(status=status, end_ms=_now_ms()))
