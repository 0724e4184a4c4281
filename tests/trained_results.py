"""A results folder with tiny but real trained models, for tests of the stages that use them."""

from __future__ import annotations

from pathlib import Path

import numpy as np

VISION = {"epochs": 1, "seg_width": 16, "cls_width": 16, "points_per_pass": 256, "batch_size": 8, "threads": 2}


def make_trained_results(root: Path, layer: int) -> Path:
    """``root`` with a 1-epoch PointNeXt pair (``features/vision_model``), a 1-epoch full bridge
    network (``models/full``, synthetic data with the real feature sizes), a 1-epoch force head on it
    (``models/force/full``) and language-feature
    metadata naming the bundled LM at ``layer`` (``features/language/neutral.parquet``)."""
    import torch

    from phygrasp.features.language import NEUTRAL_SENTENCE, write_language_features
    from phygrasp.features.toyshapes import make_objects
    from phygrasp.features.vision import pretrain_vision
    from phygrasp.language.llm import bundled_model_path
    from phygrasp.network.data import BridgeData
    from phygrasp.network.force_head import ForceData, train_force_head
    from phygrasp.network.synthetic import make_tables
    from phygrasp.network.train import train_bridge

    torch.set_num_threads(2)
    clouds, labels = make_objects(2, seed=0, n_points=512, test_fraction=0.0)
    pretrain_vision(clouds, labels, VISION, 0, root / "features" / "vision_model")
    d_language = 576  # SmolLM2-135M hidden size
    t = make_tables(n_objects=6, configs=2, n_points=256, d_global=16 * 16, d_language=d_language, d_local=16)
    data = BridgeData.from_tables(
        t["vision"], t["language"], t["grasps"], t["splits"], t["clouds"], neutral_feature=t["neutral"]
    )
    net_cfg = {"epochs": 1, "batch_size": 8, "hidden": 32, "code": 16, "fused": 16, "local_width": 16, "embedding": 8}
    train_bridge("full", data, net_cfg, 0, root / "models" / "full", device="cpu")
    every = np.ones(len(data.pos_pairs))  # each positive held from 5 N to 60 N
    head = {"epochs": 1, "batch_size": 8, "pairs_per_instance": 4, "hidden": 16}
    train_force_head(
        root / "models" / "full",
        ForceData(data, 5 * every, 60 * every),
        head,
        1.2,
        0,
        root / "models" / "force" / "full",
        device="cpu",
    )
    (root / "features" / "language").mkdir(parents=True)
    write_language_features(
        root / "features" / "language" / "neutral.parquet",
        [NEUTRAL_SENTENCE],
        np.zeros((1, d_language), np.float32),
        bundled_model_path().name,
        layer,
    )
    return root
