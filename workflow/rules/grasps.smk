# Grasps: per-object surface clouds, then per-instance analytical labels (docs/force-model.md).


rule sample_clouds:
    input:
        objects="results/objects/shard-{shard}.parquet",
        meshes="results/objects/meshes/shard-{shard}",
    output:
        "results/clouds/shard-{shard}.parquet",
    log:
        "results/logs/grasps/sample_clouds-{shard}.log",
    benchmark:
        "results/benchmarks/grasps/sample_clouds-{shard}.tsv"
    priority: CRITICAL_PATH
    conda:
        "../envs/core.yaml"
    params:
        n_points=GRASP["n_points"],
        seed=config["seed"],
    script:
        "../scripts/sample_clouds.py"


rule label_grasps:
    input:
        instances="results/instances/shard-{shard}.parquet",
        objects="results/objects/shard-{shard}.parquet",
        meshes="results/objects/meshes/shard-{shard}",
        clouds="results/clouds/shard-{shard}.parquet",
    output:
        grasps="results/grasps/shard-{shard}.parquet",
        rejects="results/grasps/rejects-{shard}.parquet",
        force="results/grasps/force/shard-{shard}.parquet",  # positives at some force up to gripper.max_force
    log:
        "results/logs/grasps/label_grasps-{shard}.log",
    benchmark:
        "results/benchmarks/grasps/label_grasps-{shard}.tsv"
    priority: CRITICAL_PATH
    conda:
        "../envs/core.yaml"
    params:
        gripper=config["gripper"],
        label=LABEL_PARAMS,
        seed=config["seed"],
    script:
        "../scripts/label_grasps.py"


rule plot_affordance_maps:
    input:
        grasps="results/grasps/shard-0.parquet",
        clouds="results/clouds/shard-0.parquet",
    output:
        report(
            directory("results/figures/affordance_maps"),
            patterns=["{name}.png"],
            caption="../report/affordance_maps.rst",
            category="Dataset",
        ),
    log:
        "results/logs/grasps/plot_affordance_maps.log",
    benchmark:
        "results/benchmarks/grasps/plot_affordance_maps.tsv"
    conda:
        "../envs/core.yaml"
    params:
        n_figures=GRASP["n_figures"],
    script:
        "../scripts/plot_affordance_maps.py"


ALL_TARGETS += shard_paths("results/grasps/shard-{shard}.parquet") + rules.plot_affordance_maps.output
