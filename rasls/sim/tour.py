"""Scripted drives through a scene, for testing and timing SLAM back ends.

A *tour* is a true trajectory sampled at the lidar's rate: the robot turns in place towards the
next point of a path planned on the ground truth, then drives straight to it, at the configured
top speeds. :func:`record_tour` casts the lidar along it, and :func:`run_slam` feeds a back end
with the scans and (noisy) odometry the simulation would give it, so that two back ends, or one
with different settings, see exactly the same inputs.

This module drives the simulator (pybullet); :mod:`rasls.mapping` does not import it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from rasls.config import OdometryNoiseConfig, WorldConfig
from rasls.mapping.odometry import noisy_odometry
from rasls.mapping.slam import LidarScan, SlamBackend, relative_pose, wrap_angle
from rasls.navigation.planner import plan_path
from rasls.scene.model import Scene
from rasls.scene.raster import rasterize_scene, robot_reachable
from rasls.sim.lidar import Lidar
from rasls.sim.world import OfficeWorld


@dataclass(frozen=True, eq=False)
class Tour:
    """A recorded drive: true poses ``[T, 3]`` and the scan taken at each."""

    poses: np.ndarray
    scans: list[LidarScan]


def tour_poses(scene: Scene, waypoints_xy: Sequence[Sequence[float]],
               config: WorldConfig | None = None) -> np.ndarray:
    """True poses ``[T, 3]``, one per lidar period, of a drive from the scene's start through
    ``waypoints_xy`` (metres), each leg planned on the ground truth with the robot's radius and
    the navigation margin as clearance.

    Raises:
        ValueError: a leg cannot be planned.
    """
    config = config or WorldConfig()
    raster = rasterize_scene(scene, config.mapping.resolution_m, config.lidar.mount_height_m,
                             config.robot.radius_m)
    clearance = config.robot.radius_m + config.navigation.inflation_margin_m
    blocked = ~robot_reachable(raster, clearance)
    start = scene.robot_start
    pose = np.array([start.x, start.y, wrap_angle(start.yaw)])
    period = 1.0 / config.lidar.rate_hz
    step_m = config.robot.max_linear_speed_mps * period
    step_rad = config.robot.max_angular_speed_radps * period
    poses = [pose.copy()]
    for goal in waypoints_xy:
        plan = plan_path(blocked, raster.grid, pose[:2], np.asarray(goal, dtype=np.float64),
                         config.navigation.goal_snap_radius_m,
                         start_snap_radius_m=config.navigation.start_snap_radius_m)
        if not plan.ok:
            raise ValueError(f"tour_poses: no path from {pose[:2].tolist()} to {list(goal)} in "
                             f"{scene.name!r}: {plan.reason}")
        for point in plan.path_xy[1:]:
            leg = point - pose[:2]
            length = float(np.hypot(*leg))
            if length <= 0.0:
                continue
            heading = math.atan2(leg[1], leg[0])
            turn = wrap_angle(heading - pose[2])
            for _ in range(math.ceil(abs(turn) / step_rad)):
                pose = pose.copy()
                pose[2] = wrap_angle(pose[2] + math.copysign(min(step_rad, abs(turn)), turn))
                turn = wrap_angle(heading - pose[2])
                poses.append(pose)
            n = math.ceil(length / step_m)
            origin = pose[:2].copy()
            for i in range(1, n + 1):
                pose = np.array([*(origin + leg * (i / n)), heading])
                poses.append(pose)
    return np.stack(poses)


def record_tour(scene: Scene, poses: np.ndarray, config: WorldConfig | None = None,
                rng: np.random.Generator | None = None) -> Tour:
    """Cast the lidar of ``config`` (range noise from ``rng``) at every pose of ``poses``."""
    config = config or WorldConfig()
    rng = rng if rng is not None else np.random.default_rng(0)
    period = 1.0 / config.lidar.rate_hz
    scans = []
    with OfficeWorld(scene, config.robot) as world:
        lidar = Lidar(world, config.lidar)
        for i, pose in enumerate(poses):
            world.set_robot_pose(pose)
            world.time_s = i * period
            scans.append(lidar.scan(rng))
    return Tour(np.asarray(poses, dtype=np.float64), scans)


def run_slam(slam: SlamBackend, tour: Tour, odometry: OdometryNoiseConfig,
             rng: np.random.Generator) -> np.ndarray:
    """Feed ``slam`` the tour as the simulation would (reset at the first pose, then per scan the
    noisy odometry since the last scan and the scan; the first scan with zero motion) and return
    its trajectory ``[T + 1, 3]`` (the reset pose first, then one estimate per scan)."""
    slam.reset(tour.poses[0])
    last = tour.poses[0]
    for pose, scan in zip(tour.poses, tour.scans, strict=True):
        slam.update(noisy_odometry(relative_pose(last, pose), odometry, rng), scan,
                    true_pose=pose)
        last = pose
    return slam.trajectory


LONG_TOUR_VAL_00 = ((6.5, 2.2), (6.6, 4.4), (9.3, 4.3), (9.3, 6.4), (6.6, 6.4), (6.6, 4.4),
                    (6.5, 2.2), (6.5, 0.7), (9.5, 0.8), (9.5, 2.9), (8.2, 0.8))
"""Waypoints (metres) of a tour of ``office_val_00`` (the first embedded validation scene): out of
the start room through its door, around the room beyond, back, and once round the start room."""
