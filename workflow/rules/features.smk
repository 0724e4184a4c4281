# Features: frozen encoders. Vision per OBJECT (geometry only), language per instance.


rule pretrain_vision:
    input:
        clouds=shard_paths("results/clouds/shard-{shard}.parquet"),
        objects="results/objects/objects.parquet",
        # the dataset's split: the encoders never learn from a val or test object
        splits="results/splits/unjudged.parquet",
    output:
        directory("results/features/vision_model"),
    log:
        "results/logs/features/pretrain_vision.log",
    benchmark:
        "results/benchmarks/features/pretrain_vision.tsv"
    priority: CRITICAL_PATH
    conda:
        "../envs/torch.yaml"
    threads: 1
    resources:
        mem_mb=job_mem_mb,  # JOB_SIZES in common.smk: the model and the numbers it comes from
        runtime=job_runtime,
    params:
        vision=FEAT["vision"],
        language=config["language"],
        seed=config["seed"],
    script:
        "../scripts/pretrain_vision.py"


rule extract_vision:
    input:
        clouds="results/clouds/shard-{shard}.parquet",
        objects="results/objects/objects.parquet",
        model=VISION_MODEL,
    output:
        "results/features/vision/shard-{shard}.parquet",
    log:
        "results/logs/features/extract_vision-{shard}.log",
    benchmark:
        "results/benchmarks/features/extract_vision-{shard}.tsv"
    priority: CRITICAL_PATH
    conda:
        "../envs/torch.yaml"
    threads: 1
    params:
        vision=FEAT["vision"],
        seed=config["seed"],
    script:
        "../scripts/extract_vision.py"


rule extract_language:
    input:
        summaries="results/language/shard-{shard}.parquet",
        # only labelled instances are ever read (network, probes): rejects cost no forward pass
        labelled="results/grasps/shard-{shard}.parquet",
    output:
        # the language-choice features come from the same pass of the model
        features="results/features/language/shard-{shard}.parquet",
        choices=[f"results/language_choice/{c}/features/shard-{{shard}}.parquet" for c in CHOICE_FEATURES],
    log:
        "results/logs/features/extract_language-{shard}.log",
    benchmark:
        "results/benchmarks/features/extract_language-{shard}.tsv"
    priority: CRITICAL_PATH
    conda:
        "../envs/torch.yaml"
    params:
        language=FEAT["language"],
        choices=CHOICE_FEATURES,
    script:
        "../scripts/extract_language.py"


# the force head's (Table V) instances that only a squeeze other than the grip force holds
use rule extract_language as extract_language_force_only with:
    input:
        summaries="results/language/shard-{shard}.parquet",
        labelled="results/grasps/shard-{shard}.parquet",
        force="results/grasps/force/shard-{shard}.parquet",
    output:
        features="results/features/language/force-only/shard-{shard}.parquet",
        choices=[],
    log:
        "results/logs/features/extract_language_force_only-{shard}.log",
    benchmark:
        "results/benchmarks/features/extract_language_force_only-{shard}.tsv"
    priority: 0
    params:
        language=FEAT["language"],
        choices=[],


rule encode_neutral_sentence:
    output:
        "results/features/language/neutral.parquet",
    log:
        "results/logs/features/encode_neutral_sentence.log",
    benchmark:
        "results/benchmarks/features/encode_neutral_sentence.tsv"
    priority: CRITICAL_PATH
    conda:
        "../envs/torch.yaml"
    params:
        language=FEAT["language"],
    script:
        "../scripts/encode_neutral_sentence.py"


rule probe_features:
    input:
        vision=shard_paths("results/features/vision/shard-{shard}.parquet"),
        clouds=shard_paths("results/clouds/shard-{shard}.parquet"),
        objects="results/objects/objects.parquet",
        splits="results/splits/unjudged.parquet",
    output:
        "results/features/probe.json",
    log:
        "results/logs/features/probe_features.log",
    benchmark:
        "results/benchmarks/features/probe_features.tsv"
    conda:
        "../envs/torch.yaml"
    resources:
        mem_mb=job_mem_mb,  # JOB_SIZES in common.smk: the model and the numbers it comes from
        runtime=job_runtime,
    params:
        language=config["language"],
        points_per_object=FEAT["probe"]["points_per_object"],
        seed=config["seed"],
    script:
        "../scripts/probe_features.py"


ALL_TARGETS += rules.probe_features.output


rule probe_language:
    input:
        language=shard_paths("results/language/shard-{shard}.parquet"),
        features=shard_paths("results/features/language/shard-{shard}.parquet"),
        instances=shard_paths("results/instances/shard-{shard}.parquet"),
        splits="results/splits/splits.parquet",
    output:
        csv="results/features/language_probe.csv",
        md="results/features/language_probe.md",
    log:
        "results/logs/features/probe_language.log",
    benchmark:
        "results/benchmarks/features/probe_language.tsv"
    conda:
        "../envs/torch.yaml"
    threads: 1
    resources:
        mem_mb=job_mem_mb,  # JOB_SIZES in common.smk: the model and the numbers it comes from
        runtime=job_runtime,
    params:
        probe=FEAT["language_probe"],
        language=FEAT["language"],
        seed=config["seed"],
    script:
        "../scripts/probe_language.py"


if FEAT["language_probe"]["enabled"]:
    ALL_TARGETS += rules.probe_language.output
