"""Force-aware positives (docs/force-model.md §5.2): a candidate is admissible exactly when the
fixed-force check passes at some squeeze up to the hand's max_force; its interval against that
scan and an independent cvxpy least squeeze; the labels it adds (heavy and fragile instances) and
leaves alone (the fixed-force ones)."""

import numpy as np
import pytest
from test_grasps_helpers import CvxpyForceCheck, box_parts, instance, random_problems, tables, write_object
from test_grasps_squeeze_limit import GRAVITIES, stack

from phygrasp.grasps import label_instances, sample_clouds
from phygrasp.grasps.candidates import CODE
from phygrasp.grasps.force_aware import BEYOND_GRIP, admissible, fill_intervals
from phygrasp.grasps.forces import ForceChecker
from phygrasp.grasps.labels import label_instances_force_aware
from phygrasp.gripper import Gripper

SCAN = np.geomspace(0.5, 70.0, 48)  # N, the fixed-force checks the admissible set must agree with


@pytest.fixture(scope="module", params=[0.3, 2.5])
def problem(request):
    """120 random candidates of one instance (light: the 10 N parts are the question; heavy: the
    20 N grip is), checked at 20 N, and the scan's feasible sets."""
    mass, args = request.param, stack(random_problems(120, seed=31))
    checker = ForceChecker(Gripper(grip_force=20), GRAVITIES)
    res = checker.check(*args, mass, np.zeros(3), margins=False)
    scan = np.stack(
        [
            ForceChecker(Gripper(grip_force=f), GRAVITIES).check(*args, mass, np.zeros(3), margins=False).code
            == CODE["feasible"]
            for f in SCAN
        ]
    )
    return mass, args, checker, res, scan


def test_admissible_is_where_some_fixed_force_check_passes(problem):
    """Every candidate that some scanned force holds is admissible, the positives at 20 N among
    them; and every admissible one (by a screen or by solves) has a squeeze interval that is not
    empty, holds at its middle (so none is admissible by mistake), and breaks a part or slips 0.1 %
    outside it where the hand could squeeze that hard; the screens and the solves agree."""
    mass, args, checker, res, scan = problem
    adm = admissible(checker, res)
    assert fill_intervals(checker, res, adm, np.arange(len(adm.index))).all()  # screened ones too
    held_somewhere = np.flatnonzero(scan.any(0))
    assert set(held_somewhere) <= set(adm.index.tolist())
    assert set(np.flatnonzero(res.code == CODE["feasible"])) == set(adm.index[adm.at_grip].tolist())
    beyond = ~adm.at_grip
    assert beyond.sum() >= 5, "the fixture needs candidates admissible only at another force"
    assert np.all(adm.end[beyond] >= adm.s_min[beyond] * (1 - 2e-6))  # a squeeze interval that is not empty
    unscreened = ForceChecker(Gripper(grip_force=20), GRAVITIES, screen=False)
    full = admissible(unscreened, unscreened.check(*args, mass, np.zeros(3), margins=False))
    np.testing.assert_array_equal(full.index, adm.index)
    reached = np.isin(res.code, BEYOND_GRIP)
    assert (reached & ~np.isin(np.arange(len(res.code)), adm.index)).any()  # and some that reached it hold at none
    for c, lo, hi in zip(adm.index[beyond], adm.s_min[beyond], adm.end[beyond]):
        one = [a[c : c + 1] for a in args]
        for f, want in (((lo + hi) / 2, True), (lo * (1 - 1e-3), False), (hi * (1 + 1e-3), hi >= 70.0)):
            if want is True and hi < 70.0 or f <= 70.0:
                code = ForceChecker(Gripper(grip_force=min(f, 70.0)), GRAVITIES, screen=False).check(
                    *one, mass, np.zeros(3), margins=False
                )
                if hi - lo > 1e-3 * lo or want is False:
                    assert (code.code[0] == CODE["feasible"]) == want, (c, lo, hi, f)


