import pandas as pd

from phygrasp.features.vision import pretrain_vision
from phygrasp.language.splits import object_splits
from phygrasp.schemas import CLOUDS, SPLITS, read_table, read_tables
from phygrasp.workflow import job

smk = snakemake  # noqa: F821
with job(smk, "pretrain_vision") as run:
    objects = pd.read_parquet(smk.input.objects, columns=["object_id", "category", "part_names"])
    # Encoders learn from the dataset's training OBJECTS (its own split when language.split.by is
    # "object"); an object without a labelled instance is in no split and never learnt from
    splits = read_table(smk.input.splits, SPLITS, columns=["object_id", "split"])
    split = object_splits(splits, dict(zip(objects.object_id, objects.category)), smk.params.language, smk.params.seed)
    objects["split"] = objects.object_id.map(split).fillna("unlabelled")
    metrics = pretrain_vision(
        read_tables(smk.input.clouds, CLOUDS),
        objects,
        smk.params.vision,
        smk.params.seed,
        smk.output[0],
        log_metric=run.log_metric,
    )
    run.log_metrics({k: v for k, v in metrics.items() if isinstance(v, (int, float))})
