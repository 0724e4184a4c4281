"""PointNeXt-S through openpoints on CPU: shapes, pretraining, extraction, checkpoints, probes."""

import copy
import json

import numpy as np
import pyarrow as pa
import pytest
import torch
from vision_checkpoints import official_checkpoints

from phygrasp.features import probe, vision
from phygrasp.features._openpoints import AttrDict
from phygrasp.features.toyshapes import make_objects
from phygrasp.objects.partnet import Y_UP_TO_Z_UP
from phygrasp.rng import rng_for


def _small(model_cfg, width=16):
    cfg = copy.deepcopy(model_cfg)
    cfg["encoder_args"]["width"] = width
    return cfg


SMALL = {
    "seg_width": 16,
    "cls_width": 16,
    "points_per_pass": 128,
    "epochs": 6,
    "batch_size": 6,
    "lr": 3e-3,
    "threads": 2,
}


@pytest.fixture(scope="module")
def toy():
    return make_objects(4, seed=0, n_points=256)


@pytest.fixture(scope="module")
def trained(toy, tmp_path_factory):
    clouds, labels = toy
    out = tmp_path_factory.mktemp("vision")
    curve = []
    metrics = vision.pretrain_vision(
        clouds, labels, SMALL, seed=3, out_dir=out, log_metric=lambda k, v, s: curve.append((k, v, s))
    )
    return out, metrics, curve


def test_default_models_forward_on_cpu_with_paper_sizes():
    torch.manual_seed(0)
    seg = vision.build_model(vision.SEG_MODEL, 8).eval()
    cls = vision.build_model(vision.CLS_MODEL, 4).eval()
    xyz = np.random.default_rng(0).normal(size=(2, 512, 3)).astype(np.float32)
    normals = xyz / np.linalg.norm(xyz, axis=-1, keepdims=True)
    pos, seg_x, cls_x = vision.model_inputs(xyz, normals, "z")
    assert seg_x.shape == (2, 7, 512) and cls_x.shape == (2, 3, 512)
    with torch.no_grad():
        assert vision.local_features(seg, pos, seg_x).shape == (2, 64, 512)
        assert vision.global_features(cls, pos, cls_x).shape == (2, 1024)
        assert seg(AttrDict(pos=pos, x=seg_x)).shape == (2, 8, 512)
        assert cls(AttrDict(pos=pos, x=cls_x)).shape == (2, 4)


def test_inputs_are_normalised_with_height():
    xyz = np.random.default_rng(1).uniform(0, 0.2, size=(3, 100, 3)).astype(np.float32) + 5.0
    pos, seg_x, _ = vision.model_inputs(xyz, np.zeros_like(xyz), "z")
    np.testing.assert_allclose(pos.mean(1).numpy(), 0, atol=1e-5)
    np.testing.assert_allclose(pos.norm(dim=-1).amax(1).numpy(), 1, atol=1e-5)
    height = seg_x[:, 6].numpy()
    np.testing.assert_allclose(height.min(1), 0, atol=1e-6)
    np.testing.assert_allclose(height, pos[..., 2].numpy() - pos[..., 2].numpy().min(1, keepdims=True), atol=1e-6)


def test_y_up_inputs_are_the_z_up_cloud_rotated_back_by_the_reader():
    """``input_up_axis: y`` (official checkpoints): a z-up cloud reaches the network as the y-up
    cloud the PartNet reader rotated it from, normals included, with the height taken from y."""
    rng = np.random.default_rng(2)
    xyz = rng.uniform(-0.1, 0.1, size=(2, 200, 3)).astype(np.float32) * [1.0, 2.0, 3.0] + [0.0, 0.0, 5.0]
    normals = rng.normal(size=xyz.shape).astype(np.float32)
    normals /= np.linalg.norm(normals, axis=-1, keepdims=True)
    y_up, y_up_normals = xyz @ Y_UP_TO_Z_UP, normals @ Y_UP_TO_Z_UP  # rows: v_yup = R^T v_zup, the reader's inverse
    np.testing.assert_allclose(y_up @ Y_UP_TO_Z_UP.T, xyz, atol=1e-6)  # the reader maps it back to our cloud
    pos, seg_x, cls_x = vision.model_inputs(xyz, normals, "y")
    ref_pos, ref_seg_x, ref_cls_x = vision.model_inputs(y_up, y_up_normals, "z")
    np.testing.assert_allclose(pos.numpy(), ref_pos.numpy(), atol=1e-6)
    np.testing.assert_allclose(cls_x.numpy(), ref_cls_x.numpy(), atol=1e-6)
    np.testing.assert_allclose(seg_x[:, :6].numpy(), ref_seg_x[:, :6].numpy(), atol=1e-6)  # xyz and normals
    y = pos[..., 1].numpy()
    np.testing.assert_allclose(seg_x[:, 6].numpy(), y - y.min(1, keepdims=True), atol=1e-6)
    # our up (+z) is the network's up (+y): the height is the same as z-up inputs', the frame is not
    _, z_seg_x, _ = vision.model_inputs(xyz, normals, "z")
    np.testing.assert_allclose(seg_x[:, 6].numpy(), z_seg_x[:, 6].numpy(), atol=1e-6)
    up = vision.model_inputs(xyz, np.broadcast_to(np.float32([0, 0, 1]), xyz.shape), "y")[1][:, 3:6].numpy()
    np.testing.assert_allclose(
        up, np.broadcast_to(np.float32([[0], [1], [0]]), up.shape), atol=1e-7
    )  # a +z normal becomes +y
    with pytest.raises(ValueError, match="input_up_axis 'x'"):
        vision.resolve_cfg({"input_up_axis": "x"})


