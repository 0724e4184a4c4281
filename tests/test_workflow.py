"""The whole DAG on the ten-object CI subset (tests/ten_objects.yaml), run once per session; and
once more on the same ten objects read from a folder of mesh files (tests/ten_meshes.yaml)."""

import json
import os
import re
import signal
import socket
import subprocess
import sys
import time
import urllib.request

import numpy as np
import pandas as pd
import pytest
from conftest import CI_CONFIG, REPO, SNAKEMAKE

from phygrasp.schemas import TRIAL_REASONS

pytestmark = pytest.mark.workflow
MESHES_CONFIG = REPO / "tests" / "ten_meshes.yaml"


def snakemake(workdir, *args, extra_config=(), check=True):
    configs = [str(CI_CONFIG), *map(str, extra_config)]
    proc = subprocess.run(
        [*SNAKEMAKE, "--directory", str(workdir), "--configfile", *configs, *args],
        capture_output=True,
        text=True,
        timeout=1800,
    )
    if check and proc.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{proc.stdout[-4000:]}\n{proc.stderr[-8000:]}")
    return proc


def planned_rules(proc) -> set[str]:
    """Rule names in a dry run's job table."""
    table = proc.stdout.split("Job stats:")[-1]
    return set(re.findall(r"^([a-z_]+)\s+\d+$", table, flags=re.M)) - {"total"}


def test_dag_produces_objects_instances_and_figures(ci_run):
    objects = pd.read_parquet(ci_run / "results/objects/objects.parquet")
    assert len(objects) == 10 and objects.category.nunique() == 10
    assert (pd.read_parquet(ci_run / "results/objects/rejects.parquet").shape[0]) == 0
    instances = pd.concat(pd.read_parquet(p) for p in sorted((ci_run / "results/instances").glob("shard-*.parquet")))
    assert len(instances) == 40 and instances.instance_id.is_unique
    assert (instances.mass > 0).all()
    assert (ci_run / "results/figures/dataset_stats.png").stat().st_size > 10_000
    assert (ci_run / "results/logs/materials/sample_materials-0.log").read_text().count("done sample_materials") == 1


def test_dag_labels_grasps_for_most_instances(ci_run):
    grasps = pd.concat(pd.read_parquet(p) for p in sorted((ci_run / "results/grasps").glob("shard-*.parquet")))
    rejects = pd.concat(pd.read_parquet(p) for p in sorted((ci_run / "results/grasps").glob("rejects-*.parquet")))
    assert len(grasps) + len(rejects) == 40
    assert len(grasps) >= 20, "most instances of the CI subset must get labels"
    assert (grasps.n_positive >= 10).all()
    assert set(rejects.reason) <= {"too_few_positives"}
    assert len(list((ci_run / "results/figures/affordance_maps").glob("*.png"))) >= 1


def test_dag_summarises_splits_and_judges_labelled_instances(ci_run):
    grasps = pd.concat(
        pd.read_parquet(p, columns=["instance_id"]) for p in sorted((ci_run / "results/grasps").glob("shard-*.parquet"))
    )
    splits = pd.read_parquet(ci_run / "results/splits/splits.parquet")
    assert sorted(splits.instance_id) == sorted(grasps.instance_id)
    assert set(splits.split) <= {"train", "val", "test"} and (splits.split == "test").any()
    # the test set and the validation set each get a hard set of their own (the rules judge's top share)
    assert not splits[splits.split == "train"].hard.any() and splits[splits.split == "test"].hard.any()
    language = pd.concat(pd.read_parquet(p) for p in sorted((ci_run / "results/language").glob("shard-*.parquet")))
    assert len(language) == 40 and (language.status == "ok").all()
    assert language.summary.str.len().min() > 20


