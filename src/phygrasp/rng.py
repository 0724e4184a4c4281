"""Deterministic randomness keyed on content, not on execution order.

Every random draw in the pipeline comes from ``rng_for(seed, *keys)`` with keys that name the
thing being drawn (an object id, an instance id, a stage name). The same config and seed thus give
the same artefacts whatever the shard count, the number of cores or the order jobs run in.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence

import numpy as np


def stable_hash(*keys: object) -> int:
    """A 64-bit hash of ``keys`` that, unlike ``hash()``, is identical across processes."""
    text = "\x1f".join(str(k) for k in keys).encode()
    return int.from_bytes(hashlib.blake2b(text, digest_size=8).digest(), "little")


def rng_for(seed: int, *keys: object) -> np.random.Generator:
    """A generator seeded by ``seed`` and the identity of what is being drawn."""
    digest = hashlib.blake2b("\x1f".join(str(k) for k in keys).encode(), digest_size=16).digest()
    words = np.frombuffer(digest, dtype=np.uint32).tolist()
    return np.random.default_rng(np.random.SeedSequence([int(seed) & 0xFFFFFFFF, *words]))


def shard_members(ids: Sequence[str], shard: int, n_shards: int) -> list[str]:
    """The ids that belong to ``shard``: round-robin over the sorted ids, so shards stay balanced."""
    if not 0 <= shard < n_shards:
        raise ValueError(f"shard {shard} outside 0..{n_shards - 1}")
    return sorted(ids)[shard::n_shards]
