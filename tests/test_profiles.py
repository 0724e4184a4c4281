"""The Slurm workflow profiles (workflow/profiles/slurm, slurm-gpu), the heavy rules' computed
resources (workflow/rules/common.smk) and the paper-scale config.

The profiles' only key that needs snakemake-executor-plugin-slurm is `executor: slurm` (Snakemake
loads the plugin package while parsing the arguments and stops when it is missing); every other key
is a core Snakemake option, and the resources are plain Snakemake resources. So the dry runs use
the profile without that one key unless the plugin is importable, and the test that needs the
plugin itself is skipped without it. tests/test_slurm_live.py submits the ten-object DAG to a real
(local) Slurm cluster.
"""

import importlib.util
import re
import subprocess
import sys

import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import yaml
from conftest import CI_CONFIG, REPO

from phygrasp.projection import dry_run_job_counts

SNAKEMAKE = [sys.executable, "-m", "snakemake", "--snakefile", str(REPO / "workflow" / "Snakefile")]
PROFILES = REPO / "workflow" / "profiles"
PAPER = REPO / "configs" / "paper-scale.yaml"
PLUGIN = importlib.util.find_spec("snakemake_executor_plugin_slurm") is not None
SLURM_KEYS = ("mem_mb", "runtime", "cpus_per_task")
COMPUTED = ("mem_mb", "runtime")
GPU_RULES = ("pretrain_vision", "train_bridge")
# Peak RSS (max_rss, MiB) of the heavy rules in the benchmark files of local runs (the most of any
# job of the rule, over the runs measured): the default config (204 objects; 9,792 instances since
# cdacfa5, 2,448 before) and the ten-object CI subset. The computed mem_mb must cover them, and on
# ten objects ask for little.
MEASURED_PEAK_MB = {
    "default": {
        "pretrain_vision": 2147,
        "probe_features": 709,
        "probe_language": 1410,
        "train_bridge": 1447,
        "train_bridge_fraction": 1533,
        "predict_grasps": 1267,
        "predict_grasps_unchecked": 1302,
        "predict_grasps_fraction": 1282,
        "train_vgn": 1362,
    },
    "ten": {
        "pretrain_vision": 950,
        "probe_features": 571,
        "probe_language": 1241,
        "train_bridge": 707,
        "predict_grasps": 650,
        "predict_grasps_unchecked": 681,
        "train_vgn": 630,
        "plot_affordance_comparison": 392,
    },
}
LITTLE_MB = 2048  # what a ten-object job may ask for


def load(name: str) -> dict:
    return yaml.safe_load((PROFILES / name / "config.v8+.yaml").read_text())


def snakemake(workdir, *args, check=True):
    proc = subprocess.run([*SNAKEMAKE, "--directory", str(workdir), *args], capture_output=True, text=True, timeout=600)
    if check:
        assert proc.returncode == 0, f"snakemake {' '.join(args)} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return proc.stdout + proc.stderr


def listed_resources(out: str) -> dict[str, list[dict[str, str]]]:
    """{rule: [each job's resources as listed by the dry run]}."""
    listed = {}
    for rule, block in re.findall(r"^rule (\w+):\n(.*?)\n\n", out, flags=re.M | re.S):
        found = re.search(r"^\s+resources: (.*)$", block, flags=re.M)
        if found:
            listed.setdefault(rule, []).append(dict(kv.split("=", 1) for kv in found.group(1).split(", ")))
    return listed


def listed_mem_mb(out: str) -> dict[str, int]:
    """{rule: the most mem_mb any of its jobs asks for} (rules whose every job lists a number)."""
    return {
        rule: max(int(job["mem_mb"]) for job in jobs)
        for rule, jobs in listed_resources(out).items()
        if all(job["mem_mb"].isdigit() for job in jobs)
    }


