"""Bridge-network inputs as dense arrays: per-object vision features and clouds, per-instance
language features, affordance maps and labelled pairs (ragged, as flat arrays plus offsets).

Instances are those present in GRASPS, LANGUAGE_FEATURES and SPLITS whose object has both a
VISION_FEATURES and a CLOUDS row; the rest are counted in ``dropped``. Feature sizes (D_g, D_l,
the local width) come from the data.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field, replace

import numpy as np
import pyarrow as pa
import torch


def _rows(column: pa.ChunkedArray, n: int, dtype) -> np.ndarray:
    """(n, D) array of a list<scalar> column whose lists all have length D."""
    flat = np.array(column.combine_chunks().flatten(), dtype)
    return flat.reshape(n, -1) if n else flat.reshape(0, 0)


def _nested(column: pa.ChunkedArray, n: int, dtype) -> np.ndarray:
    """(n, P, D) array of a list<list<scalar>> (or list<fixed_size_list>) column."""
    col = column.combine_chunks()
    p = len(col[0]) if n else 0
    return np.array(col.flatten().flatten(), dtype).reshape(n, p, -1)


def _ragged(column: pa.ChunkedArray, dtype, width: int) -> tuple[np.ndarray, np.ndarray]:
    """Flat (M, width) values and (n+1,) offsets of a list<list-of-width> column."""
    col = column.combine_chunks()
    offsets = np.asarray(col.offsets, np.int64)
    offsets = offsets - offsets[0]
    values = np.array(col.flatten().flatten(), dtype).reshape(-1, width)
    return values, offsets


def normalise_xyz(xyz: np.ndarray) -> np.ndarray:
    """Centre each cloud (..., P, 3) on its mean and scale to unit max radius (network input)."""
    centred = xyz - xyz.mean(axis=-2, keepdims=True)
    radius = np.linalg.norm(centred, axis=-1).max(axis=-1)[..., None, None]
    return (centred / np.maximum(radius, 1e-9)).astype(np.float32)


@dataclass
class BridgeData:
    """Everything the bridge network trains and predicts on, aligned by index."""

    instance_ids: list[str]
    object_ids: list[str]  # one per object row below
    instance_object: np.ndarray  # (N,) int64 index into the object arrays
    split: np.ndarray  # (N,) str: train | val | test
    hard: np.ndarray  # (N,) bool
    language: np.ndarray  # (N, D_l) float32
    neutral: np.ndarray | None  # (D_l,) float32: the neutral sentence's feature (no_language variant)
    global_feat: np.ndarray  # (O, D_g) float32
    local_feat: np.ndarray  # (O, P, D_loc) float16
    xyz: np.ndarray  # (O, P, 3) float32, metres, object frame
    normals: np.ndarray  # (O, P, 3) float32, outward unit normals
    affordance: np.ndarray  # (N, P) float32 in [0, 1]; (N, 0) for positives-only data
    pos_pairs: np.ndarray  # (M_pos, 2) int64 cloud indices
    pos_offsets: np.ndarray  # (N+1,) int64: instance k's positives are pos_pairs[o[k]:o[k+1]]
    neg_pairs: np.ndarray  # (M_neg, 2) int64
    neg_offsets: np.ndarray  # (N+1,) int64
    neg_reason: np.ndarray  # (M_neg,) int16 index into GRASP_REASONS: why each negative failed
    dropped: dict = field(default_factory=dict)  # reason -> count of instances left out

    @property
    def n_points(self) -> int:
        return int(self.xyz.shape[1])

    @property
    def dims(self) -> dict:
        """Input sizes read from the data: language, global, local."""
        return {
            "d_language": int(self.language.shape[1]),
            "d_global": int(self.global_feat.shape[1]),
            "d_local": int(self.local_feat.shape[2]),
        }

    def indices(self, split: str | None) -> np.ndarray:
        """Instance indices of ``split`` (all when None), in instance order."""
        return np.arange(len(self.instance_ids)) if split is None else np.flatnonzero(self.split == split)

    def language_for(self, variant: str) -> np.ndarray:
        """(N, D_l) language input of ``variant``: the neutral feature broadcast for no_language."""
        if variant != "no_language":
            return self.language
        if self.neutral is None:
            raise ValueError("variant no_language needs the neutral sentence's feature (neutral_feature=...)")
        if not len(self.language):  # no instance (a challenge set that keeps no twin): its width is unknown
            return np.zeros((0, len(self.neutral)), np.float32)
        if self.neutral.shape != (self.language.shape[1],):
            raise ValueError(
                f"neutral feature has shape {self.neutral.shape}, language features are {self.language.shape[1]}-d"
            )
        return np.broadcast_to(self.neutral.astype(np.float32), self.language.shape)

    def with_negatives(self, reasons: list[str] | None) -> BridgeData:
        """A copy that keeps only the negatives whose reason code is in ``reasons`` (None = all)."""
        if reasons is None:
            return self
        from phygrasp.schemas import GRASP_REASONS

        unknown = set(reasons) - set(GRASP_REASONS)
        if unknown:
            raise ValueError(f"unknown negative reasons {sorted(unknown)}; expected codes of {GRASP_REASONS}")
        keep = np.isin(self.neg_reason, [GRASP_REASONS.index(r) for r in reasons])
        owner = np.repeat(np.arange(len(self.instance_ids)), np.diff(self.neg_offsets))
        counts = np.bincount(owner[keep], minlength=len(self.instance_ids))
        offsets = np.r_[0, np.cumsum(counts)].astype(np.int64)
        return replace(self, neg_pairs=self.neg_pairs[keep], neg_reason=self.neg_reason[keep], neg_offsets=offsets)

    def with_train_fraction(self, fraction: float, seed: int) -> BridgeData:
        """A copy in which only the first ceil(fraction x n) training instances of a seeded
        permutation, rng_for(seed, "bridge", "train_fraction"), keep split "train"; the rest
        become "unused". The subsets are nested (a smaller fraction is a prefix of a larger)."""
        if not 0 < fraction <= 1:
            raise ValueError(f"train fraction {fraction} outside (0, 1]")
        if fraction == 1:
            return self
        from phygrasp.rng import rng_for

        train = rng_for(seed, "bridge", "train_fraction").permutation(self.indices("train"))
        split = self.split.copy()
        split[train[int(np.ceil(fraction * len(train))) :]] = "unused"
        return replace(self, split=split)

    def fingerprint(self) -> str:
        """A short hash of the instance set, splits and shapes (a checkpoint's data identity)."""
        h = hashlib.blake2b(digest_size=8)
        for text in (*self.instance_ids, *self.split.tolist(), str(self.dims), str(self.n_points)):
            h.update(text.encode() + b"\x1f")
        return h.hexdigest()

    @classmethod
    def from_tables(
        cls,
        vision: pa.Table,
        language: pa.Table,
        grasps: pa.Table,
        splits: pa.Table,
        clouds: pa.Table,
        neutral_feature: np.ndarray | None = None,
    ) -> BridgeData:
        """Join VISION_FEATURES, LANGUAGE_FEATURES, GRASPS, SPLITS and CLOUDS tables (each may be
        several shards concatenated) into aligned arrays, instances sorted by id."""
        v_ids = vision.column("object_id").to_pylist()
        c_ids = clouds.column("object_id").to_pylist()
        objects = sorted(set(v_ids) & set(c_ids))
        obj_index = {o: k for k, o in enumerate(objects)}
        c_pos = {o: k for k, o in enumerate(c_ids)}
        v_pos = {o: k for k, o in enumerate(v_ids)}
        v_rows = np.array([v_pos[o] for o in objects], np.int64)
        c_rows = np.array([c_pos[o] for o in objects], np.int64)
        vision, clouds = vision.take(v_rows), clouds.take(c_rows)
        n_obj = len(objects)
        global_feat = _rows(vision.column("global"), n_obj, np.float32)
        local_feat = _nested(vision.column("local"), n_obj, np.float16)
        xyz = _nested(clouds.column("xyz"), n_obj, np.float32)
        normals = _nested(clouds.column("normals"), n_obj, np.float32)
        if local_feat.shape[:2] != xyz.shape[:2]:
            raise ValueError(f"local features {local_feat.shape[:2]} not aligned with clouds {xyz.shape[:2]}")

        l_ids = language.column("instance_id").to_pylist()
        s_ids = splits.column("instance_id").to_pylist()
        g_ids = grasps.column("instance_id").to_pylist()
        g_obj = grasps.column("object_id").to_pylist()
        l_pos, s_pos = {i: k for k, i in enumerate(l_ids)}, {i: k for k, i in enumerate(s_ids)}
        dropped: dict[str, int] = {}
        keep = []
        for k, (iid, oid) in enumerate(zip(g_ids, g_obj)):
            reason = (
                "no_language"
                if iid not in l_pos
                else "no_split"
                if iid not in s_pos
                else "no_object_features"
                if oid not in obj_index
                else None
            )
            if reason:
                dropped[reason] = dropped.get(reason, 0) + 1
            else:
                keep.append(k)
        keep.sort(key=lambda k: g_ids[k])
        grasps = grasps.take(np.array(keep, np.int64))
        ids = [g_ids[k] for k in keep]
        n = len(ids)
        lang = _rows(language.take(np.array([l_pos[i] for i in ids], np.int64)).column("feature"), n, np.float32)
        sp = splits.take(np.array([s_pos[i] for i in ids], np.int64))
        pos_pairs, pos_off = _ragged(grasps.column("pos_index"), np.int64, 2)
        from phygrasp.schemas import GRASP_REASONS

        if "neg_index" in grasps.column_names:
            neg_pairs, neg_off = _ragged(grasps.column("neg_index"), np.int64, 2)
            code = {r: k for k, r in enumerate(GRASP_REASONS)}
            reasons = grasps.column("neg_reason").combine_chunks().flatten().to_pylist()
            neg_reason = np.array([code[r] for r in reasons], np.int16)
        else:  # positives only (FORCE_GRASPS: the force head trains on them alone)
            neg_pairs, neg_off, neg_reason = (
                np.zeros((0, 2), np.int64),
                np.zeros(n + 1, np.int64),
                np.zeros(0, np.int16),
            )
        return cls(
            instance_ids=ids,
            object_ids=objects,
            instance_object=np.array([obj_index[g_obj[k]] for k in keep], np.int64),
            split=np.array(sp.column("split").to_pylist(), dtype=object).astype(str),
            hard=np.array(sp.column("hard").to_pylist(), bool),
            language=lang,
            neutral=None if neutral_feature is None else np.asarray(neutral_feature, np.float32).ravel(),
            global_feat=global_feat,
            local_feat=local_feat,
            xyz=xyz,
            normals=normals,
            affordance=(
                _rows(grasps.column("affordance"), n, np.float32)
                if "affordance" in grasps.column_names
                else np.zeros((n, 0), np.float32)
            ),
            pos_pairs=pos_pairs,
            pos_offsets=pos_off,
            neg_pairs=neg_pairs,
            neg_offsets=neg_off,
            neg_reason=neg_reason,
            dropped=dropped,
        )


def sample_batch(
    data: BridgeData, batch: np.ndarray, rng: np.random.Generator, n_points: int, n_pairs: int
) -> dict[str, np.ndarray]:
    """Training indices for the instances ``batch``: per instance ``n_points`` uniform cloud
    points for the affordance loss and ``n_pairs`` positive and ``n_pairs`` negative labelled
    pairs (drawn with replacement; an instance without negatives gets zero-weight pairs). Each
    pair's order is swapped with probability 1/2, since (p1, p2) and (p2, p1) are one grasp.

    Returns ``points`` (B, n_points + 4 n_pairs) cloud indices laid out as [affordance points,
    pos first, pos second, neg first, neg second] and ``pair_weight`` (B, 2 n_pairs) 1/0 masks."""
    b = len(batch)
    total = data.n_points
    points = rng.integers(0, total, size=(b, n_points))
    parts, weights = [], []
    for pairs, offsets in ((data.pos_pairs, data.pos_offsets), (data.neg_pairs, data.neg_offsets)):
        start, count = offsets[batch], offsets[batch + 1] - offsets[batch]
        pick = start[:, None] + np.floor(rng.random((b, n_pairs)) * np.maximum(count, 1)[:, None]).astype(np.int64)
        has = count > 0
        chosen = pairs[np.where(has[:, None], pick, 0)] if len(pairs) else np.zeros((b, n_pairs, 2), np.int64)
        swap = rng.random((b, n_pairs)) < 0.5
        chosen = np.where(swap[..., None], chosen[..., ::-1], chosen)
        parts += [chosen[..., 0], chosen[..., 1]]
        weights.append(np.repeat(has[:, None], n_pairs, axis=1).astype(np.float32))
    return {"points": np.concatenate([points, *parts], axis=1), "pair_weight": np.concatenate(weights, axis=1)}


class DeviceInputs:
    """The network's inputs for one variant as tensors on ``device`` (gathered per batch)."""

    def __init__(self, data: BridgeData, variant: str, device: torch.device):
        self.device = device

        def tensor(array, dtype):  # shares the numpy buffer on the CPU (the local features are the bulk)
            return torch.as_tensor(np.ascontiguousarray(array, dtype=dtype), device=device)

        self.language = tensor(data.language_for(variant), np.float32)
        self.global_feat = tensor(data.global_feat, np.float32)
        self.local_feat = tensor(data.local_feat, np.float16)
        self.xyz = tensor(normalise_xyz(data.xyz), np.float32)
        self.affordance = tensor(data.affordance, np.float32)
        self.instance_object = tensor(data.instance_object, np.int64)

    def gather(self, batch: np.ndarray, points: np.ndarray | None = None) -> tuple[torch.Tensor, ...]:
        """(language (B, D_l), global (B, D_g), local (B, M, D_loc), xyz (B, M, 3)) of instances
        ``batch`` at cloud indices ``points`` (B, M); all points when None."""
        b = torch.from_numpy(np.asarray(batch, np.int64)).to(self.device)
        obj = self.instance_object[b]
        if points is None:
            return self.language[b], self.global_feat[obj], self.local_feat[obj], self.xyz[obj]
        pts = torch.from_numpy(np.asarray(points, np.int64)).to(self.device)
        return self.language[b], self.global_feat[obj], self.local_feat[obj[:, None], pts], self.xyz[obj[:, None], pts]


GRASP_COLUMNS = [
    "instance_id",
    "object_id",
    "pos_index",
    "neg_index",
    "neg_reason",
    "affordance",
]  # what training reads


def load_bridge_data(vision, language, grasps, splits, clouds, neutral=None) -> BridgeData:
    """:meth:`BridgeData.from_tables` from artefact paths (lists of shard files; ``splits`` and
    ``neutral`` single files), each checked against its schema."""
    from phygrasp.features.language import read_language_features
    from phygrasp.schemas import CLOUDS, GRASPS, LANGUAGE_FEATURES, SPLITS, VISION_FEATURES, read_table, read_tables

    neutral_feature = read_language_features(neutral)[1][0] if neutral else None
    return BridgeData.from_tables(
        read_tables(vision, VISION_FEATURES),
        read_tables(language, LANGUAGE_FEATURES),
        read_tables(grasps, GRASPS, columns=GRASP_COLUMNS),
        read_table(splits, SPLITS),
        read_tables(clouds, CLOUDS, columns=["object_id", "xyz", "normals"]),
        neutral_feature=neutral_feature,
    )


def bridge_inputs(
    xyz: np.ndarray,
    normals: np.ndarray,
    global_feat: np.ndarray,
    local_feat: np.ndarray,
    language: np.ndarray,
    neutral: np.ndarray | None,
):
    """A one-instance, one-object ``BridgeData`` (no labels) for ``predict_pairs``."""
    empty, offsets = np.zeros((0, 2), np.int64), np.zeros(2, np.int64)
    return BridgeData(
        instance_ids=["query"],
        object_ids=["query"],
        instance_object=np.zeros(1, np.int64),
        split=np.array(["test"]),
        hard=np.zeros(1, bool),
        language=language.reshape(1, -1).astype(np.float32),
        neutral=neutral,
        global_feat=global_feat.reshape(1, -1).astype(np.float32),
        local_feat=local_feat.reshape(1, *local_feat.shape[-2:]).astype(np.float16),
        xyz=xyz[None].astype(np.float32),
        normals=normals[None].astype(np.float32),
        affordance=np.zeros((1, len(xyz)), np.float32),
        pos_pairs=empty,
        pos_offsets=offsets,
        neg_pairs=empty,
        neg_offsets=offsets,
        neg_reason=np.zeros(0, np.int16),
    )
