"""Does the language steer the grasp? A counterfactual test of the full model on the test instances
that have a sibling (another instance of the same object in the test set: the same cloud and
vision features, other materials, so another text; ``phygrasp.network.counterfactual``).

    steering_rows(trials, pairs, maps, truth, splits, instances, clouds, seed, top_k) -> DataFrame
    steering_metrics(rows)                                                              -> MLflow metrics
    write_steering(rows, out_stem)                                                      -> [csv, md]

Three sections, each a long table of (section, key, row, set, measure, k, n, value, lo, hi) on
the general set (the test instances with a sibling) and the hard set (those of them in
``splits.hard``):

- ``success``: top-1 and top-``top_k`` success (%, Wilson interval; ``tables.rate``) of the full
  model fed the matched text (the main run's PhyGrasp), the sibling's text, the neutral sentence,
  and of the w/o Language model; every prediction is simulated on the instance's OWN physics.
- ``map_shift``: how far the map moves between texts: the mean over instances of SIM(the
  predicted map with its own text, with the sibling's text) (and with the neutral sentence),
  beside the mean SIM(ground-truth map of the instance, of its sibling): how far it should move.
  SIM is ``phygrasp.metrics.sim``.
- ``parts``: the share (%, Wilson interval) of instances whose top-1 pair (rank 0) TOUCHES a part,
  i.e. the cloud point of either contact (``i`` or ``j``) lies on that part (CLOUDS part_index):
  the instance's most fragile part (the unique argmin of part_fragility; tied instances are left
  out), its preferred part (the unique argmax of part_preference where has_preference), and the
  sibling's most fragile / preferred part, over the instances where the sibling's part is unique
  and is not the instance's own (so following the text and following the physics part ways). An
  instance without a top-1 pair touches nothing.

``trials`` and ``pairs`` are keyed on ROWS' keys (``pairs`` and ``maps`` may leave rows out:
"matched" and "sibling" maps are needed); the siblings are redrawn with the seed the
counterfactual predictions used, over the instances of the matched-text maps (the full model's
test set), and the sibling-text maps must cover exactly those with a sibling.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa

from phygrasp.evaluation.tables import rate, wilson
from phygrasp.metrics import sim
from phygrasp.network.counterfactual import sibling_map

ROWS = {
    "matched": "matched text",
    "sibling": "sibling's text",
    "neutral": "neutral sentence",
    "no_language": "w/o Language model",
}
MAP_PAIRS = {  # map_shift rows: (key, label) -> the two maps compared per instance
    "own_vs_sibling": "predicted: own text vs sibling's text",
    "own_vs_neutral": "predicted: own text vs neutral sentence",
    "truth_vs_sibling": "ground truth: instance vs its sibling",
}
PART_MEASURES = {
    "own_fragile": "touches own most fragile part",
    "own_preferred": "touches own preferred part",
    "sibling_fragile": "touches sibling's most fragile part",
    "sibling_preferred": "touches sibling's preferred part",
}
SETS = ("general", "hard")
PART_COLUMNS = ["instance_id", "part_fragility", "has_preference", "part_preference"]  # of INSTANCES
COLUMNS = ["section", "key", "row", "set", "measure", "k", "n", "value", "lo", "hi"]


def _unique_extreme(values, sign: int) -> int | None:
    """Index of the unique largest ``sign * value``, None when several share it (or none)."""
    v = sign * np.asarray(values, np.float64)
    if not len(v):
        return None
    top = np.flatnonzero(v == v.max())
    return int(top[0]) if len(top) == 1 else None


def _maps(table: pa.Table) -> dict[str, np.ndarray]:
    ids = table.column("instance_id").to_pylist()
    return {i: np.asarray(m, np.float64) for i, m in zip(ids, table.column("affordance").to_pylist())}


def _top1_parts(pairs: pa.Table, owner: dict[str, str], part_index: dict[str, np.ndarray]) -> dict[str, set[int]]:
    """instance -> the parts the cloud points of its rank-0 pair lie on."""
    df = pairs.select(["instance_id", "rank", "i", "j"]).to_pandas()
    df = df[df["rank"] == 0]
    out = {}
    for iid, i, j in zip(df.instance_id, df.i, df.j):
        if iid not in owner:  # not a test instance: never scored
            continue
        parts = part_index[owner[iid]]
        out[iid] = {int(parts[i]), int(parts[j])}
    return out


def _share(hits: list[bool]) -> dict:
    k, n = int(sum(hits)), len(hits)
    lo, hi = wilson(k, n)
    value = 100.0 * k / n if n else float("nan")
    return {"k": k, "n": n, "value": value, "lo": 100.0 * float(lo), "hi": 100.0 * float(hi)}


def steering_rows(
    trials: dict[str, pa.Table],
    pairs: dict[str, pa.Table],
    maps: dict[str, pa.Table],
    truth: pa.Table,
    splits: pd.DataFrame,
    instances: pa.Table,
    clouds: pa.Table,
    seed: int,
    top_k: int,
) -> pd.DataFrame:
    """The three sections (module docstring) as one long table, COLUMNS. ``truth``: GRASPS
    instance_id and affordance; ``splits``: SPLITS as pandas; ``instances``: INSTANCES'
    PART_COLUMNS; ``clouds``: CLOUDS object_id and part_index."""
    test = splits[splits.split == "test"]
    owner = dict(zip(test.instance_id, test.object_id))
    hard_ids = set(test[test.hard].instance_id)
    own_maps = _maps(maps["matched"])
    ids = sorted(i for i in own_maps if i in owner)
    siblings = sibling_map(ids, [owner[i] for i in ids], seed)
    sib_maps = _maps(maps["sibling"])
    if set(sib_maps) != set(siblings):
        raise ValueError(
            f"the sibling-text maps cover {len(sib_maps)} instances, {len(siblings)} of the matched-text "
            "maps' have a sibling: were they predicted with another seed or other data?"
        )
    sets = {"general": sorted(siblings), "hard": sorted(i for i in siblings if i in hard_ids)}
    rows = []

    def add(section, key, label, subset, measure, r):
        rows.append({"section": section, "key": key, "row": label, "set": subset, "measure": measure, **r})

    for key, label in ROWS.items():
        if key not in trials:
            continue
        for subset, members in sets.items():
            for k in sorted({1, top_k}):
                r = rate(trials[key], members, k)
                r["value"] = r.pop("rate")
                add("success", key, label, subset, f"top{k}", r)

    gt = _maps(truth)
    compared = {
        "own_vs_sibling": (own_maps, sib_maps),
        "own_vs_neutral": (own_maps, _maps(maps["neutral"])) if "neutral" in maps else None,
        "truth_vs_sibling": (gt, {i: gt[s] for i, s in siblings.items() if s in gt}),
    }
    for key, label in MAP_PAIRS.items():
        if compared[key] is None:
            continue
        a, b = compared[key]
        for subset, members in sets.items():
            have = [i for i in members if i in a and i in b]
            values = sim(np.stack([b[i] for i in have]), np.stack([a[i] for i in have])) if have else np.zeros(0)
            value = float(values.mean()) if len(values) else float("nan")
            add("map_shift", key, label, subset, "mean_sim", {"k": np.nan, "n": len(have), "value": value})

    inst = instances.select(PART_COLUMNS).to_pylist()
    fragile = {r["instance_id"]: _unique_extreme(r["part_fragility"], -1) for r in inst}
    preferred = {
        r["instance_id"]: _unique_extreme(r["part_preference"], 1) if r["has_preference"] else None for r in inst
    }
    part_index = dict(
        zip(clouds.column("object_id").to_pylist(), map(np.asarray, clouds.column("part_index").to_pylist()))
    )
    targets = {
        "own_fragile": {i: fragile.get(i) for i in siblings},
        "own_preferred": {i: preferred.get(i) for i in siblings},
        "sibling_fragile": {
            i: fragile.get(s) if fragile.get(s) != fragile.get(i) else None for i, s in siblings.items()
        },
        "sibling_preferred": {
            i: preferred.get(s) if preferred.get(s) != preferred.get(i) else None for i, s in siblings.items()
        },
    }
    for key, label in ROWS.items():
        if key not in pairs:
            continue
        touched = _top1_parts(pairs[key], owner, part_index)
        for subset, members in sets.items():
            for measure, target in targets.items():
                hits = [target[i] in touched.get(i, ()) for i in members if target[i] is not None]
                add("parts", key, label, subset, measure, _share(hits))
    return pd.DataFrame(rows, columns=COLUMNS)


def steering_metrics(rows: pd.DataFrame) -> dict[str, float]:
    """MLflow metrics ``steering.<section>.<key>.<set>.<measure>`` -> value, the finite ones."""
    return {
        f"steering.{r.section}.{r.key}.{r.set}.{r.measure}": float(r.value)
        for r in rows.itertuples()
        if np.isfinite(r.value)
    }


def _cell(r) -> str:
    if r is None or not r["n"]:
        return "n/a"
    return f"{r['value']:.1f} [{r['lo']:.1f}, {r['hi']:.1f}] ({int(r['k'])}/{int(r['n'])})"


def _table(headers: list[str], lines: list[list[str]], left: int = 1) -> str:
    out = ["| " + " | ".join(headers) + " |", "|" + "---|" * left + "---:|" * (len(headers) - left)]
    return "\n".join(out + ["| " + " | ".join(cells) + " |" for cells in lines])


def write_steering(rows: pd.DataFrame, out_stem: Path) -> list[Path]:
    """``out_stem``.csv (every row of :func:`steering_rows`) and .md (a table per section, each with
    a one-line caption)."""
    out_stem = Path(out_stem)
    out_stem.parent.mkdir(parents=True, exist_ok=True)
    csv = out_stem.with_suffix(".csv")
    rows.to_csv(csv, index=False)
    cell = {(r["section"], r["key"], r["set"], r["measure"]): r for _, r in rows.iterrows()}

    def keys(section):
        return list(dict.fromkeys(rows[rows.section == section].key))

    def label(section, key):
        return rows[(rows.section == section) & (rows.key == key)].row.iloc[0]

    success = rows[rows.section == "success"]
    measures = list(dict.fromkeys(success.measure))
    n_general = int(success[success.set == "general"].n.max()) if len(success) else 0
    n_hard = int(success[success.set == "hard"].n.max()) if len(success) else 0
    sections = [
        (
            "Grasp success",
            f"Success (%, Wilson 95% CI, k/n) on the {n_general} test instances with a sibling (hard: {n_hard}), "
            "the full model fed each text, every grasp simulated on the instance's own physics.",
            _table(
                ["Language input", *(f"{s.capitalize()} {m.replace('top', 'top-')}" for s in SETS for m in measures)],
                [
                    [label("success", key), *(_cell(cell.get(("success", key, s, m))) for s in SETS for m in measures)]
                    for key in keys("success")
                ],
            ),
        ),
        (
            "How far the map moves",
            "Mean SIM between two maps of each instance (1 = the same map): the full model's predicted maps "
            "under two texts, against the ground-truth maps of the instance and its sibling.",
            _table(
                ["Maps compared", *(f"{s.capitalize()} mean SIM (n)" for s in SETS)],
                [
                    [
                        label("map_shift", key),
                        *(
                            "n/a"
                            if not cell[("map_shift", key, s, "mean_sim")]["n"]
                            else f"{cell[('map_shift', key, s, 'mean_sim')]['value']:.3f} "
                            f"({int(cell[('map_shift', key, s, 'mean_sim')]['n'])})"
                            for s in SETS
                        ),
                    ]
                    for key in keys("map_shift")
                ],
            ),
        ),
        (
            "Which part the top-1 grasp touches",
            "Share (%, Wilson 95% CI, k/n) of instances whose top-1 pair touches a part (either contact's cloud "
            "point lies on it): the instance's own most fragile (unique) / preferred part, and its sibling's where that is another part.",
            _table(
                ["Predictions", "Set", *PART_MEASURES.values()],
                [
                    [label("parts", key), s, *(_cell(cell.get(("parts", key, s, m))) for m in PART_MEASURES)]
                    for key in keys("parts")
                    for s in SETS
                ],
                left=2,
            ),
        ),
    ]
    md = out_stem.with_suffix(".md")
    md.write_text("\n\n".join(f"## {title}\n\n{caption}\n\n{table}" for title, caption, table in sections) + "\n")
    return [csv, md]
