import json

import pandas as pd

from phygrasp.features.probe import probe_features
from phygrasp.features.vision import read_vision_features
from phygrasp.language.splits import object_splits
from phygrasp.schemas import CLOUDS, SPLITS, read_table, read_tables
from phygrasp.workflow import job

smk = snakemake  # noqa: F821
with job(smk, "probe_features") as run:
    objects = pd.read_parquet(smk.input.objects, columns=["object_id", "category", "part_names"])
    splits = read_table(smk.input.splits, SPLITS, columns=["object_id", "split"])
    split = object_splits(splits, dict(zip(objects.object_id, objects.category)), smk.params.language, smk.params.seed)
    objects["split"] = objects.object_id.map(split).fillna("unlabelled")
    shards = [read_vision_features(p) for p in smk.input.vision]
    report = probe_features(
        shards, read_tables(smk.input.clouds, CLOUDS), objects, smk.params.points_per_object, smk.params.seed
    )
    with open(smk.output[0], "w") as fh:
        json.dump(report, fh, indent=2)
    run.log_metrics({f"{probe}.{k}": v for probe, values in report.items() for k, v in values.items()})
