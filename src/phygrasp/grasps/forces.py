"""The force check of a two-finger soft-contact grasp: per-wrench SOCPs solved with clarabel, behind
exact analytic screens (docs/force-model.md §4-6).

Per candidate and external wrench w_k (gravity about the true COM and its tilted variants), with
contact variables x = [fn1, fa1, fb1, tau1, fn2, fa2, fb2, tau2] (normal force, two tangential
forces, torsion, in each contact's frame whose normal points INTO the object):

  squeeze problem   min s      s.t.  G x = -w_k,  a·f1 - a·f2 = 2 s,  s >= 0,
                                     ||(fa_i, fb_i)|| <= mu_i fn_i,  |tau_i| <= gamma_i fn_i
  fragility problem min t      s.t.  the same with s fixed to the grip force F, and fn_i / fmax_i <= t
  limit problem     max s      s.t.  the squeeze problem's rows with fn_i / fmax_i <= 1 and
                                     s <= F_max, the gripper's max_force (squeeze_limit.py)

For an antipodal pair (the closing axis a inside both friction cones, p2 - p1 along a) the internal
squeeze e (f1 += a, f2 -= a) is inside both cones and has no wrench, so the squeezes holding w_k
form a half-line [s_k*, inf). Hence the joint problem over all K wrenches (one squeeze, K force
distributions) separates: s* = max_k s_k* and t* = max_k t_k*, and each wrench is one small SOCP
whose matrix is the same for every k (only b changes). Before any solve, three exact screens:

- lower bounds L_k <= s_k* from necessary conditions (the squeeze fixes both fingers' axial
  pushes, s -+ a·(m g) / 2, which caps each normal force; the force across the axis, the moment
  about it and the moment across it about either contact must come from what those normal
  forces can carry): max_k L_k > F proves grip_force_exceeded, L_k = inf proves force_infeasible;
- a verified explicit solution: the least-norm equilibrium x_p,k plus the squeeze F e is checked
  against every cone, torsion and fragility constraint; if it holds for all k the candidate is
  feasible (the upper bound U_k <= F it implies is also kept, to skip solves when computing s*);
- at the fragility step, the clarabel solutions x_k* at s_k* plus (F - s_k*) e bound t* from above,
  and the pushes at F bound it from below (a normal force at least push / (c + mu sin)): above 1
  proves fragility_exceeded.

Everything else is decided by clarabel's STATUS: Solved/AlmostSolved -> a value,
(Almost)PrimalInfeasible -> no squeeze exists, anything else -> solver_failure. The screens only
skip solves whose outcome they prove, and each call's solvers are built from its first candidate,
so ``screen=False`` (every solve run) gives the same codes and the same bits of s*.
The exact least squeeze s* (for the margin F / s*) of screened positives is computed on demand
with ``fill_squeeze``, for the pairs that are kept, and the largest admissible squeeze s_max with
``squeeze_limit.fill_squeeze_limit`` (docs/force-model.md §5.1).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import clarabel
import numpy as np
import scipy.sparse as sp

from phygrasp.grasps.candidates import CODE, PENDING, antipodal, tangent_basis
from phygrasp.gripper import Gripper

_S = clarabel.SolverStatus
SOLVED = (_S.Solved, _S.AlmostSolved)
INFEASIBLE = (_S.PrimalInfeasible, _S.AlmostPrimalInfeasible)
REL_TOL = 1e-6  # slack on s* <= F and t* <= 1, far above the solver's 1e-8 tolerances
RES_TOL = 1e-9  # relative equilibrium residual accepted for an explicit (screen) solution


def disturbance_gravities(gravity: float = 9.81, tilt_deg: float = 0.0) -> np.ndarray:
    """Gravity vectors (K, 3): straight down, plus (if ``tilt_deg`` > 0) tilted by ±tilt about
    the x and y axes, standing in for the accelerations of lifting and carrying."""
    g0 = np.array([0.0, 0.0, -float(gravity)])
    if tilt_deg <= 0:
        return g0[None]
    th = np.deg2rad(tilt_deg)
    c, s = np.cos(th), np.sin(th)
    out = [g0]
    for sign in (1.0, -1.0):
        rx = np.array([[1, 0, 0], [0, c, -sign * s], [0, sign * s, c]])
        ry = np.array([[c, 0, sign * s], [0, 1, 0], [-sign * s, 0, c]])
        out += [rx @ g0, ry @ g0]
    return np.array(out)


def grasp_maps(p1, n1, p2, n2, com, axis):
    """Grasp maps G (M, 6, 8) about ``com`` and axial rows (M, 8) for contacts at p1/p2 with
    OUTWARD normals n1/n2 and unit closing axis (p1 -> p2). Columns follow x above; the axial
    row gives a·f1 - a·f2, the sum of both fingers' pushes along their closing directions."""
    M = len(p1)
    G = np.zeros((M, 6, 8))
    axial = np.zeros((M, 8))
    for i, (p, n, sign) in enumerate(((p1, n1, 1.0), (p2, n2, -1.0))):
        u = -n  # inward normal: the direction the finger pushes the object
        ta, tb = tangent_basis(u)
        r = p - com
        for j, d in enumerate((u, ta, tb)):
            G[:, 0:3, 4 * i + j] = d
            G[:, 3:6, 4 * i + j] = np.cross(r, d)
            axial[:, 4 * i + j] = sign * np.einsum("ij,ij->i", axis, d)
        G[:, 3:6, 4 * i + 3] = u
    return G, axial


