"""Every Parquet artefact's Arrow schema, defined once.

Conventions:
- Lengths in metres, masses in kg, forces in N, densities in kg/m^3; the object frame is z-up
  (gravity along -z), as produced by ``phygrasp.objects``.
- Per-part values are ``list<...>`` columns aligned with ``part_names``.
- Fixed-size vectors are Arrow fixed-size lists: ``vec3`` (x, y, z) and ``mat3`` (row-major 3x3).
- Each table carries ``schema.metadata[b"phygrasp.schema"]`` = its name and version, so readers
  can refuse a stale artefact with a clear message.
"""

from __future__ import annotations

import pyarrow as pa
import pyarrow.parquet as pq

vec3 = pa.list_(pa.float64(), 3)
mat3 = pa.list_(pa.float64(), 9)


def _schema(name: str, version: int, fields: list[pa.Field]) -> pa.Schema:
    return pa.schema(fields, metadata={b"phygrasp.schema": f"{name}/{version}".encode()})


OBJECTS = _schema(
    "objects",
    1,
    [
        pa.field("object_id", pa.string(), nullable=False),
        pa.field("category", pa.string(), nullable=False),
        pa.field("source", pa.string(), nullable=False),  # "synthetic" | "partnet" | "meshes"
        pa.field("model_id", pa.string()),  # PartNet / generator model id; meshes: the path under objects.meshes.root
        pa.field("split", pa.string()),  # PartNet's train/val/test if stats/ lists it, else null
        pa.field("scale", pa.float64()),  # factor applied to the source meshes to reach metres
        pa.field("n_parts", pa.int32(), nullable=False),
        pa.field("part_names", pa.list_(pa.string()), nullable=False),
        pa.field("part_mesh_paths", pa.list_(pa.string()), nullable=False),  # relative to the table's folder
        pa.field("part_watertight", pa.list_(pa.bool_()), nullable=False),
        # "mesh": signed volume of the closed mesh; "convex_hull": fallback for non-watertight parts
        pa.field("part_volume_method", pa.list_(pa.string()), nullable=False),
        pa.field("part_volume", pa.list_(pa.float64()), nullable=False),  # m^3
        pa.field("part_centroid", pa.list_(vec3), nullable=False),  # m, volume centroid
        # inertia about the part's own centroid at unit density (kg m^2 per kg/m^3); scale by density
        pa.field("part_unit_inertia", pa.list_(mat3), nullable=False),
        pa.field("part_area", pa.list_(pa.float64()), nullable=False),  # m^2
        pa.field("bounds_min", vec3, nullable=False),
        pa.field("extents", vec3, nullable=False),  # bounding-box extents, m
    ],
)

REJECTS = _schema(
    "rejects",
    1,
    [
        pa.field("id", pa.string(), nullable=False),  # object_id or instance_id
        pa.field("stage", pa.string(), nullable=False),
        pa.field("reason", pa.string(), nullable=False),  # a short code, see each stage's docs
        pa.field("detail", pa.string()),  # human-readable explanation
    ],
)

INSTANCES = _schema(
    "instances",
    1,
    [
        pa.field("instance_id", pa.string(), nullable=False),  # "<object_id>:<config_index>"
        pa.field("object_id", pa.string(), nullable=False),
        pa.field("category", pa.string(), nullable=False),
        pa.field("config_index", pa.int32(), nullable=False),
        pa.field("part_names", pa.list_(pa.string()), nullable=False),
        pa.field("part_material", pa.list_(pa.string()), nullable=False),
        pa.field("part_friction", pa.list_(pa.float64()), nullable=False),
        pa.field("part_density", pa.list_(pa.float64()), nullable=False),
        pa.field("part_fragility", pa.list_(pa.int8()), nullable=False),  # 1 very fragile .. 5 very tough
        pa.field("part_max_force", pa.list_(pa.float64()), nullable=False),  # N, max normal force
        pa.field("has_preference", pa.bool_(), nullable=False),
        # grasp preference per part, sums to 1 (uniform when has_preference is false)
        pa.field("part_preference", pa.list_(pa.float64()), nullable=False),
        pa.field("part_mass", pa.list_(pa.float64()), nullable=False),  # kg
        pa.field("mass", pa.float64(), nullable=False),  # kg
        pa.field("com", vec3, nullable=False),  # m, object frame
        pa.field("inertia", mat3, nullable=False),  # kg m^2 about the COM, object-frame axes
    ],
)


# --- surface point clouds (per object; geometry only) -------------------------------------------
vec3f = pa.list_(pa.float32(), 3)

