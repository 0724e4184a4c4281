from pathlib import Path

from phygrasp.evaluation.methods import read_method_trials
from phygrasp.evaluation.scaling import plot_scaling, scaling_points, write_scaling
from phygrasp.schemas import GRASPS, PREDICTED_AFFORDANCE, SPLITS, read_table, read_tables
from phygrasp.tracking import log_parent_artifacts
from phygrasp.workflow import job

smk = snakemake  # noqa: F821
with job(smk, "plot_scaling_curve") as run:
    i, p = smk.input, smk.params
    splits = read_table(i.splits, SPLITS).to_pandas()
    trials = read_method_trials(i.trials, [tuple(k) for k in p.points])
    maps = {tuple(k): read_table(path, PREDICTED_AFFORDANCE) for k, path in zip(p.points, i.maps)}
    full = read_method_trials(i.full_trials, p.variants)  # the whole training set: the main run's models
    for variant, m in zip(p.variants, i.full_maps):
        trials[(variant, 1.0)], maps[(variant, 1.0)] = full[variant], read_table(m, PREDICTED_AFFORDANCE)
    val_ids = list(splits[splits.split == "val"].instance_id)
    truth = read_tables(i.grasps, GRASPS, columns=["instance_id", "affordance"], keep_ids=val_ids)
    points = scaling_points(trials, maps, truth, splits, int((splits.split == "train").sum()), "val")
    paths = [*write_scaling(points, Path(smk.output.table[0]).with_suffix("")), plot_scaling(points, smk.output.figure)]
    log_parent_artifacts(paths)
    run.log_metrics(
        {f"scaling.{r.variant}.{r.fraction:g}.general_top1": r.general_top1_rate for r in points.itertuples()}
    )
