import json

import numpy as np
import pytest
import trimesh
from conftest import write_partnet_object

from phygrasp.objects.catalog import build_objects, list_objects
from phygrasp.objects.partnet import ObjectRejected, read_object, read_splits, snake_case

SIZES = {"mug": 0.1}


def test_nested_hierarchy_merges_leaves_under_root_children(nested_mug):
    obj = read_object(nested_mug / "1001", SIZES, 0.2)
    assert obj.category == "mug"
    assert [p.name for p in obj.parts] == ["body", "handle"]
    assert len(obj.parts[0].mesh.faces) == 24  # two boxes merged
    assert len(obj.parts[1].mesh.faces) == 12


def test_unit_meshes_are_scaled_to_category_size_and_turned_z_up(nested_mug):
    obj = read_object(nested_mug / "1001", SIZES, 0.2)
    v = np.concatenate([p.mesh.vertices for p in obj.parts])
    extents = v.max(0) - v.min(0)
    # written 1.0 tall along z (y in the file) and 0.8 wide along x: tallest extent becomes 0.1 m
    assert extents.max() == pytest.approx(0.1)
    assert np.argmax(extents) == 2, "the mug's height must end up along z"
    assert v[:, 2].min() == pytest.approx(0.0)
    assert obj.scale == pytest.approx(0.1)
    # handle sits at +x in the z-up frame, as built
    assert obj.parts[1].centroid[0] > 0.02


def test_mass_properties_of_closed_parts(nested_mug):
    obj = read_object(nested_mug / "1001", SIZES, 0.2)
    body = obj.parts[0]
    assert body.volume_method == "mesh" and body.watertight
    # two 0.06 x 0.06 x 0.05 boxes after scaling by 0.1
    assert body.volume == pytest.approx(2 * 0.06 * 0.06 * 0.05, rel=1e-6)


def test_metric_meshes_are_not_rescaled(tmp_path):
    box = trimesh.creation.box(extents=(0.05, 0.03, 0.2))
    cap = trimesh.creation.box(extents=(0.02, 0.02, 0.02))
    cap.apply_translation((0, 0, 0.11))
    tree = {
        "id": 0,
        "name": "bottle",
        "children": [{"id": 1, "name": "body", "objs": ["a"]}, {"id": 2, "name": "cap", "objs": ["b"]}],
    }
    write_partnet_object(tmp_path, "7", "Bottle", tree, {"a": box, "b": cap}, {"unit": "m"})
    obj = read_object(tmp_path / "7", {"bottle": 0.1}, 0.2)
    assert obj.scale == 1.0
    assert obj.parts[0].volume == pytest.approx(0.05 * 0.03 * 0.2, rel=1e-6)


def test_open_part_is_kept_with_convex_hull_volume(tmp_path):
    box = trimesh.creation.box(extents=(1, 1, 1))
    open_box = trimesh.Trimesh(box.vertices, box.faces[:-2], process=False)  # one face missing
    tree = {
        "id": 0,
        "name": "bowl",
        "children": [{"id": 1, "name": "body", "objs": ["a"]}, {"id": 2, "name": "foot", "objs": ["b"]}],
    }
    foot = trimesh.creation.box(extents=(0.5, 0.5, 0.1))
    foot.apply_translation((0, 0, -0.55))
    write_partnet_object(tmp_path, "9", "Bowl", tree, {"a": open_box, "b": foot})
    obj = read_object(tmp_path / "9", {"bowl": 1.1}, 0.2)  # total height 1.1: scale 1
    body = obj.parts[0]
    assert not body.watertight and body.volume_method == "convex_hull"
    assert body.volume == pytest.approx(1.0, rel=1e-6)  # hull of the open unit box


def test_inverted_part_is_flipped_outward(tmp_path):
    box = trimesh.creation.box(extents=(0.04, 0.04, 0.04))
    inverted = trimesh.Trimesh(box.vertices, box.faces[:, ::-1], process=False)
    other = trimesh.creation.box(extents=(0.02, 0.02, 0.02))
    other.apply_translation((0, 0, 0.03))
    tree = {
        "id": 0,
        "name": "mug",
        "children": [{"id": 1, "name": "body", "objs": ["a"]}, {"id": 2, "name": "handle", "objs": ["b"]}],
    }
    write_partnet_object(tmp_path, "5", "Mug", tree, {"a": inverted, "b": other}, {"unit": "m"})
    obj = read_object(tmp_path / "5", SIZES, 0.2)
    assert obj.parts[0].volume == pytest.approx(0.04**3, rel=1e-6)
    assert obj.parts[0].mesh.volume > 0


