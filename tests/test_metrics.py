"""Affordance metrics on hand-computed cases."""

import numpy as np
import pandas as pd
import pytest

from phygrasp.metrics import affordance_metrics, affordance_metrics_batch, auc_judd, kld, sim, summarise


def test_identical_maps_kld_zero_sim_one():
    g = np.array([0.0, 0.2, 1.0, 0.6, 0.1])
    m = affordance_metrics(g, g)
    assert m["kld"] == pytest.approx(0.0, abs=1e-9)
    assert m["sim"] == pytest.approx(1.0)


def test_scale_of_prediction_does_not_matter_but_clipping_does():
    g = np.array([0.0, 0.5, 1.0, 0.25])
    assert sim(0.5 * g, g) == pytest.approx(1.0)
    # values above 1 are clipped before normalising: [0, 1, 1, 0.5] is not g's shape
    assert sim(2.0 * g, g) < 1.0


def test_disjoint_maps_sim_zero_and_large_kld():
    g = np.array([1.0, 1.0, 0.0, 0.0])
    p = np.array([0.0, 0.0, 1.0, 1.0])
    assert sim(p, g) == pytest.approx(0.0)
    # each g mass 0.5 sees p = 0: 0.5 * log(0.5 / 1e-12) twice
    assert kld(p, g) == pytest.approx(np.log(0.5 / 1e-12), rel=1e-6)


def test_hand_computed_sim_and_kld():
    g = np.array([0.0, 1.0, 1.0, 2.0]) / 2.0  # -> [0, .25, .25, .5] after normalising
    p = np.array([1.0, 1.0, 1.0, 1.0])  # -> uniform .25
    assert sim(p, g) == pytest.approx(0.25 + 0.25 + 0.25)
    assert kld(p, g) == pytest.approx(0.5 * np.log(2.0), rel=1e-6)


def test_auc_judd_perfect_constant_and_reversed():
    rng = np.random.default_rng(0)
    gt = rng.random(500)
    assert auc_judd(gt, gt) > 0.99
    k = int((gt > 0.5).sum())
    assert auc_judd(np.full(500, 0.3), gt) == pytest.approx(0.5 + 1 / (2 * (k + 1)))  # MIT's jitter average
    assert auc_judd(1.0 - gt, gt) < 0.01


def test_auc_judd_hand_computed():
    # fixations at 0 (pred .9) and 1 (pred .2); others pred .5, .1
    gt = np.array([1.0, 0.8, 0.0, 0.0])
    pred = np.array([0.9, 0.2, 0.5, 0.1])
    # thresholds .9: tp .5 fp 0; .2: tp 1, fp .5 -> area .5*.75 + .5*1 = 0.875
    assert auc_judd(pred, gt) == pytest.approx(0.875)


def mit_auc_judd_jittered(pred, gt, rng):
    """MIT's AUC-Judd loop (saliency + rand / 1e7, thresholds at the sorted fixation values)."""
    s = np.clip(pred, 0, 1) + rng.random(len(pred)) / 1e7
    fix = gt > 0.5
    thresholds = np.sort(s[fix])[::-1]
    k, n = len(thresholds), len(s)
    tp, fp = np.zeros(k + 2), np.zeros(k + 2)
    tp[-1] = fp[-1] = 1.0
    for i, t in enumerate(thresholds, 1):
        tp[i] = i / k
        fp[i] = ((s >= t).sum() - i) / (n - k)
    return float(np.sum(np.diff(fp) * (tp[1:] + tp[:-1]) / 2))


