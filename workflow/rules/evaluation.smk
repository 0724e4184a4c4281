# Evaluation: every method's ranked pairs on the test instances, simulated in PyBullet, then the
# paper's tables.

EVAL = config["evaluation"]
PHYGRASP = {("phygrasp" if v == "full" else f"phygrasp_{v}"): v for v in NET["variants"]}
PAIR_CHECK = config["inference"]["pair_check"]
# learned methods held to the cloud-only pair check (PhyGrasp inside inference, baselines before simulation)
LEARNED = [m for m in ("contact_graspnet", "vgn", "phygrasp") if m in EVAL["baselines"] + list(PHYGRASP)]
CHECKED_BASELINES = [m for m in LEARNED if m not in PHYGRASP] if PAIR_CHECK["enabled"] else []
UNCHECKED_SUFFIX = "_unchecked"
UNCHECKED = [m + UNCHECKED_SUFFIX for m in LEARNED] if PAIR_CHECK["enabled"] and EVAL["compare_pair_check"] else []
METHODS = EVAL["baselines"] + list(PHYGRASP) + UNCHECKED
SIM_PARAMS = config["simulation"] | {"gravity": config["gravity"]}
# the decomposition's own settings only: changing a trial setting never decomposes a mesh again
DECOMPOSITION_PARAMS = decomposition_settings(config["simulation"])
CGN = {k: v for k, v in EVAL["contact_graspnet"].items() if k != "max_objects"}


wildcard_constraints:
    method="|".join(METHODS),


rule rank_analytical:
    input:
        grasps="results/grasps/shard-{shard}.parquet",
        splits="results/splits/splits.parquet",
    output:
        "results/methods/analytical/shard-{shard}.parquet",
    params:
        seed=config["seed"],
    log:
        "results/logs/evaluation/rank_analytical-{shard}.log",
    benchmark:
        "results/benchmarks/evaluation/rank_analytical-{shard}.tsv",
    conda:
        "../envs/core.yaml"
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
    params:
        gripper=config["gripper"],
        label=LABEL_PARAMS,
        seed=config["seed"],
    log:
        "results/logs/evaluation/rank_physics_blind-{shard}.log",
    benchmark:
        "results/benchmarks/evaluation/rank_physics_blind-{shard}.tsv",
    conda:
        "../envs/core.yaml"
    script:
        "../scripts/rank_physics_blind.py"


rule rank_contact_graspnet:
    input:
        instances="results/instances/shard-{shard}.parquet",
        objects="results/objects/shard-{shard}.parquet",
        meshes="results/objects/meshes/shard-{shard}",
        splits="results/splits/splits.parquet",
    output:
        "results/methods/contact_graspnet/shard-{shard}.parquet",
    params:
        gripper=config["gripper"],
        cgn=CGN,
        max_objects=EVAL["contact_graspnet"]["max_objects"],
        seed=config["seed"],
    log:
        "results/logs/evaluation/rank_contact_graspnet-{shard}.log",
    benchmark:
        "results/benchmarks/evaluation/rank_contact_graspnet-{shard}.tsv",
    conda:
        "../envs/torch.yaml"
    script:
        "../scripts/rank_contact_graspnet.py"


rule build_tsdf:
    input:
        objects="results/objects/shard-{shard}.parquet",
        meshes="results/objects/meshes/shard-{shard}",
    output:
        tsdf="results/vgn/tsdf/shard-{shard}.parquet",
        rejects="results/vgn/tsdf/rejects-{shard}.parquet",
    params:
        tsdf=config["vgn"]["tsdf"],
    log:
        "results/logs/evaluation/build_tsdf-{shard}.log",
    benchmark:
        "results/benchmarks/evaluation/build_tsdf-{shard}.tsv",
    conda:
        "../envs/core.yaml"
    script:
        "../scripts/build_tsdf.py"


rule train_vgn:
    input:
        tsdf=shard_paths("results/vgn/tsdf/shard-{shard}.parquet"),
        grasps=shard_paths("results/grasps/shard-{shard}.parquet"),
        splits="results/splits/splits.parquet",
    output:
        directory("results/vgn/model"),
    params:
        train=config["vgn"]["train"] | {"max_width": config["gripper"]["max_width"]},
        seed=config["seed"],
    threads: 1
    resources:
        mem_mb=job_mem_mb,  # JOB_SIZES in common.smk: the model and the numbers it comes from
        runtime=job_runtime,
    log:
        "results/logs/evaluation/train_vgn.log",
    benchmark:
        "results/benchmarks/evaluation/train_vgn.tsv",
    conda:
        "../envs/torch.yaml"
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
    params:
        predict=config["vgn"]["predict"],
        gripper=config["gripper"],
        seed=config["seed"],
    log:
        "results/logs/evaluation/predict_vgn-{shard}.log",
    benchmark:
        "results/benchmarks/evaluation/predict_vgn-{shard}.tsv",
    conda:
        "../envs/torch.yaml"
    script:
        "../scripts/predict_vgn.py"