def test_dag_extracts_features_and_trains_every_variant(ci_run):
    import json

    from phygrasp.features.language import read_language_features
    from phygrasp.features.vision import read_vision_features

    ids, global_feat, local_feat = read_vision_features(ci_run / "results/features/vision/shard-0.parquet")
    assert global_feat.shape[1] == 1024 and local_feat.shape[1:] == (2048, 64)
    _, language, info = read_language_features(ci_run / "results/features/language/shard-0.parquet")
    assert language.shape[1] == 576 and info["layer"] == 19
    assert set(json.loads((ci_run / "results/features/probe.json").read_text())) == {
        "category_from_global",
        "part_from_local",
    }
    splits = pd.read_parquet(ci_run / "results/splits/splits.parquet")
    for variant in ("full", "no_local", "no_global", "no_language"):
        assert (ci_run / f"results/models/{variant}/best.safetensors").is_file()
        pairs = pd.read_parquet(ci_run / f"results/predictions/{variant}/test.parquet")
        assert set(pairs.instance_id) <= set(splits[splits.split == "test"].instance_id)
        assert len(pairs) > 0 and (pairs.width <= 0.14 + 1e-9).all()


def test_dag_simulates_every_method_and_writes_the_tables(ci_run):
    methods = [
        "analytical",
        "physics_blind",
        "contact_graspnet",
        "vgn",
        "phygrasp",
        "phygrasp_no_local",
        "phygrasp_no_global",
        "phygrasp_no_language",
    ]
    splits = pd.read_parquet(ci_run / "results/splits/splits.parquet")
    test_ids = set(splits[splits.split == "test"].instance_id)
    for method in methods:
        trials = pd.read_parquet(ci_run / f"results/sim/{method}/trials.parquet")
        assert set(trials.instance_id) <= test_ids and (trials["rank"] < 5).all()
        assert set(trials.reason) <= set(TRIAL_REASONS)
        # evaluation.stop_after_success: after an instance's first success only approaches are checked
        first = trials[trials.success].groupby("instance_id")["rank"].min()
        later = trials[trials["rank"] > trials.instance_id.map(first).fillna(5)]
        assert set(later.reason) <= {"after_success", "collision_on_approach"}
    analytical = pd.read_parquet(ci_run / "results/sim/analytical/trials.parquet")
    assert set(analytical.instance_id) == test_ids  # every test instance has positives
    # the wiring: analytical positives mostly hold in the simulator (top-5 on every instance and
    # top-1 on 7 of the 8 of this subset; a simulator that slipped every trial gives 0) ...
    assert analytical.groupby("instance_id").success.any().mean() >= 0.75
    assert (analytical[analytical["rank"] == 0].reason == "success").mean() >= 0.5
    assert (analytical.reason == "after_success").any()
    # ... and the analytical ranker solves with each instance's materials, the physics-blind one
    # with a single default: their top-5 pairs differ (on all 8 test instances of this subset)
    ranked = {
        m: pd.read_parquet(ci_run / f"results/methods/{m}/shard-0.parquet") for m in ("analytical", "physics_blind")
    }
    top = {
        m: t[t["rank"] < 5].groupby("instance_id").p1.apply(lambda p: np.round(np.stack(p), 6))
        for m, t in ranked.items()
    }
    differ = [not np.array_equal(top["analytical"][i], top["physics_blind"].get(i)) for i in top["analytical"].index]
    assert np.mean(differ) >= 0.5, differ
    for table in ("table1", "table1_check", "trial_outcomes", "table2", "table3", "table4_sim"):
        for ext in ("csv", "md", "tex"):
            assert (ci_run / f"results/tables/{table}.{ext}").stat().st_size > 100
    # the generated collision share is the trials' own, over the general (= whole test) set
    outcomes = pd.read_csv(ci_run / "results/tables/trial_outcomes.csv").set_index("key")
    phygrasp = pd.read_parquet(ci_run / "results/sim/phygrasp/trials.parquet")
    assert outcomes.loc["phygrasp", "trials"] == len(phygrasp)
    assert outcomes.loc["phygrasp", "collision_on_approach_pct"] == pytest.approx(
        100 * (phygrasp.reason == "collision_on_approach").mean()
    )
    assert {"phygrasp_unchecked", "vgn", "contact_graspnet", "analytical"} <= set(outcomes.index)
    check = pd.read_csv(ci_run / "results/tables/table1_check.csv")
    assert list(check.key) == [
        "contact_graspnet_unchecked",
        "contact_graspnet",
        "vgn_unchecked",
        "vgn",
        "phygrasp_unchecked",
        "phygrasp",
    ]
    table1 = pd.read_csv(ci_run / "results/tables/table1.csv")
    assert {
        "Analytical (upper bound)",
        "Physics-blind analytical",
        "Contact-GraspNet (ACRONYM weights)",
        "VGN (retrained on our data)",
        "PhyGrasp",
    } <= set(table1.method)
    for figure in ("affordance_comparison", "success_rates", "grasps_on_map", "rule_graph"):
        assert (ci_run / f"results/figures/{figure}.png").stat().st_size > 10_000
    run_time = (ci_run / "results/tables/run_time.md").read_text()
    assert run_time.startswith("<!-- generated by the profile_run rule") and "on 2 cores (--cores)" in run_time
    summary = (ci_run / "results/tables/summary.md").read_text()
    assert f"{len(test_ids)} test instances" in summary and "Table I:" in summary and "Table IV-sim" in summary
    assert (ci_run / "results/figures/challenge_twins.png").stat().st_size > 10_000


