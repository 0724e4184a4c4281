from phygrasp.evaluation.force_learned import learned_force_pairs
from phygrasp.gripper import Gripper
from phygrasp.network.force_head import load_force_data
from phygrasp.schemas import FORCE_INTERVALS, FORCE_TEST, FORCED_PAIRS, read_table, read_tables, write_table
from phygrasp.workflow import job

smk = snakemake  # noqa: F821
with job(smk, "rank_force_learned") as run:
    i, p = smk.input, smk.params
    data = load_force_data(i.vision, i.language, i.force, i.splits, i.clouds, i.neutral)
    methods = learned_force_pairs(
        i.model,
        i.head,
        data.bridge,
        read_table(i.test, FORCE_TEST).column("instance_id").to_pylist(),
        read_tables(i.shared, FORCED_PAIRS),
        read_tables(i.intervals, FORCE_INTERVALS),
        p.inference,
        Gripper.from_config(p.gripper),
        smk.wildcards.variant,
        device=p.device,
    )
    for kind, path in zip(p.kinds, smk.output.pairs, strict=True):
        write_table(methods[f"{smk.wildcards.variant}_{kind}"], path, FORCED_PAIRS)
    run.log_metrics({f"pairs.{m}": t.num_rows for m, t in methods.items()})
