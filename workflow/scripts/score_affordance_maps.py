from pathlib import Path

import pandas as pd
import pyarrow as pa

from phygrasp import metrics
from phygrasp.evaluation.tables import write_affordance_table
from phygrasp.schemas import (
    AFFORDANCE_METRICS,
    GRASPS,
    PREDICTED_AFFORDANCE,
    SPLITS,
    read_table,
    read_tables,
    write_table,
)
from phygrasp.tracking import log_parent_artifacts, log_parent_metrics
from phygrasp.workflow import job

smk = snakemake  # noqa: F821
with job(smk, "score_affordance_maps") as run:
    splits = read_table(smk.input.splits, SPLITS).to_pandas()
    test = splits[splits.split == "test"]
    truth = read_tables(
        smk.input.grasps, GRASPS, columns=["instance_id", "affordance"], keep_ids=list(test.instance_id)
    )
    frames = [
        metrics.scored_maps(m, read_table(p, PREDICTED_AFFORDANCE), truth)
        for m, p in zip(smk.params.methods, smk.input.predicted)
    ]
    for method, paths in (("physics_blind", smk.input.blind), ("vgn", smk.input.vgn)):
        if paths:
            frames.append(metrics.scored_maps(method, read_tables(paths, PREDICTED_AFFORDANCE), truth))
    per_instance = pd.concat(frames, ignore_index=True)
    write_table(pa.Table.from_pandas(per_instance, preserve_index=False), smk.output.per_instance, AFFORDANCE_METRICS)
    summary = metrics.summarise(per_instance, test[test.hard].instance_id)
    paths = write_affordance_table(summary, Path(smk.output.table[0]).parent, smk.params.map_smoothing_rel)
    log_parent_artifacts(paths)
    metrics = {
        f"table2.{row.method}.{row.set}.{k}": getattr(row, k)
        for row in summary.itertuples()
        for k in ("kld", "sim", "auc_judd")
    }
    log_parent_metrics(metrics)
    run.log_metrics(metrics)