def test_dag_runs_the_challenge_set_through_the_test_sets_rules(ci_run):
    from phygrasp.materials.challenge import CONDITIONS, PATTERNS, decode

    results = ci_run / "results"
    splits = pd.read_parquet(results / "splits/splits.parquet")
    test_objects = set(splits.object_id[splits.split == "test"])
    instances = pd.concat(pd.read_parquet(p) for p in sorted((results / "challenge/instances").glob("shard-*.parquet")))
    assert set(instances.object_id) <= test_objects and instances.instance_id.is_unique  # unseen objects only
    assert not set(instances.instance_id) & set(splits.instance_id)
    twins = pd.read_parquet(results / "challenge/twins.parquet")
    assert sorted(twins.instance_id) == sorted(instances.instance_id)
    assert {(p, c) for p in PATTERNS for c in CONDITIONS} == set(zip(twins.pattern, twins.condition))
    assert [decode(k)[0] for k in instances.sort_values("instance_id").config_index] == list(
        twins.sort_values("instance_id").pattern
    )
    kept = twins[twins.kept]
    assert kept.reason.isna().all() and twins[~twins.kept].reason.notna().all()
    assert (kept.groupby(["object_id", "pattern", "twin"]).size() == 2).all()  # whole twin pairs only
    # the labeller's summaries and labels, as for the test set
    language = pd.concat(pd.read_parquet(p) for p in sorted((results / "challenge/language").glob("shard-*.parquet")))
    assert set(language.instance_id) == set(instances.instance_id) and (language.status == "ok").all()
    table = pd.read_csv(results / "tables/table4_sim.csv")
    ours = table[table.source == "ours"]
    assert {"analytical", "physics_blind", "contact_graspnet", "vgn", "phygrasp", "phygrasp_no_language"} <= set(
        ours.key
    )
    for pattern in PATTERNS:
        normal = ours[(ours.key == "analytical") & (ours.condition == "normal")]
        assert int(normal[f"{pattern}_top1_n"].iloc[0]) == int(
            ((kept.pattern == pattern) & (kept.condition == "normal")).sum()
        )
    if len(kept):  # every method was simulated on the kept twins, under the @challenge name
        trials = pd.read_parquet(results / "challenge/sim/analytical/shard-0.parquet")
        assert set(trials.instance_id) <= set(kept.instance_id) and set(trials.method) == {"analytical@challenge"}


