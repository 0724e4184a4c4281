from phygrasp.schemas import OBJECTS, REJECTS, merge_shards
from phygrasp.workflow import job

smk = snakemake  # noqa: F821
with job(smk, "merge_objects") as run:
    run.log_metrics(
        {
            "objects": merge_shards(smk.input.tables, smk.output.table, OBJECTS, "object_id"),
            "rejects": merge_shards(smk.input.rejects, smk.output.rejects, REJECTS, "id"),
        }
    )
