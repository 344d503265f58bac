"""``key=value`` command-line arguments, as the RASLS command lines take them."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

_TRUE_WORDS = ("true", "1")
_FALSE_WORDS = ("false", "0")


class UsageError(ValueError):
    """A command line names an unknown key, repeats or lacks one, or has a malformed value."""


def parse_list(text: str) -> list[str]:
    """``"[a,b]"`` or ``"a,b"`` to ``["a", "b"]``."""
    text = text.strip()
    if text.startswith("[") and text.endswith("]"):
        text = text[1:-1]
    return [item.strip() for item in text.split(",") if item.strip()]


def parse_key_values(argv: Sequence[str], defaults: Mapping[str, Any],
                     required: Sequence[str] = (), allow_empty: bool = True) -> dict[str, Any]:
    """Parse ``key=value`` words against ``defaults``, converting each value to its default's type
    (``int``, ``float``, ``bool``, ``list`` of strings, or ``str``, also for a default of ``None``).

    Args:
        argv: the words, e.g. ``sys.argv[1:]``.
        defaults: every known key and its default value; the result starts as a copy of it.
        required: keys that must be given a non-empty value.
        allow_empty: whether ``key=`` (an empty value) is accepted; a string key then holds ``""``.

    Raises:
        UsageError: a word is not ``key=value``, names an unknown key, repeats a key, has an
            empty value (unless ``allow_empty``) or one that does not convert, or a required key
            is missing.

    Example:
        >>> parse_key_values(["n=3", "methods=[a,b]"], {"n": 1, "methods": ["x"], "out": None})
        {'n': 3, 'methods': ['a', 'b'], 'out': None}
        >>> parse_key_values(["n=3", "n=4"], {"n": 1})
        Traceback (most recent call last):
        ...
        rasls.cli.UsageError: key 'n' given twice
    """
    values = dict(defaults)
    given: set[str] = set()
    for word in argv:
        key, sep, raw = word.partition("=")
        if not sep or not key:
            raise UsageError(f"argument {word!r} is not of the form key=value")
        if key not in defaults:
            raise UsageError(f"unknown key {key!r}; known keys: {', '.join(sorted(defaults))}")
        if key in given:
            raise UsageError(f"key {key!r} given twice")
        given.add(key)
        if not raw and not allow_empty:
            raise UsageError(f"key {key!r} has no value")
        values[key] = _convert(key, raw, defaults[key])
    missing = [k for k in required if values.get(k) in (None, "")]
    if missing:
        raise UsageError(f"missing required key(s): {', '.join(missing)}")
    return values


def _convert(key: str, raw: str, default: Any) -> Any:
    """``raw`` as a value of ``default``'s type."""
    if isinstance(default, bool):  # before int: a bool is an int
        if raw.lower() in _TRUE_WORDS:
            return True
        if raw.lower() in _FALSE_WORDS:
            return False
        raise UsageError(f"{key}={raw!r} is not true or false (true, false, 1 or 0)")
    if isinstance(default, int):
        try:
            return int(raw)
        except ValueError as err:
            raise UsageError(f"{key}={raw!r} is not an integer") from err
    if isinstance(default, float):
        try:
            return float(raw)
        except ValueError as err:
            raise UsageError(f"{key}={raw!r} is not a number") from err
    if isinstance(default, list):
        return parse_list(raw)
    return raw