def test_dag_writes_table5_from_the_force_labels_of_the_test_objects(ci_run):
    results = ci_run / "results"
    splits = pd.read_parquet(results / "splits/splits.parquet")
    force = pd.concat(pd.read_parquet(p) for p in sorted((results / "grasps/force").glob("shard-*.parquet")))
    grasps = pd.concat(pd.read_parquet(p) for p in sorted(results.glob("grasps/shard-*.parquet")))
    assert set(grasps.instance_id) <= set(force.instance_id)  # 20 N holds a subset of what some force holds
    test = pd.read_parquet(results / "force/test.parquet")
    assert set(test.object_id) <= set(splits.object_id[splits.split.isin(["test", "test_spare"])])
    assert set(test.instance_id) <= set(force.instance_id) and len(test) > 0
    table = pd.read_csv(results / "tables/table5_force.csv").set_index(["method", "subset"])
    assert int(table.loc[("force_fixed", "all"), "n"]) == len(test)
    for method in ("force_oracle", "force_fixed", "force_heuristic"):
        pairs = pd.concat(pd.read_parquet(p) for p in sorted((results / f"force/methods/{method}").glob("shard-*")))
        trials = pd.concat(pd.read_parquet(p) for p in sorted((results / f"force/sim/{method}").glob("shard-*")))
        forces = pairs.set_index("instance_id").grip_force.clip(upper=70.0)
        assert sorted(trials.instance_id) == sorted(test.instance_id)  # top-1 only, one pair each
        np.testing.assert_allclose(trials.set_index("instance_id").grip_force, forces.loc[trials.instance_id])
    assert table.loc[("force_oracle", "all"), "appropriate"] == 100.0
    # the learned rows: each head-carrying variant's own top-1 pair at 20 N and at its head's force,
    # and the shared pair at its head's force, each trial closing at the force of its row
    own = pd.read_parquet(results / "force/learned/full_fixed.parquet")
    assert set(own.instance_id) <= set(test.instance_id) and (own["rank"] == 0).all() and (own.grip_force == 20).all()
    predicted = pd.read_parquet(results / "force/learned/full_force.parquet")
    np.testing.assert_array_equal(np.stack(predicted.p1), np.stack(own.p1))  # the same pairs
    assert ((predicted.grip_force > 0) & (predicted.grip_force <= 70)).all() and predicted.grip_force.nunique() > 1
    shared = pd.read_parquet(results / "force/learned/full_force_shared.parquet").set_index("instance_id")
    oracle = pd.concat(pd.read_parquet(p) for p in sorted((results / "force/methods/force_oracle").glob("shard-*")))
    oracle = oracle.set_index("instance_id").loc[shared.index]
    np.testing.assert_array_equal(np.stack(shared.p1), np.stack(oracle.p1))  # the oracle's pair, another force
    trials = pd.read_parquet(results / "force/sim/full_force/shard-0.parquet").set_index("instance_id")
    np.testing.assert_allclose(trials.grip_force, predicted.set_index("instance_id").grip_force.loc[trials.index])
    intervals = pd.read_parquet(results / "force/learned/intervals/full/shard-0.parquet")
    assert sorted(intervals.instance_id) == sorted(own.instance_id)
    for method in ("full_fixed", "full_force", "full_force_shared", "no_language_force"):
        assert table.loc[(method, "all"), "n"] == len(test) and not np.isnan(table.loc[(method, "all"), "appropriate"])


def test_rerun_after_success_does_nothing(ci_run):
    proc = snakemake(ci_run, "-n")
    assert "Nothing to be done" in proc.stdout + proc.stderr


def test_forcerun_one_stage_reruns_it_and_its_dependents_only(ci_run):
    rules = planned_rules(snakemake(ci_run, "-n", "--forcerun", "sample_materials"))
    assert {"sample_materials", "plot_dataset_stats"} <= rules
    assert not rules & {"generate_objects", "read_objects", "merge_objects", "sample_clouds"}


