"""The upper end of a candidate's admissible squeeze interval (docs/force-model.md §5.1).

s_max is the largest squeeze at which, for every external wrench w_k, some equilibrium force
distribution keeps each contact's normal force within its part's limit fmax_i; the hand squeezes
at most F_max (``gripper.max_force``), so the interval ends at min(s_max, F_max), the value
computed. Per wrench, with the variables of forces.py ([s, x], x in the contacts' frames):

  limit problem     max s      s.t.  G x = -w_k,  a·f1 - a·f2 = 2 s,  fn_i / fmax_i <= 1,  s <= F_max,
                                     ||(fa_i, fb_i)|| <= mu_i fn_i,  |tau_i| <= gamma_i fn_i

(the fragility problem's rows with s free and the objective -s; the ratio form keeps the
coefficients well scaled, and the cap keeps the problem's scale that of a hand even where a part
has no practical limit). The set of (s, x) meeting the constraints is convex, so the admissible
squeezes of one wrench form an interval ending at smax_k, and since every wrench is held at the
same squeeze, the interval's end is min_k smax_k. Exact screens, each a closed form or an
explicit feasible point (``screen=False`` solves every wrench), each capped at F_max:

- upper bounds H_k >= smax_k: at squeeze s the fingers push s - q and s + q (q = a·(m g) / 2)
  and a cone force pushes at most (c_i + mu_i sin_i) fn_i <= (c_i + mu_i sin_i) fmax_i, so
  s <= min((c_1 + mu_1 sin_1) fmax_1 + q, (c_2 + mu_2 sin_2) fmax_2 - q);
- lower bounds B_k <= smax_k: the least-norm equilibrium x_p,k plus s e holds w_k for s >= U_k
  (forces.explicit_solutions) and its normal forces grow by c_i per unit of s, so it stays within
  the limits up to s = min_i (fmax_i - fn_i(x_p,k)) / c_i; where that is >= U_k it is a bound;
- after each solve (wrench k at s with solution x), lower bounds for the other wrenches k':
  y = x - x_p,k + x_p,k' holds w_k' at s. Where y breaks a constraint, its convex combination
  with a point z = x_p,k' + s_z e of the line above (U_k' <= s_z <= B_k') holds w_k' for the least
  mixing weight that mends every constraint (each is convex); the mixture then moves along e
  until a normal force meets its limit. Its squeeze bounds smax_k'.

With the normals on the axis H_k = B_k = min(fmax_1 + q, fmax_2 - q), the exact value. A wrench
whose lower bound reaches F_max is known (its capped smax_k is F_max) and never solved. Each
candidate's other wrenches are solved in rounds, one per round: those without a lower bound first
(by H_k), then the least lower bound (the likeliest minimum), skipping any whose lower bound
exceeds the smallest smax_k found by 2e-6 (it cannot be the minimum). A solve within 2e-6 of F_max
counts as F_max (the cap row is active), so every minimum below F_max is a solve and screened and
unscreened values agree.

    fill_squeeze_limit(checker, res, which)  -> indices whose interval end is not to be trusted (NaN)
"""

from __future__ import annotations

import numpy as np

from phygrasp.grasps.candidates import CODE
from phygrasp.grasps.forces import REL_TOL, ForceChecker, ForceResult, _assemble, _axis_angles_and_pushes

END_SOLVED, END_NONE, END_FAILED = 0, 1, 2  # interval_ends' outcomes


def limit_upper_bounds(e, mu, fmax, axis, forces) -> np.ndarray:
    """Upper bounds H (M, K) on smax_k for external forces ``forces`` (K, 3): contact i pushes at
    most (c_i + mu_i sin_i) fmax_i along its closing direction, and the pushes are s -+ q."""
    c, sn, q = _axis_angles_and_pushes(e, axis, forces)
    cap = (c + mu * sn) * fmax  # (M, 2)
    return np.minimum(cap[None, :, 0] + q, cap[None, :, 1] - q).T


