# Force-aware grasping (Table V): the test objects' force-labelled instances, grasped by one pair
# each at a fixed and at a chosen grip force, tried in the simulator with that force. The rows
# without a network share one pair; the learned ones are PhyGrasp variants with a force head.

from phygrasp.evaluation.force_learned import KINDS as LEARNED_KINDS, learned_force_methods
from phygrasp.evaluation.force_table import FORCE_METHODS

FORCE = EVAL["force"]
FORCE_HEAD = NET["force_head"]
FORCE_HEADED = [v for v in FORCE_HEAD["variants"] if v in NET["variants"]]
LEARNED_FORCE = learned_force_methods(FORCE_HEADED)
TABLE5_METHODS = [*FORCE_METHODS, *LEARNED_FORCE]
# the rows whose pair is the shared one, so whose interval is known
SHARED_PAIR_METHODS = [*FORCE_METHODS, *learned_force_methods(FORCE_HEADED, ["force_shared"])]
# the force head's instances: every force-labelled one (language features of those the fixed
# force leaves out come from extract_language_force_only)
FORCE_DATA = BRIDGE_DATA | dict(
    language=[
        *BRIDGE_DATA["language"],
        *shard_paths("results/features/language/force-only/shard-{shard}.parquet"),
    ],
    force=shard_paths("results/grasps/force/shard-{shard}.parquet"),
)
del FORCE_DATA["grasps"]


wildcard_constraints:
    force_method="|".join(TABLE5_METHODS),


rule train_force_head:
    input:
        **FORCE_DATA,
        model="results/models/{variant}",
    output:
        directory("results/models/force/{variant}"),
    log:
        "results/logs/force/train_force_head-{variant}.log",
    benchmark:
        "results/benchmarks/force/train_force_head-{variant}.tsv"
    conda:
        "../envs/torch.yaml"
    threads: 1
    params:
        force_head={k: v for k, v in FORCE_HEAD.items() if k != "variants"},
        target_factor=FORCE["oracle_factor"],  # the head learns the oracle's force
        checkpoint=config["inference"]["checkpoint"],
        device=NET["device"],
        seed=config["seed"],
    script:
        "../scripts/train_force_head.py"


rule rank_force_learned:
    input:
        **FORCE_DATA,
        model="results/models/{variant}",
        head="results/models/force/{variant}",
        test="results/force/test.parquet",
        shared=shard_paths("results/force/methods/force_fixed/shard-{shard}.parquet"),
        intervals=shard_paths("results/force/intervals/shard-{shard}.parquet"),
    output:
        pairs=expand("results/force/learned/{{variant}}_{kind}.parquet", kind=LEARNED_KINDS),
    log:
        "results/logs/force/rank_force_learned-{variant}.log",
    benchmark:
        "results/benchmarks/force/rank_force_learned-{variant}.tsv"
    conda:
        "../envs/torch.yaml"
    threads: 1
    params:
        kinds=list(LEARNED_KINDS),  # in the order of output.pairs
        inference=config["inference"],
        gripper=config["gripper"],
        device=NET["device"],
    script:
        "../scripts/rank_force_learned.py"


# the analytical interval of each variant's own top-1 pair: the appropriate-force rate of its
# fixed and force rows (phygrasp.grasps.pair_labels)
rule label_force_pairs:
    input:
        pairs="results/force/learned/{variant}_fixed.parquet",  # {variant}_force grasps by the same pairs
        instances="results/instances/shard-{shard}.parquet",
        objects="results/objects/shard-{shard}.parquet",
        meshes="results/objects/meshes/shard-{shard}",
        clouds="results/clouds/shard-{shard}.parquet",
    output:
        "results/force/learned/intervals/{variant}/shard-{shard}.parquet",
    log:
        "results/logs/force/label_force_pairs-{variant}-{shard}.log",
    benchmark:
        "results/benchmarks/force/label_force_pairs-{variant}-{shard}.tsv"
    conda:
        "../envs/core.yaml"
    params:
        gripper=config["gripper"],
        label=LABEL_PARAMS,
    script:
        "../scripts/label_force_pairs.py"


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
        max_objects=FORCE["max_objects"],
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
        # a learned row's pairs are one file, the other rows' the shard's
        pairs=lambda w: (
            f"results/force/learned/{w.force_method}.parquet"
            if w.force_method in LEARNED_FORCE
            else f"results/force/methods/{w.force_method}/shard-{w.shard}.parquet"
        ),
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
            "results/force/sim/{force_method}/shard-{shard}.parquet", force_method=TABLE5_METHODS, shard=SHARDS
        ),
        intervals=shard_paths("results/force/intervals/shard-{shard}.parquet"),
        own_intervals=expand(
            "results/force/learned/intervals/{variant}/shard-{shard}.parquet", variant=FORCE_HEADED, shard=SHARDS
        ),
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
        methods=TABLE5_METHODS,  # method-major, as input.trials
        shared_pair=SHARED_PAIR_METHODS,
        variants=FORCE_HEADED,
        title="Table V: a fixed grip force against a force set per pair, on the force-labelled test instances",
    script:
        "../scripts/make_force_table.py"


ALL_TARGETS += rules.make_force_table.output
