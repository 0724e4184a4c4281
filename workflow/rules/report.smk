# Report: the paper's tables from the trials and maps, the figures, the results summary and the
# run's time profile.


rule make_success_tables:
    input:
        trials=expand("results/sim/{method}/trials.parquet", method=METHODS),
        splits="results/splits/splits.parquet",
    output:
        report(
            multiext("results/tables/table1", ".csv", ".md", ".tex"), caption="../report/table1.rst", category="Tables"
        ),
        report(
            multiext("results/tables/table3", ".csv", ".md", ".tex"), caption="../report/table3.rst", category="Tables"
        ),
        report(
            multiext("results/tables/table1_check", ".csv", ".md", ".tex"),
            caption="../report/table1_check.rst",
            category="Tables",
        ),
        report(
            multiext("results/tables/trial_outcomes", ".csv", ".md", ".tex"),
            caption="../report/trial_outcomes.rst",
            category="Tables",
        ),
    log:
        "results/logs/report/make_success_tables.log",
    benchmark:
        "results/benchmarks/report/make_success_tables.tsv"
    conda:
        "../envs/core.yaml"
    params:
        methods=METHODS,
        check_pairs=[(m + UNCHECKED_SUFFIX, m) for m in LEARNED] if UNCHECKED else [],
        max_objects={m: EVAL["contact_graspnet"]["max_objects"] for m in METHODS if m.startswith("contact_graspnet")},
        seed=config["seed"],
    script:
        "../scripts/make_success_tables.py"


rule score_affordance_maps:
    input:
        predicted=expand("results/predictions/{variant}/affordance.parquet", variant=NET["variants"]),
        blind=(
            shard_paths("results/methods/physics_blind/affordance-{shard}.parquet")
            if "physics_blind" in METHODS
            else []
        ),
        vgn=shard_paths("results/methods/vgn/affordance-{shard}.parquet") if "vgn" in METHODS else [],
        grasps=shard_paths("results/grasps/shard-{shard}.parquet"),
        splits="results/splits/splits.parquet",
    output:
        per_instance="results/tables/affordance_metrics.parquet",
        table=report(
            multiext("results/tables/table2", ".csv", ".md", ".tex"), caption="../report/table2.rst", category="Tables"
        ),
    log:
        "results/logs/report/score_affordance_maps.log",
    benchmark:
        "results/benchmarks/report/score_affordance_maps.tsv"
    conda:
        "../envs/core.yaml"
    params:
        methods=list(PHYGRASP),
        map_smoothing_rel=config["inference"]["map_smoothing_rel"],
    script:
        "../scripts/score_affordance_maps.py"


ALL_TARGETS += rules.make_success_tables.output + rules.score_affordance_maps.output


rule plot_affordance_comparison:
    input:
        predicted="results/predictions/full/affordance.parquet",
        blind=(
            shard_paths("results/methods/physics_blind/affordance-{shard}.parquet")
            if "physics_blind" in METHODS
            else []
        ),
        vgn=shard_paths("results/methods/vgn/affordance-{shard}.parquet") if "vgn" in METHODS else [],
        grasps=shard_paths("results/grasps/shard-{shard}.parquet"),
        clouds=shard_paths("results/clouds/shard-{shard}.parquet"),
        splits="results/splits/splits.parquet",
    output:
        report(
            "results/figures/affordance_comparison.png",
            caption="../report/affordance_comparison.rst",
            category="Figures",
        ),
    log:
        "results/logs/report/plot_affordance_comparison.log",
    benchmark:
        "results/benchmarks/report/plot_affordance_comparison.tsv"
    conda:
        "../envs/core.yaml"
    resources:
        mem_mb=job_mem_mb,  # JOB_SIZES in common.smk: the model and the numbers it comes from
        runtime=job_runtime,
    params:
        n_figures=GRASP["n_figures"],
        seed=config["seed"],
    script:
        "../scripts/plot_affordance_comparison.py"


rule plot_success_rates:
    input:
        tables=["results/tables/table1.csv", "results/tables/table3.csv"],
    output:
        report("results/figures/success_rates.png", caption="../report/success_rates.rst", category="Figures"),
    log:
        "results/logs/report/plot_success_rates.log",
    benchmark:
        "results/benchmarks/report/plot_success_rates.tsv"
    conda:
        "../envs/core.yaml"
    script:
        "../scripts/plot_success_rates.py"


ALL_TARGETS += rules.plot_affordance_comparison.output + rules.plot_success_rates.output


# The methods of Table I this run simulated, in its order, and the files of each one's ranked pairs
# (simulate_grasps's, every shard's): plot_grasps_on_map draws their top-1 grasps.
from phygrasp.evaluation.tables import TABLE_I_ROWS

GRASP_FIGURE_METHODS = [m for m in TABLE_I_ROWS if m in METHODS]
GRASP_FIGURE_PAIRS = {
    m: list(dict.fromkeys(method_pairs(SimpleNamespace(method=m, shard=shard)) for shard in SHARDS))
    for m in GRASP_FIGURE_METHODS
}


