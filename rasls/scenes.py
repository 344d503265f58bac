"""Command line for scenes: generate, render and validate ``rasls-scene/1`` files, and write the
corridor maps.

Usage (``key=value`` arguments, as with Hydra overrides)::

    python -m rasls.scenes generate out=<dir> [n=16] [seed=0] [style=train|val|<layout>]
    python -m rasls.scenes styles
    python -m rasls.scenes maps out=<dir>
    python -m rasls.scenes render scene=<file> out=<png> [resolution_m=0.05]
    python -m rasls.scenes validate scene=<file> [min_region_m2=0.5]

Arguments are parsed by :func:`rasls.structured.parse_command_line`, as for the other command
lines; ``python -m rasls.scenes <command> --help`` lists a command's keys.

Exit codes: 0 on success, 1 when a scene is refused (the reason goes to stderr, without a traceback)
or a file cannot be written, 2 on a usage error (unknown command or key, repeated, missing or
malformed value).
"""

from __future__ import annotations

import math
import sys
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from rasls.config import MappingConfig, require, require_int, require_non_empty
from rasls.scene.model import Scene
from rasls.scene.validation import SceneError
from rasls.structured import (
    EXIT_USAGE,
    HELP_WORDS,
    REQUIRED,
    UsageError,
    help_text,
    parse_command_line,
)

USAGE = """\
usage:
  python -m rasls.scenes generate out=<dir> [n=16] [seed=0] [style=train|val|<layout>]
      write n generated offices as <dir>/office_<style>_<index>.yaml (seeds seed .. seed+n-1);
      train and val are the embedded sets' styles, a layout is one of `styles`
  python -m rasls.scenes styles
      print the generator's layout names, one per line
  python -m rasls.scenes maps out=<dir>
      write the six corridor maps of scenes=maps (ROS map_server YAML and PNG) into <dir>
  python -m rasls.scenes render scene=<file> out=<png> [resolution_m=0.05]
      draw a scene from above into a PNG file
  python -m rasls.scenes validate scene=<file> [min_region_m2=0.5]
      check a scene file; prints OK and a summary, or the rule it breaks (exit 1); warns
      (on stderr, exit 0) about free regions the robot cannot enter and a start cut off from
      most of the free space
  python -m rasls.scenes <command> --help
      the command's keys"""

EXIT_OK = 0
EXIT_REFUSED = 1
MIN_RENDER_RESOLUTION_M = 0.005
"""Finest raster that ``render`` draws (a 100 m office is then 20 000 cells on a side)."""


@dataclass
class GenerateArgs:
    """Keys of ``generate``."""

    out: str = REQUIRED
    """Folder the scene files are written to."""
    n: int = 16
    """Number of offices (seeds seed .. seed + n - 1)."""
    seed: int = 0
    """Seed of the first office."""
    style: str = "train"
    """train or val (the embedded sets' styles), or a layout name (see styles)."""

    def __post_init__(self) -> None:
        from rasls.scene.generator import GENERATOR_PRESETS
        from rasls.scene.procedural import LAYOUT_NAMES

        require_non_empty(self, "out")
        require_int(self, 1, "n")
        require_int(self, 0, "seed")
        styles = (*GENERATOR_PRESETS, *LAYOUT_NAMES)
        require(self.style in styles, "GenerateArgs", "style",
                f"unknown style; known styles: {', '.join(styles)}", self.style)


@dataclass
class StylesArgs:
    """``styles`` takes no keys."""


@dataclass
class MapsArgs:
    """Keys of ``maps``."""

    out: str = REQUIRED
    """Folder the maps are written to: <layout>.yaml and <layout>.png for each layout."""

    def __post_init__(self) -> None:
        require_non_empty(self, "out")


@dataclass
class RenderArgs:
    """Keys of ``render``."""

    scene: str = REQUIRED
    """The scene file to draw."""
    out: str = REQUIRED
    """The PNG file to write."""
    resolution_m: float = MappingConfig.resolution_m
    """Metres per pixel."""

    def __post_init__(self) -> None:
        require_non_empty(self, "scene", "out")
        require(MIN_RENDER_RESOLUTION_M <= self.resolution_m < math.inf, "RenderArgs",
                "resolution_m", f"must be finite and at least {MIN_RENDER_RESOLUTION_M} m (a "
                "finer raster would not fit in memory for a large office)", self.resolution_m)


@dataclass
class ValidateArgs:
    """Keys of ``validate``."""

    scene: str = REQUIRED
    """The scene file to check."""
    min_region_m2: float = 0.5
    """Free regions the robot cannot enter are reported from this area up, square metres
    (about three robot footprints: smaller pockets are corners and the floor under furniture)."""

    def __post_init__(self) -> None:
        require_non_empty(self, "scene")
        require(0.0 <= self.min_region_m2 < math.inf, "ValidateArgs", "min_region_m2",
                "must be a finite area >= 0", self.min_region_m2)


