"""Training: learning on a handful of instances, determinism, checkpoints, kill-and-resume."""

import json

import numpy as np
import pytest
from safetensors.torch import load_file

from phygrasp.network import BridgeData, train_bridge
from phygrasp.network import checkpoint as ckpt
from phygrasp.network.data import DeviceInputs
from phygrasp.network.inference import load_model, pick_device, predict_points
from phygrasp.network.losses import AutomaticWeightedLoss
from phygrasp.network.synthetic import make_tables
from phygrasp.network.train import evaluate, resolve_cfg

SMALL = {
    "epochs": 3,
    "batch_size": 4,
    "points_per_instance": 32,
    "pairs_per_instance": 8,
    "hidden": 64,
    "code": 32,
    "fused": 16,
    "local_width": 16,
    "embedding": 8,
}


@pytest.fixture(scope="module")
def data():
    t = make_tables(n_objects=6, configs=2, n_points=192, d_global=16, d_language=12, max_pairs=24, seed=1)
    return BridgeData.from_tables(t["vision"], t["language"], t["grasps"], t["splits"], t["clouds"], t["neutral"])


def _weights(path):
    return load_file(str(path))


def _same(a, b):
    return a.keys() == b.keys() and all(np.array_equal(a[k].numpy(), b[k].numpy()) for k in a)


def test_overfits_a_handful_of_instances(tmp_path, data):
    data_all_train = BridgeData(**{**data.__dict__, "split": np.where(np.arange(len(data.split)) < 8, "train", "val")})
    cfg = {"epochs": 60, "batch_size": 8, "points_per_instance": 64, "pairs_per_instance": 16, "lr": 3e-3}
    metrics = train_bridge("full", data_all_train, cfg, seed=0, out_dir=tmp_path, device="cpu")
    history = json.loads((tmp_path / "last.json").read_text())["history"]
    first, last = history[0]["train"], history[-1]["train"]
    assert last["L_match"] < 0.3 * first["L_match"]
    assert last["L_emb"] < 0.3 * first["L_emb"]
    assert last["L_g"] < 0.5 * first["L_g"]
    model, _ = load_model(tmp_path, "last")
    inputs = DeviceInputs(data_all_train, "full", pick_device("cpu"))
    awl = AutomaticWeightedLoss(3)
    train = evaluate(model, awl, inputs, data_all_train, data_all_train.indices("train"), 0, resolve_cfg(cfg))
    assert train["pair_auc"] > 0.95  # positive pairs ranked above negatives of the same instance
    assert metrics["epochs"] == 60 and 0 <= metrics["best_epoch"] < 60


def test_same_seed_same_weights_other_seed_differs(tmp_path, data):
    for name, seed in (("a", 5), ("b", 5), ("c", 6)):
        train_bridge("full", data, SMALL, seed=seed, out_dir=tmp_path / name, device="cpu")
    a, b, c = (_weights(tmp_path / n / "last.safetensors") for n in "abc")
    assert _same(a, b)
    assert not _same(a, c)


def test_killed_run_resumes_to_the_uninterrupted_result(tmp_path, data):
    cfg = {**SMALL, "epochs": 4}
    straight = train_bridge("no_global", data, cfg, seed=2, out_dir=tmp_path / "straight", device="cpu")

    class Killed(Exception):
        pass

    def kill_at_epoch_2(key, value, step):
        if step == 2:
            raise Killed

    with pytest.raises(Killed):
        train_bridge(
            "no_global", data, cfg, seed=2, out_dir=tmp_path / "resumed", log_metric=kill_at_epoch_2, device="cpu"
        )
    assert ckpt.read_meta(tmp_path / "resumed" / "last.safetensors")["epoch"] == 1  # the previous checkpoint survived
    load_model(tmp_path / "resumed", "best")
    logged = []
    resumed = train_bridge(
        "no_global",
        data,
        cfg,
        seed=2,
        out_dir=tmp_path / "resumed",
        log_metric=lambda k, v, s: logged.append(s),
        device="cpu",
    )
    assert min(logged) == 2  # continued from the saved epoch
    assert _same(
        _weights(tmp_path / "straight" / "last.safetensors"), _weights(tmp_path / "resumed" / "last.safetensors")
    )
    assert _same(
        _weights(tmp_path / "straight" / "best.safetensors"), _weights(tmp_path / "resumed" / "best.safetensors")
    )
    assert resumed["val_loss"] == straight["val_loss"] and resumed["epochs"] == 4


def test_changed_config_or_corrupt_checkpoint_restarts_cleanly(tmp_path, data):
    train_bridge("full", data, SMALL, seed=0, out_dir=tmp_path, device="cpu")
    logged = []
    train_bridge(
        "full",
        data,
        {**SMALL, "lr": 5e-4},
        seed=0,
        out_dir=tmp_path,
        log_metric=lambda k, v, s: logged.append(s),
        device="cpu",
    )
    assert min(logged) == 0 and ckpt.read_meta(tmp_path / "last.safetensors")["config"]["lr"] == 5e-4
    (tmp_path / "last.safetensors").write_bytes(b"\x00garbage")
    logged.clear()
    train_bridge(
        "full", data, SMALL, seed=0, out_dir=tmp_path, log_metric=lambda k, v, s: logged.append(s), device="cpu"
    )
    assert min(logged) == 0 and ckpt.read_meta(tmp_path / "last.safetensors")["epoch"] == SMALL["epochs"] - 1


