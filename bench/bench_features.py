"""Throughput of feature extraction: vision objects/s, language instances/s, peak RSS.

    .venv/bin/python bench/bench_features.py [--objects 32] [--instances 64] [--part vision|language|both]
        [--extract-batch-size 16] [--batch-size 16]

Vision uses default-architecture PointNeXt-S models (random weights: throughput does not depend on
them) on toy two-part clouds of 2048 points; language uses the bundled SmolLM2-135M-Instruct at the
default layer. Each part runs in its own process so peak RSS is per part.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def bench_vision(n_objects: int, extract_batch_size: int, threads: int) -> dict:
    from phygrasp.features import vision
    from phygrasp.features.toyshapes import make_objects

    clouds, labels = make_objects(-(-n_objects // 4), seed=0, n_points=2048)
    clouds = clouds.slice(0, n_objects)
    labels = labels.iloc[:n_objects].assign(split="train")
    cfg = {"epochs": 0, "threads": threads, "extract_batch_size": extract_batch_size}
    with tempfile.TemporaryDirectory() as tmp:
        vision.pretrain_vision(clouds, labels, cfg, seed=0, out_dir=Path(tmp))  # epochs 0: random init
        vision.extract_vision(clouds.slice(0, 2), Path(tmp), cfg)  # warm-up
        t0 = time.perf_counter()
        g, loc, _ = vision.extract_vision(clouds, Path(tmp), cfg)
        dt = time.perf_counter() - t0
    return {
        "part": "vision",
        "objects": n_objects,
        "seconds": dt,
        "objects_per_s": n_objects / dt,
        "extract_batch_size": extract_batch_size,
        "global_dim": g.shape[1],
        "local_shape": list(loc.shape[1:]),
        "threads": threads,
        "peak_rss_mb": _rss_mb(),
    }


def bench_language(n_instances: int, batch_size: int, threads: int) -> dict:
    import torch

    from phygrasp.features import language
    from phygrasp.language.llm import load_causal_lm

    torch.set_num_threads(threads)
    t0 = time.perf_counter()
    model, tok, name = load_causal_lm(None)
    load_s = time.perf_counter() - t0
    materials = ["steel", "oak wood", "rubber", "glass", "ceramic", "aluminium", "plastic", "paper"]
    texts = [
        f"A {materials[i % 8]} mug with a {materials[(i * 3) % 8]} handle. The handle is the lightest part and has the "
        f"highest friction; the body is fragile. Prefer to grasp the handle{' gently' * (i % 3)}."
        for i in range(n_instances)
    ]
    layer = language.default_layer(model)
    language.extract_language(texts[:2], model, tok, layer, 2)  # warm-up
    t0 = time.perf_counter()
    feats = language.extract_language(texts, model, tok, layer, batch_size)
    dt = time.perf_counter() - t0
    return {
        "part": "language",
        "model": name,
        "layer": layer,
        "dim": feats.shape[1],
        "instances": n_instances,
        "batch_size": batch_size,
        "load_s": load_s,
        "seconds": dt,
        "instances_per_s": n_instances / dt,
        "threads": threads,
        "peak_rss_mb": _rss_mb(),
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--objects", type=int, default=32)
    ap.add_argument("--instances", type=int, default=64)
    ap.add_argument("--batch-size", type=int, default=16, help="language: texts per forward pass")
    ap.add_argument("--extract-batch-size", type=int, default=16, help="vision: point subsets per forward pass")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--part", choices=["vision", "language", "both"], default="both")
    args = ap.parse_args()
    if args.part == "both":
        for part in ("vision", "language"):
            subprocess.run([sys.executable, __file__, *sys.argv[1:], "--part", part], check=True)  # last --part wins
        return
    if args.part == "vision":
        res = bench_vision(args.objects, args.extract_batch_size, args.threads)
    else:
        res = bench_language(args.instances, args.batch_size, args.threads)
    print(json.dumps(res))


if __name__ == "__main__":
    main()
