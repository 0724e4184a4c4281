# The data-scaling curve: network variants retrained on nested fractions of the training set,
# top-1 simulated on the same validation set (network.scaling; the full set is the main run's
# models, predicted on validation by predict_grasps_val): it sizes the dataset and the training,
# so it never reads the test set.

SCALING = NET["scaling"]
SCALED = [v for v in SCALING["variants"] if v in NET["variants"]] if SCALING["enabled"] else []


wildcard_constraints:
    fraction=r"0\.\d+",


use rule train_bridge as train_bridge_fraction with:
    output:
        directory("results/scaling/{variant}/{fraction}/model"),
    log:
        "results/logs/scaling/train_bridge_fraction-{variant}-{fraction}.log",
    benchmark:
        "results/benchmarks/scaling/train_bridge_fraction-{variant}-{fraction}.tsv"
    priority: 0
    params:
        network=BRIDGE_TRAINING,
        device=NET["device"],
        seed=config["seed"],
        train_fraction=lambda wildcards: float(wildcards.fraction),


use rule predict_grasps as predict_grasps_fraction with:
    input:
        **BRIDGE_DATA,
        model="results/scaling/{variant}/{fraction}/model",
    output:
        pairs="results/scaling/{variant}/{fraction}/val.parquet",
        maps="results/scaling/{variant}/{fraction}/affordance.parquet",
    log:
        "results/logs/scaling/predict_grasps_fraction-{variant}-{fraction}.log",
    benchmark:
        "results/benchmarks/scaling/predict_grasps_fraction-{variant}-{fraction}.tsv"
    priority: 0
    params:
        inference=config["inference"],
        gripper=config["gripper"],
        device=NET["device"],
        text="own",
        split="val",


use rule simulate_grasps as simulate_top1_fraction with:
    input:
        **SIM_SHARD_DATA,
        pairs="results/scaling/{variant}/{fraction}/val.parquet",
    output:
        "results/scaling/{variant}/{fraction}/sim-{shard}.parquet",
    log:
        "results/logs/scaling/simulate_top1_fraction-{variant}-{fraction}-{shard}.log",
    benchmark:
        "results/benchmarks/scaling/simulate_top1_fraction-{variant}-{fraction}-{shard}.tsv"
    params:
        from_predictions=True,
        pair_check=None,
        method=lambda wildcards: f"{wildcards.variant}@{wildcards.fraction}",
        simulation=SIM_PARAMS,
        gripper=config["gripper"],
        top_k=1,
        stop_after_success=EVAL["stop_after_success"],


rule plot_scaling_curve:
    input:
        trials=[
            shard_paths(f"results/scaling/{v}/{f}/sim-{{shard}}.parquet") for v in SCALED for f in SCALING["fractions"]
        ],
        maps=[f"results/scaling/{v}/{f}/affordance.parquet" for v in SCALED for f in SCALING["fractions"]],
        full_trials=[shard_paths(f"results/validation/{v}/sim-{{shard}}.parquet") for v in SCALED],
        full_maps=[f"results/validation/{v}/affordance.parquet" for v in SCALED],
        grasps=shard_paths("results/grasps/shard-{shard}.parquet"),
        splits="results/splits/splits.parquet",
    output:
        table=multiext("results/tables/scaling", ".csv", ".md"),
        figure=report("results/figures/scaling_curve.png", caption="../report/scaling_curve.rst", category="Figures"),
    log:
        "results/logs/scaling/plot_scaling_curve.log",
    benchmark:
        "results/benchmarks/scaling/plot_scaling_curve.tsv"
    conda:
        "../envs/core.yaml"
    params:
        points=[(v, f) for v in SCALED for f in SCALING["fractions"]],
        variants=SCALED,
    script:
        "../scripts/plot_scaling_curve.py"


if SCALED:

    ANALYSIS_TARGETS += rules.plot_scaling_curve.output