def test_auc_judd_is_the_jitter_average_on_tied_maps():
    rng = np.random.default_rng(1)
    gt = rng.random(60)
    # a VGN-like sparse map: half the points (fixations among them) exactly 0, the rest coarse levels
    pred = np.where(rng.random(60) < 0.5, 0.0, rng.integers(1, 4, 60) / 4)
    jittered = np.mean([mit_auc_judd_jittered(pred, gt, rng) for _ in range(4000)])
    assert auc_judd(pred, gt) == pytest.approx(jittered, abs=2e-3)
    # on a map without ties the jitter changes nothing
    smooth = rng.random(60)
    assert auc_judd(smooth, gt) == pytest.approx(mit_auc_judd_jittered(smooth, gt, rng), abs=1e-9)


def test_auc_judd_undefined_without_fixations():
    assert np.isnan(auc_judd(np.ones(4), np.full(4, 0.2)))


def test_batch_matches_single_and_summary_sets():
    rng = np.random.default_rng(1)
    gt, pred = rng.random((3, 64)), rng.random((3, 64))
    batch = affordance_metrics_batch(pred, gt)
    for k in range(3):
        single = affordance_metrics(pred[k], gt[k])
        for name in ("kld", "sim", "auc_judd"):
            assert batch[name][k] == pytest.approx(single[name])
    frame = pd.DataFrame(
        {
            "method": "m",
            "instance_id": ["a", "b", "c"],
            "kld": [1.0, 2.0, 3.0],
            "sim": [0.1, 0.2, 0.3],
            "auc_judd": [0.5, 0.6, np.nan],
        }
    )
    table = summarise(frame, hard_ids=["c", "b"]).set_index("set")
    assert table.loc["test", "n"] == 3 and table.loc["test", "kld"] == pytest.approx(2.0)
    assert table.loc["hard", "n"] == 2 and table.loc["hard", "kld"] == pytest.approx(2.5)
    assert table.loc["hard", "auc_judd"] == pytest.approx(0.6)


def test_scored_maps_joins_on_instance_id():
    import pyarrow as pa

    from phygrasp.metrics import scored_maps

    gt = pa.table({"instance_id": ["a", "b"], "affordance": [[0.0, 1.0, 0.2], [1.0, 0.0, 0.0]]})
    pred = pa.table({"instance_id": ["b", "a"], "affordance": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.2]]})
    frame = scored_maps("net", pred, gt)
    assert list(frame["instance_id"]) == ["b", "a"] and np.allclose(frame["sim"], 1.0)
    with pytest.raises(KeyError):
        scored_maps("net", pa.table({"instance_id": ["z"], "affordance": [[1.0, 0.0, 0.0]]}), gt)


def test_zero_maps_become_uniform():
    g = np.array([0.0, 1.0, 1.0, 2.0])  # -> [0, .25, .25, .5]
    zero = np.zeros(4)
    # a zero prediction is uniform .25: SIM = .25 * 3, KLD = .5 log(.5 / .25)
    assert sim(zero, g) == pytest.approx(0.75)
    assert kld(zero, g) == pytest.approx(0.5 * np.log(2.0), rel=1e-6)
    # a zero ground truth is uniform too: against the one-hot [1, 0, 0, 0], SIM = .25 and
    # KLD = .25 log(.25 / 1) + 3 * .25 log(.25 / 1e-12)
    one_hot = np.array([1.0, 0.0, 0.0, 0.0])
    assert sim(one_hot, zero) == pytest.approx(0.25)
    assert kld(one_hot, zero) == pytest.approx(0.25 * np.log(0.25) + 0.75 * np.log(0.25e12), rel=1e-9)
    # both zero: identical uniform maps
    assert sim(zero, zero) == pytest.approx(1.0) and kld(zero, zero) == pytest.approx(0.0, abs=1e-9)
    # a batch with a zero row scores that row alone
    batch = affordance_metrics_batch(np.stack([zero, g / 2]), np.stack([g, g]))
    assert batch["sim"] == pytest.approx([0.75, 1.0])


