from phygrasp.grasps import sample_clouds
from phygrasp.schemas import CLOUDS, write_table
from phygrasp.workflow import job, objects_input

smk = snakemake  # noqa: F821
with job(smk, "sample_clouds") as run:
    objects, objects_dir = objects_input(smk.input)
    clouds = sample_clouds(objects, objects_dir, smk.params.n_points, smk.params.seed)
    write_table(clouds, smk.output[0], CLOUDS)
    run.log_metrics({"objects": objects.num_rows, "clouds": clouds.num_rows})