def test_the_analyses_switched_on_over_a_finished_run_add_their_jobs_only(ci_run):
    rules = planned_rules(snakemake(ci_run, "-n", extra_config=[REPO / "configs" / "analyses.yaml"]))
    analyses = {
        f"{step}_{kind}"
        for step in ("train_bridge", "predict_grasps", "simulate_top1")
        for kind in ("fraction", "choice")
    } | {"predict_grasps_val", "simulate_top1_val", "plot_scaling_curve", "compare_language_choices"}
    assert {"plot_scaling_curve", "compare_language_choices"} <= rules
    # no feature, model or table of the default run is redone; `all`, the target rule without
    # outputs, is planned whenever any job is; the rule graph is redrawn (it is the config's, and
    # the analyses add rules), the time profile is not
    assert rules <= analyses | {"all", "render_rule_graph"} and "profile_run" not in rules


def test_changing_a_stage_key_reruns_that_stage_only(ci_run, tmp_path):
    override = tmp_path / "more_configs.yaml"
    override.write_text("materials:\n  configs_per_object: 5\n")
    rules = planned_rules(snakemake(ci_run, "-n", extra_config=[override]))
    assert "sample_materials" in rules
    assert not rules & {"generate_objects", "read_objects", "merge_objects"}


def test_every_job_has_a_child_run_under_one_parent(ci_run):
    from mlflow.tracking import MlflowClient

    from phygrasp.tracking import tracking_uri

    client = MlflowClient(tracking_uri=tracking_uri(ci_run / "results/mlflow.db"))
    runs = client.search_runs([client.get_experiment_by_name("phygrasp").experiment_id], max_results=1000)
    parents = [r for r in runs if r.data.tags.get("phygrasp.kind") == "invocation"]
    assert len(parents) == 1 and parents[0].info.status == "FINISHED"
    children = [r for r in runs if r.data.tags.get("mlflow.parentRunId") == parents[0].info.run_id]
    stages = {r.data.tags["stage"] for r in children}
    assert {
        "generate_objects",
        "read_objects",
        "merge_objects",
        "sample_materials",
        "plot_dataset_stats",
        "sample_clouds",
        "label_grasps",
        "plot_affordance_maps",
        "summarise_instances",
        "split_instances",
        "judge_hard_set",
        "pretrain_vision",
        "extract_vision",
        "extract_language",
        "encode_neutral_sentence",
        "probe_features",
        "train_bridge",
        "predict_grasps",
        "rank_analytical",
        "rank_physics_blind",
        "rank_contact_graspnet",
        "simulate_grasps",
        "merge_trials",
        "make_success_tables",
        "score_affordance_maps",
        "build_tsdf",
        "train_vgn",
        "predict_vgn",
        "make_challenge_table",
        "decompose_objects",
    } <= stages
    assert all(r.info.status == "FINISHED" for r in children)


def _rest(url, body=None):
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(url, data=data, headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=30) as response:
        return json.loads(response.read())


