import pyarrow as pa

from phygrasp.baselines.vgn.tsdf import build_object_tsdfs, write_tsdfs
from phygrasp.schemas import REJECTS, write_table
from phygrasp.workflow import job, objects_input

smk = snakemake  # noqa: F821
with job(smk, "build_tsdf") as run:
    ids, volumes, rejects = build_object_tsdfs(*objects_input(smk.input), smk.params.tsdf)
    write_tsdfs(smk.output.tsdf, ids, volumes)
    write_table(pa.Table.from_pylist(rejects, schema=REJECTS), smk.output.rejects, REJECTS)
    run.log_metrics({"objects": len(ids), "rejects": len(rejects)})
