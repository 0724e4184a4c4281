"""One test instance with every Table I method's top-1 grasp drawn on its point cloud: the
ground-truth map and PhyGrasp's predicted map side by side, each method's simulated top-1 contact
pair a segment between its two contacts, the legend naming the method and its trial's outcome.

    figure_instance(splits, trials, n, seed)                                  -> instance id
    simulated_pairs(pairs, instance_id, clouds, owner, pair_check, gripper)  -> RANKED_PAIRS
    read_simulated_pairs(paths, from_predictions, instance_ids, clouds, owner, pair_check, gripper)
                                                                              -> {instance id: {method: RANKED_PAIRS}}
    read_maps(grasp_paths, predicted_path, instance_id)                       -> {panel title: map}
    top1_grasps(pairs, trials, instance_id, evaluated)                        -> [Top1, ...]
    grasp_label(top1)                                                         -> legend text
    draw_grasps(ax, xyz, value, grasps, title)                                -> legend handles
    colour_bar(fig, rect)
    render_grasps_on_map(clouds, object_id, maps, grasps, title, out_path)   -> Path

The instance (``figure_instance``): the first of the affordance comparison's instances
(``figures.figure_instances``: hard-set ones first, a seeded choice) that every method simulated a
top-1 trial on, else the first other test instance (hard set first, by id) that every method did,
else the comparison's first instance (the methods without a trial then say why in the legend).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from phygrasp.baselines.ranked import vecs
from phygrasp.evaluation.figures import figure_instances, pyplot, save_figure
from phygrasp.evaluation.tables import NAMES
from phygrasp.grasps.figures import draw_cloud
from phygrasp.grasps.labels import cloud_arrays

# one colour per method of Table I and the challenge set, reds for PhyGrasp's (none of them a viridis hue of the maps)
COLOURS = {
    "analytical": "black",
    "physics_blind": "tab:brown",
    "check_random": "tab:gray",
    "check_centroid": "tab:pink",
    "contact_graspnet": "tab:orange",
    "vgn": "tab:purple",
    "phygrasp": "tab:red",
    "phygrasp_no_language": "lightcoral",  # PhyGrasp's ablation (the challenge set's): a lighter red
}


def _top1_ids(trials: pa.Table) -> set[str]:
    return set(trials.filter(pc.equal(trials.column("rank"), 0)).column("instance_id").to_pylist())


def figure_instance(splits: pa.Table, trials: Mapping[str, pa.Table], n: int, seed: int) -> str:
    """The instance to draw (module docstring): ``trials`` maps each method to its SIM_TRIALS;
    ``n`` and ``seed`` are the affordance comparison's (grasps.n_figures, the run's seed)."""
    df = splits.select(["instance_id", "split", "hard"]).to_pandas()
    test = df[df.split == "test"].sort_values(["hard", "instance_id"], ascending=[False, True])
    shown = figure_instances(splits, n, seed)
    candidates = list(dict.fromkeys([*shown, *test.instance_id]))
    if not candidates:
        raise ValueError("the splits have no test instance")
    every = set.intersection(*(_top1_ids(t) for t in trials.values())) if trials else set(candidates)
    return next((i for i in candidates if i in every), candidates[0])


def simulated_pairs(
    pairs: pa.Table, instance_id: str, clouds: pa.Table, owner: Mapping[str, str], pair_check, gripper
) -> pa.Table:
    """The RANKED_PAIRS of ``instance_id`` as ``simulate_grasps`` tried them: after the cloud-only
    pair check where the method is held to it (``pair_check``: the run's inference.pair_check, or
    None), ranks renumbered as there."""
    from phygrasp.evaluation.methods import check_pairs

    mine = pairs.filter(pc.equal(pairs.column("instance_id"), instance_id))
    if pair_check and mine.num_rows:
        mine, _ = check_pairs(mine, clouds, owner, pair_check, gripper)
    return mine.sort_by("rank")


def read_simulated_pairs(
    paths: Mapping[str, list],
    from_predictions,
    instance_ids: Sequence[str],
    clouds: pa.Table,
    owner: Mapping[str, str],
    pair_check: Mapping[str, Mapping],
    gripper,
) -> dict[str, dict[str, pa.Table]]:
    """Instance -> every method's ``simulated_pairs`` of it, for each of ``instance_ids``, each
    method's files (``paths``: method -> its ranked pairs, every shard's; PREDICTIONS for the
    methods in ``from_predictions``, else RANKED_PAIRS) read once for all of them; ``pair_check``:
    method -> the check it is held to (absent: none)."""
    from phygrasp.evaluation.methods import from_predictions as as_ranked
    from phygrasp.schemas import PREDICTIONS, RANKED_PAIRS, read_tables

    keep = list(instance_ids)
    ranked = {
        method: as_ranked(read_tables(files, PREDICTIONS, keep_ids=keep))
        if method in from_predictions
        else read_tables(files, RANKED_PAIRS, keep_ids=keep)
        for method, files in paths.items()
    }
    return {
        i: {m: simulated_pairs(t, i, clouds, owner, pair_check.get(m), gripper) for m, t in ranked.items()}
        for i in keep
    }


def read_maps(grasp_paths, predicted_path, instance_id: str) -> dict[str, list]:
    """The panels' maps of ``instance_id``: its analytical ground truth (GRASPS shards) and
    PhyGrasp's predicted map (a PREDICTED_AFFORDANCE file), each (n_points,) in CLOUDS order."""
    from phygrasp.schemas import GRASPS, PREDICTED_AFFORDANCE, read_tables

    truth = read_tables(grasp_paths, GRASPS, columns=["instance_id", "affordance"], keep_ids=[instance_id])
    predicted = read_tables([predicted_path], PREDICTED_AFFORDANCE, keep_ids=[instance_id])
    if not (truth.num_rows and predicted.num_rows):
        raise ValueError(f"{instance_id} lacks its ground-truth or its predicted map")
    return {
        "Ground truth (analytical)": truth.column("affordance")[0].as_py(),
        "PhyGrasp's predicted map": predicted.column("affordance")[0].as_py(),
    }


