"""Tables I, III and IV-sim (the challenge set) from simulated trials, with Wilson 95% intervals, as csv, md and tex.

Per instance and method: top-1 success = the rank-0 trial succeeded; top-5 success = any of the
trials of rank 0..4 succeeded. An instance of the set with no trial for a method (the method gave
no pair) counts as a failure, so every method is judged on the same instances. Rates are in %,
each with its Wilson score interval (z = 1.96), because the test sets here are small.

The paper's own numbers (``paper``: Tables I to IV of the paper) are typed reference values, written
as a separately labelled block (``source`` = "paper") and never mixed into ours.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa

from phygrasp.evaluation.outcomes import outcome_metrics, outcome_table
from phygrasp.evaluation.paper import (
    COLUMNS,
    PAPER_TABLE_I,
    PAPER_TABLE_II,
    PAPER_TABLE_III,
    paper_table,
)
from phygrasp.schemas import TRIAL_REASONS

Z95 = 1.959963984540054
NAMES = {
    "analytical": "Analytical (upper bound)",
    "physics_blind": "Physics-blind analytical",
    "check_random": "Random pair passing the check (no learning)",
    "check_centroid": "Pair nearest the centroid passing the check (no learning)",
    "contact_graspnet": "Contact-GraspNet (ACRONYM weights)",
    "vgn": "VGN (retrained on our data)",
    "phygrasp": "PhyGrasp",
    "phygrasp_no_local": "w/o Local",
    "phygrasp_no_global": "w/o Global",
    "phygrasp_no_language": "w/o Language",
}
UNCHECKED_SUFFIX = "_unchecked"  # a learned method simulated without the cloud-only pair check
# the rows of Tables I and III in the paper's order, Table I's learning-free check controls after the
# analytical planners (a run's tables keep the methods it simulated)
TABLE_I_ROWS = ["analytical", "physics_blind", "check_random", "check_centroid", "contact_graspnet", "vgn", "phygrasp"]
TABLE_III_ROWS = ["phygrasp_no_local", "phygrasp_no_global", "phygrasp_no_language", "phygrasp"]
NAMES |= {m + UNCHECKED_SUFFIX: f"{NAMES[m]}, no pair check" for m in ("contact_graspnet", "vgn", "phygrasp")}
AFFORDANCE_NAMES = {**NAMES, "physics_blind": "Physics-blind analytical map"}


def wilson(k, n, z: float = Z95) -> tuple[np.ndarray, np.ndarray]:
    """Wilson score interval of k successes in n trials (arrays allowed); (nan, nan) when n = 0."""
    k, n = np.asarray(k, float), np.asarray(n, float)
    with np.errstate(invalid="ignore", divide="ignore"):
        p = k / n
        centre = (p + z * z / (2 * n)) / (1 + z * z / n)
        half = z / (1 + z * z / n) * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return centre - half, centre + half


def instance_success(trials: pa.Table, instance_ids, top_k: int) -> np.ndarray:
    """(len(instance_ids),) bool: some trial of rank < top_k succeeded (False without trials)."""
    df = trials.select(["instance_id", "rank", "success"]).to_pandas()
    ok = df[(df["rank"] < top_k) & df["success"]]["instance_id"].unique()
    return np.isin(np.asarray(list(instance_ids), dtype=object), ok)


def rate(trials: pa.Table, instance_ids, top_k: int) -> dict:
    """Success counts, rate (%) and Wilson interval (%) of top-``top_k`` over ``instance_ids``."""
    hit = instance_success(trials, instance_ids, top_k)
    k, n = int(hit.sum()), len(hit)
    lo, hi = wilson(k, n)
    return {
        "k": k,
        "n": n,
        "rate": 100.0 * k / n if n else float("nan"),
        "lo": 100.0 * float(lo),
        "hi": 100.0 * float(hi),
    }


def _cell(r: dict) -> str:
    return "n/a" if not r["n"] else f"{r['rate']:.1f} [{r['lo']:.1f}, {r['hi']:.1f}]"


def success_table(
    trials: dict[str, pa.Table],
    sets: dict[str, list[str]],
    methods: list[str],
    evaluated_on: dict[str, list[str]] | None = None,
) -> pd.DataFrame:
    """Rows per method, the paper's four columns (general/hard x top-1/top-5): one row of numbers
    per method with k, n, rate, lo, hi for every column, and a formatted ``cell`` per column.
    A method in ``evaluated_on`` (too slow for the whole test set) is scored on those instances
    of each set only, so its n is smaller rather than its misses counted as failures."""
    rows = []
    for m in methods:
        row = {"source": "ours", "key": m, "method": NAMES.get(m, m)}
        only = set((evaluated_on or {}).get(m, ())) or None
        for subset, k in COLUMNS:
            ids = sets[subset] if only is None else [i for i in sets[subset] if i in only]
            r = rate(trials[m], ids, k)
            key = f"{subset}_top{k}"
            row.update({f"{key}_{f}": r[f] for f in ("rate", "lo", "hi", "k", "n")})
            row[key] = _cell(r)
        rows.append(row)
    columns = ["source", "key", "method"] + [
        f"{s}_top{k}{f}" for s, k in COLUMNS for f in ("_rate", "_lo", "_hi", "_k", "_n", "")
    ]
    return pd.DataFrame(rows, columns=columns)


def tracked_metrics(ours: pd.DataFrame, table: str) -> dict[str, float]:
    """MLflow metrics of our rows of a success or challenge table: ``<table>.<method key>[.<condition>].<column>``
    -> rate (%), for every ``*_rate`` column."""
    out = {}
    for _, row in ours.iterrows():
        stem = ".".join([table, row["key"], *([row["condition"]] if "condition" in row else [])])
        for col in ours.columns:
            if col.endswith("_rate") and np.isfinite(row[col]):
                out[f"{stem}.{col[:-5]}"] = float(row[col])
    return out


def challenge_table(
    trials: dict[str, pa.Table],
    twins: pd.DataFrame,
    methods: list[str],
    top_k: int = 5,
    evaluated_on: dict[str, list[str]] | None = None,
) -> pd.DataFrame:
    """Table IV-sim: per method and condition (normal, challenging), top-1 and top-``top_k``
    success (%) per challenge pattern over the kept twins (``twins``: CHALLENGE_TWINS rows), with
    Wilson intervals; a method in ``evaluated_on`` is scored on those instances only."""
    from phygrasp.materials.challenge import CONDITIONS, PATTERNS

    kept = twins[twins.kept]
    rows = []
    for m in methods:
        only = set((evaluated_on or {}).get(m, ())) or None
        for condition in CONDITIONS:
            row = {"source": "ours", "key": m, "method": NAMES.get(m, m), "condition": condition}
            for pattern in PATTERNS:
                ids = kept[(kept.pattern == pattern) & (kept.condition == condition)].instance_id
                ids = sorted(i for i in ids if only is None or i in only)
                for k in (1, top_k):
                    r, col = rate(trials[m], ids, k), f"{pattern}_top{k}"
                    row.update({f"{col}_{f}": r[f] for f in ("rate", "lo", "hi", "k", "n")})
                    row[col] = _cell(r)
            rows.append(row)
    return pd.DataFrame(rows)


def rate_columns(df: pd.DataFrame) -> list[str]:
    """The formatted cell columns of a table's rows (those with a ``<column>_rate`` twin), in order."""
    return [c for c in df.columns if f"{c}_rate" in df.columns]


