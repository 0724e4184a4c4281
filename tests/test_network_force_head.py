"""The force head (phygrasp.network.force_head): its split rule, that it learns a force the text
decides (a fragile and a heavy configuration of each object) and w/o Language cannot, determinism,
and predictions inside the hand's range."""

import numpy as np
import pyarrow as pa
import pytest
from safetensors.torch import load_file

from phygrasp.network import BridgeData, train_bridge
from phygrasp.network.force_head import CHECKPOINT, ForceData, force_splits, predict_forces, train_force_head
from phygrasp.network.synthetic import make_tables
from phygrasp.schemas import SPLITS

BRIDGE = {"epochs": 2, "batch_size": 4, "points_per_instance": 32, "pairs_per_instance": 8}
BRIDGE |= {"hidden": 64, "code": 32, "fused": 16, "local_width": 16, "embedding": 8}
HEAD = {"epochs": 40, "batch_size": 2, "pairs_per_instance": 8, "hidden": 64, "lr": 3e-3}
FRAGILE, HEAVY = (2.0, 8.0), (40.0, 70.0)  # N: configuration 0's interval, configuration 1's


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    t = make_tables(n_objects=8, configs=2, n_points=160, d_global=16, d_language=12, max_pairs=24, seed=4)
    data = BridgeData.from_tables(t["vision"], t["language"], t["grasps"], t["splits"], t["clouds"], t["neutral"])
    # both configurations of an object get configuration 0's positives, so only the text tells them apart
    first = {iid.split(":")[0]: k for k, iid in reversed(list(enumerate(data.instance_ids)))}
    source = [first[iid.split(":")[0]] for iid in data.instance_ids]
    pairs = [data.pos_pairs[data.pos_offsets[k] : data.pos_offsets[k + 1]] for k in source]
    offsets = np.r_[0, np.cumsum([len(p) for p in pairs])].astype(np.int64)
    split = np.where(data.split == "test", "val", data.split)
    data = BridgeData(**{**data.__dict__, "split": split, "pos_pairs": np.concatenate(pairs), "pos_offsets": offsets})
    owner = np.repeat(np.arange(len(data.instance_ids)), np.diff(data.pos_offsets))
    heavy = np.array([iid.endswith(":1") for iid in data.instance_ids])[owner]
    s_min, end = np.where(heavy, HEAVY[0], FRAGILE[0]), np.where(heavy, HEAVY[1], FRAGILE[1])
    models = {}
    for variant in ("full", "no_language"):
        models[variant] = tmp_path_factory.mktemp(variant)
        train_bridge(variant, data, BRIDGE, seed=0, out_dir=models[variant], device="cpu")
    return ForceData(data, s_min, end), heavy, models, tmp_path_factory


def test_the_text_decides_the_force_and_without_it_the_head_cannot(setup):
    data, heavy, models, tmp = setup
    rates = {}
    for variant, model in models.items():
        metrics = train_force_head(model, data, HEAD, 1.2, seed=0, out_dir=tmp.mktemp(f"{variant}-head"), device="cpu")
        rates[variant] = metrics["val_appropriate"]
    assert rates["full"] >= 0.8  # both configurations' forces, told apart by the text alone
    assert rates["no_language"] <= 0.6  # one force for both: right for one configuration at best


def test_same_seed_same_head_and_forces_inside_the_hand(setup):
    data, heavy, models, tmp = setup
    short = {**HEAD, "epochs": 3}
    a, b = tmp.mktemp("a"), tmp.mktemp("b")
    train_force_head(models["full"], data, short, 1.2, seed=1, out_dir=a, device="cpu")
    train_force_head(models["full"], data, short, 1.2, seed=1, out_dir=b, device="cpu")
    wa, wb = load_file(str(a / CHECKPOINT)), load_file(str(b / CHECKPOINT))
    assert wa.keys() == wb.keys() and all(np.array_equal(wa[k].numpy(), wb[k].numpy()) for k in wa)
    b_data = data.bridge
    index = np.repeat(np.arange(len(b_data.instance_ids)), np.diff(b_data.pos_offsets))
    forces = predict_forces(models["full"], a, b_data, index, *b_data.pos_pairs.T, max_force=5.0, device="cpu")
    assert forces.shape == index.shape and np.all((forces > 0) & (forces <= 5.0))  # capped at the hand's max
    with pytest.raises(ValueError, match="no_language"):
        predict_forces(models["no_language"], a, b_data, index[:2], *b_data.pos_pairs[:2].T, 70.0, device="cpu")


def test_an_instance_20_n_cannot_hold_takes_its_objects_split():
    splits = pa.Table.from_pydict(
        {
            "instance_id": ["a:0", "a:1", "b:0", "c:0", "c:1", "d:0"],
            "object_id": ["a", "a", "b", "c", "c", "d"],
            "split": ["train", "train", "val", "train", "val", "test_spare"],
            "hard": [False, False, True, False, False, False],
        }
        | {name: [None] * 6 for name in SPLITS.names if name.startswith("judge_")},
        schema=SPLITS,
    )
    force = pa.table({"instance_id": ["a:1", "a:9", "b:0", "b:9", "c:9", "d:9", "e:9"], "object_id": list("aabbcde")})
    rows = {r["instance_id"]: (r["split"], r["hard"]) for r in force_splits(splits, force).to_pylist()}
    assert rows == {
        "a:1": ("train", False),
        "a:9": ("train", False),  # force-only: its object's
        "b:0": ("val", True),  # in SPLITS: its own
        "b:9": ("val", False),
        "c:9": ("unused", False),  # its object's instances disagree (an instance split)
        "d:9": ("test", False),  # the spare is the test set's
        "e:9": ("unused", False),  # no instance of its object in SPLITS
    }
