"""`phygrasp predict` end to end on a generated mug with tiny trained models, plus the input
handling (units, up axis, point clouds, PCA normals) in-process."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh
import yaml
from trained_results import make_trained_results
from vision_checkpoints import official_checkpoints

from phygrasp.gripper import Gripper
from phygrasp.objects.frames import object_frame
from phygrasp.predict import load_geometry, object_cloud, pca_normals

TEXT = "the body is ripe and fragile, grasp the handle"
LAYER = 5  # recorded in the language features' metadata; the CLI must use it, not the default 19


def _mug_parts():
    from phygrasp.objects.generator import generate_object

    return generate_object("mug", 0, seed=0).parts


def _mug() -> trimesh.Trimesh:
    return trimesh.util.concatenate([mesh for _, leaves in _mug_parts() for _, mesh in leaves])


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    """A results folder with a 1-epoch PointNeXt pair, a 1-epoch bridge network (synthetic data
    with the real feature sizes) and language-feature metadata naming the bundled LM."""
    return make_trained_results(tmp_path_factory.mktemp("results"), LAYER)


def test_predict_cli_on_generated_mug(results, tmp_path):
    """A part-merged mug exported like a scan (millimetres, y-up): pairs come back in the file's
    frame, on its surface, with metre widths the gripper can close on."""
    from phygrasp.objects.partnet import Y_UP_TO_Z_UP

    mesh = _mug()
    scan = trimesh.Trimesh(1000.0 * mesh.vertices @ Y_UP_TO_Z_UP, mesh.faces, process=False)  # inverse rotation
    path = tmp_path / "mug.obj"
    scan.export(path)
    out = tmp_path / "out"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "phygrasp.cli",
            "predict",
            str(path),
            "--text",
            TEXT,
            "--results",
            str(results),
            "--out",
            str(out),
            "--units",
            "auto",
            "--up",
            "y",
            "--threads",
            "2",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    result = json.loads((out / "grasps.json").read_text())
    pairs = result["pairs"]
    assert [p["rank"] for p in pairs] == list(range(5))
    assert result["language_layer"] == LAYER and result["n_points"] == 2048 and result["units_scale_to_m"] == 1e-3
    p1, p2 = np.array([p["p1"] for p in pairs]), np.array([p["p2"] for p in pairs])
    n1, n2 = np.array([p["n1"] for p in pairs]), np.array([p["n2"] for p in pairs])
    _, dist, tri = trimesh.proximity.closest_point(scan, np.concatenate([p1, p2]))
    assert dist.max() < 1e-3  # mm: the fingers touch the scan's surface
    frame = np.asarray(result["to_object_frame"])[:3, :3]
    assert trimesh.proximity.closest_point(mesh, p1 @ frame.T)[1].max() < 1e-6  # the networks saw the z-up metre mug
    width = np.array([p["width"] for p in pairs])
    np.testing.assert_allclose(1000.0 * width, np.linalg.norm(p2 - p1, axis=1), rtol=1e-5)
    assert np.all(width <= Gripper().max_width) and np.all(width >= 0.01)  # m; inference min_distance
    np.testing.assert_allclose(np.linalg.norm(n1, axis=1), 1.0, atol=1e-5)
    assert np.all(np.einsum("ij,ij->i", n1, n2) < -np.cos(np.deg2rad(45.0)))  # opposing faces
    assert (
        np.mean(np.einsum("ij,ij->i", np.concatenate([n1, n2]), scan.face_normals[tri]) > 0.99) >= 0.9
    )  # file-frame normals
    for p in pairs:
        assert p["score"] == pytest.approx(p["match_prob"] * np.mean(p["affordance"]))
    assert pairs[0]["score"] == max(p["score"] for p in pairs)
    png = (out / "affordance.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000


def test_predict_on_a_multi_part_millimetre_mesh_says_what_it_assumed(results, tmp_path, capsys):
    """An OBJ with two groups in millimetres: predicted in-process through the CLI, which prints the
    units, up axis, size and parts it took (also in grasps.json), with pairs on the file's surface."""
    from phygrasp.cli import main

    parts = {name: trimesh.util.concatenate([mesh for _, mesh in leaves]) for name, leaves in _mug_parts()}
    assert sorted(parts) == ["body", "handle"]
    path = tmp_path / "mug_mm.obj"
    trimesh.Scene({name: mesh.copy().apply_scale(1000.0) for name, mesh in parts.items()}).export(path)
    out = tmp_path / "out"
    assert (
        main(["predict", str(path), "--text", TEXT, "--results", str(results), "--out", str(out), "--threads", "2"])
        == 0
    )
    lines = capsys.readouterr().out.splitlines()
    printed = dict(line.removeprefix("assumed ").split(": ", 1) for line in lines if line.startswith("assumed "))
    printed_lines = [line for line in lines if line.startswith("#")]
    result = json.loads((out / "grasps.json").read_text())
    assert printed == result["assumed"] and result["units_scale_to_m"] == 1e-3 and result["up"] == "z"
    assert printed["units"].startswith("mm (auto: bounding-box diagonal") and printed["up"] == "z (auto: not glTF)"
    assert printed["parts"].startswith("2 geometries (body, handle) merged into one surface")
    size = np.ptp(np.concatenate([m.vertices for m in parts.values()]), axis=0)  # m
    assert printed["size"] == " x ".join(f"{e:.3g}" for e in size) + " m (x, y, z)"  # no wrong-units warning
    scan = trimesh.load(path, force="mesh")
    pairs = np.array([[p["p1"], p["p2"]] for p in result["pairs"]]).reshape(-1, 3)
    assert len(result["pairs"]) == 5 and trimesh.proximity.closest_point(scan, pairs)[1].max() < 1e-3  # mm
    # every grasp with its force head's squeeze, printed beside it
    forces = [p["grip_force"] for p in result["pairs"]]
    assert result["force_head"].endswith("force/full") and all(0 < f <= 70 for f in forces)
    assert len(set(forces)) > 1 and f"force {forces[0]:.1f} N " in printed_lines[0]