def test_interrupted_checkpoint_write_keeps_the_previous_file(tmp_path, monkeypatch):
    import torch

    path = tmp_path / "last.safetensors"
    ckpt.save_checkpoint(path, {"w": torch.ones(3)}, {"epoch": 0})

    def torn_write(tensors, filename, metadata=None):
        with open(filename, "wb") as f:
            f.write(b"partial")
        raise KeyboardInterrupt

    monkeypatch.setattr(ckpt, "save_file", torn_write)
    with pytest.raises(KeyboardInterrupt):
        ckpt.save_checkpoint(path, {"w": torch.zeros(3)}, {"epoch": 1})
    tensors, meta = ckpt.load_checkpoint(path)
    assert meta["epoch"] == 0 and torch.equal(tensors["w"], torch.ones(3))


def test_no_language_variant_needs_and_uses_the_neutral_feature(tmp_path, data):
    without = BridgeData(**{**data.__dict__, "neutral": None})
    with pytest.raises(ValueError, match="neutral"):
        train_bridge("no_language", without, SMALL, seed=0, out_dir=tmp_path / "x", device="cpu")
    metrics = train_bridge("no_language", data, {**SMALL, "epochs": 1}, seed=0, out_dir=tmp_path / "y", device="cpu")
    assert np.isfinite(metrics["val_loss"]) and np.isfinite(metrics["val_sim"])


def test_language_carries_the_part_preference(tmp_path):
    """In the synthetic data only the language says which part is preferred: the full model puts
    its top-1 anchor on that part, the neutral-sentence ablation cannot beat chance by much."""
    from phygrasp.network import predict_pairs

    t = make_tables(
        n_objects=12,
        configs=4,
        n_points=192,
        d_global=16,
        d_language=12,
        max_pairs=24,
        seed=7,
        val_fraction=0.17,
        test_fraction=0.34,
    )
    d = BridgeData.from_tables(t["vision"], t["language"], t["grasps"], t["splits"], t["clouds"], t["neutral"])
    parts = {r["object_id"]: np.array(r["part_index"]) for r in t["clouds"].to_pylist()}
    cfg = {**SMALL, "epochs": 25, "batch_size": 8, "lr": 3e-3}
    hit = {}
    for variant in ("full", "no_language"):
        train_bridge(variant, d, cfg, seed=0, out_dir=tmp_path / variant, device="cpu")
        top1 = (
            predict_pairs(tmp_path / variant, d, "test", {"min_distance": 0.005}, device="cpu")[0]
            .to_pandas()
            .query("rank == 0")
        )
        hit[variant] = np.mean(
            [
                parts[iid.split(":")[0]][i] == int(iid.split(":")[1]) % 2
                for iid, i in zip(top1["instance_id"], top1["i"])
            ]
        )
    assert hit["full"] >= 0.9 and hit["no_language"] <= 0.75, hit


def test_negatives_can_be_selected_by_reason(data):
    from phygrasp.schemas import GRASP_REASONS

    # relabel alternate negatives as pad collisions, then keep only those
    reason = np.where(
        np.arange(len(data.neg_reason)) % 2 == 0, GRASP_REASONS.index("pad_collision"), data.neg_reason
    ).astype(np.int16)
    mixed = BridgeData(**{**data.__dict__, "neg_reason": reason})
    only = mixed.with_negatives(["pad_collision"])
    assert only.neg_offsets[-1] == len(only.neg_pairs) == int((reason == GRASP_REASONS.index("pad_collision")).sum())
    for k in range(len(data.instance_ids)):
        start = mixed.neg_offsets[k]
        mine = mixed.neg_pairs[start : mixed.neg_offsets[k + 1]][(np.arange(start, mixed.neg_offsets[k + 1]) % 2) == 0]
        np.testing.assert_array_equal(only.neg_pairs[only.neg_offsets[k] : only.neg_offsets[k + 1]], mine)
    assert mixed.with_negatives(None) is mixed
    with pytest.raises(ValueError, match="unknown negative reasons"):
        mixed.with_negatives(["slipped"])


def test_pair_auc_by_group_is_one_half_for_negatives_that_copy_the_positives(tmp_path, data):
    from phygrasp.grasps.labels import NEGATIVE_GROUPS
    from phygrasp.network.train import pair_auc_by_group
    from phygrasp.schemas import GRASP_REASONS

    train_bridge("full", data, SMALL, seed=0, out_dir=tmp_path, device="cpu")
    model, _ = load_model(tmp_path, "best", "cpu")
    # every instance's negatives: its real ones (force_infeasible) plus copies of its positives, reversed
    # (too_wide): a copy scores exactly as its positive, so its group's AUC is 1/2 whatever the model
    pairs, reasons, offsets = [], [], [0]
    for k in range(len(data.instance_ids)):
        neg = data.neg_pairs[data.neg_offsets[k] : data.neg_offsets[k + 1]]
        pos = data.pos_pairs[data.pos_offsets[k] : data.pos_offsets[k + 1]][:, ::-1]
        pairs += [neg, pos]
        reasons += [
            np.full(len(neg), GRASP_REASONS.index("force_infeasible")),
            np.full(len(pos), GRASP_REASONS.index("too_wide")),
        ]
        offsets.append(offsets[-1] + len(neg) + len(pos))
    copied = BridgeData(
        **{
            **data.__dict__,
            "neg_pairs": np.concatenate(pairs),
            "neg_reason": np.concatenate(reasons).astype(np.int16),
            "neg_offsets": np.array(offsets, np.int64),
        }
    )
    inputs = DeviceInputs(copied, "full", pick_device("cpu"))
    auc = pair_auc_by_group(model, copied, predict_points(model, inputs, copied.indices("val"), 4))
    assert set(auc) == {"all", *NEGATIVE_GROUPS}
    assert auc["too_wide"] == pytest.approx(0.5)
    assert np.isnan(auc["pad_collision"]) and 0.0 <= auc["force"] <= 1.0
    assert min(auc["force"], 0.5) <= auc["all"] <= max(auc["force"], 0.5)
