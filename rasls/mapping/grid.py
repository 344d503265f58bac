"""Geometry of a 2D grid laid over the floor plane.

Every raster in RASLS (the belief map, the semantic layer, the ground-truth raster, the navigation
costmap) shares one :class:`GridGeometry`, so a cell index means the same place everywhere.

Conventions: arrays are indexed ``[row, col]``; row grows with ``y`` and column with ``x``; cell
``(row, col)`` covers ``x`` in ``[x0 + col * res, x0 + (col + 1) * res)`` and ``y`` in
``[y0 + row * res, y0 + (row + 1) * res)`` in metres, where ``(x0, y0)`` is the grid origin
(the map's minimum corner).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class GridGeometry:
    """A ``height_cells x width_cells`` grid of square cells of ``resolution_m`` metres.

    Example:
        >>> grid = GridGeometry.from_bounds(((0.0, 0.0), (2.0, 1.0)), resolution_m=0.05)
        >>> grid.shape
        (20, 40)
        >>> grid.world_to_cell(np.array([[0.07, 0.96]])).tolist()
        [[19, 1]]
    """

    origin_x_m: float
    origin_y_m: float
    resolution_m: float
    height_cells: int
    width_cells: int

    @classmethod
    def from_bounds(
        cls, bounds: tuple[tuple[float, float], tuple[float, float]], resolution_m: float
    ) -> GridGeometry:
        """The smallest grid of ``resolution_m`` cells that covers the rectangle ``bounds``."""
        (x0, y0), (x1, y1) = bounds
        if resolution_m <= 0:
            raise ValueError(f"grid resolution must be positive, got {resolution_m} m")
        width = max(1, math.ceil(round((x1 - x0) / resolution_m, 6)))
        height = max(1, math.ceil(round((y1 - y0) / resolution_m, 6)))
        return cls(float(x0), float(y0), float(resolution_m), int(height), int(width))

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)``."""
        return (self.height_cells, self.width_cells)

    @property
    def size_m(self) -> tuple[float, float]:
        """Extent ``(x, y)`` in metres."""
        return (self.width_cells * self.resolution_m, self.height_cells * self.resolution_m)

    @property
    def cell_area_m2(self) -> float:
        return self.resolution_m * self.resolution_m

    def world_to_cell(self, xy: np.ndarray) -> np.ndarray:
        """Metres ``[..., 2]`` (x, y) to integer cells ``[..., 2]`` (row, col); not clipped."""
        xy = np.asarray(xy, dtype=np.float64)
        col = np.floor((xy[..., 0] - self.origin_x_m) / self.resolution_m)
        row = np.floor((xy[..., 1] - self.origin_y_m) / self.resolution_m)
        return np.stack([row, col], axis=-1).astype(np.int64)

    def cell_to_world(self, rc: np.ndarray) -> np.ndarray:
        """Cells ``[..., 2]`` (row, col) to the metres ``[..., 2]`` (x, y) of their centres."""
        rc = np.asarray(rc, dtype=np.float64)
        x = self.origin_x_m + (rc[..., 1] + 0.5) * self.resolution_m
        y = self.origin_y_m + (rc[..., 0] + 0.5) * self.resolution_m
        return np.stack([x, y], axis=-1)

    def contains_cell(self, rc: np.ndarray) -> np.ndarray:
        """Bool ``[...]``: whether each (row, col) lies inside the grid."""
        rc = np.asarray(rc)
        return (
            (rc[..., 0] >= 0)
            & (rc[..., 0] < self.height_cells)
            & (rc[..., 1] >= 0)
            & (rc[..., 1] < self.width_cells)
        )

    def contains_world(self, xy: np.ndarray) -> np.ndarray:
        """Bool ``[...]``: whether each (x, y) in metres lies inside the grid."""
        return self.contains_cell(self.world_to_cell(xy))

    def cell_centres(self) -> tuple[np.ndarray, np.ndarray]:
        """``(x, y)`` arrays of shape ``(rows, cols)``: metre coordinates of every cell centre."""
        xs = self.origin_x_m + (np.arange(self.width_cells) + 0.5) * self.resolution_m
        ys = self.origin_y_m + (np.arange(self.height_cells) + 0.5) * self.resolution_m
        return np.meshgrid(xs, ys)
