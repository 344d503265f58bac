"""Pose-graph SLAM: keyframes, correlative scan matching, a gtsam iSAM2 back end, map redraws.

:class:`PoseGraphSlam` implements :class:`~rasls.mapping.slam.SlamBackend`:

* **Keyframes.** The first scan makes keyframe 0 (a tight prior: the map frame is the start
  pose). Afterwards a scan becomes a keyframe once the odometry since the last keyframe exceeds
  ``keyframe_distance_m`` or ``keyframe_angle_rad``. A keyframe keeps its scan's end points and
  the scan itself (for redraws).
* **Front end.** A new keyframe's pose is predicted by composing the odometry onto the last
  keyframe's optimised pose and refined by :func:`~rasls.mapping.scan_matching.match_scan` on
  the likelihood field of the last ``local_map_keyframes`` keyframe scans, scoring only the scan
  points within the lidar's reach of one of those keyframes (``match_map_reach``). A match of
  quality at least ``min_match_quality`` gives a keyframe-to-keyframe factor with the
  scan-matching sigmas; otherwise the raw odometry gives one with the looser odometry sigmas.
* **Wall axes** (``manhattan_heading``). Office walls run along two perpendicular directions.
  Their direction in the map frame is a variable of the graph, first set where the first
  keyframe that shows them sees them; every keyframe whose scan shows them
  (:func:`~rasls.mapping.manhattan.wall_axes`) near where its matched heading puts them gets a
  factor tying its heading, modulo a quarter turn, to that variable, so that the heading does
  not drift with the distance driven.
* **Loop closures.** Candidates are earlier keyframes whose estimate lies within
  ``loop_radius_m`` of the new keyframe and at least ``loop_min_keyframe_gap`` keyframes back;
  the nearest, then the oldest, is matched (a wider window) on its submap (its scan,
  ``loop_submap_keyframes`` neighbours each side and the old keyframes near it, see
  :meth:`PoseGraphSlam.loop_submap`), and the closure is accepted only at a quality of at least
  ``loop_min_quality`` and when it moves the keyframe no further than the drift allowed since
  the candidate (:meth:`PoseGraphSlam.allowed_loop_correction`). Accepted closures are robust
  (Huber or Cauchy) factors; with ``match_covariance`` their x-y covariance follows the
  curvature of the match's score (long along a corridor).
* **Back end.** One ``gtsam.ISAM2`` per episode; every keyframe is one incremental update, a loop
  closure adds ``loop_extra_iterations`` more.
* **Map.** Every scan is inserted incrementally at the current estimate (the odometry since the
  last keyframe composed onto its optimised pose). When an optimisation moves a keyframe by more
  than ``redraw_tolerance_m`` / ``redraw_tolerance_rad``, the map is redrawn: the grid is reset,
  every keyframe scan (and the latest non-keyframe scan) is re-inserted at its optimised pose, the
  trajectory is recomputed from the keyframes it hangs on, and ``map_revision`` is incremented.

Every estimated pose is stored as (keyframe it hangs on, offset from that keyframe), so the whole
trajectory follows the optimised keyframes.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import gtsam
import numpy as np

from rasls.config import MappingConfig, SlamConfig
from rasls.mapping.grid import GridGeometry
from rasls.mapping.manhattan import (
    WallAxes,
    axes_direction,
    heading_from_axes,
    wall_axes,
    wrap_quarter,
)
from rasls.mapping.scan_matching import (
    LikelihoodField,
    MatchResult,
    SearchWindow,
    densify_scan,
    field_around,
    match_scan,
    range_weights,
    reach_bounds,
    scan_points,
    score_curvature,
    transform_points,
)
from rasls.mapping.slam import LidarScan, SlamBackend, compose_pose, relative_pose, wrap_angle

FIELD_MARGIN_SIGMAS = 1.0
"""The likelihood field reaches this many ``match_sigma_m`` beyond where the scan can land."""
NO_KEYFRAME = -1
"""Anchor of a trajectory pose taken before the first keyframe (its offset is the pose)."""
FREE_XY_SIGMA_M = 1e3
"""x-y standard deviation of a heading-only factor (a ``Pose2`` factor that leaves the relative
position free)."""
OFFICE_AXES_KEY = gtsam.symbol("a", 0)
"""Key of the office's wall axes in the graph (a ``Pose2`` whose heading is their direction;
larger than every keyframe's index)."""
FREE_AXES_PRIOR_SIGMA_M = 1.0
FREE_AXES_PRIOR_SIGMA_RAD = 1e3
"""The prior that anchors the axes variable's meaningless position and leaves its heading
free."""


