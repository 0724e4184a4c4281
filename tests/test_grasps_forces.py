import cvxpy as cp
import numpy as np

from phygrasp.gripper import Gripper
from phygrasp.grasps.candidates import CODE
from phygrasp.grasps.forces import ForceChecker, disturbance_gravities, grasp_maps

G0 = 9.81
X = np.array([1.0, 0.0, 0.0])


def side_pair(y=0.0, z=0.0, half_width=0.03, M=1):
    """Contacts on the x = -+half_width faces of a box, closing along +x, at height z, offset y."""
    p1 = np.tile([-half_width, y, z], (M, 1))
    p2 = np.tile([half_width, y, z], (M, 1))
    return p1, np.tile(-X, (M, 1)), p2, np.tile(X, (M, 1)), np.tile(X, (M, 1))


def check(checker, pair, mu, fmax, mass, com=(0, 0, 0)):
    p1, n1, p2, n2, axis = pair
    M = len(p1)
    return checker.check(p1, n1, p2, n2, axis, np.broadcast_to(mu, (M, 2)), np.broadcast_to(fmax, (M, 2)), mass, np.asarray(com, float))


def test_disturbance_set():
    g = disturbance_gravities(G0, 10)
    assert g.shape == (5, 3)
    np.testing.assert_allclose(np.linalg.norm(g, axis=1), G0)
    np.testing.assert_allclose(np.degrees(np.arccos(-g[1:, 2] / G0)), 10)
    assert disturbance_gravities(G0, 0).shape == (1, 3)


def test_grasp_map_is_the_wrench_of_the_contact_forces():
    rng = np.random.default_rng(0)
    p1, p2, com = rng.normal(size=(1, 3)), rng.normal(size=(1, 3)), rng.normal(size=3)
    n1, n2 = rng.normal(size=(1, 3)), rng.normal(size=(1, 3))
    n1 /= np.linalg.norm(n1)
    n2 /= np.linalg.norm(n2)
    axis = (p2 - p1) / np.linalg.norm(p2 - p1)
    G, axial = grasp_maps(p1, n1, p2, n2, com, axis)
    x = rng.normal(size=8)
    # rebuild the world-frame forces from G's force rows; torsion acts about the inward normals
    f1, f2 = G[0, :3, :3] @ x[:3], G[0, :3, 4:7] @ x[4:7]
    np.testing.assert_allclose(G[0, :3, :3].T @ -n1[0], [1, 0, 0], atol=1e-12)  # fn along -n
    torque = np.cross(p1[0] - com, f1) + np.cross(p2[0] - com, f2) - x[3] * n1[0] - x[7] * n2[0]
    np.testing.assert_allclose(G[0] @ x, np.r_[f1 + f2, torque], atol=1e-12)
    np.testing.assert_allclose(axial[0] @ x, axis[0] @ f1 - axis[0] @ f2, atol=1e-12)


def test_side_grasp_through_com_needs_mg_over_2mu():
    checker = ForceChecker(Gripper(grip_force=20), disturbance_gravities(G0, 0))
    for mu, mass in [(0.5, 1.0), (0.3, 0.5), (0.8, 3.0)]:
        r = check(checker, side_pair(), mu, 100.0, mass)
        np.testing.assert_allclose(r.squeeze, mass * G0 / (2 * mu), rtol=1e-6)
        assert r.code[0] == (CODE["feasible"] if mass * G0 / (2 * mu) <= 20 else CODE["grip_force_exceeded"])
        # at squeeze F both normal forces are F: utilisation F / fmax
        if r.code[0] == CODE["feasible"]:
            np.testing.assert_allclose(r.utilisation, 20 / 100.0, rtol=1e-5)


