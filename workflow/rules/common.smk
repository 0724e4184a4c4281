# Shared helpers for all rule files.
import glob
from types import SimpleNamespace

from phygrasp import tracking
from phygrasp.config import NETWORK_WORKFLOW_KEYS
from phygrasp.grasps.labels import label_error_warning
from phygrasp.schemas import REJECTS, read_tables

SHARDS = list(range(config["shards"]))
# Priority of the jobs on the path to training (objects -> materials -> labels -> language -> features ->
# network): with few cores the decompositions and baselines then fill the gaps instead of
# holding up everything downstream.
CRITICAL_PATH = 10
ALL_TARGETS = []  # the default run's targets
# the opt-in analyses that retrain the network (features.language_choice, network.scaling):
# targets of `rule all` too, but not of the run's time profile, so switching them on over a
# finished default run adds their jobs and reruns nothing of it
ANALYSIS_TARGETS = []


wildcard_constraints:
    shard=r"\d+",


def shard_paths(pattern):
    """Every shard's path for a `{shard}` pattern."""
    return expand(pattern, shard=SHARDS)


# Config sections and the constants derived from them that more than one rule file reads.
GRASP = config["grasps"]
# params several stages share, built once (phygrasp.config.stage_params, as the scenario run builds them)
STAGE_PARAMS = phygrasp_config.stage_params(config)
LABEL_PARAMS = STAGE_PARAMS["label"]
FEAT = config["features"]
OFFICIAL_VISION = bool(FEAT["vision"]["seg_checkpoint"] and FEAT["vision"]["cls_checkpoint"])
VISION_MODEL = [] if OFFICIAL_VISION else ["results/features/vision_model"]
NET = config["network"]
BRIDGE_TRAINING = {k: v for k, v in NET.items() if k not in NETWORK_WORKFLOW_KEYS}
# the choices compared; w/o Language and the configured feature are the main run's models.
# extract_language writes every choice's feature whether or not the comparison is on (the same
# pass of the model), so switching it on later never reruns the language features.
LANGUAGE_CHOICE = FEAT["language_choice"]
CHOICE_FEATURES = LANGUAGE_CHOICE["choices"] if {"full", "no_language"} <= set(NET["variants"]) else []
CHOICES = CHOICE_FEATURES if LANGUAGE_CHOICE["enabled"] else []
EVAL = config["evaluation"]
PHYGRASP = {("phygrasp" if v == "full" else f"phygrasp_{v}"): v for v in NET["variants"]}
METHOD_OF = {variant: method for method, variant in PHYGRASP.items()}  # the main run's simulated method
PAIR_CHECK = config["inference"]["pair_check"]
# learned methods held to the cloud-only pair check (PhyGrasp inside inference, baselines before simulation)
LEARNED = [m for m in ("contact_graspnet", "vgn", "phygrasp") if m in EVAL["baselines"] + list(PHYGRASP)]
CHECKED_BASELINES = [m for m in LEARNED if m not in PHYGRASP] if PAIR_CHECK["enabled"] else []
UNCHECKED_SUFFIX = "_unchecked"
UNCHECKED = [m + UNCHECKED_SUFFIX for m in LEARNED] if PAIR_CHECK["enabled"] and EVAL["compare_pair_check"] else []
METHODS = EVAL["baselines"] + list(PHYGRASP) + UNCHECKED
# the full model fed another text (predict_grasps_counterfactual) -> that text; simulated like a
# method for the steering table only, never a row of Tables I / III or the trial outcomes
COUNTERFACTUAL_METHODS = (
    {"phygrasp_sibling_text": "sibling", "phygrasp_neutral_text": "neutral"} if "full" in NET["variants"] else {}
)
SIM_PARAMS = STAGE_PARAMS["simulation"]
CGN = STAGE_PARAMS["contact_graspnet"]
# the challenge set (challenge.smk, Table IV-sim)
CHALLENGE = EVAL["challenge"]
# the rows of Table IV-sim: the baselines, PhyGrasp and w/o Language (twins differ only in text)
CHALLENGE_METHODS = EVAL["baselines"] + [m for m in ("phygrasp", "phygrasp_no_language") if m in PHYGRASP]
CHALLENGE_DATA = dict(
    instances="results/challenge/instances/shard-{shard}.parquet",
    grasps="results/challenge/grasps/shard-{shard}.parquet",
    splits="results/challenge/splits.parquet",
)


