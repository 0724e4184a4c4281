from phygrasp.baselines import check_controls
from phygrasp.evaluation import evaluation_ids
from phygrasp.gripper import Gripper
from phygrasp.schemas import CLOUDS, INSTANCES, RANKED_PAIRS, SPLITS, read_table, read_tables, write_table
from phygrasp.workflow import job

smk = snakemake  # noqa: F821
with job(smk, "rank_check_control") as run:
    control = getattr(check_controls, smk.wildcards.control)  # check_random | check_centroid
    test = evaluation_ids(read_table(smk.input.splits, SPLITS), None, smk.params.seed)
    owners = read_tables([smk.input.instances], INSTANCES, ["instance_id", "object_id"], keep_ids=test)
    owner = dict(zip(owners.column("instance_id").to_pylist(), owners.column("object_id").to_pylist()))
    pairs = control(
        sorted(owner),  # one object's instances in a row: its cloud is read once
        owner,
        read_table(smk.input.clouds, CLOUDS),
        smk.params.inference,
        Gripper.from_config(smk.params.gripper),
        smk.params.seed,
    )
    write_table(pairs, smk.output[0], RANKED_PAIRS)
    ranked = len(set(pairs.column("instance_id").to_pylist()))
    run.log_metrics({"instances": len(owner), "pairs": pairs.num_rows, "instances_without_pairs": len(owner) - ranked})
