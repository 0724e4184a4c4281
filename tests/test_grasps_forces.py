import numpy as np
import pytest
from test_grasps_helpers import CvxpyForceCheck, check_one, random_problems, soft_finger_gamma

from phygrasp.grasps.candidates import CODE
from phygrasp.grasps.forces import (
    ForceChecker,
    disturbance_gravities,
    explicit_solutions,
    fragility_lower_bounds,
    grasp_maps,
    lower_bounds,
    squeeze_direction,
)
from phygrasp.gripper import Gripper
from phygrasp.schemas import GRASP_REASONS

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
    return checker.check(
        p1, n1, p2, n2, axis, np.broadcast_to(mu, (M, 2)), np.broadcast_to(fmax, (M, 2)), mass, np.asarray(com, float)
    )


def stacked(problems, key):
    return np.array([p[key] for p in problems])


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
    # the internal squeeze has no wrench and pushes 2 along the axis
    e = squeeze_direction(G, axis)
    np.testing.assert_allclose(G[0] @ e[0], 0, atol=1e-12)
    np.testing.assert_allclose(axial[0] @ e[0], 2.0)


@pytest.mark.parametrize("screen", [True, False])
def test_side_grasp_through_com_needs_mg_over_2mu(screen):
    checker = ForceChecker(Gripper(grip_force=20), disturbance_gravities(G0, 0), screen=screen)
    for mu, mass in [(0.5, 1.0), (0.3, 0.5), (0.8, 3.0), (0.3, 1.5)]:
        r = check(checker, side_pair(), mu, 100.0, mass)
        s = mass * G0 / (2 * mu)
        assert r.code[0] == (CODE["feasible"] if s <= 20 else CODE["grip_force_exceeded"])
        if r.code[0] == CODE["feasible"]:
            np.testing.assert_allclose(r.squeeze, s, rtol=1e-6)
            np.testing.assert_allclose(r.utilisation, 20 / 100.0, rtol=1e-5)  # at squeeze F both normal forces are F


@pytest.mark.parametrize("screen", [True, False])
def test_tilted_gravity_loads_one_finger(screen):
    """Gravity tilted by th about y pushes along the axis: fn = s -+ m g sin th / 2, and the
    torque balance makes each contact carry half the tangential load, so
    s* = m g (cos th / (2 mu) + sin th / 2)."""
    th, mu, m = 10.0, 0.5, 1.0
    r = check(ForceChecker(Gripper(), disturbance_gravities(G0, th), screen=screen), side_pair(), mu, 1e5, m)
    t = np.radians(th)
    np.testing.assert_allclose(r.squeeze, m * G0 * (np.cos(t) / (2 * mu) + np.sin(t) / 2), rtol=1e-6)


def test_the_pads_torsion_coefficient_is_the_disc_friction_moment():
    """Coulomb friction mu p dA at radius r on a uniformly pressed disc resists r mu p dA of twist:
    summed over a fine polar grid it gives the literature's (2/3) mu a f_n, and so must the gripper."""
    a, mu, f_n = 0.01, 0.7, 20.0
    r = (np.arange(4000) + 0.5) * a / 4000  # ring mid-radii; the ring area 2 pi r dr carries p dA
    moment = np.sum(r * mu * (f_n / (np.pi * a**2)) * 2 * np.pi * r * (a / 4000))
    np.testing.assert_allclose(moment, soft_finger_gamma(mu, a) * f_n, rtol=1e-6)
    for mu in (0.2, 0.5, 1.1):
        assert Gripper(contact_radius=a).torsion_coefficient(mu) == pytest.approx(soft_finger_gamma(mu, a), rel=1e-12)


@pytest.mark.parametrize("screen", [True, False])
def test_com_offset_needs_torsion(screen):
    """COM offset d perpendicular to the axis: torque m g d about the axis is held by torsion
    only, |tau1| + |tau2| <= 2 gamma s, so s* = max(m g / (2 mu), m g d / (2 gamma))."""
    grip = Gripper(grip_force=40, contact_radius=0.01)
    checker = ForceChecker(grip, disturbance_gravities(G0, 0), screen=screen)
    mu, m = 0.5, 0.3
    gamma = soft_finger_gamma(mu, grip.contact_radius)
    for d in (0.0, 0.005, 0.03):
        r = check(checker, side_pair(y=-d), mu, 1e5, m)
        np.testing.assert_allclose(r.squeeze, max(m * G0 / (2 * mu), m * G0 * d / (2 * gamma)), rtol=1e-6)
    r = check(checker, side_pair(y=-0.2), mu, 1e5, m)  # 0.3 kg, 20 cm off the jaw: needs 132 N
    assert r.code[0] == CODE["grip_force_exceeded"]


