from phygrasp.schemas import SIM_TRIALS, merge_shards
from phygrasp.workflow import job

smk = snakemake  # noqa: F821
with job(smk, "merge_trials") as run:
    run.log_metrics({"trials": merge_shards(smk.input, smk.output[0], SIM_TRIALS, "instance_id")})