def column_header(column: str) -> str:
    """ "fragile_body_top5" -> "Fragile body top-5"."""
    name, k = column.rsplit("_top", 1)
    return f"{name.replace('_', ' ').capitalize()} top-{k}"


def challenge_columns(top_k: int = 5) -> list[str]:
    """Table IV-sim's columns: every pattern's top-1 and top-``top_k``."""
    from phygrasp.materials.challenge import PATTERNS

    return [f"{p}_top{k}" for p in PATTERNS for k in (1, top_k)]


def _markdown(df: pd.DataFrame, cols: list[str], headers: list[str]) -> str:
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    rows = df.reindex(columns=cols).itertuples(index=False)
    lines += ["| " + " | ".join("–" if pd.isna(v) else str(v) for v in row) + " |" for row in rows]
    return "\n".join(lines)


def _latex(df: pd.DataFrame, cols: list[str], headers: list[str]) -> str:
    def esc(s):
        return str(s).replace("&", r"\&").replace("%", r"\%").replace("_", r"\_")

    lines = [r"\begin{tabular}{l" + "c" * (len(cols) - 1) + "}", r"\toprule", " & ".join(headers) + r" \\", r"\midrule"]
    lines += [" & ".join(esc(v) for v in row) + r" \\" for row in df.reindex(columns=cols).itertuples(index=False)]
    return "\n".join(lines + [r"\bottomrule", r"\end{tabular}"])