def limit_lower_bounds(xp, U, e, fmax) -> np.ndarray:
    """Lower bounds B (M, K) on smax_k from the explicit solutions x_p (M, K, 8) and their
    feasibility bounds U (M, K) (forces.explicit_solutions): x_p + s e is feasible for s >= U and
    within every limit for s <= min_i (fmax_i - fn_i(x_p)) / c_i; -inf where that range is empty."""
    top = ((fmax[:, None, :] - xp[:, :, [0, 4]]) / e[:, None, [0, 4]]).min(2)
    return np.where(U <= top, top, -np.inf)


def _constraints(y, mu, gamma, fmax) -> np.ndarray:
    """The constraints of distributions y (..., 8) as g <= 0, each convex in y: per contact the
    friction cone |(fa, fb)| - mu fn (which implies fn >= 0), the torsion |tau| - gamma fn and the
    limit fn - fmax."""
    out = []
    for i in range(2):
        fn = y[..., 4 * i]
        out += [
            np.hypot(y[..., 4 * i + 1], y[..., 4 * i + 2]) - mu[..., i] * fn,
            np.abs(y[..., 4 * i + 3]) - gamma[..., i] * fn,
            fn - fmax[..., i],
        ]
    return np.stack(out, axis=-1)


def moved_bounds(d: dict, J, k, s, x) -> np.ndarray:
    """Lower bounds (n, K) on every smax_k' of the candidates J (n,) of a check's data ``d`` from
    solutions x (n, 8) of their wrenches k (n,) at squeezes s (n,) (module docstring, third
    screen); -inf where the explicit solutions are not exact or no mixture mends y."""
    xp, e = d["xp"][J], d["e"][J][:, None]
    mu, gamma, fmax = d["mu"][J][:, None], d["gamma"][J][:, None], d["fmax"][J][:, None]
    B, U = d["lim_lo"][J], d["U"][J]
    y = x[:, None] - d["xp"][J, k][:, None] + xp  # holds w_k' at the squeeze s
    gy = _constraints(y, mu, gamma, fmax)
    usable = d["xp_ok"][J] & d["xp_ok"][J, k][:, None] & np.isfinite(B)
    out = np.full(B.shape, -np.inf)
    for w in (0.5, 1.0):  # z with slack on the limits and on the cones; z at B, limit reached
        sz = np.where(usable, (1 - w) * U + w * B, 0.0)
        z = xp + sz[..., None] * e
        gz = _constraints(z, mu, gamma, fmax)
        with np.errstate(divide="ignore", invalid="ignore"):
            theta = np.where(gy > 0, np.where(gz < gy, gy / (gy - gz), np.inf), 0.0).max(-1)
        ok = usable & (theta <= 1)
        theta = np.where(ok, theta, 0.0)
        mix = (1 - theta)[..., None] * y + theta[..., None] * z
        room = ((fmax - mix[..., [0, 4]]) / e[..., [0, 4]]).min(-1)  # along e up to the limits
        out = np.maximum(out, np.where(ok, (1 - theta) * s[:, None] + theta * sz + room, -np.inf))
    return out


def _bound_rows() -> tuple[np.ndarray, int]:
    """The limit problem's rows fn_i / fmax_i <= 1 (where b = 1) and its cap row s <= F_max."""
    one = np.ones((1, 2))
    A, _ = _assemble("limit", np.zeros((1, 6, 8)), np.zeros((1, 8)), 0 * one, 0 * one, one)
    return np.flatnonzero((A[0][:, [1, 5]] == 1.0).any(1)), int(np.flatnonzero(A[0][:, 0] == 1.0)[0])


def _prepare(checker: ForceChecker, d: dict) -> None:
    """The limit problem's data of a check's candidates (vectorised) and its bounds, and its
    solver, built from the check's first candidate as the other problems are (docs/force-model.md §5)."""
    prob = checker.problems["limit"]
    A, _ = _assemble("limit", d["G"], d["axial"], d["mu"], d["gamma"], 1.0 / d["fmax"])
    b = np.zeros((len(d["forces"]), prob.shape[0]))
    b[:, 0:3] = -d["forces"]  # G x = -w, w = (m g, 0) about the COM
    ratio_rows, cap_row = _bound_rows()
    b[:, ratio_rows] = 1.0
    b[:, cap_row] = checker.gripper.max_force
    d["lim"], d["b_lim"] = A[:, prob.rows, prob.cols], b
    d["lim_hi"] = limit_upper_bounds(d["e"], d["mu"], d["fmax"], d["axis"], d["forces"])
    d["lim_lo"] = limit_lower_bounds(d["xp"], d["U"], d["e"], d["fmax"])
    prob.build(d["lim"][0], b[0], checker.settings)


