"""Geodesic (path) distance over a grid, by Dijkstra's algorithm in a compiled kernel."""

from __future__ import annotations

import heapq
import math

import numba
import numpy as np

from rasls.mapping.grid import GridGeometry
from rasls.navigation.planner import nearest_cell

_SQRT2 = math.sqrt(2.0)


@numba.njit(cache=True)
def _dijkstra_8(passable: np.ndarray, start_row: int, start_col: int) -> np.ndarray:
    height, width = passable.shape
    dist = np.full((height, width), np.inf, dtype=np.float64)
    dist[start_row, start_col] = 0.0
    heap = [(0.0, start_row, start_col)]
    d_rows = (-1, -1, -1, 0, 0, 1, 1, 1)
    d_cols = (-1, 0, 1, -1, 1, -1, 0, 1)
    costs = (_SQRT2, 1.0, _SQRT2, 1.0, 1.0, _SQRT2, 1.0, _SQRT2)
    while heap:
        d, r, c = heapq.heappop(heap)
        if d > dist[r, c]:
            continue
        for k in range(8):
            nr, nc = r + d_rows[k], c + d_cols[k]
            if 0 <= nr < height and 0 <= nc < width and passable[nr, nc]:
                # No corner cutting: a diagonal move needs both side cells passable.
                if costs[k] > 1.0 and not (passable[r, nc] and passable[nr, c]):
                    continue
                nd = d + costs[k]
                if nd < dist[nr, nc]:
                    dist[nr, nc] = nd
                    heapq.heappush(heap, (nd, nr, nc))
    return dist


def geodesic_distance_m(passable: np.ndarray, grid: GridGeometry, start_xy: np.ndarray,
                        start_snap_radius_m: float = 0.0) -> np.ndarray:
    """Shortest 8-connected path length in metres from ``start_xy`` to every cell (``inf`` where
    unreachable), moving only through ``passable`` cells.

    A start on an impassable cell (a robot that brushed past an obstacle stands inside its
    inflation) leaves from the nearest passable cell within ``start_snap_radius_m``, as the planner
    does; without one, or outside the grid, the start reaches nothing but itself.

    Example:
        >>> grid = GridGeometry(0.0, 0.0, 1.0, 1, 4)
        >>> geodesic_distance_m(np.ones((1, 4), bool), grid, np.array([0.5, 0.5])).tolist()
        [[0.0, 1.0, 2.0, 3.0]]
    """
    passable = np.ascontiguousarray(passable, dtype=np.bool_)
    row, col = (int(v) for v in grid.world_to_cell(np.asarray(start_xy, dtype=np.float64)))
    dist = np.full(passable.shape, np.inf)
    if not grid.contains_cell(np.array([row, col])):
        return dist
    if not passable[row, col]:
        snapped = nearest_cell(passable, grid, np.asarray(start_xy, dtype=np.float64),
                               start_snap_radius_m) if start_snap_radius_m > 0 else None
        if snapped is None:
            dist[row, col] = 0.0
            return dist
        offset_m = float(np.linalg.norm(grid.cell_to_world(snapped) - np.asarray(start_xy)))
        return _dijkstra_8(passable, int(snapped[0]), int(snapped[1])) * grid.resolution_m \
            + offset_m
    return _dijkstra_8(passable, row, col) * grid.resolution_m