def _assemble(kind: str, G, axial, mu, gamma, inv_fmax):
    """Dense constraint matrices (M, m, 9) of one wrench's ``squeeze``, ``fragility`` or ``limit``
    problem (variables [s or t, x]) and its cones, in clarabel's form A x + slack = b, slack in
    cones. ``limit`` has the fragility rows with the squeeze s free, fn / fmax <= 1 (b = 1) and
    the gripper's cap s <= max_force (row 7, b = max_force)."""
    M = G.shape[0]
    nn = {"squeeze": 5, "fragility": 6, "limit": 7}[kind]
    A = np.zeros((M, 7 + nn + 6, 9))
    A[:, 0:6, 1:9] = G
    A[:, 6, 1:9] = axial
    row = 7
    if kind != "fragility":
        A[:, 6, 0] = -2.0  # a·f1 - a·f2 - 2 s = 0
    if kind == "squeeze":
        A[:, row, 0] = -1.0  # s >= 0
        row += 1
    elif kind == "limit":
        A[:, row, 0] = 1.0  # max_force - s >= 0
        row += 1
    for i in range(2):
        fn = 1 + 4 * i
        if kind == "fragility":
            A[:, row, 0], A[:, row, fn] = -1.0, inv_fmax[:, i]  # t - fn / fmax >= 0
            row += 1
        elif kind == "limit":
            A[:, row, fn] = inv_fmax[:, i]  # 1 - fn / fmax >= 0 (b = 1)
            row += 1
        for sgn in (1.0, -1.0):  # gamma fn -+ tau >= 0
            A[:, row, fn], A[:, row, fn + 3] = -gamma[:, i], sgn
            row += 1
    for i in range(2):
        fn = 1 + 4 * i
        A[:, row, fn] = -mu[:, i]  # (mu fn, fa, fb) in SOC(3)
        A[:, row + 1, fn + 1] = -1.0
        A[:, row + 2, fn + 2] = -1.0
        row += 3
    cones = [
        clarabel.ZeroConeT(7),
        clarabel.NonnegativeConeT(nn),
        clarabel.SecondOrderConeT(3),
        clarabel.SecondOrderConeT(3),
    ]
    return A, cones


def squeeze_direction(G, axis) -> np.ndarray:
    """The internal squeeze e (M, 8) in contact coordinates: f1 = +a, f2 = -a (no wrench, axial 2)."""
    e = np.zeros((len(axis), 8))
    e[:, 0:3] = np.einsum("mji,mj->mi", G[:, 0:3, 0:3], axis)
    e[:, 4:7] = -np.einsum("mji,mj->mi", G[:, 0:3, 4:7], axis)
    return e


def _axis_angles_and_pushes(e, axis, forces):
    """Cosine c (M, 2) and sine (M, 2) of the angle between the closing axis and each contact's
    inward normal, and q (K, M) = a·(m g) / 2: at squeeze s the fingers push s - q and s + q (§4)."""
    c = e[:, [0, 4]]
    return c, np.sqrt(np.clip(1.0 - c**2, 0.0, None)), 0.5 * (forces @ axis.T)