def test_mlflow_server_serves_the_run_tree_and_the_table_metrics(ci_run, tmp_path):
    from phygrasp.tracking import tracking_uri

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    base = f"http://127.0.0.1:{port}"
    server = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "mlflow",
            "server",
            "--backend-store-uri",
            tracking_uri(ci_run / "results/mlflow.db"),
            "--host",
            "127.0.0.1",
            "--port",
            str(port),
            "--workers",
            "1",
        ],
        cwd=tmp_path,
        env={**os.environ, "MLFLOW_SERVER_ENABLE_JOB_EXECUTION": "false"},
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 120
        while True:
            try:
                urllib.request.urlopen(f"{base}/health", timeout=5)
                break
            except OSError:
                assert server.poll() is None and time.monotonic() < deadline, "mlflow server did not come up"
                time.sleep(1)
        exp = _rest(f"{base}/api/2.0/mlflow/experiments/get-by-name?experiment_name=phygrasp")["experiment"]
        runs = _rest(
            f"{base}/api/2.0/mlflow/runs/search", {"experiment_ids": [exp["experiment_id"]], "max_results": 1000}
        )["runs"]
        tags = [{t["key"]: t["value"] for t in r["data"].get("tags", [])} for r in runs]
        parents = [r for r, t in zip(runs, tags) if t.get("phygrasp.kind") == "invocation"]
        assert len(parents) == 1
        parent = parents[0]
        children = [t for t in tags if t.get("mlflow.parentRunId") == parent["info"]["run_id"]]
        n_jobs = len(list((ci_run / "results/logs").rglob("*.log")))  # one log per job
        assert len(children) == n_jobs and {"label_grasps", "train_bridge", "make_success_tables"} <= {
            t["stage"] for t in children
        }
        metrics = {m["key"]: m["value"] for m in parent["data"]["metrics"]}
        table1 = pd.read_csv(ci_run / "results/tables/table1.csv")
        ours = table1[table1.source == "ours"].set_index("key")
        for method in ("analytical", "phygrasp"):
            for column in ("general_top1", "general_top5", "hard_top1", "hard_top5"):
                assert metrics[f"table1.{method}.{column}"] == pytest.approx(ours.loc[method, f"{column}_rate"])
        assert any(k.startswith("table2.") for k in metrics) and any(k.startswith("table4_sim.") for k in metrics)
        params = {p["key"]: p["value"] for p in parent["data"]["params"]}
        assert {"seed", "shards", "grasps.n_samples"} <= set(params)  # the config, flattened
        assert re.fullmatch(r"[0-9a-f]{40}", tags[runs.index(parent)]["git_commit"])
        listed = _rest(f"{base}/api/2.0/mlflow/artifacts/list?run_id={parent['info']['run_id']}")
        assert {"table1.md", "summary.md", "success_rates.png", "dataset_stats.png"} <= {
            f["path"] for f in listed.get("files", [])
        }
    finally:
        server.terminate()
        server.wait(timeout=30)


def test_a_run_killed_while_labelling_restarts_to_identical_artefacts(ci_run, tmp_path):
    workdir, target = tmp_path / "killed", "results/grasps/shard-0.parquet"
    cmd = [*SNAKEMAKE, "--directory", str(workdir), "--configfile", str(CI_CONFIG), "--cores", "2", target]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    log = workdir / "results/logs/grasps/label_grasps-0.log"
    deadline = time.monotonic() + 600
    while not (log.exists() and "start label_grasps" in log.read_text()):
        assert proc.poll() is None and time.monotonic() < deadline, "snakemake ended before labelling started"
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGTERM)  # snakemake and the labelling job, mid-stage
    proc.wait(timeout=120)
    assert not (workdir / target).exists(), "the labelling job finished before it could be killed"
    snakemake(workdir, "--cores", "2", target)  # the default profile reruns what was incomplete
    timing = ["solve_time_s", "label_time_s"]  # wall-clock seconds, the only fields allowed to differ
    restarted = pd.read_parquet(workdir / target).drop(columns=timing)
    uninterrupted = pd.read_parquet(ci_run / target).drop(columns=timing)
    pd.testing.assert_frame_equal(restarted, uninterrupted)
    for name in ("objects/shard-0.parquet", "instances/shard-0.parquet", "clouds/shard-0.parquet"):
        pd.testing.assert_frame_equal(
            pd.read_parquet(workdir / "results" / name), pd.read_parquet(ci_run / "results" / name)
        )


def test_report_is_self_contained_with_every_figure_and_table_captioned(ci_run):
    report = ci_run / "report.html"
    snakemake(ci_run, "--report", str(report))
    html = report.read_text(errors="replace")
    assert report.stat().st_size > 200_000  # the figures are embedded, not linked
    off_in_ci = {"scaling_curve.rst"}  # network.scaling is off by default
    for caption in sorted(
        set((REPO / "workflow" / "report").glob("*.rst")) - {REPO / "workflow" / "report" / n for n in off_in_ci}
    ):
        first_words = " ".join(caption.read_text().split()[:4])
        assert first_words in html, f"caption {caption.name} missing from the report"
    for name in (
        "table1.md",
        "table2.md",
        "table3.md",
        "table4_sim.md",
        "summary.md",
        "dataset_stats.png",
        "affordance_comparison.png",
        "success_rates.png",
        "grasps_on_map.png",
        "challenge_twins.png",
        "rule_graph.png",
    ):
        assert name in html


