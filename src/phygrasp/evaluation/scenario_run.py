"""Table IV-sim: the paper's real-world scenarios (``scenarios.py``) run end to end in simulation.

For ``n_variants`` generated banana, hammer and pill bottle objects, each in its normal and its
challenging condition with the matching sentence:

1. objects read with the objects stage's reader, clouds sampled as the grasps stage does
   (``grasps.n_points``: the cloud size the networks were trained on);
2. ``analytical`` (upper bound): the analytical labeller's positives in seeded random order;
   ``physics_blind``: the labeller on the shape-only copy; ``contact_graspnet``: the pretrained
   network on a rendered depth view (per object, shared by its two conditions);
3. ``phygrasp``: the trained full bridge network on the workflow's PointNeXt features of the
   scenario cloud and the LM feature of the instance's sentence (same model and layer as the
   training features), through the same functions as ``phygrasp predict``;
4. every method's top-k pairs simulated in PyBullet; top-k success per scenario object and
   condition with Wilson intervals -> ``table4_sim.{csv,md,tex}``.

An instance a method gives no pair for (e.g. the labeller rejects it) counts as a failure.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np
import pyarrow as pa

from phygrasp.baselines import analytical, contact_graspnet
from phygrasp.evaluation import methods, paper, scenarios, tables
from phygrasp.gripper import Gripper
from phygrasp.network.checkpoint import TrainedModels
from phygrasp.schemas import PREDICTIONS

log = logging.getLogger(__name__)

METHODS = ("analytical", "physics_blind", "contact_graspnet", "phygrasp")  # table row order


def phygrasp_predictions(
    instances: pa.Table,
    texts: dict[str, str],
    clouds: pa.Table,
    categories: dict[str, str],
    trained: TrainedModels,
    params: dict,
    seed: int,
) -> pa.Table:
    """PREDICTIONS of the trained full bridge network (``trained``) for every scenario instance with its sentence.
    ``categories`` (object_id -> category) conditions a part segmenter, whose
    ``features.vision.seg_category_ids`` must then map banana, hammer and pill_bottle."""
    import torch

    from phygrasp.features.language import extract_language, language_setup
    from phygrasp.features.vision import clouds_arrays, extract_vision
    from phygrasp.network.checkpoint import read_meta
    from phygrasp.network.data import bridge_inputs
    from phygrasp.network.inference import predict_pairs

    dims = read_meta(trained.model / f"{params['inference']['checkpoint']}.safetensors")["dims"]
    global_feat, local_feat, object_ids = extract_vision(
        clouds, trained.vision, params["features"]["vision"], seed, categories=categories
    )
    _, xyz, normals, _ = clouds_arrays(clouds)
    row = {oid: k for k, oid in enumerate(object_ids)}
    iids = instances.column("instance_id").to_pylist()
    lang_cfg = params["features"]["language"]
    with torch.inference_mode():
        lm, tokenizer, layer, pooling = language_setup(trained.language, lang_cfg["model_path"], lang_cfg["layer"])
        lang = extract_language([texts[i] for i in iids], lm, tokenizer, layer, lang_cfg["batch_size"], pooling)
    del lm, tokenizer
    got = {"d_language": lang.shape[1], "d_global": global_feat.shape[1], "d_local": local_feat.shape[2]}
    if got != dims:
        raise ValueError(f"scenario feature sizes {got} do not match the bridge network's {dims}")

    gripper = Gripper.from_config(params["gripper"])
    out = []
    for k, (iid, oid) in enumerate(zip(iids, instances.column("object_id").to_pylist())):
        o = row[oid]
        data = bridge_inputs(xyz[o], normals[o], global_feat[o], local_feat[o], lang[k], None)
        pairs, _ = predict_pairs(trained.model, data, None, params["inference"], gripper, params["device"])
        out.append(pairs.set_column(0, "instance_id", pa.array([iid] * pairs.num_rows, pa.string())))
    return pa.concat_tables(out).cast(PREDICTIONS) if out else PREDICTIONS.empty_table()


def run_scenarios(
    work_dir: Path, trained: TrainedModels, params: dict, seed: int, n_variants: int, table_stem: Path
) -> dict:
    """Generate, label, rank and simulate the scenarios under ``work_dir`` (objects, meshes, hull
    cache) with the ``trained`` full model; write Table IV-sim to ``table_stem``.{csv,md,tex}.

    ``params``: ``phygrasp.config.stage_params(config)["scenarios"]``. Returns ``trials`` (method ->
    SIM_TRIALS), ``labels`` (instance_id -> (banana | hammer | bottle, normal | challenging)),
    ``table`` (the written paths) and ``counts`` (instances, pairs per method, rejects, Contact-GraspNet failures, seconds per phase)."""
    from phygrasp.grasps import label_instances, sample_clouds
    from phygrasp.objects.catalog import build_objects

    seconds: dict[str, float] = {}
    clock = [time.perf_counter()]

    def lap(phase: str) -> None:
        now = time.perf_counter()
        seconds[f"seconds_{phase}"], clock[0] = now - clock[0], now

    work_dir = Path(work_dir)
    objects_dir = work_dir / "objects"
    ids = scenarios.scenario_objects(work_dir / "raw", seed, n_variants)
    # generated folders are in metres ("unit": "m"): no real-size scaling applies
    objects, obj_rejects = build_objects(work_dir / "raw", ids, objects_dir, "meshes", {}, 1.0, "synthetic")
    instances, texts = scenarios.scenario_instances(objects, params["force_base"])
    labels = scenarios.scenario_labels(instances)
    lap("objects")
    log.info(
        "%d scenario objects (%d rejected), %d instances", objects.num_rows, obj_rejects.num_rows, instances.num_rows
    )

    gripper = Gripper.from_config(params["gripper"])
    clouds = sample_clouds(objects, objects_dir, params["n_points"], seed)
    grasps, label_rejects, _ = label_instances(instances, objects, objects_dir, clouds, gripper, params["label"], seed)
    lap("analytical")
    blind, blind_rejects, _ = analytical.physics_blind(
        instances, objects, objects_dir, clouds, gripper, params["label"], seed
    )
    lap("physics_blind")
    cgn, cgn_info = contact_graspnet.rank_instances(
        instances, objects, objects_dir, gripper, seed, params["contact_graspnet"]
    )
    lap("contact_graspnet")
    categories = dict(zip(objects.column("object_id").to_pylist(), objects.column("category").to_pylist()))
    predictions = phygrasp_predictions(instances, texts, clouds, categories, trained, params, seed)
    lap("phygrasp")
    pairs = {
        "analytical": analytical.analytical(grasps, seed),
        "physics_blind": blind,
        "contact_graspnet": cgn,
        "phygrasp": methods.from_predictions(predictions),
    }

    trials = {}
    for method in METHODS:
        trials[method] = methods.evaluate(
            pairs[method],
            method,
            instances,
            objects,
            objects_dir,
            gripper,
            params["simulation"],
            work_dir / "hulls",
            params["top_k"],
            stop_after_success=params["stop_after_success"],
        )
        log.info(
            "%s: %d pairs, %d trials, %d successes",
            method,
            pairs[method].num_rows,
            trials[method].num_rows,
            int(np.sum(trials[method].column("success").to_numpy())),
        )
    lap("simulate")
    ours = tables.scenario_table(trials, labels, list(METHODS), params["top_k"])
    written = tables.write_table(
        ours,
        paper.paper_scenario_table(),
        table_stem,
        f"Table IV-sim: the paper's real-world scenarios in simulation (top-{params['top_k']}, "
        f"{n_variants} variants per object)",
        "scenario",
    )
    counts = {
        "objects": objects.num_rows,
        "object_rejects": obj_rejects.num_rows,
        "instances": instances.num_rows,
        "analytical_rejects": label_rejects.num_rows,
        "physics_blind_rejects": blind_rejects.num_rows,
        "contact_graspnet_failed_objects": sum("error" in v for v in cgn_info.values()),
        **{f"{m}_pairs": pairs[m].num_rows for m in METHODS},
        **seconds,
    }
    log.info("seconds per phase: %s", {k: round(v, 1) for k, v in seconds.items()})
    return {"trials": trials, "labels": labels, "table": written, "counts": counts, "table_rows": ours}