def rule_directives() -> tuple[dict[str, int], dict[str, set[str]]]:
    """({rule: threads}, {rule: resources its `resources:` directive sets}) as declared in
    workflow/rules/*.smk (1 thread and none when not declared; a ``use rule`` copy inherits its rule's)."""
    threads, resources, copies = {}, {}, []
    for path in (REPO / "workflow" / "rules").glob("*.smk"):
        text = path.read_text()
        for block in re.split(r"^rule ", text, flags=re.M)[1:]:
            name = block.split(":", 1)[0].strip()
            found = re.search(r"^\s+threads:\s*(\d+)", block, flags=re.M)
            threads[name] = int(found.group(1)) if found else 1
            declared = re.search(r"^    resources:\n((?:(?:        |\s*#).*\n)*)", block, flags=re.M)
            resources[name] = set(re.findall(r"^        (\w+)=", declared.group(1), flags=re.M)) if declared else set()
        copies += re.findall(r"^use rule (\w+) as (\w+)", text, flags=re.M)
    threads |= {copy: threads[base] for base, copy in copies}
    resources |= {copy: resources[base] for base, copy in copies}
    return threads, resources


def computed_rules() -> set[str]:
    return {rule for rule, names in rule_directives()[1].items() if names}


@pytest.fixture(scope="module")
def workflow_rules(tmp_path_factory):
    out = snakemake(tmp_path_factory.mktemp("rules"), "--list-rules")
    return set(re.findall(r"^([a-z_0-9]+)$", out, flags=re.M))


@pytest.fixture(scope="module")
def core_profile(tmp_path_factory):
    """The Slurm profile without its plugin-only key (the whole profile when the plugin is here)."""
    profile = load("slurm")
    if not PLUGIN:
        del profile["executor"]
    folder = tmp_path_factory.mktemp("profile")
    (folder / "config.v8+.yaml").write_text(yaml.safe_dump(profile))
    return folder


@pytest.fixture(scope="module")
def dry_run(core_profile, tmp_path_factory):
    """Dry runs with the profile, one per set of extra arguments, in fresh working directories."""
    outputs = {}

    def run(*args, check=True):
        if args not in outputs or not check:
            outputs[args] = snakemake(
                tmp_path_factory.mktemp("wd"), "-n", "--workflow-profile", str(core_profile), *args, check=check
            )
        return outputs[args]

    return run


@pytest.mark.parametrize("name", ["slurm", "slurm-gpu"])
def test_profile_parses_and_sizes_every_rule(name, workflow_rules):
    profile = load(name)
    assert profile["executor"] == "slurm"
    assert all(
        isinstance(profile["default-resources"][k], int) and profile["default-resources"][k] > 0 for k in SLURM_KEYS
    )
    resources = profile["set-resources"]
    assert set(resources) <= workflow_rules, f"unknown rules: {set(resources) - workflow_rules}"
    assert workflow_rules - {"all"} <= set(resources), (
        f"rules without resources: {workflow_rules - {'all'} - set(resources)}"
    )
    threads, declared = rule_directives()
    assert computed_rules() >= {"train_bridge", "predict_grasps", "pretrain_vision", "probe_features", "train_vgn"}
    for rule, res in resources.items():
        assert isinstance(res["cpus_per_task"], int) and res["cpus_per_task"] == threads[rule], (
            f"{rule}: cpus_per_task != threads {threads[rule]}"
        )
        if declared[rule]:
            assert declared[rule] == set(COMPUTED), f"{rule} computes {declared[rule]}"
            # a profile value replaces the computed one; only a GPU's runtime is the GPU profile's own
            own = {"runtime"} if name == "slurm-gpu" and rule in GPU_RULES else set()
            assert set(res) & set(COMPUTED) == own, f"{rule}: the profile sets {set(res) & set(COMPUTED)}"
        else:
            assert all(isinstance(res[k], int) and res[k] > 0 for k in SLURM_KEYS), rule


def test_gpu_profile_is_the_slurm_profile_plus_gpus_on_the_training_rules():
    cpu, gpu = load("slurm"), load("slurm-gpu")
    assert {k: v for k, v in cpu.items() if k != "set-resources"} == {
        k: v for k, v in gpu.items() if k != "set-resources"
    }
    assert set(cpu["set-resources"]) == set(gpu["set-resources"])
    for rule, res in gpu["set-resources"].items():
        if rule in GPU_RULES:
            assert res["gres"] == "gpu:1" and res["runtime"] > 0
            assert {k: v for k, v in res.items() if k not in ("gres", "runtime")} == cpu["set-resources"][rule]
        else:
            assert res == cpu["set-resources"][rule], rule


