"""The docstring examples of ``rasls.transforms`` (imported under their installed names, so that
compiled kernels are cached once)."""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

import rasls.transforms

MODULES = sorted(f"rasls.transforms.{m.name}" for m in pkgutil.iter_modules(
    rasls.transforms.__path__))


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name: str) -> None:
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"