def vertical_pair(half_height=0.03):
    """Contacts on the bottom and top faces of a box, closing upwards through the origin."""
    z = np.array([[0.0, 0.0, 1.0]])
    return -half_height * z, -z, half_height * z, z, z


@pytest.mark.parametrize("screen", [True, False])
def test_vertical_axis_needs_half_the_weight_and_frictionless_contacts_are_refused(screen):
    """Axis vertical through the COM: the upper finger cannot pull, so s* = m g / 2 (0.5 kg is
    held at 20 N, 5 kg is not). With mu = 0 the cone no longer keeps fn >= 0: refused, not solved."""
    checker = ForceChecker(Gripper(grip_force=20), disturbance_gravities(G0, 0), screen=screen)
    light = check(checker, vertical_pair(), 0.5, 1e5, 0.5)
    assert light.code[0] == CODE["feasible"]
    np.testing.assert_allclose(light.squeeze, 0.5 * G0 / 2, rtol=1e-6)
    assert check(checker, vertical_pair(), 0.5, 1e5, 5.0).code[0] == CODE["grip_force_exceeded"]
    for mu in (0.0, [0.5, 0.0], -0.1):
        with pytest.raises(ValueError, match="friction must be > 0"):
            check(checker, vertical_pair(), mu, 1e5, 0.5)


@pytest.mark.parametrize("screen", [True, False])
def test_fragility_at_the_grip_force(screen):
    checker = ForceChecker(Gripper(grip_force=20), disturbance_gravities(G0, 0), screen=screen)
    # normals along the axis: fn1 + fn2 = 2F exactly, so a part below F is crushed
    assert check(checker, side_pair(), 0.5, [10.0, 1e5], 0.5).code[0] == CODE["fragility_exceeded"]
    r = check(checker, side_pair(), 0.5, [25.0, 25.0], 0.5)
    assert r.code[0] == CODE["feasible"]
    np.testing.assert_allclose(r.utilisation, 20 / 25, rtol=1e-5)
    # gravity tilted along the axis makes one finger press F + m g sin(th) / 2
    tilted = ForceChecker(Gripper(grip_force=20), disturbance_gravities(G0, 30), screen=screen)
    r = check(tilted, side_pair(), 0.8, [21.0, 21.0], 1.0)
    assert r.code[0] == CODE["fragility_exceeded"]
    np.testing.assert_allclose(r.utilisation, (20 + G0 * 0.5 / 2) / 21, rtol=1e-5)


@pytest.mark.parametrize("mu", [(0.4, 0.4), (0.8, 0.4), (0.4, 0.8)], ids=["equal", "weaker2", "weaker1"])
@pytest.mark.parametrize("screen", [True, False])
def test_grip_force_decides_at_the_least_squeeze_from_both_sides(screen, mu):
    """Side grasp through the COM, gravity alone, normals on the axis: both normal forces are s,
    the moment balance about the COM gives each contact half the weight across the axis, so the
    weaker contact decides, s* = m g / (2 min(mu1, mu2)). A grip force 2 % above s* is feasible,
    2 % below is grip_force_exceeded. Screened, the lower bound from the weight's moment about
    one contact (the other's friction times the width) is s* itself and proves the 0.98 cases
    without a solve, and the explicit solution at F certifies the 1.02 cases; unscreened, the
    squeeze SOCP decides."""
    mass = 0.6
    s_star = mass * G0 / (2 * min(mu))  # 7.36 N or 3.68 N

    def decide(factor):
        checker = ForceChecker(Gripper(grip_force=factor * s_star), disturbance_gravities(G0, 0), screen=screen)
        return check(checker, side_pair(), mu, 1e5, mass)

    above, below = decide(1.02), decide(0.98)
    assert [GRASP_REASONS[above.code[0]], GRASP_REASONS[below.code[0]]] == ["feasible", "grip_force_exceeded"]
    np.testing.assert_allclose(above.squeeze, s_star, rtol=1e-6)


