"""The admissible squeeze interval [s_min, min(s_max, max_force)] of a positive (docs/force-model.md
§5.1): its end against a closed form and an independent cvxpy formulation, at the fragility
boundary it marks, with and without screens, at the gripper's cap, and in the labels (which
nothing else about may change)."""

import numpy as np
import pytest
from test_grasps_helpers import (
    CvxpyForceCheck,
    box_parts,
    hammer_parts,
    instance,
    random_problems,
    tables,
    write_object,
)

import phygrasp.grasps.labels as labels
from phygrasp.grasps import label_instances, sample_clouds
from phygrasp.grasps.candidates import CODE
from phygrasp.grasps.forces import ForceChecker, disturbance_gravities
from phygrasp.grasps.squeeze_limit import fill_squeeze_limit, limit_lower_bounds, limit_upper_bounds
from phygrasp.gripper import Gripper

G0 = 9.81
X = np.array([1.0, 0.0, 0.0])
GRAVITIES = disturbance_gravities(G0, 10)
KEYS = ("p1", "n1", "p2", "n2", "axis", "mu", "fmax")


def squeeze_interval(checker, args, mass, com):
    """check + fill_squeeze + fill_squeeze_limit on candidates ``args``: (result, feasible, failed,
    the solves fill_squeeze_limit took)."""
    res = checker.check(*args, mass, np.asarray(com, float))
    feasible = np.flatnonzero(res.code == CODE["feasible"])
    before = res.n_solves
    failed = fill_squeeze_limit(checker, res, feasible)
    return res, feasible, failed, res.n_solves - before


def stack(problems):
    """Random problems as one instance's candidates, about a COM at the origin."""
    s = {k: np.array([p[k] for p in problems]) for k in (*KEYS, "com")}
    return [s[k] - s["com"] if k in ("p1", "p2") else s[k] for k in KEYS]


@pytest.mark.parametrize("screen", [True, False])
def test_closed_form_with_the_normals_on_the_axis(screen):
    """Normals on the axis: fn_1 = s - q_k and fn_2 = s + q_k whatever the tangential split
    (q_k = a·(m g_k) / 2), so smax_k = min(fmax_1 + q_k, fmax_2 - q_k), and both screens' bounds
    are that value; the stored end is capped at the gripper's 70 N (the last two rows). Gravity
    tilted 30 deg along the axis makes q = -+ m g / 4; the COM offsets need torsion, which the
    normal forces do not see."""
    gravities = disturbance_gravities(G0, 30)
    checker = ForceChecker(Gripper(grip_force=20), gravities, screen=screen)
    mass, mu = 1.0, 0.8
    fmax = np.array([[60.0, 45.0], [45.0, 60.0], [30.0, 1e4], [1e4, 25.0], [300.0, 300.0], [1e9, 1e9]])
    for y in (0.0, -0.004):
        M = len(fmax)
        p1 = np.tile([-0.03, y, 0.0], (M, 1))
        p2 = np.tile([0.03, y, 0.0], (M, 1))
        args = [p1, np.tile(-X, (M, 1)), p2, np.tile(X, (M, 1)), np.tile(X, (M, 1)), np.full((M, 2), mu), fmax]
        res, feasible, failed, _ = squeeze_interval(checker, args, mass, np.zeros(3))
        assert feasible.tolist() == list(range(M)) and failed.size == 0
        q = mass * gravities @ X / 2  # (K,)
        exact = np.minimum(fmax[:, :1] + q[None], fmax[:, 1:] - q[None])  # (M, K)
        np.testing.assert_allclose(res.squeeze_limit, np.minimum(exact.min(1), 70.0), rtol=1e-7)
        assert np.all(res.squeeze_limit[-2:] == 70.0)
        np.testing.assert_allclose(exact.min(1)[:2], 45.0 - mass * G0 / 4)  # the weaker contact, loaded
        d = res._data
        np.testing.assert_allclose(limit_upper_bounds(d["e"], d["mu"], d["fmax"], d["axis"], d["forces"]), exact)
        np.testing.assert_allclose(limit_lower_bounds(d["xp"], d["U"], d["e"], d["fmax"]), exact, rtol=1e-12)


