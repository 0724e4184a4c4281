from phygrasp.gripper import Gripper
from phygrasp.network import predict_pairs
from phygrasp.network.counterfactual import counterfactual_data
from phygrasp.network.data import load_bridge_data
from phygrasp.schemas import PREDICTED_AFFORDANCE, PREDICTIONS, write_table
from phygrasp.workflow import job

smk = snakemake  # noqa: F821
with job(smk, "predict_grasps") as run:
    i = smk.input
    data = load_bridge_data(i.vision, i.language, i.grasps, i.splits, i.clouds, i.neutral)
    if smk.params.text != "own":  # the test instances with a sibling, fed its text or the neutral one
        data = counterfactual_data(data, smk.params.text, smk.params.seed)
    pairs, maps = predict_pairs(
        i.model,
        data,
        smk.params.split,
        smk.params.inference,
        Gripper.from_config(smk.params.gripper),
        device=smk.params.device,
    )
    write_table(pairs, smk.output.pairs, PREDICTIONS)
    write_table(maps, smk.output.maps, PREDICTED_AFFORDANCE)
    run.log_metrics({"instances": maps.num_rows, "pairs": pairs.num_rows})