BAD_CASES = {
    "missing_meta": lambda f: (f / "meta.json").unlink(),
    "bad_meta": lambda f: (f / "meta.json").write_text("{not json"),
    "missing_hierarchy": lambda f: (f / "result.json").unlink(),
    "bad_hierarchy": lambda f: (f / "result.json").write_text(json.dumps({"no": "list"})),
    "missing_obj": lambda f: (f / "objs" / "new-2.obj").unlink(),
    "obj_parse_error": lambda f: (f / "objs" / "new-2.obj").write_text("v 0 0 0\nv 1 0 0\nf 1 2 9\n"),
    "nonfinite_vertices": lambda f: (f / "objs" / "new-2.obj").write_text(
        "v 0 0 nan\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\n"
    ),
    "empty_part": lambda f: (f / "objs" / "new-2.obj").write_text("# nothing\n"),
    "zero_volume": lambda f: (f / "objs" / "new-2.obj").write_text(
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n"
    ),
}


@pytest.mark.parametrize("reason", sorted(BAD_CASES))
def test_bad_input_is_a_recorded_reject_and_the_rest_survives(nested_mug, tmp_path, reason):
    import shutil

    shutil.copytree(nested_mug / "1001", nested_mug / "1002")
    BAD_CASES[reason](nested_mug / "1002")
    with pytest.raises(ObjectRejected) as info:
        read_object(nested_mug / "1002", SIZES, 0.2)
    assert info.value.reason == reason
    table, rejects = build_objects(nested_mug, ["1001", "1002"], tmp_path / "out", "meshes", SIZES, 0.2, "partnet")
    assert table.column("object_id").to_pylist() == ["1001"]
    assert rejects.to_pylist()[0]["id"] == "1002" and rejects.to_pylist()[0]["reason"] == reason


def test_catalog_writes_meshes_that_load_back_identically(nested_mug, tmp_path):
    from phygrasp.objects import load_parts

    table, _ = build_objects(nested_mug, ["1001"], tmp_path, "meshes", SIZES, 0.2, "partnet")
    row = table.to_pylist()[0]
    parts = load_parts(tmp_path, row)
    original = read_object(nested_mug / "1001", SIZES, 0.2)
    for loaded, part in zip(parts, original.parts):
        np.testing.assert_allclose(loaded.vertices, part.mesh.vertices, atol=1e-12)
        assert loaded.is_watertight
    assert row["n_parts"] == 2 and row["part_names"] == ["body", "handle"]
    np.testing.assert_allclose(row["extents"], np.ptp(np.concatenate([p.vertices for p in parts]), axis=0))


def test_mesh_base_is_the_tables_folder_only_when_its_meshes_are_the_declared_ones(nested_mug, tmp_path):
    from phygrasp.objects import mesh_base

    table, _ = build_objects(nested_mug, ["1001"], tmp_path, "meshes/shard-1", SIZES, 0.2, "partnet")
    table_file = tmp_path / "shard-1.parquet"
    assert mesh_base(table_file, str(tmp_path / "meshes/shard-1"), table) == tmp_path
    assert mesh_base(table_file, [tmp_path / "meshes/shard-0", tmp_path / "meshes/shard-1"], table) == tmp_path
    for wrong in (tmp_path / "meshes/shard-0", tmp_path / "meshes/shard-1x"):  # another shard; a prefix only
        with pytest.raises(ValueError, match="object 1001: part mesh .* outside the declared mesh folders"):
            mesh_base(table_file, wrong, table)


def test_list_objects_filters_categories_and_caps_per_category(nested_mug):
    import shutil

    for i in range(2, 6):
        shutil.copytree(nested_mug / "1001", nested_mug / f"100{i}")
    (nested_mug / "2000").mkdir()  # no meta: listed so that it is rejected with a reason
    ids = list_objects(nested_mug, ["Mug"], 3, seed=0)
    assert len([i for i in ids if i != "2000"]) == 3 and "2000" in ids
    assert list_objects(nested_mug, ["Mug"], 3, seed=0) == ids  # deterministic
    assert list_objects(nested_mug, ["lamp"], 3, seed=0) == ["2000"]


def test_splits_are_read_from_stats(nested_mug):
    stats = nested_mug.parent / "stats" / "train_val_test_split"
    stats.mkdir(parents=True)
    (stats / "Mug.train.json").write_text(json.dumps([{"model_id": "m1001", "anno_id": "1001"}]))
    (stats / "Mug.test.json").write_text(json.dumps([{"model_id": "x", "anno_id": "1002"}]))
    assert read_splits(nested_mug) == {"1001": "train", "1002": "test"}


def test_snake_case_categories():
    assert snake_case("StorageFurniture") == "storage_furniture"
    assert snake_case("TrashCan") == "trash_can"
    assert snake_case("Mug") == "mug"
