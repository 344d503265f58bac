"""``python -m rasls.render``: watch one exploration episode as an animation (GIF or MP4).

    python -m rasls.render method=frontier scenes=val scene=office_val_00 seed=3 out=episode.gif
    python -m rasls.render method=rasls checkpoint=policies scenes=val seed=0 out=rasls.mp4

An episode is named as the evaluation names it: a ``method``, a scene (``scenes`` is any scene
source ``rasls.evaluate`` takes, ``scene`` picks one of it by name or index, the first by
default: the scene of the evaluation's trajectory plots) and the episode ``seed``. The
evaluation seeds its episode ``e`` with ``seed + e``, so the ``method``, ``scene`` and ``seed``
columns of a row of its ``episodes.csv``, with the evaluation's ``checkpoint`` and ``world.*``
keys (the same keys and defaults as ``rasls.evaluate``), replay that episode. ``--help`` lists
every key.

One frame per decision (and one for the end): the belief map with the semantic layer's
classes, the viewpoint graph's nodes and edges, the chosen slot or waypoint, the path driven to
it and before it (see :mod:`rasls.evaluation.animation`). ``.gif`` needs nothing beyond
matplotlib; ``.mp4`` needs ffmpeg (on ``PATH``, or ``pip install rasls[mp4]``).

Exit codes: 0 written; 1 the episode or the file failed; 2 a usage error (the message names the
key).
"""

from __future__ import annotations

import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rasls.config import WorldConfig, require, require_int
from rasls.evaluate import evaluation_world
from rasls.structured import EXIT_USAGE, UsageError, command

EXIT_OK = 0
EXIT_FAILED = 1


@dataclass
class RenderArgs:
    """The keys of ``python -m rasls.render``."""

    method: str = "frontier"
    """frontier, dude, random (baselines) or rasls, no_semantics, ariadne (need checkpoint)."""
    checkpoint: str = ""
    """A learned method's policy file, training run folder or folder of <method>.pt files."""
    scenes: str = "val"
    """Scene source: train, val, test, maps, a scene file, a map_server YAML or a folder."""
    scene: str = ""
    """The scene of the source to run, by name or index (empty: the first)."""
    seed: int = 0
    """The episode seed (the seed column of the evaluation's episodes.csv)."""
    out: str = "episode.gif"
    """The animation file: .gif or .mp4."""
    fps: float = 2.0
    """Decisions shown per second."""
    world: WorldConfig = field(default_factory=evaluation_world)

    def __post_init__(self) -> None:
        require_int(self, 0, "seed")
        require(self.fps > 0, "RenderArgs", "fps", "must be positive", self.fps)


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
    raise ValueError(f"scene={wanted!r}: no such scene name or index among the {len(scenes)} "
                     f"scenes of the source ({names})")


@contextmanager
def _naming(key: str, value: Any) -> Iterator[None]:
    """Re-raise a bad-input error inside the block as a :class:`UsageError` naming ``key``."""
    try:
        yield
    except ValueError as err:  # SceneError, AnimationError and the resolvers' refusals
        if f"{key}=" in str(err):
            raise UsageError(str(err)) from err
        raise UsageError(f"{key}={value}: {err}") from err


@dataclass(frozen=True)
class Episode:
    """One episode to animate, checked: the method, the scene, the world, the seed, the file."""

    method: Any
    scene: Any
    config: Any
    seed: int
    out: Path
    fps: float


def prepare(args: RenderArgs) -> Episode:
    """The episode ``args`` names, every input checked before anything runs.

    Raises:
        UsageError: bad input; the message names the key.
    """
    from rasls.env.simulation import map_grid_for
    from rasls.evaluation.animation import check_animation_path
    from rasls.evaluation.methods import MethodError, resolve_checkpoints
    from rasls.scene.resolve import resolve_scenes
    from rasls.scene.validation import check_scene

    with _naming("out", args.out):
        out = check_animation_path(args.out)
    config = args.world
    with _naming("method", args.method):
        method, *others = resolve_checkpoints([args.method], args.checkpoint)
        if others:
            raise MethodError(f"checkpoint={args.checkpoint} holds {len(others) + 1} seeds' "
                              f"policies of {args.method}; an animation shows one: name its "
                              "file")
    with _naming("scenes", args.scenes):
        scenes = resolve_scenes(args.scenes)
    with _naming("scene", args.scene):
        scene = _pick_scene(scenes, args.scene)
    with _naming("scene", scene.name):
        map_grid_for(scene, config)
        check_scene(scene, str(scene.source or scene.name), robot=config.robot)
    return Episode(method, scene, config, args.seed, out, args.fps)


def render(episode: Episode) -> Path:
    """Run ``episode`` and write its animation; returns the file."""
    from rasls.evaluation.animation import record_episode, write_animation

    record, frames = record_episode(episode.method, episode.scene, episode.config, episode.seed)
    write_animation(frames, episode.out, episode.fps)
    print(f"wrote {episode.out}: {record.decision_steps} decisions, final coverage "
          f"{record.final_coverage:.3f}{', success' if record.success else ''}")
    return episode.out


@command(RenderArgs, "rasls.render", __doc__)
def main(args: RenderArgs) -> int:
    try:
        episode = prepare(args)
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
