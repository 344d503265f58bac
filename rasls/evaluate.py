"""``python -m rasls.evaluate``: run exploration methods on scenes and report the paper's metrics.

    python -m rasls.evaluate scenes=val methods=[frontier,dude,ariadne,rasls] episodes=8 \\
        checkpoint=policies out=runs/evaluate

Keys:

- ``scenes``: an embedded split (``train``, ``val``), a scene file, a ROS ``map_server`` map
  YAML, a folder of either, or a PNG/PGM floor plan (with ``resolution``, metres per pixel, and
  optionally ``start=[x,y,yaw]``).
- ``methods``: any of ``frontier``, ``dude``, ``random`` (baselines) and ``rasls``,
  ``no_semantics``, ``ariadne`` (learned; see :mod:`rasls.evaluation.methods`).
- ``checkpoint``: the learned methods' policy files: one policy file or training run folder
  (one learned method), or a folder of ``<method>.pt`` files such as ``policies``.
- ``episodes`` per scene; episode ``e`` of every scene is seeded ``seed + e`` for all methods.
- ``max_steps``: the decision budget per episode, 32 by default as in the paper's comparison
  (``0`` keeps the world's configured budget).
- ``slam``: the SLAM back end, ``pose_graph`` (the default) or ``oracle``.
- ``workers``: parallel worker processes (``0``: run in this process).
- ``map_size=[w,h]``: the belief map's size in metres, for maps larger than the configured
  16 x 16 m (empty: the configured size). The learned policies were trained on the configured
  size; their candidate lattice spreads over whatever map size is set.

Writes into ``out``: ``episodes.csv`` (one row per episode, appended as episodes finish, so a
partial run leaves a valid file), ``summary.json`` (per method: success rate, exploration time and
path length as min/max/mean/std, collisions per episode, mean coverage after each decision step,
planning milliseconds per decision), ``table.md`` (the layout of the paper's Table I),
``coverage.png`` (mean coverage per decision step with a one-standard-deviation band: Fig. 5),
one trajectory plot per method (``trajectory_<method>.png``: its first successful episode on the
first scene, or its first episode there when none succeeded, as Fig. 6; every episode of that
scene is drawn in ``trajectories/``) and ``run.json`` (what was evaluated).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

import torch

from rasls.cli import UsageError, parse_key_values
from rasls.config import WorldConfig
from rasls.env.simulation import map_grid_for
from rasls.evaluation.episodes import EpisodeRecord, run_episode
from rasls.evaluation.methods import resolve_checkpoints
from rasls.evaluation.runner import EpisodeFailed, evaluate
from rasls.evaluation.summary import summarise, table_markdown
from rasls.scene.occupancy_image import IMAGE_SUFFIXES
from rasls.scene.resolve import resolve_scenes
from rasls.scene.validation import SceneError, check_scene

__all__ = ["DEFAULTS", "EpisodeRecord", "evaluate", "main", "run_episode", "summarise",
           "table_markdown"]

SLAM_BACKENDS = ("pose_graph", "oracle")
PAPER_DECISION_BUDGET = 32
"""Decision steps per episode in the paper's comparison (Table I)."""

DEFAULTS = {"scenes": "val", "methods": ["frontier"], "episodes": 1, "seed": 0,
            "checkpoint": "", "out": "runs/evaluate", "max_steps": PAPER_DECISION_BUDGET,
            "slam": "pose_graph", "workers": 0, "resolution": 0.0, "start": [], "map_size": []}
"""Command-line keys and their defaults (see the module docstring)."""


def _world_config(args: dict) -> WorldConfig:
    config = WorldConfig()
    if args["slam"] not in SLAM_BACKENDS:
        raise UsageError(f"slam={args['slam']!r}: must be one of {', '.join(SLAM_BACKENDS)}")
    config = replace(config, slam=replace(config.slam, backend=args["slam"]))
    if args["max_steps"] > 0:
        config = replace(config, episode=replace(config.episode,
                                                 max_decision_steps=args["max_steps"]))
    if args["map_size"]:
        size = _numbers("map_size", args["map_size"], (2,), "[width,height] in metres")
        if min(size) <= 0:
            raise UsageError(f"map_size={args['map_size']}: must be positive")
        config = replace(config, mapping=replace(config.mapping, map_size_m=tuple(size)))
    return config


def _numbers(key: str, words: list[str], counts: tuple[int, ...], shape: str) -> list[float]:
    try:
        values = [float(w) for w in words]
    except ValueError as err:
        raise UsageError(f"{key}={words}: must be numbers {shape}") from err
    if len(values) not in counts:
        raise UsageError(f"{key}={words}: must be {shape}")
    return values


def _image_start(words: list[str]) -> tuple[float, float, float] | None:
    if not words:
        return None
    x, y, *yaw = _numbers("start", words, (2, 3), "[x,y] or [x,y,yaw] (metres, radians)")
    return x, y, (yaw[0] if yaw else 0.0)


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args = parse_key_values(argv, DEFAULTS)
        for key, least in (("episodes", 1), ("seed", 0), ("max_steps", 0), ("workers", 0)):
            if args[key] < least:
                raise UsageError(f"{key}={args[key]}: must be at least {least}")
        if args["resolution"] < 0:
            raise UsageError(f"resolution={args['resolution']}: must be positive (metres per "
                             "pixel of a floor-plan image)")
        config = _world_config(args)
        if (Path(args["scenes"]).suffix.lower() in IMAGE_SUFFIXES
                and not args["resolution"]):
            raise UsageError(f"scenes={args['scenes']} is a floor-plan image: give "
                             "resolution=<metres per pixel> (or load it through a map_server "
                             "YAML file)")
        methods = resolve_checkpoints(args["methods"], args["checkpoint"])
        scenes = resolve_scenes(args["scenes"], image_resolution_m=args["resolution"] or None,
                                image_start=_image_start(args["start"]))
        for scene in scenes:  # refuse a scene that cannot run before any episode is written
            map_grid_for(scene, config)
            check_scene(scene, str(scene.source or scene.name), robot=config.robot)
    except (UsageError, SceneError, ValueError) as err:
        print(f"rasls.evaluate: {err}", file=sys.stderr)
        return 2
    torch.set_num_threads(1)
    out = Path(args["out"])
    try:
        summary = evaluate(scenes, methods, args["episodes"], args["seed"], out, config,
                           workers=args["workers"])
    except EpisodeFailed as err:
        print(f"rasls.evaluate: {err}", file=sys.stderr)
        return 1
    print(table_markdown(summary))
    for method, s in summary.items():
        print(f"{method}: success {100 * s['success_rate']:.1f}% over {s['episodes']} episodes, "
              f"mean final coverage {s['final_coverage_mean']:.3f}, "
              f"{s['planning_ms_per_decision']:.1f} ms planning per decision")
    print(f"wrote {out}/episodes.csv, summary.json, table.md, coverage.png, trajectory_*.png, "
          "run.json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