def _generate(args: GenerateArgs) -> int:
    from pathlib import Path

    from rasls.scene.generator import GENERATOR_PRESETS, generate_set
    from rasls.scene.loader import save_scene
    from rasls.scene.procedural import generate_layout_set

    if args.style in GENERATOR_PRESETS:
        scenes = generate_set(args.style, args.n, args.seed)
    else:
        scenes = generate_layout_set(args.style, args.n, args.seed)
    out = Path(args.out)
    for scene in scenes:
        save_scene(scene, out / f"{scene.name}.yaml")
    print(f"wrote {len(scenes)} {args.style} scenes (seeds {args.seed}..{args.seed + args.n - 1})"
          f" to {out}")
    return EXIT_OK


def _styles(args: StylesArgs) -> int:
    from rasls.scene.procedural import LAYOUT_NAMES

    print("\n".join(LAYOUT_NAMES))
    return EXIT_OK


def _maps(args: MapsArgs) -> int:
    from rasls.scene.corridor_maps import MAP_RESOLUTION_M, MAP_SET_SEED, write_map_set

    paths = write_map_set(args.out)
    print(f"wrote {len(paths)} corridor maps (seed {MAP_SET_SEED}, {MAP_RESOLUTION_M} m per "
          f"pixel) to {args.out}: {', '.join(p.stem for p in paths)}")
    return EXIT_OK


def _render(args: RenderArgs) -> int:
    from rasls.scene.formats import load_scene
    from rasls.scene.render import render_scene  # matplotlib loads only when drawing

    path = render_scene(load_scene(args.scene), args.out, resolution_m=args.resolution_m)
    print(f"wrote {path}")
    return EXIT_OK


def _validate(args: ValidateArgs) -> int:
    """Load the scene, work out its explorable area (with :class:`WorldConfig` defaults) and
    print the summary; warnings about the robot's reach go to stderr and do not refuse."""
    import warnings

    from rasls.config import WorldConfig
    from rasls.scene.explorable import CutOffStartWarning, cut_off_message, explorable_area
    from rasls.scene.formats import load_scene
    from rasls.scene.raster import rasterize_scene
    from rasls.scene.regions import closed_out_regions, describe

    scene = load_scene(args.scene)
    config = WorldConfig()
    raster = rasterize_scene(scene, config.mapping.resolution_m, config.lidar.mount_height_m,
                             config.robot.radius_m)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CutOffStartWarning)  # printed below, every time
        area = explorable_area(scene, config, raster)
    free_m2 = area.free_count * raster.grid.cell_area_m2
    print(f"OK {args.scene}: {summary(scene, area.area_m2, free_m2)}")
    cut_off = cut_off_message(area, args.scene)
    if cut_off is not None:
        print(f"warning: {cut_off}", file=sys.stderr)
    regions = closed_out_regions(raster.free, area.space, area.poses, area.entered, area.mask,
                                 raster.grid, args.min_region_m2, raster.footprint_occupancy)
    for region in regions:
        print(f"warning: {args.scene}: {describe(region)}", file=sys.stderr)
    return EXIT_OK


def summary(scene: Scene, explorable_m2: float, free_m2: float) -> str:
    """One line about a scene: name, size, walls, objects by category, start, explorable and free
    floor (square metres)."""
    width, height = scene.size_m
    counts = Counter(obj.category for obj in scene.objects)
    objects = ", ".join(f"{name} {n}" for name, n in sorted(counts.items()))
    start = scene.robot_start
    return (f"{scene.name}, {width:g} x {height:g} m, {len(scene.walls)} walls, "
            f"{len(scene.objects)} objects ({objects or 'none'}), "
            f"start ({start.x:g}, {start.y:g}, yaw {start.yaw:g}), "
            f"explorable area {explorable_m2:.1f} m2 of {free_m2:.1f} m2 free")


_COMMANDS: dict[str, tuple[type, Callable[[Any], int]]] = {
    "generate": (GenerateArgs, _generate),
    "styles": (StylesArgs, _styles),
    "maps": (MapsArgs, _maps),
    "render": (RenderArgs, _render),
    "validate": (ValidateArgs, _validate),
}
"""Each command's keys and what it runs."""


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line ``argv`` (``sys.argv[1:]`` by default); returns the exit code."""
    args = list(sys.argv[1:] if argv is None else argv)
    if not args:
        print(USAGE, file=sys.stderr)
        return EXIT_USAGE
    if args[0] in (*HELP_WORDS, "help"):
        print(USAGE)
        return EXIT_OK
    name, *words = args
    try:
        if name not in _COMMANDS:
            raise UsageError(f"unknown command {name!r}; commands: {', '.join(_COMMANDS)}")
        keys, run = _COMMANDS[name]
        if any(word in HELP_WORDS for word in words):
            print(help_text(keys, f"usage: python -m rasls.scenes {name} [key=value ...]"),
                  end="")
            return EXIT_OK
        try:
            values = parse_command_line(words, keys)
        except UsageError as err:
            raise UsageError(f"{name}: {err}") from None
        return run(values)
    except UsageError as err:
        print(f"error: {err}\n{USAGE}", file=sys.stderr)
        return EXIT_USAGE
    except (SceneError, OSError) as err:
        print(f"error: {err}", file=sys.stderr)
        return EXIT_REFUSED


if __name__ == "__main__":
    raise SystemExit(main())
