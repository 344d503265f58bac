"""``python -m rasls.evaluate``: run exploration methods on scenes and report the paper's metrics.

    python -m rasls.evaluate scenes=val methods=[frontier,dude,ariadne,rasls] episodes=8 \\
        checkpoint=policies out=runs/evaluate [world.slam.backend=oracle]

Keys (``--help`` lists them all, with their defaults):

- ``scenes``: an embedded split (``train``, ``val``), ``test`` (the generated test offices),
  ``maps`` (the six shipped corridor maps with loops), a scene file, a ROS ``map_server`` map
  YAML, a folder of either, or a PNG/PGM floor plan (with ``resolution``, metres per pixel, and
  optionally ``start=[x,y,yaw]``).
- ``methods``: any of ``frontier``, ``dude``, ``random`` (baselines) and ``rasls``,
  ``no_semantics``, ``ariadne`` (learned; see :mod:`rasls.evaluation.methods`).
- ``checkpoint``: the learned methods' policy files: one policy file or training run folder
  (one learned method), or a folder of ``<method>.pt`` files such as ``policies``; a method
  without one there is evaluated with every ``<method>_seed<N>.pt`` file of the folder (one per
  training seed, such as ``policies/seeds``), its episodes pooled over the seeds.
- ``episodes`` per scene; episode ``e`` of every scene is seeded ``seed + e`` for all methods.
- ``workers``: parallel worker processes (``0``: run in this process).
- ``backend``: ``local`` (worker processes here) or ``ray``: ``workers`` Ray actors on the
  cluster at ``ray_address`` (empty: a local Ray instance for the command; ``auto``: the
  cluster ``ray start`` started here; ``host:port`` or ``ray://host:port``), reached within
  ``ray_connect_timeout_s``, with ``ray_runtime_env`` shipping the code to nodes without the
  package (needs the ``ray`` extra: ``pip install -e ".[ray]"``). The results equal the local
  backend's; policy files must be readable at the same path on every node.
- ``world.*``: the world (:class:`rasls.config.WorldConfig`, the same keys as training's
  ``env.world.*``). Evaluation's defaults differ from the world's in two keys:
  ``world.episode.max_decision_steps=32``, the decision budget of the paper's comparison, and
  ``world.slam.backend=pose_graph`` (``oracle``: true poses).
  ``world.mapping.map_size_m=[w,h]`` sets the belief map's size in metres, for maps larger than
  16 x 16 m. The learned policies were trained on the configured size; their candidate lattice
  spreads over whatever map size is set.
- ``animations``: write ``animation_<method>.gif`` beside each trajectory plot (``true``, the
  default; ``false`` saves drawing them, a few seconds per method).

Writes into ``out``: ``episodes.csv`` (one row per episode, appended as episodes finish, so a
partial run leaves a valid file; ``policy`` names the training seed), ``summary.json`` (per
method: success rate, exploration time and path length as min/max/mean/std, collisions per
episode, mean coverage after each decision step, planning milliseconds per decision, 95 %
confidence intervals ``ci95`` over the policies and episodes (:mod:`rasls.evaluation.intervals`)
and each policy's own figures), ``table.md`` (the layout of the paper's Table I, with the
intervals of the mean time and the success rate),
``paired.md`` and ``paired.json`` (when ``frontier`` ran beside another method: every other
method against it episode by episode, the differences in time and success with their 95 %
intervals, :mod:`rasls.evaluation.paired`; ``python -m rasls.paired`` makes the same table over
several evaluations), ``coverage.png`` (mean coverage per decision step with a
one-standard-deviation band: Fig. 5),
one trajectory plot per method (``trajectory_<method>.png``: its first successful episode on the
first scene, or its first episode there when none succeeded, as Fig. 6; every episode of that
scene is drawn in ``trajectories/``) and ``run.json`` (what was evaluated).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from rasls.config import (
    ConfigError,
    EpisodeConfig,
    SlamConfig,
    WorldConfig,
    require,
    require_int,
    require_positive,
)
from rasls.configs import group_options
from rasls.lazy import lazy_exports
from rasls.ray_extra import RayTarget, RuntimeEnv, require_ray
from rasls.structured import EXIT_USAGE, command

if TYPE_CHECKING:
    from rasls.evaluation.episodes import EpisodeRecord, run_episode
    from rasls.evaluation.runner import evaluate
    from rasls.evaluation.summary import summarise, table_markdown

__all__ = ["EpisodeRecord", "EvaluateArgs", "evaluate", "main", "run_episode", "summarise",
           "table_markdown"]

# The evaluation library's entry points, importable from here; loaded on first use, so that
# the command line (``--help``, a refused key) answers without importing torch.
__getattr__ = lazy_exports(__name__, {
    "rasls.evaluation.episodes": ("EpisodeRecord", "run_episode"),
    "rasls.evaluation.runner": ("evaluate",),
    "rasls.evaluation.summary": ("summarise", "table_markdown"),
})

EVALUATION_BACKENDS = ("local", "ray")
"""Where the episodes run: worker processes here, or Ray actors (``backend=ray``)."""
PAPER_DECISION_BUDGET = 32
"""Decision steps per episode in the paper's comparison (Table I)."""