rule plot_grasps_on_map:
    input:
        trials=expand("results/sim/{method}/trials.parquet", method=GRASP_FIGURE_METHODS),
        pairs=[path for paths in GRASP_FIGURE_PAIRS.values() for path in paths],
        predicted="results/predictions/full/affordance.parquet",
        grasps=shard_paths("results/grasps/shard-{shard}.parquet"),
        clouds=shard_paths("results/clouds/shard-{shard}.parquet"),
        splits="results/splits/splits.parquet",
    output:
        report("results/figures/grasps_on_map.png", caption="../report/grasps_on_map.rst", category="Figures"),
    log:
        "results/logs/report/plot_grasps_on_map.log",
    benchmark:
        "results/benchmarks/report/plot_grasps_on_map.tsv"
    conda:
        "../envs/core.yaml"
    params:
        methods=GRASP_FIGURE_METHODS,
        pairs=GRASP_FIGURE_PAIRS,
        from_predictions=[m for m in GRASP_FIGURE_METHODS if m in PHYGRASP],
        # simulate_grasps's check of the learned baselines' pairs: the top-1 drawn is the one tried
        pair_check={m: PAIR_CHECK for m in CHECKED_BASELINES if m in GRASP_FIGURE_METHODS},
        gripper=config["gripper"],
        max_objects={
            m: EVAL["contact_graspnet"]["max_objects"] for m in GRASP_FIGURE_METHODS if m == "contact_graspnet"
        },
        n_figures=GRASP["n_figures"],  # plot_affordance_comparison's instances, searched first
        seed=config["seed"],
    script:
        "../scripts/plot_grasps_on_map.py"


# The workflow's rule graph under this run's config, drawn without graphviz (evaluation.rulegraph):
# it reruns when a rule file changes.
rule render_rule_graph:
    input:
        snakefile=workflow.main_snakefile,
        rules=sorted(glob.glob(os.path.join(workflow.basedir, "rules", "*.smk"))),
    output:
        report("results/figures/rule_graph.png", caption="../report/rule_graph.rst", category="Figures"),
    log:
        "results/logs/report/render_rule_graph.log",
    benchmark:
        "results/benchmarks/report/render_rule_graph.tsv"
    conda:
        "../envs/core.yaml"
    params:
        config=config,  # the graph of this run's configuration (its analyses, methods, variants)
        collectors=["profile_run"],  # reads every other target: drawn without its arrows
    script:
        "../scripts/render_rule_graph.py"


ALL_TARGETS += rules.plot_grasps_on_map.output + rules.render_rule_graph.output


# Does the language steer the grasp? The full model fed its sibling's text or the neutral sentence
# (predict_grasps_counterfactual), simulated on the instance's own physics (evaluation.steering).
rule make_steering_table:
    input:
        matched_trials="results/sim/phygrasp/trials.parquet",
        sibling_trials="results/sim/phygrasp_sibling_text/trials.parquet",
        neutral_trials="results/sim/phygrasp_neutral_text/trials.parquet",
        no_language_trials="results/sim/phygrasp_no_language/trials.parquet",
        matched_pairs="results/predictions/full/test.parquet",
        sibling_pairs="results/predictions-sibling-text/full/test.parquet",
        neutral_pairs="results/predictions-neutral-text/full/test.parquet",
        no_language_pairs="results/predictions/no_language/test.parquet",
        matched_maps="results/predictions/full/affordance.parquet",
        sibling_maps="results/predictions-sibling-text/full/affordance.parquet",
        neutral_maps="results/predictions-neutral-text/full/affordance.parquet",
        grasps=shard_paths("results/grasps/shard-{shard}.parquet"),
        instances=shard_paths("results/instances/shard-{shard}.parquet"),
        clouds=shard_paths("results/clouds/shard-{shard}.parquet"),
        splits="results/splits/splits.parquet",
    output:
        report(multiext("results/tables/steering", ".csv", ".md"), caption="../report/steering.rst", category="Tables"),
    log:
        "results/logs/report/make_steering_table.log",
    benchmark:
        "results/benchmarks/report/make_steering_table.tsv"
    conda:
        "../envs/torch.yaml"  # the sibling draw (phygrasp.network.counterfactual) imports the network stage
    params:
        seed=config["seed"],  # predict_grasps_counterfactual's: the same siblings are redrawn
        top_k=EVAL["top_k"],
    script:
        "../scripts/make_steering_table.py"


if {"full", "no_language"} <= set(NET["variants"]):

    ALL_TARGETS += rules.make_steering_table.output


rule summarise_results:
    input:
        tables=expand(
            "results/tables/{table}.csv",
            table=["table1", "table1_check", "trial_outcomes", "table2", "table3"]
            + (["table4_sim"] if CHALLENGE["twins_per_object"] else [])
            + ["table5_force"],
        ),
        models=expand("results/models/{variant}", variant=NET["variants"]),
        objects="results/objects/objects.parquet",
        instances=shard_paths("results/instances/shard-{shard}.parquet"),
        splits="results/splits/splits.parquet",
    output:
        report("results/tables/summary.md", caption="../report/summary.rst", category="Tables"),
    log:
        "results/logs/report/summarise_results.log",
    benchmark:
        "results/benchmarks/report/summarise_results.tsv"
    conda:
        "../envs/core.yaml"
    params:
        seed=config["seed"],
        shards=config["shards"],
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
        run_time="results/tables/run_time.md",  # the README's sentence on how long the run took
    log:
        "results/logs/report/profile_run.log",
    benchmark:
        "results/benchmarks/report/profile_run.tsv"
    conda:
        "../envs/core.yaml"
    params:
        benchmarks="results/benchmarks",
    script:
        "../scripts/profile_run.py"


ALL_TARGETS += rules.profile_run.output
