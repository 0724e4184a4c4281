"""Package entry points that load on first use (PEP 562), so importing one module of a package
does not import the rest of it.

    lazy_exports(package, {name: submodule}) -> (__getattr__, __dir__, __all__) for its __init__

Each workflow job is a fresh Python process: a job that needs ``phygrasp.grasps.pair_check``
(training, inference) should not pay for the labeller's trimesh, scipy and clarabel
(bench/bench_startup.py measures the start-up of every job script).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable


def lazy_exports(
    package: str, exports: dict[str, str]
) -> tuple[Callable[[str], object], Callable[[], list[str]], list[str]]:
    """``__getattr__``, ``__dir__`` and ``__all__`` (the exported names, sorted) for ``package``
    whose attribute ``name`` is ``exports[name]`` (a submodule, relative to ``package``)'s
    attribute of that name, imported on first access and then kept as a module attribute."""

    def __getattr__(name: str):
        if name not in exports:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f"{package}.{exports[name]}"), name)
        setattr(importlib.import_module(package), name, value)
        return value

    def __dir__() -> list[str]:
        return sorted({*exports, *vars(importlib.import_module(package))})

    return __getattr__, __dir__, sorted(exports)
