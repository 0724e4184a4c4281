"""Package entry points load on first use (phygrasp.lazy): a job importing one module of a package
does not pay for the rest of it."""

import subprocess
import sys

import pytest

import phygrasp.grasps
import phygrasp.network


def loaded_after(code: str, modules: tuple[str, ...]) -> list[str]:
    """Which of ``modules`` a fresh interpreter has imported after running ``code``."""
    probe = f"import sys\n{code}\nprint(','.join(m for m in {modules!r} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout.strip()
    return out.split(",") if out else []


def test_training_and_table_merges_import_no_labeller_nor_meshes():
    heavy = ("trimesh", "clarabel", "sklearn", "pandas")
    assert loaded_after("from phygrasp.network import train_bridge", heavy) == []
    assert loaded_after("from phygrasp.network import predict_pairs", heavy) == []
    assert loaded_after("from phygrasp.schemas import merge_shards", heavy) == []
    assert loaded_after("import phygrasp.baselines.vgn.predict", ("sklearn",)) == []
    # and the entry point still loads what it needs when it is taken
    assert loaded_after("from phygrasp.grasps import label_instances", heavy) == ["trimesh", "clarabel"]


def test_entry_points_are_the_submodules_objects():
    from phygrasp.grasps.labels import label_instances
    from phygrasp.network.train import train_bridge

    assert phygrasp.grasps.label_instances is label_instances
    assert phygrasp.network.train_bridge is train_bridge
    assert {"label_instances", "sample_clouds", "render_affordance_maps"} <= set(dir(phygrasp.grasps))
    with pytest.raises(AttributeError, match="no attribute 'no_such_entry'"):
        phygrasp.network.no_such_entry  # noqa: B018
