"""Evaluation figures: which instances Fig. 6 draws, the bars of the success chart, the PNGs."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pyarrow as pa
import pytest
from PIL import Image
from test_evaluation_tables import trials_of

from phygrasp.evaluation import figures, tables
from phygrasp.network.synthetic import make_tables
from phygrasp.schemas import PREDICTED_AFFORDANCE


def test_figure_instances_takes_hard_test_instances_first_and_is_seeded():
    splits = pa.table(
        {
            "instance_id": [f"i{k}" for k in range(10)],
            "split": ["test"] * 6 + ["train"] * 4,
            "hard": [True, False, True, False, False, False] + [False] * 4,
        }
    )
    chosen = figures.figure_instances(splits, 4, seed=0)
    assert len(chosen) == 4 and set(chosen[:2]) == {"i0", "i2"}
    assert set(chosen) <= {f"i{k}" for k in range(6)}
    assert chosen == figures.figure_instances(splits, 4, seed=0)
    assert len(figures.figure_instances(splits, 20, seed=1)) == 6  # never more than the test set


def test_success_bars_pair_our_rates_with_the_papers(tmp_path):
    sets = {"general": ["a", "b"], "hard": ["b"]}
    trials = {"analytical": trials_of({"a": "1", "b": "01"}), "phygrasp": trials_of({"a": "0", "b": "1"})}
    written, _ = tables.write_tables(trials, sets, tmp_path, ["analytical", "phygrasp"], ["phygrasp"])
    bars = figures.success_bars([written["table1"][0], written["table3"][0]])
    assert len(bars) == 2 * 4  # PhyGrasp is in both tables and drawn once
    row = bars.set_index(["method", "column"]).loc[("Analytical (upper bound)", "general_top1")]
    assert (row.rate, row.paper) == (50.0, 78.0) and row.lo < 50.0 < row.hi
    assert bars.set_index(["method", "column"]).loc[("PhyGrasp", "hard_top1"), "paper"] == 59.7
    path = figures.plot_success_rates([written["table1"][0], written["table3"][0]], tmp_path / "bars.png")
    assert Image.open(path).size[0] > 500


def test_a_rate_of_every_instance_draws_its_bar_although_its_bound_misses_it_by_a_rounding_error(tmp_path):
    sets = {"general": ["a", "b", "c"], "hard": ["a", "b", "c"]}
    trials = {"analytical": trials_of({"a": "1", "b": "1", "c": "1"}), "phygrasp": trials_of({"a": "0", "b": "1"})}
    written, _ = tables.write_tables(trials, sets, tmp_path, ["analytical", "phygrasp"], ["phygrasp"])
    table1 = written["table1"][0]
    text = table1.read_text()
    t = pd.read_csv(table1)
    t.loc[t.key == "analytical", "general_top1_hi"] = 100.0 - 1e-12  # as Wilson's bound at k = n can come out
    t.to_csv(table1, index=False)
    assert text != table1.read_text()
    path = figures.plot_success_rates([table1, written["table3"][0]], tmp_path / "bars.png")
    assert Image.open(path).size[0] > 500


def test_affordance_comparison_draws_a_row_per_instance(tmp_path):
    data = make_tables(n_objects=3, configs=1, n_points=64)
    grasps, clouds = data["grasps"], data["clouds"]
    ids = grasps.column("instance_id").to_pylist()
    predicted = pa.table(
        {"instance_id": ids, "affordance": [np.linspace(0, 1, 64).astype(np.float32).tolist()] * len(ids)},
        schema=PREDICTED_AFFORDANCE,
    )
    one = Image.open(
        figures.render_affordance_comparison(grasps, clouds, {"PhyGrasp": predicted}, ids[:1], tmp_path / "a.png")
    )
    two = Image.open(
        figures.render_affordance_comparison(grasps, clouds, {"PhyGrasp": predicted}, ids[:2], tmp_path / "b.png")
    )
    assert two.size[1] > 1.6 * one.size[1]
    with pytest.raises(ValueError, match="ground-truth"):
        figures.render_affordance_comparison(grasps, clouds, {"PhyGrasp": predicted}, ["nope"], tmp_path / "c.png")
