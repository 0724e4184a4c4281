"""Job functions of the grasps stage: per-object point clouds and per-instance analytical labels.

    sample_clouds(objects_table, objects_dir, n_points, seed)            -> CLOUDS table
    label_instances(instances, objects_table, objects_dir, clouds, gripper, params, seed)
                                                                         -> (GRASPS, REJECTS, summary)
    label_instances_force_aware(...the same...)                         -> (GRASPS, REJECTS, FORCE_GRASPS, summary)
    label_error_warning(rejects)                                         -> warning text or None

Per instance: ``n_samples`` candidates (candidates.py), force check of the geometrically valid
ones (forces.py), then up to ``max_pairs`` positives (feasible) and ``max_pairs`` negatives, each a
uniformly random subset. Negatives are drawn by ``negative_mix`` (docs/force-model.md §7): each
group (``force`` = the candidates that reached the force check and failed it; the geometric
rejects ``pad_collision``, ``not_antipodal``, ``too_wide``) gets its share of ``max_pairs``, a
group with too few candidates leaves its share to the others in the mix's order; every negative
keeps its reason code. solver_failure and ray-degeneracy candidates are never pairs.
Instances with fewer than ``min_positives`` feasible candidates are rejected (too_few_positives,
also when no candidate passes the geometric screens); ``label_error`` is left for crashes, i.e.
bugs, and ``label_error_warning`` names them.
The exact least squeeze (for the margin) is solved only for the kept positives; a positive whose
margin solve fails becomes solver_failure and is replaced from the remaining feasible ones. Each
kept positive of a labelled instance then gets its admissible squeeze interval [s_min, min(s_max,
max_force)] (docs/force-model.md §5.1); an upper end that is not to be trusted is NaN and changes
nothing else.
"""

from __future__ import annotations

import logging
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pyarrow as pa
from scipy.spatial import cKDTree

from phygrasp.config import defaults, stage_params
from phygrasp.grasps.affordance import affordance_map
from phygrasp.grasps.candidates import CODE, sample_candidates
from phygrasp.grasps.force_aware import admissible, fill_intervals
from phygrasp.grasps.forces import ForceChecker, disturbance_gravities
from phygrasp.grasps.geometry import PartUnion
from phygrasp.grasps.squeeze_limit import fill_squeeze_limit
from phygrasp.gripper import Gripper
from phygrasp.objects import load_parts
from phygrasp.rng import rng_for
from phygrasp.schemas import CLOUDS, FORCE_GRASPS, GRASP_REASONS, GRASPS, REJECTS

log = logging.getLogger(__name__)
STAGE = "grasps"
FORCE_STAGE = "force_grasps"  # the force-aware subset's random stream
FORCE_NEG_STAGE = "force_grasps_neg"  # its negatives' stream, so the positives' draw is untouched

# the labeller's params as the workflow passes them (config.stage_params: the grasps section's
# labelling keys and gravity; the schema documents each key)
DEFAULT_PARAMS = stage_params(defaults())["label"]
# the reason codes of each negative group of ``negative_mix``
NEGATIVE_GROUPS = {
    "force": [CODE["force_infeasible"], CODE["grip_force_exceeded"], CODE["fragility_exceeded"]],
    "pad_collision": [CODE["pad_collision"]],
    "not_antipodal": [CODE["not_antipodal"]],
    "too_wide": [CODE["too_wide"]],
}


def sample_clouds(objects_table: pa.Table, objects_dir: Path, n_points: int, seed: int) -> pa.Table:
    """One area-uniform surface cloud per object (CLOUDS): ``n_points`` points with outward
    normals and part index, drawn from rng_for(seed, "cloud", object_id). An object whose meshes
    cannot be loaded or sampled is logged and left out; label_instances rejects its instances."""
    rows = []
    for row in objects_table.to_pylist():
        try:
            union = PartUnion(load_parts(objects_dir, row))
            xyz, normals, part, _ = union.sample(n_points, rng_for(seed, "cloud", row["object_id"]))
        except Exception as exc:  # bad geometry must not stop the run
            log.warning("no cloud for %s: %s", row["object_id"], exc)
            continue
        rows.append(
            {
                "object_id": row["object_id"],
                "xyz": xyz.astype(np.float32),
                "normals": normals.astype(np.float32),
                "part_index": part.astype(np.int16),
            }
        )
    return _to_table(rows, CLOUDS)


