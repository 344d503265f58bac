"""Mapping: occupancy grid, trinary belief map, semantic layer, SLAM interface, frontiers."""

from rasls.mapping.cells import BELIEF_DTYPE, FREE, OCCUPIED, UNKNOWN
from rasls.mapping.frontiers import FrontierCluster, frontier_clusters, frontier_mask
from rasls.mapping.grid import GridGeometry
from rasls.mapping.occupancy import OccupancyGrid, segment_cells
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

__all__ = [
    "BELIEF_DTYPE",
    "FREE",
    "OCCUPIED",
    "UNKNOWN",
    "DeadReckoningSlam",
    "FrontierCluster",
    "GridGeometry",
    "LidarScan",
    "OccupancyGrid",
    "OracleSlam",
    "SemanticLayer",
    "SlamBackend",
    "compose_pose",
    "frontier_clusters",
    "frontier_mask",
    "relative_pose",
    "segment_cells",
    "wrap_angle",
]
