"""Table V (issue 38): the fixed grip force against a force set per pair, on the force-aware test set.

    force_test_set(force_grasps, splits, max_per_object, seed[, max_objects]) -> FORCE_TEST
    force_methods(force_grasps, instances, test, gripper, cfg, gravity, seed)
                                                                      -> ({method: FORCED_PAIRS}, FORCE_INTERVALS)
    force_table(trials, intervals, test)                              -> Table V rows

The test set is every force-labelled instance (docs/force-model.md §5.2) of the test objects, at
most ``max_per_object`` of each (seeded), as the fixed-force test set is: those 20 N holds and
those only another squeeze holds. Its subsets: *heavy* (20 N holds no candidate of the instance)
and *fragile* (some candidate holds only below 20 N). Each method's top-1 is one pair per
instance, the first of the instance's force-aware positives in a seeded order (as ``analytical``
orders the fixed-force ones), so the rows differ in the force alone:

- ``force_oracle``: ``oracle_factor`` x s_min, kept inside the pair's interval [s_min, end];
- ``force_fixed``: the gripper's grip force;
- ``force_heuristic``: ``heuristic_safety`` x m g / (2 mu_min), from the instance's mass and its
  least part friction alone (what an estimate from a stated mass and friction gives: no
  geometry, no fragility), capped at the hand's max_force.

A force is *appropriate* when it lies in the pair's interval (1e-6 slack); its error is the
distance to the interval (0 inside). The learned rows are ``force_learned``'s.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
import pyarrow as pa

from phygrasp.baselines.ranked import vecs
from phygrasp.grasps.force_aware import oracle_force
from phygrasp.gripper import Gripper
from phygrasp.rng import rng_for
from phygrasp.schemas import FORCE_INTERVALS, FORCE_TEST, FORCED_PAIRS

FORCE_METHODS = ("force_oracle", "force_fixed", "force_heuristic")
SUBSETS = ("all", "heavy", "fragile")
OUTCOMES = ("success", "slipped", "broke", "collision_on_approach")  # the shares Table V shows
SLACK = 1e-6  # relative, on an interval's ends


def force_test_set(
    force_grasps: pa.Table, splits: pa.Table, max_per_object: int, seed: int, max_objects: int | None = None
) -> pa.Table:
    """The force-labelled instances of the test objects (FORCE_TEST), or of ``max_objects`` of them
    (``evaluation.object_subset``), at most ``max_per_object`` per object, a seeded subset
    rng_for(seed, "eval", "force", object)."""
    from phygrasp.evaluation import object_subset

    split = splits.select(["object_id", "split"]).to_pandas()
    objects = object_subset(split.object_id[split.split.isin(["test", "test_spare"])], max_objects, seed)
    by_object: dict[str, list[dict]] = {}
    for r in force_grasps.select(["instance_id", "object_id", "n_at_grip", "n_crushed_at_grip"]).to_pylist():
        if r["object_id"] in objects:
            by_object.setdefault(r["object_id"], []).append(r)
    out = []
    for oid in sorted(by_object):
        mine = sorted(by_object[oid], key=lambda r: r["instance_id"])
        keep = np.sort(rng_for(seed, "eval", "force", oid).permutation(len(mine))[:max_per_object])
        out += [mine[i] for i in keep]
    return pa.Table.from_pydict(
        {
            "instance_id": [r["instance_id"] for r in out],
            "object_id": [r["object_id"] for r in out],
            "heavy": [r["n_at_grip"] == 0 for r in out],
            "fragile": [r["n_crushed_at_grip"] > 0 for r in out],
        },
        schema=FORCE_TEST,
    )


def force_methods(
    force_grasps: pa.Table, instances: pa.Table, test_ids, gripper: Gripper, cfg: Mapping, gravity: float, seed: int
) -> tuple[dict[str, pa.Table], pa.Table]:
    """Every Table V method's top-1 pair and force (FORCED_PAIRS) on the test instances among
    ``force_grasps``'s rows, and the pair's interval (FORCE_INTERVALS: instance_id, its cloud indices, s_min, end; the
    methods share the pair). ``instances`` (INSTANCES) gives the heuristic its mass and friction,
    ``gravity`` (m/s^2) its weight; ``cfg``: evaluation.force."""
    test = set(test_ids)
    physical = {r["instance_id"]: r for r in instances.select(["instance_id", "mass", "part_friction"]).to_pylist()}
    rows: dict[str, dict[str, list]] = {m: {k: [] for k in FORCED_PAIRS.names} for m in FORCE_METHODS}
    spans: dict[str, list] = {k: [] for k in FORCE_INTERVALS.names}
    for i, iid in enumerate(force_grasps.column("instance_id").to_pylist()):
        if iid not in test:
            continue
        p1, p2 = vecs(force_grasps.column("pos_p1")[i]), vecs(force_grasps.column("pos_p2")[i])
        index = force_grasps.column("pos_index")[i].as_py()
        n1, n2 = vecs(force_grasps.column("pos_n1")[i]), vecs(force_grasps.column("pos_n2")[i])
        k = int(rng_for(seed, "eval", "force_pair", iid).permutation(len(p1))[0])
        lo = float(force_grasps.column("pos_squeeze_min")[i][k].as_py())
        hi = float(force_grasps.column("pos_squeeze_max")[i][k].as_py())
        inst = physical[iid]
        weight_squeeze = inst["mass"] * gravity / (2 * min(inst["part_friction"]))
        force = {
            "force_oracle": float(oracle_force(lo, hi, cfg["oracle_factor"])),
            "force_fixed": gripper.grip_force,
            "force_heuristic": min(cfg["heuristic_safety"] * weight_squeeze, gripper.max_force),
        }
        for m in FORCE_METHODS:
            for key, value in zip(FORCED_PAIRS.names, (iid, 0, p1[k], p2[k], n1[k], n2[k], 0.0, force[m])):
                rows[m][key].append(value.tolist() if isinstance(value, np.ndarray) else value)
        for key, value in zip(FORCE_INTERVALS.names, (iid, *index[k], lo, hi)):
            spans[key].append(value)
    methods = {m: pa.Table.from_pydict(r, schema=FORCED_PAIRS) for m, r in rows.items()}
    return methods, pa.Table.from_pydict(spans, schema=FORCE_INTERVALS)


def force_table(trials: Mapping[str, pa.Table], intervals: Mapping[str, pa.Table], test: pa.Table) -> pd.DataFrame:
    """Table V rows: per method and subset (all, heavy, fragile), the top-1 trials' outcome shares
    (%), the appropriate-force rate (%), the mean force error and the mean force (N).
    ``intervals`` (FORCE_INTERVALS) maps a method to the intervals of the pairs it grasps by (NaN
    ends: a pair that holds at no squeeze, never appropriate, no error); a method without them
    gets no rate or error. ``n`` counts the subset's test instances: one without a trial (a
    method that found no pair) is a failure, and has no force."""
    sets = test.to_pandas().set_index("instance_id")
    out = []
    for m, table in trials.items():
        t = table.to_pandas()
        t = t[t["rank"] == 0].set_index("instance_id").reindex(sets.index)  # no trial: a failure
        force = t["grip_force"]
        span = intervals[m].to_pandas().set_index("instance_id") if m in intervals else pd.DataFrame()
        known = t.index.isin(span.index) & force.notna()
        span = span.reindex(t.index)
        lo, hi = span.get("s_min", np.nan), span.get("end", np.nan)
        error = np.maximum(np.maximum(lo * (1 - SLACK) - force, force - hi * (1 + SLACK)), 0.0)
        for subset in SUBSETS:
            mine = t.index.isin(sets.index if subset == "all" else sets.index[sets[subset]])
            n, rated = int(mine.sum()), mine & known
            row = {"method": m, "subset": subset, "n": n}
            for reason in OUTCOMES:
                row[reason] = round(100.0 * float((t.reason[mine] == reason).mean()), 1) if n else np.nan
            measured = error[rated][np.isfinite(error[rated])]
            row["appropriate"] = round(100.0 * float((error[rated] == 0).mean()), 1) if rated.any() else np.nan
            row["force_error_n"] = round(float(measured.mean()), 2) if len(measured) else np.nan
            row["mean_force_n"] = round(float(force[mine].mean()), 2) if force[mine].notna().any() else np.nan
            out.append(row)
    return pd.DataFrame(out)