def cloud_arrays(clouds: pa.Table) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """object_id -> (xyz (P,3), normals (P,3), part_index (P,)) from a CLOUDS table."""
    out = {}
    for i, oid in enumerate(clouds.column("object_id").to_pylist()):
        xyz = _vec_list(clouds.column("xyz")[i])
        nrm = _vec_list(clouds.column("normals")[i])
        part = np.asarray(clouds.column("part_index")[i].values.to_numpy(zero_copy_only=False), dtype=np.int16)
        out[oid] = (xyz, nrm, part)
    return out


def label_instances(
    instances: pa.Table,
    objects_table: pa.Table,
    objects_dir: Path,
    clouds: pa.Table,
    gripper: Gripper,
    params: dict,
    seed: int,
    progress=None,
) -> tuple[pa.Table, pa.Table, dict]:
    """Analytical grasp labels for every instance (GRASPS), rejected instances (REJECTS) and a
    summary dict. Each object's meshes are loaded once for all its instances; any failure of one
    object or instance becomes a reject row. ``progress(done, total)`` is called per instance."""
    grasps, rejects, _, summary = _label_all(
        instances, objects_table, objects_dir, clouds, gripper, params, seed, progress, force_aware=False
    )
    return grasps, rejects, summary


def label_instances_force_aware(
    instances: pa.Table,
    objects_table: pa.Table,
    objects_dir: Path,
    clouds: pa.Table,
    gripper: Gripper,
    params: dict,
    seed: int,
    progress=None,
) -> tuple[pa.Table, pa.Table, pa.Table, dict]:
    """``label_instances`` and, from the same candidates and force check, the force-aware labels
    (FORCE_GRASPS, docs/force-model.md §5.2): every instance with at least ``min_positives``
    candidates that hold at some squeeze up to ``gripper.max_force``, its counts, and a random
    subset of up to ``max_pairs`` of those positives with their squeeze intervals and of up to
    ``max_pairs`` candidates that hold at no such squeeze (negatives). The GRASPS and
    REJECTS tables are ``label_instances``'s bit for bit but for the solve counts and times, which
    include the force-aware solves (the subset draws from a random stream of its own)."""
    return _label_all(instances, objects_table, objects_dir, clouds, gripper, params, seed, progress, force_aware=True)


def force_checker(gripper: Gripper, params: dict) -> ForceChecker:
    """The labeller's force check for the resolved labelling ``params``."""
    return ForceChecker(
        gripper,
        disturbance_gravities(params["gravity"], params["disturbance_tilt_deg"]),
        params["solver_max_iter"],
        params["solver_time_limit_s"],
        params["screen"],
    )


def _label_all(instances, objects_table, objects_dir, clouds, gripper, params, seed, progress, *, force_aware):
    p = {**DEFAULT_PARAMS, **(params or {})}
    unknown = set(p) - set(DEFAULT_PARAMS)
    if unknown:
        raise ValueError(f"unknown grasp label parameters: {sorted(unknown)}")
    checker = force_checker(gripper, p)
    objects = {r["object_id"]: r for r in objects_table.to_pylist()}
    cloud_of = cloud_arrays(clouds)
    by_object: dict[str, list[dict]] = {}
    for inst in instances.to_pylist():
        by_object.setdefault(inst["object_id"], []).append(inst)

    rows, rejects, force_rows, totals = [], [], [], Counter()
    stats, statuses = Counter(), Counter()
    total, done = instances.num_rows, 0
    t_start = time.perf_counter()
    for oid in sorted(by_object):
        insts = sorted(by_object[oid], key=lambda r: r["instance_id"])
        try:
            if oid not in objects:
                raise LookupError(f"object {oid} not in the objects table")
            union = PartUnion(load_parts(objects_dir, objects[oid]))
            geometry_error = None
        except Exception as exc:
            geometry_error = f"{type(exc).__name__}: {exc}"
        for inst in insts:
            iid = inst["instance_id"]
            try:
                if geometry_error is not None:
                    rejects.append(_reject(iid, "bad_geometry", geometry_error))
                elif oid not in cloud_of:
                    rejects.append(_reject(iid, "no_cloud", f"object {oid} has no point cloud"))
                else:
                    row, reject = label_instance(union, cloud_of[oid], inst, gripper, checker, p, seed, force_aware)
                    info = row if reject is None else reject
                    if (force := info.pop("_force", None)) is not None:
                        force_rows.append(force)
                    totals.update(info["_counts"])
                    stats["n_solves"] += info["_n_solves"]
                    stats["solve_time_s"] += info["_solve_time"]
                    statuses.update(info["_statuses"])
                    if reject is not None:
                        rejects.append(_reject(iid, reject["reason"], reject["detail"]))
                    else:
                        rows.append(row)
            except Exception as exc:  # a bug or bad data in one instance must not stop the run
                log.exception("labelling %s failed", iid)
                rejects.append(_reject(iid, "label_error", f"{type(exc).__name__}: {exc}"))
            done += 1
            if progress is not None:
                progress(done, total)
    wall = time.perf_counter() - t_start
    summary = {
        "n_instances": total,
        "n_labelled": len(rows),
        "n_rejected": len(rejects),
        "reject_reasons": dict(Counter(r["reason"] for r in rejects)),
        "reason_counts": {r: int(totals.get(r, 0)) for r in GRASP_REASONS},
        "n_solves": int(stats["n_solves"]),
        "solve_time_s": float(stats["solve_time_s"]),
        "wall_time_s": wall,
        "solver_statuses": dict(statuses),
        "solves_per_s": float(stats["n_solves"] / stats["solve_time_s"]) if stats["solve_time_s"] > 0 else 0.0,
        "mean_positives_kept": float(np.mean([len(r["pos_margin"]) for r in rows])) if rows else 0.0,
        "n_untrusted_squeeze_max": int(sum(np.isnan(r["pos_squeeze_max"]).sum() for r in rows)),
    }
    for r in rows:
        for k in ("_counts", "_n_solves", "_solve_time", "_statuses"):
            r.pop(k)
    rejects = _to_table(rejects, REJECTS)
    warning = label_error_warning(rejects)
    if warning:
        log.warning(warning)
    if force_aware:
        summary["n_force_labelled"] = len(force_rows)
        summary["n_force_only"] = sum(r["n_at_grip"] < p["min_positives"] for r in force_rows)
    return _to_table(rows, GRASPS), rejects, _to_table(force_rows, FORCE_GRASPS), summary