# what a network job reads (train_bridge, predict_grasps and their copies)
BRIDGE_DATA = dict(
    vision=shard_paths("results/features/vision/shard-{shard}.parquet"),
    language=shard_paths("results/features/language/shard-{shard}.parquet"),
    neutral="results/features/language/neutral.parquet",
    grasps=shard_paths("results/grasps/shard-{shard}.parquet"),
    splits="results/splits/splits.parquet",
    clouds=shard_paths("results/clouds/shard-{shard}.parquet"),
)

# what a simulation job reads besides the ranked pairs (simulate_grasps and its copies)
SIM_SHARD_DATA = dict(
    instances="results/instances/shard-{shard}.parquet",
    objects="results/objects/shard-{shard}.parquet",
    meshes="results/objects/meshes/shard-{shard}",
    hulls="results/sim/hulls/shard-{shard}",
    clouds="results/clouds/shard-{shard}.parquet",
    splits="results/splits/splits.parquet",
)


def start_tracking():
    """Create the MLflow store (once, before any job) and open this invocation's parent run."""
    if config["tracking"]["enabled"]:
        try:
            tracking.start_invocation(
                config["tracking"]["db"],
                config["tracking"]["experiment"],
                config,
                repo=os.path.join(workflow.basedir, ".."),
            )
        except Exception as error:  # tracking never stops the science
            print(f"MLflow tracking disabled for this run: {error}", file=sys.stderr)


def end_tracking(status):
    """Write the jobs' spooled runs into the store and close the parent run."""
    if config["tracking"]["enabled"]:
        _, kept = tracking.end_invocation(status)
        if kept:
            print(
                f"MLflow: {kept} run records could not be written into the store; they stay in "
                f"{os.environ.get(tracking.SPOOL_ENV)} for the next invocation (see the warning above)",
                file=sys.stderr,
            )


def warn_label_errors():
    """The run's last word when any instance ended as label_error (a labelling bug), over the
    grasps rejects that exist; called by the Snakefile's onsuccess and onerror."""
    paths = [p for p in shard_paths("results/grasps/rejects-{shard}.parquet") if os.path.exists(p)]
    warning = label_error_warning(read_tables(paths, REJECTS))
    if warning:
        print(f"WARNING: {warning}", file=sys.stderr)


def method_pairs(wildcards):
    """A method's ranked pairs: the network's predictions (PHYGRASP methods; unchecked ones from
    predict_grasps_unchecked; COUNTERFACTUAL_METHODS from predict_grasps_counterfactual), or a
    baseline's shard (checked or not, the same file)."""
    if wildcards.method in COUNTERFACTUAL_METHODS:
        return f"results/predictions-{COUNTERFACTUAL_METHODS[wildcards.method]}-text/full/test.parquet"
    method = wildcards.method.removesuffix(UNCHECKED_SUFFIX)
    if method in PHYGRASP:
        root = "predictions-unchecked" if wildcards.method != method else "predictions"
        return f"results/{root}/{PHYGRASP[method]}/test.parquet"
    return f"results/methods/{method}/shard-{wildcards.shard}.parquet"


def challenge_pairs(wildcards):
    """A method's ranked pairs on the challenge set: the network's predictions or a baseline's shard."""
    if wildcards.method in PHYGRASP:
        return f"results/challenge/predictions/{PHYGRASP[wildcards.method]}/test.parquet"
    return f"results/challenge/methods/{wildcards.method}/shard-{wildcards.shard}.parquet"


