"""The heading an office's walls give: the Manhattan-world assumption for the pose graph.

Office walls run along two perpendicular directions. A lidar scan's end points, projected on the
wall directions, pile up in a few sharp peaks (one per wall face); projected on any other pair of
directions they spread out. :func:`wall_axes` finds the direction, in the scan's frame and modulo
a quarter turn, on which the projections are sharpest. Compared with the direction the office's
axes have in the map frame, it gives the robot's absolute heading modulo a quarter turn
(:func:`heading_from_axes`), a measurement whose error does not grow with the distance driven, as
the scan-matched chain of keyframe headings does.

The sharpness of a projection is the sum of squares of a histogram of the projected coordinates,
smoothed to about the range noise: it is largest when the points of each wall face fall in one
bin. Furniture standing at other angles spreads out under every direction and only lowers the
contrast; :attr:`WallAxes.contrast` (the sharpness at the best direction against the sharpness
halfway between the axes) says how clearly the scan shows them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

QUARTER_TURN_RAD = math.pi / 2
"""The period of a pair of perpendicular wall directions."""
COARSE_STEP_RAD = math.radians(2.0)
"""Step of the search over a whole quarter turn that :func:`wall_axes` makes without a
prediction (the refinement then searches within one such step)."""


def wrap_quarter(angle_rad: np.ndarray | float) -> np.ndarray | float:
    """``angle_rad`` modulo a quarter turn, in ``[-pi/4, pi/4)``.

    Example:
        >>> round(float(wrap_quarter(math.radians(100.0))), 6) == round(math.radians(10.0), 6)
        True
    """
    return (np.asarray(angle_rad) + QUARTER_TURN_RAD / 2) % QUARTER_TURN_RAD - QUARTER_TURN_RAD / 2


@dataclass(frozen=True)
class WallAxes:
    """The wall directions a scan shows, in the scan's frame."""

    angle_rad: float
    """Direction of one of the two wall axes, in ``[-pi/4, pi/4)`` (the other is a quarter turn
    on)."""
    contrast: float
    """Sharpness of the projections on these axes over their sharpness an eighth of a turn away
    (1: no preferred direction)."""


def projection_sharpness(points_xy: np.ndarray, angles_rad: np.ndarray, bin_m: float,
                         blur_bins: int) -> np.ndarray:
    """For each direction of ``angles_rad`` ``[A]``, the sharpness of the points ``[n, 2]``
    projected on it and on its perpendicular: the sum of squares of each projection's histogram
    (bins of ``bin_m``, each point split linearly between its two nearest bins) after two box
    blurs ``2 * blur_bins + 1`` bins wide. Returns ``[A]``.

    Example:
        >>> wall = np.column_stack([np.linspace(0.0, 2.0, 50), np.full(50, 1.0)])
        >>> score = projection_sharpness(wall, np.radians([0.0, 10.0]), 0.01, 1)
        >>> bool(score[0] > score[1])
        True
    """
    points = np.ascontiguousarray(np.asarray(points_xy, dtype=np.float64).reshape(-1, 2))
    angles = np.ascontiguousarray(np.asarray(angles_rad, dtype=np.float64).reshape(-1))
    if len(points) == 0:
        return np.zeros(len(angles))
    return _sharpness_kernel(points[:, 0].copy(), points[:, 1].copy(), angles, float(bin_m),
                             int(blur_bins))


@numba.njit(cache=True, nogil=True)
def _sharpness_kernel(px: np.ndarray, py: np.ndarray, angles: np.ndarray, bin_m: float,
                      blur_bins: int) -> np.ndarray:
    n = px.shape[0]
    scores = np.zeros(angles.shape[0])
    coordinate = np.empty(n)
    for a in range(angles.shape[0]):
        c, s = math.cos(angles[a]), math.sin(angles[a])
        for axis in range(2):
            low, high = np.inf, -np.inf
            for p in range(n):
                v = c * px[p] + s * py[p] if axis == 0 else c * py[p] - s * px[p]
                coordinate[p] = v
                low = min(low, v)
                high = max(high, v)
            bins = math.floor((high - low) / bin_m) + 2
            histogram = np.zeros(bins + 4 * blur_bins)
            for p in range(n):
                position = (coordinate[p] - low) / bin_m
                cell = math.floor(position)
                upper = position - cell
                histogram[2 * blur_bins + cell] += 1.0 - upper
                histogram[2 * blur_bins + cell + 1] += upper
            for _ in range(2):  # box blurs: running sums over 2 * blur_bins + 1 bins
                if blur_bins == 0:
                    break
                blurred = np.zeros_like(histogram)
                running = 0.0
                for i in range(histogram.shape[0] + blur_bins):
                    if i < histogram.shape[0]:
                        running += histogram[i]
                    if i - 2 * blur_bins - 1 >= 0:
                        running -= histogram[i - 2 * blur_bins - 1]
                    if i - blur_bins >= 0:
                        blurred[i - blur_bins] = running
                histogram = blurred
            total = 0.0
            for i in range(histogram.shape[0]):
                total += histogram[i] * histogram[i]
            scores[a] += total
    return scores


