# Simulation: every method's ranked pairs tried in PyBullet on the test instances (convex hulls
# decomposed once per object first).

# the decomposition's own settings only: changing a trial setting never decomposes a mesh again
DECOMPOSITION_PARAMS = STAGE_PARAMS["decomposition"]


wildcard_constraints:
    method="|".join(METHODS + list(COUNTERFACTUAL_METHODS)),


rule decompose_objects:
    input:
        objects="results/objects/shard-{shard}.parquet",
        meshes="results/objects/meshes/shard-{shard}",
        splits="results/splits/splits.parquet",  # only objects with a test or validation instance are simulated
    output:
        directory("results/sim/hulls/shard-{shard}"),
    log:
        "results/logs/simulation/decompose_objects-{shard}.log",
    benchmark:
        "results/benchmarks/simulation/decompose_objects-{shard}.tsv"
    conda:
        "../envs/core.yaml"
    params:
        decomposition=DECOMPOSITION_PARAMS,
    script:
        "../scripts/decompose_objects.py"


rule simulate_grasps:
    input:
        **SIM_SHARD_DATA,
        pairs=method_pairs,
    output:
        "results/sim/{method}/shard-{shard}.parquet",
    log:
        "results/logs/simulation/simulate_grasps-{method}-{shard}.log",
    benchmark:
        "results/benchmarks/simulation/simulate_grasps-{method}-{shard}.tsv"
    conda:
        "../envs/core.yaml"
    params:
        from_predictions=lambda wildcards: (
            wildcards.method.removesuffix(UNCHECKED_SUFFIX) in PHYGRASP or wildcards.method in COUNTERFACTUAL_METHODS
        ),
        pair_check=lambda wildcards: PAIR_CHECK if wildcards.method in CHECKED_BASELINES else None,
        method=lambda wildcards: wildcards.method,
        simulation=SIM_PARAMS,
        gripper=config["gripper"],
        top_k=EVAL["top_k"],
        stop_after_success=EVAL["stop_after_success"],
    script:
        "../scripts/simulate_grasps.py"


# the main run's models on validation, top-1 (predict_grasps_val): the analyses that drive a choice
use rule simulate_grasps as simulate_top1_val with:
    input:
        **SIM_SHARD_DATA,
        pairs="results/validation/{variant}/val.parquet",
    output:
        "results/validation/{variant}/sim-{shard}.parquet",
    log:
        "results/logs/simulation/simulate_top1_val-{variant}-{shard}.log",
    benchmark:
        "results/benchmarks/simulation/simulate_top1_val-{variant}-{shard}.tsv"
    params:
        from_predictions=True,
        pair_check=None,
        method=lambda wildcards: f"{wildcards.variant}@val",
        simulation=SIM_PARAMS,
        gripper=config["gripper"],
        top_k=1,
        stop_after_success=EVAL["stop_after_success"],


rule merge_trials:
    input:
        shard_paths("results/sim/{{method}}/shard-{shard}.parquet"),
    output:
        "results/sim/{method}/trials.parquet",
    log:
        "results/logs/simulation/merge_trials-{method}.log",
    benchmark:
        "results/benchmarks/simulation/merge_trials-{method}.tsv"
    conda:
        "../envs/core.yaml"
    script:
        "../scripts/merge_trials.py"