def test_tilted_gravity_loads_one_finger():
    """Gravity tilted by th about y pushes along the axis: fn = s -+ m g sin th / 2, and the
    torque balance makes each contact carry half the tangential load, so
    s* = m g (cos th / (2 mu) + sin th / 2)."""
    th, mu, m = 10.0, 0.5, 1.0
    r = check(ForceChecker(Gripper(), disturbance_gravities(G0, th)), side_pair(), mu, 1e5, m)
    t = np.radians(th)
    np.testing.assert_allclose(r.squeeze, m * G0 * (np.cos(t) / (2 * mu) + np.sin(t) / 2), rtol=1e-6)


def test_com_offset_needs_torsion():
    """COM offset d perpendicular to the axis: torque m g d about the axis is held by torsion
    only, |tau1| + |tau2| <= 2 gamma s, so s* = max(m g / (2 mu), m g d / (2 gamma))."""
    grip = Gripper(grip_force=40, contact_radius=0.01)
    checker = ForceChecker(grip, disturbance_gravities(G0, 0))
    mu, m = 0.5, 0.3
    gamma = grip.torsion_coefficient(mu)
    for d in (0.0, 0.005, 0.03):
        r = check(checker, side_pair(y=-d), mu, 1e5, m)
        np.testing.assert_allclose(r.squeeze, max(m * G0 / (2 * mu), m * G0 * d / (2 * gamma)), rtol=1e-6)
    # without friction nothing holds (certificate of infeasibility)
    assert check(checker, side_pair(), 0.0, 1e5, m).code[0] == CODE["force_infeasible"]


def test_fragility_at_the_grip_force():
    checker = ForceChecker(Gripper(grip_force=20), disturbance_gravities(G0, 0))
    # normals along the axis: fn1 + fn2 = 2F exactly, so a part below F is crushed
    assert check(checker, side_pair(), 0.5, [10.0, 1e5], 0.5).code[0] == CODE["fragility_exceeded"]
    r = check(checker, side_pair(), 0.5, [25.0, 25.0], 0.5)
    assert r.code[0] == CODE["feasible"]
    np.testing.assert_allclose(r.utilisation, 20 / 25, rtol=1e-5)
    # gravity tilted along the axis makes one finger press F + m g sin(th) / 2
    tilted = ForceChecker(Gripper(grip_force=20), disturbance_gravities(G0, 30))
    r = check(tilted, side_pair(), 0.8, [21.0, 21.0], 1.0)
    assert r.code[0] == CODE["fragility_exceeded"]
    np.testing.assert_allclose(r.utilisation, (20 + G0 * 0.5 / 2) / 21, rtol=1e-5)


def test_reused_solver_matches_fresh_solver_in_any_order():
    pairs, mus, masses = random_pairs(40, seed=5)
    a = ForceChecker(Gripper(), disturbance_gravities(G0, 10))
    ra = a.check(*pairs, mus, np.full((40, 2), 30.0), 0.4, np.zeros(3))
    order = np.arange(40)[::-1]
    b = ForceChecker(Gripper(), disturbance_gravities(G0, 10))
    rb = b.check(*(x[order] for x in pairs), mus[order], np.full((40, 2), 30.0), 0.4, np.zeros(3))
    np.testing.assert_array_equal(ra.code[order], rb.code)
    np.testing.assert_allclose(ra.squeeze[order], rb.squeeze, rtol=1e-6)
    assert a.problems["squeeze"].rebuilt == 1  # built once per call, then only updated
    # a later call starts from a fresh solver: the same candidate gives the same bits whatever came before
    first = a.check(*(x[:1] for x in pairs), mus[:1], np.full((1, 2), 30.0), 0.4, np.zeros(3))
    alone = ForceChecker(Gripper(), disturbance_gravities(G0, 10)).check(*(x[:1] for x in pairs), mus[:1], np.full((1, 2), 30.0), 0.4, np.zeros(3))
    np.testing.assert_array_equal(first.squeeze, alone.squeeze)


