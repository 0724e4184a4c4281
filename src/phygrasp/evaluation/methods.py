"""Every method's ranked contact pairs (RANKED_PAIRS), checked and evaluated in the simulator.

Every method yields, per test instance, pairs ranked best first (rank 0 = top-1), with both
contacts and outward normals in the object frame and the method's score:

- the baselines (``phygrasp.baselines``): the analytical planner (upper bound), physics-blind
  analytical, Contact-GraspNet and VGN;
- ``phygrasp`` and its ablations: the bridge network's PREDICTIONS rows (``from_predictions``).

``check_pairs`` applies the network's cloud-only pair check (``phygrasp.grasps.pair_check``) to a
learned baseline's ranked pairs, so that every learned method is held to the same test;
``evaluate`` simulates the first ``top_k`` pairs of every instance (SIM_TRIALS rows);
``read_method_trials`` reads several methods' simulated shards back, one table per method.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from phygrasp.baselines.ranked import vecs
from phygrasp.gripper import Gripper
from phygrasp.objects import load_parts
from phygrasp.schemas import RANKED_PAIRS, SIM_TRIALS, read_tables

log = logging.getLogger(__name__)


def from_predictions(predictions: pa.Table) -> pa.Table:
    """The bridge network's PREDICTIONS as RANKED_PAIRS (ranks renumbered 0.. per instance in
    the network's order)."""
    t = predictions.select(RANKED_PAIRS.names).sort_by([("instance_id", "ascending"), ("rank", "ascending")])
    iid = t.column("instance_id").to_numpy(zero_copy_only=False)
    start = np.r_[0, np.flatnonzero(iid[1:] != iid[:-1]) + 1] if len(iid) else np.zeros(0, int)
    rank = np.arange(len(iid)) - np.repeat(start, np.diff(np.r_[start, len(iid)]))
    return t.set_column(t.schema.get_field_index("rank"), "rank", pa.array(rank, pa.int32())).cast(RANKED_PAIRS)


def check_pairs(
    pairs: pa.Table, clouds: pa.Table, instance_object: Mapping[str, str], check_cfg: Mapping, gripper: Gripper
) -> tuple[pa.Table, dict[str, int]]:
    """The pairs of RANKED_PAIRS ``pairs`` that pass the cloud-only check of ``check_cfg``
    (antipodal_deg, pad_tolerance) on their object's CLOUDS row, in their order, ranks renumbered
    0.. per instance (an instance none of whose pairs passes keeps them all, as the network's
    inference does); and the count of pairs per CHECK_REASONS code."""
    from phygrasp.grasps.pair_check import CHECK_REASONS, CloudPairCheck

    ids = clouds.column("object_id").to_pylist()
    row_of = {o: k for k, o in enumerate(ids)}
    t = pairs.sort_by([("instance_id", "ascending"), ("rank", "ascending")])
    iid = t.column("instance_id").to_pylist()
    p1, p2 = vecs(t.column("p1")), vecs(t.column("p2"))
    reason = np.zeros(len(iid), np.int8)
    checks: dict[str, CloudPairCheck] = {}
    bounds = [k for k in range(1, len(iid)) if iid[k] != iid[k - 1]]
    groups = list(zip([0, *bounds], [*bounds, len(iid)])) if iid else []  # (start, stop) per instance
    for start, stop in groups:
        rows = slice(start, stop)
        oid = instance_object[iid[start]]
        if oid not in checks:
            checks.clear()  # sorted by instance id (<object_id>:<k>): one object's instances in a row
            k = row_of[oid]
            checks[oid] = CloudPairCheck(
                vecs(clouds.column("xyz")[k]),
                vecs(clouds.column("normals")[k]),
                gripper,
                check_cfg["antipodal_deg"],
                check_cfg["pad_tolerance"],
            )
        reason[rows] = checks[oid].check_contacts(p1[rows], p2[rows])
    keep = reason == 0
    for start, stop in groups:
        keep[start:stop] |= not keep[start:stop].any()
    kept = t.filter(pa.array(keep))
    counts = {name: int((reason == c).sum()) for c, name in enumerate(CHECK_REASONS)}
    return from_predictions(kept), counts


def evaluate(
    pairs: pa.Table,
    method: str,
    instances: pa.Table,
    objects: pa.Table,
    objects_dir: Path,
    gripper: Gripper,
    sim_cfg: Mapping,
    cache_dir: Path,
    top_k: int,
    *,
    stop_after_success: bool,
) -> pa.Table:
    """Simulate the ``top_k`` best-ranked pairs of every instance in ``instances`` (SIM_TRIALS).
    Instances without pairs get no rows (the tables count them as failures). ``stop_after_success``:
    the pairs ranked after an instance's first success get their approach checked only
    (``simulation.trial``), which leaves every top-k success and the collision share unchanged.
    ``pairs`` is RANKED_PAIRS (every pair closes at ``gripper.grip_force``) or FORCED_PAIRS (each
    at its own ``grip_force``, capped at ``gripper.max_force``); each trial records its force."""
    from phygrasp.simulation import simulate_pairs

    objs = {r["object_id"]: r for r in objects.to_pylist()}
    pairs = pairs.filter(pc.less(pairs.column("rank"), top_k))
    out: dict[str, list] = {k: [] for k in SIM_TRIALS.names}
    parts_cache: dict[str, list] = {}
    for inst in sorted(instances.to_pylist(), key=lambda r: (r["object_id"], r["instance_id"])):
        mine = pairs.filter(pc.equal(pairs.column("instance_id"), inst["instance_id"])).sort_by("rank")
        if mine.num_rows == 0:
            continue
        oid = inst["object_id"]
        if oid not in parts_cache:
            parts_cache.clear()  # instances are grouped by object: keep one object's meshes
            parts_cache[oid] = load_parts(objects_dir, objs[oid])
        contacts = np.stack([vecs(mine.column("p1")), vecs(mine.column("p2"))], 1)
        normals = np.stack([vecs(mine.column("n1")), vecs(mine.column("n2"))], 1)
        forces = mine.column("grip_force").to_numpy() if "grip_force" in mine.column_names else None
        results = simulate_pairs(
            parts_cache[oid], inst, contacts, gripper, sim_cfg, Path(cache_dir), normals, stop_after_success, forces
        )
        for rank, res in zip(mine.column("rank").to_pylist(), results):
            out["instance_id"].append(inst["instance_id"])
            out["method"].append(method)
            out["rank"].append(rank)
            for k in ("success", "reason", "max_force_per_part", "lift_height", "grip_force", "duration_s"):
                out[k].append(res[k])
    return pa.Table.from_pydict(out, schema=SIM_TRIALS)


def read_method_trials(paths: Sequence, methods: Sequence[str]) -> dict[str, pa.Table]:
    """Method -> its SIM_TRIALS, from ``paths`` listed method-major as the rules' ``expand`` lists
    them: every shard of the first of ``methods``, then every shard of the next, and so on."""
    n_shards = len(paths) // max(len(methods), 1)
    if n_shards * len(methods) != len(paths):
        raise ValueError(f"{len(paths)} trial files do not split into {len(methods)} methods' shards")
    return {m: read_tables(paths[k * n_shards : (k + 1) * n_shards], SIM_TRIALS) for k, m in enumerate(methods)}
