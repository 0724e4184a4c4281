"""The paper-scale projection: each rule's measured cost split into start-up per job and work that
scales with the rule's unit."""

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import yaml
from conftest import REPO

from phygrasp.config import validate
from phygrasp.projection import RULE_UNITS, Units, project, projection_table, run_units, target_units

RUN = Units(
    objects=100,
    instances=1000,
    labelled=700,
    train=500,
    test=150,
    test_objects=80,
    epochs=40,
    cgn_objects=20,
    pretrain_objects=75,
    challenge_objects=80,
    force_objects=80,
)


def benchmark_rows(rows):
    return pd.DataFrame(
        [
            {"job": f"{stage}/{rule}-{i}", "stage": stage, "rule": rule, "cpu_time": cpu}
            for i, (stage, rule, cpu) in enumerate(rows)
        ]
    )


def test_work_scales_with_the_rules_unit_and_start_up_with_the_jobs():
    jobs = benchmark_rows(
        [
            ("grasps", "label_grasps", 105.0),
            ("grasps", "label_grasps", 105.0),
            ("evaluation", "summarise_results", 5.0),
            ("network", "train_bridge", 405.0),
        ]
    )
    target = Units(
        objects=1000,
        instances=10_000,
        labelled=7000,
        train=5000,
        test=1500,
        test_objects=500,
        epochs=20,
        cgn_objects=20,
        pretrain_objects=150,
        challenge_objects=100,
        force_objects=100,
    )
    out = project(jobs, RUN, target, {"label_grasps": 8, "summarise_results": 1, "train_bridge": 1}).set_index("rule")
    startup = 5.0  # the cheapest job
    assert out.loc["label_grasps", "core_h_target"] * 3600 == pytest.approx(8 * startup + 2 * 100.0 * 10)
    assert out.loc["summarise_results", "core_h_target"] * 3600 == pytest.approx(5.0)  # fixed-size work
    # training grows with train instances x epochs: 10x the instances, half the epochs
    assert out.loc["train_bridge", "core_h_target"] * 3600 == pytest.approx(startup + 400.0 * 5)
    assert RULE_UNITS["train_bridge"] == "train_epochs" and "summarise_results" not in RULE_UNITS


def test_a_rule_missing_from_the_target_dag_costs_nothing_there():
    jobs = benchmark_rows([("scaling", "train_bridge_fraction", 50.0), ("network", "train_bridge", 100.0)])
    out = project(jobs, RUN, RUN, {"train_bridge": 1})
    assert list(out.rule) == ["train_bridge"]
    assert "**" in projection_table(out, RUN, RUN)


def test_run_units_count_the_runs_tables(tmp_path):
    for folder, n in (("objects", 3), ("instances", 7)):
        (tmp_path / folder).mkdir()
        pq.write_table(pa.table({"x": list(range(n))}), tmp_path / folder / "shard-0.parquet")
        pq.write_table(pa.table({"x": [0]}), tmp_path / folder / "shard-1.parquet")
    (tmp_path / "splits").mkdir()
    pq.write_table(
        pa.table({"object_id": ["a", "a", "b", "c", "c"], "split": ["test", "test", "train", "test", "val"]}),
        tmp_path / "splits" / "splits.parquet",
    )
    cfg = validate(yaml.safe_load((REPO / "config.yaml").read_text()))
    units = run_units(tmp_path, cfg)
    assert (units.objects, units.instances, units.labelled, units.train, units.test, units.test_objects) == (
        4,
        8,
        5,
        1,
        3,
        2,
    )
    assert units.cgn_objects == 2 and units.epochs == cfg["network"]["epochs"]
    assert units.challenge_objects == units.force_objects == 2  # config.yaml: every test object
    assert units.pretrain_objects == pytest.approx(4 * cfg["language"]["split"]["train"])  # config.yaml: no cap


def test_paper_scale_units_are_the_papers():
    from snakemake.utils import update_config

    cfg = yaml.safe_load((REPO / "config.yaml").read_text())
    update_config(cfg, yaml.safe_load((REPO / "configs" / "paper-scale.yaml").read_text()))
    cfg = validate(cfg)
    target = target_units(cfg, RUN)
    assert (target.objects, target.instances) == (28_611, 286_110)
    assert target.labelled == pytest.approx(0.7 * 286_110)  # the run's label yield
    assert target.train == pytest.approx(target.labelled * 0.8968306)
    # by instance: an object holds a test instance unless all of its ~7 labelled ones miss the 5 % test share
    assert target.test_objects == pytest.approx(28_611 * (1 - (1 - 0.0515847) ** 7.0))
    assert target.cgn_objects == 20
    # the encoders pretrain on a fixed-size set, as the paper's (ShapeNetPart's training shapes)
    assert target.pretrain_objects == 12_137 < 28_611 * 0.8968306
    assert RULE_UNITS["pretrain_vision"] == "pretrain_objects"
    # the challenge set and Table V draw from capped subsets of the test objects
    assert target.challenge_objects == cfg["evaluation"]["challenge"]["max_objects"] < target.test_objects
    assert target.force_objects == cfg["evaluation"]["force"]["max_objects"] < target.test_objects
    assert RULE_UNITS["simulate_challenge"] == "challenge_objects" and RULE_UNITS["simulate_force"] == "force_objects"


def test_a_variant_rule_scales_with_the_work_of_the_rule_it_repeats():
    # the scaling curve and the language-choice comparison rerun training, prediction and the
    # top-1 simulation on the same data: at paper scale they grow as the rules they repeat do
    repeated = {"train_bridge": "train_bridge", "predict_grasps": "predict_grasps", "simulate_top1": "simulate_grasps"}
    for stem, rule in repeated.items():
        for variant in [f"{stem}_fraction", f"{stem}_choice"]:
            assert RULE_UNITS[variant] == RULE_UNITS[rule], variant