def compose_poses(poses_xyyaw: np.ndarray, deltas_xyyaw: np.ndarray) -> np.ndarray:
    """Row-wise :func:`~rasls.mapping.slam.compose_pose` of ``[n, 3]`` poses and increments.

    Example:
        >>> compose_poses(np.array([[1.0, 0.0, np.pi / 2]]), np.array([[1.0, 0.0, 0.0]])).round(6)
        array([[1.      , 1.      , 1.570796]])
    """
    poses = np.asarray(poses_xyyaw, dtype=np.float64).reshape(-1, 3)
    deltas = np.asarray(deltas_xyyaw, dtype=np.float64).reshape(-1, 3)
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    out = np.empty(np.broadcast_shapes(poses.shape, deltas.shape))
    out[:, 0] = poses[:, 0] + c * deltas[:, 0] - s * deltas[:, 1]
    out[:, 1] = poses[:, 1] + s * deltas[:, 0] + c * deltas[:, 1]
    out[:, 2] = wrap_angle(poses[:, 2] + deltas[:, 2])
    return out


@dataclass
class PoseGraphStats:
    """Counters of one episode of :class:`PoseGraphSlam` (times in seconds, summed)."""

    keyframes: int = 0
    matched: int = 0
    """Keyframes whose scan match was good enough to use."""
    odometry_fallbacks: int = 0
    """Keyframes that fell back to raw odometry (poor match or too few points)."""
    loop_attempts: int = 0
    loop_closures: int = 0
    loop_rejections: int = 0
    loop_slides: int = 0
    """Rejections (counted in ``loop_rejections`` too) of closures that would have moved the
    keyframe further than the drift allowed (:meth:`PoseGraphSlam.allowed_loop_correction`)."""
    heading_factors: int = 0
    """Keyframes given a wall-axes heading factor (``manhattan_heading``)."""
    heading_misses: int = 0
    """Keyframes after the first that showed wall axes whose scan showed none near the
    prediction."""
    redraws: int = 0
    keyframe_s: float = 0.0
    """Matching and optimisation, summed over keyframes (loop closures included)."""
    redraw_s: float = 0.0


