# Force-aware grasping (Table V): the test objects' force-labelled instances, grasped by one pair
# each at a fixed and at a chosen grip force, tried in the simulator with that force.

from phygrasp.evaluation.force_table import FORCE_METHODS

FORCE = EVAL["force"]


wildcard_constraints:
    force_method="|".join(FORCE_METHODS),


rule make_force_test_set:
    input:
        force=shard_paths("results/grasps/force/shard-{shard}.parquet"),
        splits="results/splits/splits.parquet",
    output:
        "results/force/test.parquet",
    log:
        "results/logs/force/make_force_test_set.log",
    benchmark:
        "results/benchmarks/force/make_force_test_set.tsv"
    conda:
        "../envs/core.yaml"
    params:
        max_per_object=config["language"]["split"]["max_test_per_object"],
        seed=config["seed"],
    script:
        "../scripts/make_force_test_set.py"


rule rank_force_methods:
    input:
        force="results/grasps/force/shard-{shard}.parquet",
        instances="results/instances/shard-{shard}.parquet",
        test="results/force/test.parquet",
    output:
        pairs=expand("results/force/methods/{force_method}/shard-{{shard}}.parquet", force_method=FORCE_METHODS),
        intervals="results/force/intervals/shard-{shard}.parquet",
    log:
        "results/logs/force/rank_force_methods-{shard}.log",
    benchmark:
        "results/benchmarks/force/rank_force_methods-{shard}.tsv"
    conda:
        "../envs/core.yaml"
    params:
        methods=list(FORCE_METHODS),  # in the order of output.pairs
        gripper=config["gripper"],
        force=FORCE,
        gravity=config["gravity"],
        seed=config["seed"],
    script:
        "../scripts/rank_force_methods.py"


use rule simulate_grasps as simulate_force with:
    input:
        **SIM_SHARD_DATA,
        pairs="results/force/methods/{force_method}/shard-{shard}.parquet",
    output:
        "results/force/sim/{force_method}/shard-{shard}.parquet",
    log:
        "results/logs/force/simulate_force-{force_method}-{shard}.log",
    benchmark:
        "results/benchmarks/force/simulate_force-{force_method}-{shard}.tsv"
    params:
        from_predictions=False,
        forced=True,
        pair_check=None,
        method=lambda wildcards: wildcards.force_method,
        simulation=SIM_PARAMS,
        gripper=config["gripper"],
        top_k=1,
        stop_after_success=EVAL["stop_after_success"],


rule make_force_table:
    input:
        trials=expand(
            "results/force/sim/{force_method}/shard-{shard}.parquet", force_method=FORCE_METHODS, shard=SHARDS
        ),
        intervals=shard_paths("results/force/intervals/shard-{shard}.parquet"),
        test="results/force/test.parquet",
    output:
        table=report(
            multiext("results/tables/table5_force", ".csv", ".md", ".tex"),
            caption="../report/table5_force.rst",
            category="Tables",
        ),
    log:
        "results/logs/force/make_force_table.log",
    benchmark:
        "results/benchmarks/force/make_force_table.tsv"
    conda:
        "../envs/core.yaml"
    params:
        methods=list(FORCE_METHODS),  # method-major, as input.trials
        title="Table V: a fixed grip force against a force set per pair, on the force-labelled test instances",
    script:
        "../scripts/make_force_table.py"


ALL_TARGETS += rules.make_force_table.output
