"""``python -m rasls.render``: watch one exploration episode as an animation (GIF or MP4).

    python -m rasls.render method=frontier scenes=val scene=office_val_00 seed=3 out=episode.gif
    python -m rasls.render method=rasls checkpoint=policies scenes=val seed=0 out=rasls.mp4

An episode is named as the evaluation names it: a ``method``, a scene (``scenes`` is any scene
source ``rasls.evaluate`` takes, ``scene`` picks one of it by name or index, the first by
default: the scene of the evaluation's trajectory plots) and the episode ``seed``. The
evaluation seeds its episode ``e`` with ``seed + e``, so the ``method``, ``scene`` and ``seed``
columns of a row of its ``episodes.csv``, with the evaluation's ``checkpoint``, ``slam``,
``max_steps`` and ``map_size``, replay that episode.

One frame per decision (and one for the end): the belief map with the semantic layer's
classes, the viewpoint graph's nodes and edges, the chosen slot or waypoint, the path driven to
it and before it (see :mod:`rasls.evaluation.animation`). ``.gif`` needs nothing beyond
matplotlib; ``.mp4`` needs ffmpeg (on ``PATH``, or ``pip install rasls[mp4]``).

Exit codes: 0 written; 1 the episode or the file failed; 2 a usage error (the message names the
key).
"""

from __future__ import annotations

import sys
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rasls.cli import UsageError, parse_key_values

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2

KEYS: dict[str, tuple[Any, str]] = {
    "method": ("frontier", "frontier, dude, random (baselines) or rasls, no_semantics, ariadne "
                           "(learned, need checkpoint)"),
    "checkpoint": ("", "a learned method's policy file, training run folder or folder of "
                       "<method>.pt files"),
    "scenes": ("val", "scene source: train, val, test, a scene file, a map_server YAML or a "
                      "folder"),
    "scene": ("", "the scene of the source to run, by name or index (empty: the first)"),
    "seed": (0, "the episode seed (the seed column of the evaluation's episodes.csv)"),
    "max_steps": (32, "decision budget (0: the world's configured budget), as rasls.evaluate"),
    "slam": ("pose_graph", "SLAM back end: pose_graph or oracle, as rasls.evaluate"),
    "map_size": ([], "[width,height] of the belief map in metres (empty: the configured size)"),
    "out": ("episode.gif", "the animation file: .gif or .mp4"),
    "fps": (2.0, "decisions shown per second"),
}
"""Every key: its default and what it means."""

DEFAULTS: dict[str, Any] = {key: default for key, (default, _) in KEYS.items()}


def usage() -> str:
    """The ``--help`` text: the synopsis and every key with its default."""
    width = max(map(len, KEYS))
    lines = [f"  {key:<{width}}  {help_line} (default: {_shown(default)})"
             for key, (default, help_line) in KEYS.items()]
    return ("usage: python -m rasls.render [key=value ...]\n"
            "  write an animation of one episode: belief, graph, chosen slot, driven path,\n"
            "  semantic layer; one frame per decision\nkeys:\n" + "\n".join(lines))


def _shown(default: Any) -> str:
    if isinstance(default, list):
        return "[" + ",".join(default) + "]"
    return str(default) if default != "" else "empty"


def parse(argv: Sequence[str]) -> dict[str, Any]:
    """The ``key=value`` words of ``argv`` checked, with the defaults filled in.

    Raises:
        UsageError: an unknown, repeated or malformed key, or a value out of range (the message
            names the key).
    """
    args = parse_key_values(argv, DEFAULTS)
    if args["seed"] < 0:
        raise UsageError(f"seed={args['seed']}: must be at least 0")
    if args["max_steps"] < 0:
        raise UsageError(f"max_steps={args['max_steps']}: must be at least 0")
    if not args["fps"] > 0:
        raise UsageError(f"fps={args['fps']}: must be positive")
    return args


def _pick_scene(scenes: Sequence[Any], wanted: str) -> Any:
    """The scene named ``wanted``, or at index ``wanted``, of ``scenes`` (the first if empty)."""
    if not wanted:
        return scenes[0]
    for scene in scenes:
        if scene.name == wanted:
            return scene
    if wanted.isdigit() and int(wanted) < len(scenes):
        return scenes[int(wanted)]
    names = ", ".join(s.name for s in scenes[:8]) + (", ..." if len(scenes) > 8 else "")
    raise UsageError(f"scene={wanted!r}: no such scene name or index among the {len(scenes)} "
                     f"scenes of the source ({names})")


@contextmanager
def _naming(key: str, value: Any) -> Iterator[None]:
    """Re-raise a bad-input error inside the block as a :class:`UsageError` naming ``key``."""
    try:
        yield
    except UsageError as err:
        if f"{key}=" in str(err):
            raise
        raise UsageError(f"{key}={_shown(value)}: {err}") from err
    except ValueError as err:  # SceneError, AnimationError and the resolvers' refusals
        raise UsageError(f"{key}={_shown(value)}: {err}") from err


@dataclass(frozen=True)
class Episode:
    """One episode to animate, checked: the method, the scene, the world, the seed, the file."""

    method: Any
    scene: Any
    config: Any
    seed: int
    out: Path
    fps: float


def prepare(args: Mapping[str, Any]) -> Episode:
    """The episode ``args`` names, every input checked before anything runs.

    Raises:
        UsageError: bad input; the message names the key.
    """
    from rasls.env.gym import resolve_scenes
    from rasls.env.simulation import map_grid_for
    from rasls.evaluate import _world_config
    from rasls.evaluation.animation import check_animation_path
    from rasls.evaluation.methods import resolve_checkpoints
    from rasls.scene.loader import check_scene

    with _naming("out", args["out"]):
        out = check_animation_path(args["out"])
    config = _world_config(args)
    with _naming("method", args["method"]):
        (method,) = resolve_checkpoints([args["method"]], args["checkpoint"])
    with _naming("scenes", args["scenes"]):
        scenes = resolve_scenes(args["scenes"])
    scene = _pick_scene(scenes, args["scene"])
    with _naming("scene", scene.name):
        map_grid_for(scene, config)
        check_scene(scene, str(scene.source or scene.name), robot=config.robot)
    return Episode(method, scene, config, args["seed"], out, args["fps"])


def render(episode: Episode) -> Path:
    """Run ``episode`` and write its animation; returns the file."""
    from rasls.evaluation.animation import record_episode, write_animation

    record, frames = record_episode(episode.method, episode.scene, episode.config, episode.seed)
    write_animation(frames, episode.out, episode.fps)
    print(f"wrote {episode.out}: {record.decision_steps} decisions, final coverage "
          f"{record.final_coverage:.3f}{', success' if record.success else ''}")
    return episode.out


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line ``argv`` (``sys.argv[1:]`` by default); returns the exit code."""
    words = list(sys.argv[1:] if argv is None else argv)
    if any(word in ("-h", "--help", "help") for word in words):
        print(usage())
        return EXIT_OK
    try:
        episode = prepare(parse(words))
    except UsageError as err:
        print(f"rasls.render: {err}", file=sys.stderr)
        return EXIT_USAGE
    try:
        render(episode)
    except OSError as err:
        print(f"rasls.render: cannot write {episode.out}: {err}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


if __name__ == "__main__":
    raise SystemExit(main())
