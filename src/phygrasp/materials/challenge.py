"""The challenge set (Table IV-sim): normal and challenging twins of the unseen test objects.

The paper's real-robot cases (its Table IV) as three patterns, each turning the grasp a shape-only
planner would take into a failure while another part still holds:

- ``fragile_body``: the body (the part of largest surface, where shape-only grasps land) is a
  material that breaks below the grip force (``materials.fragility_force_base ** level`` <
  ``gripper.grip_force``: glass, ceramics, porcelain in the bundled table); every other part is
  robust (max force >= 2 x the grip force). Normal twin: the body robust too.
- ``slippery_body``: the body is an oiled everyday solid ("oily <material>", density
  ``SOLID_MIN``..``EVERYDAY_MAX``: its density and fragility, friction ``OILY_FRICTION`` = 0.1,
  just outside the table's range, 0.30-0.80 in the bundled one: inside it a 20 N squeeze holds
  most bodies anyway) and a neighbouring part among the table's highest-friction materials
  (>= its maximum - ``GRIPPY_SPAN``); normal twin: a solid body of ordinary friction
  (>= ``ORDINARY_MIN``).
- ``heavy_end``: the part that moves the centre of mass most when made dense (see
  :func:`pattern_part`) is one of the heaviest metals (density >= ``DENSE_MIN``), the rest one light
  material (density <= ``LIGHT_MAX``): only grasps near the centre of mass resist the moment.
  Normal twin: every part the light material.

Twins share the object (so the geometry, cloud and vision features) and every draw but the
pattern's part; only materials, and so the summary, differ. The paper's three objects are named
examples: a banana's body is the fragile part, a pill bottle's body the slippery one, a hammer's
head the heavy end (``NAMED_EXAMPLES``). Materials come from the configured table (the oily ones
derived from it).

Instances are ``<object_id>:<config_index>`` with ``config_index = CHALLENGE_BASE * (pattern + 1)
+ 2 * twin + condition`` (:func:`decode`), far from any dataset's 0..configs_per_object-1. A twin
enters the table only when both instances are labelled and the physics really turns: the
challenging twin keeps at most ``1 - min_cut`` of the normal twin's feasible-grasp rate
(:func:`select_twins`, judged on the analytical labels, never on a method).

    challenge_instances(objects, materials, twins_per_object, grip_force, seed, force_base) -> INSTANCES
    select_twins(instances, grasps, rejects, min_cut)                                       -> CHALLENGE_TWINS
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pyarrow as pa

from phygrasp.materials import combine_mass_properties, instance_id
from phygrasp.rng import rng_for
from phygrasp.schemas import CHALLENGE_TWINS, INSTANCES

PATTERNS = ("fragile_body", "slippery_body", "heavy_end")
CONDITIONS = ("normal", "challenging")
CHALLENGE_BASE = 1000  # config_index of the first instance of the first pattern
NAMED_EXAMPLES = {
    "banana": ("fragile_body", "body"),
    "pill_bottle": ("slippery_body", "body"),
    "hammer": ("heavy_end", "head"),
}
OILY_FRICTION = 0.1  # a 20 N squeeze then holds 4 N (0.4 kg) on the body
GRIPPY_SPAN = 0.1  # friction below the table's maximum still counted grippy
DENSE_MIN = 10000.0  # kg/m^3: the heaviest metals of the bundled table (lead, silver, gold, platinum)
LIGHT_MAX = 1000.0  # kg/m^3: wood, plywood, bamboo, leather, cardboard
EVERYDAY_MAX = 3000.0  # kg/m^3: the parts a pattern leaves alone (plastics, woods, fabrics, stone, glass fibre)
SOLID_MIN = 1500.0  # kg/m^3: a slippery body's everyday material (stone, clay, rubbers): heavy enough to slip
OILY = "oily"
ORDINARY_MIN = 0.5  # friction of a slippery body's normal twin


def decode(config_index: int) -> tuple[str, int, str]:
    """(pattern, twin, condition) of a challenge instance's config_index."""
    pattern, rest = divmod(int(config_index), CHALLENGE_BASE)
    if not 1 <= pattern <= len(PATTERNS):
        raise ValueError(f"config_index {config_index} is not a challenge instance's")
    return PATTERNS[pattern - 1], rest // 2, CONDITIONS[rest % 2]


