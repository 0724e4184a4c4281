"""BridgeData: joining the stage tables, and batch sampling."""

import numpy as np
import pytest

from phygrasp.network.data import BridgeData, sample_batch
from phygrasp.network.synthetic import make_tables


@pytest.fixture(scope="module")
def tables():
    return make_tables(n_objects=5, configs=2, n_points=128, d_global=12, d_language=20, max_pairs=10, seed=3)


def _data(t, **kw):
    return BridgeData.from_tables(t["vision"], t["language"], t["grasps"], t["splits"], t["clouds"], t["neutral"], **kw)


def test_tables_are_aligned_and_sizes_read_from_data(tables):
    d = _data(tables)
    assert d.dims == {"d_language": 20, "d_global": 12, "d_local": 64}
    assert d.instance_ids == sorted(tables["grasps"].column("instance_id").to_pylist())
    grasps = {r["instance_id"]: r for r in tables["grasps"].to_pylist()}
    clouds = {r["object_id"]: r for r in tables["clouds"].to_pylist()}
    for k, iid in enumerate(d.instance_ids):
        row = grasps[iid]
        assert d.object_ids[d.instance_object[k]] == row["object_id"]
        np.testing.assert_allclose(d.affordance[k], row["affordance"], rtol=1e-6)
        np.testing.assert_array_equal(
            d.pos_pairs[d.pos_offsets[k] : d.pos_offsets[k + 1]], np.array(row["pos_index"]).reshape(-1, 2)
        )
        np.testing.assert_array_equal(
            d.neg_pairs[d.neg_offsets[k] : d.neg_offsets[k + 1]], np.array(row["neg_index"]).reshape(-1, 2)
        )
        np.testing.assert_allclose(d.xyz[d.instance_object[k]], clouds[row["object_id"]]["xyz"], rtol=1e-6)
    assert set(d.split) == {"train", "val", "test"}


def test_instances_without_language_or_features_are_dropped(tables):
    language = tables["language"].slice(1)  # drop the first instance's language row
    vision = tables["vision"].slice(0, 4)  # and the last object's features
    d = BridgeData.from_tables(vision, language, tables["grasps"], tables["splits"], tables["clouds"])
    assert d.dropped == {"no_language": 1, "no_object_features": 2}
    assert len(d.instance_ids) == tables["grasps"].num_rows - 3


def test_no_language_uses_the_neutral_feature(tables):
    d = _data(tables)
    lang = d.language_for("no_language")
    assert np.all(lang == tables["neutral"][None, :])
    assert np.array_equal(d.language_for("full"), d.language)
    without = BridgeData.from_tables(
        tables["vision"], tables["language"], tables["grasps"], tables["splits"], tables["clouds"]
    )
    with pytest.raises(ValueError, match="neutral"):
        without.language_for("no_language")
    # no instance at all (a challenge set that keeps no twin): no rows, the neutral feature's width
    empty = _data({**tables, "language": tables["language"].slice(0, 0)})
    assert empty.language_for("no_language").shape == (0, len(tables["neutral"]))


def test_sample_batch_draws_labelled_pairs_and_masks_missing_negatives(tables):
    d = _data(tables)
    cut = d.neg_offsets[1]  # instance 0 loses its negatives
    d.neg_pairs, d.neg_offsets = d.neg_pairs[cut:], np.r_[0, d.neg_offsets[1:] - cut]
    batch = np.array([0, 1, 2])
    q, k = 7, 11
    s = sample_batch(d, batch, np.random.default_rng(0), k, q)
    assert s["points"].shape == (3, k + 4 * q) and s["pair_weight"].shape == (3, 2 * q)
    assert np.all(s["pair_weight"][0, q:] == 0) and np.all(s["pair_weight"][1:] == 1)
    for row, inst in enumerate(batch):
        pos = {tuple(p) for p in d.pos_pairs[d.pos_offsets[inst] : d.pos_offsets[inst + 1]]}
        first, second = s["points"][row, k : k + q], s["points"][row, k + q : k + 2 * q]
        for a, b in zip(first, second):
            assert (a, b) in pos or (b, a) in pos
        if inst > 0:
            neg = {tuple(p) for p in d.neg_pairs[d.neg_offsets[inst] : d.neg_offsets[inst + 1]]}
            for a, b in zip(s["points"][row, k + 2 * q : k + 3 * q], s["points"][row, k + 3 * q :]):
                assert (a, b) in neg or (b, a) in neg
    swapped = [
        (a, b) not in {tuple(p) for p in d.pos_pairs[d.pos_offsets[1] : d.pos_offsets[2]]}
        for a, b in zip(s["points"][1, k : k + q], s["points"][1, k + q : k + 2 * q])
    ]
    assert 0 < sum(swapped) < q  # both finger orders occur