@pytest.fixture(scope="session")
def meshes_run(tmp_path_factory):
    """The DAG with ``objects.source: meshes`` on tests/mesh_folder.py's folder (written into the
    working directory, where tests/ten_meshes.yaml points); (working directory, expected objects)."""
    from mesh_folder import write_mesh_folder

    workdir = tmp_path_factory.mktemp("meshes-run")
    expected = write_mesh_folder(workdir / "scans", seed=0)
    snakemake(workdir, "--cores", "2", extra_config=[MESHES_CONFIG])
    return workdir, expected


def test_a_mesh_folder_goes_through_labels_to_tables_with_the_same_schemas(meshes_run):
    import numpy as np
    import pyarrow.parquet as pq
    from mesh_folder import BROKEN

    from phygrasp import schemas

    workdir, expected = meshes_run
    results = workdir / "results"
    proc = snakemake(workdir, "-n", extra_config=[MESHES_CONFIG])
    assert "Nothing to be done" in proc.stdout + proc.stderr and not (results / "objects" / "synthetic").exists()
    for pattern, schema in (
        ("objects/objects.parquet", schemas.OBJECTS),
        ("objects/rejects.parquet", schemas.REJECTS),
        ("instances/shard-*.parquet", schemas.INSTANCES),
        ("clouds/shard-*.parquet", schemas.CLOUDS),
        ("grasps/shard-*.parquet", schemas.GRASPS),
        ("grasps/rejects-*.parquet", schemas.REJECTS),
        ("language/shard-*.parquet", schemas.LANGUAGE),
        ("splits/splits.parquet", schemas.SPLITS),
        ("features/vision/shard-*.parquet", schemas.VISION_FEATURES),
        ("predictions/full/test.parquet", schemas.PREDICTIONS),
        ("sim/phygrasp/trials.parquet", schemas.SIM_TRIALS),
    ):
        paths = sorted(results.glob(pattern))
        assert paths, pattern
        for path in paths:
            schemas.read_table(path, schema, columns=[])  # the schema's name and version
            assert pq.read_schema(path).remove_metadata() == schema.remove_metadata(), path
    objects = pd.read_parquet(results / "objects/objects.parquet").set_index("object_id")
    assert sorted(objects.index) == sorted(expected) and set(objects.source) == {"meshes"}
    for object_id, want in expected.items():
        assert objects.category[object_id] == want["category"]
        np.testing.assert_allclose(objects.extents[object_id], want["extents"], atol=1e-5, err_msg=object_id)  # m, z-up
    rejects = pd.read_parquet(results / "objects/rejects.parquet")
    assert list(zip(rejects.id, rejects.reason)) == [(BROKEN, "mesh_parse_error")]
    instances = pd.concat(pd.read_parquet(p) for p in sorted((results / "instances").glob("shard-*.parquet")))
    assert len(instances) == 40 and set(instances.object_id) == set(expected)
    grasps = pd.concat(pd.read_parquet(p) for p in sorted((results / "grasps").glob("shard-*.parquet")))
    labelled_rejects = pd.concat(pd.read_parquet(p) for p in sorted((results / "grasps").glob("rejects-*.parquet")))
    assert len(grasps) + len(labelled_rejects) == 40 and (grasps.n_positive >= 10).all()
    assert len(grasps) >= 15 and grasps.object_id.nunique() >= 6, "most objects must get labels"
    splits = pd.read_parquet(results / "splits/splits.parquet")
    assert sorted(splits.instance_id) == sorted(grasps.instance_id) and (splits.split == "test").any()
    for table in ("table1", "table2", "table3", "table4_sim"):
        assert (results / f"tables/{table}.csv").stat().st_size > 100
    assert "Dataset: 10 objects, 40 instances" in (results / "tables/summary.md").read_text()
