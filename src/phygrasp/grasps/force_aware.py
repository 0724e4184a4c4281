"""Force-aware positives (docs/force-model.md §5.2): the candidates that hold at SOME squeeze the hand
can apply, not only at the fixed grip force F.

A candidate that reached the force check is *admissible* when its squeeze interval
[s_min, min(s_max, F_max)] (§5.1) is not empty: some squeeze f <= F_max (``gripper.max_force``)
holds every wrench within the parts' limits. A positive at F is admissible by definition (F is in
its interval); a candidate that needs more than F (``grip_force_exceeded``) or crushes a part at F
(``fragility_exceeded``) is admissible when its least squeeze s* is at most F_max and its interval
end is at least s* (2e-6 slack, as for the other bounds). ``force_infeasible`` candidates hold at
no squeeze; ``solver_failure`` ones are never pairs.

    least_squeezes(checker, res, which)      -> s* (n,) up to the cap: inf beyond it, NaN on failure
    admissible(checker, res)                 -> Admissible (every candidate that holds at some force)
    fill_intervals(checker, res, adm, which) -> the kept ones' [s_min, end]; False where not trusted
    oracle_force(s_min, end, factor)          -> factor x s_min kept inside [s_min, end]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from phygrasp.grasps.candidates import CODE
from phygrasp.grasps.forces import REL_TOL, ForceChecker, ForceResult
from phygrasp.grasps.squeeze_limit import END_SOLVED, _prepare, interval_ends

BEYOND_GRIP = (CODE["grip_force_exceeded"], CODE["fragility_exceeded"])


@dataclass
class Admissible:
    """The admissible candidates of one check: indices into its result (n,), whether each is a
    positive at the grip force, and its interval [s_min, end] (N; NaN until ``fill_intervals`` for
    the positives at the grip force, whose admissibility needs no solve)."""

    index: np.ndarray
    at_grip: np.ndarray
    s_min: np.ndarray
    end: np.ndarray


def oracle_force(s_min, end, factor: float) -> np.ndarray:
    """The squeeze ``factor`` x s_min (N), kept inside each interval [s_min, end] (..., broadcast):
    the least squeeze that holds, with a margin, and never one that crushes."""
    s_min = np.asarray(s_min, dtype=np.float64)
    return np.minimum(np.maximum(factor * s_min, s_min), np.asarray(end, dtype=np.float64))


def least_squeezes(checker: ForceChecker, res: ForceResult, which: np.ndarray) -> np.ndarray:
    """The least squeeze s* = max_k s_k* of candidates ``which`` (n,) of the checker's last check,
    up to the gripper's max_force: inf where it is beyond the cap or no squeeze holds, NaN where a
    solve returns no answer. Screens: the lower bounds L_k (beyond the cap: no solve) and the upper
    bounds U_k (a wrench whose U_k cannot raise the maximum is skipped), as in ``fill_squeeze``."""
    d = res._data
    cap = checker.gripper.max_force
    pos = {int(c): j for j, c in enumerate(d["idx"])}
    out = np.full(len(which), np.nan)
    for n, c in enumerate(np.asarray(which, dtype=np.int64)):
        j = pos[int(c)]
        if checker.screen and d["L"][j].max() > cap * (1 + 2 * REL_TOL):
            out[n] = np.inf
            continue
        s = 0.0
        for k in np.argsort(-d["U"][j], kind="stable"):
            if checker.screen and d["U"][j, k] <= s:  # s_k* <= U_k cannot raise the maximum
                break
            st, sk, _ = checker._solve("squeeze", d["sq"][j], d["b_sq"][k], res)
            if st != 0:
                s = np.inf if st == 1 else np.nan
                break
            s = max(s, sk)
            if s > cap * (1 + REL_TOL):
                s = np.inf
                break
        out[n] = s
    return out


def admissible(checker: ForceChecker, res: ForceResult) -> Admissible:
    """Every candidate of the checker's last ``check`` that holds at some squeeze <= max_force.
    Exact screens decide most candidates beyond the grip force without a solve (``screen``): none
    holds where the least squeeze's lower bound max_k L_k exceeds the interval end's upper bound
    min_k H_k (§5.1 screen 1, capped); one holds where every wrench's explicit line x_p,k + s e
    holds it within the limits on a common squeeze, max_k U_k <= min_k B_k (§5.1 screen 2,
    capped). Their s_min and end stay NaN until ``fill_intervals``."""
    d = res._data
    cap = checker.gripper.max_force
    at_grip = np.flatnonzero(res.code == CODE["feasible"])
    beyond = np.flatnonzero(np.isin(res.code, BEYOND_GRIP))
    s_min, end = np.full(len(beyond), np.nan), np.full(len(beyond), np.nan)
    held = np.zeros(len(beyond), dtype=bool)
    todo = np.ones(len(beyond), dtype=bool)
    if checker.screen and len(beyond):
        if "lim" not in d or checker.problems["limit"].solver is None:
            _prepare(checker, d)
        J = _rows(d, beyond)
        top = np.minimum(d["lim_hi"][J].min(1), cap)
        held = d["U"][J].max(1) <= np.minimum(d["lim_lo"][J].min(1), cap) * (1 - 2 * REL_TOL)
        todo = ~held & ~(d["L"][J].max(1) > top * (1 + 2 * REL_TOL))
    s_min[todo] = least_squeezes(checker, res, beyond[todo])
    reach = np.flatnonzero(todo & (s_min <= cap * (1 + REL_TOL)))
    end[reach] = interval_ends(checker, res, beyond[reach])[0]
    with np.errstate(invalid="ignore"):
        held |= end >= s_min * (1 - 2 * REL_TOL)  # NaN (no squeeze, no answer): not admissible
    index = np.r_[at_grip, beyond[held]]
    order = np.argsort(index, kind="stable")
    return Admissible(  # the positives at the grip force keep what the fixed-force labels solved
        index=index[order],
        at_grip=np.r_[np.ones(len(at_grip), bool), np.zeros(int(held.sum()), bool)][order],
        s_min=np.r_[res.squeeze[at_grip], s_min[held]][order],
        end=np.r_[res.squeeze_limit[at_grip], end[held]][order],
    )


def fill_intervals(checker: ForceChecker, res: ForceResult, adm: Admissible, which: np.ndarray) -> np.ndarray:
    """Fill [s_min, end] of the admissible candidates at positions ``which`` (into ``adm``) where a
    screen or the fixed-force labels left them NaN; returns a mask over ``which``: False where a
    solve gave no answer or the interval contradicts what decided the candidate (an end below
    max(F, s*) for a positive at the grip force F, below s* or an s* beyond max_force otherwise)."""
    which = np.asarray(which, dtype=np.int64)
    todo = which[np.isnan(adm.s_min[which])]
    adm.s_min[todo] = least_squeezes(checker, res, adm.index[todo])
    todo = which[np.isnan(adm.end[which])]
    if len(todo):
        end, outcome = interval_ends(checker, res, adm.index[todo])
        adm.end[todo] = np.where(outcome == END_SOLVED, end, np.nan)
    F, cap = checker.gripper.grip_force, checker.gripper.max_force
    at_grip, s_min, end = adm.at_grip[which], adm.s_min[which], adm.end[which]
    with np.errstate(invalid="ignore"):
        reachable = s_min <= np.where(at_grip, F, cap) * (1 + REL_TOL)
        return reachable & (end >= np.where(at_grip, np.maximum(F, s_min), s_min) * (1 - 2 * REL_TOL))


def _rows(d: dict, which: np.ndarray) -> np.ndarray:
    """Rows of a check's data (``res._data``) of the candidates ``which``."""
    pos = {int(c): j for j, c in enumerate(d["idx"])}
    return np.array([pos[int(c)] for c in which], dtype=np.int64)