def test_assumptions_flag_a_size_no_gripper_could_hold(tmp_path):
    """A mug in centimetres read with --units auto comes out millimetre-sized: the size says so;
    --units cm or --size fixes it."""
    from phygrasp.predict import assumptions

    path = tmp_path / "mug_cm.stl"
    _mug().apply_scale(100.0).export(path)
    geom = load_geometry(path)
    auto = assumptions(geom, object_frame(geom.vertices, [path], "auto", "auto"))
    assert auto["units"].startswith("mm (auto") and "check --units, or give --size" in auto["size"]
    assert auto["parts"] == "1 geometry (mug_cm.stl); the networks take no part labels"
    assert "check" not in assumptions(geom, object_frame(geom.vertices, [path], "cm", "auto"))["size"]
    sized = assumptions(geom, object_frame(geom.vertices, [path], "auto", "auto", size=0.12))
    assert sized["units"].endswith("largest extent 0.12 m") and "0.12" in sized["size"] and "check" not in sized["size"]


def test_missing_model_is_a_clean_error(tmp_path, capsys):
    from phygrasp.cli import main

    path = tmp_path / "box.stl"
    trimesh.creation.box(extents=(0.05, 0.05, 0.05)).export(path)
    assert (
        main(
            [
                "predict",
                str(path),
                "--text",
                "grasp it",
                "--results",
                str(tmp_path / "nothing"),
                "--out",
                str(tmp_path / "out"),
            ]
        )
        == 2
    )
    assert "no trained bridge network" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_part_segmenter_needs_the_category(results, tmp_path, capsys):
    """With official part-segmenter checkpoints configured (no vision_model folder), no
    --category is a clean error naming the option; a given one reaches the segmenter's mapping."""
    from phygrasp.cli import main

    official = tmp_path / "official"
    official.mkdir()
    vision = official_checkpoints({"seg_model": "pointnext_s_partseg", "seg_width": 16, "cls_width": 16}, official)
    config = tmp_path / "config.yaml"
    config.write_text(yaml.safe_dump({"features": {"vision": vision}}))
    (tmp_path / "results").mkdir()
    (tmp_path / "results" / "models").symlink_to(results / "models")  # the trained bridge network, no vision_model
    path = tmp_path / "box.stl"
    trimesh.creation.box(extents=(0.05, 0.05, 0.05)).export(path)
    args = [
        "predict",
        str(path),
        "--text",
        "grasp it",
        "--results",
        str(tmp_path / "results"),
        "--config",
        str(config),
        "--out",
        str(tmp_path / "out"),
    ]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "error: the vision segmenter is a part segmenter" in err and "--category" in err
    assert (
        main([*args, "--category", "banana"]) == 2
    )  # passed on as the object's category: banana has no ShapeNetPart id
    assert "categories ['banana'] have no id in features.vision.seg_category_ids" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_pca_normals_point_outward_on_a_sphere():
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=0.05)
    xyz = np.asarray(sphere.vertices) + [0.3, -0.2, 0.1]
    normals = pca_normals(xyz)
    radial = (xyz - xyz.mean(0)) / np.linalg.norm(xyz - xyz.mean(0), axis=1, keepdims=True)
    assert np.einsum("ij,ij->i", normals, radial).min() > 0.98


def test_point_cloud_ply_subsampled_and_padded(tmp_path):
    rng = np.random.default_rng(0)
    for n, n_points in ((3000, 2048), (700, 2048)):
        pts = rng.normal(size=(n, 3))
        pts = 0.04 * pts / np.linalg.norm(pts, axis=1, keepdims=True)
        path = tmp_path / f"cloud{n}.ply"
        trimesh.PointCloud(pts).export(path)
        geom = load_geometry(path)
        assert geom.faces is None and len(geom.vertices) == n
        xyz, normals, source = object_cloud(geom, np.eye(4), n_points, seed=0)
        assert xyz.shape == normals.shape == (n_points, 3)
        np.testing.assert_allclose(xyz, pts[source], atol=1e-6)  # every point is an input point
        assert len(np.unique(source)) == min(n, n_points)  # all used when padding, none repeated when subsampling
        assert np.einsum("ij,ij->i", normals, xyz).min() > 0.9 * 0.04  # outward on the sphere


def test_mesh_cloud_is_on_the_surface_with_outward_normals(tmp_path):
    mesh = _mug()
    path = tmp_path / "mug_mm.stl"
    mesh.copy().apply_scale(1000.0).export(path)
    geom = load_geometry(path)
    frame = object_frame(geom.vertices, [path], "auto", "auto")
    xyz, normals, _ = object_cloud(geom, frame.transform, 1024, seed=0)
    assert frame.scale == 1e-3
    _, dist, tri = trimesh.proximity.closest_point(mesh, xyz)
    assert dist.max() < 1e-6
    assert np.mean(np.einsum("ij,ij->i", normals, mesh.face_normals[tri]) > 0.99) > 0.95
