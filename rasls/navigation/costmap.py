"""Costmaps for planning on the belief map: inflated obstacles and clearance.

A cell is *blocked* for the robot's centre when the centre of an OCCUPIED cell (or of an extra
obstacle cell, e.g. a detected furniture footprint) lies within ``robot_radius_m + margin_m`` of its
centre, or, unless ``unknown_is_free``, when the cell itself is UNKNOWN. Unknown cells are blocked
but not inflated, so the robot can still drive up to a frontier.
"""

from __future__ import annotations

from functools import lru_cache

import cv2
import numpy as np

from rasls.config import NavigationConfig, RobotConfig
from rasls.mapping.cells import OCCUPIED, UNKNOWN
from rasls.mapping.grid import GridGeometry

_KERNEL_CACHE_SIZE = 32


@lru_cache(maxsize=_KERNEL_CACHE_SIZE)
def disc_kernel(radius_cells: float) -> np.ndarray:
    """``uint8`` ``(2k+1) x (2k+1)`` disc: offsets ``(di, dj)`` with ``di^2 + dj^2 <= radius^2``.

    Example:
        >>> disc_kernel(1.0).tolist()
        [[0, 1, 0], [1, 1, 1], [0, 1, 0]]
    """
    k = int(np.floor(radius_cells + 1e-9))
    di, dj = np.mgrid[-k:k + 1, -k:k + 1]
    kernel = ((di * di + dj * dj) <= radius_cells * radius_cells + 1e-9).astype(np.uint8)
    kernel.flags.writeable = False
    return kernel


def _obstacles(belief: np.ndarray, extra_obstacles: np.ndarray | None) -> np.ndarray:
    occ = np.asarray(belief) == OCCUPIED
    if extra_obstacles is not None:
        extra = np.asarray(extra_obstacles, dtype=bool)
        if extra.shape != occ.shape:
            raise ValueError(
                f"extra_obstacles shape {extra.shape} does not match the belief {occ.shape}"
            )
        occ |= extra
    return occ


def inflate(
    belief: np.ndarray,
    grid: GridGeometry,
    robot_radius_m: float,
    margin_m: float,
    unknown_is_free: bool = False,
    extra_obstacles: np.ndarray | None = None,
) -> np.ndarray:
    """Bool ``H x W``: cells the robot's centre must not enter.

    Args:
        belief: trinary belief map ``H x W``.
        grid: its geometry (for the resolution).
        robot_radius_m: robot footprint radius, metres.
        margin_m: extra clearance beyond the radius, metres.
        unknown_is_free: plan through unknown cells (optimistic) instead of blocking them.
        extra_obstacles: bool ``H x W`` of further obstacles (detected furniture footprints),
            inflated like occupied cells.

    Example:
        >>> b = np.ones((5, 5), dtype=np.uint8); b[2, 2] = 2
        >>> g = GridGeometry(0.0, 0.0, 0.1, 5, 5)
        >>> int(inflate(b, g, 0.1, 0.0).sum())  # the cell and its 4 neighbours
        5
    """
    if belief.shape != grid.shape:
        raise ValueError(f"belief shape {belief.shape} does not match the grid {grid.shape}")
    occ = _obstacles(belief, extra_obstacles)
    radius_cells = (robot_radius_m + margin_m) / grid.resolution_m
    blocked = cv2.dilate(occ.view(np.uint8), disc_kernel(radius_cells)).view(bool)
    if not unknown_is_free:
        blocked |= np.asarray(belief) == UNKNOWN
    return blocked


def inflate_for(
    belief: np.ndarray,
    grid: GridGeometry,
    robot: RobotConfig,
    navigation: NavigationConfig,
    extra_obstacles: np.ndarray | None = None,
) -> np.ndarray:
    """:func:`inflate` with the radius, margin and unknown policy taken from the configs."""
    return inflate(belief, grid, robot.radius_m, navigation.inflation_margin_m,
                   navigation.unknown_is_free, extra_obstacles)


def clearance_m(
    belief: np.ndarray,
    grid: GridGeometry,
    *,
    extra_obstacles: np.ndarray | None = None,
    unknown_is_obstacle: bool = False,
    precise: bool = True,
) -> np.ndarray:
    """Float32 ``H x W``: metres from each cell centre to the nearest obstacle cell centre.

    Obstacles are OCCUPIED cells, ``extra_obstacles`` and, with ``unknown_is_obstacle``, UNKNOWN
    cells; obstacle cells have clearance 0 and a map with no obstacle is ``inf`` everywhere.
    ``precise=True`` uses OpenCV's exact Euclidean transform; ``False`` its 5x5 mask
    approximation (faster, within a few percent).
    """
    obstacles = _obstacles(belief, extra_obstacles)
    if unknown_is_obstacle:
        obstacles |= np.asarray(belief) == UNKNOWN
    return distance_to_mask_m(obstacles, grid, precise=precise)


def distance_to_mask_m(mask: np.ndarray, grid: GridGeometry, *, precise: bool = True) -> np.ndarray:
    """Float32 ``H x W``: metres from each cell centre to the nearest ``True`` cell of ``mask``.

    ``inf`` everywhere when ``mask`` has no ``True`` cell.
    """
    mask = np.asarray(mask, dtype=bool)
    if not mask.any():
        return np.full(mask.shape, np.inf, dtype=np.float32)
    free = np.logical_not(mask).view(np.uint8)
    dist = cv2.distanceTransform(
        free, cv2.DIST_L2, cv2.DIST_MASK_PRECISE if precise else cv2.DIST_MASK_5
    )
    dist *= np.float32(grid.resolution_m)
    return dist
