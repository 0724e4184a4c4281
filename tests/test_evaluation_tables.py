"""Success tables: Wilson intervals, top-1 / top-5 semantics, layouts and files."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pyarrow as pa
import pytest

from phygrasp.evaluation import paper, tables
from phygrasp.schemas import SIM_TRIALS


def trials_of(outcomes: dict[str, str], method: str = "m") -> pa.Table:
    """outcomes: instance id -> per-rank string of 1/0 (success per rank)."""
    rows = [
        {
            "instance_id": iid,
            "method": method,
            "rank": r,
            "success": c == "1",
            "reason": "success" if c == "1" else "slipped",
            "max_force_per_part": [1.0],
            "lift_height": 0.1,
            "grip_force": 20.0,
            "duration_s": 0.01,
        }
        for iid, s in outcomes.items()
        for r, c in enumerate(s)
    ]
    return pa.Table.from_pylist(rows, schema=SIM_TRIALS)


def test_wilson_matches_hand_values():
    lo, hi = tables.wilson(8, 10)
    assert (float(lo), float(hi)) == pytest.approx((0.4902, 0.9433), abs=5e-5)  # textbook 8/10
    lo, hi = tables.wilson(0, 5)
    assert float(lo) == pytest.approx(0.0, abs=1e-12) and float(hi) == pytest.approx(0.4345, abs=5e-5)
    lo, hi = tables.wilson(np.array([5, 50]), np.array([10, 100]))  # more data, narrower, same centre
    assert hi[1] - lo[1] < hi[0] - lo[0]
    assert np.isnan(tables.wilson(0, 0)).all()


def test_top1_is_rank0_top5_is_any_of_first_five_missing_is_failure():
    t = trials_of({"a": "10000", "b": "00010", "c": "000001", "d": "0"})
    ids = ["a", "b", "c", "d", "e"]  # e: no trials at all
    assert tables.instance_success(t, ids, 1).tolist() == [True, False, False, False, False]
    assert tables.instance_success(t, ids, 5).tolist() == [True, True, False, False, False]  # c's hit is rank 5
    r = tables.rate(t, ids, 5)
    assert (r["k"], r["n"], r["rate"]) == (2, 5, 40.0)
    assert r["lo"] < 40.0 < r["hi"]


def test_table_layout_has_every_method_and_four_columns(tmp_path):
    sets = {"general": ["a", "b", "c", "d"], "hard": ["c", "d"]}
    trials = {
        "analytical": trials_of({"a": "1", "b": "01", "c": "1", "d": "0"}),
        "physics_blind": trials_of({"a": "0"}),
        "contact_graspnet": trials_of({}),
        "phygrasp": trials_of({"c": "00001"}),
    }
    ours = tables.success_table(trials, sets, list(trials))
    assert ours["method"].tolist() == [tables.NAMES[m] for m in trials]
    assert "Contact-GraspNet (ACRONYM weights)" in ours["method"].tolist()
    for subset, k in paper.COLUMNS:
        assert f"{subset}_top{k}" in ours and f"{subset}_top{k}_lo" in ours
    row = ours.set_index("method").loc["Analytical (upper bound)"]
    assert (row["general_top1_rate"], row["general_top5_rate"], row["hard_top1_rate"], row["hard_top5_rate"]) == (
        50.0,
        75.0,
        50.0,
        50.0,
    )
    assert ours.set_index("method").loc["PhyGrasp", "hard_top5_rate"] == 50.0
    paths = tables.write_table(ours, paper.paper_table(paper.PAPER_TABLE_I), tmp_path / "table1", "Table I", "success")
    assert [p.suffix for p in paths] == [".csv", ".md", ".tex"]
    csv = pd.read_csv(paths[0])
    assert csv.groupby("source").size().to_dict() == {"ours": 4, "paper": 4}
    assert csv.set_index("method").loc["GraspNet", "general_top1_rate"] == 56.4
    md = paths[1].read_text()
    assert md.index("| Analytical (upper bound) |") < md.index("Reference: the paper") < md.index("| GraspNet |")
    assert "General top-1 | General top-5 | Hard top-1 | Hard top-5" in md
    assert r"\begin{tabular}" in paths[2].read_text()


def test_challenge_table_scores_kept_twins_per_pattern_and_condition(tmp_path):
    import pandas as pd

    from phygrasp.materials.challenge import PATTERNS

    rows = [
        {"instance_id": f"{p}{t}:{c}", "object_id": f"o{t}", "pattern": p, "twin": t, "condition": c, "kept": t < 4}
        for p in PATTERNS
        for t in range(5)
        for c in ("normal", "challenging")
    ]
    twins = pd.DataFrame(rows)
    # every normal twin holds; the challenging ones only on the slippery body, and twin 4 (left out) always
    ok = {
        r["instance_id"]: "1" if r["condition"] == "normal" or "slippery" in r["pattern"] or r["twin"] == 4 else "0"
        for r in rows
    }
    t = tables.challenge_table({"phygrasp": trials_of(ok)}, twins, ["phygrasp"], top_k=5)
    assert t["condition"].tolist() == ["normal", "challenging"]
    ch = t.set_index("condition").loc["challenging"]
    assert (ch["fragile_body_top1_rate"], ch["slippery_body_top5_rate"], ch["heavy_end_top1_n"]) == (0.0, 100.0, 4)
    # a subset-only method is scored on its instances alone
    only = tables.challenge_table(
        {"phygrasp": trials_of(ok)}, twins, ["phygrasp"], 5, {"phygrasp": ["heavy_end0:normal"]}
    )
    assert only.set_index("condition").loc["normal", "heavy_end_top1_n"] == 1
    paths = tables.write_table(t, paper.paper_challenge_table(), tmp_path / "t4", "Table IV-sim", "challenge")
    md = paths[1].read_text()
    assert "| Method | Condition | Fragile body top-1 | Fragile body top-5 | Slippery body top-1 |" in md
    paper_rows = pd.read_csv(paths[0]).query("source == 'paper'").set_index(["method", "condition"])
    assert paper_rows.loc[("PhyGrasp", "challenging"), "fragile_body_top5_rate"] == 60.0  # the banana's 3 of 5


def test_table2_lists_every_method_and_set_with_the_paper_block(tmp_path):
    import pandas as pd

    from phygrasp.evaluation.tables import write_affordance_table

    summary = pd.DataFrame(
        [
            {"method": "phygrasp", "set": "test", "n": 10, "kld": 0.5, "sim": 0.7, "auc_judd": 0.8},
            {"method": "physics_blind", "set": "test", "n": 10, "kld": 1.0, "sim": 0.5, "auc_judd": 0.6},
            {"method": "phygrasp", "set": "hard", "n": 3, "kld": 0.6, "sim": 0.6, "auc_judd": 0.7},
        ]
    )
    csv, md, tex = write_affordance_table(summary, tmp_path)
    table = pd.read_csv(csv)
    assert set(table[table.source == "ours"].method) == {"PhyGrasp", "Physics-blind analytical map"}
    assert set(table[table.source == "paper"].method) == {"VGN", "PhyGrasp"}
    text = md.read_text()
    assert "| PhyGrasp | hard | 3 | 0.6 | 0.6 | 0.7 |" in text and "AUC-Judd" in text
    assert r"\begin{tabular}" in tex.read_text()
    assert "Gaussian" not in text  # raw maps: no smoothing note
    smoothed = write_affordance_table(summary, tmp_path / "smoothed", map_smoothing_rel=0.02)[1].read_text()
    assert "sigma = 0.02 x the cloud's bounding-box diagonal" in smoothed


def test_tracked_metrics_name_every_rate_by_table_method_and_column():
    sets = {"general": ["a", "b"], "hard": ["b"]}
    ours = tables.success_table({"phygrasp": trials_of({"a": "1", "b": "0"})}, sets, ["phygrasp"])
    metrics = tables.tracked_metrics(ours, "table1")
    assert metrics == {
        "table1.phygrasp.general_top1": 50.0,
        "table1.phygrasp.general_top5": 50.0,
        "table1.phygrasp.hard_top1": 0.0,
        "table1.phygrasp.hard_top5": 0.0,
    }


def test_a_method_run_on_a_subset_is_scored_on_that_subset_only(tmp_path):
    sets = {"general": ["a", "b", "c", "d"], "hard": ["c", "d"]}
    trials = {"contact_graspnet": trials_of({"a": "1", "c": "0"}), "analytical": trials_of({"a": "1", "c": "1"})}
    written, metrics = tables.write_tables(
        trials,
        sets,
        tmp_path,
        ["analytical", "contact_graspnet"],
        ["analytical"],
        evaluated_on={"contact_graspnet": ["a", "c"]},
    )
    df = pd.read_csv(written["table1"][0]).set_index("method")
    cgn = df.loc["Contact-GraspNet (ACRONYM weights)"]
    assert (cgn.general_top1_n, cgn.general_top1_rate, cgn.hard_top1_n, cgn.hard_top1_rate) == (2, 50.0, 1, 0.0)
    assert df.loc["Analytical (upper bound)", "general_top1_n"] == 4  # everyone else: the whole set
    assert "general n = 2, hard n = 1" in written["table1"][1].read_text()
    assert metrics["table1.contact_graspnet.general_top1"] == 50.0


def test_trial_outcomes_share_every_code_over_the_general_set_and_a_subset(tmp_path):
    from phygrasp.evaluation import outcomes

    trials = trials_of({"a": "10", "b": "00", "c": "1", "h": "0"})
    reasons = trials.column("reason").to_pylist()
    reasons[1] = "collision_on_approach"  # a's rank 1; b slipped twice, h once (h not in the set)
    trials = trials.set_column(trials.schema.get_field_index("reason"), "reason", pa.array(reasons))
    sets = {"general": ["a", "b", "c"], "hard": ["c"]}
    written, metrics = tables.write_tables(
        {"phygrasp": trials, "vgn": trials},
        sets,
        tmp_path,
        ["vgn", "phygrasp"],
        ["phygrasp"],
        evaluated_on={"vgn": ["c"]},
    )
    df = pd.read_csv(written["trial_outcomes"][0])
    assert list(df.key) == ["vgn", "phygrasp"] and list(df.trials) == [1, 5]
    phy = df.set_index("key").loc["phygrasp"]
    assert (phy.success_pct, phy.collision_on_approach_pct, phy.slipped_pct) == pytest.approx((40.0, 20.0, 40.0))
    assert df.filter(like="_pct").sum(axis=1).tolist() == pytest.approx([100.0, 100.0])
    assert metrics["trial_outcomes.phygrasp.collision_on_approach"] == pytest.approx(20.0)
    assert metrics["trial_outcomes.vgn.success"] == pytest.approx(100.0)  # c only
    md = written["trial_outcomes"][1].read_text()
    assert "| PhyGrasp | 5 | 40.0 | 40.0 | 0.0 | 20.0 | 0.0 | 0.0 | 0.0 |" in md
    bad = trials.set_column(trials.schema.get_field_index("reason"), "reason", pa.array(["exploded"] * len(reasons)))
    with pytest.raises(ValueError, match="exploded"):
        outcomes.outcome_table({"m": bad}, ["a"], ["m"])


def test_wilson_edges_match_the_closed_form():
    z2 = tables.Z95**2
    assert tables.Z95 == pytest.approx(1.959964, abs=1e-6)  # the two-sided 95% normal quantile
    for n in (1, 3, 5, 20):
        # p = 0: [0, z^2 / (n + z^2)]; p = 1: [n / (n + z^2), 1]
        lo, hi = tables.wilson(0, n)
        assert float(lo) == pytest.approx(0.0, abs=1e-12) and float(hi) == pytest.approx(z2 / (n + z2), rel=1e-12)
        lo, hi = tables.wilson(n, n)
        assert float(lo) == pytest.approx(n / (n + z2), rel=1e-12) and float(hi) == pytest.approx(1.0, abs=1e-12)
    # n = 1: [0, .79345] and [.20655, 1]; n = 3: 1/3 -> [.06149, .79234], 2/3 -> [.20766, .93851]
    assert float(tables.wilson(0, 1)[1]) == pytest.approx(0.79345, abs=5e-6)
    assert float(tables.wilson(1, 1)[0]) == pytest.approx(0.20655, abs=5e-6)
    lo, hi = tables.wilson(np.array([1, 2]), np.array([3, 3]))
    assert lo == pytest.approx([0.061492, 0.207660], abs=5e-7) and hi == pytest.approx([0.792340, 0.938508], abs=5e-7)
    # against (k + z^2/2 -+ z sqrt(k (n - k) / n + z^2 / 4)) / (n + z^2) on every k of a small n
    k, n = np.arange(8), 7
    centre, half = k + z2 / 2, tables.Z95 * np.sqrt(k * (n - k) / n + z2 / 4)
    lo, hi = tables.wilson(k, np.full(8, n))
    assert lo == pytest.approx((centre - half) / (n + z2), abs=1e-12)
    assert hi == pytest.approx((centre + half) / (n + z2), abs=1e-12)
    assert np.allclose(lo + hi[::-1], 1.0)  # symmetric in k <-> n - k


def test_top_k_counts_any_success_among_the_first_k_ranks_only():
    t = trials_of(
        {
            "at_k": "00001",  # success at rank 4, the 5th trial: counts for k = 5, not k = 4
            "after_k": "000001",  # success at rank 5, the 6th trial: never counts for k = 5
            "short_hit": "01",  # 2 trials, fewer than k, one success
            "short_miss": "00",  # 2 trials, no success
            "first": "1",  # top-1 success
            "late_only": "0000000001",
        }
    )
    ids = ["at_k", "after_k", "short_hit", "short_miss", "first", "late_only", "no_trials"]
    assert tables.instance_success(t, ids, 5).tolist() == [True, False, True, False, True, False, False]
    assert tables.instance_success(t, ids, 4).tolist() == [False, False, True, False, True, False, False]
    assert tables.instance_success(t, ids, 6).tolist() == [True, True, True, False, True, False, False]
    assert tables.instance_success(t, ids, 1).tolist() == [False, False, False, False, True, False, False]
    # the rows' order does not matter, only their rank
    shuffled = t.take(np.random.default_rng(0).permutation(t.num_rows))
    assert tables.instance_success(shuffled, ids, 5).tolist() == tables.instance_success(t, ids, 5).tolist()
    # trials of instances outside the set are ignored; the rate is over the set: 3 of 7 at k = 5
    r = tables.rate(t, ids, 5)
    lo, hi = tables.wilson(3, 7)
    assert (r["k"], r["n"]) == (3, 7) and r["rate"] == pytest.approx(300 / 7)
    assert (r["lo"], r["hi"]) == pytest.approx((100 * float(lo), 100 * float(hi)))
    assert tables.rate(t, ["short_miss"], 5)["rate"] == 0.0 and tables.rate(t, ["first"], 1)["rate"] == 100.0
    empty = tables.rate(t, [], 5)
    assert (empty["k"], empty["n"]) == (0, 0) and np.isnan([empty["rate"], empty["lo"], empty["hi"]]).all()
