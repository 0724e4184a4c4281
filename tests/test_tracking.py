from pathlib import Path
from types import SimpleNamespace

import pytest

from phygrasp import tracking
from phygrasp.workflow import job


@pytest.fixture
def clean_env(monkeypatch):
    for key in (tracking.URI_ENV, tracking.PARENT_ENV, tracking.EXPERIMENT_ENV, tracking.SPOOL_ENV):
        monkeypatch.delenv(key, raising=False)
    yield monkeypatch


def fake_snakemake(tmp_path, **wildcards):
    return SimpleNamespace(
        log=[str(tmp_path / "job.log")], wildcards=wildcards, params={"configs_per_object": 8, "nested": {"a": 1}}
    )


def test_parent_and_child_runs_land_in_sqlite(tmp_path, clean_env):
    from mlflow.tracking import MlflowClient

    db = tmp_path / "mlflow.db"
    parent = tracking.start_invocation(db, "exp", {"seed": 3, "objects": {"per_category": 2}}, repo=tmp_path)
    with job(fake_snakemake(tmp_path, shard="1"), "sample_materials") as run:
        run.log_metrics({"instances": 12})
        run.set_tags({"summary_model": "m"})
    tracking.end_invocation("FINISHED")

    client = MlflowClient(tracking_uri=tracking.tracking_uri(db))
    exp = client.get_experiment_by_name("exp")
    runs = client.search_runs([exp.experiment_id])
    assert len(runs) == 2
    child = next(r for r in runs if r.info.run_id != parent)
    assert child.data.tags["mlflow.parentRunId"] == parent
    assert child.data.tags["stage"] == "sample_materials" and child.data.tags["shard"] == "1"
    assert child.data.tags["summary_model"] == "m"
    assert child.data.params["configs_per_object"] == "8" and child.data.params["nested.a"] == "1"
    assert child.data.metrics["instances"] == 12 and "wall_time_s" in child.data.metrics
    assert child.info.status == "FINISHED"
    top = client.get_run(parent)
    assert top.data.params["objects.per_category"] == "2" and top.info.status == "FINISHED"


def test_jobs_never_open_the_store_and_a_broken_store_loses_no_record(tmp_path, clean_env):
    from mlflow.tracking import MlflowClient

    db = tmp_path / "mlflow.db"
    parent = tracking.start_invocation(db, "exp", {}, repo=tmp_path)
    good = db.read_bytes()
    db.write_bytes(b"this is not an sqlite database" * 100)  # broken while the jobs run
    out = tmp_path / "artefact.txt"
    with job(fake_snakemake(tmp_path, shard="0"), "read_objects") as run:
        out.write_text("science")
        run.log_metrics({"objects": 1})
        run.log_artifact(out)
    out.write_text("overwritten later")  # the record holds its own copy
    assert "MLflow tracking" not in (tmp_path / "job.log").read_text()  # the job never touched the store
    assert tracking.end_invocation("FINISHED") == (0, 1)  # cannot be written: kept
    spool = tmp_path / tracking.SPOOL_DIR
    assert len(list(spool.glob("job-*.json"))) == 1

    db.write_bytes(good)  # repaired: the next invocation writes it in, under the run it belonged to
    tracking.start_invocation(db, "exp", {}, repo=tmp_path)
    assert not list(spool.iterdir())
    client = MlflowClient(tracking_uri=tracking.tracking_uri(db))
    (child,) = client.search_runs([client.get_experiment_by_name("exp").experiment_id], "tags.stage = 'read_objects'")
    assert child.data.tags["mlflow.parentRunId"] == parent and child.data.metrics["objects"] == 1
    assert child.info.status == "FINISHED" and child.info.end_time >= child.info.start_time
    (stored,) = client.list_artifacts(child.info.run_id)
    assert (
        Path(client.download_artifacts(child.info.run_id, stored.path, str(tmp_path / "dl"))).read_text() == "science"
    )


def test_a_job_that_never_ended_lands_as_killed(tmp_path, clean_env):
    from mlflow.tracking import MlflowClient

    db = tmp_path / "mlflow.db"
    tracking.start_invocation(db, "exp", {}, repo=tmp_path)
    tracking.JobRun("train_bridge", {"variant": "full"}).log_metrics({"epoch_loss": 0.5}, step=3)  # killed here
    assert tracking.end_invocation("FAILED") == (1, 0)
    client = MlflowClient(tracking_uri=tracking.tracking_uri(db))
    (child,) = client.search_runs([client.get_experiment_by_name("exp").experiment_id], "tags.stage = 'train_bridge'")
    assert child.info.status == "KILLED"
    assert [(m.value, m.step) for m in client.get_metric_history(child.info.run_id, "epoch_loss")] == [(0.5, 3)]


def test_job_failure_marks_the_run_failed_and_reraises(tmp_path, clean_env):
    from mlflow.tracking import MlflowClient

    db = tmp_path / "mlflow.db"
    tracking.start_invocation(db, "exp", {}, repo=tmp_path)
    with pytest.raises(RuntimeError):
        with job(fake_snakemake(tmp_path), "label_grasps"):
            raise RuntimeError("boom")
    tracking.end_invocation("FAILED")
    client = MlflowClient(tracking_uri=tracking.tracking_uri(db))
    runs = client.search_runs([client.get_experiment_by_name("exp").experiment_id], "tags.stage = 'label_grasps'")
    assert runs[0].info.status == "FAILED"
    assert "boom" in (tmp_path / "job.log").read_text()


def test_without_parent_tracking_is_off(tmp_path, clean_env):
    with job(fake_snakemake(tmp_path), "x") as run:
        assert run.record is None


def test_parent_artefacts_and_metrics_land_beside_the_database(tmp_path, clean_env, monkeypatch):
    from mlflow.tracking import MlflowClient

    monkeypatch.chdir(tmp_path)
    db = tmp_path / "results" / "mlflow.db"
    parent = tracking.start_invocation(db, "exp", {"seed": 3}, repo=tmp_path)
    table = tmp_path / "table1.md"
    table.write_text("| a |\n")
    tracking.log_parent_artifacts([table])
    tracking.log_parent_metrics({"table1.phygrasp.general_top1": 61.5, "table2.vgn.test.auc_judd": float("nan")})
    tracking.end_invocation("FINISHED")
    assert (tmp_path / "results" / "mlflow-artifacts").is_dir() and not (tmp_path / "mlruns").exists()
    assert list((tmp_path / "results" / "mlflow-artifacts").rglob("table1.md"))
    run = MlflowClient(tracking_uri=tracking.tracking_uri(db)).get_run(parent)
    assert run.data.metrics == {"table1.phygrasp.general_top1": 61.5}  # non-finite values are not logged
