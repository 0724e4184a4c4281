"""The force check of a two-finger soft-contact grasp as two SOCPs solved with clarabel.

See docs/force-model.md for the derivation. Per candidate, with K external wrenches w_k
(gravity about the true COM and its tilted variants) and per wrench k the contact variables
x_k = [fn1, fa1, fb1, tau1, fn2, fa2, fb2, tau2] (normal force, two tangential forces, torsion,
in each contact's frame whose normal points INTO the object):

  squeeze problem   min s      s.t.  G x_k = -w_k,  a·f1_k - a·f2_k = 2 s,  s >= 0,
                                     ||(fa_i, fb_i)|| <= mu_i fn_i,  |tau_i| <= gamma_i fn_i
  fragility problem min t      s.t.  the same with s fixed to the grip force F, and
                                     fn_i,k / fmax_i <= t

s* is the least squeeze (per finger, N) holding the object against every wrench; t* is the
least achievable peak ratio of normal force to part limit at the applied squeeze. Each problem's
sparsity pattern is fixed by K alone: it is built once, and per ``check`` call (one instance) one
clarabel solver per problem is built, then only its data are replaced with ``solver.update`` for
every further candidate. Decisions come from the
solver status: Solved/AlmostSolved -> a value, (Almost)PrimalInfeasible -> no squeeze exists,
anything else -> solver_failure.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import clarabel
import numpy as np
import scipy.sparse as sp

from phygrasp.gripper import Gripper
from phygrasp.grasps.candidates import CODE, tangent_basis

_S = clarabel.SolverStatus
SOLVED = (_S.Solved, _S.AlmostSolved)
INFEASIBLE = (_S.PrimalInfeasible, _S.AlmostPrimalInfeasible)
REL_TOL = 1e-6  # slack on s* <= F and t* <= 1, far above the solver's 1e-8 tolerances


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
    OUTWARD normals n1/n2 and unit closing axis (p1 -> p2). Columns follow x_k above; the axial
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


def _assemble(kind: str, G, axial, mu, gamma, inv_fmax, K: int):
    """Dense constraint matrices (M, m, n) of the ``squeeze`` or ``fragility`` problem and its
    cones, in clarabel's form A x + slack = b, slack in cones."""
    M = G.shape[0]
    n = 1 + 8 * K
    nz = 7 * K
    nn = 1 + 4 * K if kind == "squeeze" else 6 * K
    A = np.zeros((M, nz + nn + 6 * K, n))
    for k in range(K):
        c = 1 + 8 * k
        A[:, 7 * k : 7 * k + 6, c : c + 8] = G
        A[:, 7 * k + 6, c : c + 8] = axial
        if kind == "squeeze":
            A[:, 7 * k + 6, 0] = -2.0  # a·f1 - a·f2 - 2 s = 0
    row = nz
    if kind == "squeeze":
        A[:, row, 0] = -1.0  # s >= 0
        row += 1
    for k in range(K):
        for i in range(2):
            fn = 1 + 8 * k + 4 * i
            if kind == "fragility":
                A[:, row, 0], A[:, row, fn] = -1.0, inv_fmax[:, i]  # t - fn / fmax >= 0
                row += 1
            for sgn in (1.0, -1.0):  # gamma fn -+ tau >= 0
                A[:, row, fn], A[:, row, fn + 3] = -gamma[:, i], sgn
                row += 1
    for k in range(K):
        for i in range(2):
            fn = 1 + 8 * k + 4 * i
            A[:, row, fn] = -mu[:, i]  # (mu fn, fa, fb) in SOC(3)
            A[:, row + 1, fn + 1] = -1.0
            A[:, row + 2, fn + 2] = -1.0
            row += 3
    cones = [clarabel.ZeroConeT(nz), clarabel.NonnegativeConeT(nn)] + [clarabel.SecondOrderConeT(3)] * (2 * K)
    return A, cones


@dataclass
class _Problem:
    """One reusable clarabel solver with a fixed CSC pattern (rows, cols in CSC order)."""

    rows: np.ndarray
    cols: np.ndarray
    shape: tuple
    cones: list
    solver: object = None
    rebuilt: int = 0

    def csc(self, values):
        indptr = np.r_[0, np.cumsum(np.bincount(self.cols, minlength=self.shape[1]))]
        return sp.csc_matrix((values, self.rows, indptr), shape=self.shape)

    def solve(self, values, b, q, settings):
        """Solve with constraint data ``values`` (in pattern order); returns the solution."""
        if self.solver is None or not self.solver.is_data_update_allowed():
            n = self.shape[1]
            self.solver = clarabel.DefaultSolver(sp.csc_matrix((n, n)), q, self.csc(values), b, self.cones, settings)
            self.rebuilt += 1
        else:
            self.solver.update(A=values, b=b)
        return self.solver.solve()


@dataclass
class ForceResult:
    """Per candidate: reason ``code`` (REASONS index), least squeeze ``squeeze`` (N, NaN if none)
    and ``utilisation`` t* at the grip force (NaN if not solved); plus solver totals."""

    code: np.ndarray
    squeeze: np.ndarray
    utilisation: np.ndarray
    solve_time: float = 0.0
    n_solves: int = 0
    statuses: dict = field(default_factory=dict)