def pattern_part(obj: dict, pattern: str) -> int:
    """Index of the part the pattern acts on: a named example's part, else the body (largest
    surface: where shape-only grasps land) for fragile_body / slippery_body, and for heavy_end the
    other part that moves the centre of mass most when made dense (largest volume x distance of its
    centroid from the object's volume centroid)."""
    names = list(obj["part_names"])
    named = NAMED_EXAMPLES.get(obj["category"])
    if named and named[0] == pattern and named[1] in names:
        return names.index(named[1])
    body = int(np.argmax(obj["part_area"]))
    if pattern != "heavy_end":
        return body
    volume = np.asarray(obj["part_volume"], float)
    centroids = np.asarray(obj["part_centroid"], float).reshape(-1, 3)
    moment = volume * np.linalg.norm(centroids - volume @ centroids / volume.sum(), axis=1)
    moment[body] = -np.inf
    return int(np.argmax(moment))


def material_pools(materials: pd.DataFrame, grip_force: float, force_base: float) -> dict[str, list[str]]:
    """Material names per role, from the table: fragile / robust at the grip force, slippery /
    grippy / ordinary friction, dense / light. Raises when a role the patterns need is empty."""
    max_force = float(force_base) ** materials.fragility.astype(float)
    robust = materials[max_force >= 2 * grip_force]
    mu = materials.friction
    pools = {
        "fragile": materials[max_force < grip_force],
        "robust": robust,
        "everyday": robust[robust.density <= EVERYDAY_MAX],
        "grippy": robust[robust.friction >= mu.max() - GRIPPY_SPAN],
        "ordinary": robust[(robust.friction >= ORDINARY_MIN) & robust.density.between(SOLID_MIN, EVERYDAY_MAX)],
        "solid": robust[robust.density.between(SOLID_MIN, EVERYDAY_MAX)],
        "dense": robust[robust.density >= DENSE_MIN],
        "light": robust[robust.density <= LIGHT_MAX],
    }
    empty = sorted(k for k, v in pools.items() if v.empty)
    if empty:
        raise ValueError(f"the material table has no {', '.join(empty)} material for the challenge set")
    return {k: sorted(v.index) for k, v in pools.items()}


def twin_materials(obj: dict, pattern: str, twin: int, pools: dict[str, list[str]], seed: int) -> tuple[list, list]:
    """(normal, challenging) material names per part of one twin: shared draws but the pattern's part."""
    rng = rng_for(seed, "challenge", obj["object_id"], pattern, twin)
    n, part = len(obj["part_names"]), pattern_part(obj, pattern)

    def pick(pool: str) -> str:
        return pools[pool][int(rng.integers(len(pools[pool])))]

    if pattern == "heavy_end":
        light = pick("light")
        normal = [light] * n
        challenging = [pick("dense") if k == part else light for k in range(n)]
        return normal, challenging
    normal = [pick("everyday") for _ in range(n)]
    if pattern == "slippery_body":
        grip = part - 1 if part else 1  # a neighbour in the part order holds
        normal[grip] = pick("grippy")
        normal[part] = pick("ordinary")
    challenging = list(normal)
    challenging[part] = pick("fragile") if pattern == "fragile_body" else f"{OILY} {pick('solid')}"
    return normal, challenging


def with_oily(materials: pd.DataFrame) -> pd.DataFrame:
    """The table and an oily copy of every material (friction ``OILY_FRICTION``)."""
    oily = materials.assign(friction=OILY_FRICTION)
    oily.index = [f"{OILY} {m}" for m in materials.index]
    return pd.concat([materials, oily])


def challenge_instance(
    obj: dict, config_index: int, names: list[str], materials: pd.DataFrame, force_base: float
) -> dict:
    """The INSTANCES row of ``obj`` with material ``names`` per part (uniform grasp preference)."""
    n = len(names)
    chosen = materials.loc[names]
    density = chosen.density.to_numpy(float)
    masses = density * np.asarray(obj["part_volume"], float)
    mass, com, inertia = combine_mass_properties(
        masses,
        np.asarray(obj["part_centroid"], float).reshape(n, 3),
        density[:, None, None] * np.asarray(obj["part_unit_inertia"], float).reshape(n, 3, 3),
    )
    fragility = chosen.fragility.to_numpy(int)
    return {
        "instance_id": instance_id(obj["object_id"], config_index),
        "object_id": obj["object_id"],
        "category": obj["category"],
        "config_index": config_index,
        "part_names": list(obj["part_names"]),
        "part_material": list(names),
        "part_friction": chosen.friction.tolist(),
        "part_density": density.tolist(),
        "part_fragility": fragility.tolist(),
        "part_max_force": (float(force_base) ** fragility).tolist(),
        "has_preference": False,
        "part_preference": [1.0 / n] * n,
        "part_mass": masses.tolist(),
        "mass": float(mass),
        "com": com.tolist(),
        "inertia": inertia.ravel().tolist(),
    }