def lower_bounds(e, mu, gamma, p1, p2, com, axis, forces) -> np.ndarray:
    """Necessary lower bounds L (M, K) on s_k* for external forces ``forces`` (K, 3) at the COM
    (docs/force-model.md §5, screen 1).

    The squeeze fixes both pushes along the closing directions: push_1 = s - q and push_2 = s + q
    with q = a·(m g) / 2, both non-negative, so s >= |q|. With c_i the cosine between the axis and
    contact i's inward normal, a cone force pushes at least ``ea_i fn_i`` (ea = c - mu sin), so
    fn_i <= push_i / ea_i where ea_i > 0, and what the normal forces can carry bounds s: each load
    below needs |load| <= k_1 fn_1 + k_2 fn_2 <= k_1 (s - q) / ea_1 + k_2 (s + q) / ea_2, linear
    in s. The loads: the force across the axis (k_i = h_i = sin + mu c, a cone force's most
    across it); the moment about the axis (k_i = gamma_i c_i: only torsion has one, forces on
    the line p1p2 have none); and the moment across the axis about either contact (the other
    contact's across force times the width w, plus both torsions' share: k = w h + gamma sin for
    the other contact, gamma sin for this one). inf means no finite squeeze exists."""
    c, sn, q = _axis_angles_and_pushes(e, axis, forces)
    ea = c - mu * sn
    bounded = (ea > 0).all(1)  # else a normal force can grow without pushing: no bound from the loads
    inv_ea = 1.0 / np.where(ea > 0, ea, 1.0)  # only read where bounded
    h = sn + mu * c
    d = p2 - p1
    w = np.linalg.norm(d, axis=1)
    scale = np.linalg.norm(forces, axis=1)[:, None]
    across = np.sqrt(np.clip((forces**2).sum(1)[:, None] - (2 * q) ** 2, 0.0, None))
    m1 = np.cross((com - p1)[None], forces[:, None, :])  # (K, M, 3) moments about p1 and p2
    m2 = m1 - np.cross(d[None], forces[:, None, :])
    about_axis = np.einsum("mj,kmj->km", axis, m1)

    def perp(m):
        return np.linalg.norm(m - np.einsum("kmj,mj->km", m, axis)[..., None] * axis[None], axis=2)

    lever = (np.linalg.norm(com - p1, axis=1) + w)[None]
    loads = [  # (|load|, k_1, k_2, the load's rounding scale)
        (across, h[:, 0], h[:, 1], scale),
        (np.abs(about_axis), gamma[:, 0] * c[:, 0], gamma[:, 1] * c[:, 1], scale * lever),
        (perp(m1), gamma[:, 0] * sn[:, 0], w * h[:, 1] + gamma[:, 1] * sn[:, 1], scale * lever),
        (perp(m2), w * h[:, 0] + gamma[:, 0] * sn[:, 0], gamma[:, 1] * sn[:, 1], scale * lever),
    ]
    L = np.abs(q)
    for load, k1, k2, tiny in loads:
        r1, r2 = k1 * inv_ea[:, 0], k2 * inv_ea[:, 1]
        den = r1 + r2
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.where(den > 0, (load - q * (r2 - r1)) / den, np.inf)
        L = np.maximum(L, np.where(bounded & (load > RES_TOL * tiny), s, 0.0))
    return L.T


def fragility_lower_bounds(e, mu, fmax, axis, forces, grip_force: float) -> np.ndarray:
    """Necessary lower bounds (M, K) on t_k*: at the squeeze F the pushes are F - q and F + q
    (see ``lower_bounds``) and a cone force pushes at most (c_i + mu_i sin_i) fn_i, so
    fn_i / fmax_i >= push_i / ((c_i + mu_i sin_i) fmax_i)."""
    c, sn, q = _axis_angles_and_pushes(e, axis, forces)
    reach = c + mu * sn
    push = np.stack([grip_force - q, grip_force + q], axis=-1)  # (K, M, 2)
    return (push / (reach * fmax)[None]).max(-1).T


