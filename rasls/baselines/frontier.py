"""Nearest-frontier exploration (Yamauchi, 1997) with the practical parts of ``explore_lite``.

Each decision picks the frontier cluster of least cost

    cost = distance_weight * path_distance_m - size_weight * size_m

where ``path_distance_m`` is the geodesic distance from the robot to the cluster's nearest reachable
cell on the inflated belief and ``size_m`` is the cluster's size in cells times the cell size.
Clusters
smaller than ``min_frontier_cells`` are ignored. A goal whose navigation failed, or that added less
than ``min_progress_m2`` of known area, is blacklisted: later goals within ``blacklist_radius_m`` of
it are skipped. The planner drives the waypoint environment like any other policy: it reads the
observation (``belief``, ``semantic``, ``pose``) and writes ``action``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rasls.baselines.goals import GoalBlacklist, GoalPlanner
from rasls.config import NavigationConfig, RobotConfig, require, require_non_negative
from rasls.mapping.frontiers import (
    EXPLORE_LITE_DISTANCE_WEIGHT,
    EXPLORE_LITE_MIN_FRONTIER_CELLS,
    EXPLORE_LITE_SIZE_WEIGHT,
    FrontierCluster,
    frontier_clusters,
)
from rasls.mapping.grid import GridGeometry
from rasls.navigation.costmap import fill_unknown_gaps


@dataclass(frozen=True)
class FrontierConfig:
    """Weights and limits of the nearest-frontier planner (``explore_lite``'s defaults)."""

    distance_weight: float = EXPLORE_LITE_DISTANCE_WEIGHT
    """``explore_lite``'s ``potential_scale``: cost per metre of path."""
    size_weight: float = EXPLORE_LITE_SIZE_WEIGHT
    """``explore_lite``'s ``gain_scale``: reward per metre of frontier."""
    min_frontier_cells: int = EXPLORE_LITE_MIN_FRONTIER_CELLS
    blacklist_radius_m: float = 0.5
    min_progress_m2: float = 0.05
    """A goal that revealed less known area than this is treated as no progress."""

    def __post_init__(self) -> None:
        require_non_negative(self, "distance_weight", "size_weight", "blacklist_radius_m",
                             "min_progress_m2")
        require(isinstance(self.min_frontier_cells, int) and self.min_frontier_cells >= 1,
                "FrontierConfig", "min_frontier_cells", "must be an integer >= 1",
                self.min_frontier_cells)


class NearestFrontierPlanner(GoalPlanner):
    """Chooses waypoints for :class:`rasls.env.RASLSEnv` by nearest-frontier exploration.

    Call it on an observation to get the same tensordict with ``action`` written; call
    :meth:`reset` at the start of each episode (it resets itself when it sees decision step 0).
    With no reachable frontier left it sends the robot
    to where it stands.

    Example:
        >>> from rasls.env import RASLSEnv
        >>> from rasls.scene.embedded import load_embedded
        >>> env = RASLSEnv(load_embedded("val")[0])
        >>> planner = NearestFrontierPlanner(env.grid)
        >>> td = env.rollout(3, planner, auto_reset=True)
    """

    def __init__(self, grid: GridGeometry, config: FrontierConfig | None = None,
                 robot: RobotConfig | None = None,
                 navigation: NavigationConfig | None = None) -> None:
        self.grid = grid
        self.config = config or FrontierConfig()
        self.robot = robot or RobotConfig()
        self.navigation = navigation or NavigationConfig()
        self.reset()

    def reset(self) -> None:
        cfg = self.config
        self._blacklist = GoalBlacklist(self.grid, cfg.blacklist_radius_m, cfg.min_progress_m2)

    @property
    def blacklist(self) -> list[np.ndarray]:
        """The blacklisted goals ``(x, y)`` of this episode."""
        return self._blacklist.goals

    def choose_goal(self, belief: np.ndarray, semantic: np.ndarray, pose: np.ndarray,
                    nav_failed: bool = False) -> np.ndarray | None:
        """The next waypoint ``(x, y)`` in metres, or ``None`` when no frontier is reachable.

        Reachability is judged on the navigator's costmap with the detected furniture footprints
        and, when that leaves no frontier, on the costmaps the navigator falls back to
        (:meth:`costmaps`).
        """
        self._blacklist.update(belief, nav_failed)
        # Frontiers of the belief as the planner sees it: slivers between beams are not frontiers.
        planning_belief = fill_unknown_gaps(belief, self.navigation.unknown_gap_cells)
        clusters = frontier_clusters(planning_belief, self.grid,
                                     min_size_cells=self.config.min_frontier_cells)
        goal = None
        for footprints, tight in self.costmaps(semantic):
            goal = self._best_frontier(clusters, belief, footprints, pose, tight)
            if goal is not None:
                break
        self._blacklist.last_goal = goal
        return goal

    def _best_frontier(self, clusters: list[FrontierCluster], belief: np.ndarray,
                       footprints: np.ndarray | None, pose: np.ndarray,
                       tight: bool = False) -> np.ndarray | None:
        """The cheapest allowed frontier cell reachable on the costmap with ``footprints``
        (with ``tight``, the recovery's smaller inflation)."""
        distance = self.distance_from_robot_m(belief, footprints, pose, tight)
        best_cost, best_goal = np.inf, None
        cfg = self.config
        for cluster in clusters:
            rows, cols = cluster.cells_rc[:, 0], cluster.cells_rc[:, 1]
            d = distance[rows, cols]
            reachable = np.isfinite(d)
            if not reachable.any():
                continue
            cells_xy = self.grid.cell_to_world(cluster.cells_rc[reachable])
            allowed = ~self._blacklist.banned(cells_xy)
            if not allowed.any():
                continue
            d_allowed = d[reachable][allowed]
            nearest = int(np.argmin(d_allowed))
            size_m = cluster.size * self.grid.resolution_m
            cost = cfg.distance_weight * float(d_allowed[nearest]) - cfg.size_weight * size_m
            if cost < best_cost:
                best_cost, best_goal = cost, cells_xy[allowed][nearest]
        return best_goal
