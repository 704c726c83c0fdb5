"""Package exports imported on first use: the one module ``__getattr__``/``__dir__`` pair.

A package lists ``name -> submodule`` and installs the pair; ``package.name`` then imports
the submodule on first access and keeps the value in the package's namespace. Standard
library only, so that ``import rotor_id`` stays free of NumPy.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping

__all__ = ["lazy_exports"]


def lazy_exports(package: str, namespace: dict, exports: Mapping[str, str]) -> tuple[Callable, Callable]:
    """``(__getattr__, __dir__)`` for ``package`` (its ``__name__``), whose ``namespace`` is its
    ``globals()``: each name of ``exports`` is taken from ``package.<exports[name]>`` on first access."""

    def __getattr__(name: str):
        if name in exports:
            value = getattr(importlib.import_module(f".{exports[name]}", package), name)
            namespace[name] = value
            return value
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(exports))

    return __getattr__, __dir__
