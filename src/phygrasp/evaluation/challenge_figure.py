"""The challenge set's picture (Table IV-sim): one twin pair per pattern, the normal twin beside the
challenging one, each panel the instance's ground-truth map on its cloud with every method's
simulated top-1 pair drawn as in ``grasp_figure`` and a legend naming the method and its outcome.

    figure_twins(twins)                               -> {pattern: (normal id, challenging id)}
    read_affordance(grasp_paths, instance_ids)        -> {instance id: (n_points,) map}
    Panel(twin, affordance, grasps)                   -> one instance drawn
    render_twin_pairs(clouds, rows, out_path, title)  -> Path

The pair drawn per pattern (``figure_twins``): among the kept twins, the paper's named example
(``challenge.NAMED_EXAMPLES``: a banana's fragile body, a pill bottle's slippery one, a hammer's
heavy head), its first twin by (object id, twin), else the first kept twin pair by (object id,
twin); a pattern without a kept twin is left out.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa

from phygrasp.evaluation.figures import pyplot, save_figure
from phygrasp.evaluation.grasp_figure import Top1, colour_bar, draw_grasps, grasp_label
from phygrasp.grasps.labels import cloud_arrays
from phygrasp.materials import challenge


def figure_twins(twins: pa.Table) -> dict[str, tuple[str, str]]:
    """Pattern -> (normal, challenging) instance ids of the twin pair drawn (module docstring),
    in ``challenge.PATTERNS`` order; ``twins``: CHALLENGE_TWINS."""
    columns = ["instance_id", "object_id", "category", "pattern", "twin", "condition"]
    df = twins.filter(twins.column("kept")).select(columns).to_pandas()
    named = {pattern: category for category, (pattern, _) in challenge.NAMED_EXAMPLES.items()}
    df["unnamed"] = df.category != df.pattern.map(named)  # False sorts first: the paper's example
    first = df.sort_values(["unnamed", "object_id", "twin"]).drop_duplicates("pattern")
    chosen = df.merge(first[["pattern", "object_id", "twin"]]).set_index(["pattern", "condition"]).instance_id
    return {p: (chosen[p, "normal"], chosen[p, "challenging"]) for p in challenge.PATTERNS if p in set(first.pattern)}


def read_affordance(grasp_paths, instance_ids: Sequence[str]) -> dict[str, np.ndarray]:
    """The analytical ground-truth map of each of ``instance_ids``, (n_points,) in CLOUDS order, from
    the GRASPS shards ``grasp_paths``; an instance without its labels is an error."""
    from phygrasp.schemas import GRASPS, read_tables

    truth = read_tables(grasp_paths, GRASPS, columns=["instance_id", "affordance"], keep_ids=list(instance_ids))
    ids, values = truth.column("instance_id").to_pylist(), truth.column("affordance").to_pylist()
    maps = {i: np.asarray(a, dtype=np.float64) for i, a in zip(ids, values)}
    missing = sorted(set(instance_ids) - set(maps))
    if missing:
        raise ValueError(f"no ground-truth map for {', '.join(missing)}")
    return maps


@dataclass(frozen=True)
class Panel:
    """One instance drawn: its CHALLENGE_TWINS row (a dict), its ground-truth ``affordance``
    ((n_points,) in [0, 1] on its object's CLOUDS points) and its methods' top-1 ``grasps``."""

    twin: dict
    affordance: np.ndarray
    grasps: list[Top1]


def panel_title(twin: dict) -> str:
    """Pattern, condition, instance, category and the labels' feasible-pair rate of a twin row."""
    rate = twin["feasible_rate"]
    feasible = f", {rate:.0%} of candidate pairs feasible" if rate is not None else ""
    return f"{twin['pattern'].replace('_', ' ')}, {twin['condition']}: {twin['instance_id']}\n({twin['category']}{feasible})"


def render_twin_pairs(clouds: pa.Table, rows: Sequence[tuple[Panel, Panel]], out_path, title: str) -> Path:
    """One PNG, a row per (normal, challenging) pair of ``rows``: each panel a ``draw_grasps`` panel
    of its instance's map on its object's cloud (``clouds``: CLOUDS holding every object drawn) with
    its own legend below it (the twins' outcomes differ), one affordance scale for all; without a
    kept pair (a small run), a figure that says so."""
    plt = pyplot()
    if not rows:
        fig = plt.figure(figsize=(6.0, 1.5))
        fig.text(0.5, 0.5, f"{title}\n\nno twin pair of the challenge set was kept", ha="center", va="center")
        return save_figure(fig, out_path, 110)
    xyz = {oid: arrays[0] for oid, arrays in cloud_arrays(clouds).items()}
    # long labels wrapped, so a panel's legend stays under it
    labels = [[[textwrap.fill(grasp_label(g), 75) for g in panel.grasps] for panel in pair] for pair in rows]
    lines = max(sum(text.count("\n") + 1 for text in texts) for pair in labels for texts in pair)
    legend_h = 0.35 + 0.16 * lines  # inches
    fig = plt.figure(figsize=(12.0, (4.4 + legend_h) * len(rows) + 0.4))
    grid = fig.add_gridspec(
        2 * len(rows), 2, height_ratios=[4.4, legend_h] * len(rows), hspace=0.1, wspace=0.05, top=0.97, right=0.9
    )
    for r, pair in enumerate(rows):
        for c, panel in enumerate(pair):
            ax = fig.add_subplot(grid[2 * r, c], projection="3d", computed_zorder=False)
            cloud = xyz[panel.twin["object_id"]]
            handles = draw_grasps(ax, cloud, panel.affordance, panel.grasps, panel_title(panel.twin))
            legend = fig.add_subplot(grid[2 * r + 1, c])
            legend.set_axis_off()
            legend.legend(handles, labels[r][c], loc="upper center", fontsize=7, frameon=False)
    colour_bar(fig, (0.92, 0.4, 0.01, 0.2))
    fig.suptitle(title, fontsize=10, y=0.995)
    return save_figure(fig, out_path, 110)
