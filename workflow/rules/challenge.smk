# The challenge set (Table IV-sim): normal and challenging twins of the unseen test objects for the
# paper's three challenging cases (phygrasp.materials.challenge), through the test set's own rules:
# summaries by the configured backend, analytical labels, language features, every method's
# ranking (the pair check as for the test set) and simulation. The objects, clouds, vision
# features, TSDFs and hulls are the test objects' own.


rule make_challenge_instances:
    input:
        objects="results/objects/shard-{shard}.parquet",
        splits="results/splits/unjudged.parquet",  # the test objects: unseen by every learner
    output:
        CHALLENGE_DATA["instances"],
    log:
        "results/logs/challenge/make_challenge_instances-{shard}.log",
    benchmark:
        "results/benchmarks/challenge/make_challenge_instances-{shard}.tsv"
    conda:
        "../envs/core.yaml"
    params:
        table=MAT["table"],
        names=MAT["names"],
        twins_per_object=CHALLENGE["twins_per_object"],
        max_objects=CHALLENGE["max_objects"],
        grip_force=config["gripper"]["grip_force"],
        force_base=MAT["fragility_force_base"],
        seed=config["seed"],
    script:
        "../scripts/make_challenge_instances.py"


use rule summarise_instances as summarise_challenge with:
    input:
        CHALLENGE_DATA["instances"],
    output:
        "results/challenge/language/shard-{shard}.parquet",
    log:
        "results/logs/challenge/summarise_challenge-{shard}.log",
    benchmark:
        "results/benchmarks/challenge/summarise_challenge-{shard}.tsv"
    priority: 0


use rule label_grasps as label_challenge with:
    input:
        instances=CHALLENGE_DATA["instances"],
        objects="results/objects/shard-{shard}.parquet",
        meshes="results/objects/meshes/shard-{shard}",
        clouds="results/clouds/shard-{shard}.parquet",
    output:
        grasps=CHALLENGE_DATA["grasps"],
        rejects="results/challenge/grasps/rejects-{shard}.parquet",
    log:
        "results/logs/challenge/label_challenge-{shard}.log",
    benchmark:
        "results/benchmarks/challenge/label_challenge-{shard}.tsv"
    priority: 0


rule select_challenge_twins:
    input:
        instances=shard_paths(CHALLENGE_DATA["instances"]),
        grasps=shard_paths(CHALLENGE_DATA["grasps"]),
        rejects=shard_paths("results/challenge/grasps/rejects-{shard}.parquet"),
    output:
        twins="results/challenge/twins.parquet",
        splits=CHALLENGE_DATA["splits"],
    log:
        "results/logs/challenge/select_challenge_twins.log",
    benchmark:
        "results/benchmarks/challenge/select_challenge_twins.tsv"
    conda:
        "../envs/core.yaml"
    params:
        min_cut=CHALLENGE["min_cut"],
    script:
        "../scripts/select_challenge_twins.py"


use rule extract_language as extract_language_challenge with:
    input:
        summaries="results/challenge/language/shard-{shard}.parquet",
        kept=CHALLENGE_DATA["splits"],  # the scored twins only: the rest cost no forward pass
    output:
        features="results/challenge/features/language/shard-{shard}.parquet",
        choices=[],
    log:
        "results/logs/challenge/extract_language_challenge-{shard}.log",
    benchmark:
        "results/benchmarks/challenge/extract_language_challenge-{shard}.tsv"
    priority: 0
    params:
        language=FEAT["language"],
        choices=[],


use rule predict_grasps as predict_challenge with:
    input:
        **BRIDGE_DATA
        | dict(
            language=shard_paths("results/challenge/features/language/shard-{shard}.parquet"),
            grasps=shard_paths(CHALLENGE_DATA["grasps"]),
            splits=CHALLENGE_DATA["splits"],
        ),
        model="results/models/{variant}",
    output:
        pairs="results/challenge/predictions/{variant}/test.parquet",
        maps="results/challenge/predictions/{variant}/affordance.parquet",
    log:
        "results/logs/challenge/predict_challenge-{variant}.log",
    benchmark:
        "results/benchmarks/challenge/predict_challenge-{variant}.tsv"
    priority: 0


use rule rank_analytical as rank_analytical_challenge with:
    input:
        grasps=CHALLENGE_DATA["grasps"],
        splits=CHALLENGE_DATA["splits"],
    output:
        "results/challenge/methods/analytical/shard-{shard}.parquet",
    log:
        "results/logs/challenge/rank_analytical_challenge-{shard}.log",
    benchmark:
        "results/benchmarks/challenge/rank_analytical_challenge-{shard}.tsv"


use rule rank_physics_blind as rank_physics_blind_challenge with:
    input:
        instances=CHALLENGE_DATA["instances"],
        objects="results/objects/shard-{shard}.parquet",
        meshes="results/objects/meshes/shard-{shard}",
        clouds="results/clouds/shard-{shard}.parquet",
        splits=CHALLENGE_DATA["splits"],
    output:
        pairs="results/challenge/methods/physics_blind/shard-{shard}.parquet",
        maps="results/challenge/methods/physics_blind/affordance-{shard}.parquet",
    log:
        "results/logs/challenge/rank_physics_blind_challenge-{shard}.log",
    benchmark:
        "results/benchmarks/challenge/rank_physics_blind_challenge-{shard}.tsv"