rule decompose_objects:
    input:
        objects="results/objects/shard-{shard}.parquet",
        meshes="results/objects/meshes/shard-{shard}",
        splits="results/splits/splits.parquet",  # only objects with a test instance are simulated
    output:
        directory("results/sim/hulls/shard-{shard}"),
    params:
        decomposition=DECOMPOSITION_PARAMS,
    log:
        "results/logs/evaluation/decompose_objects-{shard}.log",
    benchmark:
        "results/benchmarks/evaluation/decompose_objects-{shard}.tsv",
    conda:
        "../envs/core.yaml"
    script:
        "../scripts/decompose_objects.py"


# what a simulation job reads besides the ranked pairs (simulate_grasps and its copies)
SIM_SHARD_DATA = dict(
    instances="results/instances/shard-{shard}.parquet",
    objects="results/objects/shard-{shard}.parquet",
    meshes="results/objects/meshes/shard-{shard}",
    hulls="results/sim/hulls/shard-{shard}",
    clouds="results/clouds/shard-{shard}.parquet",
    splits="results/splits/splits.parquet",
)


rule simulate_grasps:
    input:
        pairs=method_pairs,
        **SIM_SHARD_DATA,
    output:
        "results/sim/{method}/shard-{shard}.parquet",
    params:
        from_predictions=lambda wildcards: wildcards.method.removesuffix(UNCHECKED_SUFFIX) in PHYGRASP,
        pair_check=lambda wildcards: PAIR_CHECK if wildcards.method in CHECKED_BASELINES else None,
        method=lambda wildcards: wildcards.method,
        simulation=SIM_PARAMS,
        gripper=config["gripper"],
        top_k=EVAL["top_k"],
    log:
        "results/logs/evaluation/simulate_grasps-{method}-{shard}.log",
    benchmark:
        "results/benchmarks/evaluation/simulate_grasps-{method}-{shard}.tsv",
    conda:
        "../envs/core.yaml"
    script:
        "../scripts/simulate_grasps.py"


rule merge_trials:
    input:
        shard_paths("results/sim/{{method}}/shard-{shard}.parquet"),
    output:
        "results/sim/{method}/trials.parquet",
    log:
        "results/logs/evaluation/merge_trials-{method}.log",
    benchmark:
        "results/benchmarks/evaluation/merge_trials-{method}.tsv",
    conda:
        "../envs/core.yaml"
    script:
        "../scripts/merge_trials.py"


rule make_success_tables:
    input:
        trials=expand("results/sim/{method}/trials.parquet", method=METHODS),
        splits="results/splits/splits.parquet",
    output:
        report(multiext("results/tables/table1", ".csv", ".md", ".tex"), caption="../report/table1.rst", category="Tables"),
        report(multiext("results/tables/table3", ".csv", ".md", ".tex"), caption="../report/table3.rst", category="Tables"),
        report(multiext("results/tables/table1_check", ".csv", ".md", ".tex"), caption="../report/table1_check.rst", category="Tables"),
    params:
        methods=METHODS,
        main=[m for m in ["analytical", "physics_blind", "contact_graspnet", "vgn", "phygrasp"] if m in METHODS],
        ablations=[m for m in ["phygrasp_no_local", "phygrasp_no_global", "phygrasp_no_language", "phygrasp"] if m in METHODS],
        check_pairs=[(m + UNCHECKED_SUFFIX, m) for m in LEARNED] if UNCHECKED else [],
        max_objects={m: EVAL["contact_graspnet"]["max_objects"] for m in METHODS if m.startswith("contact_graspnet")},
        seed=config["seed"],
    log:
        "results/logs/evaluation/make_success_tables.log",
    benchmark:
        "results/benchmarks/evaluation/make_success_tables.tsv",
    conda:
        "../envs/core.yaml"
    script:
        "../scripts/make_success_tables.py"


rule score_affordance_maps:
    input:
        predicted=expand("results/predictions/{variant}/affordance.parquet", variant=NET["variants"]),
        blind=shard_paths("results/methods/physics_blind/affordance-{shard}.parquet") if "physics_blind" in METHODS else [],
        vgn=shard_paths("results/methods/vgn/affordance-{shard}.parquet") if "vgn" in METHODS else [],
        grasps=shard_paths("results/grasps/shard-{shard}.parquet"),
        splits="results/splits/splits.parquet",
    output:
        per_instance="results/tables/affordance_metrics.parquet",
        table=report(multiext("results/tables/table2", ".csv", ".md", ".tex"), caption="../report/table2.rst", category="Tables"),
    params:
        methods=list(PHYGRASP),
    log:
        "results/logs/evaluation/score_affordance_maps.log",
    benchmark:
        "results/benchmarks/evaluation/score_affordance_maps.tsv",
    conda:
        "../envs/core.yaml"
    script:
        "../scripts/score_affordance_maps.py"


