from phygrasp.network.force_head import load_force_data, train_force_head
from phygrasp.workflow import job

smk = snakemake  # noqa: F821
with job(smk, "train_force_head") as run:
    i, p = smk.input, smk.params
    data = load_force_data(i.vision, i.language, i.force, i.splits, i.clouds, i.neutral)
    metrics = train_force_head(
        i.model,
        data,
        p.force_head,
        p.target_factor,
        p.seed,
        smk.output[0],
        checkpoint=p.checkpoint,
        log_metric=run.log_metric,
        device=p.device,
    )
    run.log_metrics({k: v for k, v in metrics.items() if isinstance(v, (int, float))})
    run.log_metrics({f"dropped.{k}": v for k, v in data.bridge.dropped.items()})