@pytest.mark.parametrize("fragile", [0, 1])
@pytest.mark.parametrize("screen", [True, False])
def test_fragility_decides_at_each_contacts_normal_force_from_both_sides(screen, fragile):
    """Gravity tilted by +-30 deg along the axis (normals on it): at the squeeze F the actuator and
    the axial force balance fix the normal forces, fn = F -+ m g sin 30 / 2, so each contact in
    turn presses F + m g / 4 = 22.45 N (F = 20 N, 1 kg; the least squeeze, 7.8 N, is below F).
    The fragile contact's limit 2 % above that is feasible, 2 % below is fragility_exceeded; the
    other contact is unbreakable."""
    F, mass, mu = 20.0, 1.0, 0.8
    peak = F + mass * G0 * np.sin(np.radians(30)) / 2
    checker = ForceChecker(Gripper(grip_force=F), disturbance_gravities(G0, 30), screen=screen)
    results = []
    for factor in (1.02, 0.98):
        fmax = np.full(2, 1e5)
        fmax[fragile] = factor * peak
        results.append(check(checker, side_pair(), mu, fmax, mass))
    assert [GRASP_REASONS[r.code[0]] for r in results] == ["feasible", "fragility_exceeded"]
    np.testing.assert_allclose([r.utilisation[0] for r in results], [1 / 1.02, 1 / 0.98], rtol=1e-5)  # t* = peak / fmax


def test_bounds_bracket_every_wrench_and_the_joint_squeeze_is_their_max():
    """L_k <= s_k* <= U_k and T_k <= t_k* for each wrench alone (solved without screens), and the
    screened K-wrench check returns s* = max_k s_k*: the decomposition of docs/force-model.md §5."""
    grip = Gripper(grip_force=1e4, max_force=1e4)  # nothing exceeds: every s* is computed
    gravities = disturbance_gravities(G0, 10)
    probs = random_problems(120, seed=2)
    joint = ForceChecker(grip, gravities)
    per_k = [ForceChecker(grip, g[None], screen=False) for g in gravities]
    at_20 = [ForceChecker(Gripper(grip_force=20), g[None], screen=False) for g in gravities]
    n_finite_u, n_t = 0, 0
    for p in probs:
        c = {k: np.atleast_2d(p[k]) for k in ("p1", "n1", "p2", "n2", "axis", "mu", "fmax")}
        G, axial = grasp_maps(c["p1"], c["n1"], c["p2"], c["n2"], p["com"], c["axis"])
        e = squeeze_direction(G, c["axis"])
        gamma = soft_finger_gamma(c["mu"], grip.contact_radius)
        forces = p["mass"] * gravities
        L = lower_bounds(e, c["mu"], gamma, c["p1"], c["p2"], p["com"], c["axis"], forces)[0]
        U = explicit_solutions(G, axial, e, c["mu"], gamma, forces)[2][0]
        s_k = np.array([check_one(ch, {**p, "fmax": np.full(2, 1e9)}).squeeze[0] for ch in per_k])
        assert np.all(np.isfinite(s_k))
        assert np.all(L <= s_k * (1 + 1e-6) + 1e-9)
        assert np.all(s_k <= U * (1 + 1e-6) + 1e-9)
        n_finite_u += np.isfinite(U).all()
        np.testing.assert_allclose(check_one(joint, {**p, "fmax": np.full(2, 1e9)}).squeeze[0], s_k.max(), rtol=1e-6)
        T = fragility_lower_bounds(e, c["mu"], c["fmax"], c["axis"], forces, 20.0)[0]
        for k, ch in enumerate(at_20):  # t_k* where the fragility SOCP ran (s_k* <= 20 N)
            r = check_one(ch, p)
            if r.code[0] in (CODE["feasible"], CODE["fragility_exceeded"]):
                assert T[k] <= r.utilisation[0] * (1 + 1e-6)
                n_t += 1
    assert n_finite_u > 0.9 * len(probs)
    assert n_t > 100