rule evaluate_scenarios:
    input:
        model="results/models/full",
        vision=VISION_MODEL,
        neutral="results/features/language/neutral.parquet",
    output:
        table=report(multiext("results/tables/table4_sim", ".csv", ".md", ".tex"), caption="../report/table4_sim.rst", category="Tables"),
        trials="results/sim/scenarios/trials.parquet",
    params:
        gripper=config["gripper"],
        force_base=config["materials"]["fragility_force_base"],
        n_points=GRASP["n_points"],
        label=LABEL_PARAMS,
        simulation=SIM_PARAMS,
        contact_graspnet=CGN,
        top_k=EVAL["top_k"],
        inference=config["inference"],
        features=config["features"],
        device=NET["device"],
        seed=config["seed"],
        n_variants=EVAL["scenarios"]["n_variants"],
        work_dir="results/sim/scenarios/work",
    log:
        "results/logs/evaluation/evaluate_scenarios.log",
    benchmark:
        "results/benchmarks/evaluation/evaluate_scenarios.tsv",
    conda:
        "../envs/torch.yaml"
    script:
        "../scripts/evaluate_scenarios.py"


ALL_TARGETS += rules.make_success_tables.output + rules.score_affordance_maps.output + rules.evaluate_scenarios.output


rule plot_affordance_comparison:
    input:
        predicted="results/predictions/full/affordance.parquet",
        blind=shard_paths("results/methods/physics_blind/affordance-{shard}.parquet") if "physics_blind" in METHODS else [],
        vgn=shard_paths("results/methods/vgn/affordance-{shard}.parquet") if "vgn" in METHODS else [],
        grasps=shard_paths("results/grasps/shard-{shard}.parquet"),
        clouds=shard_paths("results/clouds/shard-{shard}.parquet"),
        splits="results/splits/splits.parquet",
    output:
        report("results/figures/affordance_comparison.png", caption="../report/affordance_comparison.rst", category="Figures"),
    params:
        n_figures=GRASP["n_figures"],
        seed=config["seed"],
    resources:
        mem_mb=job_mem_mb,  # JOB_SIZES in common.smk: the model and the numbers it comes from
        runtime=job_runtime,
    log:
        "results/logs/evaluation/plot_affordance_comparison.log",
    benchmark:
        "results/benchmarks/evaluation/plot_affordance_comparison.tsv",
    conda:
        "../envs/core.yaml"
    script:
        "../scripts/plot_affordance_comparison.py"


rule plot_success_rates:
    input:
        tables=["results/tables/table1.csv", "results/tables/table3.csv"],
    output:
        report("results/figures/success_rates.png", caption="../report/success_rates.rst", category="Figures"),
    log:
        "results/logs/evaluation/plot_success_rates.log",
    benchmark:
        "results/benchmarks/evaluation/plot_success_rates.tsv",
    conda:
        "../envs/core.yaml"
    script:
        "../scripts/plot_success_rates.py"


ALL_TARGETS += rules.plot_affordance_comparison.output + rules.plot_success_rates.output


rule summarise_results:
    input:
        tables=expand("results/tables/{table}.csv", table=["table1", "table1_check", "table2", "table3", "table4_sim"]),
        models=expand("results/models/{variant}", variant=NET["variants"]),
        objects="results/objects/objects.parquet",
        instances=shard_paths("results/instances/shard-{shard}.parquet"),
        splits="results/splits/splits.parquet",
    output:
        report("results/tables/summary.md", caption="../report/summary.rst", category="Tables"),
    params:
        seed=config["seed"],
        shards=config["shards"],
    log:
        "results/logs/evaluation/summarise_results.log",
    benchmark:
        "results/benchmarks/evaluation/summarise_results.tsv",
    conda:
        "../envs/core.yaml"
    script:
        "../scripts/summarise_results.py"


ALL_TARGETS += rules.summarise_results.output


# The Snakemake log this invocation writes, for profile_run. Only the main process knows it (a job
# process that re-reads the Snakefile has none, and inherits it); it travels through the environment
# rather than params because the path is new each invocation and a changed param reruns the job.
from phygrasp.profile import SNAKEMAKE_LOG_ENV

if workflow.logger_manager.get_logfile():
    os.environ[SNAKEMAKE_LOG_ENV] = workflow.logger_manager.get_logfile()[0]


rule profile_run:
    input:
        profiled_targets,
    output:
        table=report("results/tables/time_profile.md", caption="../report/time_profile.rst", category="Tables"),
        figure=report("results/figures/time_profile.png", caption="../report/time_profile.rst", category="Figures"),
    params:
        benchmarks="results/benchmarks",
    log:
        "results/logs/evaluation/profile_run.log",
    benchmark:
        "results/benchmarks/evaluation/profile_run.tsv",
    conda:
        "../envs/core.yaml"
    script:
        "../scripts/profile_run.py"


ALL_TARGETS += rules.profile_run.output
