"""Table IV-sim end to end on one variant per scenario object, with tiny trained models, run
through the workflow's job script (evaluate_scenarios.py) as Snakemake would."""

from __future__ import annotations

import runpy
from pathlib import Path
from types import SimpleNamespace

import pandas as pd
import pytest
from trained_results import VISION, make_trained_results

from phygrasp.config import stage_params, validate
from phygrasp.evaluation import scenario_run, scenarios
from phygrasp.evaluation.tables import SCENARIO_COLUMNS, instance_success

REPO = Path(__file__).resolve().parents[1]
LAYER = 5  # recorded in the language features' metadata: the stage must use it
TOP_K = 3


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    """A results folder with a 1-epoch PointNeXt pair, a 1-epoch full bridge network (synthetic
    data with the real feature sizes) and language-feature metadata naming the bundled LM."""
    return make_trained_results(tmp_path_factory.mktemp("results"), LAYER)


class Named(SimpleNamespace):
    """Enough of a Snakemake Namedlist for the job script."""

    def items(self):
        return vars(self).items()


@pytest.fixture(scope="module")
def run(results, tmp_path_factory):
    """Run the job script on the fixture's results; the library's return value, the job's outputs."""
    config = validate(
        {
            "grasps": {"n_points": 512, "n_samples": 150, "min_positives": 1},
            "evaluation": {
                "top_k": TOP_K,
                "contact_graspnet": {"max_points": 2048, "image_width": 160, "image_height": 120},
            },
            "features": {"vision": VISION},
            "network": {"device": "cpu"},
        }
    )
    out = tmp_path_factory.mktemp("scen")
    (out / "sim").mkdir()  # Snakemake creates the outputs' folders
    smk = SimpleNamespace(
        input=Named(
            model=str(results / "models" / "full"),
            vision=[str(results / "features" / "vision_model")],  # as the rule declares it: a list
            neutral=str(results / "features" / "language" / "neutral.parquet"),
        ),
        output=Named(
            table=[str(out / "tables" / f"table4_sim.{e}") for e in ("csv", "md", "tex")],
            trials=str(out / "sim" / "trials.parquet"),
        ),
        params=Named(scenario=stage_params(config)["scenarios"], seed=0, n_variants=1, work_dir=str(out / "work")),
        wildcards=Named(),
        log=[str(out / "evaluate_scenarios.log")],
    )
    returned = []
    with pytest.MonkeyPatch.context() as mp:
        library = scenario_run.run_scenarios
        mp.setattr(scenario_run, "run_scenarios", lambda *a, **k: returned.append(library(*a, **k)) or returned[-1])
        runpy.run_path(str(REPO / "workflow" / "scripts" / "evaluate_scenarios.py"), init_globals={"snakemake": smk})
    return {**returned[0], "smk": smk}


def test_job_writes_every_methods_trials_and_the_table(run):
    from phygrasp.schemas import SIM_TRIALS, read_table

    trials = read_table(run["smk"].output.trials, SIM_TRIALS)
    assert sorted(set(trials.column("method").to_pylist())) == sorted(scenario_run.METHODS)
    assert trials.num_rows == sum(t.num_rows for t in run["trials"].values())
    assert [str(p) for p in run["table"]] == run["smk"].output.table and all(Path(p).is_file() for p in run["table"])
    assert "done evaluate_scenarios" in Path(run["smk"].log[0]).read_text()


def test_every_method_is_simulated_on_every_scenario(run):
    labels = run["labels"]
    assert sorted(labels.values()) == sorted((o, c) for o in SCENARIO_COLUMNS for c in scenarios.CONDITIONS)
    assert run["counts"]["instances"] == 6
    for method in scenario_run.METHODS:
        trials = run["trials"][method].to_pandas()
        assert set(trials.method) == {method}
        assert {labels[i][0] for i in trials.instance_id} == set(SCENARIO_COLUMNS), method  # every scenario object
        per = trials.groupby("instance_id")["rank"].agg(list)
        assert all(r == list(range(len(r))) and len(r) <= TOP_K for r in per), method  # top-k, best first
        assert all(len(f) == 2 for f in trials.max_force_per_part)  # every scenario object has two parts


def test_phygrasp_is_judged_on_every_instance_with_its_sentence(run):
    trials = run["trials"]["phygrasp"].to_pandas()
    assert sorted(trials.instance_id.unique()) == sorted(run["labels"])  # one prediction per (object, sentence)
    assert run["counts"]["phygrasp_pairs"] >= 6 * TOP_K


def test_table_counts_match_the_trials(run):
    csv = pd.read_csv(run["table"][0])
    ours = csv[csv.source == "ours"]
    assert len(ours) == 2 * len(scenario_run.METHODS) and (csv.source == "paper").any()
    labels = run["labels"]
    for method in scenario_run.METHODS:
        row_name = scenario_run.tables.NAMES[method]
        for condition in scenarios.CONDITIONS:
            row = ours[(ours.method == row_name) & (ours.scenario == condition)].iloc[0]
            ids = sorted(i for i, (_, c) in labels.items() if c == condition)
            hit = instance_success(run["trials"][method], ids, TOP_K)
            assert row["overall_n"] == 3 and row["overall_k"] == hit.sum()
            assert row["overall_rate"] == pytest.approx(100.0 * hit.mean())
            assert row["overall_lo"] <= row["overall_rate"] <= row["overall_hi"]
            for col in SCENARIO_COLUMNS:
                assert row[f"{col}_n"] == 1
    md = run["table"][1].read_text()
    assert "Analytical (upper bound)" in md and "Contact-GraspNet (ACRONYM weights)" in md and "1 variants" in md


def test_analytical_upper_bound_mostly_holds(run):
    """The labeller's positives are force-feasible for the instance's real materials: most of the
    six scenario instances hold in the simulator (a model mismatch would sink this)."""
    trials = run["trials"]["analytical"]
    hit = instance_success(trials, sorted(run["labels"]), TOP_K)
    assert hit.sum() >= 4, trials.to_pandas()[["instance_id", "rank", "success", "reason"]]
