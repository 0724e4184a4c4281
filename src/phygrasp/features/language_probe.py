"""Linear probes of the language feature: does it carry the physics the summary states?

Three labels per instance, each the NAME of one part (a class shared across categories, e.g.
"handle"): ``most_fragile`` (the unique argmin of part_fragility), ``densest`` (the unique argmax of
part_density) and ``preferred`` (the unique argmax of part_preference, only where has_preference).
A tie names no single part, so tied instances are left out of that probe. Each probe is
``phygrasp.features.probe.linear_probe``: fitted on the train split, scored on the held-out
validation instances, beside chance (their rate of the most frequent train label) and the accuracy
after training on shuffled train labels (a probe that learns nothing real scores near chance). The
sweep of layers and poolings informs the choice of the language feature, so it reads validation,
never the test set.

Entry points: ``probe_labels``, ``language_probes`` (one feature), ``probe_subset``, ``sweep_probes``
(layers x poolings from one LM pass over the summaries, beside the pipeline's feature) and
``probe_markdown``.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from phygrasp.features.probe import linear_probe
from phygrasp.rng import rng_for

TARGETS = {"most_fragile": ("part_fragility", -1), "densest": ("part_density", 1), "preferred": ("part_preference", 1)}
HELD_OUT = "val"
PROBE_SPLITS = ("train", HELD_OUT)  # the test set is neither fitted nor scored
SCORES = ["accuracy", "chance", "shuffled", "n_train", "n_val"]
COLUMNS = ["feature", "layer", "pooling", "configured", "target", *SCORES]


def _unique_extreme(names, values, sign: int) -> str | None:
    """The name of the part with the largest ``sign * value``, or None when several share it."""
    v = sign * np.asarray(values, np.float64)
    top = np.flatnonzero(v == v.max())
    return str(names[top[0]]) if len(top) == 1 else None


def probe_labels(instances: pd.DataFrame) -> pd.DataFrame:
    """instance_id and one column per ``TARGETS`` key: the part name, None where tied (and, for
    preferred, where has_preference is false). ``instances``: INSTANCES columns as pandas."""
    out = pd.DataFrame({"instance_id": instances["instance_id"].to_numpy()})
    for target, (column, sign) in TARGETS.items():
        out[target] = pd.Series(
            [_unique_extreme(n, v, sign) for n, v in zip(instances["part_names"], instances[column])], dtype=object
        )
    out.loc[~instances["has_preference"].to_numpy(bool), "preferred"] = None
    return out


def language_probes(
    features: dict[str, np.ndarray], instances: pd.DataFrame, splits: pd.DataFrame, seed: int, shuffled: bool = True
) -> pd.DataFrame:
    """One row per target (target + ``SCORES``) over the instances with a feature (instance_id ->
    (D,) array) and a train or validation split (``splits``: instance_id, split); ``shuffled`` False
    leaves the shuffled-label control out (NaN; it doubles the fits). A probe without enough rows
    or train classes (tiny configs) scores NaN; its counts are kept."""
    split = splits.set_index("instance_id")["split"]
    ids = split.index[split.isin(PROBE_SPLITS) & split.index.isin(list(features))]
    x_all = np.stack([features[i] for i in ids]) if len(ids) else np.empty((0, 0), np.float32)
    labels = probe_labels(instances).set_index("instance_id").reindex(ids)
    rows = []
    for target in TARGETS:
        has = labels[target].notna().to_numpy()
        x, y, s = x_all[has], labels[target].to_numpy()[has].astype(str), split.loc[ids].to_numpy()[has]
        counts = {"n_train": int(np.sum(s == "train")), "n_val": int(np.sum(s == HELD_OUT))}
        try:
            probe = linear_probe(x, y, s, held_out=HELD_OUT)
        except ValueError:
            rows.append({"target": target, "accuracy": np.nan, "chance": np.nan, "shuffled": np.nan, **counts})
            continue
        permuted = y.copy()
        permuted[s == "train"] = rng_for(seed, "language_probe", target).permutation(y[s == "train"])
        control = linear_probe(x, permuted, s, held_out=HELD_OUT)["accuracy"] if shuffled else np.nan
        rows.append(
            {"target": target, "accuracy": probe["accuracy"], "chance": probe["chance"], "shuffled": control, **counts}
        )
    return pd.DataFrame(rows)[["target", *SCORES]]


def probe_subset(splits: pd.DataFrame, max_instances: int, seed: int) -> list[str]:
    """Sorted ids of at most ``max_instances`` train and validation instances, half of them
    validation where there are enough (keeping the splits' shares would leave few held-out
    instances) and the rest train, drawn per split by a seeded generator over the sorted ids (row
    order never matters)."""
    pool = splits[splits["split"].isin(PROBE_SPLITS)]
    ids = {name: np.sort(group["instance_id"].to_numpy(str)) for name, group in pool.groupby("split")}
    available = {name: len(ids.get(name, ())) for name in PROBE_SPLITS}
    n_held = min(available[HELD_OUT], max(max_instances // 2, max_instances - available["train"]))
    counts = {"train": min(available["train"], max_instances - n_held), HELD_OUT: n_held}
    chosen = []
    for name, n in counts.items():
        if n:
            chosen += rng_for(seed, "language_probe", "subset", name).choice(ids[name], n, replace=False).tolist()
    return sorted(chosen)


def sweep_probes(
    texts: dict[str, str],
    pipeline: dict[str, np.ndarray],
    instances: pd.DataFrame,
    splits: pd.DataFrame,
    model,
    tokenizer,
    layers,
    poolings,
    configured: tuple[int, str],
    max_instances: int,
    batch_size: int,
    seed: int,
) -> pd.DataFrame:
    """``COLUMNS`` rows: the probes of every (layer, pooling) of ``model`` on the texts (instance_id
    -> summary) of a ``probe_subset``, from one forward pass per batch (``configured``, the
    pipeline's (layer, pooling), is always among them and marked), then feature "pipeline": the
    probes of the pipeline's feature (instance_id -> (D,)) on all train and validation instances. The
    shuffled-label control runs for the configured and the pipeline's feature only."""
    from phygrasp.features.language import pooled_hidden_states

    ids = probe_subset(splits, max_instances, seed)
    pooled = pooled_hidden_states(
        [texts[i] for i in ids], model, tokenizer, [*layers, configured[0]], [*poolings, configured[1]], batch_size
    )
    frames = [
        language_probes(
            dict(zip(ids, feats)), instances, splits, seed, shuffled=(layer, pooling) == tuple(configured)
        ).assign(feature="sweep", layer=layer, pooling=pooling, configured=(layer, pooling) == tuple(configured))
        for (layer, pooling), feats in pooled.items()
    ]
    frames.append(
        language_probes(pipeline, instances, splits, seed).assign(
            feature="pipeline", layer=configured[0], pooling=configured[1], configured=True
        )
    )
    return pd.concat(frames, ignore_index=True)[COLUMNS]


def probe_markdown(table: pd.DataFrame) -> str:
    """One table of validation accuracies, a column per target: a row per swept (layer, pooling), then
    chance and the shuffled-label control of the configured one, then the pipeline's feature."""
    wide = table.set_index(["feature", "layer", "pooling", "configured", "target"])[SCORES].unstack("target")
    configured = wide.loc["sweep"].xs(True, level="configured").iloc[0]  # (score, target) -> value
    pipeline = wide.loc["pipeline"].iloc[0]

    def row(label: str, values: pd.Series, score: str) -> str:
        cells = ["n/a" if np.isnan(values[score, t]) else f"{values[score, t]:.3f}" for t in TARGETS]
        return f"| {label} | " + " | ".join(cells) + " |"

    def counts(values: pd.Series) -> str:
        return ", ".join(
            f"{t.replace('_', ' ')} {values['n_train', t]:.0f} / {values['n_val', t]:.0f}" for t in TARGETS
        )

    lines = [
        "| feature | " + " | ".join(t.replace("_", " ") for t in TARGETS) + " |",
        "|---" * (len(TARGETS) + 1) + "|",
    ]
    for (layer, pooling, is_configured), values in wide.loc["sweep"].iterrows():
        lines.append(
            row(
                f"**layer {layer}, {pooling} (configured)**" if is_configured else f"layer {layer}, {pooling}",
                values,
                "accuracy",
            )
        )
    lines += [
        row("chance (majority class)", configured, "chance"),
        row("shuffled train labels (configured)", configured, "shuffled"),
        row("pipeline feature (all instances)", pipeline, "accuracy"),
        row("chance (all instances)", pipeline, "chance"),
    ]
    return (
        "Linear probes of the language feature: accuracy at naming the most fragile, the densest and "
        "the preferred part of held-out validation instances, their objects unseen in training "
        "(ties left out; preferred only where a preference is given).\n\n"
        + "\n".join(lines)
        + f"\n\nTrain / validation instances: sweep subset {counts(configured)}; "
        f"all instances {counts(pipeline)}.\n"
    )
