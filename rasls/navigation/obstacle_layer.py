"""The navigator's obstacle layer: what the last few lidar scans hit, beside the SLAM map.

A costmap in a robot's navigation stack keeps its own layer of the latest sensor returns next to
the SLAM map, because the map's update may clear what the lidar sees now: a map that lets the
beams crossing a cell outvote the few that ended in it (``mapping.scan_update=per_beam``) or
takes returns a little beyond their range (``mapping.hit_offset_m``) draws wall faces thinner,
but it also wears away a box's convex corner, which only a grazing beam finds. The navigator
then plans into it. :class:`RecentReturns` keeps the end points of the last ``scans`` scans,
each in the robot frame of the trajectory pose it was taken from, and lays them on the map at
the current (optimised) poses of those instants, so a loop closure moves them with the map.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from rasls.mapping.grid import GridGeometry
from rasls.mapping.slam import LidarScan, transform_points


def scan_returns_robot_xy(scan: LidarScan) -> np.ndarray:
    """``[n, 2]`` end points (metres, robot frame) of the beams of ``scan`` that returned: a
    finite range below the sensor's maximum (no-returns and invalid readings left out).

    Example:
        >>> scan = LidarScan(np.array([1.0, np.inf, np.nan, 2.0]),
        ...                  np.array([0.0, 0.5, 1.0, np.pi / 2]), max_range_m=8.0)
        >>> scan_returns_robot_xy(scan).round(6).tolist()
        [[1.0, 0.0], [0.0, 2.0]]
    """
    ranges = np.asarray(scan.ranges_m, dtype=np.float64)
    returned = np.isfinite(ranges) & (ranges < scan.max_range_m)
    r, a = ranges[returned], np.asarray(scan.angles_rad, dtype=np.float64)[returned]
    points = np.stack([r * np.cos(a), r * np.sin(a)], axis=-1)
    return transform_points(scan.sensor_pose(np.zeros(3)), points)


class RecentReturns:
    """The returns of the last ``scans`` lidar scans, each anchored to one trajectory pose.

    Args:
        scans: how many of the most recent scans to keep (0 keeps none: the layer is off).

    Example (one return 1 m ahead, seen from pose 1; the SLAM then moves that pose to (2, 3)):
        >>> layer = RecentReturns(scans=2)
        >>> layer.add(1, LidarScan(np.array([1.0]), np.array([0.0]), max_range_m=8.0))
        >>> grid = GridGeometry(0.0, 0.0, 0.5, 10, 10)
        >>> mask = layer.cells(np.array([[0.0, 0.0, 0.0], [2.0, 3.0, 0.0]]), grid)
        >>> [tuple(int(v) for v in cell) for cell in np.argwhere(mask)]   # (row, col) of (3, 3)
        [(6, 6)]
    """

    def __init__(self, scans: int) -> None:
        if scans < 0:
            raise ValueError(f"RecentReturns: scans must be >= 0, got {scans}")
        self._scans: deque[tuple[int, np.ndarray]] = deque(maxlen=max(scans, 1))
        self.enabled = scans > 0

    def reset(self) -> None:
        """Forget every scan (a new episode)."""
        self._scans.clear()

    def add(self, pose_index: int, scan: LidarScan) -> None:
        """Keep the returns of ``scan``, taken at trajectory pose ``pose_index``."""
        if self.enabled:
            self._scans.append((int(pose_index), scan_returns_robot_xy(scan)))

    def cells(self, trajectory: np.ndarray, grid: GridGeometry) -> np.ndarray:
        """Bool ``H x W`` of ``grid``: the cells the kept returns fall in, each laid at its
        pose of ``trajectory`` (``[T, 3]`` poses ``(x m, y m, yaw rad)``, indexed as
        :meth:`add` was given); returns outside the grid are left out."""
        mask = np.zeros(grid.shape, dtype=bool)
        poses = np.asarray(trajectory, dtype=np.float64).reshape(-1, 3)
        for pose_index, points in self._scans:
            if pose_index >= len(poses):
                raise ValueError(f"RecentReturns.cells: a scan hangs on pose {pose_index}, the "
                                 f"trajectory has {len(poses)}")
            if len(points) == 0:
                continue
            cells = grid.world_to_cell(transform_points(poses[pose_index], points))
            inside = grid.contains_cell(cells)
            mask[cells[inside, 0], cells[inside, 1]] = True
        return mask