def language_choice_inputs(wildcards):
    """The retrained models' validation trials and maps, and the main run's on validation: the
    configured feature (its full model) and w/o Language; a function, so that a run without those
    variants never asks."""
    return dict(
        trials=[
            path for c in CHOICES for path in shard_paths(f"results/language_choice/{c}/full/sim-{{shard}}.parquet")
        ],
        maps=[f"results/language_choice/{c}/full/affordance.parquet" for c in CHOICES],
        configured_trials=shard_paths("results/validation/full/sim-{shard}.parquet"),
        configured_maps="results/validation/full/affordance.parquet",
        configured_features=shard_paths("results/features/language/shard-{shard}.parquet")[0],
        no_language_trials=shard_paths("results/validation/no_language/sim-{shard}.parquet"),
        no_language_maps="results/validation/no_language/affordance.parquet",
    )


def profiled_targets(wildcards):
    """Every default target but the profile's own (read when the DAG is built, after every rule
    file has added its targets): the profile starts when every other job of the default run has
    finished; the analyses' jobs are in it where they finished before. The rule graph is the
    config's (switching the analyses on redraws it): ancient, so that redrawing it never redoes the
    profile of the run before."""
    graph = rules.render_rule_graph.output
    return [
        ancient(target) if target in graph else target
        for target in ALL_TARGETS
        if target not in rules.profile_run.output
    ]


# Cluster resources of the heavy rules, those that hold every shard's data, computed from the
# run's object and instance counts (the Slurm profiles submit each job with them; a local run
# only schedules with them, so they never change an artefact). Each rule's model, in JOB_SIZES:
# peak memory = a fixed base (interpreter, torch, models: measured on the ten-object config, whose
# data is negligible) + so many copies of the data it holds per object and per instance (the
# in-memory sizes below; the number of copies fitted to the default config's peak RSS), and CPU
# seconds = a start-up + per object or instance at the rates measured on the default config.
import math
from dataclasses import dataclass

import pyarrow.parquet
from snakemake.common.tbdstring import TBDString
from snakemake.exceptions import WorkflowError

from phygrasp.objects.generator import CATEGORIES as GENERATOR_CATEGORIES

# MiB in memory (Arrow, as the jobs read them) per row, measured on the default and ten-object
# runs' files (2,048-point clouds, 64-d local features, at most 200 + 200 pairs per instance)
VISION_FEATURES_MB = 0.262  # an object's local 2,048 x 64 float16 and global 1,024 float32 features
CLOUD_MB = 0.052  # an object's xyz and normals, 2,048 x 3 float32, and part index
TSDF_MB = 0.252  # an object's 40^3 float32 volume (VGN)
GRASPS_MB = 0.041  # a labelled instance's every column: pairs with contacts and normals, map
GRASPS_TRAINING_MB = 0.0145  # what the bridge network reads of it: pair indices, reasons, map
LANGUAGE_FEATURE_MB = 0.0023  # an instance's 576 float32
SUMMARY_MB = 0.0006  # an instance's paragraph and summary
INSTANCE_MB = 0.0003  # an instance's materials, masses, inertia
BRIDGE_OBJECT_MB = VISION_FEATURES_MB + CLOUD_MB  # what train_bridge and predict_grasps hold
BRIDGE_INSTANCE_MB = GRASPS_TRAINING_MB + LANGUAGE_FEATURE_MB
MEM_HEADROOM = 1.25  # requested over the modelled peak
MEM_STEP_MB = 256
RUNTIME_MARGIN = 2  # requested over the modelled CPU time (a job past its limit is killed)
MIN_RUNTIME = 10  # minutes: start-up, staging, a busy node
SPLIT = config["language"]["split"]  # shares of the labelled instances (about 2/3), applied to all


