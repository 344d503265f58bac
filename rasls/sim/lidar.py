"""A planar 2D lidar cast with pybullet ``rayTestBatch`` against the world's static geometry."""

from __future__ import annotations

import numpy as np

from rasls.config import LidarConfig
from rasls.mapping.slam import LidarScan
from rasls.sim.world import OfficeWorld


class Lidar:
    """A 360-degree planar lidar mounted at ``mount_height_m`` on the robot's centre.

    Beam ``i`` points at ``angles_rad[i]`` in the robot frame (0 ahead, counter-clockwise).
    A beam that hits nothing within ``max_range_m`` returns ``inf``; a return closer than
    ``min_range_m`` is dropped as ``nan``. Ranges carry Gaussian noise of ``range_noise_std_m``.

    Example:
        >>> from rasls.scene.model import RobotStart, Scene, Wall
        >>> room = Scene("r", ((0, 0), (4, 3)), (Wall((3, 0), (3, 3)),), (), RobotStart(1, 1.5))
        >>> with OfficeWorld(room) as world:
        ...     lidar = Lidar(world, LidarConfig(range_noise_std_m=0.0))
        ...     scan = lidar.scan(np.random.default_rng(0))
        >>> round(float(scan.ranges_m[0]), 3)  # the wall's near face is at x = 2.95
        1.95
    """

    def __init__(self, world: OfficeWorld, config: LidarConfig | None = None) -> None:
        self.world = world
        self.config = config or LidarConfig()
        n = self.config.num_beams
        self.angles_rad = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
        # Beam end points at full range in the robot frame, rotated and shifted per scan.
        self._reach = self.config.max_range_m * np.stack(
            [np.cos(self.angles_rad), np.sin(self.angles_rad)], axis=1)
        self._last_range_m = np.nextafter(self.config.max_range_m, 0.0)
        self._origins = np.full((n, 3), self.config.mount_height_m)
        self._ends = np.full((n, 3), self.config.mount_height_m)

    def scan(self, rng: np.random.Generator) -> LidarScan:
        """One sweep from the robot's true pose at the world's current time."""
        cfg = self.config
        x, y, yaw = self.world.robot_pose
        c, s = np.cos(yaw), np.sin(yaw)
        self._origins[:, 0], self._origins[:, 1] = x, y
        self._ends[:, 0] = x + self._reach[:, 0] * c - self._reach[:, 1] * s
        self._ends[:, 1] = y + self._reach[:, 0] * s + self._reach[:, 1] * c
        fraction = self.world.ray_cast(self._origins, self._ends)
        missed = fraction >= 1.0
        ranges = fraction * cfg.max_range_m
        if cfg.range_noise_std_m > 0:
            ranges += rng.normal(0.0, cfg.range_noise_std_m, size=ranges.shape)
            # Noise must not turn a return near the end of the range into a no-return.
            np.minimum(ranges, self._last_range_m, out=ranges)
        ranges[missed] = np.inf
        ranges[ranges < cfg.min_range_m] = np.nan
        return LidarScan(
            ranges_m=ranges,
            angles_rad=self.angles_rad,
            max_range_m=cfg.max_range_m,
            min_range_m=cfg.min_range_m,
            timestamp_s=self.world.time_s,
        )
