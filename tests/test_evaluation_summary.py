"""The results summary puts each of our cells beside the paper's value for the same row."""

import pandas as pd
from test_evaluation_tables import trials_of

from phygrasp.evaluation import summary, tables


def test_success_rows_stand_beside_the_papers_row(tmp_path):
    sets = {"general": ["a", "b"], "hard": ["b"]}
    trials = {
        "analytical": trials_of({"a": "1", "b": "1"}),
        "physics_blind": trials_of({"a": "0"}),
        "contact_graspnet": trials_of({"b": "01"}),
    }
    written, _ = tables.write_tables(trials, sets, tmp_path, list(trials), ["physics_blind"])
    md = summary.side_by_side(written["table1"][0], "success").splitlines()
    analytical = next(line for line in md if line.startswith("| Analytical"))
    assert "| 100.0 [" in analytical and analytical.split("|")[3].strip() == "78.0"  # paper's general top-1
    cgn = next(line for line in md if line.startswith("| Contact-GraspNet"))
    assert cgn.split("|")[3].strip() == "56.4"  # stands beside the paper's GraspNet
    blind = next(line for line in md if line.startswith("| Physics-blind"))
    assert blind.split("|")[3].strip() == "–"  # the paper has no such row
    assert len(md) == 2 + 3


def test_summary_lists_sizes_and_every_table(tmp_path):
    sets = {"general": ["a"], "hard": ["a"]}
    written, _ = tables.write_tables({"phygrasp": trials_of({"a": "1"})}, sets, tmp_path, ["phygrasp"], ["phygrasp"])
    per_instance = pd.DataFrame(
        {"method": ["phygrasp"], "set": ["test"], "n": [1], "kld": [0.5], "sim": [0.6], "auc_judd": [0.7]}
    )
    table2 = tables.write_affordance_table(per_instance, tmp_path)[0]
    out = summary.write_summary(
        {
            "table1": written["table1"][0],
            "table3": written["table3"][0],
            "table2": table2,
            "trial_outcomes": written["trial_outcomes"][0],
        },
        {"objects": 3, "test instances": 1},
        tmp_path / "summary.md",
        "seed 0",
    )
    text = out.read_text()
    assert "seed 0" in text and "3 objects, 1 test instances" in text and "Warning" not in text
    assert text.index("Table I:") < text.index("Trial outcomes") < text.index("Table III:") < text.index("Table II:")
    assert "| PhyGrasp | 1 | 100.0 | 0.0 | 0.0 | 0.0 | 0.0 | 0.0 | 0.0 |" in text
    warned = summary.write_summary(
        {"table1": written["table1"][0]},
        {"objects": 3},
        tmp_path / "warned.md",
        "seed 0",
        warnings=["the local judge's answers are degenerate"],
    ).read_text()
    assert (
        warned.index("3 objects")
        < warned.index("> **Warning:** the local judge's answers are degenerate.")
        < warned.index("Table I:")
    )
    assert "| PhyGrasp | test | 1 | 0.5000 | 0.3783 | 0.6000 | 0.7306 | 0.7000 | 0.8545 |" in text


def test_summary_ends_with_the_pair_auc_per_negative_reason(tmp_path):
    sets = {"general": ["a"], "hard": ["a"]}
    written, _ = tables.write_tables({"phygrasp": trials_of({"a": "1"})}, sets, tmp_path, ["phygrasp"], ["phygrasp"])
    models = {
        "full": {"val_pair_auc.all": 0.81234, "val_pair_auc.force": 0.7, "val_pair_auc.pad_collision": float("nan")}
    }
    text = summary.write_summary(
        {"table1": written["table1"][0]}, {"objects": 3}, tmp_path / "summary.md", "seed 0", models
    ).read_text()
    assert text.index("Table I:") < text.index("pair-ranking AUC per negative reason")
    assert "| Variant | all | force | pad_collision | not_antipodal | too_wide |" in text
    assert "| full | 0.812 | 0.700 | – | – | – |" in text


def test_table5_is_written_and_summarised_without_a_paper_counterpart(tmp_path):
    rows = pd.DataFrame(
        [
            {"method": m, "subset": s, "n": 4, "success": 50.0, "slipped": 25.0, "broke": 25.0}
            | {"collision_on_approach": 0.0, "appropriate": a, "force_error_n": e, "mean_force_n": 20.0}
            for m, a, e in (("force_oracle", 100.0, 0.0), ("force_fixed", 25.0, 7.5))
            for s in ("all", "heavy", "fragile")
        ]
    )
    csv, md, tex = tables.write_table(rows, None, tmp_path / "table5_force", "Table V", "force", ["a note."])
    assert "Appropriate force %" in md.read_text() and "a note." in md.read_text() and tex.exists()
    lines = summary.side_by_side(csv, "force").splitlines()
    assert len(lines) == 2 + 6 and lines[2].startswith("| force_oracle | all | 4 | 50.0 |")
    assert lines[-1].endswith("| 25.0 | 7.50 | 20.00 |")
    out = summary.write_summary({"table5_force": csv}, {"objects": 1}, tmp_path / "summary.md", "test")
    assert "**Table V:" in out.read_text()