def test_matches_an_independent_joint_cvxpy_formulation_with_and_without_screens():
    """Random antipodal problems: the interval end (per-wrench clarabel SOCPs behind screens)
    agrees with one joint cvxpy problem in world-frame force vectors (max s <= 70 N, one squeeze
    for all K wrenches) to 1e-5, at the cap and below it, and screens on or off give the same bits
    with far fewer solves."""
    probs = random_problems(240, seed=21)
    args = stack(probs)
    runs = {
        screen: squeeze_interval(ForceChecker(Gripper(grip_force=20), GRAVITIES, screen=screen), args, 0.6, np.zeros(3))
        for screen in (True, False)
    }
    (fast, feasible, failed, n_fast), (full, feasible_full, _, n_full) = runs[True], runs[False]
    np.testing.assert_array_equal(feasible, feasible_full)
    assert failed.size == 0 and len(feasible) > 60
    np.testing.assert_array_equal(fast.squeeze_limit, full.squeeze_limit)
    ref = CvxpyForceCheck(Gripper(grip_force=20), GRAVITIES)
    want = np.array([ref.squeeze_limit({**probs[j], "mass": 0.6}) for j in feasible])
    np.testing.assert_allclose(fast.squeeze_limit[feasible], want, rtol=1e-5)
    assert np.all(fast.squeeze_limit[feasible] >= 20 * (1 - 2e-6)) and np.all(fast.squeeze_limit[feasible] <= 70.0)
    capped = np.mean(fast.squeeze_limit[feasible] == 70.0)
    assert 0.1 < capped < 0.9, capped  # both sides of the cap are exercised
    assert np.all(fast.squeeze_limit[feasible] >= fast.squeeze[feasible])
    assert n_full == len(GRAVITIES) * len(feasible) and n_fast < 0.5 * n_full


def test_the_cap_keeps_every_solve_at_the_hands_scale():
    """Parts that break at 1e9 N (the physics-blind planner's), every wrench solved (screens off):
    the cap row bounds each problem at 70 N, so every solve is Solved and every end trusted at the
    cap (without it, 1e9-N problems stall: InsufficientProgress on ~8 % of these candidates)."""
    probs = [{**p, "fmax": np.array([1e9, 1e9])} for p in random_problems(240, seed=21)]
    res, feasible, failed, n = squeeze_interval(
        ForceChecker(Gripper(grip_force=20), GRAVITIES, screen=False), stack(probs), 0.6, np.zeros(3)
    )
    assert len(feasible) > 60 and failed.size == 0 and n == len(GRAVITIES) * len(feasible)
    assert np.all(res.squeeze_limit[feasible] == 70.0) and set(res.statuses) == {"Solved"}


def test_s_max_is_where_the_fragility_check_turns():
    """At the grip force F = s_max the least peak ratio t* is 1; 0.1 % above, a part is crushed
    (fragility_exceeded); 0.1 % below it holds (the admissible squeezes are an interval through
    the 20 N it was certified at)."""
    probs = random_problems(150, seed=5)
    args = stack(probs)
    res, feasible, _, _ = squeeze_interval(ForceChecker(Gripper(grip_force=20), GRAVITIES), args, 0.4, np.zeros(3))
    s_max = res.squeeze_limit
    picked = [j for j in feasible if 20 * 1.01 < s_max[j] < 70 * 0.99][:25]  # the parts', not the hand's
    assert len(picked) >= 20
    for j in picked:
        one = [a[j : j + 1] for a in args]
        out = {}
        for factor in (1.0, 1 + 1e-3, 1 - 1e-3):
            F = s_max[j] * factor
            checker = ForceChecker(Gripper(grip_force=F, max_force=max(F, 70.0)), GRAVITIES, screen=False)
            r = checker.check(*one, 0.4, np.zeros(3), margins=False)
            out[factor] = (r.code[0], r.utilisation[0])
        assert abs(out[1.0][1] - 1) <= 1e-5
        assert out[1 + 1e-3][0] == CODE["fragility_exceeded"] and out[1 + 1e-3][1] > 1 + 1e-6
        assert out[1 - 1e-3][0] == CODE["feasible"] and out[1 - 1e-3][1] <= 1 + 1e-6


