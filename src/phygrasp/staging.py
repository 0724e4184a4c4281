"""A folder written under a temporary name and renamed into place, for caches that concurrent jobs
share: a reader sees the whole folder or none of it.

    staged_folder(target) -> context manager yielding the temporary folder to fill
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def staged_folder(target: Path) -> Iterator[Path]:
    """Yield a new empty folder beside ``target``; when the block ends without an exception, rename
    it to ``target`` (atomic on one file system). The temporary folder is removed in any case.
    OSError when ``target``'s parent cannot be written, or when another writer's ``target`` is
    already in place (the rename refuses a non-empty folder): callers decide whether theirs is
    equivalent."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}-", dir=target.parent))
    try:
        yield tmp
        os.replace(tmp, target)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
