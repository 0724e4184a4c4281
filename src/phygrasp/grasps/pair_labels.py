"""The squeeze interval of given grasp pairs (docs/force-model.md §5.2): a method's own pair, as
the labeller would label it, for Table V's appropriate-force rate of the learned rows.

    pair_intervals(union, inst, cloud, p1, p2, gripper, checker, pad_tolerance) -> (s_min, end), (n,) each
    label_pairs(pairs, instances, objects_table, objects_dir, clouds, gripper, params) -> FORCE_INTERVALS

A pair (p1, p2) of cloud points closes along p2 - p1: its first contact is p1, on the part and
with the normal of its nearest cloud point, its second where that line leaves the object
(``candidates.trace_pairs``), so the geometric screens judge it as they judge a sampled
candidate. Its interval is the candidate's [s_min, min(s_max, max_force)] (§5.1); both ends are
NaN where the pair is no candidate (a geometric reject), holds at no squeeze up to max_force,
or a solve gives no answer.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
from scipy.spatial import cKDTree

from phygrasp.grasps.candidates import trace_pairs
from phygrasp.grasps.force_aware import admissible, fill_intervals
from phygrasp.grasps.forces import ForceChecker
from phygrasp.grasps.geometry import PartUnion
from phygrasp.gripper import Gripper
from phygrasp.schemas import FORCE_INTERVALS


def pair_intervals(
    union: PartUnion, inst: dict, cloud, p1, p2, gripper: Gripper, checker: ForceChecker, pad_tolerance: float
) -> tuple[np.ndarray, np.ndarray]:
    """[s_min, end] (N) of the pairs (p1, p2) (n, 3) of one instance (an INSTANCES row) on the
    object ``union`` with CLOUDS arrays ``cloud`` (xyz, normals, part_index)."""
    xyz, normals, part = cloud
    p1, p2 = np.asarray(p1, np.float64).reshape(-1, 3), np.asarray(p2, np.float64).reshape(-1, 3)
    s_min, end = np.full(len(p1), np.nan), np.full(len(p1), np.nan)
    span = np.linalg.norm(p2 - p1, axis=1)
    ok = np.flatnonzero(span > 0)
    if not len(ok):
        return s_min, end
    k = cKDTree(xyz).query(p1[ok])[1]
    friction = np.asarray(inst["part_friction"], np.float64)
    fmax = np.asarray(inst["part_max_force"], np.float64)
    v = (p2[ok] - p1[ok]) / span[ok, None]
    cand = trace_pairs(
        union, p1[ok], normals[k].astype(np.float64), part[k].astype(np.int16), v, friction, gripper, pad_tolerance
    )
    pend, res = checker.check_candidates(cand, friction, fmax, float(inst["mass"]), np.asarray(inst["com"], np.float64))
    if not len(pend):
        return s_min, end
    adm = admissible(checker, res)
    trusted = fill_intervals(checker, res, adm, np.arange(len(adm.index)))
    at = ok[pend[adm.index[trusted]]]
    s_min[at], end[at] = adm.s_min[trusted], adm.end[trusted]
    return s_min, end


def label_pairs(
    pairs: pa.Table,
    instances: pa.Table,
    objects_table: pa.Table,
    objects_dir: Path,
    clouds: pa.Table,
    gripper: Gripper,
    params: dict | None,
) -> pa.Table:
    """FORCE_INTERVALS of the top-1 pair (rank 0 of RANKED_PAIRS or FORCED_PAIRS ``pairs``) of
    every instance of ``instances`` that has one; ``params``: the labeller's (grasps.labels)."""
    from phygrasp.grasps.labels import DEFAULT_PARAMS, cloud_arrays, force_checker
    from phygrasp.objects import load_parts

    p = {**DEFAULT_PARAMS, **(params or {})}
    checker = force_checker(gripper, p)
    objects = {r["object_id"]: r for r in objects_table.to_pylist()}
    cloud_of = cloud_arrays(clouds)
    top = pairs.filter(pc.equal(pairs.column("rank"), 0))
    rows = {name: [] for name in FORCE_INTERVALS.names}
    unions: dict[str, PartUnion] = {}
    for inst in sorted(instances.to_pylist(), key=lambda r: (r["object_id"], r["instance_id"])):
        mine = top.filter(pc.equal(top.column("instance_id"), inst["instance_id"]))
        if not mine.num_rows:
            continue
        oid = inst["object_id"]
        if oid not in unions:
            unions[oid] = PartUnion(load_parts(objects_dir, objects[oid]))
        p1, p2 = (np.asarray(mine.column(c).to_pylist(), np.float64) for c in ("p1", "p2"))
        lo, hi = pair_intervals(unions[oid], inst, cloud_of[oid], p1, p2, gripper, checker, p["pad_fit_tolerance"])
        tree = cKDTree(cloud_of[oid][0])
        for name, value in zip(
            FORCE_INTERVALS.names, (inst["instance_id"], tree.query(p1)[1][0], tree.query(p2)[1][0], lo[0], hi[0])
        ):
            rows[name].append(value)
    return pa.Table.from_pydict(rows, schema=FORCE_INTERVALS)