@dataclass(frozen=True)
class Top1:
    """A method's top-1 grasp of the instance: its contacts p1, p2 ((3,) float, m, object frame;
    None without a pair) and its rank-0 trial's success and reason (None without a trial);
    ``evaluated``: the method ran on the instance's object (False: a subset of the test set)."""

    method: str
    p1: np.ndarray | None
    p2: np.ndarray | None
    success: bool | None
    reason: str | None
    evaluated: bool = True


def top1_grasps(
    pairs: Mapping[str, pa.Table], trials: Mapping[str, pa.Table], instance_id: str, evaluated: Mapping[str, bool]
) -> list[Top1]:
    """One Top1 per method of ``pairs`` (its ``simulated_pairs``), in that order; ``evaluated``:
    method -> whether it ran on the instance (absent: True). A trial without its pair is an error."""
    out = []
    for method, mine in pairs.items():
        t = trials[method]
        trial = t.filter(pc.and_(pc.equal(t.column("instance_id"), instance_id), pc.equal(t.column("rank"), 0)))
        first = mine.filter(pc.equal(mine.column("rank"), 0))
        if trial.num_rows and not first.num_rows:
            raise ValueError(f"{method} has a top-1 trial on {instance_id} but no rank-0 pair")
        p1, p2 = (vecs(first.column(c))[0] if first.num_rows else None for c in ("p1", "p2"))
        success, reason = (trial.column(c)[0].as_py() if trial.num_rows else None for c in ("success", "reason"))
        out.append(Top1(method, p1, p2, success, reason, evaluated.get(method, True)))
    return out


def grasp_label(top1: Top1) -> str:
    """The legend's text: the method's display name (the tables') and its top-1 outcome."""
    name = NAMES.get(top1.method, top1.method)
    if top1.success is not None:
        return f"{name}: {'success' if top1.success else 'failed, ' + top1.reason.replace('_', ' ')}"
    if not top1.evaluated:
        return f"{name}: not run on this object (it is evaluated on a subset of the test objects)"
    return f"{name}: no pair (a failure in the tables)"


def draw_grasps(ax, xyz: np.ndarray, value: np.ndarray, grasps: list[Top1], title: str) -> list:
    """One 3-D panel: the cloud ``xyz`` (n_points, 3) coloured by ``value`` (n_points,) in [0, 1],
    each method's top-1 contacts joined by a segment in its colour (round markers: the trial
    succeeded; crosses: it failed); returns a legend handle per grasp, in order."""
    from matplotlib.lines import Line2D

    cloud = draw_cloud(ax, xyz, np.asarray(value, dtype=np.float64), size=3)
    cloud.set_alpha(0.55)
    ax.set_box_aspect((1, 1, 1), zoom=1.35)  # the cloud fills its panel
    ax.set_title(title, fontsize=9, y=0.98)
    handles = []
    for top1 in grasps:
        colour, marker = COLOURS.get(top1.method, "tab:blue"), "o" if top1.success else "X"
        style = dict(color=colour, lw=2.2, marker=marker, ms=8 if top1.success else 10, mec="white", mew=0.8)
        if top1.p1 is not None:
            ax.plot(*np.stack([top1.p1, top1.p2]).T, **style, zorder=5)
        handles.append(Line2D([], [], **style) if top1.p1 is not None else Line2D([], [], linestyle="none"))
    return handles


def colour_bar(fig, rect: tuple[float, float, float, float]) -> None:
    """The maps' affordance scale in ``rect`` (figure fractions), opaque as the cloud's points are not."""
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    scale = ScalarMappable(Normalize(0, 1), "viridis")
    fig.colorbar(scale, cax=fig.add_axes(rect)).set_label("affordance", fontsize=8)


def render_grasps_on_map(
    clouds: pa.Table, object_id: str, maps: Mapping[str, np.ndarray], grasps: list[Top1], title: str, out_path
) -> Path:
    """One PNG: a ``draw_grasps`` panel per map of ``maps`` (name -> (n_points,) affordance in
    [0, 1] on the object's CLOUDS points), every panel with every method's top-1 segment, one
    legend for all."""
    plt = pyplot()
    xyz = cloud_arrays(clouds)[object_id][0]
    rows = (len(grasps) + 1) // 2  # of the legend, in two columns
    fig = plt.figure(figsize=(4.6 * len(maps) + 0.8, 5.0 + 0.2 * rows))
    legend_h = (0.3 + 0.2 * rows) / fig.get_figheight()  # of the figure's height
    for k, (name, value) in enumerate(maps.items()):
        ax = fig.add_axes(
            (k / len(maps) * 0.93, legend_h, 0.93 / len(maps), 0.9 - legend_h), projection="3d", computed_zorder=False
        )
        handles = draw_grasps(ax, xyz, value, grasps, name)
    colour_bar(fig, (0.94, legend_h + 0.15, 0.012, 0.5))
    fig.suptitle(title, fontsize=10, y=0.98)
    fig.legend(handles, [grasp_label(g) for g in grasps], loc="lower center", ncol=2, fontsize=8, frameon=False)
    return save_figure(fig, out_path, 110)