@dataclass(frozen=True)
class JobSize:
    """Peak memory mem_mb + mem_mb_per_object x objects + mem_mb_per_instance x instances (MiB)
    and CPU seconds cpu_s + cpu_s_per_object x min(objects, cpu_objects_max) + cpu_s_per_instance x
    instances (cpu_objects_max: the objects a rule that caps its work still pays for)."""

    mem_mb: float
    mem_mb_per_object: float = 0.0
    mem_mb_per_instance: float = 0.0
    cpu_s: float = 60.0
    cpu_s_per_object: float = 0.0
    cpu_s_per_instance: float = 0.0
    cpu_objects_max: float = math.inf

    def need_mb(self, objects, instances):
        return self.mem_mb + self.mem_mb_per_object * objects + self.mem_mb_per_instance * instances

    def cpu_seconds(self, objects, instances):
        return (
            self.cpu_s
            + self.cpu_s_per_object * min(objects, self.cpu_objects_max)
            + self.cpu_s_per_instance * instances
        )


JOB_SIZES = {
    # 600 MiB of imports + the networks' activations, 1,550 MiB at the default pass of 512 points x
    # 16 clouds (2,147 MiB measured on the default config), in proportion to points_per_pass x
    # batch_size; + 3 copies of every cloud (Arrow, numpy, torch). 771 CPU-s on the default
    # config, 1.94 s per training object and epoch (both networks): 2 s here
    "pretrain_vision": JobSize(
        mem_mb=600
        + 1550
        * config["features"]["vision"]["points_per_pass"]
        * config["features"]["vision"]["batch_size"]
        / (512 * 16),
        mem_mb_per_object=3 * CLOUD_MB,
        cpu_s_per_object=2.0 * config["features"]["vision"]["epochs"] * SPLIT["train"],
        # it learns from at most max_pretrain_objects training objects (every cloud is still read)
        cpu_objects_max=(FEAT["vision"]["max_pretrain_objects"] or math.inf) / SPLIT["train"],
    ),
    # 570 MiB (ten objects) + 3 copies of every object's vision features and cloud (fitted: 2.3
    # copies for 622-709 MiB on the default config's 204 objects); 12 CPU-s there
    "probe_features": JobSize(mem_mb=570, mem_mb_per_object=3 * (VISION_FEATURES_MB + CLOUD_MB), cpu_s_per_object=0.1),
    # 1,400 MiB: SmolLM2 and its pass over features.language_probe.max_instances summaries (1,410 MiB
    # on the default config) + 3 copies of every instance's feature, summary and materials; 149
    # CPU-s there, mostly that pass
    "probe_language": JobSize(
        mem_mb=1400,
        mem_mb_per_instance=3 * (LANGUAGE_FEATURE_MB + SUMMARY_MB + INSTANCE_MB),
        cpu_s=150,
        cpu_s_per_instance=0.01,
    ),
    # 700 MiB (ten objects) + 6.5 copies of every object's vision features and cloud and every
    # instance's pairs, map and language feature (fitted: 6.1 copies for 1,024-1,325 MiB on the
    # default config: the reader's Arrow tables, their row selection and numpy arrays, the training
    # objects' local features in float32). 220 instance-epochs per CPU-second (207-256 CPU-s for 40
    # epochs there, 249 per s). The scaling curve's models hold the same data and train on less.
    **dict.fromkeys(
        ["train_bridge", "train_bridge_fraction", "train_bridge_choice"],
        JobSize(
            mem_mb=700,
            mem_mb_per_object=6.5 * BRIDGE_OBJECT_MB,
            mem_mb_per_instance=6.5 * BRIDGE_INSTANCE_MB,
            cpu_s_per_instance=config["network"]["epochs"] * SPLIT["train"] / 220,
        ),
    ),
    # train_bridge's data in 4.5 copies (fitted: 4.1 copies for 943-1,092 MiB on the default config,
    # 600-681 MiB on ten objects); 0.1 CPU-s per test instance (38-63 CPU-s there, 0.05-0.09)
    **dict.fromkeys(
        [
            "predict_grasps",
            "predict_grasps_unchecked",
            "predict_grasps_val",
            "predict_grasps_counterfactual",
            "predict_grasps_fraction",
            "predict_grasps_choice",
            "predict_challenge",
        ],
        JobSize(
            mem_mb=680,
            mem_mb_per_object=4.5 * BRIDGE_OBJECT_MB,
            mem_mb_per_instance=4.5 * BRIDGE_INSTANCE_MB,
            cpu_s_per_instance=0.1 * SPLIT["test"],
        ),
    ),
    # 630 MiB (ten objects) + 2 copies of every object's TSDF and every instance's labels (fitted:
    # 1.6 copies for 867 MiB on the default config); 67 CPU-s there for 12 epochs, 0.027 s per
    # object and epoch: 0.04 s here
    "train_vgn": JobSize(
        mem_mb=630,
        mem_mb_per_object=2 * TSDF_MB,
        mem_mb_per_instance=2 * GRASPS_MB,
        cpu_s_per_object=0.04 * config["vgn"]["train"]["epochs"],
    ),
    # 400 MiB (ten objects) + 2 copies of every object's cloud; the few drawn instances' maps are small
    "plot_affordance_comparison": JobSize(mem_mb=400, mem_mb_per_object=2 * CLOUD_MB),
}