def test_pretraining_drives_losses_down_and_writes_safetensors(trained):
    out, metrics, curve = trained
    assert metrics["n_train"] == 12 and metrics["n_test"] == 4 and metrics["n_part_labels"] == 8
    for kind in ("seg", "cls"):
        losses = [v for k, v, _ in curve if k == f"pretrain_{kind}_loss"]
        assert len(losses) == SMALL["epochs"]
        assert losses[-1] < 0.8 * losses[0], (kind, losses)
    # held-out objects: 4 categories (chance 0.25; 1.0 measured with seeds 3, 4, 5) and two parts per
    # category (0.65 measured with this seed; one part everywhere scores at most 0.5, a coin flip ~1/3)
    assert metrics["cls_accuracy"] >= 0.75 and metrics["seg_cat_miou"] >= 0.55, metrics
    assert (out / "seg.safetensors").exists() and (out / "cls.safetensors").exists()
    meta = json.loads((out / "vision_config.json").read_text())
    assert len(meta["part_vocabulary"]) == 8 and meta["categories"] == ["bottle", "hammer", "lamp", "table"]
    assert not list(out.glob("*.pt*"))  # no pickles


def test_pretraining_uses_only_the_train_split(toy, tmp_path):
    """Changing test-split clouds must not change the trained weights."""
    clouds, labels = toy
    cfg = {**SMALL, "epochs": 1}
    a = vision.pretrain_vision(clouds, labels, cfg, seed=1, out_dir=tmp_path / "a")
    test_rows = np.flatnonzero(labels["split"].to_numpy() == "test")
    xyz = clouds.column("xyz").to_pylist()
    for i in test_rows:
        xyz[i] = (np.asarray(xyz[i]) * 1.5).tolist()
    changed = clouds.set_column(
        clouds.schema.get_field_index("xyz"), "xyz", pa.array(xyz, clouds.schema.field("xyz").type)
    )
    b = vision.pretrain_vision(changed, labels, cfg, seed=1, out_dir=tmp_path / "b")
    from safetensors.torch import load_file

    for name in ("seg", "cls"):
        wa, wb = (
            load_file(str(tmp_path / "a" / f"{name}.safetensors")),
            load_file(str(tmp_path / "b" / f"{name}.safetensors")),
        )
        assert all(torch.equal(wa[k], wb[k]) for k in wa)
    assert a["seg_loss_first"] == b["seg_loss_first"]


def test_pretraining_objects_cap_a_seeded_subset_of_the_train_split_whatever_the_row_order(toy, tmp_path):
    from phygrasp.features.vision.pretrain import pretraining_objects

    _, labels = toy
    train = set(labels.object_id[labels.split == "train"])
    assert set(labels.object_id.iloc[pretraining_objects(labels, None, 0)]) == train
    assert set(labels.object_id.iloc[pretraining_objects(labels, len(train), 0)]) == train
    picked = set(labels.object_id.iloc[pretraining_objects(labels, 3, 0)])
    assert len(picked) == 3 and picked <= train
    shuffled = labels.sample(frac=1.0, random_state=1).reset_index(drop=True)
    assert set(shuffled.object_id.iloc[pretraining_objects(shuffled, 3, 0)]) == picked
    others = [set(labels.object_id.iloc[pretraining_objects(labels, 3, seed)]) for seed in range(1, 6)]
    assert any(o != picked for o in others)  # the seed draws the subset
    metrics = vision.pretrain_vision(*toy, {**SMALL, "epochs": 1, "max_pretrain_objects": 3}, seed=0, out_dir=tmp_path)
    assert metrics["n_train"] == 3


