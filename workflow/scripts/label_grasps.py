import logging

from phygrasp.grasps import label_instances, label_instances_force_aware
from phygrasp.gripper import Gripper
from phygrasp.schemas import CLOUDS, FORCE_GRASPS, GRASPS, INSTANCES, REJECTS, read_table, write_table
from phygrasp.workflow import job, objects_input, progress_logger

smk = snakemake  # noqa: F821
with job(smk, "label_grasps") as run:
    force_aware = "force" in smk.output.keys()  # the challenge set's copy has none
    labels = (label_instances_force_aware if force_aware else label_instances)(
        read_table(smk.input.instances, INSTANCES),
        *objects_input(smk.input),
        read_table(smk.input.clouds, CLOUDS),
        Gripper.from_config(smk.params.gripper),
        smk.params.label,
        smk.params.seed,
        progress=progress_logger(logging.getLogger("phygrasp.label_grasps"), "instances"),
    )
    grasps, rejects, *force, summary = labels
    write_table(grasps, smk.output.grasps, GRASPS)
    write_table(rejects, smk.output.rejects, REJECTS)
    if force_aware:
        write_table(force[0], smk.output.force, FORCE_GRASPS)
    run.log_metrics({k: v for k, v in summary.items() if isinstance(v, (int, float))})
    run.log_metrics({f"reason.{k}": v for k, v in summary["reason_counts"].items()})
