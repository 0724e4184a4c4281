import subprocess
import sys

import pytest
import yaml
from conftest import REPO

from phygrasp import config


def test_defaults_fill_every_section():
    cfg = config.validate({})
    assert cfg["materials"]["configs_per_object"] == 8
    assert cfg["objects"]["real_size"]["mug"] == 0.1
    assert cfg["gripper"]["grip_force"] == 20.0 and cfg["gripper"]["max_force"] == 70.0


def test_shipped_config_and_ci_subset_are_valid():
    cfg = config.load(REPO / "config.yaml", REPO / "tests" / "ten_objects.yaml")
    assert len(cfg["objects"]["categories"]) == 10 and cfg["objects"]["per_category"] == 1
    meshes = config.load(REPO / "config.yaml", REPO / "tests" / "ten_objects.yaml", REPO / "tests" / "ten_meshes.yaml")
    assert meshes["objects"]["source"] == "meshes" and meshes["objects"]["categories"] is None
    assert meshes["objects"]["meshes"] == {
        "root": "scans",
        "manifest": None,
        "parts": "groups",
        "units": "auto",
        "up": "auto",
    }


@pytest.mark.parametrize(
    "bad, key",
    [
        ({"sede": 1}, "sede"),
        ({"materials": {"configs_per_objet": 2}}, "materials.configs_per_objet"),
        ({"materials": {"configs_per_object": "many"}}, "materials.configs_per_object"),
        ({"materials": {"preference_fraction": 1.5}}, "materials.preference_fraction"),
        ({"objects": {"source": "shapenet"}}, "objects.source"),
        ({"objects": {"source": "partnet"}}, "objects.partnet_root"),
        ({"objects": {"source": "meshes"}}, "objects.meshes.root"),
        ({"objects": {"meshes": {"units": "inch"}}}, "objects.meshes.units"),
        ({"shards": 0}, "shards"),
        ({"gripper": {"max_force": 0}}, "gripper.max_force"),
        ({"gripper": {"grip_force": 80.0}}, "gripper.grip_force"),  # above the default max_force, 70 N
        # YAML reads an unquoted off as False
        (yaml.safe_load("simulation: {coacd_preprocess_mode: off}"), "simulation.coacd_preprocess_mode"),
    ],
)
def test_bad_values_are_refused_naming_the_key(bad, key):
    with pytest.raises(config.ConfigError, match=key.replace(".", r"\.")):
        config.validate(bad)


def test_snakemake_refuses_a_bad_key_before_any_job(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump({"materials": {"colour": "red"}}))
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "snakemake",
            "-n",
            "--snakefile",
            str(REPO / "workflow" / "Snakefile"),
            "--directory",
            str(tmp_path),
            "--configfile",
            str(bad),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode != 0
    assert "materials.colour" in proc.stderr + proc.stdout
    assert not (tmp_path / "results").exists()


def test_the_config_reference_is_generated_from_the_schemas_and_names_every_key():
    text = (REPO / "config" / "README.md").read_text()
    assert text == config.reference(), "config/README.md is stale: run python scripts/config_reference.py"

    def missing(node, prefix=""):
        """Keys of the filled config without a row: a section or a nested object is covered by
        its keys' rows, a free-form map (a category -> size table) by its own row."""
        for key, value in node.items():
            if f"| `{prefix}{key}` |" in text:
                continue
            if isinstance(value, dict) and value:
                yield from missing(value, f"{prefix}{key}.")
            else:
                yield f"{prefix}{key}"

    assert list(missing(config.validate({}))) == []  # every default, as validation writes them
    assert "| `simulation.max_slip` | number | `0.01` | > 0 |" in text


def test_defaults_are_fresh_copies_of_the_schemas_defaults():
    tsdf = config.defaults("vgn", "tsdf")
    assert tsdf == config.validate({})["vgn"]["tsdf"]
    tsdf["resolution"] = -1  # a caller's change never reaches the next caller
    assert config.defaults("vgn", "tsdf")["resolution"] == 40


def test_stage_params_split_the_simulation_keys_and_carry_gravity():
    cfg = config.validate({"gravity": 9.0, "simulation": {"hold_time": 2.0, "coacd_threshold": 0.2}})
    params = config.stage_params(cfg)
    assert set(params["decomposition"]) == {k for k in cfg["simulation"] if k.startswith("coacd_")} | {
        "convex_tolerance"
    }
    assert params["decomposition"]["coacd_threshold"] == 0.2 and "hold_time" not in params["decomposition"]
    assert params["simulation"]["hold_time"] == 2.0 and params["simulation"]["gravity"] == 9.0
    assert params["label"]["gravity"] == 9.0 and "n_points" not in params["label"]
    assert "max_objects" not in params["contact_graspnet"]
    # a trial setting changes no decomposition param (so no mesh is decomposed again)
    other = config.stage_params(config.validate({"simulation": {"hold_time": 0.1}}))
    assert other["decomposition"] == config.stage_params(config.validate({}))["decomposition"]
