"""A persistent reply cache: one JSON file per (backend, model, prompt), safe for concurrent writers.

Keys are ``sha256(backend, model, canonical prompt JSON)``; a file is written to a temporary name
and renamed into place (atomic on POSIX), so parallel jobs and a crash mid-write never leave a torn
entry, and two writers of the same key write the same content. Only successful replies are stored,
so a rerun retries failures and repeats no successful request.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path


def cache_key(backend: str, model: str, messages: list[dict]) -> str:
    """sha256 hex of the backend, the model name and the prompt messages."""
    blob = json.dumps([backend, model, messages], sort_keys=True, separators=(",", ":"), ensure_ascii=False)
    return hashlib.sha256(blob.encode()).hexdigest()


class ReplyCache:
    """Replies under ``root/<key[:2]>/<key>.json``; ``root=None`` disables caching."""

    def __init__(self, root: Path | str | None):
        self.root = Path(root) if root is not None else None

    def _path(self, key: str) -> Path:
        return self.root / key[:2] / f"{key}.json"

    def get(self, key: str) -> str | None:
        """The cached reply for ``key``, or None (also for an unreadable entry)."""
        if self.root is None:
            return None
        try:
            return json.loads(self._path(key).read_text())["reply"]
        except (OSError, ValueError, KeyError, TypeError):
            return None

    def put(self, key: str, reply: str, **meta) -> None:
        """Store ``reply`` (and small provenance fields) for ``key``, atomically."""
        if self.root is None:
            return
        path = self._path(key)
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{key[:8]}-", suffix=".tmp")
        with os.fdopen(fd, "w") as fh:
            json.dump({"reply": reply, **meta}, fh)
        os.replace(tmp, path)
