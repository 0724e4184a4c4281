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
