from phygrasp.language import split_instances
from phygrasp.language.faithfulness import dropped_instances
from phygrasp.language.splits import SPARE
from phygrasp.schemas import GRASPS, INSTANCES, LANGUAGE, SPLITS, read_tables, write_table
from phygrasp.workflow import job

smk = snakemake  # noqa: F821
with job(smk, "split_instances") as run:
    # only instances that got analytical labels enter the dataset (the rest are grasps rejects), and
    # with summary.unfaithful: drop only those whose summary was not dropped (its status says why)
    labelled = read_tables(smk.input.grasps, GRASPS, columns=["instance_id"]).column("instance_id").to_pylist()
    dropped = dropped_instances(read_tables(smk.input.language, LANGUAGE, ["instance_id", "status"])) & set(labelled)
    instances = read_tables(smk.input.instances, INSTANCES, keep_ids=[i for i in labelled if i not in dropped])
    splits = split_instances(instances, smk.params.language, smk.params.seed)
    write_table(splits, smk.output[0], SPLITS)
    run.log_metrics(
        {
            **{f"n_{s}": splits.column("split").to_pylist().count(s) for s in ("train", "val", "test", SPARE)},
            "dropped_unfaithful": len(dropped),
        }
    )