def challenge_instances(
    objects: pa.Table,
    materials: pd.DataFrame,
    twins_per_object: int,
    grip_force: float,
    seed: int,
    force_base: float = 10.0,
) -> pa.Table:
    """``twins_per_object`` normal / challenging twins per pattern of every object of two or
    more parts in ``objects`` (the caller passes the unseen test objects), INSTANCES sorted by id."""
    pools = material_pools(materials, grip_force, force_base)
    table = with_oily(materials)
    rows = []
    for obj in objects.to_pylist():
        if len(obj["part_names"]) < 2:  # no other part to hold: no pattern applies
            continue
        for p, pattern in enumerate(PATTERNS):
            for twin in range(twins_per_object):
                for c, names in enumerate(twin_materials(obj, pattern, twin, pools, seed)):
                    index = CHALLENGE_BASE * (p + 1) + 2 * twin + c
                    rows.append(challenge_instance(obj, index, names, table, force_base))
    rows.sort(key=lambda r: r["instance_id"])
    return pa.Table.from_pylist(rows, schema=INSTANCES)


def select_twins(instances: pa.Table, grasps: pa.Table, rejects: pa.Table, min_cut: float) -> pa.Table:
    """CHALLENGE_TWINS: every challenge instance with its pattern, twin and condition, and whether
    its twin pair is kept, else why not (``challenging_unlabelled`` / ``normal_unlabelled``: the
    labeller rejected it, its reason in ``label_reason``; ``not_challenging``: the challenging twin
    keeps more than ``1 - min_cut`` of the normal twin's feasible-grasp rate)."""
    inst = instances.select(["instance_id", "object_id", "category", "config_index"]).to_pandas()
    decoded = [decode(k) for k in inst.config_index]
    inst["pattern"] = [d[0] for d in decoded]
    inst["twin"] = [d[1] for d in decoded]
    inst["condition"] = [d[2] for d in decoded]
    g = grasps.select(["instance_id", "n_positive", "n_candidates"]).to_pandas().set_index("instance_id")
    inst["feasible_rate"] = inst.instance_id.map(g.n_positive / g.n_candidates.clip(lower=1))
    reason = dict(zip(rejects.column("id").to_pylist(), rejects.column("reason").to_pylist()))
    inst["label_reason"] = inst.instance_id.map(reason)
    rates = inst.pivot_table(
        index=["object_id", "pattern", "twin"],
        columns="condition",
        values="feasible_rate",
        aggfunc="first",
        dropna=False,
    ).reindex(columns=list(CONDITIONS))
    why = pd.Series(None, index=rates.index, dtype=object)
    unreal = rates.challenging > (1.0 - min_cut) * rates.normal
    why[unreal] = "not_challenging"
    why[rates.normal.isna()] = "normal_unlabelled"
    why[rates.challenging.isna()] = "challenging_unlabelled"
    inst["reason"] = [why[key] for key in zip(inst.object_id, inst.pattern, inst.twin)]
    inst["kept"] = inst.reason.isna()
    inst = inst.sort_values("instance_id", ignore_index=True)
    return pa.Table.from_pandas(inst[CHALLENGE_TWINS.names], schema=CHALLENGE_TWINS, preserve_index=False)


def challenge_splits(twins: pa.Table) -> pa.Table:
    """SPLITS of the kept twins, every one a ``test`` row outside any hard set: what the methods'
    rules read to pick the instances they rank."""
    from phygrasp.schemas import SPLITS

    kept = twins.filter(twins.column("kept"))
    n = kept.num_rows
    return pa.table(
        {
            "instance_id": kept.column("instance_id"),
            "object_id": kept.column("object_id"),
            "split": pa.array(["test"] * n, pa.string()),
            "hard": pa.array([False] * n),
            **{f.name: pa.nulls(n, f.type) for f in SPLITS if f.name.startswith("judge_")},
        },
        schema=SPLITS,
    )
