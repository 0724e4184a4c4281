"""Language probes: labels from the instances, planted labels recovered, noise at chance, the sweep table."""

import numpy as np
import pandas as pd
from test_features_language import TEXTS, tiny_lm, tiny_lm_folder  # noqa: F401 (the fixtures)

from phygrasp.features import language_probe

PARTS = ["body", "handle", "lid", "cap", "blade"]


def synthetic(n=400, seed=0):
    """Instances with 2-3 named parts and random physics, and an instance split (3/4 train)."""
    rng = np.random.default_rng(seed)
    rows = []
    for k in range(n):
        m = rng.integers(2, 4)
        pref = rng.dirichlet(np.ones(m))
        rows.append(
            {
                "instance_id": f"obj-{k:04d}:0",
                "part_names": list(rng.choice(PARTS, m, replace=False)),
                "part_fragility": rng.integers(1, 6, m),
                "part_density": rng.choice([800.0, 2700.0, 7800.0, 19300.0], m),
                "has_preference": bool(rng.random() < 0.5),
                "part_preference": pref,
            }
        )
    instances = pd.DataFrame(rows)
    splits = pd.DataFrame(
        {"instance_id": instances.instance_id, "split": rng.choice(["train", "val", "test"], n, p=[0.6, 0.25, 0.15])}
    )
    return instances, splits


def test_labels_name_the_unique_extreme_part_and_skip_ties():
    instances = pd.DataFrame(
        {
            "instance_id": ["a", "b", "c"],
            "part_names": [["body", "stem"], ["head", "handle"], ["x", "y", "z"]],
            "part_fragility": [[2, 4], [3, 3], [5, 1, 1]],
            "part_density": [[2750.0, 4500.0], [7000.0, 700.0], [1.0, 1.0, 2.0]],
            "has_preference": [True, False, True],
            "part_preference": [[0.3, 0.7], [0.5, 0.5], [0.4, 0.4, 0.2]],
        }
    )
    labels = language_probe.probe_labels(instances).set_index("instance_id")
    assert labels.most_fragile.tolist() == ["body", None, None]
    assert labels.densest.tolist() == ["stem", "head", "z"]
    assert labels.preferred.tolist() == ["stem", None, None]


def test_probe_recovers_planted_labels_and_noise_stays_near_chance():
    instances, splits = synthetic()
    labels = language_probe.probe_labels(instances)
    onehot = np.concatenate(
        [(labels[t].to_numpy()[:, None] == np.array(PARTS)[None, :]) for t in language_probe.TARGETS], 1
    )
    rng = np.random.default_rng(1)
    planted = onehot + 0.1 * rng.standard_normal(onehot.shape)
    noise = rng.standard_normal((len(instances), 16))
    ids = instances.instance_id.tolist()
    good = language_probe.language_probes(dict(zip(ids, planted)), instances, splits, seed=0).set_index("target")
    bad = language_probe.language_probes(dict(zip(ids, noise)), instances, splits, seed=0).set_index("target")
    assert list(good.index) == list(language_probe.TARGETS)
    assert (good.accuracy > 0.95).all() and (good.chance < 0.5).all()
    assert (good.shuffled < good.chance + 0.15).all()
    assert (bad.accuracy < bad.chance + 0.15).all()
    held_out = splits.split == "val"
    assert good.loc["preferred", "n_val"] == int((held_out & instances.has_preference & labels.preferred.notna()).sum())
    # the test instances are neither fitted nor scored
    assert good.loc["densest", "n_train"] + good.loc["densest", "n_val"] == int(
        (~(splits.split == "test") & labels.densest.notna()).sum()
    )


def test_a_probe_without_validation_instances_scores_nan_not_an_error():
    instances, splits = synthetic(20)
    splits["split"] = "train"
    out = language_probe.language_probes({i: np.zeros(3) for i in instances.instance_id}, instances, splits, seed=0)
    assert (
        out[["accuracy", "chance", "shuffled"]].isna().all().all()
        and (out.n_val == 0).all()
        and (out.n_train > 0).all()
    )


def test_subset_is_half_validation_never_test_and_ignores_row_order():
    _, splits = synthetic(1000)
    ids = language_probe.probe_subset(splits, 200, seed=3)
    assert len(ids) == 200 and len(set(ids)) == len(ids)
    chosen = splits.set_index("instance_id").loc[ids, "split"]
    assert (chosen == "val").sum() == (chosen == "train").sum() == 100
    few_val = splits[(splits.split != "val") | splits.index.isin(splits.index[splits.split == "val"][:30])]
    chosen = few_val.set_index("instance_id").loc[language_probe.probe_subset(few_val, 200, seed=3), "split"]
    assert (chosen == "val").sum() == 30 and (chosen == "train").sum() == 170  # every val one, train fills up
    assert language_probe.probe_subset(splits.sample(frac=1.0, random_state=1), 200, seed=3) == ids
    assert language_probe.probe_subset(splits, 200, seed=4) != ids
    assert len(language_probe.probe_subset(splits, 10**6, seed=3)) == splits.split.isin(["train", "val"]).sum()


def test_sweep_table_and_markdown(tiny_lm):  # noqa: F811 (the imported fixture)
    model, tok = tiny_lm
    instances, splits = synthetic(80)
    texts = {i: TEXTS[k % len(TEXTS)] for k, i in enumerate(instances.instance_id)}
    pipeline = {i: np.ones(4) * k for k, i in enumerate(instances.instance_id)}
    table = language_probe.sweep_probes(
        texts, pipeline, instances, splits, model, tok, [1, 4], ["last"], (2, "mean"), 50, 8, 0
    )
    assert list(table.columns) == language_probe.COLUMNS
    sweep = table[table.feature == "sweep"]
    assert set(zip(sweep.layer, sweep.pooling)) == {(k, p) for k in (1, 2, 4) for p in ("mean", "last")}
    assert set(zip(sweep[sweep.configured].layer, sweep[sweep.configured].pooling)) == {(2, "mean")}
    assert (sweep.n_train + sweep.n_val <= 50).all()
    assert sweep.shuffled[~sweep.configured].isna().all()  # the control runs for the configured feature only
    assert table[table.feature == "pipeline"].n_train.max() > sweep.n_train.max()
    md = language_probe.probe_markdown(table)
    assert "| **layer 2, mean (configured)** |" in md and "| layer 4, last |" in md
    assert "| chance (majority class) |" in md and "| pipeline feature (all instances) |" in md
    assert md.count("\n|") == 2 + 6 + 4  # header, separator, 6 swept, 4 reference rows
