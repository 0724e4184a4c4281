"""The ``phygrasp`` command. ``phygrasp predict OBJECT --text "..."``: ranked grasp pairs and an
affordance-map PNG from the workflow's trained encoders and bridge network."""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
from pathlib import Path


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="phygrasp", description="PhyGrasp reproduction tools")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser(
        "predict",
        help="grasp pairs for a mesh or point cloud and an instruction",
        description="Top-k grasp pairs (JSON) and the predicted affordance map (PNG) for one object and sentence.",
    )
    p.add_argument(
        "object",
        type=Path,
        help="mesh or point cloud: OBJ, PLY (faces optional), STL, OFF or GLB; a multi-part file's geometries are merged",
    )
    p.add_argument("--text", required=True, help='the instruction, e.g. "the body is ripe and fragile, grasp the stem"')
    p.add_argument(
        "--results", type=Path, default=Path("results"), help="the workflow's results folder (default: results)"
    )
    p.add_argument("--variant", default="full", help="bridge-network variant under RESULTS/models (default: full)")
    p.add_argument(
        "--out",
        type=Path,
        default=Path("predict"),
        help="output folder for grasps.json and affordance.png (default: predict)",
    )
    p.add_argument(
        "--units",
        choices=("m", "cm", "mm", "auto"),
        default="auto",
        help="file units; auto = mm when the bounding-box diagonal exceeds 5, else m",
    )
    p.add_argument(
        "--up",
        choices=("z", "y", "auto"),
        default="auto",
        help="the file's up axis; auto = y for glTF / GLB (y-up by specification), else z",
    )
    p.add_argument(
        "--size",
        type=float,
        help="the object's real largest extent in metres: rescale the file to it (overrides --units)",
    )
    p.add_argument(
        "--category",
        help="the object's category (a features.vision.seg_category_ids key, e.g. mug): required by a "
        "part segmenter (seg_model pointnext_s_partseg), whose decoder is conditioned on it; unused otherwise",
    )
    p.add_argument(
        "--config",
        type=Path,
        help="workflow config.yaml: gripper, inference, features.vision and features.language are taken from it",
    )
    p.add_argument(
        "--language-model", help="local LM the features were made with (default: the config's, else bundled SmolLM2)"
    )
    p.add_argument(
        "--checkpoint",
        choices=("best", "last"),
        help="bridge checkpoint (default: the config's inference.checkpoint, best)",
    )
    p.add_argument("--top-k", type=int, help="pairs to return (default: the config's inference.top_k, 5)")
    p.add_argument("--n-points", type=int, help="cloud size (default: that of RESULTS/clouds, else 2048)")
    p.add_argument(
        "--seed", type=int, help="seed of the point sampling and pass splits (default: the config's seed, 0)"
    )
    p.add_argument("--threads", type=int, default=2, help="torch CPU threads (default: 2)")
    p.add_argument("--device", default="cpu", help="bridge-network device: cpu, cuda or auto (default: cpu)")
    p.add_argument("-v", "--verbose", action="store_true")
    return parser


def _predict(args: argparse.Namespace) -> int:
    os.environ["HF_HUB_OFFLINE"] = "1"
    import torch

    from phygrasp.gripper import Gripper
    from phygrasp.predict import predict, write_prediction

    cfg = {}
    if args.config:
        from phygrasp.config import load

        cfg = load(args.config)
    features = cfg.get("features", {})
    inference = dict(cfg.get("inference", {}))
    inference.update({k: v for k, v in (("checkpoint", args.checkpoint), ("top_k", args.top_k)) if v is not None})
    inference["threads"] = args.threads
    vision = {**features.get("vision", {}), "threads": args.threads}
    language = features.get("language", {})
    torch.set_num_threads(args.threads)
    result = predict(
        args.object,
        args.text,
        args.results,
        args.variant,
        args.units,
        args.up,
        args.size,
        args.n_points,
        Gripper.from_config(cfg.get("gripper", {})),
        inference,
        vision,
        args.language_model or language.get("model_path"),
        language.get("layer"),
        args.seed if args.seed is not None else int(cfg.get("seed", 0)),
        args.device,
        args.category,
    )
    json_path, png_path = write_prediction(result, args.out)
    for key, assumed in result["assumed"].items():
        print(f"assumed {key}: {assumed}")
    for pair in result["pairs"]:
        print(
            f"#{pair['rank'] + 1}  score {pair['score']:.3f}  width {pair['width'] * 1000:.1f} mm  "
            f"force {pair['grip_force']:.1f} N{'' if result['force_head'] else ' (fixed)'}  "
            f"p1 {json.dumps([round(x, 4) for x in pair['p1']])}  p2 {json.dumps([round(x, 4) for x in pair['p2']])}"
        )
    print(f"wrote {json_path} and {png_path}")
    return 0 if result["pairs"] else 1


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``phygrasp`` console script."""
    parser = _parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING, format="%(levelname)s %(name)s: %(message)s"
    )
    try:
        return {"predict": _predict}[args.command](args)
    except (FileNotFoundError, ValueError) as exc:  # missing artefacts, mismatched models, bad input files
        print(f"phygrasp {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
