"""More data or more epochs, at one training budget? The full bridge network retrained on nested
seeded fractions of a finished run's training set (``BridgeData.with_train_fraction``, as the
scaling curve), each for ``round(epochs / fraction)`` epochs, so every row spends about the same
instance-epochs (the same training CPU); its maps scored on the run's whole validation set (SIM,
AUC-Judd, ``phygrasp.metrics``): it informs a default (the data size and the epochs), so it never
reads the test set. If the larger fractions score higher, extra training instances
buy more than the same compute spent on extra epochs.

    .venv/bin/python bench/bench_data_vs_epochs.py [--results results] [--fractions 0.25 0.5 1]
        [--epochs 40] [--seed 0] [--out FILE.json]

Needs the run's features, labels, splits and clouds (a finished `bash scripts/reproduce.sh`);
the network settings are config.yaml's. About 140 CPU-s per row on the default run.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--results", type=Path, default=Path("results"))
    ap.add_argument("--fractions", type=float, nargs="+", default=[0.25, 0.5, 1.0])
    ap.add_argument("--epochs", type=int, default=None, help="epochs of the whole set (default: config.yaml's)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()

    import torch

    from phygrasp import config
    from phygrasp.metrics import affordance_metrics_batch
    from phygrasp.network import train_bridge
    from phygrasp.network.data import DeviceInputs, load_bridge_data
    from phygrasp.network.inference import load_model, predict_points
    from phygrasp.network.train import DEFAULTS

    cfg = config.load(Path(__file__).resolve().parents[1] / "config.yaml")
    net = {k: cfg["network"][k] for k in DEFAULTS}  # the training keys, as train_bridge takes them
    epochs = args.epochs or net["epochs"]
    r = args.results

    def shards(pattern):
        return sorted(r.glob(pattern))

    data = load_bridge_data(
        shards("features/vision/shard-*.parquet"),
        shards("features/language/shard-*.parquet"),
        shards("grasps/shard-*.parquet"),
        r / "splits" / "splits.parquet",
        shards("clouds/shard-*.parquet"),
        r / "features" / "language" / "neutral.parquet",
    )
    val = data.indices("val")
    torch.set_num_threads(net["threads"])
    rows = []
    for fraction in args.fractions:
        subset = data.with_train_fraction(fraction, args.seed)
        n_epochs = max(1, round(epochs / fraction))
        with tempfile.TemporaryDirectory() as tmp:
            cpu = time.process_time()
            train_bridge("full", subset, {**net, "epochs": n_epochs}, args.seed, Path(tmp), device="cpu")
            cpu = time.process_time() - cpu
            model, _ = load_model(Path(tmp))
        inputs = DeviceInputs(subset, "full", torch.device("cpu"))
        with torch.no_grad():
            maps = [
                a.double().numpy()
                for _, a, _ in predict_points(model, inputs, val, net["eval_batch_size"], embeddings=False)
            ]
        scores = affordance_metrics_batch(np.concatenate(maps), data.affordance[val])
        n_train = len(subset.indices("train"))
        rows.append(
            {
                "fraction": fraction,
                "train_instances": n_train,
                "epochs": n_epochs,
                "instance_epochs": n_train * n_epochs,
                "train_cpu_s": round(cpu, 1),
                "val_sim": round(float(np.nanmean(scores["sim"])), 4),
                "val_auc_judd": round(float(np.nanmean(scores["auc_judd"])), 4),
            }
        )
        print(json.dumps(rows[-1]), flush=True)
    print("\n| train instances | epochs | instance-epochs | training CPU s | val SIM | val AUC-Judd |")
    print("|---:|---:|---:|---:|---:|---:|")
    for row in rows:
        print(
            f"| {row['train_instances']:,} | {row['epochs']} | {row['instance_epochs']:,} | {row['train_cpu_s']:.0f} "
            f"| {row['val_sim']:.4f} | {row['val_auc_judd']:.4f} |"
        )
    if args.out:
        args.out.write_text(json.dumps({"seed": args.seed, "val_instances": len(val), "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