def explicit_solutions(G, axial, e, mu, gamma, forces):
    """Least-norm equilibria x_p (M, K, 8) of G x = -w_k with zero axial push (torsion measured in
    units of gamma so it is not favoured), a mask (M, K) of those that solve it, and upper bounds
    U (M, K) on s_k*: for s >= U, x_p + s e satisfies every cone and torsion constraint."""
    M, K = len(G), len(forces)
    S = np.ones((M, 8))
    S[:, 3], S[:, 7] = gamma[:, 0], gamma[:, 1]
    Aaug = np.concatenate([G, axial[:, None, :]], axis=1)
    P = np.linalg.pinv(Aaug * S[:, None, :])  # (M, 8, 7)
    rhs = np.zeros((K, 7))
    rhs[:, 0:3] = -forces
    xp = np.einsum("mij,kj->mki", P, rhs) * S[:, None, :]
    res = np.linalg.norm(np.einsum("mij,mkj->mki", Aaug, xp) - rhs[None], axis=2)
    lever = 1.0 + np.abs(G[:, 3:6, 0:3]).max(axis=(1, 2))
    ok = res <= RES_TOL * np.linalg.norm(forces, axis=1)[None] * lever[:, None]
    U = np.zeros((M, K))
    for i in range(2):
        fn, t, tau = xp[:, :, 4 * i], xp[:, :, 4 * i + 1 : 4 * i + 3], xp[:, :, 4 * i + 3]
        c = e[:, 4 * i][:, None]
        te = e[:, None, 4 * i + 1 : 4 * i + 3]
        m = mu[:, i][:, None]
        g = gamma[:, i][:, None]
        qa = (te**2).sum(2) - m**2 * c**2  # |t + s te|^2 - mu^2 (fn + s c)^2 = qa s^2 + qb s + qc
        qb = 2.0 * ((t * te).sum(2) - m**2 * fn * c)
        qc = (t**2).sum(2) - m**2 * fn**2
        disc = qb**2 - 4.0 * qa * qc
        with np.errstate(divide="ignore", invalid="ignore"):
            cone = np.where(qa < 0, np.where(disc > 0, (-qb - np.sqrt(np.abs(disc))) / (2.0 * qa), -np.inf), np.inf)
            torsion = np.where(g > 0, (np.abs(tau) / g - fn) / c, np.where(np.abs(tau) > 0, np.inf, -fn / c))
        U = np.maximum(U, np.maximum(np.maximum(cone, torsion), -fn / c))
    U[~ok] = np.inf
    return xp, ok, U


def feasible_at(x, e, s, mu, gamma) -> np.ndarray:
    """Whether x + s e (x (..., 8), s broadcast) satisfies both contacts' cone and torsion constraints."""
    y = x + np.asarray(s)[..., None] * e
    out = np.ones(y.shape[:-1], dtype=bool)
    for i in range(2):
        fn = y[..., 4 * i]
        out &= (
            (fn >= 0)
            & (np.hypot(y[..., 4 * i + 1], y[..., 4 * i + 2]) <= mu[..., i] * fn)
            & (np.abs(y[..., 4 * i + 3]) <= gamma[..., i] * fn)
        )
    return out


@dataclass
class _Problem:
    """One reusable clarabel solver with a fixed CSC pattern (rows, cols in CSC order) whose
    objective is ``sense`` times the first variable (+1: minimise it, -1: maximise it)."""

    rows: np.ndarray
    cols: np.ndarray
    shape: tuple
    cones: list
    sense: float = 1.0
    solver: object = None
    rebuilt: int = 0

    def build(self, values, b, settings):
        """A fresh solver from constraint data ``values`` (in pattern order) and ``b``."""
        n = self.shape[1]
        q = np.zeros(n)
        q[0] = self.sense
        indptr = np.r_[0, np.cumsum(np.bincount(self.cols, minlength=n))]
        A = sp.csc_matrix((values, self.rows, indptr), shape=self.shape)
        self.solver = clarabel.DefaultSolver(sp.csc_matrix((n, n)), q, A, b, self.cones, settings)
        self.rebuilt += 1

    def load(self, values, b, settings):
        """Put constraint data ``values`` and ``b`` into the solver (built from them if there is none)."""
        if self.solver is None or not self.solver.is_data_update_allowed():
            self.build(values, b, settings)
        else:
            self.solver.update(A=values, b=b)


