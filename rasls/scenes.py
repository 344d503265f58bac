"""Command line for scenes: generate, render and validate ``rasls-scene/1`` files.

Usage (``key=value`` arguments, as with Hydra overrides)::

    python -m rasls.scenes generate out=<dir> [n=16] [seed=0] [style=train|val|<layout>]
    python -m rasls.scenes styles
    python -m rasls.scenes render scene=<file> out=<png> [resolution_m=0.05]
    python -m rasls.scenes validate scene=<file>

Arguments are parsed by :func:`rasls.cli.parse_key_values`, as for the other command lines; a key
may be given once, and never with an empty value.

Exit codes: 0 on success, 1 when a scene is refused (the reason goes to stderr, without a traceback)
or a file cannot be written, 2 on a usage error (unknown command or key, repeated, missing or
malformed value).
"""

from __future__ import annotations

import math
import sys
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rasls.cli import UsageError, parse_key_values
from rasls.config import MappingConfig
from rasls.scene.formats import load_scene
from rasls.scene.generator import GENERATOR_PRESETS, generate_set
from rasls.scene.loader import save_scene
from rasls.scene.model import Scene
from rasls.scene.procedural import LAYOUT_NAMES, generate_layout_set
from rasls.scene.raster import rasterize_scene
from rasls.scene.validation import SceneError

USAGE = """\
usage:
  python -m rasls.scenes generate out=<dir> [n=16] [seed=0] [style=train|val|<layout>]
      write n generated offices as <dir>/office_<style>_<index>.yaml (seeds seed .. seed+n-1);
      train and val are the embedded sets' styles, a layout is one of `styles`
  python -m rasls.scenes styles
      print the generator's layout names, one per line
  python -m rasls.scenes render scene=<file> out=<png> [resolution_m=0.05]
      draw a scene from above into a PNG file
  python -m rasls.scenes validate scene=<file>
      check a scene file; prints OK and a summary, or the rule it breaks (exit 1)"""

EXIT_OK = 0
EXIT_REFUSED = 1
EXIT_USAGE = 2


@dataclass(frozen=True)
class _Command:
    run: Callable[[Mapping[str, Any]], int]
    defaults: Mapping[str, Any]
    """Every key with its default (``None`` for a required one); values take the default's type."""
    required: tuple[str, ...] = ()


def _parse(argv: Sequence[str]) -> tuple[_Command, dict[str, Any]]:
    """The command named by ``argv[0]`` and its ``key=value`` arguments, defaults filled in."""
    name, *words = argv
    if name not in _COMMANDS:
        raise UsageError(f"unknown command {name!r}; commands: {', '.join(_COMMANDS)}")
    command = _COMMANDS[name]
    try:
        values = parse_key_values(words, command.defaults, command.required, allow_empty=False)
    except UsageError as err:
        raise UsageError(f"{name}: {err}") from err
    return command, values


def _at_least(values: Mapping[str, Any], key: str, least: int) -> int:
    if values[key] < least:
        raise UsageError(f"{key}={values[key]} must be at least {least}")
    return values[key]


MIN_RENDER_RESOLUTION_M = 0.005
"""Finest raster that ``render`` draws (a 100 m office is then 20 000 cells on a side)."""


def _positive_finite(values: Mapping[str, Any], key: str) -> float:
    if not 0 < values[key] < math.inf:
        raise UsageError(f"{key}={values[key]} must be positive and finite")
    return values[key]


def _generate(values: Mapping[str, Any]) -> int:
    count = _at_least(values, "n", 1)
    seed = _at_least(values, "seed", 0)
    style = values["style"]
    if style in GENERATOR_PRESETS:
        scenes = generate_set(style, count, seed)
    elif style in LAYOUT_NAMES:
        scenes = generate_layout_set(style, count, seed)
    else:
        raise UsageError(f"style={style!r}; known styles: "
                         f"{', '.join((*GENERATOR_PRESETS, *LAYOUT_NAMES))}")
    out = Path(values["out"])
    for scene in scenes:
        save_scene(scene, out / f"{scene.name}.yaml")
    print(f"wrote {len(scenes)} {style} scenes (seeds {seed}..{seed + count - 1}) to {out}")
    return EXIT_OK


def _styles(values: Mapping[str, Any]) -> int:
    print("\n".join(LAYOUT_NAMES))
    return EXIT_OK


def _render(values: Mapping[str, Any]) -> int:
    from rasls.scene.render import render_scene  # matplotlib loads only when drawing

    resolution = _positive_finite(values, "resolution_m")
    if resolution < MIN_RENDER_RESOLUTION_M:
        raise UsageError(f"resolution_m={resolution} is finer than {MIN_RENDER_RESOLUTION_M} m "
                         "(a raster that fine would not fit in memory for a large office)")
    path = render_scene(load_scene(values["scene"]), values["out"], resolution_m=resolution)
    print(f"wrote {path}")
    return EXIT_OK


def _validate(values: Mapping[str, Any]) -> int:
    path = values["scene"]
    scene = load_scene(path)
    print(f"OK {path}: {summary(scene)}")
    return EXIT_OK


def summary(scene: Scene) -> str:
    """One line about a scene: name, size, walls, objects by category, start, reachable floor."""
    width, height = scene.size_m
    counts = Counter(obj.category for obj in scene.objects)
    objects = ", ".join(f"{name} {n}" for name, n in sorted(counts.items()))
    start = scene.robot_start
    area = rasterize_scene(scene).reachable_free_area_m2
    return (f"{scene.name}, {width:g} x {height:g} m, {len(scene.walls)} walls, "
            f"{len(scene.objects)} objects ({objects or 'none'}), "
            f"start ({start.x:g}, {start.y:g}, yaw {start.yaw:g}), "
            f"reachable free area {area:.1f} m2")


_COMMANDS: dict[str, _Command] = {
    "generate": _Command(_generate, {"out": None, "n": 16, "seed": 0, "style": "train"},
                         required=("out",)),
    "styles": _Command(_styles, {}),
    "render": _Command(_render, {"scene": None, "out": None,
                                 "resolution_m": MappingConfig.resolution_m},
                       required=("scene", "out")),
    "validate": _Command(_validate, {"scene": None}, required=("scene",)),
}


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line ``argv`` (``sys.argv[1:]`` by default); returns the exit code."""
    args = list(sys.argv[1:] if argv is None else argv)
    if not args:
        print(USAGE, file=sys.stderr)
        return EXIT_USAGE
    if args[0] in ("-h", "--help", "help"):
        print(USAGE)
        return EXIT_OK
    try:
        command, values = _parse(args)
        return command.run(values)
    except UsageError as err:
        print(f"error: {err}\n{USAGE}", file=sys.stderr)
        return EXIT_USAGE
    except SceneError as err:
        print(f"error: {err}", file=sys.stderr)
        return EXIT_REFUSED
    except OSError as err:
        print(f"error: {err}", file=sys.stderr)
        return EXIT_REFUSED


if __name__ == "__main__":
    raise SystemExit(main())
