from phygrasp.baselines.contact_graspnet import rank_instances
from phygrasp.evaluation import evaluation_ids
from phygrasp.gripper import Gripper
from phygrasp.schemas import INSTANCES, RANKED_PAIRS, SPLITS, read_table, read_tables, write_table
from phygrasp.workflow import job, objects_input

smk = snakemake  # noqa: F821
with job(smk, "rank_contact_graspnet") as run:
    p = smk.params
    subset = evaluation_ids(read_table(smk.input.splits, SPLITS), p.max_objects, p.seed)
    pairs, info = rank_instances(
        read_tables([smk.input.instances], INSTANCES, keep_ids=subset),
        *objects_input(smk.input),
        Gripper.from_config(p.gripper),
        p.seed,
        p.cgn,
    )
    write_table(pairs, smk.output[0], RANKED_PAIRS)
    run.log_metrics(
        {"pairs": pairs.num_rows, "objects": len(info), "failed_objects": sum("error" in v for v in info.values())}
    )