def test_extract_vision_shapes_determinism_and_parquet(trained, toy, tmp_path):
    out, _, _ = trained
    clouds, labels = toy
    g1, l1, ids = vision.extract_vision(clouds, out, SMALL)
    g2, l2, _ = vision.extract_vision(clouds, out, SMALL)
    assert ids == labels["object_id"].tolist()
    assert g1.shape == (16, 256) and g1.dtype == np.float32  # width 16 -> 16 * 2**4
    assert l1.shape == (16, 256, 16) and l1.dtype == np.float16
    np.testing.assert_array_equal(g1, g2)
    np.testing.assert_array_equal(l1, l2)
    assert np.isfinite(l1.astype(np.float32)).all() and l1.std() > 0
    # the features of one object do not depend on the other objects in the table
    g_one, l_one, _ = vision.extract_vision(clouds.slice(5, 1), out, SMALL)
    np.testing.assert_allclose(g_one[0], g1[5], atol=1e-4)
    np.testing.assert_allclose(l_one[0].astype(np.float32), l1[5].astype(np.float32), atol=1e-2)
    path = tmp_path / "vision-000.parquet"
    vision.write_vision_features(path, ids, g1, l1)
    rid, rg, rl = vision.read_vision_features(path)
    assert rid == ids
    np.testing.assert_array_equal(rg, g1)
    np.testing.assert_array_equal(rl, l1)


@pytest.mark.slow
def test_one_object_per_pass_makes_features_independent_of_the_other_objects_bit_for_bit(tmp_path):
    """extract_batch_size 1: each forward pass holds one object's point subsets only, so a shard's
    features are the same bits whatever other objects the shard holds (any ``shards``). The
    default-size models on 2,048-point clouds: there, passes of several objects differ in the last bits."""
    clouds, labels = make_objects(2, seed=0, n_points=2048)
    cfg = {"epochs": 0, "threads": 1}  # random weights: the batching, not the training, is under test
    vision.pretrain_vision(clouds, labels.assign(split="train"), cfg, seed=0, out_dir=tmp_path)
    one = dict(cfg, extract_batch_size=1)
    g, loc, _ = vision.extract_vision(clouds, tmp_path, one)
    parts = [vision.extract_vision(clouds.slice(start, length), tmp_path, one) for start, length in ((0, 3), (3, 5))]
    np.testing.assert_array_equal(np.concatenate([p[0] for p in parts]), g)
    np.testing.assert_array_equal(np.concatenate([p[1] for p in parts]), loc)


def _rotated(clouds: pa.Table, rotation: np.ndarray) -> pa.Table:
    """``clouds`` with every point and normal (row vectors) multiplied by ``rotation``."""
    _, xyz, normals, _ = vision.clouds_arrays(clouds)
    for name, values in (("xyz", xyz), ("normals", normals)):
        column = pa.array((values @ rotation).astype(np.float32).tolist(), clouds.schema.field(name).type)
        clouds = clouds.set_column(clouds.schema.get_field_index(name), name, column)
    return clouds


def _spy_up_axes(monkeypatch) -> list[str]:
    """The ``up_axis`` of every ``model_inputs`` call from now on."""
    axes, model_inputs = [], vision.model_inputs
    for module in (vision.pretrain, vision.extract):  # the two jobs' modules call it
        monkeypatch.setattr(
            module,
            "model_inputs",
            lambda xyz, normals, up_axis: axes.append(up_axis) or model_inputs(xyz, normals, up_axis),
        )
    return axes


def test_extraction_with_official_checkpoints_sees_y_up_clouds(toy, tmp_path, monkeypatch):
    clouds, _ = toy
    cfg = official_checkpoints(SMALL, tmp_path)
    some = clouds.slice(0, 2)
    axes = _spy_up_axes(monkeypatch)
    g, loc, _ = vision.extract_vision(some, None, {**cfg, "input_up_axis": "y"})
    assert axes and set(axes) == {"y"}
    # the classifier (xyz only) sees exactly the y-up clouds; the segmenter's height differs from
    # their z-up reading (it is taken from y), so its features have no such reference
    g_ref, loc_ref, _ = vision.extract_vision(_rotated(some, Y_UP_TO_Z_UP), None, cfg)
    np.testing.assert_array_equal(g, g_ref)
    g_z, _, _ = vision.extract_vision(some, None, cfg)
    assert not np.allclose(g, g_z, atol=1e-3)


