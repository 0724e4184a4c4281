from phygrasp.evaluation.force_table import force_methods
from phygrasp.gripper import Gripper
from phygrasp.schemas import FORCE_GRASPS, FORCE_INTERVALS, FORCE_TEST, FORCED_PAIRS, INSTANCES, read_table, write_table
from phygrasp.workflow import job

smk = snakemake  # noqa: F821
with job(smk, "rank_force_methods") as run:
    p = smk.params
    test = read_table(smk.input.test, FORCE_TEST).column("instance_id").to_pylist()
    methods, intervals = force_methods(
        read_table(smk.input.force, FORCE_GRASPS),
        read_table(smk.input.instances, INSTANCES),
        test,
        Gripper.from_config(p.gripper),
        p.force,
        p.gravity,
        p.seed,
    )
    for method, path in zip(p.methods, smk.output.pairs, strict=True):
        write_table(methods[method], path, FORCED_PAIRS)
    write_table(intervals, smk.output.intervals, FORCE_INTERVALS)
    run.log_metrics({"instances": intervals.num_rows})