def label_error_warning(rejects: pa.Table, n_examples: int = 3) -> str | None:
    """A warning naming the ``label_error`` rows of a grasps REJECTS table, or None without any.
    Every other reject reason is a property of the instance; label_error means labelling crashed
    (a bug), so a run must not end without saying so."""
    errors = [r for r in rejects.to_pylist() if r["reason"] == "label_error"]
    if not errors:
        return None
    details = Counter(r["detail"] for r in errors).most_common(n_examples)
    return (
        f"{len(errors)} instance(s) ended as label_error, a labelling bug rather than a property of "
        f"the instance (e.g. {', '.join(r['id'] for r in errors[:n_examples])}; see the label_grasps logs). "
        "Most common: " + "; ".join(f"{n} x {d}" for d, n in details)
    )


def label_instance(
    union: PartUnion,
    cloud,
    inst: dict,
    gripper: Gripper,
    checker: ForceChecker,
    params: dict,
    seed: int,
    force_aware: bool = False,
):
    """Label one instance. Returns (GRASPS row dict, None) or (None, reject dict); both carry the
    private keys ``_counts`` (reason -> count), ``_n_solves``, ``_solve_time`` and ``_statuses``,
    and with ``force_aware`` ``_force``: its FORCE_GRASPS row dict, or None."""
    t0 = time.perf_counter()
    iid = inst["instance_id"]
    friction = np.asarray(inst["part_friction"], dtype=np.float64)
    fmax = np.asarray(inst["part_max_force"], dtype=np.float64)
    pref = np.asarray(inst["part_preference"], dtype=np.float64)
    if not (len(friction) == len(fmax) == len(pref) == union.n_parts):
        raise ValueError(f"{iid}: per-part lists do not match the object's {union.n_parts} parts")
    mass, com = float(inst["mass"]), np.asarray(inst["com"], dtype=np.float64)
    physical = (
        np.isfinite(mass)
        and mass > 0
        and np.all(np.isfinite(com))
        and np.all(np.isfinite(friction) & (friction > 0))
        and np.all(fmax > 0)
    )
    if not physical:  # never hand NaNs or nonsense to the solver (it refuses mu <= 0 outright)
        detail = f"mass {mass}, com {com.tolist()}, friction {friction.tolist()}, max force {fmax.tolist()}"
        return None, {
            "reason": "bad_instance",
            "detail": detail,
            "_counts": {},
            "_n_solves": 0,
            "_solve_time": 0.0,
            "_statuses": {},
        }
    rng = rng_for(seed, STAGE, iid)
    cand = sample_candidates(
        union, int(params["n_samples"]), friction, pref, gripper, rng, float(params["pad_fit_tolerance"])
    )
    pend, res = checker.check_candidates(cand, friction, fmax, mass, com)
    n_keep = int(params["max_pairs"])
    pos = np.zeros(0, dtype=np.int64)
    while True:  # keep a random subset of the positives and solve their exact margins
        feasible = np.flatnonzero(res.code == CODE["feasible"])
        pos = np.r_[pos, _subset(rng, np.setdiff1d(feasible, pos), n_keep - len(pos))]
        if not checker.fill_squeeze(res, pos).size:
            break
        pos = pos[res.code[pos] == CODE["feasible"]]
    pos = np.sort(pos)
    cand.code[pend] = res.code

    counts = np.bincount(cand.code, minlength=len(GRASP_REASONS))
    pos_all = np.flatnonzero(cand.code == CODE["feasible"])
    labelled = len(pos_all) >= int(params["min_positives"])
    if labelled:  # the kept positives' interval ends (NaN where not trusted: the label stays, §5.1)
        fill_squeeze_limit(checker, res, pos)
    xyz, _, _ = cloud
    tree = cKDTree(xyz)
    # after the fixed-force solves (so their bits are untouched; it reuses them), from a stream of its own
    force = _force_row(inst, cand, pend, checker, res, tree, params, seed) if force_aware else None
    if not labelled:
        detail = (
            f"{len(pos_all)} feasible of {len(cand.code)} candidates (need {params['min_positives']}); "
            + ", ".join(f"{r}={c}" for r, c in zip(GRASP_REASONS, counts) if c)
        )
        return None, {"reason": "too_few_positives", "detail": detail, **_private(counts, res), "_force": force}
    squeeze = np.full(len(cand.code), np.nan)
    squeeze[pend] = res.squeeze
    limit = np.full(len(cand.code), np.nan)
    limit[pend] = res.squeeze_limit
    pos = pend[pos]

    neg = negative_subset(rng, cand.code, params["negative_mix"], n_keep)

    sigma = float(params["affordance_sigma_rel"]) * union.diagonal
    contacts = np.concatenate([cand.p1[pos_all], cand.p2[pos_all]])
    row = {
        "instance_id": iid,
        "object_id": inst["object_id"],
        **_pairs("pos", cand, pos, tree),
        "pos_margin": (gripper.grip_force / squeeze[pos]).astype(np.float32),
        "pos_squeeze_min": squeeze[pos].astype(np.float32),
        "pos_squeeze_max": limit[pos].astype(np.float32),
        **_pairs("neg", cand, neg, tree),
        "neg_reason": [GRASP_REASONS[c] for c in cand.code[neg]],
        "affordance": affordance_map(xyz.astype(np.float64), contacts, sigma),
        "reason_counts": dict(zip(GRASP_REASONS, counts.tolist())),
        "n_candidates": len(cand.code),
        "n_positive": len(pos_all),
        "n_solves": res.n_solves,
        "solve_time_s": res.solve_time,
        "label_time_s": time.perf_counter() - t0,
        **_private(counts, res),
        "_force": force,
    }
    return row, None


