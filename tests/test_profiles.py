"""The Slurm workflow profiles (workflow/profiles/slurm, slurm-gpu) and the paper-scale config.

The profiles' only key that needs snakemake-executor-plugin-slurm is `executor: slurm` (Snakemake
loads the plugin package while parsing the arguments and stops when it is missing); every other key
is a core Snakemake option, and the resources are plain Snakemake resources. So the dry runs use
the profile without that one key unless the plugin is importable, and the test that needs the
plugin itself is skipped without it.
"""

import importlib.util
import re
import subprocess
import sys

import pytest
import yaml

from conftest import REPO

SNAKEMAKE = [sys.executable, "-m", "snakemake", "--snakefile", str(REPO / "workflow" / "Snakefile")]
PROFILES = REPO / "workflow" / "profiles"
PAPER = REPO / "configs" / "paper-scale.yaml"
PLUGIN = importlib.util.find_spec("snakemake_executor_plugin_slurm") is not None
SLURM_KEYS = ("mem_mb", "runtime", "cpus_per_task")
GPU_RULES = ("pretrain_vision", "train_bridge")


def load(name: str) -> dict:
    return yaml.safe_load((PROFILES / name / "config.v8+.yaml").read_text())


def snakemake(workdir, *args):
    proc = subprocess.run([*SNAKEMAKE, "--directory", str(workdir), *args], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f"snakemake {' '.join(args)} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return proc.stdout + proc.stderr


def job_counts(out: str) -> dict[str, int]:
    """{rule: jobs} from a dry run's job stats table."""
    table = out.split("Job stats:")[-1].split("Reasons:")[0]
    return {k: int(v) for k, v in re.findall(r"^([a-z_]+)\s+(\d+)$", table, flags=re.M) if k != "total"}


def rule_threads() -> dict[str, int]:
    """{rule: threads} as declared in workflow/rules/*.smk (1 when not declared; a ``use rule``
    copy inherits its rule's)."""
    threads, copies = {}, []
    for path in (REPO / "workflow" / "rules").glob("*.smk"):
        text = path.read_text()
        for block in re.split(r"^rule ", text, flags=re.M)[1:]:
            name = block.split(":", 1)[0].strip()
            found = re.search(r"^\s+threads:\s*(\d+)", block.split("\nrule ")[0], flags=re.M)
            threads[name] = int(found.group(1)) if found else 1
        copies += re.findall(r"^use rule (\w+) as (\w+)", text, flags=re.M)
    threads |= {copy: threads[base] for base, copy in copies}
    return threads


@pytest.fixture(scope="module")
def workflow_rules(tmp_path_factory):
    out = snakemake(tmp_path_factory.mktemp("rules"), "--list-rules")
    return set(re.findall(r"^([a-z_0-9]+)$", out, flags=re.M))


@pytest.fixture
def core_profile(tmp_path):
    """The Slurm profile without its plugin-only key (the whole profile when the plugin is here)."""
    profile = load("slurm")
    if not PLUGIN:
        del profile["executor"]
    folder = tmp_path / "profile"
    folder.mkdir()
    (folder / "config.v8+.yaml").write_text(yaml.safe_dump(profile))
    return folder


@pytest.mark.parametrize("name", ["slurm", "slurm-gpu"])
def test_profile_parses_and_sizes_every_rule(name, workflow_rules):
    profile = load(name)
    assert profile["executor"] == "slurm"
    assert all(isinstance(profile["default-resources"][k], int) and profile["default-resources"][k] > 0 for k in SLURM_KEYS)
    resources = profile["set-resources"]
    assert set(resources) <= workflow_rules, f"unknown rules: {set(resources) - workflow_rules}"
    assert workflow_rules - {"all"} <= set(resources), f"rules without resources: {workflow_rules - {'all'} - set(resources)}"
    threads = rule_threads()
    for rule, res in resources.items():
        assert all(isinstance(res[k], int) and res[k] > 0 for k in SLURM_KEYS), rule
        assert res["cpus_per_task"] == threads[rule], f"{rule}: cpus_per_task {res['cpus_per_task']} != threads {threads[rule]}"


def test_gpu_profile_is_the_slurm_profile_plus_gpus_on_the_training_rules():
    cpu, gpu = load("slurm"), load("slurm-gpu")
    assert {k: v for k, v in cpu.items() if k != "set-resources"} == {k: v for k, v in gpu.items() if k != "set-resources"}
    assert set(cpu["set-resources"]) == set(gpu["set-resources"])
    for rule, res in gpu["set-resources"].items():
        if rule in GPU_RULES:
            assert res["gres"] == "gpu:1" and res["mem_mb"] == cpu["set-resources"][rule]["mem_mb"]
        else:
            assert res == cpu["set-resources"][rule], rule


def test_dry_run_with_the_profile_lists_jobs_with_its_resources(core_profile, tmp_path):
    out = snakemake(tmp_path / "wd", "-n", "--workflow-profile", str(core_profile), "--configfile", str(REPO / "tests" / "ten_objects.yaml"))
    counts = job_counts(out)
    assert counts["label_grasps"] >= 1 and counts["train_bridge"] >= 1 and counts["all"] == 1
    wanted = load("slurm")["set-resources"]
    for rule in ("label_grasps", "train_bridge", "pretrain_vision"):
        block = out.split(f"rule {rule}:", 1)[1].split("\n\n", 1)[0]
        listed = dict(kv.split("=", 1) for kv in re.search(r"resources: (.*)", block).group(1).split(", "))
        assert {k: int(listed[k]) for k in SLURM_KEYS} == {k: wanted[rule][k] for k in SLURM_KEYS}, rule


@pytest.mark.skipif(not PLUGIN, reason="snakemake-executor-plugin-slurm is not installed: `--executor slurm` cannot be parsed without it")
def test_dry_run_with_the_slurm_executor(tmp_path):
    out = snakemake(tmp_path / "wd", "-n", "--workflow-profile", str(PROFILES / "slurm"), "--configfile", str(REPO / "tests" / "ten_objects.yaml"))
    assert job_counts(out)["label_grasps"] >= 1


def test_paper_scale_config_matches_the_paper():
    from phygrasp.config import validate

    from snakemake.utils import update_config

    cfg = yaml.safe_load((REPO / "config.yaml").read_text())
    update_config(cfg, yaml.safe_load(PAPER.read_text()))  # as --configfile merges it
    cfg = validate(cfg)
    objects = cfg["objects"]["per_category"] * 17
    assert objects >= 28_599 and (cfg["objects"]["per_category"] - 1) * 17 < 28_599
    split = cfg["language"]["split"]
    assert abs(split["train"] + split["val"] + split["test"] - 1) < 1e-6
    assert round(193_856 * split["test"]) == 10_000 and round(193_856 * split["train"]) == 173_856
    assert round(10_000 * cfg["language"]["hard_set"]["fraction"]) == 370


def test_paper_scale_dag_grows_with_shards_not_objects(tmp_path):
    """Per-shard rules get one job per shard, and the job count does not change with the number
    of objects (1,683 or 1 per category)."""
    big = job_counts(snakemake(tmp_path / "a", "-n", "--configfile", str(PAPER)))
    assert big["label_grasps"] == big["read_objects"] == big["extract_vision"] == 256
    small = job_counts(snakemake(tmp_path / "b", "-n", "--configfile", str(PAPER), "--config", "shards=8"))
    one = tmp_path / "one_per_category.yaml"
    one.write_text("objects:\n  per_category: 1\n")
    tiny = job_counts(snakemake(tmp_path / "c", "-n", "--configfile", str(PAPER), str(one), "--config", "shards=8"))
    assert small == tiny
    per_shard = {r for r in big if big[r] % 256 == 0 and big[r] // 256 == small[r] // 8 and small[r] % 8 == 0 and big[r] > 8}
    assert {"read_objects", "sample_materials", "label_grasps", "simulate_grasps"} <= per_shard
    assert {r: n for r, n in big.items() if r not in per_shard} == {r: n for r, n in small.items() if r not in per_shard}
