"""The results summary: dataset sizes and every table, our numbers beside the paper's, in one
Markdown file (``results/tables/summary.md``) that the README embeds (scripts/sync_readme.py).

    side_by_side(csv, kind) -> Markdown table   (kind: "success", "challenge", "affordance", "outcomes", "force")
    write_summary(tables, sizes, out_path, provenance) -> Path
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from phygrasp.evaluation.paper import COLUMNS, PAPER_ROW
from phygrasp.evaluation.tables import column_header, rate_columns

HEADERS = {
    "general_top1": "General top-1",
    "general_top5": "General top-5",
    "hard_top1": "Hard top-1",
    "hard_top5": "Hard top-5",
}


def _fmt(value) -> str:
    return "–" if pd.isna(value) else f"{value:.1f}"


def side_by_side(csv: Path, kind: str) -> str:
    """One Markdown table from a table CSV (``phygrasp.evaluation.tables.write_table``): per row
    of ours, each column's rate with its Wilson interval, and the paper's value beside it ("–"
    where the paper has no such row)."""
    df = pd.read_csv(csv)
    if kind == "force":  # Table V: beyond the paper, no counterpart
        lines = [
            "| Method | Subset | n | Success % | Slipped % | Broke % | Collision % | Appropriate force % "
            "| Force error N | Mean force N |",
            "|---|---|" + "---:|" * 8,
        ]
        for _, r in df.iterrows():
            shares = [_fmt(r[k]) for k in ("success", "slipped", "broke", "collision_on_approach", "appropriate")]
            forces = ["–" if pd.isna(r[k]) else f"{r[k]:.2f}" for k in ("force_error_n", "mean_force_n")]
            lines.append(f"| {r['method']} | {r['subset']} | {int(r['n'])} | " + " | ".join(shares + forces) + " |")
        return "\n".join(lines)
    ours, paper = df[df.source == "ours"], df[df.source == "paper"]
    if kind == "affordance":
        keys, lines = ["kld", "sim", "auc_judd"], []
        ref = paper.set_index("method")
        lines.append("| Method | Set | n | KLD ↓ | paper | SIM ↑ | paper | AUC-Judd ↑ | paper |")
        lines.append("|---|---|---:|---:|---:|---:|---:|---:|---:|")
        for _, r in ours.iterrows():
            name = PAPER_ROW.get(r["method"], r["method"])
            p = ref.loc[name] if r["set"] == "test" and name in ref.index else None
            cells = [f"{r[k]:.4f} | {'–' if p is None else f'{p[k]:.4f}'}" for k in keys]
            lines.append(f"| {r['method']} | {r['set']} | {int(r['n'])} | " + " | ".join(cells) + " |")
        return "\n".join(lines)
    if kind == "outcomes":  # no paper counterpart
        codes = [c.removesuffix("_pct") for c in df.columns if c.endswith("_pct")]
        lines = [
            "| Method | Trials | " + " | ".join(f"{c} %" for c in codes) + " |",
            "|---|" + "---:|" * (1 + len(codes)),
        ]
        lines += [
            f"| {r['method']} | {int(r['trials'])} | " + " | ".join(_fmt(r[f"{c}_pct"]) for c in codes) + " |"
            for _, r in ours.iterrows()
        ]
        return "\n".join(lines)
    if kind == "success":
        cols = [f"{s}_top{k}" for s, k in COLUMNS]
    else:  # challenge: every pattern's top-1 and top-k (tables.challenge_columns)
        cols = rate_columns(ours)
    index = ["method"] if kind == "success" else ["method", "condition"]
    ref = paper.set_index(index)
    head = ["Method"] + (["Condition"] if kind == "challenge" else [])
    lines = [
        "| " + " | ".join(head + [f"{HEADERS.get(c) or column_header(c)} ours [95% CI] | paper" for c in cols]) + " |",
        "|" + "---|" * len(head) + "---:|---:|" * len(cols),
    ]
    for _, r in ours.iterrows():
        name = PAPER_ROW.get(r["method"], r["method"])
        key = name if kind == "success" else (name, r["condition"])
        p = ref.loc[key] if key in ref.index else None
        cells = [
            f"{_fmt(r[f'{c}_rate'])} [{_fmt(r[f'{c}_lo'])}, {_fmt(r[f'{c}_hi'])}] | "
            f"{'–' if p is None or pd.isna(p.get(f'{c}_rate')) else _fmt(p[f'{c}_rate'])}"
            for c in cols
        ]
        lines.append(
            "| " + " | ".join([r["method"]] + ([r["condition"]] if kind == "challenge" else []) + cells) + " |"
        )
    return "\n".join(lines)


def pair_auc_table(model_metrics: dict[str, dict]) -> str:
    """Markdown: per network variant (name -> its training metrics, ``network.train``), the
    validation pair-ranking AUC of the positives against all negatives and each reason group's."""
    from phygrasp.grasps.labels import NEGATIVE_GROUPS

    groups = ["all", *NEGATIVE_GROUPS]
    lines = ["| Variant | " + " | ".join(groups) + " |", "|---|" + "---:|" * len(groups)]
    for variant, m in model_metrics.items():
        lines.append(f"| {variant} | " + " | ".join(_fmt3(m.get(f"val_pair_auc.{g}")) for g in groups) + " |")
    return "\n".join(lines)