class ForceChecker:
    """Decides feasibility of antipodal candidates for one gripper and disturbance set."""

    def __init__(self, gripper: Gripper, gravities: np.ndarray, max_iter: int = 100, time_limit_s: float = 1.0):
        self.gripper = gripper
        self.gravities = np.atleast_2d(np.asarray(gravities, dtype=np.float64))
        self.K = len(self.gravities)
        self.settings = clarabel.DefaultSettings()
        self.settings.verbose = False
        self.settings.presolve_enable = False  # keeps every row, so data updates stay allowed
        self.settings.max_iter = int(max_iter)
        self.settings.time_limit = float(time_limit_s)
        self.problems = {kind: self._pattern(kind) for kind in ("squeeze", "fragility")}

    def _pattern(self, kind: str) -> _Problem:
        """The sparsity pattern of a problem: every entry any candidate can make nonzero (the grasp
        map and axial row are taken dense; entries that happen to vanish stay explicit zeros)."""
        one = np.ones((1, 2))
        A, cones = _assemble(kind, np.ones((1, 6, 8)), np.ones((1, 8)), one, one, one, self.K)
        cols, rows = np.nonzero(A[0].T != 0)  # column-major = CSC order
        return _Problem(rows=rows, cols=cols, shape=A.shape[1:], cones=cones)

    def _b(self, mass: float, squeeze: float | None) -> np.ndarray:
        prob = self.problems["squeeze" if squeeze is None else "fragility"]
        b = np.zeros(prob.shape[0])
        for k, g in enumerate(self.gravities):
            b[7 * k : 7 * k + 3] = -mass * g  # G x = -w, w = (m g, 0) about the COM
            if squeeze is not None:
                b[7 * k + 6] = 2.0 * squeeze
        return b

    def _run(self, kind, A, b, result, index) -> tuple[np.ndarray, np.ndarray]:
        """Solve ``kind`` for each candidate in ``index``; returns (status class, objective)."""
        prob = self.problems[kind]
        q = np.zeros(prob.shape[1])
        q[0] = 1.0
        values = A[:, prob.rows, prob.cols]
        state = np.full(len(index), 2, dtype=np.int8)  # 0 solved, 1 infeasible, 2 failure
        value = np.full(len(index), np.nan)
        for j in range(len(index)):
            if not np.all(np.isfinite(values[j])):
                continue
            t0 = time.perf_counter()
            sol = prob.solve(values[j], b, q, self.settings)
            result.solve_time += time.perf_counter() - t0
            result.n_solves += 1
            name = str(sol.status)
            result.statuses[name] = result.statuses.get(name, 0) + 1
            if sol.status in SOLVED:
                state[j], value[j] = 0, sol.x[0]
            elif sol.status in INFEASIBLE:
                state[j] = 1
        return state, value

    def check(self, p1, n1, p2, n2, axis, mu, fmax, mass: float, com) -> ForceResult:
        """Force-check M candidates: contacts p1/p2 (M,3) with outward normals n1/n2, unit
        closing ``axis`` (M,3), friction ``mu`` (M,2) and max normal force ``fmax`` (M,2) of the
        contacted parts, object ``mass`` (kg) and ``com`` (3,)."""
        M = len(p1)
        result = ForceResult(code=np.full(M, CODE["solver_failure"], dtype=np.int16), squeeze=np.full(M, np.nan), utilisation=np.full(M, np.nan))
        if M == 0:
            return result
        for prob in self.problems.values():
            # clarabel keeps the equilibration of the data it was built with across updates, so
            # a solver shared between calls would make results depend on what was solved before;
            # one build per call (= per instance) keeps every instance's labels order-independent
            prob.solver = None
        F = self.gripper.grip_force
        mu = np.asarray(mu, dtype=np.float64)
        gamma = self.gripper.torsion_coefficient(mu)
        inv_fmax = 1.0 / np.asarray(fmax, dtype=np.float64)
        G, axial = grasp_maps(p1, n1, p2, n2, np.asarray(com, dtype=np.float64), axis)

        A, _ = _assemble("squeeze", G, axial, mu, gamma, inv_fmax, self.K)
        state, s_star = self._run("squeeze", A, self._b(mass, None), result, np.arange(M))
        result.squeeze[state == 0] = s_star[state == 0]
        result.code[state == 1] = CODE["force_infeasible"]
        held = state == 0
        result.code[held & (s_star > F * (1 + REL_TOL))] = CODE["grip_force_exceeded"]
        todo = np.flatnonzero(held & (s_star <= F * (1 + REL_TOL)))
        if todo.size == 0:
            return result

        A, _ = _assemble("fragility", G[todo], axial[todo], mu[todo], gamma[todo], inv_fmax[todo], self.K)
        state, t_star = self._run("fragility", A, self._b(mass, F), result, todo)
        result.utilisation[todo[state == 0]] = t_star[state == 0]
        result.code[todo[state == 1]] = CODE["grip_force_exceeded"]  # s* within tolerance of F, yet F fails
        result.code[todo[(state == 0) & (t_star > 1 + REL_TOL)]] = CODE["fragility_exceeded"]
        result.code[todo[(state == 0) & (t_star <= 1 + REL_TOL)]] = CODE["feasible"]
        return result