def subset_notes(ours: pd.DataFrame, evaluated_on: dict[str, list[str]] | None) -> list[str]:
    """One line per row of ``ours`` scored on a subset, saying on how many instances."""
    keys = set(evaluated_on or {})
    return [
        f"{r['method']}: evaluated on a seeded subset of the test objects (general n = {r['general_top1_n']}, "
        f"hard n = {r['hard_top1_n']}); its rates are over that subset."
        for _, r in ours.iterrows()
        if r["key"] in keys
    ]


def write_table(
    ours: pd.DataFrame, paper: pd.DataFrame | None, out_stem: Path, title: str, kind: str, notes: list[str] = ()
) -> list[Path]:
    """``out_stem``.csv (ours and paper rows, all numbers), .md and .tex (ours, then the paper's
    numbers as a separately labelled reference block; none when ``paper`` is None). ``kind``:
    "success" (Tables I, III), "affordance" (Table II), "challenge" (Table IV-sim), "outcomes"
    (``outcomes.outcome_table``) or "force" (Table V, ``force_table.force_table``)."""
    out_stem = Path(out_stem)
    out_stem.parent.mkdir(parents=True, exist_ok=True)
    note = (
        "Success % with Wilson 95% interval [lo, hi]; top-1: the rank-0 grasp held; top-5: any of the "
        "first five held; an instance without grasps counts as a failure."
    )
    if kind == "success":
        cols = ["method"] + [f"{s}_top{k}" for s, k in COLUMNS]
        headers = ["Method", "General top-1", "General top-5", "Hard top-1", "Hard top-5"]
    elif kind == "affordance":
        cols = ["method", "set", "n", "kld", "sim", "auc_judd"]
        headers = ["Method", "Set", "n", "KLD (lower better)", "SIM", "AUC-Judd"]
        note = (
            "Per-point affordance map vs the analytical ground truth, mean over instances (FACTS.md §5: both "
            "maps clipped to [0, 1] and sum-normalised; SIM without min-max normalisation, as the authors)."
        )
    elif kind == "outcomes":
        cols = ["method", "trials", *TRIAL_REASONS]
        headers = ["Method", "Trials", *(f"{code} %" for code in TRIAL_REASONS)]
        note = (
            "Shares of all of a method's trials, every rank of its top-5; a method run on a subset of "
            "the test objects is counted on that subset. after_success: the approach was clear but the "
            "trial was not stepped further, since a higher rank of the instance had already succeeded "
            "(evaluation.stop_after_success; top-k success and the collision share are unchanged by it)."
        )
    elif kind == "force":
        cols = ["method", "subset", "n", "success", "slipped", "broke", "collision_on_approach"]
        cols += ["appropriate", "force_error_n", "mean_force_n"]
        headers = ["Method", "Subset", "n", "Success %", "Slipped %", "Broke %", "Collision %"]
        headers += ["Appropriate force %", "Force error N", "Mean force N"]
        note = (
            "Top-1 trials, one pair per instance. The force_* rows and the learned *_force_shared rows grasp "
            "by the same pair (the first of the instance's force-aware positives in a seeded order), so they "
            "differ in the grip force alone; a variant's *_fixed and *_force rows grasp by its own top-1 pair "
            "at the grip force and at its force head's. Appropriate: the force lies in the pair's admissible "
            "squeeze interval [s_min, min(s_max, max_force)] (a pair that holds at no squeeze: never); force "
            "error: its distance to that interval, over the pairs that have one."
        )
    else:
        pattern_cols = rate_columns(ours)  # challenge_columns
        cols = ["method", "condition", *pattern_cols]
        headers = ["Method", "Condition", *(column_header(c) for c in pattern_cols)]
    note = " ".join([note, *notes])
    csv = out_stem.with_suffix(".csv")
    pd.concat([ours, paper], ignore_index=True).to_csv(csv, index=False)  # concat skips a None paper
    md = out_stem.with_suffix(".md")
    reference = (
        ""
        if paper is None
        else f"\n## Reference: the paper's reported numbers (typed from the paper, not computed "
        f"here)\n\n{_markdown(paper, cols, headers)}\n"
    )
    md.write_text(f"# {title}\n\n{note}\n\n{_markdown(ours, cols, headers)}\n{reference}")
    tex = out_stem.with_suffix(".tex")
    reference = (
        "" if paper is None else f"\n% Reference: the paper's reported numbers\n{_latex(paper, cols, headers)}\n"
    )
    tex.write_text(f"% {title}. {note}\n{_latex(ours, cols, headers)}\n{reference}")
    return [csv, md, tex]


