"""No table that drives a default choice reads the test set (issue 36): in a dry run of the
analyses (configs/analyses.yaml) over the CI config, the language-choice and data-scaling tables
read validation predictions and trials only, and the jobs that make those predict on validation.
(``evaluation.scaling.scaling_points`` refuses a trial of another split at run time.)"""

import re
import subprocess

import pytest
from conftest import CI_CONFIG, REPO, SNAKEMAKE

CHOICE_TABLES = ("compare_language_choices", "plot_scaling_curve")
# what the main run scores on the test set: predictions, their maps and simulated trials
TEST_ARTEFACTS = re.compile(r"^results/(sim|predictions[^/]*)/")


@pytest.fixture(scope="module")
def dry_run_jobs(tmp_path_factory) -> list[dict]:
    """Every job of a dry run from an empty directory: rule, inputs, outputs."""
    workdir = tmp_path_factory.mktemp("choice_inputs")
    proc = subprocess.run(
        [
            *SNAKEMAKE,
            "--directory",
            str(workdir),
            "--configfile",
            str(CI_CONFIG),
            str(REPO / "configs" / "analyses.yaml"),
            "-n",
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-4000:]
    jobs = []
    for block in re.split(r"\n(?=rule |localrule )", proc.stdout):
        head = re.match(r"(?:local)?rule (\w+):", block)
        if not head:
            continue
        fields = dict(re.findall(r"^\s+(input|output): (.*)$", block, flags=re.M))
        jobs.append(
            {
                "rule": head.group(1),
                "input": fields.get("input", "").split(", ") if fields.get("input") else [],
                "output": fields.get("output", "").split(", ") if fields.get("output") else [],
            }
        )
    return jobs


def test_the_choice_tables_read_no_test_artefact(dry_run_jobs):
    tables = [job for job in dry_run_jobs if job["rule"] in CHOICE_TABLES]
    assert {job["rule"] for job in tables} == set(CHOICE_TABLES)
    for job in tables:
        read = [path for path in job["input"] if TEST_ARTEFACTS.match(path)]
        assert not read, f"{job['rule']} reads the test set's {read}"
        # its predictions and trials are validation ones, each made by a job that predicts on validation
        scored = [p for p in job["input"] if re.search(r"/(val|affordance|sim-\d+)\.parquet$", p)]
        assert scored, job["input"]


def test_every_prediction_a_choice_table_reads_is_made_on_validation(dry_run_jobs):
    made_by = {path: job for job in dry_run_jobs for path in job["output"]}
    tables = [job for job in dry_run_jobs if job["rule"] in CHOICE_TABLES]
    frontier = [path for job in tables for path in job["input"]]
    seen, predictions = set(), []
    while frontier:  # walk up from the tables' inputs to the prediction jobs that feed them
        path = frontier.pop()
        job = made_by.get(path)
        if job is None or id(job) in seen:
            continue
        seen.add(id(job))
        if job["rule"].startswith("predict_grasps"):
            predictions.append(job)
            continue  # above a prediction: the model and its training data
        frontier += job["input"]
    assert predictions
    for job in predictions:
        pairs = [p for p in job["output"] if not p.endswith("affordance.parquet")]
        assert pairs and all(p.endswith("/val.parquet") for p in pairs), (job["rule"], job["output"])
