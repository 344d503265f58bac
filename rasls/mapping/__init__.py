"""Mapping: occupancy grid, trinary belief map, semantic layer, SLAM interface, frontiers.

Also the SLAM machinery: noisy odometry, correlative scan matching, SLAM metrics, and the
pose-graph back end :class:`PoseGraphSlam` (loaded on first use, since it imports gtsam).
"""

from typing import Any

from rasls.mapping.cells import BELIEF_DTYPE, FREE, OCCUPIED, UNKNOWN
from rasls.mapping.frontiers import FrontierCluster, frontier_clusters, frontier_mask
from rasls.mapping.grid import GridGeometry
from rasls.mapping.metrics import absolute_trajectory_error, map_accuracy, map_errors
from rasls.mapping.occupancy import OccupancyGrid, segment_cells
from rasls.mapping.odometry import noisy_odometry
from rasls.mapping.scan_matching import (
    LikelihoodField,
    MatchResult,
    SearchWindow,
    densify_scan,
    match_scan,
    scan_points,
)
from rasls.mapping.semantic import SemanticLayer
from rasls.mapping.slam import (
    DeadReckoningSlam,
    LidarScan,
    OracleSlam,
    SlamBackend,
    compose_pose,
    relative_pose,
    wrap_angle,
)

_LAZY = {"PoseGraphSlam": "rasls.mapping.pose_graph", "PoseGraphStats": "rasls.mapping.pose_graph"}
"""Names imported on first access (their module imports gtsam)."""


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "BELIEF_DTYPE",
    "FREE",
    "OCCUPIED",
    "UNKNOWN",
    "DeadReckoningSlam",
    "FrontierCluster",
    "GridGeometry",
    "LidarScan",
    "LikelihoodField",
    "MatchResult",
    "OccupancyGrid",
    "OracleSlam",
    "PoseGraphSlam",
    "PoseGraphStats",
    "SearchWindow",
    "SemanticLayer",
    "SlamBackend",
    "absolute_trajectory_error",
    "compose_pose",
    "densify_scan",
    "frontier_clusters",
    "frontier_mask",
    "map_accuracy",
    "map_errors",
    "match_scan",
    "noisy_odometry",
    "relative_pose",
    "scan_points",
    "segment_cells",
    "wrap_angle",
]
