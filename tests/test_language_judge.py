"""Strict judge parsing, the rules judge's hard set, and the train/val/test split."""

from collections import Counter

import numpy as np
import pyarrow as pa
import pytest
from test_language_rules import MATERIALS, instance

from phygrasp.language import judge_hard_set, split_instances, summarise_instances
from phygrasp.language.judge import (
    agreement,
    answer_shares,
    degenerate_note,
    hard_scores,
    is_degenerate,
    judge_report,
    parse_judge_reply,
)
from phygrasp.language.reply import Reply
from phygrasp.language.settings import DEFAULTS
from phygrasp.schemas import INSTANCES, SPLITS

COMMON = set(DEFAULTS["hard_set"]["common_materials"])


@pytest.mark.parametrize(
    "reply,parsed",
    [
        ("A", "A"),
        ("a.", "A"),
        ("Answer: B", "B"),
        ("I don't know", "unknown"),
        ("Category A or B?", "unparseable"),
        ("B", "B"),
        (" b ", "B"),
        ("(A)", "A"),
        ("'B'", "B"),
        ("**A**", "A"),
        ("Category B", "B"),
        ("The answer is A.", "A"),
        ("answer - b", "B"),
        ("A. It is made of gold and is fragile.", "A"),
        ("B\nThe materials are common.", "B"),
        ("I do not know.", "unknown"),
        ("Not sure", "unknown"),
        ("A or B", "unparseable"),
        ("A/B", "unparseable"),
        ("A. But it could also be B.", "unparseable"),
        ("A because of the gold", "unparseable"),
        ("Apple", "unparseable"),
        ("Answer: C", "unparseable"),
        ("", "unparseable"),
        (None, "unparseable"),
        ("Both A and B apply", "unparseable"),
        ("I know it is A", "unparseable"),
        ("AB", "unparseable"),
    ],
)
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
    scores = hard_scores(
        pa.Table.from_pylist([base, *variants.values(), uniform_pref, single], schema=INSTANCES), COMMON
    )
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


def test_rules_hard_set_is_the_top_fraction_of_the_test_set_and_of_the_validation_set_each():
    table = many_instances()
    splits = split_instances(table, {}, 0)
    language = summarise_instances(table, {}, 0, None)
    out = judge_hard_set(splits, language, table, {}, 0, None).to_pylist()
    test = [r for r in out if r["split"] == "test"]
    off = [r for r in out if r["split"] == "train"]
    assert all(not r["hard"] and r["judge_answer"] is None and r["judge_score"] is None for r in off)
    hard = [r for r in test if r["hard"]]
    assert len(hard) == round(0.25 * len(test)) == 15
    assert min(r["judge_score"] for r in hard) >= max(r["judge_score"] for r in test if not r["hard"])
    # the validation set is judged on its own: its top quarter, whatever the test set's scores
    val = [r for r in out if r["split"] == "val"]
    val_hard = [r for r in val if r["hard"]]
    assert len(val_hard) == round(0.25 * len(val)) == 3
    assert min(r["judge_score"] for r in val_hard) >= max(r["judge_score"] for r in val if not r["hard"])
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
        return {
            r["instance_id"] for r in judge_hard_set(splits, language, table, cfg, seed, None).to_pylist() if r["hard"]
        }

    assert len(hard_ids(0)) == 6 and hard_ids(0) == hard_ids(0)
    assert hard_ids(0) != hard_ids(1)
    assert hard_ids(0) == {
        r["instance_id"]
        for r in judge_hard_set(splits, language, table.take(np.arange(19, -1, -1)), cfg, 0, None).to_pylist()
        if r["hard"]
    }


def test_empty_test_set_judges_nothing():
    table = many_instances(n_objects=2, per_object=1)
    splits = split_instances(table, {"split": {"train": 1.0, "val": 0.0, "test": 0.0}}, 0)
    out = judge_hard_set(splits, summarise_instances(table, {}, 0, None), table, {}, 0, None)
    assert out.column("hard").to_pylist() == [False, False] and out.column("judge_answer").null_count == 2


def test_answer_shares_and_degenerate_distributions():
    always_a = ["A"] * 97 + ["B"] * 2 + ["unparseable"]
    balanced = ["A"] * 30 + ["B"] * 65 + ["unknown"] * 5
    assert answer_shares(always_a) == pytest.approx(
        {"A": 0.97, "B": 0.02, "unknown": 0, "unparseable": 0.01, "failed": 0}
    )
    assert is_degenerate(always_a) and is_degenerate(["failed"] * 10) and is_degenerate(["B"] * 95 + ["A"] * 5)
    assert not is_degenerate(balanced) and not is_degenerate(["A"] * 89 + ["B"] * 11) and not is_degenerate([])
    note = degenerate_note(always_a, "local")
    assert "local" in note and "A 97%" in note and "nearly all" in note
    assert "nearly none" in degenerate_note(["unparseable"] * 10, "local")
    assert degenerate_note(balanced, "local") is None


