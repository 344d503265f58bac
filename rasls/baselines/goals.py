"""What the frontier-driven baselines share: the goal blacklist and the policy call.

A baseline chooses a waypoint from the belief map (:meth:`GoalPlanner.choose_goal`); calling it
on an observation of :class:`rasls.env.RASLSEnv` writes that waypoint as ``action``.
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDictBase

from rasls.config import NavigationConfig, RobotConfig
from rasls.mapping.cells import FREE
from rasls.mapping.grid import GridGeometry
from rasls.navigation.costmap import inflate_for
from rasls.navigation.distance import geodesic_distance_m
from rasls.navigation.navigator import costmap_ladder


class GoalBlacklist:
    """Goals whose navigation failed or that revealed less than ``min_progress_m2`` of known free
    area; a later goal within ``radius_m`` of one of them is skipped (``explore_lite``'s rule).

    Call :meth:`update` with each new belief before choosing, and set :attr:`last_goal` to the
    goal chosen.
    """

    def __init__(self, grid: GridGeometry, radius_m: float, min_progress_m2: float) -> None:
        self.grid = grid
        self.radius_m = radius_m
        self.min_progress_m2 = min_progress_m2
        self.goals: list[np.ndarray] = []
        self.last_goal: np.ndarray | None = None
        self._last_free_cells: int | None = None

    def update(self, belief: np.ndarray, nav_failed: bool) -> None:
        """Blacklist the last goal if its navigation failed or gained too little area."""
        free_cells = int(np.count_nonzero(belief == FREE))
        if self.last_goal is not None and self._last_free_cells is not None:
            gained_m2 = (free_cells - self._last_free_cells) * self.grid.cell_area_m2
            if nav_failed or gained_m2 < self.min_progress_m2:
                self.goals.append(self.last_goal)
        self._last_free_cells = free_cells

    def banned(self, xy: np.ndarray) -> np.ndarray:
        """Bool ``[N]``: which of the points ``xy [N, 2]`` (metres) lie near a blacklisted goal."""
        if not self.goals:
            return np.zeros(len(xy), dtype=bool)
        d = np.linalg.norm(xy[:, None, :] - np.array(self.goals)[None, :, :], axis=-1)
        return (d < self.radius_m).any(axis=1)


class GoalPlanner:
    """A policy of the waypoint environment that chooses goals from the belief map.

    Subclasses implement :meth:`reset` and :meth:`choose_goal`. Calling the planner on an
    observation (``belief``, ``semantic``, ``pose``, ``decision_step``, ``nav_failed``) writes the
    goal as ``action`` (float32 ``(x, y)``, metres), the robot's own position when there is none;
    it resets itself when it sees decision step 0 (a new episode).
    """

    grid: GridGeometry
    robot: RobotConfig
    navigation: NavigationConfig

    def reset(self) -> None:
        raise NotImplementedError

    def distance_from_robot_m(self, belief: np.ndarray, footprints: np.ndarray | None,
                              pose: np.ndarray, tight: bool = False) -> np.ndarray:
        """Geodesic distance (metres, ``inf`` where unreachable) of every cell from the robot
        on the navigator's costmap: the belief inflated for the robot (with ``tight``, by the
        recovery's smaller margin), plus ``footprints`` (bool ``[H, W]`` detected furniture) as
        obstacles when given."""
        blocked = inflate_for(belief, self.grid, self.robot, self.navigation,
                              extra_obstacles=footprints, tight=tight)
        return geodesic_distance_m(~blocked, self.grid, pose[:2],
                                   self.navigation.start_snap_radius_m)

    def costmaps(self, semantic: np.ndarray) -> list[tuple[np.ndarray | None, bool]]:
        """The costmaps to judge goals on, in the navigator's fallback order
        (:func:`rasls.navigation.navigator.costmap_ladder`), as ``(footprints, tight)``; the
        rung with footprints only when there are any."""
        footprints = semantic > 0
        return [(footprints if rung.use_detections else None, rung.tight)
                for rung in costmap_ladder(self.navigation)
                if footprints.any() or not rung.use_detections]

    def choose_goal(self, belief: np.ndarray, semantic: np.ndarray, pose: np.ndarray,
                    nav_failed: bool = False) -> np.ndarray | None:
        raise NotImplementedError

    def __call__(self, tensordict: TensorDictBase) -> TensorDictBase:
        if int(tensordict["decision_step"]) == 0:
            self.reset()  # a new episode began
        belief = tensordict["belief"].cpu().numpy()
        semantic = tensordict["semantic"].cpu().numpy()
        pose = tensordict["pose"].cpu().numpy().astype(np.float64)
        nav_failed = bool(tensordict.get("nav_failed", torch.tensor([False])).item())
        goal = self.choose_goal(belief, semantic, pose, nav_failed)
        if goal is None:
            goal = pose[:2]
        tensordict["action"] = torch.as_tensor(goal, dtype=torch.float32)
        return tensordict
