from pathlib import Path

import pandas as pd

from phygrasp.evaluation.language_choice import NO_LANGUAGE, choice_rows, write_language_choice
from phygrasp.evaluation.methods import read_method_trials
from phygrasp.features.language import POOLINGS, read_language_features
from phygrasp.schemas import GRASPS, PREDICTED_AFFORDANCE, SIM_TRIALS, SPLITS, read_table, read_tables
from phygrasp.tracking import log_parent_artifacts
from phygrasp.workflow import job

smk = snakemake  # noqa: F821
with job(smk, "compare_language_choices") as run:
    i, choices = smk.input, smk.params.choices
    trials = read_method_trials(i.trials, choices)
    maps = {c: read_table(path, PREDICTED_AFFORDANCE) for c, path in zip(choices, i.maps)}
    info = read_language_features(i.configured_features)[2]  # the layer a null features.language.layer resolved to
    configured = f"{info['layer']}-{next(k for k, v in POOLINGS.items() if v == info['pooling'])}"
    trials[configured], maps[configured] = (
        read_tables(i.configured_trials, SIM_TRIALS),
        read_table(i.configured_maps, PREDICTED_AFFORDANCE),
    )
    trials[NO_LANGUAGE], maps[NO_LANGUAGE] = (
        read_tables(i.no_language_trials, SIM_TRIALS),
        read_table(i.no_language_maps, PREDICTED_AFFORDANCE),
    )
    splits = read_table(i.splits, SPLITS).to_pandas()
    truth = read_tables(
        i.grasps,
        GRASPS,
        columns=["instance_id", "affordance"],
        keep_ids=list(splits[splits.split == "val"].instance_id),
    )
    rows = choice_rows(trials, maps, truth, splits, configured, pd.read_csv(i.probes) if i.probes else None)
    log_parent_artifacts(write_language_choice(rows, Path(smk.output.table[0]).with_suffix("")))
    run.log_metrics(
        {
            f"language_choice.{r.choice}.gap_{s}": getattr(r, f"gap_{s}")
            for r in rows.itertuples()
            for s in ("general_top1_rate", "hard_sim")
            if r.choice != NO_LANGUAGE
        }
    )
