"""Counterfactual language inputs: does the language steer the grasp?

Instances of one object (ids ``<object_id>:<config_index>``) share the cloud and the vision
features and differ in their materials, so in their language. Feeding a test instance its
sibling's language feature (or the neutral sentence's) while keeping everything else, and then
simulating the prediction on the instance's OWN physics, asks whether the text moves the grasp.

    sibling_map(instance_ids, object_ids, seed)  -> {instance: sibling}, a derangement per object
    data_siblings(data, seed)                    -> sibling_map of data's test instances
    with_language(data, text, siblings)          -> BridgeData whose mapped test rows read another text
    counterfactual_data(data, text, seed)        -> with_language, predicting the mapped test instances only

``text`` is "own" (the instance's feature: data unchanged), "sibling" (the sibling's row) or
"neutral" (the neutral sentence's feature, the one the no_language variant gets).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import replace

import numpy as np

from phygrasp.network.data import BridgeData
from phygrasp.rng import rng_for

TEXTS = ("own", "sibling", "neutral")
UNPAIRED = "test_unpaired"  # the split a test instance without a sibling gets in counterfactual_data


def _derangement(n: int, rng: np.random.Generator) -> np.ndarray:
    """A uniformly random permutation of range(n) without fixed points (n >= 2), by rejection."""
    while True:
        perm = rng.permutation(n)
        if not np.any(perm == np.arange(n)):
            return perm


def sibling_map(instance_ids: Sequence[str], object_ids: Sequence[str], seed: int) -> dict[str, str]:
    """Each instance -> another instance of the same object: per object, its instances sorted by
    id and deranged with ``rng_for(seed, "steering", "sibling", object_id)``, so the map does not
    depend on the input order. An instance alone in its object is left out."""
    instance_ids, object_ids = list(instance_ids), list(object_ids)
    if len(instance_ids) != len(object_ids):
        raise ValueError(f"{len(instance_ids)} instance ids but {len(object_ids)} object ids")
    if len(set(instance_ids)) != len(instance_ids):
        raise ValueError("duplicate instance ids")
    members: dict[str, list[str]] = defaultdict(list)
    for iid, oid in zip(instance_ids, object_ids):
        members[oid].append(iid)
    out: dict[str, str] = {}
    for oid in sorted(members):
        ids = sorted(members[oid])
        if len(ids) < 2:
            continue
        perm = _derangement(len(ids), rng_for(seed, "steering", "sibling", oid))
        out.update({ids[k]: ids[p] for k, p in enumerate(perm)})
    return dict(sorted(out.items()))


def data_siblings(data: BridgeData, seed: int) -> dict[str, str]:
    """:func:`sibling_map` of ``data``'s test instances (siblings drawn among the test set)."""
    test = data.indices("test")
    return sibling_map(
        [data.instance_ids[k] for k in test], [data.object_ids[data.instance_object[k]] for k in test], seed
    )


def with_language(data: BridgeData, text: str, siblings: Mapping[str, str]) -> BridgeData:
    """A copy of ``data`` whose ``language`` rows of the test instances in ``siblings`` are their
    sibling's row ("sibling") or the neutral feature ("neutral"); every other row and array is
    the same. "own" returns ``data`` itself. Every mapped instance and sibling must be in
    ``data`` and of the same object."""
    if text not in TEXTS:
        raise ValueError(f"unknown text {text!r}; expected one of {TEXTS}")
    if text == "own":
        return data
    index = {iid: k for k, iid in enumerate(data.instance_ids)}
    missing = sorted({*siblings, *siblings.values()} - set(index))
    if missing:
        raise ValueError(f"{len(missing)} mapped instances not in the data, e.g. {missing[:3]}")
    rows = np.array([index[i] for i in siblings if data.split[index[i]] == "test"], np.int64)
    source = np.array([index[siblings[data.instance_ids[k]]] for k in rows], np.int64)
    if np.any(data.instance_object[rows] != data.instance_object[source]):
        raise ValueError("a sibling belongs to another object")
    language = data.language.copy()
    if text == "sibling":
        language[rows] = data.language[source]
    else:
        language[rows] = data.language_for("no_language")[rows]  # checks the neutral feature's shape
    return replace(data, language=language)


def counterfactual_data(data: BridgeData, text: str, seed: int) -> BridgeData:
    """:func:`with_language` over :func:`data_siblings`, the test instances without a sibling moved
    to split ``UNPAIRED``, so that predicting ``split="test"`` covers the mapped instances only
    ("own": ``data`` unchanged, the whole test set)."""
    if text == "own":
        return data
    siblings = data_siblings(data, seed)
    unpaired = (data.split == "test") & ~np.isin(np.asarray(data.instance_ids, dtype=object), list(siblings))
    return replace(with_language(data, text, siblings), split=np.where(unpaired, UNPAIRED, data.split))
