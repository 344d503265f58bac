"""Drive to a waypoint: global A* on the inflated belief, a path follower, replanning, a timeout."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from rasls.config import NavigationConfig, RobotConfig
from rasls.mapping.grid import GridGeometry
from rasls.navigation.follower import PathFollower
from rasls.navigation.planner import (
    REASON_GOAL_BLOCKED,
    REASON_START_BLOCKED,
    REASON_UNREACHABLE,
    PlanResult,
    plan_path,
)

_RECOVERABLE = (REASON_UNREACHABLE, REASON_GOAL_BLOCKED, REASON_START_BLOCKED)
"""Planning failures that a plan on a less crowded costmap may overcome."""
_PATH_CHECK_STEP_CELLS = 0.5
"""Spacing, in cells, of the points at which the rest of a path is checked against the map."""


class NavigationStatus(enum.IntEnum):
    """How a navigation ended. ``REACHED`` is the only success."""

    REACHED = 0
    COLLISION = 1
    UNREACHABLE = 2
    TIMEOUT = 3
    GOAL_IN_OBSTACLE = 4
    GOAL_OUTSIDE_MAP = 5

    @classmethod
    def from_plan_reason(cls, reason: str) -> NavigationStatus:
        return {"goal_in_obstacle": cls.GOAL_IN_OBSTACLE,
                "goal_outside_map": cls.GOAL_OUTSIDE_MAP}.get(reason, cls.UNREACHABLE)


class MobileBase(Protocol):
    """What the navigator drives: a robot that senses and maps while it moves."""

    grid: GridGeometry

    @property
    def time_s(self) -> float: ...

    @property
    def pose_estimate(self) -> np.ndarray: ...

    @property
    def true_pose(self) -> np.ndarray: ...

    def blocked(self, use_detections: bool = True, tight: bool = False) -> np.ndarray: ...

    def tick(self, linear_mps: float, angular_radps: float) -> bool: ...


@dataclass(frozen=True)
class Costmap:
    """Which obstacles a plan avoids: with the camera's footprints or the lidar's alone, and
    with the full inflation margin or the recovery's tighter one."""

    use_detections: bool
    tight: bool

    def of(self, base: MobileBase) -> np.ndarray:
        """The blocked cells of ``base`` on this costmap."""
        return base.blocked(self.use_detections, self.tight)


COSTMAP_LADDER = (Costmap(True, False), Costmap(False, False), Costmap(False, True))
"""The costmaps a navigation plans on, in the order it falls back when a plan fails."""


def costmap_ladder(config: NavigationConfig) -> tuple[Costmap, ...]:
    """The rungs of :data:`COSTMAP_LADDER` that ``config`` uses: the tight one only where the
    recovery's margin is smaller than the full one."""
    if config.recovery_inflation_margin_m < config.inflation_margin_m:
        return COSTMAP_LADDER
    return COSTMAP_LADDER[:-1]


@dataclass
class NavigationResult:
    """The outcome of one navigation to a waypoint.

    Attributes:
        status: how it ended.
        trajectory: ``[T, 3]`` true poses ``(x_m, y_m, yaw_rad)``, first = where it started.
        estimated_trajectory: ``[T, 3]`` the same instants as the SLAM estimates them (what the
            robot itself knows of its path).
        path_length_m: length of the executed trajectory (true poses).
        duration_s: simulated time spent driving and turning (planning takes no simulated time).
        planned_path_xy: the last global plan ``[n, 2]`` in metres (empty when none was found).
        replans: how many times the global path was recomputed after the first plan.
    """

    status: NavigationStatus
    trajectory: np.ndarray
    path_length_m: float
    duration_s: float
    planned_path_xy: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    replans: int = 0
    estimated_trajectory: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    @property
    def reached(self) -> bool:
        return self.status == NavigationStatus.REACHED

    @property
    def collided(self) -> bool:
        return self.status == NavigationStatus.COLLISION


def _path_blocked(path_xy: np.ndarray, blocked: np.ndarray, grid: GridGeometry,
                  skip_m: float) -> bool:
    """Whether any cell along the remaining path (after the first ``skip_m``) is blocked."""
    if len(path_xy) < 2:
        return False
    seg = np.diff(path_xy, axis=0)
    lengths = np.linalg.norm(seg, axis=1)
    step = grid.resolution_m * _PATH_CHECK_STEP_CELLS
    counts = np.maximum(np.ceil(lengths / step).astype(int), 1)
    t = np.concatenate([np.arange(n) / n for n in counts])
    index = np.repeat(np.arange(len(seg)), counts)
    points = np.vstack([path_xy[index] + seg[index] * t[:, None], path_xy[-1:]])
    travelled = np.concatenate([np.concatenate([[0.0], np.cumsum(lengths)])[index]
                                + lengths[index] * t, [lengths.sum()]])
    points = points[travelled >= skip_m]
    cells = grid.world_to_cell(points)
    inside = grid.contains_cell(cells)
    return bool(blocked[cells[inside, 0], cells[inside, 1]].any())


