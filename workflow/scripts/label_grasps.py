import logging

from phygrasp.grasps import label_instances
from phygrasp.gripper import Gripper
from phygrasp.schemas import CLOUDS, GRASPS, INSTANCES, REJECTS, read_table, write_table
from phygrasp.workflow import job, objects_input, progress_logger

smk = snakemake  # noqa: F821
with job(smk, "label_grasps") as run:
    grasps, rejects, summary = label_instances(
        read_table(smk.input.instances, INSTANCES),
        *objects_input(smk.input),
        read_table(smk.input.clouds, CLOUDS),
        Gripper.from_config(smk.params.gripper),
        smk.params.label,
        smk.params.seed,
        progress=progress_logger(logging.getLogger("phygrasp.label_grasps"), "instances"),
    )
    write_table(grasps, smk.output.grasps, GRASPS)
    write_table(rejects, smk.output.rejects, REJECTS)
    run.log_metrics({k: v for k, v in summary.items() if isinstance(v, (int, float))})
    run.log_metrics({f"reason.{k}": v for k, v in summary["reason_counts"].items()})