class PoseGraphSlam(SlamBackend):
    """Keyframe pose-graph SLAM over a lidar: scan matching, gtsam iSAM2, loop closures.

    Args:
        grid: geometry of the belief map.
        config: occupancy grid parameters.
        slam: front- and back-end settings (the ``backend`` field is not read).

    Example:
        >>> slam = PoseGraphSlam(GridGeometry(0.0, 0.0, 0.05, 60, 80))
        >>> slam.reset(np.array([1.0, 1.0, 0.0]))
        >>> angles = np.linspace(0, 2 * np.pi, 8, endpoint=False)
        >>> scan = LidarScan(np.full(8, 1.0), angles, 3.5)
        >>> slam.update(np.zeros(3), scan).tolist(), slam.keyframe_count
        ([1.0, 1.0, 0.0], 1)
    """

    def __init__(self, grid: GridGeometry, config: MappingConfig | None = None,
                 slam: SlamConfig | None = None) -> None:
        super().__init__(grid, config)
        cfg = slam if slam is not None else SlamConfig(backend="pose_graph")
        self.slam_config = cfg
        self.window = SearchWindow(cfg.match_window_xy_m, cfg.match_window_yaw_rad,
                                   cfg.match_step_xy_m, cfg.match_step_yaw_rad,
                                   cfg.match_refine_levels, cfg.match_coarse_points,
                                   cfg.match_prior_weight, cfg.match_prior_sigma_xy_m,
                                   cfg.match_prior_sigma_yaw_rad)
        self.loop_window = SearchWindow(cfg.loop_window_xy_m, cfg.loop_window_yaw_rad,
                                        cfg.loop_step_xy_m, cfg.loop_step_yaw_rad,
                                        cfg.match_refine_levels, cfg.match_coarse_points)
        self._prior_noise = _diagonal(cfg.prior_sigma_xy_m, cfg.prior_sigma_yaw_rad)
        self._match_noise = _diagonal(cfg.match_sigma_xy_m, cfg.match_sigma_yaw_rad)
        self._odometry_noise = _diagonal(cfg.odometry_sigma_xy_m, cfg.odometry_sigma_yaw_rad)
        self._loop_noise = self._robust(_diagonal(cfg.loop_sigma_xy_m, cfg.loop_sigma_yaw_rad))
        self.reset(np.zeros(3))

    def _robust(self, noise: gtsam.noiseModel.Base) -> gtsam.noiseModel.Base:
        """``noise`` under the ``loop_robust_kernel`` M-estimator (as is for ``"none"``)."""
        cfg = self.slam_config
        kernels = {"huber": gtsam.noiseModel.mEstimator.Huber,
                   "cauchy": gtsam.noiseModel.mEstimator.Cauchy}
        kernel = kernels.get(cfg.loop_robust_kernel)
        if kernel is None:
            return noise
        return gtsam.noiseModel.Robust.Create(kernel.Create(cfg.loop_robust_k), noise)

    # ------------------------------------------------------------------ state
    def reset(self, initial_pose: np.ndarray) -> None:
        """New episode at ``initial_pose``: empty map and graph, no keyframes."""
        super().reset(initial_pose)
        params = gtsam.ISAM2Params()
        params.setRelinearizeThreshold(self.slam_config.relinearize_threshold)
        params.relinearizeSkip = 1
        self._isam = gtsam.ISAM2(params)
        self._kf_poses = np.zeros((0, 3))
        self._kf_points: list[np.ndarray] = []
        self._kf_polylines: list[np.ndarray] = []
        self._kf_scans: list[LidarScan] = []
        self._kf_truth: list[np.ndarray] = []
        self._odometry = np.zeros(3)
        self._anchors: list[int] = [NO_KEYFRAME]
        self._offsets: list[np.ndarray] = [self._pose.copy()]
        self._last_scan: tuple[LidarScan, int, np.ndarray] | None = None
        self._last_loop_attempt = -self.slam_config.loop_interval_keyframes
        self._loop_pairs: list[tuple[int, int]] = []
        self._loop_measured: list[np.ndarray] = []
        self._local_field: tuple[LikelihoodField, int, tuple[float, float]] | None = None
        self._office_axes: float | None = None
        self.stats = PoseGraphStats()

    @property
    def keyframe_count(self) -> int:
        return len(self._kf_scans)

    @property
    def keyframe_poses(self) -> np.ndarray:
        """``[K, 3]`` optimised keyframe poses (a copy)."""
        return self._kf_poses.copy()

    @property
    def keyframe_points(self) -> list[np.ndarray]:
        """Each keyframe's scan end points ``[n, 2]`` in its robot frame (do not modify)."""
        return self._kf_points

    @property
    def keyframe_polylines(self) -> list[np.ndarray]:
        """Each keyframe's scan as dense polyline points ``[m, 2]`` in its robot frame, what the
        maps scans are matched on are drawn from (:func:`densify_scan`; do not modify)."""
        return self._kf_polylines

    @property
    def loop_closures(self) -> list[tuple[int, int]]:
        """Accepted loop closures as ``(earlier keyframe, later keyframe)`` pairs."""
        return list(self._loop_pairs)

    @property
    def loop_closure_measurements(self) -> np.ndarray:
        """``[L, 3]`` the relative pose ``(dx m, dy m, dyaw rad)`` each accepted closure put
        into the graph (the later keyframe in the frame of the earlier one), in the order of
        :attr:`loop_closures`."""
        return np.asarray(self._loop_measured, dtype=np.float64).reshape(-1, 3)

    @property
    def office_axes_rad(self) -> float | None:
        """The direction of the office's wall axes in the map frame, in ``[-pi/4, pi/4)``, as
        the graph estimates it (``None`` before a keyframe has shown them, or with
        ``manhattan_heading`` off)."""
        return self._office_axes

    @property
    def keyframe_truth(self) -> np.ndarray:
        """``[K, 3]`` the true pose of each keyframe, as ``update(..., true_pose=...)`` gave it
        (``NaN`` rows where it was not given). Only evaluation reads it; the estimate never
        does."""
        return np.asarray(self._kf_truth, dtype=np.float64).reshape(-1, 3)

    # ------------------------------------------------------------------ update
    def update(
        self,
        odometry_delta: np.ndarray,
        scan: LidarScan | None = None,
        *,
        true_pose: np.ndarray | None = None,
    ) -> np.ndarray:
        """Compose the odometry, make a keyframe when due, insert the scan; ``true_pose`` is
        only recorded per keyframe for evaluation (:attr:`keyframe_truth`), never used."""
        self._odometry = compose_pose(self._odometry, odometry_delta)
        cfg = self.slam_config
        if self.keyframe_count == 0:
            pose = compose_pose(self._pose, odometry_delta)
            if scan is None:
                return self._record_estimate(pose, NO_KEYFRAME, pose)
            self._first_keyframe(pose, scan)
            self._kf_truth.append(_truth_row(true_pose))
            return self._record_estimate(pose, 0, np.zeros(3), scan, keyframe=True)
        predicted = compose_pose(self._kf_poses[-1], self._odometry)
        due = (math.hypot(self._odometry[0], self._odometry[1]) >= cfg.keyframe_distance_m
               or abs(self._odometry[2]) >= cfg.keyframe_angle_rad)
        if scan is None or not due:
            return self._record_estimate(predicted, self.keyframe_count - 1,
                                         self._odometry.copy(), scan)
        self._kf_truth.append(_truth_row(true_pose))
        redrawn = self._new_keyframe(predicted, scan)
        return self._record_estimate(self._kf_poses[-1], self.keyframe_count - 1, np.zeros(3),
                                     None if redrawn else scan, keyframe=True)

    def _record_estimate(self, pose: np.ndarray, anchor: int, offset: np.ndarray,
                         scan: LidarScan | None = None, keyframe: bool = False) -> np.ndarray:
        self._pose = np.asarray(pose, dtype=np.float64).reshape(3).copy()
        self._trajectory.append(self._pose.copy())
        self._anchors.append(anchor)
        self._offsets.append(np.asarray(offset, dtype=np.float64).copy())
        if scan is not None:
            self._insert_scan(scan, self._pose)
        if keyframe:  # the scan is a keyframe's: redraws insert it with the keyframes
            self._last_scan = None
        elif scan is not None:
            self._last_scan = (scan, anchor, self._offsets[-1])
        return self._pose.copy()

    # ------------------------------------------------------------------ keyframes
    def _first_keyframe(self, pose: np.ndarray, scan: LidarScan) -> None:
        graph, values = gtsam.NonlinearFactorGraph(), gtsam.Values()
        graph.add(gtsam.PriorFactorPose2(0, _pose2(pose), self._prior_noise))
        points = scan_points(scan)
        for factor in self._heading_factors(0, pose, points, values):
            graph.add(factor)
        values.insert(0, _pose2(pose))
        self._isam.update(graph, values)
        self._kf_poses = np.asarray(pose, dtype=np.float64).reshape(1, 3).copy()
        self._add_keyframe_scan(scan, points)
        self._odometry = np.zeros(3)
        self.stats.keyframes += 1

    def _new_keyframe(self, predicted: np.ndarray, scan: LidarScan) -> bool:
        """Add a keyframe at ``predicted`` refined by scan matching; optimise; look for a loop
        closure; redraw if the graph moved. Returns whether the map was redrawn."""
        start = time.perf_counter()
        cfg = self.slam_config
        k = self.keyframe_count
        points = scan_points(scan)
        result = self.match_local(points, predicted)
        if result is not None and result.quality >= cfg.min_match_quality:
            measured, noise = result.pose, self._match_noise
            self.stats.matched += 1
        else:
            measured, noise = predicted, self._odometry_noise
            self.stats.odometry_fallbacks += 1
        graph, values = gtsam.NonlinearFactorGraph(), gtsam.Values()
        graph.add(gtsam.BetweenFactorPose2(k - 1, k, _pose2(relative_pose(self._kf_poses[-1],
                                                                           measured)), noise))
        for factor in self._heading_factors(k, measured, points, values):
            graph.add(factor)
        values.insert(k, _pose2(measured))
        self._isam.update(graph, values)
        before = self._kf_poses
        self._add_keyframe_scan(scan, points)
        self._odometry = np.zeros(3)
        self._last_scan = None
        self.stats.keyframes += 1
        self._kf_poses = self._estimate()
        if cfg.loop_closure and k - self._last_loop_attempt >= cfg.loop_interval_keyframes:
            for candidate in self.loop_candidates():
                self._last_loop_attempt = k
                result = self.match_loop(candidate, points, self._kf_poses[k])
                if self._accept_loop(candidate, result):
                    self._kf_poses = self._estimate()
                    break
        self.stats.keyframe_s += time.perf_counter() - start
        if self._moved(before, self._kf_poses):
            self.redraw()
            return True
        return False

    def _heading_factors(self, k: int, pose: np.ndarray, points: np.ndarray,
                         values: gtsam.Values) -> list[gtsam.NonlinearFactor]:
        """The wall-axes factors keyframe ``k`` (at ``pose``, its measured pose, scan end points
        ``points`` in its robot frame) brings, if any. The office's axes are a variable of the
        graph (``OFFICE_AXES_KEY``, a pose whose heading is their direction): the first keyframe
        whose scan shows them adds it to ``values``, at the direction it sees, under a prior
        that leaves it free; that keyframe and every later one whose scan shows the axes near
        where ``pose`` puts them get a factor tying their heading to it."""
        cfg = self.slam_config
        if not cfg.manhattan_heading:
            return []
        if self._office_axes is None:
            axes = self._wall_axes(points, None)
            if axes is None:
                return []
            self._office_axes = axes_direction(float(pose[2]), axes.angle_rad)
            start = gtsam.Pose2(0.0, 0.0, self._office_axes)
            values.insert(OFFICE_AXES_KEY, start)
            free = _diagonal(FREE_AXES_PRIOR_SIGMA_M, FREE_AXES_PRIOR_SIGMA_RAD)
            return [gtsam.PriorFactorPose2(OFFICE_AXES_KEY, start, free),
                    self._heading_factor(k, pose, axes.angle_rad)]
        axes = self._wall_axes(points, float(wrap_quarter(self._office_axes - pose[2])))
        if axes is None:
            self.stats.heading_misses += 1
            return []
        return [self._heading_factor(k, pose, axes.angle_rad)]

    def _wall_axes(self, points: np.ndarray, around_rad: float | None) -> WallAxes | None:
        """:func:`wall_axes` of a scan under the configured search; ``None`` also when the
        contrast is below ``manhattan_min_contrast``."""
        cfg = self.slam_config
        axes = wall_axes(points, bin_m=cfg.manhattan_bin_m, blur_m=cfg.manhattan_blur_m,
                         step_rad=cfg.manhattan_step_rad, min_points=cfg.match_min_points,
                         around_rad=around_rad, within_rad=cfg.manhattan_window_rad)
        if axes is None or axes.contrast < cfg.manhattan_min_contrast:
            return None
        return axes

    def _heading_factor(self, k: int, pose: np.ndarray,
                        axes_in_scan_rad: float) -> gtsam.BetweenFactorPose2:
        """A factor on keyframe ``k``'s heading relative to the office's axes: the one, of the
        four that put wall axes seen at ``axes_in_scan_rad`` along the axes, nearest ``pose``'s;
        the relative position is free."""
        assert self._office_axes is not None
        axes = self._office_axes
        relative_yaw = heading_from_axes(0.0, axes_in_scan_rad, float(pose[2]) - axes)
        c, s = math.cos(axes), math.sin(axes)
        x, y = float(pose[0]), float(pose[1])
        self.stats.heading_factors += 1
        return gtsam.BetweenFactorPose2(
            OFFICE_AXES_KEY, k, gtsam.Pose2(c * x + s * y, -s * x + c * y, relative_yaw),
            _diagonal(FREE_XY_SIGMA_M, self.slam_config.manhattan_sigma_yaw_rad))

    def _add_keyframe_scan(self, scan: LidarScan, points: np.ndarray) -> None:
        cfg = self.slam_config
        self._kf_points.append(points)
        self._kf_polylines.append(densify_scan(scan, cfg.match_max_gap_m,
                                               cfg.match_polyline_spacing_m,
                                               cfg.match_polyline_smoothing,
                                               cfg.match_polyline_bridge_beams))
        self._kf_scans.append(scan)

    def match_local(self, points: np.ndarray, predicted: np.ndarray) -> MatchResult | None:
        """Match scan points ``[n, 2]`` (robot frame) around ``predicted`` on the likelihood field
        of the last ``local_map_keyframes`` keyframes (with ``match_map_reach``, only the points
        within their reach, :meth:`within_map_reach`, when enough are); ``None`` without enough
        points (or with ``keyframe_matching`` off)."""
        cfg = self.slam_config
        if (not cfg.keyframe_matching or len(points) < cfg.match_min_points
                or self.keyframe_count == 0):
            return None
        k = self.keyframe_count
        first_local = max(0, k - cfg.local_map_keyframes)
        reach = reach_bounds(points, predicted, self.window,
                             FIELD_MARGIN_SIGMAS * cfg.match_sigma_m)
        cached = self._local_field
        if (cached is None or k - cached[1] > cfg.local_map_reuse_keyframes
                or math.dist(cached[2], predicted[:2]) > cfg.local_map_reuse_distance_m
                or not cached[0].covers(reach)):
            submap = np.vstack([transform_points(self._kf_poses[i], self._kf_polylines[i])
                                for i in range(first_local, k)])
            (x0, y0), (x1, y1) = reach
            grow = cfg.local_map_reuse_margin_m if cfg.local_map_reuse_keyframes else 0.0
            field = LikelihoodField.from_points(submap, ((x0 - grow, y0 - grow),
                                                         (x1 + grow, y1 + grow)),
                                                cfg.match_resolution_m, cfg.match_sigma_m)
            cached = self._local_field = (field, k, (float(predicted[0]), float(predicted[1])))
        weights = self.point_weights(points)
        if cfg.match_map_reach:
            within = self.within_map_reach(points, predicted, range(first_local, k))
            if np.count_nonzero(within) >= cfg.match_min_points:
                weights = np.where(within, weights, 0.0)
        return match_scan(cached[0], points, predicted, self.window, cfg.match_inlier_distance_m,
                          weights)

    def within_map_reach(self, points: np.ndarray, predicted: np.ndarray,
                         keyframes: range) -> np.ndarray:
        """``[n]`` whether each scan point (robot frame, placed at ``predicted``) lies within the
        lidar's range, less ``match_map_reach_margin_m``, of one of ``keyframes``."""
        reach = (self._kf_scans[keyframes.stop - 1].max_range_m
                 - self.slam_config.match_map_reach_margin_m)
        placed = transform_points(predicted, points)
        origins = self._kf_poses[keyframes.start:keyframes.stop, :2]
        nearest = np.min(np.linalg.norm(placed[:, None, :] - origins[None], axis=2), axis=1)
        return nearest <= reach

    def point_weights(self, points: np.ndarray) -> np.ndarray:
        """Weights ``[n]`` of scan points ``[n, 2]`` (robot frame) in a match's score: the
        inverse variance of the range noise the SLAM assumes (``match_range_noise_std_m``,
        ``match_range_noise_fraction``; :func:`~rasls.mapping.scan_matching.range_weights`)."""
        cfg = self.slam_config
        return range_weights(points, cfg.match_range_noise_std_m,
                             cfg.match_range_noise_fraction)

    def match_loop(self, candidate: int, points: np.ndarray,
                   predicted: np.ndarray) -> MatchResult | None:
        """Match scan points ``[n, 2]`` (robot frame) around ``predicted`` (loop window) on the
        submap of keyframe ``candidate`` and ``loop_submap_keyframes`` neighbours each side;
        ``None`` without enough points. Counts as a loop-closure attempt."""
        cfg = self.slam_config
        self.stats.loop_attempts += 1
        if len(points) < cfg.match_min_points:
            return None
        return self._match_on(self.loop_submap(candidate), points, predicted, self.loop_window)

    def loop_submap(self, candidate: int) -> list[int]:
        """The keyframes a loop closure on ``candidate`` is matched on: ``candidate`` and
        ``loop_submap_keyframes`` neighbours each side, plus the keyframes (at least
        ``loop_min_keyframe_gap`` before the latest) whose estimates lie within
        ``loop_submap_radius_m`` of the candidate's, the nearest ``loop_submap_max_keyframes``
        of them: everything an earlier pass saw about that place."""
        cfg = self.slam_config
        span = cfg.loop_submap_keyframes
        chosen = set(range(max(0, candidate - span),
                           min(self.keyframe_count, candidate + span + 1)))
        last = self.keyframe_count - 1 - cfg.loop_min_keyframe_gap
        if cfg.loop_submap_max_keyframes and last >= 0:
            d = np.linalg.norm(self._kf_poses[: last + 1, :2] - self._kf_poses[candidate, :2],
                               axis=1)
            near = np.flatnonzero(d <= cfg.loop_submap_radius_m)
            near = near[np.argsort(d[near], kind="stable")][: cfg.loop_submap_max_keyframes]
            chosen.update(int(i) for i in near)
        return sorted(chosen)

    def _match_on(self, keyframes: list[int] | range, points: np.ndarray, predicted: np.ndarray,
                  window: SearchWindow) -> MatchResult:
        cfg = self.slam_config
        submap = np.vstack([transform_points(self._kf_poses[i], self._kf_polylines[i])
                            for i in keyframes])
        field = field_around(submap, points, predicted, window, cfg.match_resolution_m,
                             cfg.match_sigma_m, FIELD_MARGIN_SIGMAS * cfg.match_sigma_m)
        result = match_scan(field, points, predicted, window, cfg.match_inlier_distance_m,
                            self.point_weights(points))
        return self._with_curvature(field, points, result)

    def _with_curvature(self, field: LikelihoodField, points: np.ndarray,
                        result: MatchResult) -> MatchResult:
        """``result`` with its score curvature (with ``match_covariance`` on: loop closures)."""
        cfg = self.slam_config
        if not cfg.match_covariance or result.n_points == 0:
            return result
        return dataclasses.replace(result, curvature_xy=score_curvature(
            field, points, result.pose, cfg.match_covariance_step_m))

    def _shaped_noise(self, result: MatchResult, sigma_xy_m: float,
                      sigma_yaw_rad: float) -> gtsam.noiseModel.Base:
        """The noise of a factor measured by ``result``: ``sigma_xy_m`` across the direction the
        match pins best, up to ``match_covariance_max_ratio`` times more along the one it pins
        worst (by the square root of the ratio of the score's curvatures), in the frame of the
        matched pose (where a Pose2 between factor's error lives); ``sigma_yaw_rad`` in yaw.
        Isotropic without a curvature."""
        cfg = self.slam_config
        if result.curvature_xy is None:
            return _diagonal(sigma_xy_m, sigma_yaw_rad)
        strengths, axes = np.linalg.eigh(result.curvature_xy)  # ascending
        strong = max(float(strengths[1]), 0.0)
        weak = max(float(strengths[0]), 0.0)
        ratio = (cfg.match_covariance_max_ratio if weak * cfg.match_covariance_max_ratio**2
                 <= strong else math.sqrt(strong / weak) if weak > 0 else 1.0)
        sigmas = np.array([ratio * sigma_xy_m, sigma_xy_m])  # along axes[:, 0], axes[:, 1]
        covariance_map = (axes * sigmas**2) @ axes.T
        c, s = math.cos(float(result.pose[2])), math.sin(float(result.pose[2]))
        rotation = np.array([[c, -s], [s, c]])
        covariance = np.zeros((3, 3))
        covariance[:2, :2] = rotation.T @ covariance_map @ rotation
        covariance[2, 2] = sigma_yaw_rad**2
        return gtsam.noiseModel.Gaussian.Covariance(covariance)

    def loop_candidates(self, keyframe: int | None = None) -> list[int]:
        """The loop-closure candidates of ``keyframe`` (default: the latest), in the order they
        are tried: among the earlier keyframes within ``loop_radius_m`` and at least
        ``loop_min_keyframe_gap`` keyframes back, the nearest, then the oldest (the one whose
        closure spans the most drift), at most ``loop_candidates`` of them."""
        cfg = self.slam_config
        k = self.keyframe_count - 1 if keyframe is None else keyframe
        last = k - cfg.loop_min_keyframe_gap
        if last < 0:
            return []
        d = np.linalg.norm(self._kf_poses[: last + 1, :2] - self._kf_poses[k, :2], axis=1)
        within = np.flatnonzero(d <= cfg.loop_radius_m)
        if len(within) == 0:
            return []
        ordered = [int(within[np.argmin(d[within])]), int(within[0])]
        return list(dict.fromkeys(ordered))[: cfg.loop_candidates]

    def loop_candidate(self, keyframe: int | None = None) -> int | None:
        """The first of :meth:`loop_candidates` (the nearest), or ``None``."""
        candidates = self.loop_candidates(keyframe)
        return candidates[0] if candidates else None

    def try_loop_closure(self, candidate: int,
                         predicted: np.ndarray | None = None) -> tuple[MatchResult | None, bool]:
        """Match the latest keyframe's scan on keyframe ``candidate``'s submap around
        ``predicted`` (default: the latest keyframe's estimate); when the quality reaches
        ``loop_min_quality``, add the closure, optimise and redraw if poses moved.

        Returns the match (``None`` without enough points) and whether it was accepted. A match
        forced between two distant places (``predicted`` set to where ``candidate`` is) is
        refused by the quality test and leaves the graph unchanged.
        """
        if not 0 <= candidate < self.keyframe_count - 1:
            raise ValueError(f"try_loop_closure: candidate must be an earlier keyframe in "
                             f"[0, {self.keyframe_count - 1}), got {candidate}")
        latest = self.keyframe_count - 1
        predicted = self._kf_poses[latest] if predicted is None else np.asarray(predicted)
        result = self.match_loop(candidate, self._kf_points[latest], predicted)
        before = self._kf_poses
        if not self._accept_loop(candidate, result):
            return result, False
        self._kf_poses = self._estimate()
        if self._moved(before, self._kf_poses):
            self.redraw()
        return result, True

    def _accept_loop(self, candidate: int, result: MatchResult | None) -> bool:
        """Add the closure factor of ``result`` when its quality passes and it moves the latest
        keyframe no further than the drift allowed since ``candidate``
        (:meth:`allowed_loop_correction`); optimise."""
        cfg = self.slam_config
        if result is None or result.quality < cfg.loop_min_quality:
            self.stats.loop_rejections += 1
            return False
        k = self.keyframe_count - 1
        correction = math.dist(result.pose[:2], result.prediction[:2])
        if correction > self.allowed_loop_correction(candidate):
            self.stats.loop_rejections += 1
            self.stats.loop_slides += 1
            return False
        graph = gtsam.NonlinearFactorGraph()
        measured = relative_pose(self._kf_poses[candidate], result.pose)
        noise = self._loop_noise
        if result.curvature_xy is not None:
            noise = self._robust(self._shaped_noise(result, cfg.loop_sigma_xy_m,
                                                    cfg.loop_sigma_yaw_rad))
        graph.add(gtsam.BetweenFactorPose2(candidate, k, _pose2(measured), noise))
        self._isam.update(graph, gtsam.Values())
        for _ in range(cfg.loop_extra_iterations):
            self._isam.update()
        self._loop_pairs.append((candidate, k))
        self._loop_measured.append(measured)
        self._local_field = None  # drawn at the poses before the closure
        self.stats.loop_closures += 1
        return True

    def allowed_loop_correction(self, candidate: int) -> float:
        """How far (metres) a loop closure on ``candidate`` may move the latest keyframe from its
        prediction: ``loop_max_correction_m`` plus ``loop_max_correction_per_m`` per metre of
        the keyframe path from ``candidate`` to the latest keyframe."""
        cfg = self.slam_config
        path = self._kf_poses[candidate:, :2]
        travelled = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
        return cfg.loop_max_correction_m + cfg.loop_max_correction_per_m * travelled

    def _estimate(self) -> np.ndarray:
        """The optimised keyframe poses ``[K, 3]``; updates the office's axes when they are in
        the graph."""
        values = self._isam.calculateEstimate()
        poses = np.asarray(gtsam.utilities.extractPose2(values),
                           dtype=np.float64).reshape(-1, 3).copy()
        if values.exists(OFFICE_AXES_KEY):  # the largest key: the last row
            self._office_axes = float(wrap_quarter(poses[-1, 2]))
            poses = poses[:-1]
        poses[:, 2] = wrap_angle(poses[:, 2])
        return poses

    def _moved(self, before: np.ndarray, after: np.ndarray) -> bool:
        if len(before) == 0:
            return False
        n = min(len(before), len(after))
        shift = np.linalg.norm(after[:n, :2] - before[:n, :2], axis=1).max()
        turn = np.abs(wrap_angle(after[:n, 2] - before[:n, 2])).max()
        return bool(shift > self.slam_config.redraw_tolerance_m
                    or turn > self.slam_config.redraw_tolerance_rad)

    # ------------------------------------------------------------------ map
    def redraw(self) -> None:
        """Redraw the map from the keyframes at their optimised poses (and the latest scan if it
        is not a keyframe's), recompute the trajectory and the pose, bump ``map_revision``."""
        start = time.perf_counter()
        self._map.reset()
        for pose, scan in zip(self._kf_poses, self._kf_scans, strict=True):
            self._insert_scan(scan, pose)
        if self._last_scan is not None:
            scan, anchor, offset = self._last_scan
            self._insert_scan(scan, compose_pose(self._kf_poses[anchor], offset))
        anchors = np.asarray(self._anchors)
        offsets = np.asarray(self._offsets)
        trajectory = offsets.copy()
        hung = anchors >= 0
        trajectory[hung] = compose_poses(self._kf_poses[anchors[hung]], offsets[hung])
        self._trajectory = list(trajectory)
        self._pose = trajectory[-1].copy()
        self._map_revision += 1
        self.stats.redraws += 1
        self.stats.redraw_s += time.perf_counter() - start


def _truth_row(true_pose: np.ndarray | None) -> np.ndarray:
    """A keyframe's recorded true pose ``(3,)``: ``true_pose``, or ``NaN`` when not given."""
    if true_pose is None:
        return np.full(3, np.nan)
    return np.asarray(true_pose, dtype=np.float64).reshape(3).copy()


def _pose2(xyyaw: np.ndarray) -> gtsam.Pose2:
    x, y, yaw = (float(v) for v in np.asarray(xyyaw, dtype=np.float64).reshape(3))
    return gtsam.Pose2(x, y, yaw)


def _diagonal(sigma_xy: float, sigma_yaw: float) -> gtsam.noiseModel.Diagonal:
    return gtsam.noiseModel.Diagonal.Sigmas(np.array([sigma_xy, sigma_xy, sigma_yaw]))
