from pathlib import Path

import pyarrow as pa

from phygrasp.evaluation.scenario_run import METHODS, run_scenarios
from phygrasp.evaluation.tables import tracked_metrics
from phygrasp.network.checkpoint import TrainedModels
from phygrasp.schemas import SIM_TRIALS, write_table
from phygrasp.tracking import log_parent_artifacts, log_parent_metrics
from phygrasp.workflow import job

smk = snakemake  # noqa: F821
with job(smk, "evaluate_scenarios") as run:
    p = smk.params
    out = run_scenarios(
        Path(p.work_dir),
        TrainedModels(
            Path(smk.input.model),
            Path(smk.input.vision[0]) if smk.input.vision else None,  # one folder, or none (official checkpoints)
            Path(smk.input.neutral),
        ),
        p.scenario,
        p.seed,
        p.n_variants,
        Path(smk.output.table[0]).with_suffix(""),
    )
    write_table(pa.concat_tables([out["trials"][m] for m in METHODS]), smk.output.trials, SIM_TRIALS)
    for path in out["table"]:
        run.log_artifact(path)
    log_parent_artifacts(out["table"])
    metrics = tracked_metrics(out["table_rows"], "table4_sim")
    log_parent_metrics(metrics)
    run.log_metrics({**out["counts"], **metrics})
