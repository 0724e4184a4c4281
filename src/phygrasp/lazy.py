"""Package entry points that load on first use (PEP 562), so importing one module of a package
does not import the rest of it.

    lazy_exports(package, {name: submodule}) -> (__getattr__, __dir__) for the package's __init__

Each workflow job is a fresh Python process: a job that needs ``phygrasp.grasps.pair_check``
should not pay for the labeller's trimesh, scipy and clarabel, nor ``merge_trials`` for
``phygrasp.objects``' meshes (bench/bench_startup.py measures the start-up of every job script).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable


def lazy_exports(package: str, exports: dict[str, str]) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """``__getattr__`` and ``__dir__`` for ``package`` whose attribute ``name`` is
    ``exports[name]`` (a submodule, relative to ``package``)'s attribute of that name, imported on
    first access and then kept as a module attribute."""

    def __getattr__(name: str):
        if name not in exports:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f"{package}.{exports[name]}"), name)
        setattr(importlib.import_module(package), name, value)
        return value

    def __dir__() -> list[str]:
        return sorted({*exports, *vars(importlib.import_module(package))})

    return __getattr__, __dir__
