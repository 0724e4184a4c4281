from phygrasp.evaluation.figures import figure_instances, render_affordance_comparison
from phygrasp.schemas import CLOUDS, GRASPS, PREDICTED_AFFORDANCE, SPLITS, read_table, read_tables
from phygrasp.tracking import log_parent_artifacts
from phygrasp.workflow import job

smk = snakemake  # noqa: F821
with job(smk, "plot_affordance_comparison") as run:
    ids = figure_instances(read_table(smk.input.splits, SPLITS), smk.params.n_figures, smk.params.seed)
    maps = {"PhyGrasp": read_table(smk.input.predicted, PREDICTED_AFFORDANCE)}
    for name, paths in (("Physics-blind analytical", smk.input.blind), ("VGN", smk.input.vgn)):
        if paths:
            maps[name] = read_tables(paths, PREDICTED_AFFORDANCE, keep_ids=ids)
    grasps = read_tables(smk.input.grasps, GRASPS, columns=["instance_id", "object_id", "affordance"], keep_ids=ids)
    path = render_affordance_comparison(grasps, read_tables(smk.input.clouds, CLOUDS), maps, ids, smk.output[0])
    log_parent_artifacts([path])
    run.log_metrics({"instances": len(ids)})
