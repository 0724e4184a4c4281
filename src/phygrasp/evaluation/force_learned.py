"""Table V's learned rows (issue 38): PhyGrasp variants grasping with their force heads.

    learned_force_methods(variants, kinds)                               -> the rows' method names
    learned_force_pairs(bridge_dir, head_dir, data, shared, cfg, gripper) -> {method: FORCED_PAIRS}

Per variant ``v`` with a force head (``phygrasp.network.force_head``), on Table V's test set:

- ``v_fixed``: the variant's own top-1 pair (its inference as for Table I, pair check included)
  at the gripper's grip force;
- ``v_force``: the same pair at the head's force;
- ``v_force_shared``: the pair the rows without a network share (``force_table.force_methods``)
  at the head's force, so this row differs from ``force_oracle``'s in the force alone.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from phygrasp.gripper import Gripper
from phygrasp.schemas import FORCED_PAIRS

KINDS = ("fixed", "force", "force_shared")
OWN_PAIR = ("fixed", "force")  # the rows that grasp by the variant's own pair


def learned_force_methods(variants, kinds=KINDS) -> list[str]:
    """Method names of the learned rows of ``kinds``, variant-major."""
    return [f"{v}_{kind}" for v in variants for kind in kinds]


def _with_force(pairs: pa.Table, force) -> pa.Table:
    """RANKED_PAIRS (or FORCED_PAIRS) ``pairs`` closing at ``force`` (N, scalar or per pair)."""
    force = np.broadcast_to(np.asarray(force, np.float64), (pairs.num_rows,))
    plain = pairs.drop_columns([c for c in pairs.column_names if c == "grip_force"])
    return plain.append_column("grip_force", pa.array(force, pa.float64())).cast(FORCED_PAIRS)


def learned_force_pairs(
    bridge_dir: Path,
    head_dir: Path,
    data,
    test_ids,
    shared: pa.Table,
    shared_index: pa.Table,
    inference: Mapping,
    gripper: Gripper,
    variant: str,
    device: str = "auto",
) -> dict[str, pa.Table]:
    """The three FORCED_PAIRS tables of ``variant`` on the instances ``test_ids`` of ``data`` (a
    BridgeData of the force-labelled instances). ``shared``: the shared pairs (FORCED_PAIRS of a row without
    a network); ``shared_index``: FORCE_INTERVALS, their cloud indices i, j."""
    from phygrasp.evaluation.methods import from_predictions
    from phygrasp.network import predict_pairs
    from phygrasp.network.force_head import predict_forces

    data = replace(data, split=np.where(np.isin(data.instance_ids, list(test_ids)), "test", "unused"))
    predictions, _ = predict_pairs(bridge_dir, data, "test", inference, gripper, device=device)
    top1 = predictions.filter(pc.equal(predictions.column("rank"), 0))
    tested = set(data.instance_ids[k] for k in data.indices("test"))
    shared_index = shared_index.filter(
        pa.array([iid in tested for iid in shared_index.column("instance_id").to_pylist()])
    )
    ij = {r["instance_id"]: (r["i"], r["j"]) for r in shared_index.select(["instance_id", "i", "j"]).to_pylist()}
    shared = shared.filter(pa.array([iid in ij for iid in shared.column("instance_id").to_pylist()], pa.bool_()))
    shared_ids = shared.column("instance_id").to_pylist()
    # the own and the shared pairs in one call: the head and its bridge are loaded once
    ids = top1.column("instance_id").to_pylist() + shared_ids
    i = top1.column("i").to_pylist() + [ij[iid][0] for iid in shared_ids]
    j = top1.column("j").to_pylist() + [ij[iid][1] for iid in shared_ids]
    row = {iid: k for k, iid in enumerate(data.instance_ids)}
    index = np.array([row[iid] for iid in ids], np.int64)
    force = predict_forces(bridge_dir, head_dir, data, index, np.array(i), np.array(j), gripper.max_force, device)
    own = from_predictions(top1)
    own_force, shared_force = force[: top1.num_rows], force[top1.num_rows :]
    return {
        f"{variant}_fixed": _with_force(own, gripper.grip_force),
        f"{variant}_force": _with_force(own, own_force),
        f"{variant}_force_shared": _with_force(shared, shared_force),
    }
