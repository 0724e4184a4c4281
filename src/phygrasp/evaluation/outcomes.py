"""How each method's simulated trials ended: the share of every outcome code (``TRIAL_REASONS``)
over all of a method's trials (every rank) on the general test set, so a method's approach-
collision share is generated beside its success rates (``tables.write_tables`` writes it as
``trial_outcomes``). Every rank's approach is checked even with ``evaluation.stop_after_success``
(the ranks after a success are ``after_success`` unless they collide), so the collision share is
the same with and without it.

    outcome_table(trials, instance_ids, methods, evaluated_on) -> DataFrame
    outcome_metrics(table) -> {"trial_outcomes.<method>.<code>": %}
"""

from __future__ import annotations

import pandas as pd
import pyarrow as pa

from phygrasp.schemas import TRIAL_REASONS


def outcome_table(
    trials: dict[str, pa.Table],
    instance_ids: list[str],
    methods: list[str],
    evaluated_on: dict[str, list[str]] | None = None,
) -> pd.DataFrame:
    """One row per method (``key``): its trial count over ``instance_ids`` (those in
    ``evaluated_on`` only, for a method run on a subset) and the share (%) of each outcome code,
    unrounded in ``<code>_pct`` and to one decimal in ``<code>``. An outcome code outside
    ``TRIAL_REASONS`` is an error: the shares would not add up to the whole."""
    rows = []
    for m in methods:
        only = set((evaluated_on or {}).get(m, ())) or None
        ids = [i for i in instance_ids if only is None or i in only]
        df = trials[m].select(["instance_id", "reason"]).to_pandas()
        reasons = df.loc[df.instance_id.isin(ids), "reason"]
        unknown = sorted(set(reasons) - set(TRIAL_REASONS))
        if unknown:
            raise ValueError(f"outcome_table: {m}'s trials have outcome codes outside TRIAL_REASONS: {unknown}")
        counts, n = reasons.value_counts(), len(reasons)
        row = {"source": "ours", "key": m, "trials": n}
        for code in TRIAL_REASONS:
            share = 100.0 * counts.get(code, 0) / n if n else float("nan")
            row |= {f"{code}_pct": share, code: f"{share:.1f}" if n else "n/a"}
        rows.append(row)
    codes = [c for code in TRIAL_REASONS for c in (f"{code}_pct", code)]
    return pd.DataFrame(rows, columns=["source", "key", "trials", *codes])


def outcome_metrics(table: pd.DataFrame) -> dict[str, float]:
    """MLflow metrics of an ``outcome_table``: ``trial_outcomes.<key>.<code>`` -> share (%), for
    every method with trials."""
    return {
        f"trial_outcomes.{r['key']}.{code}": float(r[f"{code}_pct"])
        for _, r in table.iterrows()
        if r["trials"]
        for code in TRIAL_REASONS
    }
