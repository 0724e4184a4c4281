from phygrasp.baselines.analytical import physics_blind
from phygrasp.evaluation import evaluation_ids
from phygrasp.gripper import Gripper
from phygrasp.schemas import (
    CLOUDS,
    INSTANCES,
    PREDICTED_AFFORDANCE,
    RANKED_PAIRS,
    SPLITS,
    read_table,
    read_tables,
    write_table,
)
from phygrasp.workflow import job, objects_input

smk = snakemake  # noqa: F821
with job(smk, "rank_physics_blind") as run:
    test = evaluation_ids(read_table(smk.input.splits, SPLITS), None, smk.params.seed)
    pairs, rejects, maps = physics_blind(
        read_tables([smk.input.instances], INSTANCES, keep_ids=test),
        *objects_input(smk.input),
        read_table(smk.input.clouds, CLOUDS),
        Gripper.from_config(smk.params.gripper),
        smk.params.label,
        smk.params.seed,
    )
    write_table(pairs, smk.output.pairs, RANKED_PAIRS)
    write_table(maps, smk.output.maps, PREDICTED_AFFORDANCE)  # the map a shape-only labeller would draw
    run.log_metrics({"pairs": pairs.num_rows, "instances_without_pairs": rejects.num_rows})
