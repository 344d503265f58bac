"""One evaluation episode and what it measured (the rows of ``episodes.csv``)."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from tensordict import TensorDictBase
from torchrl.envs import EnvBase, TransformedEnv
from torchrl.envs.utils import step_mdp

from rasls.env.waypoint_env import RASLSEnv
from rasls.navigation.navigator import NavigationStatus

if TYPE_CHECKING:
    from rasls.evaluation.animation import EpisodeFrames

Planner = Callable[[TensorDictBase], TensorDictBase]
"""Writes ``action`` into an observation and returns it."""
Observer = Callable[[TensorDictBase], None]
"""Sees each stepped tensordict (an observation, its ``action`` and the ``next`` observation)."""

EPISODES_FILE = "episodes.csv"
"""The file of an evaluation's rows (one :class:`EpisodeRecord` each)."""
CSV_DECIMALS = 4
"""Decimals kept in ``episodes.csv`` (the simulation's float32 figures carry no more)."""


@dataclass
class EpisodeRecord:
    """What one episode measured (ground-truth path length, simulated time)."""

    method: str
    scene: str
    episode: int
    seed: int
    success: bool
    crashed: bool
    final_coverage: float
    decision_steps: int
    exploration_time_s: float
    path_length_m: float
    collisions: int
    planning_ms_per_decision: float
    """Wall-clock milliseconds per decision of the method's own work: the planner or policy
    call, plus the transform chain (graph, semantic code, rewards) for a learned method."""
    ate_rmse_m: float = math.nan
    """Absolute trajectory error of the SLAM estimate (0 under the oracle back end)."""
    map_accuracy: float = math.nan
    """Share of known belief cells that agree with the ground-truth raster."""
    coverage_per_step: list[float] = field(default_factory=list)
    trajectory_xy: np.ndarray | None = field(default=None, repr=False)
    decision_xy: np.ndarray | None = field(default=None, repr=False)
    frames: EpisodeFrames | None = field(default=None, repr=False, compare=False)
    """The episode's animation frames, when it was recorded (:mod:`rasls.evaluation.animation`)."""
    policy: str = ""
    """Which of the method's policies drove: its training seed (``seed1``) when the method was
    evaluated over several, ``""`` for a baseline or a single policy file."""

    CSV_FIELDS = ("method", "policy", "scene", "episode", "seed", "success", "crashed",
                  "final_coverage", "decision_steps", "exploration_time_s", "path_length_m",
                  "collisions", "planning_ms_per_decision", "ate_rmse_m", "map_accuracy")

    def csv_row(self) -> dict[str, object]:
        row = {k: getattr(self, k) for k in self.CSV_FIELDS}
        return {k: round(v, CSV_DECIMALS) if isinstance(v, float) else v for k, v in row.items()}

    @classmethod
    def from_csv_row(cls, row: dict[str, str], where: str) -> EpisodeRecord:
        """The record of one ``episodes.csv`` row (without the per-step coverage and the
        trajectory, which the file does not keep).

        Raises:
            ValueError: a column is missing or a value is not of its column's type, naming
                ``where`` (the file and line) and the column.
        """
        values: dict[str, object] = {}
        for name in cls.CSV_FIELDS:
            text = row.get(name)
            if text is None:
                raise ValueError(f"{where}: no '{name}' column (episodes.csv of rasls.evaluate "
                                 f"has {', '.join(cls.CSV_FIELDS)})")
            kind = cls.__dataclass_fields__[name].type
            try:
                if kind == "bool":
                    if text not in ("True", "False"):
                        raise ValueError(text)
                    values[name] = text == "True"
                elif kind == "int":
                    values[name] = int(text)
                elif kind == "float":
                    values[name] = float(text)
                else:
                    values[name] = text
            except ValueError:
                raise ValueError(f"{where}: column '{name}' must be of type {kind}, got "
                                 f"{text!r}") from None
        return cls(**values)  # type: ignore[arg-type]


def bare_env(env: EnvBase) -> RASLSEnv:
    """The waypoint environment under ``env`` (``env`` itself when it has no transforms)."""
    base = env.base_env if isinstance(env, TransformedEnv) else env
    if not isinstance(base, RASLSEnv):
        raise TypeError(f"expected a RASLSEnv, possibly transformed; got {type(base).__name__}")
    return base


def run_episode(env: EnvBase, planner: Planner, method: str, episode: int,
                seed: int, observer: Observer | None = None, policy: str = "") -> EpisodeRecord:
    """One episode of ``planner`` on ``env`` (a :class:`RASLSEnv` or one in a transform chain),
    seeded with ``seed``; it ends when the environment says done (success coverage reached,
    a crash, or the decision budget spent). ``observer``, when given, sees every step (outside
    the timed planning)."""
    base = bare_env(env)
    env.set_seed(seed)
    td = env.reset()
    sim = base.sim
    assert sim is not None
    coverage = [float(td["coverage"])]
    planning_s: list[float] = []
    collisions = 0
    crashed = False
    success_time = math.nan
    success_coverage = base.world_config.episode.success_coverage
    while True:
        start = time.perf_counter()
        td = planner(td)
        planned = time.perf_counter()
        td = env.step(td)
        # The transform chain's share of the step is the method's work, not the world's.
        chain_s = max(time.perf_counter() - planned - base.last_step_wall_s, 0.0)
        planning_s.append(planned - start + chain_s)
        if observer is not None:
            observer(td)
        nxt = td["next"]
        collisions += int(nxt["nav_status"].item() == NavigationStatus.COLLISION)
        coverage.append(float(nxt["coverage"]))
        if coverage[-1] >= success_coverage and math.isnan(success_time):
            success_time = sim.time_s
        if bool(nxt["done"].item()):
            crashed = bool(nxt["terminated"].item()) and coverage[-1] < success_coverage
            break
        td = step_mdp(td)
    success = coverage[-1] >= success_coverage and not crashed
    slam_metrics = sim.slam_metrics()
    return EpisodeRecord(
        method=method, policy=policy, scene=base.scene.name, episode=episode, seed=seed,
        success=success, crashed=crashed, final_coverage=coverage[-1],
        decision_steps=len(coverage) - 1,
        exploration_time_s=success_time if success else sim.time_s,
        path_length_m=sim.path_length_m, collisions=collisions,
        planning_ms_per_decision=1e3 * float(np.mean(planning_s)),
        ate_rmse_m=slam_metrics["ate_rmse_m"], map_accuracy=slam_metrics["map_accuracy"],
        coverage_per_step=coverage, trajectory_xy=base.episode_trajectory_xy,
        decision_xy=base.decision_points_xy[:-1],
    )
