"""The data-scaling curve: PhyGrasp variants trained on nested fractions of the training set
(``BridgeData.with_train_fraction``) and scored on the same validation set, top-1 in the
simulator and SIM of the predicted maps. It is read to choose the dataset's size and the
training budget, so, like every comparison that drives a choice, it never reads the test set.

    scaling_points(trials, maps, truth, splits, n_train, split)  -> DataFrame (one row per variant, fraction)
    write_scaling(points, out_stem)                       -> [csv, md]
    plot_scaling(points, out_path)                        -> Path
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa

from phygrasp import metrics
from phygrasp.evaluation.tables import NAMES, rate

SETS = ("general", "hard")


def scaling_points(
    trials: dict[tuple[str, float], pa.Table],
    maps: dict[tuple[str, float], pa.Table],
    truth: pa.Table,
    splits: pd.DataFrame,
    n_train: int,
    split: str = "val",
) -> pd.DataFrame:
    """Rows (variant, fraction, n_train, general/hard top-1 rate, lo, hi, n, and the mean SIM on
    the ``split`` set and on its hard set) from SIM_TRIALS ``trials`` and PREDICTED_AFFORDANCE
    ``maps`` keyed on (variant, fraction); ``truth`` holds the ground-truth maps (instance_id,
    affordance). A trial or map of an instance outside the ``split`` set is an error: a table
    that drives a choice must not have read another split."""
    scored_set = splits[splits.split == split]
    sets = {"general": sorted(scored_set.instance_id), "hard": sorted(scored_set[scored_set.hard].instance_id)}
    allowed = set(sets["general"])
    for key, table in [*trials.items(), *maps.items()]:
        outside = set(table.column("instance_id").to_pylist()) - allowed
        if outside:
            raise ValueError(f"{key}: {len(outside)} instances outside the {split} set, e.g. {sorted(outside)[0]}")
    rows = []
    for (variant, fraction), t in sorted(trials.items()):
        row = {"variant": variant, "fraction": fraction, "n_train": int(np.ceil(fraction * n_train))}
        for name in SETS:
            r = rate(t, sets[name], 1)
            row.update({f"{name}_top1_{k}": r[k] for k in ("rate", "lo", "hi", "n")})
        scored = metrics.scored_maps(variant, maps[(variant, fraction)], truth).set_index("instance_id")
        row["sim"] = float(scored["sim"].mean())
        row["hard_sim"] = float(scored["sim"].reindex(sets["hard"]).mean())
        rows.append(row)
    return pd.DataFrame(rows)


def write_scaling(points: pd.DataFrame, out_stem: Path) -> list[Path]:
    """``out_stem``.csv (every number) and .md (one row per point)."""
    out_stem = Path(out_stem)
    out_stem.parent.mkdir(parents=True, exist_ok=True)
    csv = out_stem.with_suffix(".csv")
    points.to_csv(csv, index=False)
    lines = [
        "| Variant | Train fraction | Training instances | General top-1 [95% CI] | Hard top-1 [95% CI] | SIM |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for _, r in points.iterrows():
        cells = [f"{r[f'{s}_top1_rate']:.1f} [{r[f'{s}_top1_lo']:.1f}, {r[f'{s}_top1_hi']:.1f}]" for s in SETS]
        lines.append(
            f"| {NAMES.get(_method(r['variant']), r['variant'])} | {r['fraction']:g} | {r['n_train']} | {cells[0]} | {cells[1]} | {r['sim']:.4f} |"
        )
    md = out_stem.with_suffix(".md")
    md.write_text(
        "# Data-scaling curve: top-1 simulated success and SIM against training-set size\n\n"
        "Scored on the validation set (its objects unseen in training; the hard set the same rules' top share of it), "
        "the same simulator for every point; fractions are nested seeded subsets of the training instances.\n\n"
        + "\n".join(lines)
        + "\n"
    )
    return [csv, md]


def _method(variant: str) -> str:
    return "phygrasp" if variant == "full" else f"phygrasp_{variant}"


def plot_scaling(points: pd.DataFrame, out_path: Path) -> Path:
    """General and hard top-1 (with intervals) and SIM against training instances, log x."""
    from phygrasp.evaluation.figures import pyplot, save_figure

    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    for variant, group in points.groupby("variant", sort=False):
        group = group.sort_values("n_train")
        label = NAMES.get(_method(variant), variant)
        for ax, name in zip(axes[:2], SETS):
            y = group[f"{name}_top1_rate"].to_numpy()
            err = np.vstack([y - group[f"{name}_top1_lo"], group[f"{name}_top1_hi"] - y])
            ax.errorbar(group.n_train, y, yerr=err, marker="o", capsize=3, label=label)
        axes[2].plot(group.n_train, group.sim, marker="o", label=label)
    for ax, title in zip(axes, ("General top-1 (%)", "Hard top-1 (%)", "SIM of the affordance map")):
        ax.set_xscale("log")
        ax.set_xlabel("training instances")
        ax.set_title(title)
        ax.grid(alpha=0.3)
    axes[0].legend()
    return save_figure(fig, out_path, 120)
