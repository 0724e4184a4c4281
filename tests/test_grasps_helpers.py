"""Shared pieces of the grasps tests and bench (no tests here): a box, and a two-part hammer whose
wooden handle runs into the steel head (overlapping parts, like PartNet), written in the
objects-table form (part meshes as .ply files) with matching instance rows; random antipodal
force-check problems; and an independent cvxpy formulation of the force check, which takes neither
its torsion coefficient nor its tolerance from the code under test."""

from __future__ import annotations

from pathlib import Path

import cvxpy as cp
import numpy as np
import pyarrow as pa
import trimesh

from phygrasp.schemas import INSTANCES, OBJECTS

HEAD_CENTER = np.array([0.25, 0.0, 0.02])
HEAD_EXTENTS = np.array([0.03, 0.08, 0.03])
HANDLE_RADIUS = 0.012
ORACLE_REL_TOL = 1e-6  # the oracle's own slack on s* <= F and t* <= 1 (cvxpy solves to ~1e-8)


def soft_finger_gamma(mu, radius):
    """gamma with |tau_n| <= gamma * f_n for a flat disc pad of ``radius`` under uniform pressure:
    the Coulomb friction moment integrated over the disc, int_0^a mu (f_n / (pi a^2)) r 2 pi r dr
    = (2/3) mu a f_n (Howe & Cutkosky 1996, "Practical force-motion models for sliding manipulation";
    written here from the literature, not taken from ``Gripper``)."""
    return 2.0 * np.asarray(mu, float) * radius / 3.0


def box_parts(extents=(0.06, 0.04, 0.1)) -> list[trimesh.Trimesh]:
    """One box part centred at the origin."""
    return [trimesh.creation.box(extents=extents)]


def hammer_parts() -> list[trimesh.Trimesh]:
    """[head, handle]: a 3 x 8 x 3 cm head at x = 0.25 and a 25 cm handle along x whose end
    (x in [0.235, 0.25]) lies inside the head."""
    head = trimesh.creation.box(extents=HEAD_EXTENTS)
    head.apply_translation(HEAD_CENTER)
    handle = trimesh.creation.cylinder(radius=HANDLE_RADIUS, height=0.25, sections=32)
    handle.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
    handle.apply_translation([0.125, 0.0, 0.02])
    return [head, handle]


def write_object(tmp: Path, object_id: str, parts: list[trimesh.Trimesh], names: list[str]) -> dict:
    """Write ``parts`` as .ply under ``tmp`` and return the OBJECTS row."""
    rel = []
    for name, mesh in zip(names, parts):
        path = Path(object_id) / f"{name}.ply"
        (tmp / object_id).mkdir(parents=True, exist_ok=True)
        mesh.export(tmp / path)
        rel.append(str(path))
    lo = np.min([m.bounds[0] for m in parts], axis=0)
    hi = np.max([m.bounds[1] for m in parts], axis=0)
    return {
        "object_id": object_id,
        "category": "test",
        "source": "synthetic",
        "model_id": None,
        "split": None,
        "scale": 1.0,
        "n_parts": len(parts),
        "part_names": names,
        "part_mesh_paths": rel,
        "part_watertight": [bool(m.is_watertight) for m in parts],
        "part_volume_method": ["mesh"] * len(parts),
        "part_volume": [float(m.volume) for m in parts],
        "part_centroid": [m.center_mass.tolist() for m in parts],
        "part_unit_inertia": [np.asarray(m.moment_inertia).ravel().tolist() for m in parts],
        "part_area": [float(m.area) for m in parts],
        "bounds_min": lo.tolist(),
        "extents": (hi - lo).tolist(),
    }


def instance(obj: dict, index: int, friction, density, max_force, preference=None) -> dict:
    """An INSTANCES row for ``obj`` with the given per-part values (mass and COM from volumes)."""
    n = obj["n_parts"]
    mass_parts = np.asarray(density, float) * np.asarray(obj["part_volume"])
    com = (mass_parts[:, None] * np.asarray(obj["part_centroid"])).sum(0) / mass_parts.sum()
    pref = np.ones(n) / n if preference is None else np.asarray(preference, float) / np.sum(preference)
    return {
        "instance_id": f"{obj['object_id']}:{index}",
        "object_id": obj["object_id"],
        "category": obj["category"],
        "config_index": index,
        "part_names": obj["part_names"],
        "part_material": ["test"] * n,
        "part_friction": list(map(float, friction)),
        "part_density": list(map(float, density)),
        "part_fragility": [3] * n,
        "part_max_force": list(map(float, max_force)),
        "has_preference": preference is not None,
        "part_preference": pref.tolist(),
        "part_mass": mass_parts.tolist(),
        "mass": float(mass_parts.sum()),
        "com": com.tolist(),
        "inertia": np.eye(3).ravel().tolist(),
    }