def wall_axes(points_xy: np.ndarray, *, bin_m: float, blur_m: float, step_rad: float,
              min_points: int, around_rad: float | None = None, within_rad: float = 0.0,
              coarse_step_rad: float = COARSE_STEP_RAD) -> WallAxes | None:
    """The wall directions of a scan's end points ``[n, 2]`` (metres, any frame; non-finite rows
    are ignored), searched on a grid of ``step_rad`` within ``within_rad`` of ``around_rad`` and
    refined by a parabola through the best three. Without ``around_rad`` the search first takes
    the sharpest direction on a grid of ``coarse_step_rad`` over a quarter turn and then searches
    within one coarse step of it.

    Returns ``None`` with fewer than ``min_points`` points, or when the sharpest direction lies on
    the edge of the search (the axes are elsewhere, or the scan shows none). The contrast is the
    sharpness there over the sharpness an eighth of a turn away (halfway between the axes).

    Example:
        >>> t = np.linspace(-2.0, 2.0, 200)
        >>> room = np.concatenate([np.column_stack([t, np.full_like(t, s * 2.0)])
        ...                        for s in (-1, 1)])
        >>> yaw = math.radians(20.0)
        >>> rotated = room @ np.array([[math.cos(yaw), math.sin(yaw)],
        ...                            [-math.sin(yaw), math.cos(yaw)]])
        >>> axes = wall_axes(rotated, bin_m=0.01, blur_m=0.02, step_rad=math.radians(0.1),
        ...                  min_points=20)
        >>> round(math.degrees(axes.angle_rad), 2), axes.contrast > 5
        (20.0, True)
        >>> wall_axes(rotated, bin_m=0.01, blur_m=0.02, step_rad=math.radians(0.1),
        ...           min_points=20, around_rad=math.radians(10.0), within_rad=math.radians(2.0))
    """
    points_xy = np.asarray(points_xy, dtype=np.float64).reshape(-1, 2)
    points_xy = points_xy[np.isfinite(points_xy).all(axis=1)]
    if len(points_xy) < min_points:
        return None
    blur_bins = max(0, round(blur_m / bin_m))
    if around_rad is None:
        coarse = np.arange(-QUARTER_TURN_RAD / 2, QUARTER_TURN_RAD / 2, coarse_step_rad)
        around_rad = float(coarse[np.argmax(projection_sharpness(points_xy, coarse, bin_m,
                                                                 blur_bins))])
        within_rad = coarse_step_rad
    steps = max(1, math.ceil(within_rad / step_rad))
    grid = around_rad + step_rad * np.arange(-steps, steps + 1)
    score = projection_sharpness(points_xy, grid, bin_m, blur_bins)
    i = int(np.argmax(score))
    if i in (0, len(grid) - 1):
        return None
    left, middle, right = score[i - 1:i + 2]
    curvature = left - 2.0 * middle + right
    angle = float(grid[i])
    if curvature < 0:
        angle += 0.5 * (left - right) / curvature * step_rad
    opposite = float(projection_sharpness(points_xy, np.array([angle + QUARTER_TURN_RAD / 2]),
                                          bin_m, blur_bins)[0])
    contrast = float(middle) / opposite if opposite > 0 else math.inf
    return WallAxes(float(wrap_quarter(angle)), contrast)


def axes_direction(yaw_rad: float, axes_in_scan_rad: float) -> float:
    """The map-frame direction of wall axes seen at ``axes_in_scan_rad`` in a scan taken at
    heading ``yaw_rad``, in ``[-pi/4, pi/4)``."""
    return float(wrap_quarter(yaw_rad + axes_in_scan_rad))


def heading_from_axes(office_axes_rad: float, axes_in_scan_rad: float,
                      near_yaw_rad: float) -> float:
    """The robot heading at which wall axes seen at ``axes_in_scan_rad`` in its scan lie along
    the office's axes ``office_axes_rad`` (map frame): of the four such headings, the one
    nearest ``near_yaw_rad``.

    Example:
        >>> round(math.degrees(heading_from_axes(0.0, math.radians(-10.3), math.radians(100))), 3)
        100.3
    """
    offset = float(wrap_quarter(office_axes_rad - axes_in_scan_rad - near_yaw_rad))
    return near_yaw_rad + offset
