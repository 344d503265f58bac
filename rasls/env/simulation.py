"""One robot in one office: world, sensors, SLAM and the semantic layer, advanced tick by tick.

:class:`OfficeSimulation` is everything below the decision level. The navigator drives it with
velocity commands (:meth:`OfficeSimulation.tick`); it senses at the configured rates on the way and
keeps the belief map, the semantic layer and the episode's ground-truth bookkeeping (true path
length, simulated time, coverage).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np

from rasls.config import WorldConfig
from rasls.mapping.cells import FREE
from rasls.mapping.footprint_history import FootprintHistory
from rasls.mapping.grid import GridGeometry
from rasls.mapping.metrics import absolute_trajectory_error, map_accuracy
from rasls.mapping.odometry import noisy_odometry
from rasls.mapping.semantic import SemanticLayer
from rasls.mapping.slam import (
    OracleSlam,
    SlamBackend,
    compose_pose,
    relative_pose,
    transform_points,
)
from rasls.navigation.costmap import inflate_for
from rasls.navigation.obstacle_layer import RecentReturns
from rasls.scene.explorable import ExplorableArea, explorable_area
from rasls.scene.model import SEMANTIC_CLASSES, Scene
from rasls.scene.raster import rasterize_scene
from rasls.sim.camera import DepthCamera
from rasls.sim.detector import Detection, Detector, SegmentationDetector
from rasls.sim.lidar import Lidar
from rasls.sim.world import OfficeWorld


def map_grid_for(scene: Scene, config: WorldConfig) -> GridGeometry:
    """The belief map's grid: ``map_size_m`` from the scene's minimum corner.

    Raises:
        ValueError: the scene does not fit in ``map_size_m``.
    """
    (x0, y0), _ = scene.bounds
    size_x, size_y = config.mapping.map_size_m
    scene_x, scene_y = scene.size_m
    if scene_x > size_x + 1e-9 or scene_y > size_y + 1e-9:
        raise ValueError(
            f"scene {scene.name!r} is {scene_x:.2f} x {scene_y:.2f} m, larger than the map "
            f"(mapping.map_size_m = {size_x} x {size_y} m)"
        )
    return GridGeometry.from_bounds(((x0, y0), (x0 + size_x, y0 + size_y)),
                                    config.mapping.resolution_m)


def make_slam(grid: GridGeometry, config: WorldConfig) -> SlamBackend:
    """The SLAM back end ``config.slam.backend`` names: :class:`OracleSlam` (``"oracle"``) or
    :class:`~rasls.mapping.pose_graph.PoseGraphSlam` (``"pose_graph"``, imported on demand)."""
    if config.slam.backend == "pose_graph":
        from rasls.mapping.pose_graph import PoseGraphSlam

        return PoseGraphSlam(grid, config.mapping, config.slam)
    return OracleSlam(grid, config.mapping)


def _frame_change(true_pose: np.ndarray,
                  estimated_pose: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """A function taking world points ``[n, 2]`` seen from ``true_pose`` to the map frame in
    which the robot stands at ``estimated_pose`` (the identity when the two agree): the rigid
    motion ``estimated ⊕ true⁻¹``."""
    if np.array_equal(true_pose, estimated_pose):
        return lambda points_xy: points_xy
    world_to_map = compose_pose(estimated_pose, relative_pose(true_pose, np.zeros(3)))
    return functools.partial(transform_points, world_to_map)


def _to_robot_frame(pose_xyyaw: np.ndarray, points_xy: np.ndarray) -> np.ndarray:
    """Map-frame points ``[n, 2]`` in the frame of the robot at ``pose_xyyaw``."""
    return transform_points(relative_pose(pose_xyyaw, np.zeros(3)), points_xy)


class OfficeSimulation:
    """A robot exploring ``scene``: sensing, mapping and ground truth, one control tick at a time.

    Args:
        scene: the office.
        config: robot, sensors, mapping and navigation settings.
        rng: randomness for sensor and odometry noise and the detector.
        detector: replaces the default :class:`SegmentationDetector` (a trained network, say).
        slam: replaces the back end ``config.slam`` selects (:func:`make_slam`).
    """

    def __init__(self, scene: Scene, config: WorldConfig, rng: np.random.Generator,
                 detector: Detector | None = None, slam: SlamBackend | None = None) -> None:
        self.scene = scene
        self.config = config
        self.rng = rng
        self.grid = map_grid_for(scene, config)
        # The ground truth first: a scene without room for the robot is refused before the
        # simulator starts.
        self.ground_truth = rasterize_scene(
            scene, resolution_m=config.mapping.resolution_m,
            lidar_height_m=config.lidar.mount_height_m, robot_radius_m=config.robot.radius_m,
        )
        self.explorable = explorable_area(scene, config, self.ground_truth)
        self._explorable = self._on_map_grid(self.explorable)
        self._explorable_count = max(int(self._explorable.sum()), 1)
        self.world = OfficeWorld(scene, config.robot)
        self.lidar = Lidar(self.world, config.lidar)
        self.camera = DepthCamera(self.world, config.camera)
        self.detector = detector or SegmentationDetector.for_world(self.world, config.detector)
        self.slam = slam or make_slam(self.grid, config)
        self.semantic = SemanticLayer(self.grid, num_classes=len(SEMANTIC_CLASSES),
                                      min_observations=config.mapping.semantic_min_observations)
        self.footprints = FootprintHistory()
        """Every detection in the frame of the SLAM pose it was seen from (redraws)."""
        self.recent_returns = RecentReturns(config.navigation.obstacle_layer_scans)
        """The navigator's obstacle layer: the last scans' returns, at their SLAM poses."""
        self.reset()

    def _on_map_grid(self, area: ExplorableArea) -> np.ndarray:
        """The explorable mask laid on the (larger) belief grid, from the same corner."""
        mask = np.zeros(self.grid.shape, dtype=bool)
        h, w = area.mask.shape
        h, w = min(h, self.grid.height_cells), min(w, self.grid.width_cells)
        mask[:h, :w] = area.mask[:h, :w]
        return mask

    # ------------------------------------------------------------------ episode
    def reset(self) -> None:
        """Back to the start pose with empty maps, then one scan and one camera frame.

        The lidar's and the detector's noise draw from their own streams, spawned from ``rng``,
        so that changing one sensor's settings leaves the other's noise unchanged. The odometry
        noise draws from a stream spawned from the lidar's seed (which leaves the lidar's and the
        detector's streams as they were before odometry had noise).
        """
        self._lidar_rng, self._detector_rng = self.rng.spawn(2)
        (self._odometry_rng,) = self._lidar_rng.spawn(1)
        start = self.scene.robot_start
        self.world.set_robot_pose(np.array([start.x, start.y, start.yaw]))
        self.world.time_s = 0.0
        self.slam.reset(self.world.robot_pose)
        self._true_trajectory = [self.world.robot_pose]
        self.semantic.reset()
        self.footprints.reset()
        self.recent_returns.reset()
        self._semantic_revision = self.slam.map_revision
        self.path_length_m = 0.0
        self.collisions = 0
        self.last_detections: list[Detection] = []
        self._last_odometry_pose = self.world.robot_pose
        self._next_scan_s = 0.0
        self._next_frame_s = 0.0
        self._sense()

    def _sense(self) -> None:
        """Scan and/or capture when their periods have elapsed."""
        now = self.world.time_s
        if now + 1e-9 >= self._next_scan_s:
            true_pose = self.world.robot_pose
            odometry = noisy_odometry(relative_pose(self._last_odometry_pose, true_pose),
                                      self.config.odometry, self._odometry_rng)
            self._last_odometry_pose = true_pose
            scan = self.lidar.scan(self._lidar_rng)
            self.slam.update(odometry, scan, true_pose=true_pose)
            self._true_trajectory.append(true_pose)
            self.recent_returns.add(self.slam.trajectory_length - 1, scan)
            if self.slam.map_revision != self._semantic_revision:
                # The SLAM moved past poses: redraw the semantic layer at them, like the grid.
                self.footprints.redraw(self.semantic, self.slam.trajectory)
                self._semantic_revision = self.slam.map_revision
            self._next_scan_s = now + 1.0 / self.config.lidar.rate_hz
        if now + 1e-9 >= self._next_frame_s:
            found = self.detector.detect(self.camera.capture(), self._detector_rng)
            # The camera sees from the true pose; the map is drawn in the SLAM estimate's frame.
            estimate = self.slam.pose
            to_map = _frame_change(self.world.robot_pose, estimate)
            pose_index = self.slam.trajectory_length - 1
            for detection in found:
                footprint = to_map(detection.footprint_xy)
                self.semantic.add_footprint(detection.class_index, footprint)
                self.footprints.add(pose_index, detection.class_index,
                                    _to_robot_frame(estimate, footprint))
            self.last_detections = found
            self._next_frame_s = now + 1.0 / self.config.camera.rate_hz

    def tick(self, linear_mps: float, angular_radps: float) -> bool:
        """One control period at the commanded velocities; returns whether it collided."""
        before = self.world.robot_pose
        result = self.world.drive(linear_mps, angular_radps, self.config.robot.control_period_s)
        self.path_length_m += math.hypot(result.pose[0] - before[0], result.pose[1] - before[1])
        self.collisions += int(result.collided)
        self._sense()
        return result.collided

    # ------------------------------------------------------------------ views
    @property
    def time_s(self) -> float:
        """Simulated time since the episode started."""
        return self.world.time_s

    @property
    def true_pose(self) -> np.ndarray:
        return self.world.robot_pose

    @property
    def pose_estimate(self) -> np.ndarray:
        """The SLAM pose the robot navigates by."""
        return self.slam.pose

    def belief(self) -> np.ndarray:
        """The trinary belief map (``uint8`` H x W of UNKNOWN / FREE / OCCUPIED)."""
        return self.slam.belief()

    def blocked(self, use_detections: bool = True, tight: bool = False) -> np.ndarray:
        """Cells the navigator must avoid: the belief's obstacles and (with ``use_detections``)
        the detected furniture footprints, inflated by the robot radius and margin (with
        ``tight``, the recovery's smaller margin), and the obstacle layer's recent returns
        (``navigation.obstacle_layer_scans``); unknown cells unless configured otherwise."""
        extra = self.semantic.bits > 0 if use_detections else None
        if self.recent_returns.enabled:
            returns = self.recent_returns.cells(self.slam.trajectory, self.grid)
            extra = returns if extra is None else extra | returns
        return inflate_for(self.belief(), self.grid, self.config.robot, self.config.navigation,
                           extra_obstacles=extra, tight=tight)

    def coverage(self, belief: np.ndarray | None = None) -> float:
        """Known-free explorable cells over the explorable cells (:attr:`explorable`): the
        share of the floor the lidar can observe from poses the robot reaches that the belief
        holds as free."""
        belief = self.belief() if belief is None else belief
        return float(np.count_nonzero((belief == FREE) & self._explorable)) / self._explorable_count

    @property
    def true_trajectory(self) -> np.ndarray:
        """``[T, 3]`` true poses at the instants of ``slam.trajectory`` (the reset, then every
        scan)."""
        return np.stack(self._true_trajectory)

    def slam_metrics(self) -> dict[str, float]:
        """The episode's SLAM quality so far: ``ate_rmse_m``, the absolute trajectory error
        (metres) of ``slam.trajectory`` against :attr:`true_trajectory`, and ``map_accuracy``,
        the share of known belief cells that the ground-truth raster agrees with (see
        :mod:`rasls.mapping.metrics`)."""
        return {
            "ate_rmse_m": absolute_trajectory_error(self.slam.trajectory, self.true_trajectory),
            "map_accuracy": map_accuracy(self.belief(), self.ground_truth.occupancy),
        }

    def close(self) -> None:
        self.world.close()