def _fmt3(value) -> str:
    return "–" if value is None or pd.isna(value) else f"{value:.3f}"


def write_summary(
    tables: dict[str, Path],
    sizes: dict[str, int],
    out_path: Path,
    provenance: str,
    model_metrics: dict[str, dict] | None = None,
    warnings: list[str] | None = None,
) -> Path:
    """``out_path``: the dataset ``sizes``, any ``warnings`` about the run (each a sentence), each of
    ``tables`` (name -> csv; table1, table2, table1_check, trial_outcomes, table3, table4_sim, table5_force) side by side with the
    paper, then the pair classifiers' validation AUC per negative reason (``model_metrics``), headed
    by ``provenance`` (config, commit)."""
    titles = {
        "table1": ("Table I: simulated grasp success", "success"),
        "table1_check": ("Table I-check: learned methods without and with the cloud-only pair check", "success"),
        "trial_outcomes": (
            "Trial outcomes: how the simulated trials ended (% of each method's trials, every rank)",
            "outcomes",
        ),
        "table3": ("Table III: ablations", "success"),
        "table2": ("Table II: affordance maps vs the analytical ground truth", "affordance"),
        "table4_sim": (
            "Table IV-sim: the challenge set, normal and challenging twins of the unseen test objects",
            "challenge",
        ),
        "table5_force": (
            "Table V: a fixed grip force against a force set per pair, on the force-labelled unseen test "
            "instances (top-1; the force_* and *_force_shared rows grasp by one shared pair, a variant's "
            "*_fixed and *_force rows by its own)",
            "force",
        ),
    }
    parts = [
        f"<!-- generated by the summarise_results rule: {provenance} -->",
        "Dataset: " + ", ".join(f"{v:,} {k}" for k, v in sizes.items()) + ".",
        *(f"> **Warning:** {w}." for w in warnings or []),
    ]
    for name in ("table1", "table1_check", "trial_outcomes", "table3", "table2", "table4_sim", "table5_force"):
        if name in tables:
            title, kind = titles[name]
            parts.append(f"**{title}**\n\n{side_by_side(tables[name], kind)}")
    if model_metrics:
        parts.append(
            "**Pair classifier: validation pair-ranking AUC per negative reason** (a labelled positive's "
            f"logit above a negative's, within the instance)\n\n{pair_auc_table(model_metrics)}"
        )
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    out_path.write_text("\n\n".join(parts) + "\n")
    return out_path
