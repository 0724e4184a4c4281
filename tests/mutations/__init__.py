"""Weakened decisions that the tests must catch: each ``Mutation`` replaces one exact snippet of one
file under ``src/phygrasp`` in a copy of ``src/`` and runs the named tests against that copy
(``PYTHONPATH`` puts it before the editable install). A mutation is caught when pytest reports a
failed test (exit 1); a collection or usage error (exit 2-5) is not a catch, so a mutation that
only breaks an import proves nothing.

    run(mutation, workdir) -> CompletedProcess   (tests/test_mutations.py asserts exit 1)
    python tests/mutations          every mutation, one line each, exit 1 if any survives

One module per area lists its mutations; ``MUTATIONS`` is all of them.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SRC = REPO / "src"


@dataclass(frozen=True)
class Mutation:
    name: str  # what the weakened program does, as a test id
    path: str  # relative to src/phygrasp
    old: str  # occurs exactly once in the file
    new: str
    tests: tuple[str, ...]  # pytest node ids (or files), relative to the repo


def copy_source(workdir: Path) -> Path:
    """A copy of ``src/`` in ``workdir`` (no bytecode), returned as its root for ``PYTHONPATH``;
    ``workflow/`` beside it is the repository's (the package reads its schemas from there)."""
    root = workdir / "src"
    shutil.copytree(SRC, root, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    (workdir / "workflow").symlink_to(REPO / "workflow")
    return root


def apply(mutation: Mutation, root: Path) -> None:
    """Write ``mutation`` into the copy at ``root``; its snippet must occur exactly once."""
    path = root / "phygrasp" / mutation.path
    text = path.read_text()
    if text.count(mutation.old) != 1:
        raise ValueError(f"{mutation.name}: the snippet occurs {text.count(mutation.old)} times in {mutation.path}")
    path.write_text(text.replace(mutation.old, mutation.new))


def environment(root: Path) -> dict:
    return {**os.environ, "PYTHONPATH": os.pathsep.join([str(root), os.environ.get("PYTHONPATH", "")])}


def run_tests(root: Path, tests: tuple[str, ...]) -> subprocess.CompletedProcess:
    """pytest on ``tests`` with the package at ``root``, stopping at the first failure."""
    command = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-o", "addopts=", *tests]
    return subprocess.run(command, cwd=REPO, env=environment(root), capture_output=True, text=True, timeout=900)


def run(mutation: Mutation, workdir: Path) -> subprocess.CompletedProcess:
    root = copy_source(workdir)
    apply(mutation, root)
    return run_tests(root, mutation.tests)


def _all() -> list[Mutation]:
    from . import labels, metrics_splits, pair_check, simulation

    return [*pair_check.MUTATIONS, *simulation.MUTATIONS, *labels.MUTATIONS, *metrics_splits.MUTATIONS]


MUTATIONS = _all()
