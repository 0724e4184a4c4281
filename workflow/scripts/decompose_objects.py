from phygrasp.evaluation import simulated_object_ids
from phygrasp.schemas import SPLITS, read_table
from phygrasp.simulation.decomposition import decompose_objects
from phygrasp.workflow import job, objects_input

smk = snakemake  # noqa: F821
with job(smk, "decompose_objects") as run:
    objects, objects_dir = objects_input(smk.input)
    run.log_metrics(
        decompose_objects(
            objects,
            objects_dir,
            smk.output[0],
            smk.params.decomposition,
            object_ids=simulated_object_ids(read_table(smk.input.splits, SPLITS)),
        )
    )
