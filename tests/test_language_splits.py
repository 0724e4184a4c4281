"""The train / val / test split: disjoint, covering, exact hand-computed counts, and its edge cases.

(The 240-instance count and determinism tests on realistic instances live in test_language_judge.py.)
"""

from __future__ import annotations

from collections import Counter

import numpy as np
import pyarrow as pa
import pytest

from phygrasp.language.splits import SPARE, assign, assign_objects, object_splits, split_instances


def instances_of(sizes) -> pa.Table:
    """Object ``o`` with ``sizes[o]`` instances (only the two columns the split reads)."""
    rows = [(f"o{o:03d}:{c}", f"o{o:03d}") for o, size in enumerate(sizes) for c in range(size)]
    return pa.table({"instance_id": [r[0] for r in rows], "object_id": [r[1] for r in rows]})


def objects_table(n_objects: int, seed: int = 0) -> pa.Table:
    """``n_objects`` objects with 1 to 4 instances each."""
    return instances_of(np.random.default_rng(seed).integers(1, 5, n_objects))


def cfg(by: str, train: float, val: float, test: float) -> dict:
    return {"split": {"by": by, "train": train, "val": val, "test": test}}


def members(out: pa.Table, column: str) -> dict[str, set]:
    ids, split = out.column(column).to_pylist(), out.column("split").to_pylist()
    return {s: {i for i, x in zip(ids, split) if x == s} for s in ("train", "val", "test")}


def test_by_object_the_object_sets_are_disjoint_cover_all_and_have_exact_counts():
    table = objects_table(37)
    assert table.num_rows > 37  # several instances per object, so a per-instance split would leak
    out = split_instances(table, cfg("object", 0.7, 0.1, 0.2), 5)
    sets = members(out, "object_id")
    # 37 objects: test round(7.4) = 7, val round(3.7) = 4, train the remaining 26
    assert {s: len(v) for s, v in sets.items()} == {"train": 26, "val": 4, "test": 7}
    assert not sets["train"] & sets["val"] and not sets["train"] & sets["test"] and not sets["val"] & sets["test"]
    assert sets["train"] | sets["val"] | sets["test"] == set(table.column("object_id").to_pylist())
    # every instance follows its object, and the instance counts add up to the objects' sizes
    size = Counter(table.column("object_id").to_pylist())
    counts = Counter(out.column("split").to_pylist())
    assert counts == {s: sum(size[o] for o in v) for s, v in sets.items()}
    assert dict(zip(out.column("object_id").to_pylist(), out.column("split").to_pylist())) == assign(
        list(size), {"train": 0.7, "val": 0.1, "test": 0.2}, 5
    )


def test_by_instance_the_instance_sets_are_disjoint_with_exact_counts_rounding_up():
    table = instances_of([3, 1, 4, 1, 4])  # 13 instances
    out = split_instances(table, cfg("instance", 0.7, 0.1, 0.2), 5)
    sets = members(out, "instance_id")
    # 13 instances: test round(2.6) = 3, val round(1.3) = 1, train 9
    assert {s: len(v) for s, v in sets.items()} == {"train": 9, "val": 1, "test": 3}
    assert not sets["train"] & sets["val"] and not sets["train"] & sets["test"] and not sets["val"] & sets["test"]
    assert sets["train"] | sets["val"] | sets["test"] == set(table.column("instance_id").to_pylist())
    assert out.column("instance_id").to_pylist() == table.column("instance_id").to_pylist()  # row order kept


def test_a_units_split_is_independent_of_row_order_and_duplicates():
    units = [f"u{i}" for i in range(20)]
    fractions = {"train": 0.5, "val": 0.25, "test": 0.25}
    a = assign(units, fractions, 1)
    assert assign(units[::-1] + units[:5], fractions, 1) == a
    assert Counter(a.values()) == {"train": 10, "val": 5, "test": 5}


@pytest.mark.parametrize(
    "fractions",
    [
        {"train": 0.8, "val": 0.1, "test": 0.2},  # sums to 1.1
        {"train": 0.6, "val": 0.1, "test": 0.2},  # sums to 0.9
        {"train": 1.2, "val": -0.2, "test": 0.0},  # sums to 1 with a negative share
        {"train": 0.5, "val": 0.6, "test": -0.1},
    ],
)
def test_fractions_that_do_not_sum_to_one_or_are_negative_raise(fractions):
    with pytest.raises(ValueError, match="sum to 1"):
        assign(["a", "b", "c"], fractions, 0)