def evaluation_world() -> WorldConfig:
    """The world of an evaluation: the paper's decision budget and pose-graph SLAM."""
    return WorldConfig(episode=EpisodeConfig(max_decision_steps=PAPER_DECISION_BUDGET),
                       slam=SlamConfig(backend="pose_graph"))


@dataclass
class EvaluateArgs:
    """The keys of ``python -m rasls.evaluate`` (see the module docstring)."""

    scenes: str = "val"
    """train, val, test, maps, a scene file, a map_server YAML, a folder, or a floor-plan image."""
    methods: list[str] = field(default_factory=lambda: ["frontier"])
    """Any of frontier, dude, random, rasls, no_semantics, ariadne."""
    episodes: int = 1
    """Episodes per scene; episode e of every scene is seeded seed + e for all methods."""
    seed: int = 0
    """Seed of the first episode of every scene."""
    checkpoint: str = ""
    """The learned methods' policy file, run folder, or folder of <method>.pt files (or of
    <method>_seed<N>.pt files, one per training seed)."""
    slots: str = "reach_unvisited"
    """Decision-slot design the learned methods must have been trained on: reach_unvisited (the
    default chain: the reach slots with the visited nodes' slots masked), reach (without the
    mask), reach_path (reach with the graph-path node feature), paper (the 20 nearest
    neighbours) or any; a policy of another design is refused."""
    out: str = "runs/evaluate"
    """Output folder."""
    workers: int = 0
    """Parallel worker processes (0: run in this process); with backend=ray, Ray actors."""
    backend: str = "local"
    """local: worker processes on this machine; ray: Ray actors on a cluster (the ray extra)."""
    ray_address: str = ""
    """With backend=ray: '' starts a local Ray instance, auto joins the cluster ray start
    started here, host:port or ray://host:port joins that one."""
    ray_connect_timeout_s: float = 20.0
    """With backend=ray: longest wait to reach ray_address; past it the command stops."""
    ray_runtime_env: RuntimeEnv = field(default_factory=RuntimeEnv)
    """With backend=ray: Ray's runtime_env for nodes without the package (working_dir=.)."""
    resolution: float = 0.0
    """Metres per pixel of a floor-plan image given as scenes."""
    start: list[float] = field(default_factory=list)
    """The robot's start [x, y] or [x, y, yaw] (metres, radians) in a floor-plan image."""
    animations: bool = True
    """Write animation_<method>.gif beside each trajectory plot (a few seconds per method)."""
    world: WorldConfig = field(default_factory=evaluation_world)

    def __post_init__(self) -> None:
        require_int(self, 1, "episodes")
        require_int(self, 0, "seed", "workers")
        require(self.backend in EVALUATION_BACKENDS, "EvaluateArgs", "backend",
                f"must be one of {list(EVALUATION_BACKENDS)}", self.backend)
        if self.backend == "ray":
            require_ray("EvaluateArgs", "backend", self.backend)
            require(self.workers >= 1, "EvaluateArgs", "workers",
                    "must be >= 1 with backend=ray (the number of Ray actors)", self.workers)
        require(isinstance(self.ray_address, str), "EvaluateArgs", "ray_address",
                "must be '', auto, host:port or ray://host:port", self.ray_address)
        require_positive(self, "ray_connect_timeout_s")
        require(self.resolution >= 0, "EvaluateArgs", "resolution",
                "must be positive (metres per pixel of a floor-plan image)", self.resolution)
        designs = ["any", *group_options("chain")]
        require(self.slots in designs, "EvaluateArgs", "slots", f"must be one of {designs}",
                self.slots)
        require(len(self.start) in (0, 2, 3), "EvaluateArgs", "start",
                "must be [x,y] or [x,y,yaw] (metres, radians)", self.start)

    def ray_target(self) -> RayTarget | None:
        """Where the episodes run with ``backend=ray``; ``None`` for the local backend."""
        if self.backend != "ray":
            return None
        return RayTarget(self.ray_address, self.ray_connect_timeout_s, self.ray_runtime_env)

    def image_start(self) -> tuple[float, float, float] | None:
        if not self.start:
            return None
        x, y, *yaw = self.start
        return x, y, (yaw[0] if yaw else 0.0)


