from phygrasp.evaluation import evaluation_ids, grasp_figure
from phygrasp.gripper import Gripper
from phygrasp.schemas import CLOUDS, SIM_TRIALS, SPLITS, read_table, read_tables
from phygrasp.tracking import log_parent_artifacts
from phygrasp.workflow import job

smk = snakemake  # noqa: F821
with job(smk, "plot_grasps_on_map") as run:
    p = smk.params
    splits = read_table(smk.input.splits, SPLITS)
    trials = {m: read_table(path, SIM_TRIALS) for m, path in zip(p.methods, smk.input.trials)}
    iid = grasp_figure.figure_instance(splits, trials, p.n_figures, p.seed)
    row = next(r for r in splits.to_pylist() if r["instance_id"] == iid)
    clouds = read_tables(smk.input.clouds, CLOUDS, keep_ids=[row["object_id"]])
    owner, gripper = {iid: row["object_id"]}, Gripper.from_config(p.gripper)
    pairs = grasp_figure.read_simulated_pairs(p.pairs, p.from_predictions, [iid], clouds, owner, p.pair_check, gripper)
    ran = {m: iid in evaluation_ids(splits, n, p.seed) for m, n in p.max_objects.items() if n is not None}
    top1 = grasp_figure.top1_grasps(pairs[iid], trials, iid, ran)
    maps = grasp_figure.read_maps(smk.input.grasps, smk.input.predicted, iid)
    title = f"{iid} ({'hard' if row['hard'] else 'general'} test set): each method's top-1 pair and its simulated trial"
    path = grasp_figure.render_grasps_on_map(clouds, row["object_id"], maps, top1, title, smk.output[0])
    log_parent_artifacts([path])
    run.log_metrics({"methods_drawn": sum(t.p1 is not None for t in top1)})
