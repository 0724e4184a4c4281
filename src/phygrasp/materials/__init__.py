"""Materials and rigid-body physics of object instances.

An instance is an object with one material per part (docs/FACTS.md §1): friction, density and a
fragility level that caps the normal force the part withstands (``base ** level`` N). Half the
instances (``preference_fraction``) carry a per-part human grasp preference, U[0,1) normalised;
the rest are uniform. Mass properties come from the part meshes' geometry (volume, centroid and
unit-density inertia, computed once per object by ``phygrasp.objects``) scaled by density; the
object's inertia about its centre of mass is the parallel-axis sum over parts.

All draws for an instance come from ``rng_for(seed, "materials", instance_id)``, so its content is
the same whatever the shard it falls in.

    stats.dataset_counts(instances) / stats.plot_dataset_stats(instances, out_png)
                                        the dataset statistics figure (the paper's Fig. 3)
    challenge.challenge_instances(objects, materials, twins_per_object, grip_force, seed) /
    challenge.select_twins(instances, grasps, rejects, min_cut)
                                        the challenge set's twins (Table IV-sim)
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa

from phygrasp.rng import rng_for
from phygrasp.schemas import INSTANCES

FRAGILITY_WORDS = {1: "very fragile", 2: "fragile", 3: "normal", 4: "tough", 5: "very tough"}


def load_materials(path: str | Path | None = None, names: list[str] | None = None) -> pd.DataFrame:
    """The material table (bundled 36 materials unless ``path``), indexed by material name."""
    source = Path(path) if path else resources.files("phygrasp") / "data" / "materials.csv"
    with source.open() as fh:
        table = pd.read_csv(fh)
    missing = {"material", "friction", "density", "fragility"} - set(table.columns)
    if missing:
        raise ValueError(f"{source}: material table lacks columns {sorted(missing)}")
    table = table.set_index("material")
    if table.index.duplicated().any():
        raise ValueError(f"{source}: duplicate materials {sorted(table.index[table.index.duplicated()])}")
    # the force model's friction cone keeps fingers pushing only for mu > 0, and without friction a
    # parallel jaw holds nothing but a load exactly along its axis (docs/force-model.md §2)
    frictionless = table[~(table.friction > 0)]
    if len(frictionless):
        raise ValueError(f"{source}: friction must be > 0, got {frictionless.friction.to_dict()}")
    bad = table[~(table.density > 0) | ~table.fragility.isin(FRAGILITY_WORDS)]
    if len(bad):
        raise ValueError(f"{source}: invalid rows for {list(bad.index)} (density > 0; fragility 1..5)")
    if names:
        unknown = sorted(set(names) - set(table.index))
        if unknown:
            raise ValueError(f"unknown materials {unknown}; the table has {sorted(table.index)}")
        table = table.loc[list(names)]
    return table


def combine_mass_properties(masses, centroids, inertias_about_centroids):
    """Total mass, centre of mass and inertia about it, from per-part values (parallel axis).

    masses (n,), centroids (n, 3), inertias (n, 3, 3) each about its own part's centroid.
    """
    masses = np.asarray(masses, float)
    centroids = np.asarray(centroids, float)
    total = masses.sum()
    com = masses @ centroids / total
    d = centroids - com
    shift = masses[:, None, None] * (
        np.einsum("ij,ij->i", d, d)[:, None, None] * np.eye(3) - np.einsum("ni,nj->nij", d, d)
    )
    return total, com, np.asarray(inertias_about_centroids, float).sum(0) + shift.sum(0)


def instance_id(object_id: str, config_index: int) -> str:
    return f"{object_id}:{config_index:03d}"


def sample_instance(
    obj: dict,
    config_index: int,
    materials: pd.DataFrame,
    seed: int,
    distinct: bool,
    preference_fraction: float,
    force_base: float,
) -> dict:
    """One material configuration of ``obj`` (a row of the objects table) as an instances row."""
    iid = instance_id(obj["object_id"], config_index)
    rng = rng_for(seed, "materials", iid)
    n = obj["n_parts"]
    replace = not distinct or n > len(materials)
    chosen = materials.iloc[rng.choice(len(materials), size=n, replace=replace)]
    has_pref = bool(rng.random() < preference_fraction)
    pref = rng.random(n) if has_pref else np.ones(n)
    pref = pref / pref.sum() if pref.sum() > 0 else np.full(n, 1.0 / n)

    density = chosen.density.to_numpy(float)
    volume = np.asarray(obj["part_volume"], float)
    masses = density * volume
    unit_inertia = np.asarray(obj["part_unit_inertia"], float).reshape(n, 3, 3)
    mass, com, inertia = combine_mass_properties(
        masses, np.asarray(obj["part_centroid"], float).reshape(n, 3), density[:, None, None] * unit_inertia
    )
    fragility = chosen.fragility.to_numpy(int)
    return {
        "instance_id": iid,
        "object_id": obj["object_id"],
        "category": obj["category"],
        "config_index": config_index,
        "part_names": list(obj["part_names"]),
        "part_material": list(chosen.index),
        "part_friction": chosen.friction.tolist(),
        "part_density": density.tolist(),
        "part_fragility": fragility.tolist(),
        "part_max_force": (float(force_base) ** fragility).tolist(),
        "has_preference": has_pref,
        "part_preference": pref.tolist(),
        "part_mass": masses.tolist(),
        "mass": float(mass),
        "com": com.tolist(),
        "inertia": inertia.ravel().tolist(),
    }


def sample_instances(
    objects: pa.Table,
    materials: pd.DataFrame,
    configs_per_object: int,
    seed: int,
    distinct: bool = True,
    preference_fraction: float = 0.5,
    force_base: float = 10.0,
) -> pa.Table:
    """``configs_per_object`` instances of every object, as an INSTANCES table sorted by id."""
    rows = [
        sample_instance(obj, k, materials, seed, distinct, preference_fraction, force_base)
        for obj in objects.to_pylist()
        for k in range(configs_per_object)
    ]
    rows.sort(key=lambda r: r["instance_id"])
    return pa.Table.from_pylist(rows, schema=INSTANCES)


def sample_shard(
    objects_path: Path,
    out_path: Path,
    table: str | None,
    names: list[str] | None,
    configs_per_object: int,
    seed: int,
    distinct: bool,
    preference_fraction: float,
    force_base: float,
) -> dict:
    """The ``sample_materials`` job: instances of one shard's objects."""
    from phygrasp.schemas import OBJECTS, read_table, write_table

    objects = read_table(objects_path, OBJECTS)
    instances = sample_instances(
        objects, load_materials(table, names), configs_per_object, seed, distinct, preference_fraction, force_base
    )
    write_table(instances, out_path, INSTANCES)
    return {"objects": objects.num_rows, "instances": instances.num_rows}
