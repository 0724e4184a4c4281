from phygrasp.grasps import label_pairs
from phygrasp.gripper import Gripper
from phygrasp.schemas import CLOUDS, FORCE_INTERVALS, FORCED_PAIRS, INSTANCES, read_table, read_tables, write_table
from phygrasp.workflow import job, objects_input

smk = snakemake  # noqa: F821
with job(smk, "label_force_pairs") as run:
    pairs = read_table(smk.input.pairs, FORCED_PAIRS)
    # the shard's instances among those the pairs grasp
    instances = read_tables([smk.input.instances], INSTANCES, keep_ids=pairs.column("instance_id").unique())
    intervals = label_pairs(
        pairs,
        instances,
        *objects_input(smk.input),
        read_table(smk.input.clouds, CLOUDS),
        Gripper.from_config(smk.params.gripper),
        smk.params.label,
    )
    write_table(intervals, smk.output[0], FORCE_INTERVALS)
    held = sum(x == x for x in intervals.column("s_min").to_pylist())  # NaN: no interval
    run.log_metrics({"pairs": intervals.num_rows, "admissible": held})
