"""Strict judge parsing, the rules judge's hard set, and the train/val/test split."""

from collections import Counter

import numpy as np
import pyarrow as pa
import pytest

from phygrasp.language import judge_hard_set, split_instances, summarise_instances
from phygrasp.language.judge import hard_scores, parse_judge_reply
from phygrasp.language.settings import DEFAULTS
from phygrasp.schemas import INSTANCES, SPLITS
from test_language_rules import MATERIALS, instance

COMMON = set(DEFAULTS["hard_set"]["common_materials"])


@pytest.mark.parametrize("reply,parsed", [
    ("A", "A"), ("a.", "A"), ("Answer: B", "B"), ("I don't know", "unknown"), ("Category A or B?", "unparseable"),
    ("B", "B"), (" b ", "B"), ("(A)", "A"), ("'B'", "B"), ("**A**", "A"), ("Category B", "B"),
    ("The answer is A.", "A"), ("answer - b", "B"), ("A. It is made of gold and is fragile.", "A"),
    ("B\nThe materials are common.", "B"), ("I do not know.", "unknown"), ("Not sure", "unknown"),
    ("A or B", "unparseable"), ("A/B", "unparseable"), ("A. But it could also be B.", "unparseable"),
    ("A because of the gold", "unparseable"), ("Apple", "unparseable"), ("Answer: C", "unparseable"),
    ("", "unparseable"), (None, "unparseable"), ("Both A and B apply", "unparseable"),
    ("I know it is A", "unparseable"), ("AB", "unparseable"),
])
def test_strict_parsing(reply, parsed):
    assert parse_judge_reply(reply) == parsed


def test_each_cue_raises_the_rules_score():
    base = instance("mug_1:0", "mug", ["body", "handle"], ["plastic", "plastic"])
    variants = {
        "uncommon material": instance("mug_1:1", "mug", ["body", "handle"], ["plastic", "fiberglass"]),
        "friction": dict(base, part_friction=[0.8, 0.8]),
        "density": dict(base, part_density=[19300, 19300], part_mass=[1.93, 1.93]),
        "fragile": dict(base, part_fragility=[1, 3]),
        "guidance": dict(base, has_preference=True, part_preference=[0.05, 0.95]),
    }
    uniform_pref = dict(base, has_preference=True, part_preference=[0.5, 0.5])
    single = instance("ball_1:0", "ball", ["body"], ["glass"], preference=[1.0])
    scores = hard_scores(pa.Table.from_pylist([base, *variants.values(), uniform_pref, single], schema=INSTANCES), COMMON)
    for cue, score in zip(variants, scores[1:6]):
        assert score > scores[0], cue
    assert scores[6] == pytest.approx(scores[0])
    # glass: common (0), friction 0.5 (0.4), bulk 2500 kg/m^3, very fragile (1), one part: no guidance (0)
    dens = np.log(2500 / 600) / np.log(21450 / 600)
    assert scores[7] == pytest.approx((0 + 0.4 + dens + 1 + 0) / 5)
    assert np.all((scores >= 0) & (scores <= 1))


def many_instances(n_objects=60, per_object=4):
    rng = np.random.default_rng(0)
    names = sorted(MATERIALS)
    rows = []
    for o in range(n_objects):
        n_parts = 2 + o % 3
        for c in range(per_object):
            mats = list(rng.choice(names, n_parts, replace=False))
            pref = (rng.dirichlet(np.ones(n_parts)).tolist()) if c % 2 else None
            rows.append(instance(f"obj{o:03d}:{c}", "mug", [f"p{k}" for k in range(n_parts)], mats, preference=pref))
    return pa.Table.from_pylist(rows, schema=INSTANCES)


def test_split_counts_are_exact_and_deterministic():
    table = many_instances()
    out = split_instances(table, {}, 3)
    assert out.schema == SPLITS
    counts = Counter(out.column("split").to_pylist())
    assert counts == {"train": 168, "val": 12, "test": 60}  # 0.70 / 0.05 / 0.25 of 240
    shuffled = table.take(np.random.default_rng(1).permutation(table.num_rows))
    again = dict(zip(*(split_instances(shuffled, {}, 3).column(c).to_pylist() for c in ("instance_id", "split"))))
    assert again == dict(zip(*(out.column(c).to_pylist() for c in ("instance_id", "split"))))
    assert split_instances(table, {}, 4).column("split").to_pylist() != out.column("split").to_pylist()
    with pytest.raises(ValueError, match="sum to 1"):
        split_instances(table, {"split": {"train": 0.8, "val": 0.1, "test": 0.2}}, 3)


def test_split_by_object_keeps_each_object_in_one_split():
    out = split_instances(many_instances(), {"split": {"by": "object"}}, 3).to_pylist()
    per_object = {}
    for r in out:
        per_object.setdefault(r["object_id"], set()).add(r["split"])
    assert all(len(s) == 1 for s in per_object.values())
    assert Counter(next(iter(s)) for s in per_object.values()) == {"train": 42, "val": 3, "test": 15}


def test_rules_hard_set_is_the_top_fraction_of_the_test_set():
    table = many_instances()
    splits = split_instances(table, {}, 0)
    language = summarise_instances(table, {}, 0, None)
    out = judge_hard_set(splits, language, table, {}, 0, None).to_pylist()
    test = [r for r in out if r["split"] == "test"]
    off = [r for r in out if r["split"] != "test"]
    assert all(not r["hard"] and r["judge_answer"] is None and r["judge_score"] is None for r in off)
    hard = [r for r in test if r["hard"]]
    assert len(hard) == round(0.25 * len(test)) == 15
    assert min(r["judge_score"] for r in hard) >= max(r["judge_score"] for r in test if not r["hard"])
    assert {r["judge_answer"] for r in hard} == {"A"} and {r["judge_backend"] for r in test} == {"rules"}
    row_of = {t: i for i, t in enumerate(table.column("instance_id").to_pylist())}
    scores = hard_scores(table.take([row_of[r["instance_id"]] for r in test]), COMMON)
    np.testing.assert_allclose([r["judge_score"] for r in test], scores)
    assert judge_hard_set(splits, language, table, {}, 0, None).to_pylist() == out


def test_rules_ties_are_broken_deterministically_by_seed():
    rows = [instance(f"same{i}:0", "mug", ["body", "handle"], ["plastic", "wood"]) for i in range(20)]
    table = pa.Table.from_pylist(rows, schema=INSTANCES)
    splits = split_instances(table, {"split": {"train": 0.0, "val": 0.0, "test": 1.0}}, 0)
    language = summarise_instances(table, {}, 0, None)
    cfg = {"hard_set": {"fraction": 0.3}}

    def hard_ids(seed):
        return {r["instance_id"] for r in judge_hard_set(splits, language, table, cfg, seed, None).to_pylist() if r["hard"]}

    assert len(hard_ids(0)) == 6 and hard_ids(0) == hard_ids(0)
    assert hard_ids(0) != hard_ids(1)
    assert hard_ids(0) == {r["instance_id"] for r in judge_hard_set(
        splits, language, table.take(np.arange(19, -1, -1)), cfg, 0, None).to_pylist() if r["hard"]}


def test_empty_test_set_judges_nothing():
    table = many_instances(n_objects=2, per_object=1)
    splits = split_instances(table, {"split": {"train": 1.0, "val": 0.0, "test": 0.0}}, 0)
    out = judge_hard_set(splits, summarise_instances(table, {}, 0, None), table, {}, 0, None)
    assert out.column("hard").to_pylist() == [False, False] and out.column("judge_answer").null_count == 2