def test_an_untrusted_end_is_nan_and_leaves_the_label():
    """No solution (a solver stopped after one iteration), or an end below the s* a candidate was
    certified with: returned, no end stored, and the candidate stays feasible (an end the lower
    bounds put at the cap needs no solve)."""
    args = stack(random_problems(60, seed=8))
    checker = ForceChecker(Gripper(grip_force=20), GRAVITIES)
    res = checker.check(*args, 0.3, np.zeros(3))
    feasible = np.flatnonzero(res.code == CODE["feasible"])
    checker.settings.max_iter = 1  # the limit solver is built on first use, with these settings
    failed = fill_squeeze_limit(checker, res, feasible)
    known = np.setdiff1d(feasible, failed)  # ends at the cap from their lower bounds, no solve
    assert len(failed) > 10 and np.isnan(res.squeeze_limit[failed]).all() and np.all(res.squeeze_limit[known] == 70.0)
    assert np.all(res.code[feasible] == CODE["feasible"])
    checker = ForceChecker(Gripper(grip_force=20), GRAVITIES)
    res = checker.check(*args, 0.3, np.zeros(3))
    feasible = np.flatnonzero(res.code == CODE["feasible"])
    fill_squeeze_limit(checker, res, feasible[:5])
    low = feasible[5:][np.argsort(res.squeeze[feasible[5:]])][:3]
    res.squeeze[low] = 1e5  # an s* above any s_max: contradicts the certificate
    np.testing.assert_array_equal(np.sort(fill_squeeze_limit(checker, res, feasible)), np.sort(low))
    assert np.isfinite(res.squeeze_limit[feasible[:5]]).all() and np.isnan(res.squeeze_limit[low]).all()
    assert np.all(res.code[feasible] == CODE["feasible"])


@pytest.mark.parametrize("above, trusted", [(1e-6, True), (1e-5, False)])
def test_s_max_is_trusted_down_to_2e_6_below_the_certified_grip_force(above, trusted):
    """The closed form s_max = fmax_1 - m g / 4 (normals on the axis, gravity tilted 30 deg along
    it, contact 1 the weaker): a certificate at a grip force 1e-6 above s_max is within the slack
    of the fragility check (t* <= 1 + 1e-6), one 1e-5 above contradicts it."""
    mass, fmax1 = 1.0, 30.0
    exact = fmax1 - mass * G0 / 4
    args = [np.array([[-0.03, 0, 0]]), -X[None], np.array([[0.03, 0, 0]]), X[None], X[None], np.full((1, 2), 0.8)]
    checker = ForceChecker(Gripper(grip_force=20), disturbance_gravities(G0, 30))
    res = checker.check(*args, np.array([[fmax1, 1e4]]), mass, np.zeros(3))
    checker.gripper = Gripper(grip_force=exact * (1 + above))  # as if certified there
    failed = fill_squeeze_limit(checker, res, [0])
    assert (failed.size == 0) == trusted and res.code[0] == CODE["feasible"]
    if trusted:
        np.testing.assert_allclose(res.squeeze_limit, exact, rtol=1e-8)
    else:
        assert np.isnan(res.squeeze_limit).all()


def test_the_gripper_refuses_a_grip_force_above_its_max_force():
    assert Gripper().max_force == 70.0
    assert Gripper.from_config({"grip_force": 30.0, "max_force": 30.0}).max_force == 30.0
    with pytest.raises(ValueError, match="grip_force 80.0 N exceeds max_force 70.0 N"):
        Gripper(grip_force=80.0)


PARAMS = {"n_samples": 200, "max_pairs": 30, "min_positives": 10, "disturbance_tilt_deg": 10.0}


