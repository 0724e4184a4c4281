from pathlib import Path

from phygrasp.evaluation.force_learned import OWN_PAIR, learned_force_methods
from phygrasp.evaluation.force_table import force_table
from phygrasp.evaluation.methods import read_method_trials
from phygrasp.evaluation.tables import write_table
from phygrasp.schemas import FORCE_INTERVALS, FORCE_TEST, read_table, read_tables
from phygrasp.tracking import log_parent_artifacts
from phygrasp.workflow import job

smk = snakemake  # noqa: F821
with job(smk, "make_force_table") as run:
    test = read_table(smk.input.test, FORCE_TEST)
    shared = read_tables(smk.input.intervals, FORCE_INTERVALS)  # of the pair the shared-pair rows grasp by
    intervals = {m: shared for m in smk.params.shared_pair}
    for variant in smk.params.variants:  # its own pair (intervals/<variant>/shard-*): its fixed and force rows
        table = read_tables([p for p in smk.input.own_intervals if Path(p).parent.name == variant], FORCE_INTERVALS)
        intervals |= dict.fromkeys(learned_force_methods([variant], OWN_PAIR), table)
    ours = force_table(read_method_trials(smk.input.trials, smk.params.methods), intervals, test)
    heavy, fragile = (sum(test.column(c).to_pylist()) for c in ("heavy", "fragile"))
    note = (
        f"{test.num_rows:,} force-labelled instances of the unseen test objects; heavy: {heavy:,} (the grip force "
        f"holds none of their candidates), fragile: {fragile:,} (some candidate holds only below it)."
    )
    paths = write_table(ours, None, smk.output.table[0].removesuffix(".csv"), smk.params.title, "force", [note])
    log_parent_artifacts(paths)
    run.log_metrics({"instances": test.num_rows, "heavy": heavy, "fragile": fragile})