def _force_row(inst, cand, pend, checker: ForceChecker, res, tree: cKDTree, params: dict, seed: int) -> dict | None:
    """The FORCE_GRASPS row of one instance (docs/force-model.md §5.2), or None with fewer than
    ``min_positives`` admissible candidates. ``res`` is the check of the candidates ``pend``."""
    adm = admissible(checker, res)
    if len(adm.index) < int(params["min_positives"]):
        return None
    rng = rng_for(seed, FORCE_STAGE, inst["instance_id"])
    n_keep, kept = int(params["max_pairs"]), np.zeros(0, dtype=np.int64)
    out = np.zeros(len(adm.index), dtype=bool)  # those whose interval is not to be trusted
    while True:  # a random subset of the admissible ones; replace any whose interval fails
        pool = np.setdiff1d(np.flatnonzero(~out), kept)
        kept = np.r_[kept, _subset(rng, pool, n_keep - len(kept))]
        trusted = fill_intervals(checker, res, adm, kept)
        if trusted.all():
            break
        out[kept[~trusted]] = True
        kept = kept[trusted]
    kept = np.sort(kept)
    held_by_none = np.setdiff1d(np.flatnonzero(res.code != CODE["solver_failure"]), adm.index)
    neg = _subset(rng_for(seed, FORCE_NEG_STAGE, inst["instance_id"]), held_by_none, n_keep)
    return {
        "instance_id": inst["instance_id"],
        "object_id": inst["object_id"],
        **_pairs("pos", cand, pend[adm.index[kept]], tree),
        "pos_squeeze_min": adm.s_min[kept].astype(np.float32),
        "pos_squeeze_max": adm.end[kept].astype(np.float32),
        **_pairs("neg", cand, pend[neg], tree),
        "n_admissible": len(adm.index),
        "n_at_grip": int(adm.at_grip.sum()),
        # admissible although F crushes a part: only a squeeze below F holds it (§5.2)
        "n_crushed_at_grip": int(np.sum(res.code[adm.index] == CODE["fragility_exceeded"])),
    }


