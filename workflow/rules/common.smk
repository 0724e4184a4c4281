# Shared helpers for all rule files.
from phygrasp import tracking
from phygrasp.grasps.labels import label_error_warning
from phygrasp.schemas import REJECTS, read_tables
from phygrasp.simulation.decomposition import settings as decomposition_settings

SHARDS = list(range(config["shards"]))
# Priority of the jobs on the path to training (objects -> materials -> labels -> language -> features ->
# network): with few cores the decompositions and baselines then fill the gaps instead of
# holding up everything downstream.
CRITICAL_PATH = 10
ALL_TARGETS = []


wildcard_constraints:
    shard=r"\d+",


def shard_paths(pattern):
    """Every shard's path for a `{shard}` pattern."""
    return expand(pattern, shard=SHARDS)


def start_tracking():
    """Create the MLflow store (once, before any job) and open this invocation's parent run."""
    if config["tracking"]["enabled"]:
        try:
            tracking.start_invocation(config["tracking"]["db"], config["tracking"]["experiment"],
                                      config, repo=os.path.join(workflow.basedir, ".."))
        except Exception as error:  # tracking never stops the science
            print(f"MLflow tracking disabled for this run: {error}", file=sys.stderr)


def end_tracking(status):
    if config["tracking"]["enabled"]:
        tracking.end_invocation(status)


def warn_label_errors():
    """The run's last word when any instance ended as label_error (a labelling bug), over the
    grasps rejects that exist; called by the Snakefile's onsuccess and onerror."""
    paths = [p for p in shard_paths("results/grasps/rejects-{shard}.parquet") if os.path.exists(p)]
    warning = label_error_warning(read_tables(paths, REJECTS))
    if warning:
        print(f"WARNING: {warning}", file=sys.stderr)


def method_pairs(wildcards):
    """A method's ranked pairs: the network's predictions (PHYGRASP methods; unchecked ones from
    predict_grasps_unchecked), or a baseline's shard (checked or not, the same file)."""
    method = wildcards.method.removesuffix(UNCHECKED_SUFFIX)
    if method in PHYGRASP:
        root = "predictions-unchecked" if wildcards.method != method else "predictions"
        return f"results/{root}/{PHYGRASP[method]}/test.parquet"
    return f"results/methods/{method}/shard-{wildcards.shard}.parquet"


def profiled_targets(wildcards):
    """Every target but the profile's own (read when the DAG is built, after every rule file has
    added its targets): the profile starts when every other job of the run has finished."""
    return [target for target in ALL_TARGETS if target not in rules.profile_run.output]