def test_agreement_and_kappa_of_hard_flags():
    reference = np.array([True] * 30 + [False] * 70)
    assert agreement(reference, reference) == (1.0, 1.0)
    share, kappa = agreement(np.ones(100, bool), reference)  # a judge answering A to everything
    assert share == pytest.approx(0.3) and kappa == pytest.approx(0.0)
    share, kappa = agreement(~reference, reference)
    assert share == 0.0 and kappa < 0
    hard = np.array([1, 1, 0, 0, 0, 0, 1, 0, 0, 0], bool)
    ref = np.array([1, 0, 0, 0, 0, 0, 1, 1, 0, 0], bool)
    assert agreement(hard, ref) == pytest.approx((0.8, (0.8 - 0.58) / 0.42))  # chance 0.3 * 0.3 + 0.7 * 0.7
    assert np.isnan(agreement(np.ones(5, bool), np.ones(5, bool))[1])


def test_judge_report_measures_an_llm_judge_against_the_rules_judge(caplog):
    table = many_instances()
    splits = split_instances(table, {}, 0)
    judged = judge_hard_set(splits, summarise_instances(table, {}, 0, None), table, {}, 0, None)
    assert judge_report(judged, table, {}, 0) == pytest.approx(
        {
            "share.A": 0.25,
            "share.B": 0.75,
            "share.unknown": 0,
            "share.unparseable": 0,
            "share.failed": 0,
            "degenerate": 0,
        }
    )  # the rules judge: no agreement with itself to report
    llm = {"hard_set": {"backend": "local"}}
    same = judge_report(judged, table, llm, 0)  # an LLM judge that happens to answer as the rules do
    assert same["agreement_with_rules"] == 1.0 and same["kappa_with_rules"] == pytest.approx(1.0)
    test = np.array(judged.column("split").to_pylist()) == "test"
    always_a = judged.set_column(judged.schema.get_field_index("hard"), "hard", pa.array(test)).set_column(
        judged.schema.get_field_index("judge_answer"), "judge_answer", pa.array(np.where(test, "A", None).tolist())
    )
    with caplog.at_level("WARNING", logger="phygrasp.language.judge"):
        report = judge_report(always_a, table, llm, 0)
    assert report["degenerate"] == 1 and report["share.A"] == 1
    assert report["agreement_with_rules"] == pytest.approx(0.25) and report["kappa_with_rules"] == pytest.approx(0)
    assert "degenerate" in caplog.text and "nearly all" in caplog.text


def test_llm_judge_reads_checked_summaries_and_paragraphs_for_failed_ones(monkeypatch):
    rows = [
        instance(f"mug_{i}:0", "mug", ["body", "handle"], m)
        for i, m in enumerate([["porcelain", "rubber"], ["steel", "wood"], ["gold", "nylon"]])
    ]
    table = pa.Table.from_pylist(rows, schema=INSTANCES)
    splits = split_instances(table, {"split": {"train": 0.0, "val": 0.0, "test": 1.0}}, 0)
    language = summarise_instances(table, {}, 0, None)
    status = ["ok", "replaced: densest (the handle)", "failed: http 500"]
    language = language.set_column(language.schema.get_field_index("status"), "status", pa.array(status))
    asked = []

    class Judge:
        backend, model = "local", "fake"

        def request_body(self, messages, max_new_tokens):
            return {"messages": messages}

        def complete(self, requests, max_new_tokens, progress=None):
            asked.extend(m[1]["content"] for m in requests)
            return [Reply("B") for _ in requests]

    monkeypatch.setattr("phygrasp.language.judge.make_backend", lambda kind, s: Judge())
    judge_hard_set(splits, language, table, {"hard_set": {"backend": "local"}}, 0, None)
    summaries = dict(zip(language.column("instance_id").to_pylist(), language.column("summary").to_pylist()))
    assert any(summaries["mug_0:0"] in a for a in asked) and any(summaries["mug_1:0"] in a for a in asked)
    assert not any(summaries["mug_2:0"] in a for a in asked) and any("There is a mug" in a for a in asked)
