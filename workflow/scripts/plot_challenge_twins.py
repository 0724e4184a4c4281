from phygrasp.evaluation import challenge_figure, evaluation_ids, grasp_figure
from phygrasp.evaluation.methods import read_method_trials
from phygrasp.gripper import Gripper
from phygrasp.materials.challenge import challenge_splits
from phygrasp.schemas import CHALLENGE_TWINS, CLOUDS, read_table, read_tables
from phygrasp.tracking import log_parent_artifacts
from phygrasp.workflow import job

smk = snakemake  # noqa: F821
with job(smk, "plot_challenge_twins") as run:
    p = smk.params
    twins = read_table(smk.input.twins, CHALLENGE_TWINS)
    drawn = challenge_figure.figure_twins(twins)
    rows = {r["instance_id"]: r for r in twins.to_pylist()}
    owner = {i: rows[i]["object_id"] for pair in drawn.values() for i in pair}
    clouds = read_tables(smk.input.clouds, CLOUDS, keep_ids=sorted(set(owner.values())))
    maps = challenge_figure.read_affordance(smk.input.grasps, list(owner))
    trials = read_method_trials(smk.input.trials, p.methods)
    # a subset-only method ran on the twins of the objects evaluation_ids picks, as its rule did
    subset = {m: set(evaluation_ids(challenge_splits(twins), k, p.seed)) for m, k in p.max_objects.items()}
    gripper, panels = Gripper.from_config(p.gripper), {}
    pairs = grasp_figure.read_simulated_pairs(
        p.pairs, p.from_predictions, list(owner), clouds, owner, p.pair_check, gripper
    )
    for i in owner:
        top1 = grasp_figure.top1_grasps(pairs[i], trials, i, {m: i in ids for m, ids in subset.items()})
        panels[i] = challenge_figure.Panel(rows[i], maps[i], top1)
    title = "The challenge set: one twin pair per pattern, each method's top-1 pair and its simulated trial"
    figure = [(panels[a], panels[b]) for a, b in drawn.values()]
    path = challenge_figure.render_twin_pairs(clouds, figure, smk.output[0], title)
    log_parent_artifacts([path])
    run.log_metrics({"methods_drawn": len({t.method for q in panels.values() for t in q.grasps if t.p1 is not None})})
