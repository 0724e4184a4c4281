from phygrasp.evaluation import evaluation_ids
from phygrasp.evaluation.methods import read_method_trials
from phygrasp.evaluation.paper import paper_challenge_table
from phygrasp.evaluation.tables import challenge_table, tracked_metrics, write_table
from phygrasp.schemas import CHALLENGE_TWINS, SPLITS, read_table
from phygrasp.tracking import log_parent_artifacts, log_parent_metrics
from phygrasp.workflow import job

smk = snakemake  # noqa: F821
with job(smk, "make_challenge_table") as run:
    p = smk.params
    twins = read_table(smk.input.twins, CHALLENGE_TWINS).to_pandas()
    trials = read_method_trials(smk.input.trials, p.methods)
    splits = read_table(smk.input.splits, SPLITS)
    subsets = {m: evaluation_ids(splits, k, p.seed) for m, k in p.max_objects.items() if k is not None}
    ours = challenge_table(trials, twins, p.methods, p.top_k, subsets)
    kept = twins[twins.kept]
    note = (
        f"{len(kept):,} instances ({len(kept) // 2:,} twin pairs) of {kept.object_id.nunique()} unseen test objects; "
        "the paper's real-robot success (five trials per cell, their Table IV) beside the top-5 columns."
        + "".join(f" {m}: scored on a seeded subset of the objects." for m in subsets)
    )
    paths = write_table(
        ours, paper_challenge_table(p.top_k), smk.output.table[0].removesuffix(".csv"), p.title, "challenge", [note]
    )
    metrics = tracked_metrics(ours, "table4_sim")
    log_parent_artifacts(paths)
    log_parent_metrics(metrics)
    run.log_metrics({"instances": len(kept), **metrics})