def test_the_least_squeeze_beyond_the_grip_matches_cvxpy(problem):
    """s_min of the candidates admissible only at another force: the joint cvxpy problem's s*."""
    mass, args, checker, res, _ = problem
    adm = admissible(checker, res)
    fill_intervals(checker, res, adm, np.arange(len(adm.index)))
    probs = random_problems(120, seed=31)
    ref = CvxpyForceCheck(Gripper(grip_force=70.0), GRAVITIES)
    for c, s in zip(adm.index[~adm.at_grip], adm.s_min[~adm.at_grip]):
        com = probs[c]["com"]
        prob = {**probs[c], "p1": probs[c]["p1"] - com, "p2": probs[c]["p2"] - com, "com": np.zeros(3), "mass": mass}
        np.testing.assert_allclose(s, ref.decide(prob)[1], rtol=1e-5)
    assert np.isin(res.code[adm.index[~adm.at_grip]], BEYOND_GRIP).all()


PARAMS = {"n_samples": 200, "max_pairs": 30, "min_positives": 10, "disturbance_tilt_deg": 10.0}


@pytest.fixture(scope="module")
def boxes(tmp_path_factory):
    """A 6 x 4 x 10 cm box (240 cm^3): ordinary (1,400 kg/m^3, limit 1 kN), heavy (12,000 kg/m^3,
    2.9 kg: a side grasp at mu 0.45 needs 32 N) and fragile (limit 10 N, 0.12 kg)."""
    tmp = tmp_path_factory.mktemp("boxes")
    box = write_object(tmp, "box", box_parts(), ["body"])
    insts = [
        instance(box, 0, [0.45], [1400], [1e3]),
        instance(box, 1, [0.45], [12000], [1e3]),
        instance(box, 2, [0.8], [500], [10.0]),
    ]
    objects, table = tables([box], insts)
    return table, objects, tmp, sample_clouds(objects, tmp, 256, seed=3)


def test_force_aware_labels_add_the_heavy_and_the_fragile_and_leave_the_fixed_force_ones(boxes):
    fixed, fixed_rejects, _ = label_instances(*boxes, Gripper(), PARAMS, seed=3)
    grasps, rejects, force, summary = label_instances_force_aware(*boxes, Gripper(), PARAMS, seed=3)
    counts = ["n_solves", "solve_time_s", "label_time_s"]
    assert grasps.drop(counts).equals(fixed.drop(counts)) and rejects.equals(fixed_rejects)
    assert fixed.column("instance_id").to_pylist() == ["box:0"]  # 20 N holds only the ordinary box
    rows = {r["instance_id"]: r for r in force.to_pylist()}
    assert sorted(rows) == ["box:0", "box:1", "box:2"] and summary["n_force_only"] == 2
    ordinary, heavy, fragile = rows["box:0"], rows["box:1"], rows["box:2"]
    assert ordinary["n_at_grip"] == fixed.column("n_positive")[0].as_py()
    assert heavy["n_at_grip"] == 0 and fragile["n_at_grip"] == 0 and fragile["n_crushed_at_grip"] > 0
    for r in rows.values():
        lo, hi = np.array(r["pos_squeeze_min"]), np.array(r["pos_squeeze_max"])
        assert len(lo) == len(r["pos_p1"]) == min(30, r["n_admissible"]) and np.all(lo <= hi * (1 + 1e-5))
        assert np.all(hi <= 70.0)
        # the negatives: up to 30 of the candidates that hold at no squeeze, none of them a positive
        assert len(r["neg_p1"]) == len(r["neg_index"]) <= 30
        assert not {tuple(p) for p in r["neg_p1"]} & {tuple(p) for p in r["pos_p1"]}
    assert np.all(np.array(heavy["pos_squeeze_min"]) > 20.0)  # its 1 kN limit is not the question: the squeeze is
    assert np.all(np.array(fragile["pos_squeeze_max"]) < 20.0)  # crushed at the grip force, held below it
