"""The docstring examples of ``rasls.transforms`` (imported under their installed names, so that
compiled kernels are cached once)."""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

import rasls.transforms

WITHOUT_EXAMPLES = {"rasls.transforms.keys": "key names only"}
"""Modules that have no docstring example, and why."""
MODULES = sorted(f"rasls.transforms.{m.name}" for m in pkgutil.iter_modules(
    rasls.transforms.__path__) if f"rasls.transforms.{m.name}" not in WITHOUT_EXAMPLES)


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name: str) -> None:
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0, f"{name} has no docstring example (add one, or list it in "\
        "WITHOUT_EXAMPLES with the reason)"
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"


def test_the_listed_modules_without_examples_exist() -> None:
    names = {f"rasls.transforms.{m.name}" for m in pkgutil.iter_modules(rasls.transforms.__path__)}
    assert set(WITHOUT_EXAMPLES) <= names
