# Which language feature to feed the network, judged by the network: the full model retrained on
# the feature of other layers and poolings, top-1 simulated and its maps scored on the validation
# set (never the test set: the table drives a default), each against the main run's w/o Language
# (features.language_choice; the configured feature is the main run's full model, both predicted
# on validation by predict_grasps_val). Their features come from extract_language's one pass.


wildcard_constraints:
    choice=r"\d+-(mean|last)",


# the full variant never reads the neutral sentence's feature; BridgeData takes the main run's
CHOICE_DATA = BRIDGE_DATA | {
    "language": shard_paths("results/language_choice/{{choice}}/features/shard-{shard}.parquet")
}


use rule train_bridge as train_bridge_choice with:
    input:
        **CHOICE_DATA,
    output:
        directory("results/language_choice/{choice}/{variant}/model"),
    log:
        "results/logs/language_choice/train_bridge_choice-{choice}-{variant}.log",
    benchmark:
        "results/benchmarks/language_choice/train_bridge_choice-{choice}-{variant}.tsv"
    priority: 0


use rule predict_grasps as predict_grasps_choice with:
    input:
        **CHOICE_DATA,
        model="results/language_choice/{choice}/{variant}/model",
    output:
        pairs="results/language_choice/{choice}/{variant}/val.parquet",
        maps="results/language_choice/{choice}/{variant}/affordance.parquet",
    log:
        "results/logs/language_choice/predict_grasps_choice-{choice}-{variant}.log",
    benchmark:
        "results/benchmarks/language_choice/predict_grasps_choice-{choice}-{variant}.tsv"
    priority: 0
    params:
        inference=config["inference"],
        gripper=config["gripper"],
        device=NET["device"],
        text="own",
        split="val",


use rule simulate_grasps as simulate_top1_choice with:
    input:
        **SIM_SHARD_DATA,
        pairs="results/language_choice/{choice}/{variant}/val.parquet",
    output:
        "results/language_choice/{choice}/{variant}/sim-{shard}.parquet",
    log:
        "results/logs/language_choice/simulate_top1_choice-{choice}-{variant}-{shard}.log",
    benchmark:
        "results/benchmarks/language_choice/simulate_top1_choice-{choice}-{variant}-{shard}.tsv"
    params:
        from_predictions=True,
        pair_check=None,
        method=lambda wildcards: f"{wildcards.variant}@{wildcards.choice}",
        simulation=SIM_PARAMS,
        gripper=config["gripper"],
        top_k=1,
        stop_after_success=EVAL["stop_after_success"],


rule compare_language_choices:
    input:
        unpack(language_choice_inputs),
        probes=rules.probe_language.output.csv if FEAT["language_probe"]["enabled"] else [],
        grasps=shard_paths("results/grasps/shard-{shard}.parquet"),
        splits="results/splits/splits.parquet",
    output:
        table=multiext("results/tables/language_choice", ".csv", ".md"),
    log:
        "results/logs/language_choice/compare_language_choices.log",
    benchmark:
        "results/benchmarks/language_choice/compare_language_choices.tsv"
    conda:
        "../envs/core.yaml"
    params:
        choices=CHOICES,
    script:
        "../scripts/compare_language_choices.py"


if CHOICES:

    ANALYSIS_TARGETS += rules.compare_language_choices.output
