"""Navigation: inflated costmaps, an obstacle layer of the latest returns, A* global planning,
pure-pursuit path following."""

from rasls.mapping.kernels import disc_kernel
from rasls.navigation.costmap import (
    clearance_m,
    distance_to_mask_m,
    inflate,
    inflate_for,
)
from rasls.navigation.follower import PathFollower
from rasls.navigation.obstacle_layer import RecentReturns, scan_returns_robot_xy
from rasls.navigation.planner import PlanResult, nearest_cell, plan_path

__all__ = [
    "PathFollower",
    "PlanResult",
    "RecentReturns",
    "clearance_m",
    "disc_kernel",
    "distance_to_mask_m",
    "inflate",
    "inflate_for",
    "nearest_cell",
    "plan_path",
    "scan_returns_robot_xy",
]
