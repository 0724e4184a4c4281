from phygrasp.baselines.vgn.predict import predict_objects
from phygrasp.baselines.vgn.tsdf import read_tsdfs
from phygrasp.evaluation import evaluation_ids
from phygrasp.gripper import Gripper
from phygrasp.schemas import (
    CLOUDS,
    INSTANCES,
    PREDICTED_AFFORDANCE,
    RANKED_PAIRS,
    SPLITS,
    VGN_TSDF,
    read_table,
    read_tables,
    write_table,
)
from phygrasp.workflow import job, objects_input

smk = snakemake  # noqa: F821
with job(smk, "predict_vgn") as run:
    test = evaluation_ids(read_table(smk.input.splits, SPLITS), None, smk.params.seed)
    pairs, maps = predict_objects(
        smk.input.model,
        read_tsdfs(read_table(smk.input.tsdf, VGN_TSDF)),
        *objects_input(smk.input),
        read_table(smk.input.clouds, CLOUDS),
        read_tables([smk.input.instances], INSTANCES, keep_ids=test),
        Gripper.from_config(smk.params.gripper),
        smk.params.predict,
    )
    write_table(pairs, smk.output.pairs, RANKED_PAIRS)
    write_table(maps, smk.output.maps, PREDICTED_AFFORDANCE)
    run.log_metrics({"pairs": pairs.num_rows, "instances": maps.num_rows})