def test_split_by_must_be_instance_or_object():
    with pytest.raises(ValueError, match="instance' or 'object"):
        split_instances(objects_table(3), {"split": {"by": "category"}}, 0)


@pytest.mark.parametrize(
    ("n", "fractions", "expected"),
    [
        # val's round(1.5) = 2 exceeds the 1 unit left after test's round(1.5) = 2: capped to 1
        (3, (0.0, 0.5, 0.5), {"test": 2, "val": 1}),
        (1, (0.7, 0.1, 0.2), {"train": 1}),  # n = 1: round(0.2) = round(0.1) = 0
        (1, (0.4, 0.0, 0.6), {"test": 1}),  # round(0.6) = 1
        (1, (0.0, 0.0, 1.0), {"test": 1}),
        (10, (1.0, 0.0, 0.0), {"train": 10}),  # zero fractions: no val, no test
        (10, (0.0, 0.3, 0.7), {"test": 7, "val": 3}),  # train 0
        (10, (0.5, 0.25, 0.25), {"train": 6, "val": 2, "test": 2}),  # round(2.5) = 2: Python rounds half to even
        (0, (0.7, 0.1, 0.2), {}),
    ],
)
def test_edge_counts(n, fractions, expected):
    names = dict(zip(("train", "val", "test"), fractions))
    out = assign([f"u{i}" for i in range(n)], names, 2)
    assert Counter(out.values()) == expected
    assert set(out) == {f"u{i}" for i in range(n)}


def test_by_object_the_split_is_stratified_by_category_with_hand_computed_counts():
    # A has 5 objects, B 3, C 2: 10 objects, test round(3.0) = 3 and val round(2.0) = 2.
    # test quotas 1.5 / 0.9 / 0.6: floors 1 / 0 / 0, the two places left go to the largest
    # remainders B (.9) and C (.6): 1 / 1 / 1. val quotas min(share x 0.2, left) 1.0 / 0.6 / 0.4:
    # floors 1 / 0 / 0, one place left to B (.6): 1 / 1 / 0. train the rest: 3 / 1 / 1.
    category_of = {f"{c}{k}": c for c, n in (("A", 5), ("B", 3), ("C", 2)) for k in range(n)}
    for seed in range(5):
        out = assign_objects(category_of, {"train": 0.5, "val": 0.2, "test": 0.3}, seed)
        counts = Counter((category_of[o], s) for o, s in out.items())
        assert counts == {
            ("A", "test"): 1, ("B", "test"): 1, ("C", "test"): 1,
            ("A", "val"): 1, ("B", "val"): 1,
            ("A", "train"): 3, ("B", "train"): 1, ("C", "train"): 1,
        }  # fmt: skip
    # within a category the objects take their places in key order, so another seed moves them
    picks = {
        frozenset(
            o
            for o, s in assign_objects(category_of, {"train": 0.5, "val": 0.2, "test": 0.3}, seed).items()
            if s == "test"
        )
        for seed in range(8)
    }
    assert len(picks) > 1


def test_a_tie_in_remainders_is_broken_by_the_seeded_category_key_and_totals_stay_exact():
    # 17 categories of 12: test 0.22 of 204 = round(44.88) = 45; every quota 2.64, floor 2 (34),
    # 11 categories get a third place, which ones depending on the seed
    category_of = {f"c{c:02d}-{k}": f"c{c:02d}" for c in range(17) for k in range(12)}
    fractions = {"train": 0.68, "val": 0.10, "test": 0.22}
    per_seed = []
    for seed in (0, 1):
        out = assign_objects(category_of, fractions, seed)
        assert Counter(out.values()) == {"test": 45, "val": 20, "train": 139}
        per_category = Counter(category_of[o] for o, s in out.items() if s == "test")
        assert sorted(per_category.values()) == [2] * 6 + [3] * 11
        per_seed.append({c for c, n in per_category.items() if n == 3})
    assert per_seed[0] != per_seed[1]


