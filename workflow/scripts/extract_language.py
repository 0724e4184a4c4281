from phygrasp.features.language import feature_sets_from_path, feature_texts, parse_choice, write_language_features
from phygrasp.schemas import FORCE_GRASPS, GRASPS, LANGUAGE, SPLITS, read_table, read_tables
from phygrasp.workflow import job

smk = snakemake  # noqa: F821
with job(smk, "extract_language") as run:
    p = smk.params.language
    if "kept" in smk.input.keys():  # the challenge set: only the twins it scores are ever read
        labelled = read_table(smk.input.kept, SPLITS, ["instance_id"]).column("instance_id")
    else:
        labelled = read_table(smk.input.labelled, GRASPS, ["instance_id"]).column("instance_id")
    if "force" in smk.input.keys():  # the force-labelled instances that the fixed-force ones leave out
        fixed = set(labelled.to_pylist())
        force = read_table(smk.input.force, FORCE_GRASPS, ["instance_id"]).column("instance_id").to_pylist()
        labelled = [i for i in force if i not in fixed]
    table = read_tables([smk.input.summaries], LANGUAGE, keep_ids=labelled)
    texts = feature_texts(table.column("summary").to_pylist(), table.column("paragraph").to_pylist())
    wanted = [(p["layer"], p["pooling"]), *(parse_choice(c) for c in smk.params.choices)]
    sets = feature_sets_from_path(texts, p["model_path"], wanted, p["batch_size"])
    ids = table.column("instance_id").to_pylist()
    for path, (features, info) in zip([smk.output.features, *smk.output.choices], sets, strict=True):
        write_language_features(path, ids, features, info["model"], info["layer"], info["pooling"])
    features, info = sets[0]
    run.log_metrics({"instances": len(texts), "dim": features.shape[1] if len(texts) else 0, "layer": info["layer"]})