def _private(counts: np.ndarray, res) -> dict:
    """The private keys of a row or reject (label_instances sums them into the summary)."""
    return {
        "_counts": dict(zip(GRASP_REASONS, counts.tolist())),
        "_n_solves": res.n_solves,
        "_solve_time": res.solve_time,
        "_statuses": res.statuses,
    }


def negative_subset(rng: np.random.Generator, code: np.ndarray, mix: dict[str, float], n_keep: int) -> np.ndarray:
    """Indices (ascending) of up to ``n_keep`` negatives among candidates with reason ``code``
    (C,). ``mix`` maps NEGATIVE_GROUPS keys to weights: group g gets floor(w_g / sum(w) x n_keep)
    random candidates (the rounding remainder goes to the first group); what a group cannot fill
    is filled from the other groups in the mix's order. Groups of weight 0 are never used."""
    groups = [g for g, w in mix.items() if w > 0]
    total = sum(mix[g] for g in groups)
    pools = {g: np.flatnonzero(np.isin(code, NEGATIVE_GROUPS[g])) for g in groups}
    quota = {g: int(np.floor(mix[g] / total * n_keep)) for g in groups}
    if groups:
        quota[groups[0]] += n_keep - sum(quota.values())
    chosen = {g: _subset(rng, pools[g], quota[g]) for g in groups}
    for g in groups:  # shares the short groups left, in mix order
        spare = n_keep - sum(len(c) for c in chosen.values())
        if spare <= 0:
            break
        chosen[g] = np.r_[chosen[g], _subset(rng, np.setdiff1d(pools[g], chosen[g]), spare)]
    return np.sort(np.concatenate([np.zeros(0, np.int64), *chosen.values()]).astype(np.int64))


def _subset(rng: np.random.Generator, idx: np.ndarray, k: int) -> np.ndarray:
    """A uniformly random subset of at most ``k`` of ``idx``, in ascending order."""
    if len(idx) <= k:
        return idx
    return np.sort(rng.choice(idx, size=k, replace=False))


def _pairs(prefix: str, cand, sel: np.ndarray, tree: cKDTree) -> dict:
    """The pair columns of candidates ``sel``; cloud indices are the nearest cloud points."""
    i1 = tree.query(cand.p1[sel])[1] if len(sel) else np.zeros(0, dtype=np.int64)
    i2 = tree.query(cand.p2[sel])[1] if len(sel) else np.zeros(0, dtype=np.int64)
    return {
        f"{prefix}_index": np.stack([i1, i2], axis=1).astype(np.int32),
        f"{prefix}_p1": cand.p1[sel],
        f"{prefix}_p2": cand.p2[sel],
        f"{prefix}_n1": cand.n1[sel].astype(np.float32),
        f"{prefix}_n2": cand.n2[sel].astype(np.float32),
        f"{prefix}_part": np.stack([cand.part1[sel], cand.part2[sel]], axis=1).astype(np.int16),
        f"{prefix}_width": cand.width[sel].astype(np.float32),
    }


def _reject(iid: str, reason: str, detail: str) -> dict:
    return {"id": iid, "stage": STAGE, "reason": reason, "detail": detail}


def _vec_list(scalar) -> np.ndarray:
    """A list<fixed_size_list<float, 3>> cell as an (n, 3) float64 array."""
    return np.asarray(scalar.values.flatten().to_numpy(zero_copy_only=False), dtype=np.float64).reshape(-1, 3)


def _to_table(rows: list[dict], schema: pa.Schema) -> pa.Table:
    """Rows (numpy arrays allowed) -> a table with exactly ``schema``."""
    cols = {}
    for f in schema:
        vals = [r[f.name] for r in rows]
        cols[f.name] = pa.array([_plain(v) for v in vals], type=f.type)
    return pa.table(cols, schema=schema)


def _plain(v):
    """numpy arrays -> nested Python lists (what pa.array takes for nested list types)."""
    return v.tolist() if isinstance(v, np.ndarray) else v
