from pathlib import Path

from phygrasp.grasps import sample_clouds
from phygrasp.schemas import CLOUDS, OBJECTS, read_table, write_table
from phygrasp.workflow import job

smk = snakemake  # noqa: F821
with job(smk, "sample_clouds") as run:
    objects = read_table(smk.input.objects, OBJECTS)
    clouds = sample_clouds(objects, Path(smk.input.objects).parent, smk.params.n_points, smk.params.seed)
    write_table(clouds, smk.output[0], CLOUDS)
    run.log_metrics({"objects": objects.num_rows, "clouds": clouds.num_rows})