def random_pairs(M, seed):
    """Random two-contact geometry: a closing axis, normals scattered ~20 degrees about it."""
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=(M, 3))
    axis[: M // 4] = X + rng.normal(scale=0.05, size=(M // 4, 3))  # normals near x: the other tangent branch
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    p1 = rng.normal(scale=0.03, size=(M, 3))
    p2 = p1 + rng.uniform(0.01, 0.1, (M, 1)) * axis

    def tilt(a, scale):
        n = a + rng.normal(scale=scale, size=a.shape)
        return n / np.linalg.norm(n, axis=1, keepdims=True)

    n1, n2 = -tilt(axis, 0.4), tilt(axis, 0.4)
    mus = rng.uniform(0.2, 0.9, (M, 2))
    return (p1, n1, p2, n2, axis), mus, rng.uniform(0.05, 1.0, M)


def cvxpy_reference(p1, n1, p2, n2, axis, mu, fmax, mass, com, gravities, grip: Gripper):
    """An independent cvxpy formulation with world-frame force vectors: (s*, t*) or None when
    no squeeze holds (t* is None when s* > F)."""
    u = [-n1, -n2]
    r = [p1 - com, p2 - com]

    def skew(v):
        return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])

    def constraints(push):
        cons, normals = [], []
        for g in gravities:
            f = [cp.Variable(3), cp.Variable(3)]
            tau = cp.Variable(2)
            cons += [
                f[0] + f[1] + mass * g == 0,
                skew(r[0]) @ f[0] + skew(r[1]) @ f[1] + tau[0] * u[0] + tau[1] * u[1] == 0,
                axis @ f[0] - axis @ f[1] == 2 * push,
            ]
            for i in range(2):
                fn = u[i] @ f[i]
                cons += [cp.norm(f[i] - fn * u[i]) <= mu[i] * fn, cp.abs(tau[i]) <= grip.torsion_coefficient(mu[i]) * fn]
                normals.append((fn, fmax[i]))
        return cons, normals

    s = cp.Variable()
    cons, _ = constraints(s)
    prob = cp.Problem(cp.Minimize(s), cons + [s >= 0])
    prob.solve(solver=cp.CLARABEL)
    if prob.status != "optimal":
        return None
    if s.value > grip.grip_force:
        return float(s.value), None
    t = cp.Variable()
    cons, normals = constraints(grip.grip_force)
    prob = cp.Problem(cp.Minimize(t), cons + [fn / fm <= t for fn, fm in normals])
    prob.solve(solver=cp.CLARABEL)
    return float(s.value), float(t.value)


def test_matches_independent_cvxpy_formulation():
    grip = Gripper(grip_force=20)
    gravities = disturbance_gravities(G0, 10)
    pairs, mus, masses = random_pairs(40, seed=11)
    fmax = np.random.default_rng(3).choice([10.0, 30.0, 1e3], size=(40, 2))
    checker = ForceChecker(grip, gravities)
    seen = set()
    for j in range(40):
        args = [x[j : j + 1] for x in pairs]
        r = checker.check(*args, mus[j : j + 1], fmax[j : j + 1], masses[j], np.array([0.0, 0.01, 0.0]))
        ref = cvxpy_reference(*(a[0] for a in args), mus[j], fmax[j], masses[j], np.array([0.0, 0.01, 0.0]), gravities, grip)
        if ref is None:
            assert r.code[0] == CODE["force_infeasible"]
            continue
        s_ref, t_ref = ref
        np.testing.assert_allclose(r.squeeze[0], s_ref, rtol=1e-4, atol=1e-6)
        if abs(s_ref / grip.grip_force - 1) < 1e-4 or (t_ref is not None and abs(t_ref - 1) < 1e-4):
            continue  # on a decision boundary
        if t_ref is None:
            assert r.code[0] == CODE["grip_force_exceeded"]
        else:
            np.testing.assert_allclose(r.utilisation[0], t_ref, rtol=1e-4)
            assert r.code[0] == (CODE["feasible"] if t_ref < 1 else CODE["fragility_exceeded"])
        seen.add(int(r.code[0]))
    assert {CODE["feasible"], CODE["fragility_exceeded"]} <= seen  # the sample exercises both branches
