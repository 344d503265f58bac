"""A reference planner: a uniformly random known-free cell that the robot can reach."""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDictBase

from rasls.config import NavigationConfig, RobotConfig
from rasls.mapping.grid import GridGeometry
from rasls.navigation.costmap import inflate_for
from rasls.navigation.distance import geodesic_distance_m


class RandomWaypointPlanner:
    """Sends the robot to a random reachable cell of the inflated known-free space.

    Example:
        >>> from rasls.env import RASLSEnv
        >>> from rasls.scene.embedded import load_embedded
        >>> env = RASLSEnv(load_embedded("val")[0])
        >>> td = env.rollout(2, RandomWaypointPlanner(env.grid, np.random.default_rng(0)))
    """

    def __init__(self, grid: GridGeometry, rng: np.random.Generator,
                 robot: RobotConfig | None = None,
                 navigation: NavigationConfig | None = None) -> None:
        self.grid = grid
        self.rng = rng
        self.robot = robot or RobotConfig()
        self.navigation = navigation or NavigationConfig()

    def choose_goal(self, belief: np.ndarray, semantic: np.ndarray,
                    pose: np.ndarray) -> np.ndarray:
        blocked = inflate_for(belief, self.grid, self.robot, self.navigation,
                              extra_obstacles=semantic > 0)
        reachable = np.isfinite(geodesic_distance_m(~blocked, self.grid, pose[:2],
                                       self.navigation.start_snap_radius_m)) & ~blocked
        cells = np.argwhere(reachable)
        if len(cells) == 0:
            return pose[:2].copy()
        return self.grid.cell_to_world(cells[self.rng.integers(len(cells))])

    def __call__(self, tensordict: TensorDictBase) -> TensorDictBase:
        goal = self.choose_goal(tensordict["belief"].cpu().numpy(),
                                tensordict["semantic"].cpu().numpy(),
                                tensordict["pose"].cpu().numpy().astype(np.float64))
        tensordict["action"] = torch.as_tensor(goal, dtype=torch.float32)
        return tensordict
