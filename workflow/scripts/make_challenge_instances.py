from phygrasp.evaluation import object_subset
from phygrasp.materials import load_materials
from phygrasp.materials.challenge import challenge_instances
from phygrasp.schemas import INSTANCES, OBJECTS, SPLITS, read_table, read_tables, write_table
from phygrasp.workflow import job

smk = snakemake  # noqa: F821
with job(smk, "make_challenge_instances") as run:
    p = smk.params
    # the test objects (no learner saw them), or a seeded subset of them
    splits = read_table(smk.input.splits, SPLITS, ["object_id", "split"]).to_pandas()
    test_objects = sorted(object_subset(splits.object_id[splits.split == "test"], p.max_objects, p.seed))
    objects = read_tables([smk.input.objects], OBJECTS, keep_ids=test_objects)
    instances = challenge_instances(
        objects, load_materials(p.table, p.names), p.twins_per_object, p.grip_force, p.seed, p.force_base
    )
    write_table(instances, smk.output[0], INSTANCES)
    run.log_metrics({"objects": objects.num_rows, "instances": instances.num_rows})