@dataclass
class ForceResult:
    """Per candidate: reason ``code`` (GRASP_REASONS index), least squeeze ``squeeze`` s* (N; NaN where
    not computed: failures, and screened candidates until ``fill_squeeze``) and ``utilisation``
    (t* where the fragility SOCP ran, else the peak normal-force / limit ratio of the solution that
    certified the decision, an upper bound on t*, or for a fragility failure proven without a solve
    the lower bound that proved it); plus solver totals and per-call data."""

    code: np.ndarray
    squeeze: np.ndarray
    utilisation: np.ndarray
    # min(s_max, max_force) (N); NaN until squeeze_limit.fill_squeeze_limit, and where it is not trusted
    squeeze_limit: np.ndarray | None = None
    solve_time: float = 0.0
    n_solves: int = 0
    n_screened: int = 0
    statuses: dict = field(default_factory=dict)
    _data: dict = field(default_factory=dict, repr=False)


class ForceChecker:
    """Decides feasibility of antipodal candidates for one gripper and disturbance set."""

    def __init__(
        self,
        gripper: Gripper,
        gravities: np.ndarray,
        max_iter: int = 100,
        time_limit_s: float = 30.0,
        screen: bool = True,
    ):
        self.gripper = gripper
        self.gravities = np.atleast_2d(np.asarray(gravities, dtype=np.float64))
        self.K = len(self.gravities)
        self.screen = bool(screen)
        self.settings = clarabel.DefaultSettings()
        self.settings.verbose = False
        self.settings.presolve_enable = False  # keeps every row, so data updates stay allowed
        self.settings.max_iter = int(max_iter)
        self.settings.time_limit = float(time_limit_s)
        self.problems = {kind: self._pattern(kind) for kind in ("squeeze", "fragility", "limit")}

    def _pattern(self, kind: str) -> _Problem:
        """The sparsity pattern of a problem: every entry any candidate can make nonzero (the grasp
        map and axial row are taken dense; entries that happen to vanish stay explicit zeros)."""
        one = np.ones((1, 2))
        A, cones = _assemble(kind, np.ones((1, 6, 8)), np.ones((1, 8)), one, one, one)
        cols, rows = np.nonzero(A[0].T != 0)  # column-major = CSC order
        return _Problem(rows=rows, cols=cols, shape=A.shape[1:], cones=cones, sense=-1.0 if kind == "limit" else 1.0)

    def _solve(self, kind, values, b, res):
        """One solve; returns (0 solved / 1 infeasible / 2 failure, objective, x)."""
        prob = self.problems[kind]
        prob.load(values, b, self.settings)
        t0 = time.perf_counter()
        sol = prob.solver.solve()
        res.solve_time += time.perf_counter() - t0
        res.n_solves += 1
        name = str(sol.status)
        res.statuses[name] = res.statuses.get(name, 0) + 1
        if sol.status in SOLVED:
            x = np.asarray(sol.x)
            return 0, x[0], x[1:]
        return (1 if sol.status in INFEASIBLE else 2), np.nan, None

    def check_candidates(self, cand, friction, fmax, mass: float, com) -> tuple[np.ndarray, ForceResult]:
        """Force-check the candidates of ``cand`` (``candidates.Candidates``) that passed every
        geometric test, with the per-part ``friction`` and ``fmax`` (P,), without margins.
        Returns their indices into ``cand`` (M,) and the result."""
        pend = np.flatnonzero(cand.code == PENDING)
        parts = np.stack([cand.part1[pend], cand.part2[pend]], axis=1).astype(np.int64)
        fields = (cand.p1, cand.n1, cand.p2, cand.n2, cand.axis)
        res = self.check(*(a[pend] for a in fields), friction[parts], fmax[parts], mass, com, margins=False)
        return pend, res

    def check(self, p1, n1, p2, n2, axis, mu, fmax, mass: float, com, margins: bool = True) -> ForceResult:
        """Force-check M antipodal candidates: contacts p1/p2 (M,3) with outward normals n1/n2,
        unit closing ``axis`` (M,3) with p2 - p1 along it, friction ``mu`` (M,2; > 0) and max normal
        force ``fmax`` (M,2) of the contacted parts, object ``mass`` (kg) and ``com`` (3,).
        With ``margins`` the exact s* of every feasible candidate is computed too (else only
        where solves gave it; see ``fill_squeeze``)."""
        M = len(p1)
        res = ForceResult(
            code=np.full(M, CODE["solver_failure"], dtype=np.int16),
            squeeze=np.full(M, np.nan),
            utilisation=np.full(M, np.nan),
            squeeze_limit=np.full(M, np.nan),
        )
        F, K = self.gripper.grip_force, self.K
        p1, n1, p2, n2, axis = (np.asarray(a, dtype=np.float64) for a in (p1, n1, p2, n2, axis))
        mu = np.asarray(mu, dtype=np.float64)
        fmax = np.asarray(fmax, dtype=np.float64)
        com = np.asarray(com, dtype=np.float64)
        forces = float(mass) * self.gravities
        finite = (
            np.isfinite(np.c_[p1, n1, p2, n2, axis, mu, fmax]).all(1)
            & np.isfinite(forces).all()
            & np.isfinite(com).all()
        )
        self._check_contract(p1, n1, p2, n2, axis, mu, finite)
        idx = np.flatnonzero(finite)
        mu, fmax = mu[idx], fmax[idx]
        gamma = self.gripper.torsion_coefficient(mu)
        G, axial = grasp_maps(p1[idx], n1[idx], p2[idx], n2[idx], com, axis[idx])
        e = squeeze_direction(G, axis[idx])
        L = lower_bounds(e, mu, gamma, p1[idx], p2[idx], com, axis[idx], forces)
        t_low = fragility_lower_bounds(e, mu, fmax, axis[idx], forces, F).max(1)
        xp, xp_ok, U = explicit_solutions(G, axial, e, mu, gamma, forces)
        # at the grip force: explicit solutions that hold, and the peak fn / fmax they give
        hold_F = xp_ok & feasible_at(xp, e[:, None], F, mu[:, None], gamma[:, None])
        t_F = np.where(hold_F, ((xp[:, :, [0, 4]] + F * e[:, None, [0, 4]]) / fmax[:, None]).max(2), np.inf)
        sq, fr = self.problems["squeeze"], self.problems["fragility"]
        A_sq, _ = _assemble("squeeze", G, axial, mu, gamma, 1.0 / fmax)
        A_fr, _ = _assemble("fragility", G, axial, mu, gamma, 1.0 / fmax)
        b_sq = np.zeros((K, sq.shape[0]))
        b_sq[:, 0:3] = -forces  # G x = -w, w = (m g, 0) about the COM
        b_fr = np.zeros((K, fr.shape[0]))
        b_fr[:, 0:3] = -forces
        b_fr[:, 6] = 2.0 * F
        data = dict(
            idx=idx,
            sq=A_sq[:, sq.rows, sq.cols],
            fr=A_fr[:, fr.rows, fr.cols],
            b_sq=b_sq,
            b_fr=b_fr,
            L=L,
            U=U,
            e=e,
            fmax=fmax,
            # for squeeze_limit.fill_squeeze_limit, which assembles its problem only when asked
            G=G,
            axial=axial,
            mu=mu,
            gamma=gamma,
            axis=axis[idx],
            forces=forces,
            xp=xp,
            xp_ok=xp_ok,
        )
        res._data = data
        self.problems["limit"].solver = None  # built from this call's first candidate on first use
        for prob, values, b in ((sq, data["sq"], b_sq), (fr, data["fr"], b_fr)):
            # clarabel keeps the equilibration of the data a solver was built with across updates:
            # building each call's solvers from its first candidate makes every solve's bits
            # independent of what was solved before, in this call (the screens decide that) or earlier
            prob.solver = None
            if len(idx):
                prob.build(values[0], b[0], self.settings)

        n = len(idx)
        code = np.full(n, CODE["solver_failure"], dtype=np.int16)
        s_star, util = np.full(n, np.nan), np.full(n, np.nan)
        state = np.zeros(n, dtype=np.int8)  # 0 undecided, 1 squeeze <= F known, 2 decided
        if self.screen:
            proof_inf = np.isinf(L).any(1)
            proof_exc = ~proof_inf & (L.max(1) > F * (1 + 2 * REL_TOL))
            code[proof_inf], code[proof_exc] = CODE["force_infeasible"], CODE["grip_force_exceeded"]
            state[proof_inf | proof_exc] = 2
            held = (state == 0) & hold_F.all(1)
            state[held] = 1
        t_bound = np.where(hold_F, t_F, np.inf)  # per wrench, upper bounds on t_k*

        for j in np.flatnonzero(state == 0):  # least squeeze: wrenches in decreasing L, stop at the first failure
            s_max = 0.0
            for k in np.argsort(-L[j], kind="stable"):
                st, s, x = self._solve("squeeze", data["sq"][j], b_sq[k], res)
                if st == 0 and s <= F * (1 + REL_TOL):
                    s_max = max(s_max, s)
                    if s <= F:  # the solution plus (F - s) e holds at F
                        t_bound[j, k] = min(t_bound[j, k], ((x[[0, 4]] + (F - s) * e[j, [0, 4]]) / fmax[j]).max())
                    continue
                code[j] = (
                    CODE["grip_force_exceeded"]
                    if st == 0
                    else CODE["force_infeasible"]
                    if st == 1
                    else CODE["solver_failure"]
                )
                state[j] = 2
                break
            else:
                state[j], s_star[j] = 1, s_max

        for j in np.flatnonzero(state == 1):  # fragility at the grip force
            if self.screen and t_bound[j].max() <= 1 + REL_TOL:
                code[j], util[j] = CODE["feasible"], t_bound[j].max()
                res.n_screened += 1
                continue
            if self.screen and t_low[j] > 1 + 2 * REL_TOL:
                code[j], util[j] = CODE["fragility_exceeded"], t_low[j]
                res.n_screened += 1
                continue
            t_max = 0.0
            for k in np.argsort(-t_bound[j], kind="stable"):
                st, t, _ = self._solve("fragility", data["fr"][j], b_fr[k], res)
                if st == 0 and t <= 1 + REL_TOL:
                    t_max = max(t_max, t)
                    continue
                code[j] = (
                    CODE["fragility_exceeded"]
                    if st == 0
                    else CODE["grip_force_exceeded"]
                    if st == 1
                    else CODE["solver_failure"]
                )
                util[j] = t if st == 0 else np.nan
                break
            else:
                code[j], util[j] = CODE["feasible"], t_max
        res.n_screened += int(np.sum(proof_inf | proof_exc)) if self.screen else 0
        res.code[idx], res.squeeze[idx], res.utilisation[idx] = code, s_star, util
        if margins:
            self.fill_squeeze(res, np.flatnonzero(res.code == CODE["feasible"]))
        return res

    def fill_squeeze(self, res: ForceResult, which) -> np.ndarray:
        """Exact s* = max_k s_k* for the feasible candidates ``which`` of the last ``check`` (wrench
        k is skipped when its upper bound U_k cannot exceed the largest s_k* found). A candidate
        whose solve fails becomes solver_failure; returns the indices that did."""
        d = res._data
        pos = {int(c): j for j, c in enumerate(d["idx"])}
        F = self.gripper.grip_force
        failed = []
        for c in np.asarray(which, dtype=np.int64):
            if res.code[c] != CODE["feasible"] or np.isfinite(res.squeeze[c]):
                continue
            j = pos[int(c)]
            s_max = 0.0
            for k in np.argsort(-d["U"][j], kind="stable"):
                if d["U"][j, k] <= s_max:  # s_k* <= U_k cannot raise the maximum
                    break
                st, s, _ = self._solve("squeeze", d["sq"][j], d["b_sq"][k], res)
                if st != 0 or s > F * (1 + REL_TOL):  # contradicts the certificate: do not trust it
                    s_max = np.nan
                    break
                s_max = max(s_max, s)
            if np.isnan(s_max):
                res.code[c] = CODE["solver_failure"]
                failed.append(c)
            else:
                res.squeeze[c] = s_max
        return np.array(failed, dtype=np.int64)

    def _check_contract(self, p1, n1, p2, n2, axis, mu, finite):
        """check() is only valid for mu > 0 and antipodal pairs whose contacts lie on the closing
        axis. For mu <= 0 the friction cone no longer implies fn >= 0, so the SOCPs would let a
        finger pull (docs/force-model.md §2)."""
        f = finite
        if (mu[f] <= 0).any():
            raise ValueError(f"friction must be > 0 at every contact, got mu = {np.unique(mu[f][mu[f] <= 0]).tolist()}")
        d = p2[f] - p1[f]
        off = np.linalg.norm(np.cross(d, axis[f]), axis=1)
        bad = (off > 1e-9 * (1.0 + np.linalg.norm(d, axis=1))) | (np.einsum("ij,ij->i", d, axis[f]) < 0)
        bad |= ~antipodal(axis[f], n1[f], n2[f], mu[f, 0], mu[f, 1])
        if bad.any():
            raise ValueError(f"{int(bad.sum())} candidates are not antipodal pairs on their closing axis")
