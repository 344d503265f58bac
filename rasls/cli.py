"""``key=value`` command-line arguments, as the RASLS command lines take them."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any


class UsageError(ValueError):
    """A command line names an unknown key, lacks a required one, or has a malformed value."""


def parse_list(text: str) -> list[str]:
    """``"[a,b]"`` or ``"a,b"`` to ``["a", "b"]``."""
    text = text.strip()
    if text.startswith("[") and text.endswith("]"):
        text = text[1:-1]
    return [item.strip() for item in text.split(",") if item.strip()]


def parse_key_values(argv: Sequence[str], defaults: Mapping[str, Any],
                     required: Sequence[str] = ()) -> dict[str, Any]:
    """Parse ``key=value`` words against ``defaults``, converting each value to its default's type
    (``int``, ``float``, ``bool``, ``list`` of strings, or ``str``).

    Example:
        >>> parse_key_values(["n=3", "methods=[a,b]"], {"n": 1, "methods": ["x"], "out": None})
        {'n': 3, 'methods': ['a', 'b'], 'out': None}
    """
    values = dict(defaults)
    for word in argv:
        key, sep, raw = word.partition("=")
        if not sep or not key:
            raise UsageError(f"argument {word!r} is not of the form key=value")
        if key not in defaults:
            raise UsageError(f"unknown key {key!r}; known keys: {', '.join(sorted(defaults))}")
        default = defaults[key]
        try:
            if isinstance(default, bool):
                if raw.lower() not in ("true", "false", "1", "0"):
                    raise ValueError("expected true or false")
                value: Any = raw.lower() in ("true", "1")
            elif isinstance(default, int):
                value = int(raw)
            elif isinstance(default, float):
                value = float(raw)
            elif isinstance(default, list):
                value = parse_list(raw)
            else:
                value = raw
        except ValueError as err:
            raise UsageError(f"{key}={raw!r}: {err}") from err
        values[key] = value
    missing = [k for k in required if values.get(k) in (None, "")]
    if missing:
        raise UsageError(f"missing required key(s): {', '.join(missing)}")
    return values