CLOUDS = _schema(
    "clouds",
    1,
    [
        pa.field("object_id", pa.string(), nullable=False),
        pa.field("xyz", pa.list_(vec3f), nullable=False),  # (n_points, 3), m, object frame
        pa.field("normals", pa.list_(vec3f), nullable=False),  # (n_points, 3), outward unit normals
        pa.field("part_index", pa.list_(pa.int16()), nullable=False),  # (n_points,), index into part_names
    ],
)

# --- analytical grasp labels (per instance; docs/force-model.md) --------------------------------
# One reason code per candidate pair, in this order (GRASPS.reason_counts has one field each).
GRASP_REASONS = (
    "feasible",  # holds against every external wrench at the grip force, within part limits
    "grip_force_exceeded",  # the least squeeze s* that holds exceeds the grip force F
    "fragility_exceeded",  # at squeeze F a contacted part gets more than its max normal force
    "force_infeasible",  # no finite squeeze holds (solver certificate of infeasibility)
    "solver_failure",  # solver returned neither a solution nor an infeasibility certificate
    "too_wide",  # width > gripper.max_width
    "too_narrow",  # width < gripper.min_width
    "not_antipodal",  # closing axis outside a contact's friction cone (Nguyen)
    "no_exit_hit",  # the ray found no exit of the object beyond p1
    "grazing",  # the farthest hit beyond p1 is tangential to the ray
    "bad_exit",  # the farthest hit beyond p1 is an entry (open or inverted mesh)
    "interior_contact",  # p1 lies inside another part's material
    "pad_collision",  # a finger pad touching its contact overlaps the surface elsewhere (groove, thin rim)
)
idx2 = pa.list_(pa.int32(), 2)  # (i, j) cloud point indices of (p1, p2)
part2 = pa.list_(pa.int16(), 2)  # (part of p1, part of p2)


def _pair_fields(prefix: str) -> list[pa.Field]:
    """The per-pair columns of one pair set (``pos`` or ``neg``): lists aligned across columns."""
    return [
        pa.field(f"{prefix}_index", pa.list_(idx2), nullable=False),  # nearest cloud points to p1, p2
        pa.field(f"{prefix}_p1", pa.list_(vec3), nullable=False),  # m, exact contact of finger 1
        pa.field(f"{prefix}_p2", pa.list_(vec3), nullable=False),  # m, exact contact of finger 2 (ray exit)
        pa.field(f"{prefix}_n1", pa.list_(vec3f), nullable=False),  # outward unit surface normal at p1
        pa.field(f"{prefix}_n2", pa.list_(vec3f), nullable=False),  # outward unit surface normal at p2
        pa.field(f"{prefix}_part", pa.list_(part2), nullable=False),  # index into part_names
        pa.field(f"{prefix}_width", pa.list_(pa.float32()), nullable=False),  # m, |p2 - p1|
    ]


GRASPS = _schema(
    "grasps",
    2,
    [
        pa.field("instance_id", pa.string(), nullable=False),
        pa.field("object_id", pa.string(), nullable=False),
        *_pair_fields("pos"),
        pa.field("pos_margin", pa.list_(pa.float32()), nullable=False),  # grip force / least squeeze s* (>= 1)
        # N, the admissible squeeze interval (docs/force-model.md §5.1): s_min = s*, the least squeeze holding
        # every wrench; its end min(s_max, gripper.max_force), s_max the largest squeeze at which every wrench is
        # held within the parts' limits (NaN where the end is not to be trusted)
        pa.field("pos_squeeze_min", pa.list_(pa.float32()), nullable=False),
        pa.field("pos_squeeze_max", pa.list_(pa.float32()), nullable=False),
        *_pair_fields("neg"),
        pa.field("neg_reason", pa.list_(pa.string()), nullable=False),  # a GRASP_REASONS code per negative
        # per cloud point (n_points,), in [0, 1]: normalised sum of Gaussians at all positive contacts
        pa.field("affordance", pa.list_(pa.float32()), nullable=False),
        # candidates per reason code (sums to n_candidates)
        pa.field(
            "reason_counts", pa.struct([pa.field(r, pa.int32(), nullable=False) for r in GRASP_REASONS]), nullable=False
        ),
        pa.field("n_candidates", pa.int32(), nullable=False),
        pa.field("n_positive", pa.int32(), nullable=False),  # feasible candidates before keeping a subset
        pa.field("n_solves", pa.int32(), nullable=False),  # SOCP solves spent on this instance
        pa.field("solve_time_s", pa.float64(), nullable=False),  # seconds inside the solver
        pa.field("label_time_s", pa.float64(), nullable=False),  # seconds for the whole instance
    ],
)