def dataset_size():
    """(objects, instances) of this run: the generator writes per_category objects of each
    category; any other source's count is its catalogue's (merge_objects writes it), None before
    (a dry run then lists the computed resources as <TBD>). Every object gets
    materials.configs_per_object instances."""
    objects = config["objects"]
    if objects["source"] == "synthetic":
        n_objects = objects["per_category"] * len(objects["categories"] or GENERATOR_CATEGORIES)
    elif os.path.exists("results/objects/objects.parquet"):
        n_objects = pyarrow.parquet.read_metadata("results/objects/objects.parquet").num_rows
    else:
        return None
    return n_objects, n_objects * config["materials"]["configs_per_object"]


def check_node_limit(rulename, objects, instances):
    """The modelled peak of a JOB_SIZES rule (MiB), or a WorkflowError naming it when that
    exceeds config max_mem_mb."""
    size, limit = JOB_SIZES[rulename], config["max_mem_mb"]
    need = size.need_mb(objects, instances)
    if limit is not None and need > limit:
        raise WorkflowError(
            f"rule {rulename} needs about "
            f"{need:,.0f} MB for {objects:,} objects and {instances:,} instances "
            f"({size.mem_mb:,.0f} MB + {size.mem_mb_per_object:.3g} MB per object + {size.mem_mb_per_instance:.3g} MB "
            f"per instance: JOB_SIZES in workflow/rules/common.smk), more than max_mem_mb = {limit:,} MB, the most "
            "one job can get. Give it nodes with more memory (and max_mem_mb their size), or fewer objects "
            "(objects.per_category)."
        )
    return need


def job_mem_mb(wildcards, attempt, rulename):
    """mem_mb of a JOB_SIZES rule: its modelled peak x MEM_HEADROOM x the attempt (a retry asks
    for more), in steps of MEM_STEP_MB, and no more than config max_mem_mb."""
    size = dataset_size()
    if size is None:
        return TBDString()
    request = MEM_STEP_MB * math.ceil(check_node_limit(rulename, *size) * MEM_HEADROOM * attempt / MEM_STEP_MB)
    return request if config["max_mem_mb"] is None else min(request, config["max_mem_mb"])


def job_runtime(wildcards, attempt, rulename):
    """runtime (minutes) of a JOB_SIZES rule: its modelled CPU time x RUNTIME_MARGIN x the
    attempt, and at least MIN_RUNTIME."""
    size = dataset_size()
    if size is None:
        return TBDString()
    return max(MIN_RUNTIME, math.ceil(JOB_SIZES[rulename].cpu_seconds(*size) * RUNTIME_MARGIN * attempt / 60))


# A job that cannot fit stops the run here, before any job starts (a resource is evaluated only
# when its job is about to run); a catalogue that merge_objects has yet to write is checked then.
if dataset_size() is not None:
    for rulename in JOB_SIZES:
        check_node_limit(rulename, *dataset_size())
