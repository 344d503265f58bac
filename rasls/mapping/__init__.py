"""Mapping: occupancy grid, trinary belief map, semantic layer, SLAM interface, frontiers."""

from rasls.mapping.cells import FREE, OCCUPIED, UNKNOWN
from rasls.mapping.grid import GridGeometry

__all__ = ["FREE", "OCCUPIED", "UNKNOWN", "GridGeometry"]
