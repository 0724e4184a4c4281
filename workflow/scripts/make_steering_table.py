from pathlib import Path

from phygrasp import schemas as s
from phygrasp.evaluation.steering import PART_COLUMNS, steering_metrics, steering_rows, write_steering
from phygrasp.tracking import log_parent_artifacts
from phygrasp.workflow import job

smk = snakemake  # noqa: F821
with job(smk, "make_steering_table") as run:
    i, keys = smk.input, ("matched", "sibling", "neutral", "no_language")
    splits = s.read_table(i.splits, s.SPLITS).to_pandas()
    test = list(splits[splits.split == "test"].instance_id)
    rows = steering_rows(
        {k: s.read_table(getattr(i, f"{k}_trials"), s.SIM_TRIALS) for k in keys},
        {k: s.read_table(getattr(i, f"{k}_pairs"), s.PREDICTIONS) for k in keys},
        {k: s.read_table(getattr(i, f"{k}_maps"), s.PREDICTED_AFFORDANCE) for k in ("matched", "sibling", "neutral")},
        s.read_tables(i.grasps, s.GRASPS, columns=["instance_id", "affordance"], keep_ids=test),
        splits,
        s.read_tables(i.instances, s.INSTANCES, columns=PART_COLUMNS, keep_ids=test),
        s.read_tables(i.clouds, s.CLOUDS, columns=["object_id", "part_index"]),
        smk.params.seed,
        smk.params.top_k,
    )
    log_parent_artifacts(write_steering(rows, Path(smk.output[0]).with_suffix("")))
    run.log_metrics(steering_metrics(rows))
