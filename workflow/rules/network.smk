# The PhyGrasp bridge network: one training job per variant, then grasp-pair inference.


wildcard_constraints:
    variant="|".join(NET["variants"]),


rule train_bridge:
    input:
        **BRIDGE_DATA,
    output:
        directory("results/models/{variant}"),
    log:
        "results/logs/network/train_bridge-{variant}.log",
    benchmark:
        "results/benchmarks/network/train_bridge-{variant}.tsv"
    priority: CRITICAL_PATH
    conda:
        "../envs/torch.yaml"
    threads: 1
    resources:
        mem_mb=job_mem_mb,  # JOB_SIZES in common.smk: the model and the numbers it comes from
        runtime=job_runtime,
    params:
        network=BRIDGE_TRAINING,
        device=NET["device"],
        seed=config["seed"],
        train_fraction=1.0,
    script:
        "../scripts/train_bridge.py"


rule predict_grasps:
    input:
        **BRIDGE_DATA,
        model="results/models/{variant}",
    output:
        pairs="results/predictions/{variant}/test.parquet",
        maps="results/predictions/{variant}/affordance.parquet",
    log:
        "results/logs/network/predict_grasps-{variant}.log",
    benchmark:
        "results/benchmarks/network/predict_grasps-{variant}.tsv"
    priority: CRITICAL_PATH
    conda:
        "../envs/torch.yaml"
    threads: 1
    resources:
        mem_mb=job_mem_mb,  # JOB_SIZES in common.smk: the model and the numbers it comes from
        runtime=job_runtime,
    params:
        inference=config["inference"],
        gripper=config["gripper"],
        device=NET["device"],
        text="own",  # the language fed: own | sibling | neutral (predict_grasps_counterfactual)
        split="test",  # the instances predicted: test, or val for the choices made by comparing runs
    script:
        "../scripts/predict_grasps.py"


use rule predict_grasps as predict_grasps_unchecked with:
    output:
        pairs="results/predictions-unchecked/{variant}/test.parquet",
        maps="results/predictions-unchecked/{variant}/affordance.parquet",
    log:
        "results/logs/network/predict_grasps_unchecked-{variant}.log",
    benchmark:
        "results/benchmarks/network/predict_grasps_unchecked-{variant}.tsv"
    params:
        inference=config["inference"] | {"pair_check": config["inference"]["pair_check"] | {"enabled": False}},
        gripper=config["gripper"],
        device=NET["device"],
        text="own",
        split="test",


# The main run's models on the validation set, for the analyses that drive a choice (the
# language-choice comparison and the data-scaling curve), which never read the test set.
use rule predict_grasps as predict_grasps_val with:
    output:
        pairs="results/validation/{variant}/val.parquet",
        maps="results/validation/{variant}/affordance.parquet",
    log:
        "results/logs/network/predict_grasps_val-{variant}.log",
    benchmark:
        "results/benchmarks/network/predict_grasps_val-{variant}.tsv"
    priority: 0
    params:
        inference=config["inference"],
        gripper=config["gripper"],
        device=NET["device"],
        text="own",
        split="val",


# Does the language steer the grasp? The full model on the test instances with a sibling of the
# same object (phygrasp.network.counterfactual), fed the sibling's language feature or the neutral
# sentence's; the rows keep the instance's id, so simulate_grasps tries them on its own physics.
use rule predict_grasps as predict_grasps_counterfactual with:
    input:
        **BRIDGE_DATA,
        model="results/models/full",
    output:
        pairs="results/predictions-{text}-text/full/test.parquet",
        maps="results/predictions-{text}-text/full/affordance.parquet",
    log:
        "results/logs/network/predict_grasps_counterfactual-{text}.log",
    benchmark:
        "results/benchmarks/network/predict_grasps_counterfactual-{text}.tsv"
    wildcard_constraints:
        text="sibling|neutral",
    priority: 0
    params:
        inference=config["inference"],
        gripper=config["gripper"],
        device=NET["device"],
        text=lambda wildcards: wildcards.text,
        split="test",
        seed=config["seed"],  # the sibling draw (counterfactual.sibling_map); make_steering_table redraws it


ALL_TARGETS += expand("results/predictions/{variant}/test.parquet", variant=NET["variants"])