# force-aware labels (docs/force-model.md §5.2): the positives at SOME squeeze up to gripper.max_force
FORCE_GRASPS = _schema(
    "force_grasps",
    2,
    [
        pa.field("instance_id", pa.string(), nullable=False),
        pa.field("object_id", pa.string(), nullable=False),
        *_pair_fields("pos"),  # a random subset of up to max_pairs of the admissible candidates
        pa.field("pos_squeeze_min", pa.list_(pa.float32()), nullable=False),  # N, s* of each
        pa.field("pos_squeeze_max", pa.list_(pa.float32()), nullable=False),  # N, min(s_max, max_force)
        # a random subset of up to max_pairs of the force-checked candidates that hold at no squeeze
        # up to max_force (every reached candidate that is not admissible; solver failures left out)
        *_pair_fields("neg"),
        pa.field("n_admissible", pa.int32(), nullable=False),  # candidates that hold at some squeeze <= max_force
        pa.field("n_at_grip", pa.int32(), nullable=False),  # of them, those that hold at the grip force
        pa.field("n_crushed_at_grip", pa.int32(), nullable=False),  # of them, those that hold only below it
    ],
)

# --- language: paragraphs and summaries (per instance), splits and the hard set ------------------
LANGUAGE = _schema(
    "language",
    1,
    [
        pa.field("instance_id", pa.string(), nullable=False),
        pa.field("paragraph", pa.string(), nullable=False),  # deterministic input paragraph
        pa.field("summary", pa.string()),  # null when the backend failed for this instance or it was dropped
        pa.field("backend", pa.string(), nullable=False),  # rules | local | openai
        pa.field("model", pa.string(), nullable=False),  # model name ("rules/1" for rules)
        pa.field("prompt_hash", pa.string(), nullable=False),  # sha256 of the summary prompt messages
        # "ok" | "failed: <why>" | unfaithful (phygrasp.language.faithfulness): "replaced: <claims>" (the
        # rules summary instead), "unfaithful: <claims>" (kept), "dropped: <claims>" (null summary)
        pa.field("status", pa.string(), nullable=False),
    ],
)

SPLITS = _schema(
    "splits",
    1,
    [
        pa.field("instance_id", pa.string(), nullable=False),
        pa.field("object_id", pa.string(), nullable=False),
        pa.field("split", pa.string(), nullable=False),  # train | val | test | test_spare (language.splits.SPARE)
        pa.field("hard", pa.bool_(), nullable=False),  # in its split's hard set (test and val rows only)
        pa.field("judge_answer", pa.string()),  # A | B | unknown | unparseable | failed; null on train
        pa.field("judge_backend", pa.string()),  # rules | local | openai; null on train
        pa.field("judge_score", pa.float64()),  # rules backend: the five-cue score in [0, 1]
        pa.field("judge_reply", pa.string()),  # LLM backends: the raw final reply, or the failure
    ],
)

# the challenge set's twins (phygrasp.materials.challenge): which instances Table IV-sim scores, and why not
CHALLENGE_TWINS = _schema(
    "challenge_twins",
    1,
    [
        pa.field("instance_id", pa.string(), nullable=False),
        pa.field("object_id", pa.string(), nullable=False),
        pa.field("category", pa.string(), nullable=False),
        pa.field("pattern", pa.string(), nullable=False),  # fragile_body | slippery_body | heavy_end
        pa.field("twin", pa.int32(), nullable=False),  # the twin pair's index within object and pattern
        pa.field("condition", pa.string(), nullable=False),  # normal | challenging
        pa.field("feasible_rate", pa.float64()),  # labelled: n_positive / n_candidates; null when rejected
        pa.field("label_reason", pa.string()),  # the labeller's reject reason; null when labelled
        pa.field("kept", pa.bool_(), nullable=False),  # the twin pair is scored
        pa.field("reason", pa.string()),  # why not: normal_unlabelled | challenging_unlabelled | not_challenging
    ],
)

# --- features: frozen-encoder features (vision per object, language per instance) ---------------
VISION_FEATURES = _schema(
    "vision_features",
    1,
    [
        pa.field("object_id", pa.string(), nullable=False),
        pa.field("global", pa.list_(pa.float32()), nullable=False),  # (D_g,) pooled classifier-encoder feature
        # (n_points, D_l) per-point segmenter-decoder features, rows aligned with the CLOUDS row's xyz
        pa.field("local", pa.list_(pa.list_(pa.float16())), nullable=False),
    ],
)

