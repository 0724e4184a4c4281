from phygrasp.evaluation.figures import plot_success_rates
from phygrasp.tracking import log_parent_artifacts
from phygrasp.workflow import job

smk = snakemake  # noqa: F821
with job(smk, "plot_success_rates"):
    log_parent_artifacts([plot_success_rates(list(smk.input.tables), smk.output[0])])