def test_ten_object_dry_run_lists_the_profile_sizes_and_small_computed_ones(dry_run):
    out = dry_run("--configfile", str(CI_CONFIG))
    counts = dry_run_job_counts(out)
    assert counts["label_grasps"] >= 1 and counts["train_bridge"] >= 1 and counts["all"] == 1
    listed, fixed = listed_resources(out), load("slurm")["set-resources"]
    for job in listed["label_grasps"]:
        assert {k: int(job[k]) for k in SLURM_KEYS} == {k: fixed["label_grasps"][k] for k in SLURM_KEYS}
    mem = listed_mem_mb(out)
    heavy = computed_rules() & set(counts)
    assert heavy >= set(MEASURED_PEAK_MB["ten"])
    for rule in heavy:
        assert MEASURED_PEAK_MB["ten"].get(rule, 0) < mem[rule] <= LITTLE_MB, f"{rule}: mem_mb {mem[rule]}"
        assert all(10 <= int(job["runtime"]) <= 60 for job in listed[rule]), rule


def test_computed_memory_covers_the_default_configs_measured_peaks(dry_run):
    # with the analyses (off by default) switched on, so that their rules' peaks are checked too
    mem = listed_mem_mb(dry_run("--configfile", str(REPO / "configs" / "analyses.yaml")))
    for rule, peak in MEASURED_PEAK_MB["default"].items():
        assert mem[rule] >= peak, f"{rule}: asks for {mem[rule]} MB, peaked at {peak} MB on the default config"


def test_paper_scale_dry_run_asks_for_what_its_data_needs(dry_run):
    # with the analyses that paper-scale.yaml leaves out switched on, so that their rules are sized too
    paper_args = ("--configfile", str(PAPER), str(REPO / "configs" / "analyses.yaml"))
    ten, paper = (
        listed_mem_mb(dry_run("--configfile", str(CI_CONFIG))),
        listed_mem_mb(dry_run(*paper_args)),
    )
    assert set(paper) >= computed_rules()
    for rule in set(ten) & computed_rules():
        assert paper[rule] > ten[rule], f"{rule}: {paper[rule]} MB at paper scale, {ten[rule]} MB on ten objects"
    # train_bridge holds every object's local features (28,611 x 2,048 x 64 float16 = 7.5 GB) as
    # Arrow and as numpy at least: more than the 20 GB node of issue 18
    local_features_mb = 28_611 * 2048 * 64 * 2 / 2**20
    assert paper["train_bridge"] > 2 * local_features_mb > 14_000
    runtime = {
        rule: max(int(job["runtime"]) for job in jobs) for rule, jobs in listed_resources(dry_run(*paper_args)).items()
    }
    # the default run trained 249 instance-epochs per CPU-second; the paper trains 173,856 instances, 40 epochs
    assert runtime["train_bridge"] * 60 > 40 * 173_856 / 249
    # pretraining pays for its 12,137 capped training objects (2 s each and epoch, 3 epochs, the
    # request's margin of 2), not for all ~25,700
    assert 2 * 2.0 * 3 * 12_137 <= runtime["pretrain_vision"] * 60 < 2 * 2.0 * 3 * 13_000


def test_a_node_limit_lowers_the_requests_and_stops_a_job_that_cannot_fit(dry_run):
    free = listed_mem_mb(dry_run("--configfile", str(CI_CONFIG)))
    capped = listed_mem_mb(dry_run("--configfile", str(CI_CONFIG), "--config", "max_mem_mb=1500"))
    heavy = computed_rules() & set(free)
    assert all(capped[rule] == min(free[rule], 1500) for rule in heavy)
    assert any(free[rule] > 1500 for rule in heavy)  # so one request was lowered to the limit
    assert {rule: capped[rule] for rule in set(capped) - heavy} == {rule: free[rule] for rule in set(free) - heavy}
    out = dry_run("--configfile", str(CI_CONFIG), "--config", "max_mem_mb=1000", check=False)
    found = re.search(r"rule (\w+) needs about ([\d,]+) MB .*?more than max_mem_mb = 1,000 MB", out, flags=re.S)
    assert found, out[-3000:]
    assert found.group(1) in heavy and 1000 < int(found.group(2).replace(",", "")) < free[found.group(1)]
    assert "Nothing to be done" not in out and "Job stats" not in out