use rule rank_check_control as rank_check_control_challenge with:
    input:
        clouds="results/clouds/shard-{shard}.parquet",
        instances=CHALLENGE_DATA["instances"],
        splits=CHALLENGE_DATA["splits"],
    output:
        "results/challenge/methods/{control}/shard-{shard}.parquet",
    log:
        "results/logs/challenge/rank_check_control_challenge-{control}-{shard}.log",
    benchmark:
        "results/benchmarks/challenge/rank_check_control_challenge-{control}-{shard}.tsv"


use rule rank_contact_graspnet as rank_contact_graspnet_challenge with:
    input:
        instances=CHALLENGE_DATA["instances"],
        objects="results/objects/shard-{shard}.parquet",
        meshes="results/objects/meshes/shard-{shard}",
        splits=CHALLENGE_DATA["splits"],
    output:
        "results/challenge/methods/contact_graspnet/shard-{shard}.parquet",
    log:
        "results/logs/challenge/rank_contact_graspnet_challenge-{shard}.log",
    benchmark:
        "results/benchmarks/challenge/rank_contact_graspnet_challenge-{shard}.tsv"


use rule predict_vgn as predict_vgn_challenge with:
    input:
        model="results/vgn/model",
        tsdf="results/vgn/tsdf/shard-{shard}.parquet",
        instances=CHALLENGE_DATA["instances"],
        objects="results/objects/shard-{shard}.parquet",
        meshes="results/objects/meshes/shard-{shard}",
        clouds="results/clouds/shard-{shard}.parquet",
        splits=CHALLENGE_DATA["splits"],
    output:
        pairs="results/challenge/methods/vgn/shard-{shard}.parquet",
        maps="results/challenge/methods/vgn/affordance-{shard}.parquet",
    log:
        "results/logs/challenge/predict_vgn_challenge-{shard}.log",
    benchmark:
        "results/benchmarks/challenge/predict_vgn_challenge-{shard}.tsv"


use rule simulate_grasps as simulate_challenge with:
    input:
        **SIM_SHARD_DATA | dict(instances=CHALLENGE_DATA["instances"], splits=CHALLENGE_DATA["splits"]),
        pairs=challenge_pairs,
    output:
        "results/challenge/sim/{method}/shard-{shard}.parquet",
    log:
        "results/logs/challenge/simulate_challenge-{method}-{shard}.log",
    benchmark:
        "results/benchmarks/challenge/simulate_challenge-{method}-{shard}.tsv"
    params:
        from_predictions=lambda wildcards: wildcards.method in PHYGRASP,
        pair_check=lambda wildcards: PAIR_CHECK if wildcards.method in CHECKED_BASELINES else None,
        method=lambda wildcards: f"{wildcards.method}@challenge",
        simulation=SIM_PARAMS,
        gripper=config["gripper"],
        top_k=EVAL["top_k"],
        stop_after_success=EVAL["stop_after_success"],


CHALLENGE_TRIALS = expand(
    "results/challenge/sim/{method}/shard-{shard}.parquet", method=CHALLENGE_METHODS, shard=SHARDS
)


rule make_challenge_table:
    input:
        trials=CHALLENGE_TRIALS,  # method-major
        twins="results/challenge/twins.parquet",
        splits=CHALLENGE_DATA["splits"],
    output:
        table=report(
            multiext("results/tables/table4_sim", ".csv", ".md", ".tex"),
            caption="../report/table4_sim.rst",
            category="Tables",
        ),
    log:
        "results/logs/challenge/make_challenge_table.log",
    benchmark:
        "results/benchmarks/challenge/make_challenge_table.tsv"
    conda:
        "../envs/core.yaml"
    params:
        methods=CHALLENGE_METHODS,
        top_k=EVAL["top_k"],
        max_objects={m: EVAL["contact_graspnet"]["max_objects"] for m in CHALLENGE_METHODS if m == "contact_graspnet"},
        seed=config["seed"],
        title="Table IV-sim: the challenge set, normal and challenging twins of the unseen test objects",
    script:
        "../scripts/make_challenge_table.py"


rule plot_challenge_twins:
    input:
        twins="results/challenge/twins.parquet",
        trials=CHALLENGE_TRIALS,  # method-major
        pairs=[challenge_pairs(SimpleNamespace(method=m, shard=s)) for m in CHALLENGE_METHODS for s in SHARDS],
        grasps=shard_paths(CHALLENGE_DATA["grasps"]),
        clouds=shard_paths("results/clouds/shard-{shard}.parquet"),
    output:
        report("results/figures/challenge_twins.png", caption="../report/challenge_twins.rst", category="Figures"),
    log:
        "results/logs/challenge/plot_challenge_twins.log",
    benchmark:
        "results/benchmarks/challenge/plot_challenge_twins.tsv"
    conda:
        "../envs/core.yaml"
    params:
        methods=CHALLENGE_METHODS,
        pairs={
            m: list(dict.fromkeys(challenge_pairs(SimpleNamespace(method=m, shard=s)) for s in SHARDS))
            for m in CHALLENGE_METHODS
        },
        from_predictions=[m for m in CHALLENGE_METHODS if m in PHYGRASP],
        pair_check={m: PAIR_CHECK for m in CHECKED_BASELINES if m in CHALLENGE_METHODS},
        gripper=config["gripper"],
        max_objects={m: EVAL["contact_graspnet"]["max_objects"] for m in CHALLENGE_METHODS if m == "contact_graspnet"},
        seed=config["seed"],
    script:
        "../scripts/plot_challenge_twins.py"


if CHALLENGE["twins_per_object"]:
    ALL_TARGETS += rules.make_challenge_table.output + rules.plot_challenge_twins.output
