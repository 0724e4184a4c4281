from phygrasp.evaluation.force_table import force_test_set
from phygrasp.schemas import FORCE_GRASPS, FORCE_TEST, SPLITS, read_table, read_tables, write_table
from phygrasp.workflow import job

smk = snakemake  # noqa: F821
with job(smk, "make_force_test_set") as run:
    columns = ["instance_id", "object_id", "n_at_grip", "n_crushed_at_grip"]
    force = read_tables(smk.input.force, FORCE_GRASPS, columns=columns)
    p = smk.params
    test = force_test_set(force, read_table(smk.input.splits, SPLITS), p.max_per_object, p.seed, p.max_objects)
    write_table(test, smk.output[0], FORCE_TEST)
    heavy, fragile = (sum(test.column(c).to_pylist()) for c in ("heavy", "fragile"))
    run.log_metrics({"instances": test.num_rows, "heavy": heavy, "fragile": fragile})