def test_official_checkpoint_loading(tmp_path):
    torch.manual_seed(0)
    src = vision.build_model(vision.CLS_MODEL, 40)
    torch.save(
        {"model": {f"module.{k}": v for k, v in src.state_dict().items()}, "epoch": 3}, tmp_path / "official.pth"
    )
    dst = vision.build_model(vision.CLS_MODEL, 7)  # a different head: ignored for features
    vision.load_official(dst, tmp_path / "official.pth")
    s, d = src.state_dict(), dst.state_dict()
    assert all(torch.equal(s[k], d[k]) for k in d if k.startswith("encoder."))
    wrong = vision.build_model(_small(vision.CLS_MODEL, 32), 7)
    with pytest.raises(ValueError, match="does not fit"):
        vision.load_official(wrong, tmp_path / "official.pth")


def test_seg_miou_by_hand():
    vocab = [("a", "x"), ("a", "y"), ("b", "z")]
    gt = np.array([[0, 0, 1, 1], [2, 2, 2, 2]])
    pred = np.array([[0, 1, 1, 1], [2, 2, 2, 2]])
    m = vision.seg_miou(pred, gt, ["a", "b"], vocab)
    # object a: IoU(x) = 1/2, IoU(y) = 2/3 ; object b: 1
    assert m["per_category_miou"]["a"] == pytest.approx((0.5 + 2 / 3) / 2)
    assert m["cat_miou"] == pytest.approx(((0.5 + 2 / 3) / 2 + 1) / 2)


def test_linear_probe_separable_and_chance():
    rng = np.random.default_rng(0)
    y = np.repeat([0, 1, 2], 40)
    x = rng.normal(size=(120, 5)) + 4 * np.eye(5)[y]
    split = np.where(np.arange(120) % 4 == 0, "test", "train")
    res = probe.linear_probe(x, y, split)
    assert res["accuracy"] > 0.95 and res["chance"] == pytest.approx(1 / 3)
    noise = probe.linear_probe(rng.normal(size=(120, 5)), y, split)
    assert noise["accuracy"] < 0.7
    pts, lab, sp = probe.sample_points(
        rng.normal(size=(3, 50, 4)), np.zeros((3, 50)), ["train", "test", "train"], 10, 0, ["a", "b", "c"]
    )
    assert pts.shape == (30, 4) and (sp == "test").sum() == 10


def test_extract_from_official_checkpoints_without_pretraining(toy, tmp_path):
    clouds, _ = toy
    torch.manual_seed(1)
    cfg = {**SMALL}
    for kind, n_cls in (("seg", 50), ("cls", 40)):
        model = vision.build_model(vision.resolve_cfg(cfg)[f"{kind}_model"], n_cls)
        torch.save({"model": {f"module.{k}": v for k, v in model.state_dict().items()}}, tmp_path / f"{kind}.pth")
        cfg[f"{kind}_checkpoint"] = str(tmp_path / f"{kind}.pth")
    g, loc, ids = vision.extract_vision(clouds.slice(0, 3), None, cfg)
    assert g.shape == (3, 256) and loc.shape == (3, 256, 16) and len(ids) == 3
    with pytest.raises(ValueError, match="no checkpoint_dir"):
        vision.extract_vision(clouds.slice(0, 1), None, SMALL)


def test_batchnorm_recalibration_matches_batch_statistics(toy):
    """After recalibration on one batch, eval-mode outputs equal train-mode (batch-stat) outputs
    on that batch (up to the unbiased/biased variance factor)."""
    clouds, _ = toy
    ids, xyz, normals, _ = vision.clouds_arrays(clouds.slice(0, 6))
    cfg = vision.resolve_cfg(SMALL)
    torch.manual_seed(0)
    cls = vision.build_model(cfg["cls_model"], 4)
    data = {"ids": ids, "xyz": xyz, "normals": normals}
    vision.recalibrate_batchnorm(cls, "cls", data, cfg, seed=0)
    sel = [
        rng_for(0, "recalibrate_batchnorm", "cls", i).choice(xyz.shape[1], cfg["points_per_pass"], replace=False)
        for i in ids
    ]
    pos, _, cls_x = vision.model_inputs(
        np.stack([xyz[k][s] for k, s in enumerate(sel)]), np.stack([normals[k][s] for k, s in enumerate(sel)]), "z"
    )
    with torch.no_grad():
        cls.eval()
        ev = vision.global_features(cls, pos, cls_x)
        cls.train()
        tr = vision.global_features(cls, pos, cls_x)
    assert cls.encoder.encoder[1][0].convs[0][1].momentum is not None  # momentum restored
    np.testing.assert_allclose(ev.numpy(), tr.numpy(), rtol=0.05, atol=0.05 * float(tr.abs().mean()))