def table_rows(methods) -> tuple[list[str], list[str]]:
    """Table I's and Table III's rows among ``methods``, in the paper's order."""
    return [m for m in TABLE_I_ROWS if m in methods], [m for m in TABLE_III_ROWS if m in methods]


def write_tables(
    trials: dict[str, pa.Table],
    sets: dict[str, list[str]],
    out_dir: Path,
    main_methods: list[str],
    ablation_methods: list[str],
    evaluated_on: dict[str, list[str]] | None = None,
    check_pairs: list[tuple[str, str]] = (),
) -> tuple[dict[str, list[Path]], dict[str, float]]:
    """Tables I and III under ``out_dir``; methods in
    ``evaluated_on`` are scored on those instances only (``success_table``). ``check_pairs``
    (unchecked, checked) method pairs give the companion table ``table1_check``: each learned
    method without, then with the cloud-only pair check (an empty table when none). The trials of
    all these methods on the general set make ``trial_outcomes`` (``outcomes.outcome_table``). Returns
    (table name -> written paths, MLflow metrics of every table, see ``tracked_metrics``)."""
    out_dir = Path(out_dir)
    ours = {
        "table1": success_table(trials, sets, main_methods, evaluated_on),
        "table3": success_table(trials, sets, ablation_methods, evaluated_on),
    }
    written = {
        "table1": write_table(
            ours["table1"],
            paper_table(PAPER_TABLE_I),
            out_dir / "table1",
            "Table I: simulated grasp success on the general and hard test sets",
            "success",
            subset_notes(ours["table1"], evaluated_on),
        ),
        "table3": write_table(
            ours["table3"],
            paper_table(PAPER_TABLE_III),
            out_dir / "table3",
            "Table III: ablations of the bridge network",
            "success",
        ),
    }
    check_rows = [m for pair in check_pairs for m in pair]
    ours["table1_check"] = success_table(trials, sets, check_rows, evaluated_on)
    written["table1_check"] = write_table(
        ours["table1_check"],
        None,
        out_dir / "table1_check",
        "Table I-check: learned methods without and with the cloud-only pair check",
        "success",
        subset_notes(ours["table1_check"], evaluated_on),
    )
    # every simulated method's trials, the unchecked ones too: what the pair check does to collisions
    outcome_rows = list(dict.fromkeys([*main_methods, *ablation_methods, *check_rows]))
    outcomes = outcome_table(trials, sets["general"], outcome_rows, evaluated_on)
    outcomes.insert(2, "method", [NAMES.get(m, m) for m in outcomes.key])
    written["trial_outcomes"] = write_table(
        outcomes,
        None,
        out_dir / "trial_outcomes",
        "Trial outcomes: how the simulated trials of the general test set ended (% of each method's trials)",
        "outcomes",
    )
    metrics = {k: v for name, df in ours.items() for k, v in tracked_metrics(df, name).items()}
    metrics |= outcome_metrics(outcomes)
    return written, metrics


def affordance_table(summary: pd.DataFrame) -> pd.DataFrame:
    """Table II rows from ``phygrasp.metrics.summarise`` output, methods named, metrics rounded."""
    out = summary.copy()
    out["method"] = out["method"].map(lambda m: AFFORDANCE_NAMES.get(m, m))
    for k in ("kld", "sim", "auc_judd"):
        out[k] = out[k].round(4)
    return out


def write_affordance_table(summary: pd.DataFrame, out_dir: Path, map_smoothing_rel: float = 0.0) -> list[Path]:
    """Table II as ``out_dir``/table2.{csv,md,tex}, with the paper's values as a reference block;
    ``map_smoothing_rel``: the inference's smoothing of the bridge network's maps, stated in the note."""
    paper = pd.DataFrame(
        [
            {"method": m, "set": "test", "n": None, "kld": v[0], "sim": v[1], "auc_judd": v[2], "source": "paper"}
            for m, v in PAPER_TABLE_II.items()
        ]
    )
    ours = affordance_table(summary).assign(source="ours")
    return write_table(
        ours,
        paper,
        Path(out_dir) / "table2",
        "Table II: predicted affordance maps vs the analytical ground truth",
        "affordance",
        [
            f"The bridge network's maps (PhyGrasp and its ablations) are averaged over the cloud with a "
            f"Gaussian of sigma = {map_smoothing_rel:g} x the cloud's bounding-box diagonal (inference.map_smoothing_rel), "
            f"as the grasps are chosen from them."
        ]
        if map_smoothing_rel > 0
        else [],
    )