# metadata also carries phygrasp.model, phygrasp.layer, phygrasp.pooling (see phygrasp.features.language)
LANGUAGE_FEATURES = _schema(
    "language_features",
    1,
    [
        pa.field("instance_id", pa.string(), nullable=False),
        pa.field("feature", pa.list_(pa.float32()), nullable=False),  # (D_l,) pooled LM hidden state
    ],
)

# --- simulation: one row per simulated grasp trial (phygrasp.simulation) ---------------------------
# One outcome code per trial (SIM_TRIALS.reason); only "success" is a held grasp.
TRIAL_REASONS = (
    "success",  # lifted and held, never slipping nor breaking a part
    "slipped",  # moved more than max_slip or turned more than max_rotation_deg in the palm frame
    "broke",  # a part's peak pad push exceeded its part_max_force
    "collision_on_approach",  # a pad overlaps the object in the pose before closing
    "too_wide",  # width > the gripper's opening (not simulated)
    "too_narrow",  # width < its closed width (not simulated)
    "sim_error",  # an exception or a non-finite state
    # approach checked and clear, not stepped further: an earlier rank of the same instance
    # succeeded, so no top-k success depends on it (evaluation.stop_after_success)
    "after_success",
)
SIM_TRIALS = _schema(
    "sim_trials",
    2,
    [
        pa.field("instance_id", pa.string(), nullable=False),
        pa.field("method", pa.string(), nullable=False),  # analytical | physics_blind | contact_graspnet | phygrasp...
        pa.field("rank", pa.int32(), nullable=False),  # 0 = the method's top-ranked pair
        pa.field("success", pa.bool_(), nullable=False),
        pa.field("reason", pa.string(), nullable=False),
        pa.field("max_force_per_part", pa.list_(pa.float64()), nullable=False),  # N, peak pad push per part
        pa.field("lift_height", pa.float64(), nullable=False),  # m the object rose during lift + hold
        pa.field("grip_force", pa.float64(), nullable=False),  # N, the squeeze the trial closed with
        pa.field("duration_s", pa.float64(), nullable=False),  # wall-clock seconds of the trial
    ],
)

# --- bridge network: ranked grasp pairs, predicted maps, map metrics (phygrasp.network) ------------
PREDICTIONS = _schema(
    "predictions",
    1,
    [
        pa.field("instance_id", pa.string(), nullable=False),
        pa.field("rank", pa.int32(), nullable=False),  # 0 = top-1
        pa.field("i", pa.int32(), nullable=False),  # cloud index of finger 1 (the anchor)
        pa.field("j", pa.int32(), nullable=False),  # cloud index of finger 2 (the partner)
        pa.field("p1", vec3, nullable=False),  # m, object frame: the cloud point i
        pa.field("p2", vec3, nullable=False),  # m, the cloud point j
        pa.field("n1", vec3, nullable=False),  # outward unit normal at p1
        pa.field("n2", vec3, nullable=False),  # outward unit normal at p2
        pa.field("width", pa.float64(), nullable=False),  # m, |p2 - p1|
        pa.field("affordance_i", pa.float64(), nullable=False),  # predicted map at i
        pa.field("affordance_j", pa.float64(), nullable=False),  # predicted map at j
        pa.field("match_prob", pa.float64(), nullable=False),  # pair classifier, both finger orders
        pa.field("score", pa.float64(), nullable=False),  # ranking score = match_prob * mean affordance
    ],
)

PREDICTED_AFFORDANCE = _schema(
    "predicted_affordance",
    1,
    [
        pa.field("instance_id", pa.string(), nullable=False),
        pa.field("affordance", pa.list_(pa.float32()), nullable=False),  # (n_points,) in [0, 1], CLOUDS order
    ],
)

# per instance and method (a network variant, or a baseline map such as physics_blind); metrics.py
AFFORDANCE_METRICS = _schema(
    "affordance_metrics",
    1,
    [
        pa.field("method", pa.string(), nullable=False),
        pa.field("instance_id", pa.string(), nullable=False),
        pa.field("kld", pa.float64(), nullable=False),
        pa.field("sim", pa.float64(), nullable=False),
        pa.field("auc_judd", pa.float64()),  # null-able: nan without fixations
    ],
)

# --- evaluation: ranked contact pairs of one method, the input of its trials (phygrasp.evaluation) --
RANKED_PAIRS = _schema(
    "ranked_pairs",
    1,
    [
        pa.field("instance_id", pa.string(), nullable=False),
        pa.field("rank", pa.int32(), nullable=False),  # 0 = the method's best pair
        pa.field("p1", vec3, nullable=False),  # m, object frame: contact of finger 1
        pa.field("p2", vec3, nullable=False),  # m, contact of finger 2
        pa.field("n1", vec3, nullable=False),  # outward unit surface normal at p1
        pa.field("n2", vec3, nullable=False),  # outward unit surface normal at p2
        pa.field("score", pa.float64(), nullable=False),  # the method's own score (see evaluation.methods)
    ],
)