def test_another_source_is_sized_by_its_catalogue(dry_run, core_profile, tmp_path_factory):
    """A PartNet run's object count is known once merge_objects has written the catalogue: until
    then the computed resources are <TBD>; with it they equal a generated run's of the same size."""
    root = tmp_path_factory.mktemp("partnet")
    partnet = root / "partnet.yaml"
    partnet.write_text(yaml.safe_dump({"objects": {"source": "partnet", "partnet_root": str(root / "data_v0")}}))
    (root / "data_v0").mkdir()
    before = listed_resources(dry_run("--configfile", str(CI_CONFIG), str(partnet)))
    assert all(job["mem_mb"] == "<TBD>" and job["runtime"] == "<TBD>" for job in before["train_bridge"])
    workdir = tmp_path_factory.mktemp("catalogued")
    (workdir / "results" / "objects").mkdir(parents=True)
    pq.write_table(
        pa.table({"object_id": [f"o{k}" for k in range(10)]}), workdir / "results" / "objects" / "objects.parquet"
    )
    with_catalogue = snakemake(
        workdir, "-n", "--workflow-profile", str(core_profile), "--configfile", str(CI_CONFIG), str(partnet)
    )
    generated = dry_run("--configfile", str(CI_CONFIG))
    for rule in ("train_bridge", "pretrain_vision"):
        assert listed_resources(with_catalogue)[rule][0]["mem_mb"] == listed_resources(generated)[rule][0]["mem_mb"]
        assert listed_resources(with_catalogue)[rule][0]["runtime"] == listed_resources(generated)[rule][0]["runtime"]


@pytest.mark.skipif(
    not PLUGIN,
    reason="snakemake-executor-plugin-slurm is not installed: `--executor slurm` cannot be parsed without it",
)
def test_dry_run_with_the_slurm_executor(tmp_path):
    out = snakemake(
        tmp_path / "wd", "-n", "--workflow-profile", str(PROFILES / "slurm"), "--configfile", str(CI_CONFIG)
    )
    assert dry_run_job_counts(out)["label_grasps"] >= 1


def test_paper_scale_config_matches_the_paper():
    from snakemake.utils import update_config

    from phygrasp.config import validate

    cfg = yaml.safe_load((REPO / "config.yaml").read_text())
    update_config(cfg, yaml.safe_load(PAPER.read_text()))  # as --configfile merges it
    cfg = validate(cfg)
    objects = cfg["objects"]["per_category"] * 17
    assert objects >= 28_599 and (cfg["objects"]["per_category"] - 1) * 17 < 28_599
    split = cfg["language"]["split"]
    assert abs(split["train"] + split["val"] + split["test"] - 1) < 1e-6
    assert round(193_856 * split["test"]) == 10_000 and round(193_856 * split["train"]) == 173_856
    assert round(10_000 * cfg["language"]["hard_set"]["fraction"]) == 370


def test_paper_scale_dag_grows_with_shards_not_objects(dry_run, tmp_path):
    """Per-shard rules get one job per shard, and the job count does not change with the number
    of objects (1,683 or 1 per category)."""
    big = dry_run_job_counts(dry_run("--configfile", str(PAPER)))
    assert big["label_grasps"] == big["read_objects"] == big["extract_vision"] == 256
    assert not {"train_bridge_choice", "train_bridge_fraction"} & set(big)  # the analyses are off there
    small = dry_run_job_counts(dry_run("--configfile", str(PAPER), "--config", "shards=8"))
    one = tmp_path / "one_per_category.yaml"
    one.write_text("objects:\n  per_category: 1\n")
    tiny = dry_run_job_counts(dry_run("--configfile", str(PAPER), str(one), "--config", "shards=8"))
    assert small == tiny
    per_shard = {
        r for r in big if big[r] % 256 == 0 and big[r] // 256 == small[r] // 8 and small[r] % 8 == 0 and big[r] > 8
    }
    assert {"read_objects", "sample_materials", "label_grasps", "simulate_grasps"} <= per_shard
    assert {r: n for r, n in big.items() if r not in per_shard} == {
        r: n for r, n in small.items() if r not in per_shard
    }
