from pathlib import Path

from phygrasp.evaluation import methods
from phygrasp.gripper import Gripper
from phygrasp.schemas import (
    CLOUDS,
    FORCED_PAIRS,
    INSTANCES,
    PREDICTIONS,
    RANKED_PAIRS,
    SIM_TRIALS,
    read_table,
    read_tables,
    write_table,
)
from phygrasp.workflow import job, objects_input

smk = snakemake  # noqa: F821
with job(smk, "simulate_grasps") as run:
    p = smk.params
    if p.from_predictions:
        pairs = methods.from_predictions(read_table(smk.input.pairs, PREDICTIONS))
    else:  # FORCED_PAIRS: a method that sets each pair's grip force (Table V)
        pairs = read_table(smk.input.pairs, FORCED_PAIRS if getattr(p, "forced", False) else RANKED_PAIRS)
    # the shard's instances that the method ranked (test instances; a subset for slow methods)
    instances = read_tables([smk.input.instances], INSTANCES, keep_ids=pairs.column("instance_id").unique())
    gripper = Gripper.from_config(p.gripper)
    if p.pair_check:
        owner = dict(zip(instances.column("instance_id").to_pylist(), instances.column("object_id").to_pylist()))
        pairs, checked = methods.check_pairs(pairs, read_table(smk.input.clouds, CLOUDS), owner, p.pair_check, gripper)
        run.log_metrics({f"pair_check.{k}": v for k, v in checked.items()})
    trials = methods.evaluate(
        pairs,
        p.method,
        instances,
        *objects_input(smk.input),
        gripper,
        p.simulation,
        Path(smk.input.hulls),
        p.top_k,
        stop_after_success=p.stop_after_success,
    )
    write_table(trials, smk.output[0], SIM_TRIALS)
    success = trials.column("success").to_pylist()
    run.log_metrics({"trials": len(success), "successes": sum(success)})
