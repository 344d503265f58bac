"""Scripted drives through a scene for testing and timing SLAM back ends, and their figures.

A *tour* is a true trajectory sampled at the lidar's rate: the robot turns in place towards the
next point of a path planned on the ground truth, then drives straight to it, at the configured
top speeds. :func:`record_tour` casts the lidar along it, and :func:`run_slam` feeds a back end
with the scans and (noisy) odometry the simulation would give it, so that two back ends, or one
with different settings, see exactly the same inputs.

:func:`slam_figures` times :class:`~rasls.mapping.pose_graph.PoseGraphSlam` on a long tour of an
embedded office; :func:`decision_step_figures` compares a decision step of the waypoint
environment under the pose-graph back end with one under the oracle.

This module drives the simulator (pybullet); :mod:`rasls.mapping` does not import it.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from rasls.config import OdometryNoiseConfig, SlamConfig, WorldConfig
from rasls.mapping.odometry import noisy_odometry
from rasls.mapping.slam import LidarScan, SlamBackend, relative_pose, wrap_angle
from rasls.scene.model import Scene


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
    from rasls.navigation.planner import plan_path
    from rasls.scene.raster import rasterize_scene, robot_reachable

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
    from rasls.sim.lidar import Lidar
    from rasls.sim.world import OfficeWorld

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


REDRAW_REPEATS = 5
"""Redraws timed by :func:`slam_figures` (the median is reported)."""
LONG_TOUR_VAL_00 = ((6.5, 2.2), (6.6, 4.4), (9.3, 4.3), (9.3, 6.4), (6.6, 6.4), (6.6, 4.4),
                    (6.5, 2.2), (6.5, 0.7), (9.5, 0.8), (9.5, 2.9), (8.2, 0.8))
"""Waypoints (metres) of a tour of ``office_val_00`` (the first embedded validation scene): out of
the start room through its door, around the room beyond, back, and once round the start room."""


def slam_figures(keyframes: int = 300, seed: int = 0,
                 config: WorldConfig | None = None) -> dict[str, float]:
    """Time :class:`~rasls.mapping.pose_graph.PoseGraphSlam` on laps of
    :data:`LONG_TOUR_VAL_00` until ``keyframes`` keyframes, with the odometry and lidar noise of
    ``config`` (default :class:`~rasls.config.WorldConfig`; its ``slam`` settings are used with
    the back end forced to ``"pose_graph"``).

    Returns:
        ``slam_update_ms``: mean wall time per keyframe (scan matching, optimisation, loop
        closures; redraws excluded); ``map_redraw_ms``: one redraw of the map from all
        ``keyframes`` keyframes (median of :data:`REDRAW_REPEATS`); ``scan_insert_ms``: mean time
        of an update that makes no keyframe (the incremental insert); the run's ``keyframes``,
        ``loop_closures``, ``redraws`` and ``ate_rmse_m``.

    Example (slow: about 5 s on one core):
        >>> figures = slam_figures(keyframes=300)  # doctest: +SKIP
    """
    from rasls.env.simulation import map_grid_for
    from rasls.mapping.metrics import absolute_trajectory_error
    from rasls.mapping.pose_graph import PoseGraphSlam
    from rasls.scene.embedded import load_embedded

    config = config or WorldConfig()
    config = dataclasses.replace(config,
                                 slam=dataclasses.replace(config.slam, backend="pose_graph"))
    scene = load_embedded("val")[0]
    rng = np.random.default_rng(seed)
    lap = tour_poses(scene, LONG_TOUR_VAL_00, config)
    slam = PoseGraphSlam(map_grid_for(scene, config), config.mapping, config.slam)
    slam.reset(lap[0])
    last, truth = lap[0], [lap[0]]
    insert_s, inserts = 0.0, 0
    while slam.keyframe_count < keyframes:
        tour = record_tour(scene, lap, config, rng)
        for pose, scan in zip(tour.poses, tour.scans, strict=True):
            delta = noisy_odometry(relative_pose(last, pose), config.odometry, rng)
            count = slam.keyframe_count
            start = time.perf_counter()
            slam.update(delta, scan)
            if slam.keyframe_count == count:
                insert_s += time.perf_counter() - start
                inserts += 1
            last = pose
            truth.append(pose)
            if slam.keyframe_count >= keyframes:
                break
    stats = dataclasses.replace(slam.stats)
    redraw_s = []
    for _ in range(REDRAW_REPEATS):
        start = time.perf_counter()
        slam.redraw()
        redraw_s.append(time.perf_counter() - start)
    return {
        "slam_update_ms": 1e3 * stats.keyframe_s / max(stats.keyframes - 1, 1),
        "map_redraw_ms": 1e3 * float(np.median(redraw_s)),
        "scan_insert_ms": 1e3 * insert_s / max(inserts, 1),
        "keyframes": float(slam.keyframe_count),
        "loop_closures": float(stats.loop_closures),
        "redraws": float(stats.redraws),
        "ate_rmse_m": absolute_trajectory_error(slam.trajectory, np.stack(truth)),
    }


def decision_step_figures(steps: int = 8, seed: int = 0,
                          slam: SlamConfig | None = None) -> dict[str, float]:
    """Wall time of a decision step of :class:`~rasls.env.RASLSEnv` on ``office_val_00`` under
    the oracle and under ``slam`` (default: the pose-graph back end with default settings).

    The oracle's run goes to random reachable waypoints
    (:class:`~rasls.baselines.random_waypoint.RandomWaypointPlanner`); the pose-graph run is sent
    to the same waypoints, with the same seed, so both drive about the same paths (not exactly:
    the robot navigates by its estimate).

    Returns ``oracle_step_ms``, ``pose_graph_step_ms`` and their ``ratio``; the same per simulated
    second driven (``*_ms_per_sim_s``, ``ratio_per_sim_s``); the pose-graph run's
    ``ate_rmse_m``, ``map_accuracy``, ``loop_closures`` and ``redraws`` at the end, and the
    oracle's ``oracle_ate_rmse_m`` and ``oracle_map_accuracy``.
    """
    import torch

    from rasls.baselines.random_waypoint import RandomWaypointPlanner
    from rasls.env import RASLSEnv
    from rasls.scene.embedded import load_embedded

    scene = load_embedded("val")[0]
    slam = slam or SlamConfig(backend="pose_graph")
    out: dict[str, float] = {}
    goals: list[torch.Tensor] = []
    for name, slam_config in (("oracle", SlamConfig()), ("pose_graph", slam)):
        env = RASLSEnv(scene, WorldConfig(slam=slam_config))
        td = env.reset(seed=seed)
        planner = RandomWaypointPlanner(env.grid, np.random.default_rng(seed))
        elapsed, simulated, taken = 0.0, 0.0, 0
        for step in range(steps):
            if name == "oracle":
                td = planner(td)
                goals.append(td["action"].clone())
            elif step < len(goals):
                td["action"] = goals[step]
            else:
                break
            start = time.perf_counter()
            td = env.step(td)["next"]
            elapsed += time.perf_counter() - start
            simulated += float(td["elapsed_s"])
            taken += 1
            if bool(td["done"]):
                break
        out[f"{name}_step_ms"] = 1e3 * elapsed / max(taken, 1)
        out[f"{name}_ms_per_sim_s"] = 1e3 * elapsed / max(simulated, 1e-9)
        metrics = env.sim.slam_metrics()
        prefix = "" if name == "pose_graph" else "oracle_"
        out[f"{prefix}ate_rmse_m"] = metrics["ate_rmse_m"]
        out[f"{prefix}map_accuracy"] = metrics["map_accuracy"]
        stats = getattr(env.sim.slam, "stats", None)
        if stats is not None:
            out["loop_closures"] = float(stats.loop_closures)
            out["redraws"] = float(stats.redraws)
        env.close()
    out["ratio"] = out["pose_graph_step_ms"] / out["oracle_step_ms"]
    out["ratio_per_sim_s"] = out["pose_graph_ms_per_sim_s"] / out["oracle_ms_per_sim_s"]
    return out
