# Baselines: the analytical planner (upper bound), physics-blind analytical, the learning-free
# check controls (check_random, check_centroid), Contact-GraspNet and VGN rank pairs on the test
# instances (PhyGrasp's are the network stage's predictions).


rule rank_analytical:
    input:
        grasps="results/grasps/shard-{shard}.parquet",
        splits="results/splits/splits.parquet",
    output:
        "results/methods/analytical/shard-{shard}.parquet",
    log:
        "results/logs/baselines/rank_analytical-{shard}.log",
    benchmark:
        "results/benchmarks/baselines/rank_analytical-{shard}.tsv"
    conda:
        "../envs/core.yaml"
    params:
        seed=config["seed"],
    script:
        "../scripts/rank_analytical.py"


rule rank_physics_blind:
    input:
        instances="results/instances/shard-{shard}.parquet",
        objects="results/objects/shard-{shard}.parquet",
        meshes="results/objects/meshes/shard-{shard}",
        clouds="results/clouds/shard-{shard}.parquet",
        splits="results/splits/splits.parquet",
    output:
        pairs="results/methods/physics_blind/shard-{shard}.parquet",
        maps="results/methods/physics_blind/affordance-{shard}.parquet",
    log:
        "results/logs/baselines/rank_physics_blind-{shard}.log",
    benchmark:
        "results/benchmarks/baselines/rank_physics_blind-{shard}.tsv"
    conda:
        "../envs/core.yaml"
    params:
        gripper=config["gripper"],
        label=LABEL_PARAMS,
        seed=config["seed"],
    script:
        "../scripts/rank_physics_blind.py"


# the learning-free controls: inference's partner rules and pair check, no network
# (phygrasp.baselines.check_controls); already checked, so simulate_grasps does not check them again
rule rank_check_control:
    input:
        clouds="results/clouds/shard-{shard}.parquet",
        instances="results/instances/shard-{shard}.parquet",
        splits="results/splits/splits.parquet",
    output:
        "results/methods/{control}/shard-{shard}.parquet",
    log:
        "results/logs/baselines/rank_check_control-{control}-{shard}.log",
    benchmark:
        "results/benchmarks/baselines/rank_check_control-{control}-{shard}.tsv"
    wildcard_constraints:
        control="check_random|check_centroid",
    conda:
        "../envs/core.yaml"
    params:
        inference=config["inference"],
        gripper=config["gripper"],
        seed=config["seed"],
    script:
        "../scripts/rank_check_control.py"


rule rank_contact_graspnet:
    input:
        instances="results/instances/shard-{shard}.parquet",
        objects="results/objects/shard-{shard}.parquet",
        meshes="results/objects/meshes/shard-{shard}",
        splits="results/splits/splits.parquet",
    output:
        "results/methods/contact_graspnet/shard-{shard}.parquet",
    log:
        "results/logs/baselines/rank_contact_graspnet-{shard}.log",
    benchmark:
        "results/benchmarks/baselines/rank_contact_graspnet-{shard}.tsv"
    conda:
        "../envs/torch.yaml"
    params:
        gripper=config["gripper"],
        cgn=CGN,
        max_objects=EVAL["contact_graspnet"]["max_objects"],
        seed=config["seed"],
    script:
        "../scripts/rank_contact_graspnet.py"


rule build_tsdf:
    input:
        objects="results/objects/shard-{shard}.parquet",
        meshes="results/objects/meshes/shard-{shard}",
    output:
        tsdf="results/vgn/tsdf/shard-{shard}.parquet",
        rejects="results/vgn/tsdf/rejects-{shard}.parquet",
    log:
        "results/logs/baselines/build_tsdf-{shard}.log",
    benchmark:
        "results/benchmarks/baselines/build_tsdf-{shard}.tsv"
    conda:
        "../envs/core.yaml"
    params:
        tsdf=config["vgn"]["tsdf"],
    script:
        "../scripts/build_tsdf.py"


rule train_vgn:
    input:
        tsdf=shard_paths("results/vgn/tsdf/shard-{shard}.parquet"),
        grasps=shard_paths("results/grasps/shard-{shard}.parquet"),
        splits="results/splits/splits.parquet",
    output:
        directory("results/vgn/model"),
    log:
        "results/logs/baselines/train_vgn.log",
    benchmark:
        "results/benchmarks/baselines/train_vgn.tsv"
    conda:
        "../envs/torch.yaml"
    threads: 1
    resources:
        mem_mb=job_mem_mb,  # JOB_SIZES in common.smk: the model and the numbers it comes from
        runtime=job_runtime,
    params:
        train=config["vgn"]["train"] | {"max_width": config["gripper"]["max_width"]},
        seed=config["seed"],
    script:
        "../scripts/train_vgn.py"


rule predict_vgn:
    input:
        model="results/vgn/model",
        tsdf="results/vgn/tsdf/shard-{shard}.parquet",
        instances="results/instances/shard-{shard}.parquet",
        objects="results/objects/shard-{shard}.parquet",
        meshes="results/objects/meshes/shard-{shard}",
        clouds="results/clouds/shard-{shard}.parquet",
        splits="results/splits/splits.parquet",
    output:
        pairs="results/methods/vgn/shard-{shard}.parquet",
        maps="results/methods/vgn/affordance-{shard}.parquet",
    log:
        "results/logs/baselines/predict_vgn-{shard}.log",
    benchmark:
        "results/benchmarks/baselines/predict_vgn-{shard}.tsv"
    conda:
        "../envs/torch.yaml"
    params:
        predict=config["vgn"]["predict"],
        gripper=config["gripper"],
        seed=config["seed"],
    script:
        "../scripts/predict_vgn.py"