@command(EvaluateArgs, "rasls.evaluate", __doc__)
def main(args: EvaluateArgs) -> int:
    import torch

    from rasls.env.simulation import map_grid_for
    from rasls.evaluation.methods import resolve_checkpoints
    from rasls.evaluation.paired import PAIRED_FILE, PAIRED_TABLE_FILE, pairs_with_reference
    from rasls.evaluation.runner import EpisodeFailed, evaluate
    from rasls.evaluation.summary import table_markdown
    from rasls.scene.occupancy_image import IMAGE_SUFFIXES
    from rasls.scene.resolve import resolve_scenes
    from rasls.scene.validation import check_scene

    try:
        if Path(args.scenes).suffix.lower() in IMAGE_SUFFIXES and not args.resolution:
            raise ValueError(f"scenes={args.scenes} is a floor-plan image: give "
                             "resolution=<metres per pixel> (or load it through a map_server "
                             "YAML file)")
        methods = resolve_checkpoints(args.methods, args.checkpoint, args.slots, args.world)
        scenes = resolve_scenes(args.scenes, image_resolution_m=args.resolution or None,
                                image_start=args.image_start())
        for scene in scenes:  # refuse a scene that cannot run before any episode is written
            map_grid_for(scene, args.world)
            check_scene(scene, str(scene.source or scene.name), robot=args.world.robot)
    except ValueError as err:  # SceneError, ConfigError and the methods' errors are ValueErrors
        print(f"rasls.evaluate: {err}", file=sys.stderr)
        return EXIT_USAGE
    torch.set_num_threads(1)
    out = Path(args.out)
    try:
        summary = evaluate(scenes, methods, args.episodes, args.seed, out, args.world,
                           workers=args.workers, animations=args.animations,
                           ray_target=args.ray_target())
    except EpisodeFailed as err:
        print(f"rasls.evaluate: {err}", file=sys.stderr)
        return 1
    except ConfigError as err:  # a Ray cluster that cannot be reached or host the workers
        print(f"rasls.evaluate: {err}", file=sys.stderr)
        return EXIT_USAGE
    print(table_markdown(summary))
    for method, s in summary.items():
        print(f"{method}: success {100 * s['success_rate']:.1f}% over {s['episodes']} episodes, "
              f"mean final coverage {s['final_coverage_mean']:.3f}, "
              f"{s['planning_ms_per_decision']:.1f} ms planning per decision")
    paired = f"{PAIRED_TABLE_FILE}, {PAIRED_FILE}, " if pairs_with_reference(summary) else ""
    print(f"wrote {out}/episodes.csv, summary.json, table.md, {paired}coverage.png, "
          f"trajectory_*.png, "
          f"{'animation_*.gif, ' if args.animations else ''}run.json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