@pytest.fixture(scope="module")
def instances(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("objects")
    box = write_object(tmp, "box", box_parts(), ["body"])
    hammer = write_object(tmp, "hammer", hammer_parts(), ["head", "handle"])
    insts = [
        instance(box, 0, [0.4], [1400], [60.0]),
        instance(hammer, 0, [0.45, 0.4], [7850, 700], [1e5, 1e3]),
        instance(hammer, 1, [0.4, 0.4], [1400, 700], [30.0, 1e3], preference=[0.6, 0.4]),
    ]
    objects, table = tables([box, hammer], insts)
    return table, objects, tmp, sample_clouds(objects, tmp, 256, seed=3)


def test_every_kept_positive_lies_in_its_interval(instances):
    grasps, _, _ = label_instances(*instances, Gripper(), PARAMS, seed=3)
    assert grasps.num_rows == 3
    F = Gripper().grip_force
    for r in grasps.to_pylist():
        s_min, s_max = np.array(r["pos_squeeze_min"]), np.array(r["pos_squeeze_max"])
        assert len(s_min) == len(s_max) == len(r["pos_p1"]) == len(r["pos_margin"]) > 0
        assert np.all(s_min <= F * (1 + 1e-6)) and np.all(s_max >= F * (1 - 2e-6))
        np.testing.assert_allclose(r["pos_margin"], F / s_min, rtol=1e-6)
    s_max = np.concatenate(grasps.column("pos_squeeze_max").to_pylist())
    assert s_max.max() == 70.0 and s_max.min() < 60  # the hand caps the robust hammer; the 60 N box


def test_the_interval_changes_no_other_label(instances, monkeypatch):
    """The same positives, negatives, reasons, maps and margins as labelling without the interval
    ends (every end untrusted, NaN), bit for bit; only the solve counts (and times) grow where a
    part's limit is within the hand's reach, and the summary counts the untrusted ends."""
    with_it, _, summary = label_instances(*instances, Gripper(), PARAMS, seed=3)
    monkeypatch.setattr(labels, "fill_squeeze_limit", lambda checker, res, which: np.zeros(0, np.int64))
    without, _, untrusted = label_instances(*instances, Gripper(), PARAMS, seed=3)
    solver = ["n_solves", "solve_time_s", "label_time_s"]
    new = ["pos_squeeze_min", "pos_squeeze_max"]
    assert with_it.drop(solver + ["pos_squeeze_max"]).equals(without.drop(solver + ["pos_squeeze_max"]))
    ends = np.concatenate(without.column("pos_squeeze_max").to_pylist())
    assert np.isnan(ends).all() and untrusted["n_untrusted_squeeze_max"] == len(ends) > 0
    assert summary["n_untrusted_squeeze_max"] == 0
    pairs = list(zip(with_it.column("n_solves").to_pylist(), without.column("n_solves").to_pylist()))
    assert all(a >= b for a, b in pairs) and any(a > b for a, b in pairs)  # the robust hammer needs none
    assert with_it.column_names == without.column_names and set(new) <= set(with_it.column_names)


def test_parts_without_a_practical_limit_end_at_the_cap_without_a_solve(tmp_path):
    """The physics-blind planner's parts break at 1e9 N: every end is the gripper's max_force, from
    the lower bounds alone (no limit solve), so its labels cost what they did without intervals."""
    box = write_object(tmp_path, "box", box_parts(), ["body"])
    objects, table = tables([box], [instance(box, 0, [0.5], [1000], [1e9])])
    args = (table, objects, tmp_path, sample_clouds(objects, tmp_path, 256, seed=3))
    for max_force in (70.0, 35.0):
        grasps, _, _ = label_instances(*args, Gripper(max_force=max_force), PARAMS, seed=3)
        assert np.all(np.concatenate(grasps.column("pos_squeeze_max").to_pylist()) == max_force)
    solves = grasps.column("n_solves").to_pylist()
    with pytest.MonkeyPatch.context() as m:
        m.setattr(labels, "fill_squeeze_limit", lambda checker, res, which: np.zeros(0, np.int64))
        assert (
            label_instances(*args, Gripper(max_force=35.0), PARAMS, seed=3)[0].column("n_solves").to_pylist() == solves
        )