def resample_path(path_xy: np.ndarray, count: int) -> np.ndarray:
    """``count`` points ``[count, 2]`` evenly spaced by arc length along the polyline
    ``path_xy`` (``[n, 2]``, n >= 1; a single point is repeated).

    Example:
        >>> resample_path(np.array([[0.0, 0.0], [2.0, 0.0]]), 3).tolist()
        [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]
    """
    path_xy = np.asarray(path_xy, dtype=np.float64).reshape(-1, 2)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path_xy, axis=0), axis=1))])
    if arc[-1] <= 0.0:
        return np.repeat(path_xy[:1], count, axis=0)
    at = np.linspace(0.0, arc[-1], count)
    return np.stack([np.interp(at, arc, path_xy[:, 0]), np.interp(at, arc, path_xy[:, 1])], -1)


class Navigator:
    """Plans on the base's inflated belief and follows the plan until arrival or failure.

    The rest of the path is checked against the map every ``replan_period_s`` of simulated time
    and replanned when newly mapped obstacles block it; a navigation fails on a collision, when no
    plan exists (unreachable goal, goal in an obstacle or outside the map), or after ``timeout_s``.
    When the goal is unreachable only because of detected furniture footprints (they close the
    way, cover the goal or the robot), the plan falls back to the lidar's obstacles alone for the
    rest of that navigation, at the first plan or at a replan (footprints seen while driving);
    when it is unreachable on those too, to the lidar's obstacles inflated with the recovery's
    tighter margin (``recovery_inflation_margin_m``; :data:`COSTMAP_LADDER`).
    """

    def __init__(self, robot: RobotConfig, config: NavigationConfig) -> None:
        self.robot = robot
        self.config = config
        self.follower = PathFollower(robot, config)

    def _plan(self, blocked: np.ndarray, base: MobileBase, goal_xy: np.ndarray) -> PlanResult:
        cfg = self.config
        return plan_path(blocked, base.grid, base.pose_estimate[:2], goal_xy,
                         cfg.goal_snap_radius_m, start_snap_radius_m=cfg.start_snap_radius_m,
                         clearance_weight=cfg.clearance_weight,
                         clearance_falloff_m=cfg.clearance_falloff_m,
                         shortcut_keeps_clearance=cfg.shortcut_keeps_clearance,
                         shortcut_slack_cells=cfg.shortcut_slack_cells)

    def _plan_with_recovery(self, base: MobileBase, goal_xy: np.ndarray, blocked: np.ndarray,
                            level: int) -> tuple[PlanResult, int]:
        """Plan on ``blocked`` (the costmap of ladder rung ``level``); while the plan fails in a
        recoverable way, plan again on the next rung, as a costmap clearing would: the camera's
        footprints may close a passage the lidar sees open, or cover the goal or the robot
        itself (a footprint estimated too large, or the robot between a table's legs), and the
        full inflation margin may close the way out of a tight spot the robot drove into.
        Returns the plan and the rung it was made on, which the rest of the navigation keeps."""
        ladder = costmap_ladder(self.config)
        plan = self._plan(blocked, base, goal_xy)
        while not plan.ok and plan.reason in _RECOVERABLE and level + 1 < len(ladder):
            level += 1
            plan = self._plan(ladder[level].of(base), base, goal_xy)
        return plan, level

    def navigate(self, base: MobileBase, goal_xy: np.ndarray) -> NavigationResult:
        """Drive ``base`` to ``goal_xy`` (metres); see the class docstring for how it ends."""
        cfg = self.config
        goal_xy = np.asarray(goal_xy, dtype=np.float64)
        start_time = base.time_s
        poses = [base.true_pose]
        estimates = [base.pose_estimate]

        def finish(status: NavigationStatus, plan_xy: np.ndarray, replans: int) -> NavigationResult:
            trajectory = np.array(poses)
            steps = np.linalg.norm(np.diff(trajectory[:, :2], axis=0), axis=1)
            return NavigationResult(status, trajectory, float(steps.sum()),
                                    base.time_s - start_time, plan_xy, replans,
                                    np.array(estimates))

        ladder = costmap_ladder(self.config)
        plan, level = self._plan_with_recovery(base, goal_xy, ladder[0].of(base), 0)
        if not plan.ok:
            return finish(NavigationStatus.from_plan_reason(plan.reason), np.zeros((0, 2)), 0)
        self.follower.set_path(plan.path_xy)
        last_plan_s, replans = base.time_s, 0
        while not self.follower.done(base.pose_estimate):
            if base.time_s - start_time >= cfg.timeout_s:
                return finish(NavigationStatus.TIMEOUT, plan.path_xy, replans)
            linear, angular = self.follower.command(base.pose_estimate)
            collided = base.tick(linear, angular)
            poses.append(base.true_pose)
            estimates.append(base.pose_estimate)
            if collided:
                return finish(NavigationStatus.COLLISION, plan.path_xy, replans)
            due = base.time_s - last_plan_s >= cfg.replan_period_s
            if due:
                blocked = ladder[level].of(base)
                if _path_blocked(self.follower.remaining_path(), blocked, base.grid,
                                 skip_m=self.robot.radius_m):
                    plan, level = self._plan_with_recovery(base, goal_xy, blocked, level)
                    replans += 1
                    if not plan.ok:
                        return finish(NavigationStatus.from_plan_reason(plan.reason),
                                      np.zeros((0, 2)), replans)
                    self.follower.set_path(plan.path_xy)
                last_plan_s = base.time_s
        return finish(NavigationStatus.REACHED, plan.path_xy, replans)