# --- the official ShapeNetPart part segmenter (BasePartSeg, category-conditioned decoder) -----

PARTSEG = {**SMALL, "seg_model": "pointnext_s_partseg"}  # width 16 through SMALL's seg_width


@pytest.fixture(scope="module")
def partseg_official(tmp_path_factory):
    return official_checkpoints(PARTSEG, tmp_path_factory.mktemp("partseg"))


def test_partseg_model_is_the_official_shapenetpart_architecture():
    cfg = vision.resolve_cfg({"seg_model": "pointnext_s_partseg"})["seg_model"]
    assert (
        cfg["NAME"] == "BasePartSeg" and cfg["encoder_args"]["width"] == 32 and cfg["encoder_args"]["in_channels"] == 7
    )
    assert cfg["decoder_args"] == {"NAME": "PointNextPartDecoder", "cls_map": "curvenet", "num_classes": 16}
    seg = vision.build_model(vision.resolve_cfg(PARTSEG)["seg_model"], 50)
    assert vision.is_part_segmenter(seg) and seg.decoder.out_channels == 16  # the encoder width
    assert not vision.is_part_segmenter(vision.build_model(vision.resolve_cfg(SMALL)["seg_model"], 50))
    assert list(vision.SHAPENETPART_CATEGORY_IDS) == [
        "airplane",
        "bag",
        "cap",
        "car",
        "chair",
        "earphone",
        "guitar",
        "knife",
        "lamp",
        "laptop",
        "motorbike",
        "mug",
        "pistol",
        "rocket",
        "skateboard",
        "table",
    ]
    assert list(vision.SHAPENETPART_CATEGORY_IDS.values()) == list(range(16))
    with pytest.raises(ValueError, match="pointnext_s_partseg"):
        vision.resolve_cfg({"seg_model": "pointnext_l"})


def test_partseg_checkpoint_extracts_category_conditioned_features(toy, partseg_official):
    clouds, labels = toy
    seg, _, _ = vision.load_vision(None, partseg_official)
    state = torch.load(partseg_official["seg_checkpoint"], weights_only=True)["model"]
    assert all(torch.equal(v, state[k]) for k, v in seg.state_dict().items() if k.startswith(("encoder.", "decoder.")))
    lamps = labels.index[labels["category"] == "lamp"][:2].tolist()
    one = clouds.take(lamps)
    oids = labels["object_id"][lamps].tolist()
    as_lamp = {oid: "lamp" for oid in oids}
    g, loc, ids = vision.extract_vision(one, None, partseg_official, categories=as_lamp)
    assert ids == oids and loc.shape == (2, 256, seg.decoder.out_channels) and g.shape == (2, 256)
    _, again, _ = vision.extract_vision(one, None, partseg_official, categories=as_lamp)
    g_table, as_table, _ = vision.extract_vision(one, None, partseg_official, categories={oid: "table" for oid in oids})
    np.testing.assert_array_equal(loc, again)
    np.testing.assert_array_equal(g, g_table)  # the classifier is not conditioned
    diff = np.abs(loc.astype(np.float32) - as_table.astype(np.float32))
    assert diff.mean() > 0.01 * np.abs(loc.astype(np.float32)).mean()  # the category id conditions the local features
    # the id comes from seg_category_ids: mapping "table" to lamp's index gives lamp's features
    _, remapped, _ = vision.extract_vision(
        one, None, {**partseg_official, "seg_category_ids": {"table": 8}}, categories={oid: "table" for oid in oids}
    )
    np.testing.assert_array_equal(remapped, loc)


