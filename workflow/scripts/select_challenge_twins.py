from phygrasp.materials.challenge import challenge_splits, select_twins
from phygrasp.schemas import CHALLENGE_TWINS, GRASPS, INSTANCES, REJECTS, SPLITS, read_tables, write_table
from phygrasp.workflow import job

smk = snakemake  # noqa: F821
with job(smk, "select_challenge_twins") as run:
    twins = select_twins(
        read_tables(smk.input.instances, INSTANCES),
        read_tables(smk.input.grasps, GRASPS, ["instance_id", "n_positive", "n_candidates"]),
        read_tables(smk.input.rejects, REJECTS),
        smk.params.min_cut,
    )
    write_table(twins, smk.output.twins, CHALLENGE_TWINS)
    write_table(challenge_splits(twins), smk.output.splits, SPLITS)
    df = twins.to_pandas()
    kept = df[df.kept]
    run.log_metrics(
        {
            "instances": len(df),
            "kept": len(kept),
            **{f"kept.{p}": int((kept.pattern == p).sum()) for p in sorted(set(df.pattern))},
            **{f"objects.{p}": kept[kept.pattern == p].object_id.nunique() for p in sorted(set(df.pattern))},
            **{f"left_out.{r}": int((df.reason == r).sum()) for r in sorted(set(df.reason.dropna()))},
        }
    )
