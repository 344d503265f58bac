"""Costmaps for planning on the belief map: inflated obstacles and clearance.

A cell is *blocked* for the robot's centre when the centre of an OCCUPIED cell (or of an extra
obstacle cell, e.g. a detected furniture footprint) lies within ``robot_radius_m + margin_m`` of its
centre, or, unless ``unknown_is_free``, when the cell itself is UNKNOWN. Unknown cells are blocked
but not inflated, so the robot can still drive up to a frontier. Thin unknown slivers inside mapped
free space (the gaps a lidar leaves between diverging beams, or the shadow of a table leg) would
cut the free space into pieces; ``unknown_gap_cells`` treats unknown cells that a morphological
closing of the free space covers as free.
"""

from __future__ import annotations

import cv2
import numpy as np

from rasls.config import NavigationConfig, RobotConfig
from rasls.mapping.cells import FREE, OCCUPIED, UNKNOWN
from rasls.mapping.grid import GridGeometry
from rasls.mapping.kernels import disc_kernel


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
    unknown_gap_cells: int = 0,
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
        unknown_gap_cells: unknown cells covered by a closing of the FREE cells with a square of
            side ``2 * unknown_gap_cells + 1`` count as free (0: every unknown cell is blocked).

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
        blocked |= fill_unknown_gaps(belief, unknown_gap_cells) == UNKNOWN
    return blocked


def fill_unknown_gaps(belief: np.ndarray, gap_cells: int) -> np.ndarray:
    """The belief with unknown slivers inside free space set FREE.

    An UNKNOWN cell becomes FREE when a morphological closing of the FREE cells with a square of
    side ``2 * gap_cells + 1`` covers it; ``gap_cells = 0`` returns the belief unchanged.

    Example:
        >>> b = np.full((5, 5), FREE, dtype=np.uint8); b[:, 2] = UNKNOWN
        >>> fill_unknown_gaps(b, 1)[:, 2].tolist()  # the ends touch the map's edge
        [0, 1, 1, 1, 0]
    """
    belief = np.asarray(belief)
    if gap_cells <= 0:
        return belief
    side = 2 * int(gap_cells) + 1
    free = (belief == FREE).view(np.uint8)
    # Outside the map counts as not free, so unknown cells along the map's edge stay unknown.
    closed = cv2.morphologyEx(free, cv2.MORPH_CLOSE, np.ones((side, side), np.uint8),
                              borderType=cv2.BORDER_CONSTANT, borderValue=0).view(bool)
    filled = belief.copy()
    filled[closed & (belief == UNKNOWN)] = FREE
    return filled


def inflate_for(
    belief: np.ndarray,
    grid: GridGeometry,
    robot: RobotConfig,
    navigation: NavigationConfig,
    extra_obstacles: np.ndarray | None = None,
    tight: bool = False,
) -> np.ndarray:
    """:func:`inflate` with the radius, margin and unknown policy taken from the configs; with
    ``tight``, the recovery's smaller margin (``navigation.recovery_inflation_margin_m``)."""
    margin_m = navigation.recovery_inflation_margin_m if tight else navigation.inflation_margin_m
    return inflate(belief, grid, robot.radius_m, margin_m, navigation.unknown_is_free,
                   extra_obstacles, navigation.unknown_gap_cells)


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
