"""Which language feature the network should get, judged by what the network does with it: the
full model retrained on the feature of each (layer, pooling) choice, top-1 simulated and its maps
scored on the validation set (the configured feature's and w/o Language's models are the main
run's, predicted on validation too), each beside w/o Language (the main run's no_language model,
whose input is the same neutral sentence whatever the choice). The table drives a default choice,
so it never reads the test set (``scaling_points`` refuses a trial of another split). The gap to w/o Language is what
the choice buys; the probes of the same (layer, pooling) from probe_language stand beside it.

    choice_rows(trials, maps, truth, splits, configured, probes)  -> DataFrame, a row per choice, then w/o Language
    write_language_choice(rows, out_stem)                         -> [csv, md]

A choice is named "<layer>-<pooling>" (CHOICE), as features.language_choice.choices names it.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa

from phygrasp.evaluation.scaling import SETS, scaling_points
from phygrasp.features.language_probe import TARGETS

CHOICE = re.compile(r"^(?P<layer>\d+)-(?P<pooling>mean|last)$")
NO_LANGUAGE = "no_language"
SCORES = [*(f"{s}_top1_rate" for s in SETS), "sim", "hard_sim"]


def choice_rows(
    trials: dict[str, pa.Table],
    maps: dict[str, pa.Table],
    truth: pa.Table,
    splits: pd.DataFrame,
    configured: str,
    probes: pd.DataFrame | None,
) -> pd.DataFrame:
    """One row per choice (``trials`` and ``maps`` keyed on "<layer>-<pooling>", and on
    NO_LANGUAGE for w/o Language): layer, pooling, configured, the scaling_points columns (top-1
    rate, interval and n on the general and hard sets, SIM and hard SIM), ``gap_<score>`` = the
    score minus w/o Language's (0 on its own row), and the sweep's probe accuracy per target
    (``probe_<target>``; NaN where ``probes``, probe_language's table, has no such row or is None)."""
    keyed = {(name, 1.0): t for name, t in trials.items()}
    points = scaling_points(
        keyed, {(name, 1.0): m for name, m in maps.items()}, truth, splits, int((splits.split == "train").sum()), "val"
    ).drop(columns="fraction")
    rows = points.rename(columns={"variant": "choice"}).set_index("choice")
    for score in SCORES:
        rows[f"gap_{score}"] = rows[score] - rows.loc[NO_LANGUAGE, score]
    parts = rows.index.to_series().str.extract(CHOICE)
    rows["layer"], rows["pooling"] = pd.to_numeric(parts.layer).astype("Int64"), parts.pooling
    rows["configured"] = rows.index == configured
    sweep = (
        probes[probes.feature == "sweep"]
        .assign(choice=lambda t: t.layer.astype(str) + "-" + t.pooling)
        .pivot_table(index="choice", columns="target", values="accuracy")
        if probes is not None
        else pd.DataFrame()
    )
    for target in TARGETS:
        rows[f"probe_{target}"] = sweep[target].reindex(rows.index) if target in sweep else np.nan
    order = sorted((c for c in rows.index if c != NO_LANGUAGE), key=lambda c: (c != configured, c)) + [NO_LANGUAGE]
    return rows.loc[order].reset_index()


def _score(r: pd.Series, score: str) -> str:
    if score.endswith("_top1_rate"):
        stem = score.removesuffix("_rate")
        return f"{r[score]:.1f} [{r[f'{stem}_lo']:.1f}, {r[f'{stem}_hi']:.1f}]"
    return f"{r[score]:.3f}"


def _gap(r: pd.Series, score: str) -> str:
    if r["choice"] == NO_LANGUAGE:
        return ""
    return f"{r[f'gap_{score}']:+.1f}" if score.endswith("_rate") else f"{r[f'gap_{score}']:+.3f}"


def write_language_choice(rows: pd.DataFrame, out_stem: Path) -> list[Path]:
    """``out_stem``.csv (every number) and .md (a row per choice: probes, each score and its gap)."""
    out_stem = Path(out_stem)
    out_stem.parent.mkdir(parents=True, exist_ok=True)
    csv = out_stem.with_suffix(".csv")
    rows.to_csv(csv, index=False)
    header = [
        "Language feature",
        "probes: " + " / ".join(t.replace("_", " ") for t in TARGETS),
        "General top-1 [95% CI]",
        "gap",
        "Hard top-1 [95% CI]",
        "gap",
        "SIM",
        "gap",
        "Hard SIM",
        "gap",
    ]
    lines = ["| " + " | ".join(header) + " |", "|---|---|" + "---:|" * (len(header) - 2)]
    for _, r in rows.iterrows():
        if r["choice"] == NO_LANGUAGE:
            label, probes = "w/o Language (neutral sentence)", ""
        else:
            label = f"layer {r['layer']}, {r['pooling']}" + (
                " (configured: the main run's PhyGrasp)" if r["configured"] else ""
            )
            probes = " / ".join("n/a" if np.isnan(r[f"probe_{t}"]) else f"{r[f'probe_{t}']:.3f}" for t in TARGETS)
        cells = [label, probes] + [c for s in SCORES for c in (_score(r, s), _gap(r, s))]
        lines.append("| " + " | ".join(cells) + " |")
    n = rows.iloc[0]
    md = out_stem.with_suffix(".md")
    md.write_text(
        "The full network retrained on each language feature, against w/o Language (gap: the score minus "
        f"w/o Language's; top-1 in percentage points). Same {n['n_train']} training instances, validation set "
        f"({n['general_top1_n']} instances of objects unseen in training, its hard set {n['hard_top1_n']}) and "
        "simulator for every row; the test set is not read. Probes: probe_language's sweep accuracies "
        "(validation) for the same layer and pooling.\n\n" + "\n".join(lines) + "\n"
    )
    return [csv, md]