# a method that sets its own grip force: its ranked pairs and the squeeze each is to close with
FORCED_PAIRS = _schema(
    "forced_pairs",
    1,
    [*RANKED_PAIRS, pa.field("grip_force", pa.float64(), nullable=False)],  # N
)

# Table V's test set (phygrasp.evaluation.force_table): force-labelled instances of the test objects
FORCE_TEST = _schema(
    "force_test",
    1,
    [
        pa.field("instance_id", pa.string(), nullable=False),
        pa.field("object_id", pa.string(), nullable=False),
        pa.field("heavy", pa.bool_(), nullable=False),  # the grip force holds no candidate
        pa.field("fragile", pa.bool_(), nullable=False),  # some candidate holds only below the grip force
    ],
)

# the squeeze interval of the pair each Table V method grasps an instance by (N)
FORCE_INTERVALS = _schema(
    "force_intervals",
    2,
    [
        pa.field("instance_id", pa.string(), nullable=False),
        pa.field("i", pa.int32(), nullable=False),  # cloud index nearest the pair's p1 (a force head's input)
        pa.field("j", pa.int32(), nullable=False),  # cloud index nearest p2
        pa.field("s_min", pa.float64(), nullable=False),
        pa.field("end", pa.float64(), nullable=False),  # min(s_max, gripper.max_force)
    ],
)

# --- VGN baseline: one TSDF volume per object (phygrasp.baselines.vgn.tsdf) ---------------------------------
VGN_TSDF = _schema(
    "vgn_tsdf",
    1,
    [
        pa.field("object_id", pa.string(), nullable=False),
        # (R^3,) C order [i, j, k] along (x, y, z), in [-1, 1]: +1 free, 0 surface, -1 inside/occluded
        pa.field("tsdf", pa.list_(pa.float32()), nullable=False),
        pa.field("resolution", pa.int32(), nullable=False),  # R voxels per side
        pa.field("origin", vec3, nullable=False),  # m, object frame: the workspace's min corner
        pa.field(
            "voxel_size", pa.float64(), nullable=False
        ),  # m; voxel ijk's centre = origin + (ijk + 0.5) * voxel_size
    ],
)


# --- reading and writing the tables above ----------------------------------------------------------


def write_table(table: pa.Table, path, schema: pa.Schema, **kwargs) -> None:
    """Write ``table`` cast to ``schema`` (so column order and types never drift), atomically."""
    import os

    table = table.select(schema.names).cast(schema)
    tmp = f"{path}.tmp-{os.getpid()}"
    pq.write_table(table, tmp, **kwargs)
    os.replace(tmp, path)


def read_table(path, schema: pa.Schema, columns=None) -> pa.Table:
    """Read an artefact (only ``columns`` when given: the others are never decoded) and check it
    was written with ``schema``'s name and version."""
    want = schema.metadata[b"phygrasp.schema"]
    got = (pq.read_schema(path).metadata or {}).get(b"phygrasp.schema")
    if got != want:
        raise ValueError(
            f"{path}: expected schema {want.decode()}, found {got.decode() if got else 'none'}; rerun the stage that writes it"
        )
    return pq.read_table(path, columns=columns)


def read_tables(paths, schema: pa.Schema, columns=None, keep_ids=None, id_column: str | None = None) -> pa.Table:
    """Concatenate shard files of one schema; optionally only ``columns`` and only the rows whose
    id (the schema's first column unless ``id_column``) is in ``keep_ids``."""
    import pyarrow.compute as pc

    key = id_column or schema.names[0]
    wanted = None if columns is None else list(dict.fromkeys([*columns, *([key] if keep_ids is not None else [])]))
    keep = None if keep_ids is None else pa.array(keep_ids)
    tables = []
    for p in paths:  # filter shard by shard, so only the kept rows of each are ever held together
        table = read_table(p, schema, wanted)
        if keep is not None:  # cast: an empty id list has no type of its own
            table = table.filter(pc.is_in(table.column(key), value_set=keep.cast(table.column(key).type)))
        tables.append(table)
    table = pa.concat_tables(tables) if tables else schema.empty_table()
    return table.select(columns) if columns else table


def merge_shards(paths, out, schema: pa.Schema, sort_key: str) -> int:
    """Concatenate shard files of one schema into ``out``, sorted by ``sort_key``; returns the row count."""
    merged = read_tables(paths, schema).sort_by(sort_key)
    write_table(merged, out, schema)
    return merged.num_rows
