"""Names a module exports but imports only on first use (PEP 562's module ``__getattr__``).

A command module or a package that re-exports torch-backed functions would load torch on
import; with :func:`lazy_exports` it loads each home module the first time one of its names is
read, so ``--help`` and a refused key answer at once.

Example:
    >>> __getattr__ = lazy_exports("demo", {"json": ("dumps",)})
    >>> __getattr__("dumps")([1])
    '[1]'
    >>> __getattr__("loads")
    Traceback (most recent call last):
    ...
    AttributeError: module 'demo' has no attribute 'loads'
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping, Sequence
from typing import Any

__all__ = ["lazy_exports"]


def lazy_exports(module: str, homes: Mapping[str, Sequence[str]]) -> Callable[[str], Any]:
    """A module ``__getattr__`` for ``module`` that imports ``homes``' keys (module names) on
    the first use of one of the names listed under them."""
    home_of = {name: home for home, names in homes.items() for name in names}

    def __getattr__(name: str) -> Any:
        if name in home_of:
            return getattr(importlib.import_module(home_of[name]), name)
        raise AttributeError(f"module {module!r} has no attribute {name!r}")

    return __getattr__