def test_partseg_needs_a_mapped_category_for_every_object(toy, partseg_official):
    clouds, labels = toy
    cats = dict(zip(labels["object_id"], labels["category"]))  # bottle, hammer, lamp, table
    with pytest.raises(ValueError, match=r"\['bottle', 'hammer'\] have no id in features\.vision\.seg_category_ids"):
        vision.extract_vision(clouds, None, partseg_official, categories=cats)
    with pytest.raises(ValueError, match="needs each object's category"):
        vision.extract_vision(clouds.slice(0, 1), None, partseg_official)
    with pytest.raises(ValueError, match="outside the part decoder's 0-15"):
        vision.extract_vision(
            clouds, None, {**partseg_official, "seg_category_ids": {c: 16 for c in set(cats.values())}}, categories=cats
        )


def test_mismatched_segmenter_checkpoints_fail_clearly(toy, tmp_path, partseg_official):
    clouds, labels = toy
    cats = {oid: "lamp" for oid in labels["object_id"]}
    base = official_checkpoints(SMALL, tmp_path)
    for cfg in (
        {**partseg_official, "seg_model": "pointnext_s"},  # a part-seg checkpoint as BaseSeg
        {**base, "seg_model": "pointnext_s_partseg"},  # a BaseSeg checkpoint as part-seg
        {**partseg_official, "seg_width": 32},
    ):  # another width
        with pytest.raises(ValueError, match="does not fit the configured model"):
            vision.extract_vision(clouds.slice(0, 1), None, cfg, categories=cats)


def test_pretraining_a_partseg_model_feeds_it_the_categories(toy, tmp_path):
    clouds, labels = toy
    ids = {"bottle": 0, "hammer": 1, "lamp": 2, "table": 3}
    cfg = {**PARTSEG, "epochs": 1, "seg_category_ids": ids}
    metrics = vision.pretrain_vision(clouds, labels, cfg, seed=0, out_dir=tmp_path)
    assert 0 <= metrics["seg_cat_miou"] <= 1 and metrics["seg_source"] == "pretrained"
    _, loc, _ = vision.extract_vision(
        clouds.slice(0, 2), tmp_path, cfg, categories=dict(zip(labels["object_id"], labels["category"]))
    )
    assert loc.shape == (2, 256, 16) and np.isfinite(loc.astype(np.float32)).all()


def test_pretraining_with_a_seg_checkpoint_skips_its_mIoU_and_records_the_up_axis(
    toy, tmp_path, partseg_official, caplog, monkeypatch
):
    """Its head knows ShapeNetPart's 50 parts, not our vocabulary: scoring it would be meaningless.
    The folder records ``input_up_axis: y``, and extraction from it uses that, whatever its cfg says."""
    clouds, labels = toy
    cat_ids = {"bottle": 0, "hammer": 1, "lamp": 2, "table": 3}
    cfg = {**partseg_official, "cls_checkpoint": None, "epochs": 1, "seg_category_ids": cat_ids, "input_up_axis": "y"}
    axes = _spy_up_axes(monkeypatch)
    with caplog.at_level("INFO", logger="phygrasp.features.vision"):
        metrics = vision.pretrain_vision(clouds, labels, cfg, seed=0, out_dir=tmp_path)
    n_train_calls = 2 + 2 + 4  # training batches, BatchNorm recalibration batches, test objects
    assert axes == ["y"] * n_train_calls  # the classifier trained and was scored on y-up inputs
    assert metrics["seg_source"] == cfg["seg_checkpoint"] and "seg_cat_miou" not in metrics
    assert 0 <= metrics["cls_accuracy"] <= 1 and metrics["cls_source"] == "pretrained"
    assert "test-split seg metrics skipped" in caplog.text
    meta = json.loads((tmp_path / "vision_config.json").read_text())
    assert meta["input_up_axis"] == "y"
    axes.clear()
    extract_cfg = {**PARTSEG, "seg_category_ids": cat_ids}  # input_up_axis z (default): the folder's y wins
    vision.extract_vision(
        clouds.slice(0, 2), tmp_path, extract_cfg, categories=dict(zip(labels["object_id"], labels["category"]))
    )
    assert axes and set(axes) == {"y"}
    del meta["input_up_axis"]
    (tmp_path / "vision_config.json").write_text(json.dumps(meta))
    assert (
        vision.vision_meta(tmp_path, {"input_up_axis": "y"})["input_up_axis"] == "z"
    )  # a folder from before the key: z-up
    with pytest.raises(ValueError, match=r"\['bottle', 'hammer'\]"):  # before any training
        vision.pretrain_vision(
            clouds, labels, {**cfg, "seg_category_ids": vision.SHAPENETPART_CATEGORY_IDS}, seed=0, out_dir=tmp_path
        )