def test_by_object_with_categories_keeps_a_category_out_of_nothing_and_follows_assign_objects():
    rows = [(f"{c}{o}:{k}", f"{c}{o}", c) for c, n in (("mug", 6), ("knife", 4)) for o in range(n) for k in range(3)]
    table = pa.table({name: list(col) for name, col in zip(("instance_id", "object_id", "category"), zip(*rows))})
    out = split_instances(table, cfg("object", 0.6, 0.2, 0.2), 1)
    split = dict(zip(out.column("object_id").to_pylist(), out.column("split").to_pylist()))
    assert split == assign_objects({r[1]: r[2] for r in rows}, {"train": 0.6, "val": 0.2, "test": 0.2}, 1)
    assert {(o[:-1], s) for o, s in split.items() if s == "test"} == {("mug", "test"), ("knife", "test")}


def test_object_splits_is_the_datasets_own_split_by_object_and_an_object_split_by_instance():
    rows = [(f"o{o}:{k}", f"o{o}", "mug" if o < 6 else "knife") for o in range(10) for k in range(4)]
    table = pa.table({name: list(col) for name, col in zip(("instance_id", "object_id", "category"), zip(*rows))})
    catalogue = {r[1]: r[2] for r in rows} | {"never_labelled": "display"}
    by_object = split_instances(table, cfg("object", 0.6, 0.1, 0.3), 2)
    expected = dict(zip(by_object.column("object_id").to_pylist(), by_object.column("split").to_pylist()))
    assert object_splits(by_object, catalogue, cfg("object", 0.6, 0.1, 0.3), 2) == expected
    by_instance = split_instances(table, cfg("instance", 0.6, 0.1, 0.3), 2)
    objects = object_splits(by_instance, catalogue, cfg("instance", 0.6, 0.1, 0.3), 2)
    # an object split of the dataset's objects only (the never-labelled one is in none)
    assert objects == assign_objects({r[1]: r[2] for r in rows}, {"train": 0.6, "val": 0.1, "test": 0.3}, 2)


def test_a_test_objects_instances_beyond_the_cap_are_spare_and_the_rest_untouched():
    rows = [(f"o{o}:{k}", f"o{o}", "mug") for o, n in enumerate([9, 3, 6, 2, 7, 5, 8, 4, 6, 5]) for k in range(n)]
    table = pa.table({name: list(col) for name, col in zip(("instance_id", "object_id", "category"), zip(*rows))})
    fractions = {"train": 0.5, "val": 0.2, "test": 0.3}
    base = split_instances(table, {"split": {"by": "object", **fractions}}, 4)
    capped = split_instances(table, {"split": {"by": "object", **fractions, "max_test_per_object": 4}}, 4)
    before = dict(zip(base.column("instance_id").to_pylist(), base.column("split").to_pylist()))
    after = dict(zip(capped.column("instance_id").to_pylist(), capped.column("split").to_pylist()))
    # only test instances change, each test object keeps min(its size, 4) of them and spares the rest
    assert {i for i in after if after[i] != before[i]} == {i for i in after if after[i] == SPARE}
    assert all(before[i] == "test" for i in after if after[i] == SPARE)
    size = Counter(o for _, o, _ in rows)
    for obj in {i.split(":")[0] for i in before if before[i] == "test"}:
        kept = [i for i in after if i.startswith(obj + ":") and after[i] == "test"]
        assert len(kept) == min(size[obj], 4)
    assert SPARE in after.values()
    # the encoders still see a spare instance's object as a test object
    assert set(object_splits(capped, {o: "mug" for o in size}, {"split": {"by": "object"}}, 4).items()) == {
        (o, s) for o, s in object_splits(base, {o: "mug" for o in size}, {"split": {"by": "object"}}, 4).items()
    }
    # the kept subset is keyed on the instances, not on the row order
    other = split_instances(
        table.take(np.arange(table.num_rows)[::-1]),
        {"split": {"by": "object", **fractions, "max_test_per_object": 4}},
        4,
    )
    assert dict(zip(other.column("instance_id").to_pylist(), other.column("split").to_pylist())) == after
