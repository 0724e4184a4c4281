import json
from pathlib import Path

import pyarrow.parquet as pq

from phygrasp.evaluation.summary import write_summary
from phygrasp.language.judge import degenerate_note
from phygrasp.schemas import SPLITS, read_table
from phygrasp.tracking import git_commit, log_parent_artifacts
from phygrasp.workflow import job

smk = snakemake  # noqa: F821
with job(smk, "summarise_results") as run:
    splits = read_table(smk.input.splits, SPLITS).to_pandas()
    test = splits[splits.split == "test"]
    sizes = {
        "objects": pq.read_metadata(smk.input.objects).num_rows,
        "instances": sum(pq.read_metadata(p).num_rows for p in smk.input.instances),
        "labelled instances": len(splits),
        "test instances": len(test),
        "test objects": test.object_id.nunique(),
        # 0 with the object split: the test objects are unseen; the instance split shares nearly all
        "test objects with training instances": len(
            set(test.object_id) & set(splits.object_id[splits.split == "train"])
        ),
        "hard-set instances": int(test.hard.sum()),
    }
    tables = {Path(p).stem: Path(p) for p in smk.input.tables}
    provenance = f"seed {smk.params.seed}, {smk.params.shards} shards, code at commit {git_commit(Path(smk.scriptdir))[:10]} when summarised"
    models = {Path(d).name: json.loads((Path(d) / "metrics.json").read_text()) for d in smk.input.models}
    judged = degenerate_note(test.judge_answer.tolist(), ",".join(sorted(set(test.judge_backend))))
    path = write_summary(tables, sizes, smk.output[0], provenance, models, [judged] if judged else None)
    log_parent_artifacts([path])
    run.log_metrics({k.replace(" ", "_"): v for k, v in sizes.items()})
