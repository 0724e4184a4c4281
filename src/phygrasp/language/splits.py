"""Entry point: the train / val / test split, by instance (as the paper) or by object.

    assign(units, fractions, seed)                    -> {unit: split}, exact counts
    assign_objects(category_of, fractions, seed)      -> {object: split}, exact counts, stratified by category
    split_instances(instances, cfg, seed)             -> SPLITS rows (no hard set yet)
    object_splits(splits, category_of, cfg, seed)     -> {object: split} of the encoders' pretraining

Each unit (an instance id, or an object id so that all of an object's instances share a split)
gets a key ``rng_for(seed, "language", "split", unit).random()``; units sorted by key take the
first ``round(n * test)`` places for test, the next ``round(n * val)`` for val, the rest train. The
counts are exact, and a unit's split does not depend on the shard or on the order of the rows.

By object the split is stratified by category: the same exact totals, apportioned to the
categories in proportion to their sizes by largest remainder (ties broken by a seeded key of the
category), each category's objects taking its places in key order. The objects split are the dataset's
(those with a labelled instance: a category the gripper can never hold has no test place).
Pretraining and the feature probes use the dataset's objects and their split (``object_splits``),
so with ``by: object`` no encoder, network or baseline learns from a test object. With
``max_test_per_object``, each test object keeps a seeded subset of that many instances in the test
set and the rest become SPARE: never trained on (their object is a test object) and never scored
(the test set's power is in its objects, the simulation's cost in its instances).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pyarrow as pa

from phygrasp.language.settings import settings
from phygrasp.rng import rng_for
from phygrasp.schemas import SPLITS

SPLIT_NAMES = ("train", "val", "test")
SPARE = "test_spare"  # a test object's instances beyond split.max_test_per_object: never trained on nor scored


def _check(fractions: Mapping) -> None:
    total = sum(float(fractions[k]) for k in SPLIT_NAMES)
    if any(float(fractions[k]) < 0 for k in SPLIT_NAMES) or not np.isclose(total, 1.0, atol=1e-6):
        raise ValueError(f"split fractions must be >= 0 and sum to 1, got {dict(fractions)}")


def _counts(n: int, fractions: Mapping) -> tuple[int, int]:
    """(test, val) unit counts of ``n`` units: round(n * test), then round(n * val) capped by what is left."""
    n_test = int(round(n * fractions["test"]))
    return n_test, min(int(round(n * fractions["val"])), n - n_test)


def _key(seed: int, unit: str, *within: str) -> float:
    return rng_for(seed, "language", "split", *within, unit).random()


def _in_key_order(units, seed: int, *within: str) -> list[str]:
    units = sorted(set(units))
    keys = np.array([_key(seed, u, *within) for u in units])
    return [units[k] for k in np.argsort(keys, kind="stable")]


def _label(ordered: list[str], n_test: int, n_val: int) -> dict[str, str]:
    return {u: "test" if k < n_test else "val" if k < n_test + n_val else "train" for k, u in enumerate(ordered)}


def assign(units: list[str], fractions: dict, seed: int) -> dict[str, str]:
    """``{unit: split}`` with exact counts from ``fractions`` (train/val/test; must sum to 1)."""
    _check(fractions)
    ordered = _in_key_order(units, seed)
    return _label(ordered, *_counts(len(ordered), fractions))


def _apportion(total: int, quotas: dict[str, float], capacity: dict[str, int], seed: int) -> dict[str, int]:
    """``total`` places shared out to the categories: each its floor(quota), then one more to the
    largest remainders (ties by the category's seeded key), never above a category's capacity."""
    out = {c: min(int(np.floor(q)), capacity[c]) for c, q in quotas.items()}
    by_remainder = sorted(quotas, key=lambda c: (-(quotas[c] - np.floor(quotas[c])), _key(seed, f"category:{c}")))
    while sum(out.values()) < total:
        open_ = [c for c in by_remainder if out[c] < capacity[c]]
        if not open_:
            break
        for c in open_[: total - sum(out.values())]:
            out[c] += 1
    return out


def assign_objects(category_of: Mapping[str, str], fractions: Mapping, seed: int) -> dict[str, str]:
    """``{object: split}`` for the objects of ``category_of`` ({object_id: category}): the exact
    totals of :func:`assign`, stratified by category (module docstring)."""
    _check(fractions)
    groups: dict[str, list[str]] = {}
    for obj, category in sorted(category_of.items()):
        groups.setdefault(category, []).append(obj)
    n = len(category_of)
    n_test, n_val = _counts(n, fractions)
    size = {c: len(g) for c, g in groups.items()}
    test = _apportion(n_test, {c: k * fractions["test"] for c, k in size.items()}, size, seed)
    left = {c: size[c] - test[c] for c in size}
    val = _apportion(n_val, {c: min(k * fractions["val"], left[c]) for c, k in size.items()}, left, seed)
    out: dict[str, str] = {}
    for c, objs in groups.items():
        out |= _label(_in_key_order(objs, seed), test[c], val[c])
    return out


def split_instances(instances: pa.Table, cfg: dict, seed: int) -> pa.Table:
    """SPLITS rows (instance_id, object_id, split; no hard set yet) for every instance; by object,
    the instances' objects are split stratified by their ``category`` column where they have one."""
    s = settings(cfg)["split"]
    if s["by"] not in ("instance", "object"):
        raise ValueError(f"language.split.by must be 'instance' or 'object', got {s['by']!r}")
    ids = instances.column("instance_id").to_pylist()
    objects = instances.column("object_id").to_pylist()
    if s["by"] == "instance":
        split = assign(ids, s, seed)
        labels = [split[i] for i in ids]
    else:
        split = assign_objects(_category_of(instances), s, seed)
        labels = [split[o] for o in objects]
        if s.get("max_test_per_object") is not None:
            labels = _cap_test(ids, objects, labels, s["max_test_per_object"], seed)
    n = len(ids)
    return pa.table(
        {
            "instance_id": ids,
            "object_id": objects,
            "split": labels,
            "hard": [False] * n,
            "judge_answer": pa.nulls(n, pa.string()),
            "judge_backend": pa.nulls(n, pa.string()),
            "judge_score": pa.nulls(n, pa.float64()),
            "judge_reply": pa.nulls(n, pa.string()),
        },
        schema=SPLITS,
    )


def _cap_test(ids: list[str], objects: list[str], labels: list[str], cap: int, seed: int) -> list[str]:
    """``labels`` with each test object's instances beyond the first ``cap`` in key order
    (``rng_for(seed, "language", "split", "cap", instance)``) relabelled SPARE."""
    members: dict[str, list[str]] = {}
    for i, o, label in zip(ids, objects, labels):
        if label == "test":
            members.setdefault(o, []).append(i)
    spare = {i for group in members.values() for i in _in_key_order(group, seed, "cap")[cap:]}
    return [SPARE if i in spare else label for i, label in zip(ids, labels)]


def _category_of(table: pa.Table) -> dict[str, str]:
    objects = table.column("object_id").to_pylist()
    categories = table.column("category").to_pylist() if "category" in table.column_names else [""] * len(objects)
    return dict(zip(objects, categories))


def object_splits(splits: pa.Table, category_of: Mapping[str, str], cfg: dict, seed: int) -> dict[str, str]:
    """``{object: split}`` for the objects of SPLITS ``splits`` (the dataset's, those with a labelled
    instance), as the encoders' pretraining and probes split them: the dataset's own split by
    object, or with ``by: instance`` an object split of the same fractions (:func:`assign_objects`),
    stratified by ``category_of``."""
    s = settings(cfg)["split"]
    labels = ["test" if x == SPARE else x for x in splits.column("split").to_pylist()]
    pairs = set(zip(splits.column("object_id").to_pylist(), labels))
    if s["by"] == "object":
        return dict(pairs)
    return assign_objects({o: category_of[o] for o, _ in pairs}, s, seed)