def fill_squeeze_limit(checker: ForceChecker, res: ForceResult, which) -> np.ndarray:
    """The interval end min(s_max, F_max) = min_k smax_k (``res.squeeze_limit``) of the feasible
    candidates ``which`` of the checker's last ``check``, after ``checker.fill_squeeze`` (whose s*
    it is checked against). Where a solve returns no solution, or the end lies below the candidate's
    s* or the grip force it was certified at (beyond the 2e-6 slack of the other bounds), the end is
    not to be trusted: it stays NaN and the label is left as it is; returns those indices."""
    todo = [c for c in np.asarray(which, dtype=np.int64) if res.code[c] == CODE["feasible"]]
    todo = np.array([c for c in todo if not np.isfinite(res.squeeze_limit[c])], dtype=np.int64)
    if not len(todo):
        return todo
    s_max, _ = interval_ends(checker, res, todo)
    F = checker.gripper.grip_force
    s_min = np.where(np.isfinite(res.squeeze[todo]), res.squeeze[todo], 0.0)
    bad = ~(s_max >= np.maximum(F, s_min) * (1 - 2 * REL_TOL))  # NaN, or contradicts the certificate
    res.squeeze_limit[todo[~bad]] = s_max[~bad]
    return todo[bad]


def interval_ends(checker: ForceChecker, res: ForceResult, todo: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """min(s_max, F_max) of candidates ``todo`` (n,) of the checker's last ``check``, whatever their
    code, and each one's outcome (n,): ``END_SOLVED``; ``END_NONE``, some wrench admits no squeeze
    within the limits and the cap (end NaN); ``END_FAILED``, a solve returned no answer (NaN)."""
    d = res._data
    if "lim" not in d or checker.problems["limit"].solver is None:
        _prepare(checker, d)
    cap = checker.gripper.max_force
    pos = {int(c): j for j, c in enumerate(d["idx"])}
    J = np.array([pos[int(c)] for c in todo], dtype=np.int64)
    low, high = np.minimum(d["lim_lo"][J], cap), np.minimum(d["lim_hi"][J], cap)
    s_max = np.full(len(J), cap)  # the hand squeezes no harder
    outcome = np.full(len(J), END_SOLVED, dtype=np.int8)
    open_ = np.ones(low.shape, dtype=bool)  # the wrenches that may still hold the minimum
    while True:  # rounds: one solve per candidate, then the bounds from all the new solutions
        if checker.screen:
            open_ &= ~(low > s_max[:, None] * (1 + 2 * REL_TOL)) & (low < cap)  # not the minimum, or known
        live = np.flatnonzero(open_.any(1))
        if not len(live):
            break
        key = np.where(open_[live], low[live], np.inf)
        blind = np.where(open_[live] & (key == -np.inf), high[live], np.inf)  # no lower bound: by H
        k = np.where(np.isfinite(blind).any(1), blind.argmin(1), key.argmin(1))
        open_[live, k] = False
        s, x = np.full(len(live), np.nan), np.zeros((len(live), 8))
        for i, (r, kk) in enumerate(zip(live, k)):
            st, si, xi = checker._solve("limit", d["lim"][J[r]], d["b_lim"][kk], res)
            if st != 0:  # no admissible squeeze, or no answer: nothing more to solve
                s_max[r], open_[r], outcome[r] = np.nan, False, END_NONE if st == 1 else END_FAILED
                continue
            s[i], x[i] = si, xi
            s_max[r] = min(s_max[r], cap if si >= cap * (1 - 2 * REL_TOL) else si)  # the cap row holds it
        ok = np.isfinite(s)
        if checker.screen and ok.any():
            moved = np.minimum(moved_bounds(d, J[live[ok]], k[ok], s[ok], x[ok]), cap)
            low[live[ok]] = np.maximum(low[live[ok]], moved)
    return s_max, outcome
