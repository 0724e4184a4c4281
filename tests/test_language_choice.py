"""The language-choice table: each retrained full model's top-1 and SIM on the same validation
set (never the test set), its gap to w/o Language, and the probe of the same (layer, pooling) beside it."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pyarrow as pa
import pytest

from phygrasp import metrics
from phygrasp.evaluation.language_choice import NO_LANGUAGE, choice_rows, write_language_choice
from phygrasp.schemas import PREDICTED_AFFORDANCE, SIM_TRIALS

TEST = ["t0", "t1", "t2", "t3"]  # the scored (validation) instances; t0, t1 in its hard set
SPLITS = pd.DataFrame(
    {
        "instance_id": ["a", "b", "c", *TEST],
        "split": ["train", "train", "test", *["val"] * 4],
        "hard": [False, False, False, True, True, False, False],
    }
)
TRUTH_MAP = [1.0, 0.0, 0.0, 0.0]


def trials(top1: str, method: str) -> pa.Table:
    """top1: a 1/0 per test instance, its rank-0 trial's outcome."""
    return pa.Table.from_pylist(
        [
            {
                "instance_id": i,
                "method": method,
                "rank": 0,
                "success": c == "1",
                "reason": "x",
                "max_force_per_part": [1.0],
                "lift_height": 0.1,
                "grip_force": 20.0,
                "duration_s": 0.01,
            }
            for i, c in zip(TEST, top1)
        ],
        schema=SIM_TRIALS,
    )


def maps(per_instance: dict[str, list[float]]) -> pa.Table:
    return pa.Table.from_pylist(
        [{"instance_id": i, "affordance": per_instance.get(i, TRUTH_MAP)} for i in TEST], schema=PREDICTED_AFFORDANCE
    )


@pytest.fixture
def rows():
    uniform = [0.25] * 4
    truth = pa.table({"instance_id": TEST, "affordance": [TRUTH_MAP] * 4})
    probes = pd.DataFrame(
        {
            "feature": ["sweep"] * 3 + ["pipeline"],
            "layer": [19, 19, 6, 19],
            "pooling": ["mean", "mean", "last", "mean"],
            "configured": [True, True, False, True],
            "target": ["densest", "most_fragile", "densest", "densest"],
            "accuracy": [0.5, 0.4, 0.3, 0.9],
        }
    )
    return choice_rows(
        trials={
            "6-last": trials("0101", "full@6-last"),
            "19-mean": trials("1110", "phygrasp"),
            NO_LANGUAGE: trials("0110", "phygrasp_no_language"),
        },
        maps={
            "6-last": maps({"t2": uniform, "t3": uniform}),
            "19-mean": maps({}),
            NO_LANGUAGE: maps(dict.fromkeys(TEST, uniform)),
        },
        truth=truth,
        splits=SPLITS,
        configured="19-mean",
        probes=probes,
    )


def test_each_choice_is_scored_on_the_same_test_set_against_no_language(rows):
    rows = rows.set_index("choice")
    assert list(rows.index) == ["19-mean", "6-last", NO_LANGUAGE]  # configured first, w/o Language last
    assert rows.loc["19-mean", "configured"] and not rows.loc["6-last", "configured"]
    assert (rows.loc["19-mean", "layer"], rows.loc["6-last", "pooling"]) == (19, "last")
    assert rows.general_top1_rate.tolist() == [75.0, 50.0, 50.0] and rows.hard_top1_rate.tolist() == [100.0, 50.0, 50.0]
    assert rows.loc["19-mean", "gap_general_top1_rate"] == 25.0 and rows.loc["19-mean", "gap_hard_top1_rate"] == 50.0
    assert (rows.loc[NO_LANGUAGE, [c for c in rows if c.startswith("gap_")]] == 0).all()
    uniform_sim = metrics.sim(np.array([[0.25] * 4]), np.array([TRUTH_MAP]))[0]
    assert uniform_sim < 1
    # 6-last predicts the truth on the hard instances, the uniform map on the other two
    assert rows.loc["6-last", "hard_sim"] == pytest.approx(1.0)
    assert rows.loc["6-last", "sim"] == pytest.approx((2 + 2 * uniform_sim) / 4)
    assert rows.loc["6-last", "gap_hard_sim"] == pytest.approx(1.0 - uniform_sim)
    assert (rows.n_train == 2).all()


def test_the_sweep_probe_of_the_same_layer_and_pooling_stands_beside_it(rows, tmp_path):
    rows = rows.set_index("choice")
    assert rows.loc["19-mean", "probe_densest"] == 0.5  # the sweep's, not the pipeline feature's 0.9
    assert rows.loc["6-last", "probe_densest"] == 0.3 and np.isnan(rows.loc["6-last", "probe_most_fragile"])
    csv, md = write_language_choice(rows.reset_index(), tmp_path / "language_choice")
    text = md.read_text()
    assert "| layer 19, mean (configured: the main run's PhyGrasp) | 0.400 / 0.500 / n/a | 75.0 [" in text
    assert "| w/o Language (neutral sentence) |  | 50.0 [" in text and "| +25.0 |" in text
    assert "validation set (4 instances of objects unseen in training, its hard set 2)" in text
    assert pd.read_csv(csv).choice.tolist() == ["19-mean", "6-last", NO_LANGUAGE]


def test_a_trial_on_an_instance_outside_the_validation_set_is_refused(rows):
    uniform = [0.25] * 4
    truth = pa.table({"instance_id": TEST, "affordance": [TRUTH_MAP] * 4})
    on_test = pa.concat_tables([trials("1111", "full@19-mean"), trials("1", "full@19-mean").slice(0, 1)])
    on_test = on_test.set_column(0, "instance_id", pa.array([*TEST, "c"]))  # "c" is a test instance
    with pytest.raises(ValueError, match="outside the val set"):
        choice_rows(
            {"19-mean": on_test, NO_LANGUAGE: trials("0000", "nl")},
            {"19-mean": maps({}), NO_LANGUAGE: maps({i: uniform for i in TEST})},
            truth,
            SPLITS,
            "19-mean",
            None,
        )
