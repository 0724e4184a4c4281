"""The train / val / test split: disjoint, covering, exact hand-computed counts, and its edge cases.

(The 240-instance count and determinism tests on realistic instances live in test_language_judge.py.)
"""

from __future__ import annotations

from collections import Counter

import numpy as np
import pyarrow as pa
import pytest

from phygrasp.language.splits import assign, split_instances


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
