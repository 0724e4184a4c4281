"""Figures of the evaluation: ground-truth vs predicted affordance maps (the paper's Fig. 6) and
the success rates of Tables I and III as a bar chart with their Wilson intervals.

    figure_instances(splits, n, seed)                                           -> instance ids
    render_affordance_comparison(grasps, clouds, maps, instance_ids, out_path) -> Path
    plot_success_rates(table_csvs, out_path)                                    -> Path
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa

from phygrasp.evaluation.paper import COLUMNS, PAPER_ROW
from phygrasp.grasps.figures import draw_cloud
from phygrasp.grasps.labels import cloud_arrays
from phygrasp.rng import rng_for


def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, out_path: Path, dpi: int) -> Path:
    import matplotlib.pyplot as plt

    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_path, dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return out_path


def figure_instances(splits: pa.Table, n: int, seed: int) -> list[str]:
    """``n`` test instances to draw: hard-set ones first, each group a seeded random choice."""
    df = splits.select(["instance_id", "split", "hard"]).to_pandas()
    test = df[df.split == "test"].sort_values("instance_id")
    rng = rng_for(seed, "figures", "affordance_comparison")
    chosen: list[str] = []
    for group in (test[test.hard], test[~test.hard]):
        ids = group.instance_id.to_numpy()
        take = min(n - len(chosen), len(ids))
        chosen += sorted(rng.choice(ids, size=take, replace=False).tolist()) if take > 0 else []
    return chosen


def render_affordance_comparison(
    grasps: pa.Table, clouds: pa.Table, maps: dict[str, pa.Table], instance_ids, out_path: Path
) -> Path:
    """One PNG: a row per instance of ``instance_ids``, the analytical ground-truth map first, then
    each method's predicted map (``maps``: name -> PREDICTED_AFFORDANCE table), same colour scale.
    Instances missing from the ground truth are skipped; a method without the instance gets an
    empty panel."""
    plt = pyplot()
    gt_ids = grasps.column("instance_id").to_pylist()
    ids = [i for i in instance_ids if i in set(gt_ids)]
    if not ids:
        raise ValueError("none of the requested instances has ground-truth labels")
    cloud_of = cloud_arrays(clouds)
    by_method = {
        name: dict(zip(t.column("instance_id").to_pylist(), t.column("affordance").to_pylist()))
        for name, t in maps.items()
    }
    columns = ["Ground truth (analytical)", *maps]
    fig = plt.figure(figsize=(3.2 * len(columns), 3.0 * len(ids)))
    for row, iid in enumerate(ids):
        gt = grasps.slice(gt_ids.index(iid), 1).select(["object_id", "affordance"]).to_pylist()[0]
        xyz = cloud_of[gt["object_id"]][0]
        values = [gt["affordance"], *(by_method[m].get(iid) for m in maps)]
        for col, (name, value) in enumerate(zip(columns, values)):
            ax = fig.add_subplot(len(ids), len(columns), row * len(columns) + col + 1, projection="3d")
            if value is not None:
                draw_cloud(ax, xyz, np.asarray(value, dtype=np.float64))
            ax.set_title(f"{name}\n{iid}" if col == 0 else name, fontsize=7)
    return save_figure(fig, out_path, 100)


def success_bars(table_csvs: list[Path]) -> pd.DataFrame:
    """Long table of the bars: one row per method (first table it appears in) and column of
    Tables I/III, with our rate, Wilson lo/hi and the paper's rate for it (NaN where none)."""
    df = pd.concat([pd.read_csv(p) for p in table_csvs], ignore_index=True)
    ours = df[df.source == "ours"].drop_duplicates("method")
    paper = df[df.source == "paper"].drop_duplicates("method").set_index("method")
    rows = []
    for _, row in ours.iterrows():
        ref = PAPER_ROW.get(row["method"], row["method"])
        for subset, k in COLUMNS:
            key = f"{subset}_top{k}"
            rows.append(
                {
                    "method": row["method"],
                    "column": key,
                    "rate": row[f"{key}_rate"],
                    "lo": row[f"{key}_lo"],
                    "hi": row[f"{key}_hi"],
                    "paper": paper.loc[ref, f"{key}_rate"] if ref in paper.index else np.nan,
                }
            )
    return pd.DataFrame(rows)


def plot_success_rates(table_csvs: list[Path], out_path: Path) -> Path:
    """A bar chart of ``success_bars``: bars with Wilson 95% error bars per method, grouped by
    column; the paper's rate as a black tick where it reports one."""
    plt = pyplot()
    bars = success_bars(table_csvs)
    keys = [f"{s}_top{k}" for s, k in COLUMNS]
    methods = list(dict.fromkeys(bars.method))
    width = 0.8 / len(methods)
    fig, ax = plt.subplots(figsize=(10, 4))
    x = np.arange(len(keys))
    paper_label = "paper"  # legend entry on the first tick only
    for j, method in enumerate(methods):
        b = bars[bars.method == method].set_index("column").loc[keys]
        pos = x - 0.4 + width * (j + 0.5)
        # a 100 % (or 0 %) rate's Wilson bound can miss it by a rounding error: never a negative bar
        yerr = np.clip(np.vstack([b.rate - b.lo, b.hi - b.rate]), 0.0, None)
        ax.bar(pos, b.rate, width, yerr=yerr, capsize=2, label=method)
        if b.paper.notna().any():
            ax.scatter(pos, b.paper, marker="_", s=120, color="black", zorder=3, label=paper_label)
            paper_label = None
    ax.set_xticks(x, ["General top-1", "General top-5", "Hard top-1", "Hard top-5"])
    ax.set_ylabel("simulated success (%)")
    ax.set_ylim(0, 100)
    ax.legend(fontsize=7, ncol=2, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    return save_figure(fig, out_path, 110)