def test_kld_epsilon_keeps_zeros_finite_and_clipping_applies_to_both_maps():
    # g = 0 where p > 0 adds 0 * log(eps) = 0; g = 1 where p = 0 adds log(1 / 1e-12 + 1e-12)
    assert kld(np.array([1.0, 0.0]), np.array([0.0, 1.0])) == pytest.approx(np.log(1e12), rel=1e-9)
    half = np.array([0.5, 0.5, 0.0])
    assert np.isfinite(kld(half, np.array([1.0, 0.0, 0.0])))
    assert kld(half, np.array([1.0, 0.0, 0.0])) == pytest.approx(np.log(2.0), rel=1e-9)  # 1 * log(1 / .5)
    # negative values are clipped to 0 in both maps, prediction values above 1 to 1
    assert sim(np.array([-1.0, 1.0, 3.0]), np.array([-2.0, 1.0, 1.0])) == pytest.approx(1.0)
    # [0, .5, 3] -> [0, .5, 1] -> [0, 1/3, 2/3] against [0, .5, .5]: 1/3 + 1/2
    assert sim(np.array([0.0, 0.5, 3.0]), np.array([0.0, 1.0, 1.0])) == pytest.approx(5 / 6)


def test_auc_judd_all_tied_maps():
    # a constant map with K fixations scores 0.5 + 1 / (2 (K + 1)): K = 1 -> .75, K = 2 -> 2 / 3
    assert auc_judd(np.full(4, 0.3), np.array([1.0, 0.0, 0.0, 0.0])) == pytest.approx(0.75)
    assert auc_judd(np.zeros(4), np.array([1.0, 1.0, 0.0, 0.0])) == pytest.approx(2 / 3)
    # values above 1 clip to 1, so [1, 2] is a tie: .75, not the 0.5 of the unclipped order
    assert auc_judd(np.array([1.0, 2.0]), np.array([1.0, 0.0])) == pytest.approx(0.75)
    # the fixation tied with one other point, a third below both: (.75 + 1) / 2
    assert auc_judd(np.array([0.5, 0.5, 0.1]), np.array([1.0, 0.0, 0.0])) == pytest.approx(0.875)
    # two fixations tied with each other above every other point: 1
    assert auc_judd(np.array([0.8, 0.8, 0.1, 0.2]), np.array([1.0, 1.0, 0.0, 0.0])) == pytest.approx(1.0)


def test_auc_judd_single_fixation_and_degenerate_maps():
    # one fixation at .6 with one of the four others above it: fp = 1/4, area 1 - 1/8
    gt = np.array([0.0, 1.0, 0.0, 0.0, 0.0])
    assert auc_judd(np.array([0.1, 0.6, 0.9, 0.3, 0.2]), gt) == pytest.approx(0.875)
    assert auc_judd(np.array([0.1, 0.95, 0.9, 0.3, 0.2]), gt) == pytest.approx(1.0)
    assert auc_judd(np.array([0.1, 0.05, 0.9, 0.3, 0.2]), gt) == pytest.approx(0.5)  # last: (0, 0) -> (1, 1)
    # a fixation is gt > 0.5 strictly: all 0.5 has none, all 1 has no other points -> nan either way
    assert np.isnan(auc_judd(np.ones(4), np.full(4, 0.5)))
    assert np.isnan(auc_judd(np.ones(4), np.ones(4)))
    assert np.isnan(affordance_metrics_batch(np.ones((2, 3)), np.zeros((2, 3)))["auc_judd"]).all()


def test_summary_of_a_set_without_hard_instances_and_all_nan_auc():
    frame = pd.DataFrame(
        {"method": ["m", "m"], "instance_id": ["a", "b"], "kld": [1.0, 3.0], "sim": [0.2, 0.4], "auc_judd": np.nan}
    )
    table = summarise(frame, hard_ids=["z"])  # a hard id not among the instances
    assert table["set"].tolist() == ["test"] and table.loc[0, "n"] == 2
    assert table.loc[0, "sim"] == pytest.approx(0.3) and np.isnan(table.loc[0, "auc_judd"])