def test_bounds_are_exact_for_a_side_grasp_off_centre():
    """Closing axis horizontal, COM below the jaw and dx along the axis from its midpoint: the
    moment of m g about finger 1 needs finger 2 to lift m g (h + dx) / 2h (h the half width),
    which friction gives at s = m g (h + dx) / (2 h mu); so the lower bound is s* itself, and
    with the normals along the axis each finger presses F, so T = F / fmax."""
    mu, m, h, dx, fmax = 0.4, 0.7, 0.03, 0.01, np.array([[25.0, 60.0]])
    p1, n1, p2, n2, axis = side_pair(half_width=h)
    com = np.array([dx, 0.0, -0.05])
    forces = m * disturbance_gravities(G0, 0)
    G, _ = grasp_maps(p1, n1, p2, n2, com, axis)
    e = squeeze_direction(G, axis)
    mus = np.full((1, 2), mu)
    s_star = m * G0 * (h + dx) / (2 * h * mu)
    L = lower_bounds(e, mus, soft_finger_gamma(mus, 0.01), p1, p2, com, axis, forces)
    np.testing.assert_allclose(L, s_star, rtol=1e-12)
    solved = check(
        ForceChecker(Gripper(), disturbance_gravities(G0, 0), screen=False), side_pair(half_width=h), mu, 1e5, m, com
    )
    np.testing.assert_allclose(solved.squeeze, s_star, rtol=1e-6)
    np.testing.assert_allclose(fragility_lower_bounds(e, mus, fmax, axis, forces, 20.0), 20 / 25, rtol=1e-12)


def test_screens_leave_every_bit_of_a_call():
    """Within one call (one instance's candidates) the screens only skip solves: the same codes
    and bit-identical least squeezes as solving everything, since each call's solvers are built
    from its first candidate whatever the screens leave to solve."""
    probs = random_problems(300, seed=8)
    stack = {k: stacked(probs, k) for k in ("p1", "n1", "p2", "n2", "axis", "mu", "fmax", "com")}
    args = [stack[k] - stack["com"] if k in ("p1", "p2") else stack[k] for k in ("p1", "n1", "p2", "n2", "axis")]
    gravities = disturbance_gravities(G0, 10)
    for mass in (0.3, 1.0):
        fast, full = (
            ForceChecker(Gripper(grip_force=20), gravities, screen=screen).check(
                *args, stack["mu"], stack["fmax"], mass, np.zeros(3)
            )
            for screen in (True, False)
        )
        feasible = fast.code == CODE["feasible"]
        np.testing.assert_array_equal(fast.code, full.code)
        np.testing.assert_array_equal(fast.squeeze[feasible], full.squeeze[feasible])
        assert 0.1 < feasible.mean() < 0.9 and fast.n_solves < 0.3 * full.n_solves


def test_screens_do_not_change_decisions():
    grip, gravities = Gripper(grip_force=20), disturbance_gravities(G0, 10)
    probs = random_problems(400, seed=4)
    fast, full = ForceChecker(grip, gravities), ForceChecker(grip, gravities, screen=False)
    a = [check_one(fast, p) for p in probs]
    b = [check_one(full, p) for p in probs]
    np.testing.assert_array_equal([r.code[0] for r in a], [r.code[0] for r in b])
    feas = np.array([r.code[0] == CODE["feasible"] for r in a])
    np.testing.assert_allclose(
        [r.squeeze[0] for r in a if r.code[0] == CODE["feasible"]],
        [r.squeeze[0] for r in b if r.code[0] == CODE["feasible"]],
        rtol=1e-6,
    )
    assert 0.2 < feas.mean() < 0.8
    assert sum(r.n_screened for r in a) > 0.3 * len(probs)  # the screens decide a good share ...
    assert sum(r.n_solves for r in a) < 0.6 * sum(r.n_solves for r in b)  # ... and save solves


def test_matches_independent_cvxpy_formulation():
    """Random feasible and infeasible problems: the clarabel path (screens, per-wrench SOCPs) and a
    joint cvxpy formulation in world-frame force vectors agree on >= 99 % of decisions."""
    grip, gravities = Gripper(grip_force=20), disturbance_gravities(G0, 10)
    probs = random_problems(300, seed=11)
    ours = ForceChecker(grip, gravities)
    ref = CvxpyForceCheck(grip, gravities)
    got = [check_one(ours, p) for p in probs]
    want = [ref.decide(p) for p in probs]
    code = np.array([GRASP_REASONS[r.code[0]] for r in got])
    ref_code = np.array([w[0] for w in want])
    assert np.mean((code == "feasible") == (ref_code == "feasible")) >= 0.99
    assert np.mean(code == ref_code) >= 0.99
    counts = {c: int(np.sum(ref_code == c)) for c in set(ref_code)}
    assert counts["feasible"] > 60 and counts["grip_force_exceeded"] > 30 and counts["fragility_exceeded"] > 30
    assert "force_infeasible" not in counts  # with mu > 0 every antipodal pair holds at some squeeze
    both = (code == "feasible") & (ref_code == "feasible")
    np.testing.assert_allclose(
        [r.squeeze[0] for r, b in zip(got, both) if b], [w[1] for w, b in zip(want, both) if b], rtol=1e-4
    )