def tables(objects: list[dict], instances: list[dict]) -> tuple[pa.Table, pa.Table]:
    return pa.Table.from_pylist(objects, schema=OBJECTS), pa.Table.from_pylist(instances, schema=INSTANCES)


def tilt(v: np.ndarray, angle: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Unit rows ``v`` turned by ``angle`` (rad) towards a random perpendicular direction."""
    w = np.cross(v, rng.normal(size=v.shape))
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    return np.cos(angle)[:, None] * v + np.sin(angle)[:, None] * w


def random_problems(n: int, seed: int) -> list[dict]:
    """Random antipodal force-check problems (geometry, friction, limits, mass, COM) that mix
    feasible and infeasible decisions: axis anywhere, normals up to 97 % of the friction angle off
    it, 0.03-3 kg, COM about a cm off the jaw, limits from 10 N to 1 kN."""
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    p1 = rng.normal(scale=0.05, size=(n, 3))
    p2 = p1 + rng.uniform(0.01, 0.12, (n, 1)) * axis
    mu = rng.uniform(0.15, 0.9, (n, 2))
    u1 = tilt(axis, rng.uniform(0, 0.97, n) * np.arctan(mu[:, 0]), rng)
    u2 = tilt(-axis, rng.uniform(0, 0.97, n) * np.arctan(mu[:, 1]), rng)
    mass = np.exp(rng.uniform(np.log(0.03), np.log(3.0), n))
    com = (p1 + p2) / 2 + rng.normal(scale=0.01, size=(n, 3))
    fmax = rng.choice([10.0, 22.0, 30.0, 1e3], p=[0.15, 0.15, 0.2, 0.5], size=(n, 2))
    return [
        {
            "p1": p1[j],
            "n1": -u1[j],
            "p2": p2[j],
            "n2": -u2[j],
            "axis": axis[j],
            "mu": mu[j],
            "fmax": fmax[j],
            "mass": mass[j],
            "com": com[j],
        }
        for j in range(n)
    ]


def check_one(checker, prob: dict, **kw):
    """ForceChecker.check on one problem dict."""
    c = {k: np.atleast_2d(prob[k]) for k in ("p1", "n1", "p2", "n2", "axis", "mu", "fmax")}
    return checker.check(
        c["p1"], c["n1"], c["p2"], c["n2"], c["axis"], c["mu"], c["fmax"], prob["mass"], prob["com"], **kw
    )


class CvxpyForceCheck:
    """An independent formulation of the same force check in cvxpy (test/bench only): world-frame
    force vectors, ONE squeeze shared by all K wrenches in a joint problem (no decomposition, no
    screens), then the fragility problem at the grip force, and (``squeeze_limit``) the largest
    squeeze within the parts' limits, jointly over all wrenches. ``compiled=True`` builds parametrised
    problems once and re-solves (fast, for tests); ``compiled=False`` builds a fresh cvxpy problem
    for every pair, as the authors did."""

    def __init__(self, gripper, gravities, compiled: bool = True):
        self.gripper, self.gravities, self.compiled = gripper, np.atleast_2d(gravities), compiled
        if compiled:
            self.par = {
                k: [cp.Parameter(shape) for _ in range(2)]
                for k, shape in (("R", (3, 3)), ("u", 3), ("T", (3, 3)), ("mu_u", 3), ("gam_u", 3), ("frag", 3))
            }
            self.par["axis"] = cp.Parameter(3)
            self.par["fg"] = [cp.Parameter(3) for _ in self.gravities]
            self.squeeze, self.s, self.frag = self._build(self.par)
            self.limit, self.s_limit = self._build_limit(self.par)

    def _equilibria(self, par, push):
        """One force distribution per wrench at the squeeze ``push``: the constraints and each
        contact's normal force over its limit."""
        cons, normals = [], []
        for fg in par["fg"]:
            f = [cp.Variable(3), cp.Variable(3)]
            tau = cp.Variable(2)
            cons += [
                f[0] + f[1] + fg == 0,
                par["R"][0] @ f[0] + par["R"][1] @ f[1] + tau[0] * par["u"][0] + tau[1] * par["u"][1] == 0,
                par["axis"] @ f[0] - par["axis"] @ f[1] == 2 * push,
            ]
            for i in range(2):
                cons += [
                    cp.norm(par["T"][i] @ f[i]) <= par["mu_u"][i] @ f[i],
                    cp.abs(tau[i]) <= par["gam_u"][i] @ f[i],
                ]
                normals.append(par["frag"][i] @ f[i])
        return cons, normals

    def _build(self, par):
        s = cp.Variable()
        cons, _ = self._equilibria(par, s)
        squeeze = cp.Problem(cp.Minimize(s), cons + [s >= 0])
        t = cp.Variable()
        cons, normals = self._equilibria(par, self.gripper.grip_force)
        return squeeze, s, cp.Problem(cp.Minimize(t), cons + [fn <= t for fn in normals])

    def _build_limit(self, par):
        """The largest squeeze at which every wrench is held within the parts' limits and the
        gripper's max_force: ONE squeeze for all K wrenches, maximised (no decomposition, no screens)."""
        s = cp.Variable()
        cons, normals = self._equilibria(par, s)
        return cp.Problem(cp.Maximize(s), cons + [fn <= 1 for fn in normals] + [s <= self.gripper.max_force]), s

    def _values(self, prob):
        def skew(v):
            return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])

        u = [-np.asarray(prob["n1"], float), -np.asarray(prob["n2"], float)]
        r = [prob["p1"] - prob["com"], prob["p2"] - prob["com"]]
        gam = soft_finger_gamma(prob["mu"], self.gripper.contact_radius)
        return {
            "R": [skew(r[i]) for i in range(2)],
            "u": u,
            "T": [np.eye(3) - np.outer(u[i], u[i]) for i in range(2)],
            "mu_u": [prob["mu"][i] * u[i] for i in range(2)],
            "gam_u": [gam[i] * u[i] for i in range(2)],
            "frag": [u[i] / prob["fmax"][i] for i in range(2)],
            "axis": np.asarray(prob["axis"], float),
            "fg": [prob["mass"] * g for g in self.gravities],
        }

    def _set(self, prob: dict) -> dict:
        vals = self._values(prob)
        if self.compiled:
            for k, v in vals.items():
                for p, x in zip(self.par[k], v) if isinstance(v, list) else [(self.par[k], v)]:
                    p.value = x
        return vals

    def squeeze_limit(self, prob: dict) -> float:
        """min(s_max, max_force) of one problem dict (compiled only); NaN unless solved."""
        self._set(prob)
        self.limit.solve(solver=cp.CLARABEL)
        return float(self.s_limit.value) if self.limit.status == "optimal" else np.nan

    def decide(self, prob: dict) -> tuple[str, float]:
        """(reason code, s*) of one problem dict (see random_problems); s* NaN when unsolved."""
        vals = self._set(prob)
        if self.compiled:
            squeeze, s, frag = self.squeeze, self.s, self.frag
        else:
            par = {k: [cp.Constant(x) for x in v] if isinstance(v, list) else cp.Constant(v) for k, v in vals.items()}
            squeeze, s, frag = self._build(par)
        F = self.gripper.grip_force
        squeeze.solve(solver=cp.CLARABEL)
        if squeeze.status in ("infeasible", "infeasible_inaccurate"):
            return "force_infeasible", np.nan
        if squeeze.status not in ("optimal", "optimal_inaccurate"):
            return "solver_failure", np.nan
        s_star = float(s.value)
        if s_star > F * (1 + ORACLE_REL_TOL):
            return "grip_force_exceeded", s_star
        frag.solve(solver=cp.CLARABEL)
        if frag.status in ("infeasible", "infeasible_inaccurate"):
            return "grip_force_exceeded", s_star
        if frag.status not in ("optimal", "optimal_inaccurate"):
            return "solver_failure", s_star
        return ("feasible" if frag.value <= 1 + ORACLE_REL_TOL else "fragility_exceeded"), s_star