def test_reused_solver_matches_fresh_solver_in_any_order():
    probs = random_problems(40, seed=5)
    args = [stacked(probs, k) for k in ("p1", "n1", "p2", "n2", "axis", "mu")]
    fmax = np.full((40, 2), 30.0)
    a = ForceChecker(Gripper(), disturbance_gravities(G0, 10))
    ra = a.check(*args, fmax, 0.4, np.zeros(3))
    order = np.arange(40)[::-1]
    b = ForceChecker(Gripper(), disturbance_gravities(G0, 10))
    rb = b.check(*(x[order] for x in args), fmax, 0.4, np.zeros(3))
    np.testing.assert_array_equal(ra.code[order], rb.code)
    np.testing.assert_allclose(ra.squeeze[order], rb.squeeze, rtol=1e-6)
    assert a.problems["squeeze"].rebuilt == 1  # built once per call, then only updated
    # a later call starts from a fresh solver: the same candidate gives the same bits whatever came before
    first = a.check(*(x[:1] for x in args), fmax[:1], 0.4, np.zeros(3))
    alone = ForceChecker(Gripper(), disturbance_gravities(G0, 10)).check(
        *(x[:1] for x in args), fmax[:1], 0.4, np.zeros(3)
    )
    np.testing.assert_array_equal(first.squeeze, alone.squeeze)


def test_no_candidates_give_an_empty_result():
    """An instance whose candidates all fail the geometric screens hands check() none (issue 17:
    its margins step then ended as label_error, KeyError 'idx')."""
    checker = ForceChecker(Gripper(), disturbance_gravities(G0, 10))
    none = np.zeros((0, 3))
    for margins in (False, True):
        r = checker.check(
            none, none, none, none, none, np.zeros((0, 2)), np.zeros((0, 2)), 0.5, np.zeros(3), margins=margins
        )
        assert r.code.shape == r.squeeze.shape == r.utilisation.shape == (0,) and r.n_solves == 0
        assert checker.fill_squeeze(r, np.zeros(0, dtype=np.int64)).size == 0


def test_bad_data_and_non_convergence_are_never_positive():
    probs = random_problems(60, seed=8)
    args = [stacked(probs, k) for k in ("p1", "n1", "p2", "n2", "axis", "mu")]
    fmax = np.full((60, 2), 1e3)
    grav = disturbance_gravities(G0, 10)
    good = ForceChecker(Gripper(), grav).check(*args, fmax, 0.2, np.zeros(3))
    assert np.mean(good.code == CODE["feasible"]) > 0.3
    # a NaN in one candidate's data: that one is a solver_failure, the others are unchanged
    bad = [x.copy() for x in args]
    bad[5][3, 0] = np.nan
    r = ForceChecker(Gripper(), grav).check(*bad, fmax, 0.2, np.zeros(3))
    assert r.code[3] == CODE["solver_failure"]
    np.testing.assert_array_equal(np.delete(r.code, 3), np.delete(good.code, 3))
    r = ForceChecker(Gripper(), grav).check(*args, fmax, float("nan"), np.zeros(3))  # no usable wrench at all
    assert np.all(r.code == CODE["solver_failure"]) and r.n_solves == 0
    # a solver that cannot converge (1 iteration): no candidate is positive, with or without screens
    for screen in (True, False):
        r = ForceChecker(Gripper(), grav, max_iter=1, screen=screen).check(*args, fmax, 0.2, np.zeros(3))
        assert not np.any(r.code == CODE["feasible"]) and np.any(r.code == CODE["solver_failure"])
        assert r.statuses.get("MaxIterations", 0) > 0
    # pairs outside the contract (not antipodal, or off the axis) are refused loudly
    with pytest.raises(ValueError, match="antipodal"):
        ForceChecker(Gripper(), grav).check(args[0], args[1], args[2], args[1], *args[4:], fmax, 0.2, np.zeros(3))
