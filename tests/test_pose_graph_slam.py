"""Pose-graph SLAM: odometry noise, scan matching, loop closures, map redraws, metrics, config.

The SLAM runs drive :class:`PoseGraphSlam` directly with scans cast by the simulator's lidar along
scripted tours of the first embedded validation office (:mod:`rasls.sim.tour`), so that
runs with different settings see exactly the same inputs.
"""

from __future__ import annotations

import dataclasses
import math

import gtsam
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rasls.config import (
    ConfigError,
    LidarConfig,
    OdometryNoiseConfig,
    SlamConfig,
    WorldConfig,
    from_mapping,
    world_profile,
)
from rasls.env.simulation import OfficeSimulation, map_grid_for
from rasls.mapping import FREE, OCCUPIED, UNKNOWN
from rasls.mapping.metrics import (
    MAP_ERROR_KINDS,
    absolute_trajectory_error,
    map_accuracy,
    map_errors,
)
from rasls.mapping.odometry import noisy_odometry
from rasls.mapping.pose_graph import PoseGraphSlam
from rasls.mapping.scan_matching import (
    LikelihoodField,
    SearchWindow,
    densify_scan,
    match_scan,
    range_weights,
    scan_points,
    transform_points,
)
from rasls.mapping.slam import (
    DeadReckoningSlam,
    LidarScan,
    OracleSlam,
    compose_pose,
    relative_pose,
    wrap_angle,
)
from rasls.scene.embedded import load_embedded
from rasls.sim.tour import LONG_TOUR_VAL_00, record_tour, run_slam, tour_poses
from rasls.transforms import filter_new_area

SHORT_TOUR = ((6.5, 2.2), (6.6, 4.4), (9.3, 4.3))
"""Out of the start room of office_val_00 through its door and along the next room (~6 m)."""
START_ROOM_LOOP = ((9.5, 1.0), (9.5, 2.9), (6.5, 2.9), (6.5, 0.7), (8.2, 0.8), (9.5, 1.0))
"""Once round the start room of office_val_00 and on past the start (~12 m)."""


def pose_graph(**overrides) -> SlamConfig:
    return SlamConfig(backend="pose_graph", **overrides)


def scaled_noise(factor: float) -> OdometryNoiseConfig:
    base = OdometryNoiseConfig()
    return OdometryNoiseConfig(*(factor * getattr(base, f.name)
                                 for f in dataclasses.fields(base)))


@pytest.fixture(scope="module")
def office():
    return load_embedded("val")[0]


@pytest.fixture(scope="module")
def world() -> WorldConfig:
    return WorldConfig()


@pytest.fixture(scope="module")
def long_tour(office, world):
    """The long tour with the default (realistic) sensing."""
    return record_tour(office, tour_poses(office, LONG_TOUR_VAL_00, world), world,
                       np.random.default_rng(0))


@pytest.fixture(scope="module")
def long_run(office, world, long_tour):
    """PoseGraphSlam with default settings along the long tour, default odometry noise."""
    slam = PoseGraphSlam(map_grid_for(office, world), world.mapping, pose_graph())
    run_slam(slam, long_tour, world.odometry, np.random.default_rng(0))
    return slam


def truth_of(tour) -> np.ndarray:
    """True poses aligned with ``run_slam``'s trajectory (the reset pose first)."""
    return np.vstack([tour.poses[:1], tour.poses])


# ------------------------------------------------------------------ odometry noise
def test_zero_odometry_noise_is_exact():
    zero = OdometryNoiseConfig(0.0, 0.0, 0.0, 0.0)
    rng = np.random.default_rng(0)
    state = rng.bit_generator.state
    for delta in ([0.05, 0.0, 0.01], [0.0, 0.0, -0.36], [-0.03, 0.002, 3.1]):
        out = noisy_odometry(np.array(delta), zero, rng)
        assert out.tolist() == delta
    assert rng.bit_generator.state == state  # exact odometry draws nothing


def test_odometry_noise_scales_with_motion():
    cfg = OdometryNoiseConfig()
    rng = np.random.default_rng(1)
    n = 4000

    def errors(delta):
        delta = np.asarray(delta, dtype=np.float64)
        out = np.array([noisy_odometry(delta, cfg, rng) for _ in range(n)]) - delta
        out[:, 2] = wrap_angle(out[:, 2])
        return out

    short, long = errors([0.1, 0.0, 0.0]), errors([0.4, 0.0, 0.0])
    # Variances linear in the motion: 4x the distance, 2x the standard deviation.
    assert long[:, 0].std() / short[:, 0].std() == pytest.approx(2.0, rel=0.1)
    assert long[:, 2].std() / short[:, 2].std() == pytest.approx(2.0, rel=0.1)
    assert short[:, 0].std() == pytest.approx(math.sqrt(cfg.trans_var_per_m * 0.1), rel=0.1)
    assert short[:, 2].std() == pytest.approx(math.sqrt(cfg.rot_var_per_m * 0.1), rel=0.1)
    assert abs(short[:, 0].mean()) < 4 * short[:, 0].std() / math.sqrt(n)  # unbiased
    turn = errors([0.0, 0.0, 0.5])
    assert turn[:, 2].std() == pytest.approx(math.sqrt(cfg.rot_var_per_rad * 0.5), rel=0.1)
    assert np.abs(errors([0.0, 0.0, 0.0])).max() == 0.0  # standing still: no drift


def test_odometry_noise_has_its_own_stream(office):
    """The lidar's noise is the same whatever the odometry noise; the odometry differs."""
    scans, estimates = [], []
    for odometry in (OdometryNoiseConfig(0.0, 0.0, 0.0, 0.0), scaled_noise(10.0)):
        config = WorldConfig(odometry=odometry, slam=pose_graph())
        sim = OfficeSimulation(office, config, np.random.default_rng(3))
        try:
            for _ in range(12):
                sim.tick(0.2, 0.5)
            scans.append(sim.lidar.scan(sim._lidar_rng).ranges_m)
            estimates.append(sim.slam.trajectory)
        finally:
            sim.close()
    np.testing.assert_array_equal(scans[0], scans[1])
    assert not np.allclose(estimates[0], estimates[1])


# ------------------------------------------------------------------ scan matching
def _box_room_scan(pose: np.ndarray, n: int = 360, size=(5.0, 4.0),
                   pillar: bool = True) -> LidarScan:
    """A scan of the closed room ``[0, w] x [0, h]`` (with a pillar ``[3.5, 4] x [2.5, 3]``
    whose two faces towards the origin are seen), cast analytically."""
    angles = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    d = np.stack([np.cos(angles + pose[2]), np.sin(angles + pose[2])], axis=1)
    ranges = np.full(n, np.inf)
    faces = [(0, 0.0, None), (0, size[0], None), (1, 0.0, None), (1, size[1], None)]
    if pillar:
        faces += [(0, 3.5, (2.5, 3.0)), (1, 2.5, (3.5, 4.0))]
    for axis, value, extent in faces:
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (value - pose[axis]) / d[:, axis]
            along = pose[1 - axis] + t * d[:, 1 - axis]
        ok = t > 0
        if extent is not None:
            ok &= (along >= extent[0]) & (along <= extent[1])
        ranges = np.where(ok & (t < ranges), t, ranges)
    return LidarScan(ranges, angles, 10.0)


@pytest.mark.parametrize("offset", [(0.06, -0.04, 0.05), (-0.08, 0.07, -0.06), (0.0, 0.0, 0.0)])
def test_scan_matcher_recovers_a_known_offset(offset):
    true_pose = np.array([2.1, 1.7, 0.3])
    map_pose = np.array([1.6, 1.2, -0.4])
    reference = densify_scan(_box_room_scan(map_pose), 0.2, 0.025)
    field = LikelihoodField.from_points(transform_points(map_pose, reference),
                                        ((-0.5, -0.5), (5.5, 4.5)), 0.025, 0.05)
    scan = scan_points(_box_room_scan(true_pose))
    window = SearchWindow(0.1, 0.08, 0.05, 0.02, 5)
    result = match_scan(field, scan, true_pose + np.array(offset), window, 0.075)
    assert np.abs(result.pose[:2] - true_pose[:2]).max() < 0.005
    assert abs(wrap_angle(result.pose[2] - true_pose[2])) < math.radians(0.2)
    assert result.quality > 0.98
    assert result.correction == pytest.approx(-np.array(offset), abs=0.006)


def _corridor_scan(pose: np.ndarray, width_m: float = 1.6, max_range_m: float = 3.5,
                   n: int = 360) -> LidarScan:
    """A scan of an endless corridor between the walls ``y = 0`` and ``y = width_m``: nothing
    in it fixes a position along ``x``."""
    angles = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    dy = np.sin(angles + pose[2])
    with np.errstate(divide="ignore"):
        t = np.where(dy > 0, (width_m - pose[1]) / dy, -pose[1] / dy)
    return LidarScan(np.where(t <= max_range_m, t, np.inf), angles, max_range_m)


def test_the_motion_prior_keeps_the_prediction_along_a_corridor():
    """Along a featureless corridor the match keeps the prediction's x with the motion prior,
    and corrects y (across the corridor, where the walls pin it) with or without it."""
    map_poses = [np.array([x, 0.8, 0.0]) for x in (-2.0, 0.0, 2.0, 4.0)]
    reference = np.vstack([transform_points(pose, densify_scan(_corridor_scan(pose), 0.2, 0.025))
                           for pose in map_poses])
    field = LikelihoodField.from_points(reference, ((-6.0, -0.5), (8.0, 2.1)), 0.025, 0.05)
    true_pose = np.array([0.3, 0.7, 0.0])
    scan = scan_points(_corridor_scan(true_pose))
    prediction = true_pose + np.array([0.04, 0.03, 0.0])
    with_prior = match_scan(field, scan, prediction,
                            SearchWindow(0.05, 0.08, 0.05, 0.02, 5, prior_weight=0.003), 0.075)
    without = match_scan(field, scan, prediction, SearchWindow(0.05, 0.08, 0.05, 0.02, 5), 0.075)
    # Without it the match slides along the sampling ripple of the walls (2.7 cm here).
    assert abs(with_prior.pose[0] - prediction[0]) < 0.005
    assert abs(without.pose[0] - prediction[0]) > 3 * abs(with_prior.pose[0] - prediction[0])
    assert without.pose[1] == pytest.approx(true_pose[1], abs=0.003)
    assert with_prior.pose[1] == pytest.approx(true_pose[1], abs=0.003)
    assert abs(with_prior.pose[2]) < math.radians(0.2)
    # A strong prior outweighs the walls too: it holds y near the prediction.
    pinned = match_scan(field, scan, prediction,
                        SearchWindow(0.05, 0.08, 0.05, 0.02, 5, prior_weight=10.0), 0.075)
    assert abs(pinned.pose[1] - prediction[1]) < abs(with_prior.pose[1] - prediction[1])


@pytest.mark.parametrize(("field_name", "value"), [("prior_weight", -1.0),
                                                   ("prior_sigma_xy_m", 0.0),
                                                   ("prior_sigma_yaw_rad", -0.1)])
def test_search_window_refuses_a_bad_prior(field_name, value):
    with pytest.raises(ValueError, match=f"SearchWindow.{field_name}"):
        SearchWindow(0.05, 0.08, 0.05, 0.02, **{field_name: value})


def test_scan_matcher_on_an_occupancy_grid():
    """``LikelihoodField.from_hits`` matches on occupied cells (a belief map's)."""
    hits = np.zeros((90, 110), dtype=bool)  # 5 cm cells over [0, 5.5] x [0, 4.5]
    hits[[0, 80], :101] = True
    hits[:81, [0, 100]] = True
    field = LikelihoodField.from_hits(hits, (-0.025, -0.025), 0.05, 0.05)
    true_pose = np.array([2.0, 1.5, 0.2])
    scan = scan_points(_box_room_scan(true_pose, pillar=False))
    result = match_scan(field, scan, true_pose + np.array([0.05, 0.05, -0.04]),
                        SearchWindow(0.1, 0.08, 0.05, 0.02, 5), 0.075)
    assert np.abs(result.pose[:2] - true_pose[:2]).max() < 0.02
    assert abs(result.pose[2] - true_pose[2]) < math.radians(0.5)


def test_match_quality_separates_places():
    """A scan matched on another room's map scores a low quality."""
    reference = densify_scan(_box_room_scan(np.array([2.0, 2.0, 0.0]), size=(5.0, 4.0)), 0.2,
                             0.025)
    field = LikelihoodField.from_points(reference + np.array([2.0, 2.0]),
                                        ((-0.5, -0.5), (8.5, 8.5)), 0.025, 0.05)
    other = _box_room_scan(np.array([3.0, 2.5, 0.0]), size=(8.0, 7.0))
    result = match_scan(field, scan_points(other), np.array([2.0, 2.0, 0.0]),
                        SearchWindow(0.3, 0.2, 0.05, 0.02, 5), 0.075)
    assert result.quality < 0.5


def test_densify_scan_joins_neighbouring_returns_only():
    angles = np.deg2rad([0.0, 1.0, 2.0, 3.0])
    scan = LidarScan(np.array([2.0, 2.0, np.inf, 2.0]), angles, 3.5)
    points = densify_scan(scan, max_gap_m=0.1, spacing_m=0.01)
    assert len(points) == 3 + 3  # the three returns and the gap 0 -> 1 (3.5 cm) in 1 cm steps
    np.testing.assert_allclose(np.hypot(*points.T), 2.0, atol=2e-4)


def test_densify_scan_bridges_nan_dropouts_but_not_no_returns():
    """A dropout (``NaN``) between two returns on one wall does not split the polyline when
    bridged; a no-return (``inf``) still does, and so does a dropout without bridging."""
    angles = np.deg2rad(np.arange(5.0))
    ranges = np.full(5, 2.0)
    ranges[2] = np.nan
    dropped = LidarScan(ranges, angles, 3.5)
    # Beams 1 and 3 lie 7 cm apart: joined across the dropout by 6 samples 1 cm apart.
    bridged = densify_scan(dropped, max_gap_m=0.1, spacing_m=0.01, bridge=1)
    split = densify_scan(dropped, max_gap_m=0.1, spacing_m=0.01)
    assert len(bridged) == len(split) + 6
    y = np.sort(bridged[:, 1])
    assert np.diff(y).max() < 0.011  # no hole in the wall where the beam dropped out
    ranges[2] = np.inf
    assert len(densify_scan(LidarScan(ranges, angles, 3.5), 0.1, 0.01, bridge=1)) == len(split)


def test_densify_scan_smoothing_thins_a_noisy_wall_and_keeps_its_ends():
    """Smoothing along the polyline averages the range noise of a wall down, leaves the wall's
    end returns where they were measured and does not mix two walls across a depth jump."""
    rng = np.random.default_rng(0)
    angles = np.deg2rad(np.arange(-30.0, 31.0))
    ranges = 1.0 / np.cos(angles) + rng.normal(0.0, 0.02, len(angles))  # the wall x = 1
    ranges[angles > np.deg2rad(15.5)] += 1.0  # beyond a depth jump: a wall further away
    scan = LidarScan(ranges, angles, 3.5)
    raw = densify_scan(scan, 0.2, 1.0)  # spacing above the gaps: the returns only
    smooth = densify_scan(scan, 0.2, 1.0, smoothing=3)
    near = angles <= np.deg2rad(15.5)
    # Offset from the wall x = 1: sqrt(7) lower inside the chain, raw at its ends.
    assert np.std(smooth[near, 0] - 1.0) < 0.6 * np.std(raw[near, 0] - 1.0)
    np.testing.assert_allclose(smooth[[0, -1]], raw[[0, -1]])  # chain ends stay
    last_near = int(np.flatnonzero(near)[-1])
    np.testing.assert_allclose(smooth[last_near], raw[last_near])  # the jump is a chain end
    assert np.all(np.hypot(*smooth[~near].T) > 1.5)  # the far wall is not pulled in


def test_range_weights_follow_the_inverse_noise_variance():
    points = np.array([[0.5, 0.0], [0.0, 1.0], [-3.0, 0.0]])
    weights = range_weights(points, 0.01, 0.01)
    assert weights.mean() == pytest.approx(1.0)
    sigma = 0.01 + 0.01 * np.array([0.5, 1.0, 3.0])
    np.testing.assert_allclose(weights / weights[0], sigma[0] ** 2 / sigma**2)
    np.testing.assert_allclose(range_weights(points, 0.01, 0.0), 1.0)


# ------------------------------------------------------------------ pose graph
def test_zero_noise_pose_graph_follows_the_oracle(office):
    world = WorldConfig(lidar=LidarConfig(**world_profile("clean")["lidar"]),
                        odometry=OdometryNoiseConfig(0.0, 0.0, 0.0, 0.0))
    tour = record_tour(office, tour_poses(office, SHORT_TOUR, world), world)
    grid = map_grid_for(office, world)
    oracle = run_slam(OracleSlam(grid, world.mapping), tour, world.odometry,
                      np.random.default_rng(0))
    slam = PoseGraphSlam(grid, world.mapping, pose_graph())
    estimate = run_slam(slam, tour, world.odometry, np.random.default_rng(0))
    assert slam.keyframe_count >= 20 and slam.stats.matched == slam.keyframe_count - 1
    assert estimate.shape == oracle.shape
    assert np.linalg.norm(estimate[:, :2] - oracle[:, :2], axis=1).max() < 0.02
    assert np.abs(wrap_angle(estimate[:, 2] - oracle[:, 2])).max() < math.radians(1.0)


def test_loop_closure_lowers_the_trajectory_error(office):
    """On the long tour with a 1 cm lidar and an exact detector (the sensing the closure was
    tuned with): the closure lowers the trajectory error. Under the realistic profile the same
    tour gives 0.025 m with closures and 0.021 m without: its drift is too small for the closure
    to pay, which the drift test below covers with more odometry noise."""
    profile = world_profile("clean")
    profile["lidar"]["range_noise_std_m"] = 0.01
    world = from_mapping(WorldConfig, profile)
    tour = record_tour(office, tour_poses(office, LONG_TOUR_VAL_00, world), world,
                       np.random.default_rng(0))
    grid = map_grid_for(office, world)
    truth = truth_of(tour)
    closed = PoseGraphSlam(grid, world.mapping, pose_graph())
    ate_closed = absolute_trajectory_error(
        run_slam(closed, tour, world.odometry, np.random.default_rng(0)), truth)
    open_loop = PoseGraphSlam(grid, world.mapping, pose_graph(loop_closure=False))
    ate_open = absolute_trajectory_error(
        run_slam(open_loop, tour, world.odometry, np.random.default_rng(0)), truth)
    dead_reckoning = absolute_trajectory_error(
        run_slam(DeadReckoningSlam(grid, world.mapping), tour, world.odometry,
                 np.random.default_rng(0)), truth)
    assert closed.stats.loop_closures >= 1 and open_loop.stats.loop_closures == 0
    assert ate_closed < ate_open < dead_reckoning / 3
    # The tour ends at the start: the last keyframe closes on one of the first ones.
    assert any(i < 10 for i, _ in closed.loop_closures)


def test_loop_closure_corrects_odometry_drift(office, world):
    """Without keyframe matching (odometry factors only) the drift is large, and the closure
    round the start room takes most of it out and redraws the map. (The limit on a closure's
    correction, ``loop_max_correction_per_m``, bounds what a scan-matched front end drifts;
    odometry alone at twice the default noise drifts further, so it is lifted here.)"""
    tour = record_tour(office, tour_poses(office, START_ROOM_LOOP, world), world,
                       np.random.default_rng(1))
    grid = map_grid_for(office, world)
    noise = scaled_noise(2.0)
    ates = {}
    for closing in (True, False):
        slam = PoseGraphSlam(grid, world.mapping,
                             pose_graph(keyframe_matching=False, loop_closure=closing,
                                        loop_max_correction_per_m=1.0))
        ates[closing] = absolute_trajectory_error(
            run_slam(slam, tour, noise, np.random.default_rng(2)), truth_of(tour))
        if closing:
            assert slam.stats.loop_closures >= 1 and slam.map_revision >= 1
            # The redrawn trajectory still hangs on the optimised keyframes.
            assert len(slam.trajectory) == len(tour.poses) + 1
    assert ates[True] < 0.6 * ates[False]


def test_wrong_loop_closure_is_rejected(office, world, long_tour):
    slam = PoseGraphSlam(map_grid_for(office, world), world.mapping, pose_graph())
    run_slam(slam, long_tour, world.odometry, np.random.default_rng(0))
    poses = slam.keyframe_poses
    latest = len(poses) - 1
    distance = np.linalg.norm(poses[:, :2] - poses[latest, :2], axis=1)
    far = int(np.argmax(distance))
    assert distance[far] > 3.0
    closures, revision = slam.loop_closures, slam.map_revision
    # Force the latest scan onto the distant keyframe's place.
    result, accepted = slam.try_loop_closure(far, predicted=poses[far])
    assert not accepted
    assert result is not None and result.quality < slam.slam_config.loop_min_quality
    assert slam.loop_closures == closures and slam.map_revision == revision
    np.testing.assert_array_equal(slam.keyframe_poses, poses)
    # The same test passes the true revisit of the start.
    near = int(np.argmin(distance[: latest - slam.slam_config.loop_min_keyframe_gap]))
    result, accepted = slam.try_loop_closure(near)
    assert accepted and result.quality > 0.95


@pytest.mark.parametrize(("max_correction_m", "accepted"), [(0.05, False), (1.0, True)])
def test_a_closure_that_corrects_more_than_the_allowed_drift_is_refused(
        office, world, long_tour, max_correction_m, accepted):
    """The true revisit of the start, matched from a prediction 0.2 m off: the match finds the
    revisit (a 0.2 m correction). Allowed 0.05 m and nothing per metre it is refused as a slide;
    allowed 1 m it is taken."""
    slam = PoseGraphSlam(map_grid_for(office, world), world.mapping, pose_graph(
        loop_max_correction_m=max_correction_m, loop_max_correction_per_m=0.0))
    run_slam(slam, long_tour, world.odometry, np.random.default_rng(0))
    poses = slam.keyframe_poses
    latest = len(poses) - 1
    distance = np.linalg.norm(poses[:, :2] - poses[latest, :2], axis=1)
    near = int(np.argmin(distance[: latest - slam.slam_config.loop_min_keyframe_gap]))
    assert slam.allowed_loop_correction(near) == pytest.approx(max_correction_m)
    slides = slam.stats.loop_slides
    result, took = slam.try_loop_closure(near, predicted=poses[latest] + [0.2, 0.0, 0.0])
    assert result is not None and result.quality >= slam.slam_config.loop_min_quality
    assert np.hypot(*(result.pose - result.prediction)[:2]) > 0.15
    assert took is accepted
    assert slam.stats.loop_slides == slides + (0 if accepted else 1)


def test_allowed_loop_correction_grows_with_the_path_since_the_candidate(office, world,
                                                                         long_tour):
    slam = PoseGraphSlam(map_grid_for(office, world), world.mapping, pose_graph(
        loop_max_correction_m=0.05, loop_max_correction_per_m=0.02))
    run_slam(slam, long_tour, world.odometry, np.random.default_rng(0))
    poses = slam.keyframe_poses
    path_from_10 = np.linalg.norm(np.diff(poses[10:, :2], axis=0), axis=1).sum()
    assert slam.allowed_loop_correction(10) == pytest.approx(0.05 + 0.02 * path_from_10)
    assert slam.allowed_loop_correction(len(poses) - 1) == pytest.approx(0.05)


def test_within_map_reach_is_the_lidar_range_less_the_margin(office, world, long_tour):
    """Keyframe 0 alone, the points placed at its pose: the lidar reaches 3.5 m, less the 0.2 m
    margin, so a point 3.2 m away is within the map's reach and one 3.4 m away is not."""
    slam = PoseGraphSlam(map_grid_for(office, world), world.mapping,
                         pose_graph(match_map_reach_margin_m=0.2))
    run_slam(slam, dataclasses.replace(long_tour, poses=long_tour.poses[:5],
                                       scans=long_tour.scans[:5]),
             world.odometry, np.random.default_rng(0))
    assert world.lidar.max_range_m == 3.5
    points = np.array([[3.2, 0.0], [0.0, -3.25], [3.4, 0.0], [-2.5, 2.5]])
    within = slam.within_map_reach(points, slam.keyframe_poses[0], range(0, 1))
    assert within.tolist() == [True, True, False, False]


def test_redraw_spikes_raw_change_but_not_the_filtered_map_gain(office, world, long_tour):
    """Across the redraws of loop closures, many cells change (walls move, cells seen only by
    non-keyframe scans are dropped), but filter_new_area keeps almost none of them."""
    slam = PoseGraphSlam(map_grid_for(office, world), world.mapping,
                         pose_graph(redraw_tolerance_m=0.005, redraw_tolerance_rad=0.002))
    rng = np.random.default_rng(0)
    slam.reset(long_tour.poses[0])
    last = long_tour.poses[0]
    normal, redraws = [], []
    for pose, scan in zip(long_tour.poses, long_tour.scans, strict=True):
        before, revision = slam.belief(copy=True), slam.map_revision
        slam.update(noisy_odometry(relative_pose(last, pose), world.odometry, rng), scan)
        last = pose
        after = slam.belief()
        changes = (int((before != after).sum()), int(filter_new_area(before, after).sum()))
        (redraws if slam.map_revision > revision else normal).append(changes)
    assert redraws, "no loop closure moved the map"
    raw_normal = np.median([raw for raw, _ in normal[1:]])
    assert max(raw for raw, _ in redraws) > 10 * raw_normal
    for raw, kept in redraws:
        assert kept <= 0.05 * raw


def test_redraw_rebuilds_the_map_from_the_keyframes(office, world, long_tour):
    """A redraw draws the map afresh from the keyframes at their optimised poses. The
    trajectory moves by less than the redraw tolerances: the wall-axes heading factors let
    every optimisation nudge the older keyframes, by less than would have redrawn the map."""
    config = pose_graph()
    slam = PoseGraphSlam(map_grid_for(office, world), world.mapping, config)
    tour = dataclasses.replace(long_tour, poses=long_tour.poses[:60], scans=long_tour.scans[:60])
    run_slam(slam, tour, world.odometry, np.random.default_rng(0))
    trajectory, revision = slam.trajectory, slam.map_revision
    slam.redraw()
    assert slam.map_revision == revision + 1
    np.testing.assert_allclose(slam.trajectory[:, :2], trajectory[:, :2],
                               atol=config.redraw_tolerance_m)
    assert np.abs(wrap_angle(slam.trajectory[:, 2] - trajectory[:, 2])).max() <= \
        config.redraw_tolerance_rad
    fresh = OracleSlam(slam.grid, world.mapping)
    fresh.reset(slam.keyframe_poses[0])
    for pose, scan in zip(slam.keyframe_poses, slam._kf_scans, strict=True):
        fresh.update(np.zeros(3), scan, true_pose=pose)
    if slam._last_scan is not None:  # the latest scan, when not a keyframe's
        fresh.update(np.zeros(3), slam._last_scan[0], true_pose=slam.pose)
    np.testing.assert_array_equal(slam.belief(), fresh.belief())


def test_pose_graph_reset_starts_empty(office, world, long_tour):
    slam = PoseGraphSlam(map_grid_for(office, world), world.mapping, pose_graph())
    run_slam(slam, dataclasses.replace(long_tour, poses=long_tour.poses[:20],
                                       scans=long_tour.scans[:20]),
             world.odometry, np.random.default_rng(0))
    assert slam.keyframe_count > 1
    slam.reset(np.array([1.0, 2.0, 7.0]))
    assert slam.keyframe_count == 0 and slam.map_revision == 0 and slam.loop_closures == []
    assert slam.trajectory.shape == (1, 3) and -math.pi <= slam.pose[2] < math.pi
    assert not slam.occupancy.known_mask().any()
    # Odometry before the first scan is dead reckoned; the first scan makes keyframe 0.
    slam.update(np.array([0.1, 0.0, 0.0]))
    slam.update(np.zeros(3), long_tour.scans[0])
    assert slam.keyframe_count == 1
    np.testing.assert_allclose(slam.keyframe_poses[0],
                               compose_pose(np.array([1.0, 2.0, 7.0]), np.array([0.1, 0.0, 0.0])))


# ------------------------------------------------------------------ simulation and metrics
def test_simulation_builds_the_configured_backend(office):
    default = OfficeSimulation(office, WorldConfig(), np.random.default_rng(0))
    try:
        assert isinstance(default.slam, OracleSlam)
        for _ in range(5):
            default.tick(0.2, 0.0)
        metrics = default.slam_metrics()
        assert metrics["ate_rmse_m"] == 0.0 and 0.9 < metrics["map_accuracy"] <= 1.0
    finally:
        default.close()
    sim = OfficeSimulation(office, WorldConfig(slam=pose_graph()), np.random.default_rng(0))
    try:
        assert isinstance(sim.slam, PoseGraphSlam)
        for _ in range(20):
            sim.tick(0.26, 0.3)
        assert sim.slam.keyframe_count >= 2
        assert sim.true_trajectory.shape == sim.slam.trajectory.shape
        metrics = sim.slam_metrics()
        assert set(metrics) == {"ate_rmse_m", "map_accuracy"}
        assert metrics["ate_rmse_m"] < 0.05 and metrics["map_accuracy"] > 0.9
    finally:
        sim.close()


def test_absolute_trajectory_error():
    true = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.5], [2.0, 0.0, 1.0]])
    estimate = true + np.array([[0.0, 0.0, 0.3], [0.3, 0.4, 0.0], [0.0, 0.0, -1.0]])
    assert absolute_trajectory_error(estimate, true) == pytest.approx(math.sqrt(0.25 / 3))
    assert absolute_trajectory_error(true, true) == 0.0
    with pytest.raises(ValueError, match="same, non-zero length"):
        absolute_trajectory_error(true[:2], true)


def test_map_accuracy():
    truth = np.full((4, 4), FREE, dtype=np.uint8)
    truth[:, 0] = OCCUPIED
    belief = np.full((4, 5), UNKNOWN, dtype=np.uint8)
    belief[:, :2] = truth[:, :2]  # 8 cells right
    belief[0, 2] = OCCUPIED       # wrong
    belief[1, 4] = FREE           # beyond the raster: free, right
    assert map_accuracy(belief, truth) == pytest.approx(9 / 10)
    assert math.isnan(map_accuracy(np.zeros((2, 2), np.uint8), truth))


def test_map_errors_sort_each_wrong_cell_by_what_the_truth_has_around_it():
    truth = np.full((5, 6), FREE, dtype=np.uint8)
    truth[:, 3:] = OCCUPIED                 # a wall from column 3, three cells thick
    belief = truth.copy()
    belief[0, 0] = UNKNOWN
    belief[1, 2] = OCCUPIED                 # the wall a cell too thick
    belief[3, 0] = OCCUPIED                 # a return two cells from the wall
    belief[2, 3] = FREE                     # a beam through the wall's face
    belief[2, 4] = FREE                     # ...and through its middle
    errors = map_errors(belief, truth)
    assert errors == {"occupied_beside_wall": 1 / 29, "occupied_in_free_space": 1 / 29,
                      "free_on_wall_edge": 1 / 29, "free_inside_wall": 1 / 29}
    assert all(math.isnan(v) for v in map_errors(np.zeros((2, 2), np.uint8), truth).values())


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_map_error_shares_sum_to_the_inaccuracy(seed):
    rng = np.random.default_rng(seed)
    truth = rng.choice([FREE, OCCUPIED], size=(7, 9), p=[0.7, 0.3]).astype(np.uint8)
    belief = rng.choice([UNKNOWN, FREE, OCCUPIED], size=(8, 9)).astype(np.uint8)
    belief[0, 0] = FREE
    errors = map_errors(belief, truth)
    assert set(errors) == set(MAP_ERROR_KINDS)
    assert sum(errors.values()) == pytest.approx(1.0 - map_accuracy(belief, truth))


# ------------------------------------------------------------------ config
def test_defaults_keep_the_oracle():
    config = WorldConfig()
    assert config.slam.backend == "oracle"
    assert not config.odometry.is_zero
    assert from_mapping(WorldConfig, {}).slam == SlamConfig()


@pytest.mark.parametrize(("values", "message"), [
    ({"slam": {"backend": "ekf"}}, r"^slam\.backend = 'ekf': must be one of"),
    ({"slam": {"keyframe_distance_m": 0}}, r"^slam\.keyframe_distance_m = 0\.0: must be"),
    ({"slam": {"loop_min_quality": 1.5}}, r"^slam\.loop_min_quality = 1\.5: must lie"),
    ({"slam": {"loop_min_keyframe_gap": 2.5}}, r"^slam\.loop_min_keyframe_gap = 2\.5: must be "
                                               r"an integer"),
    ({"slam": {"match_window_yaw_rad": 4.0}}, r"^slam\.match_window_yaw_rad = 4\.0: must"),
    ({"slam": {"loop_robust_kernel": "tukey"}}, r"^slam\.loop_robust_kernel = 'tukey'"),
    ({"slam": {"loop_candidates": 4}}, r"^slam\.loop_candidates = 4: must be 1 or 2"),
    ({"slam": {"loop_closure": "sometimes"}}, r"^slam\.loop_closure = 'sometimes': must be "
                                              r"true or false"),
    ({"slam": {"keyframes": 3}}, r"^slam\.keyframes: unknown key; known keys here: backend"),
    ({"odometry": {"rot_var_per_rad": -1e-3}},
     r"^odometry\.rot_var_per_rad = -0\.001: must be a finite non-negative"),
    ({"odometry": {"trans_var_per_m": float("nan")}}, r"^odometry\.trans_var_per_m = nan"),
    ({"odometry": 0.1}, r"^odometry = 0\.1: must be a mapping of OdometryNoiseConfig"),
])
def test_config_errors_name_the_field(values, message):
    with pytest.raises(ConfigError, match=message):
        from_mapping(WorldConfig, values)


def test_loop_closures_get_the_configured_robust_kernel(office, world):
    """Huber weighs a residual of ``r > k`` by ``k / r``, Cauchy by ``1 / (1 + (r / k)^2)``;
    without a kernel the loop factors are plain Gaussians (every residual weighs 1)."""
    grid = map_grid_for(office, world)
    k, residual = 1.345, 10.0
    weights = {"huber": k / residual, "cauchy": 1.0 / (1.0 + (residual / k) ** 2)}
    for kernel in ("none", "huber", "cauchy"):
        slam = PoseGraphSlam(grid, world.mapping,
                             pose_graph(loop_robust_kernel=kernel, loop_robust_k=k))
        noise = slam._loop_noise
        if kernel == "none":
            assert not isinstance(noise, gtsam.noiseModel.Robust)
        else:
            assert isinstance(noise, gtsam.noiseModel.Robust)
            assert noise.robust().weight(residual) == pytest.approx(weights[kernel])
            assert noise.robust().weight(0.5 * k) == pytest.approx(
                1.0 if kernel == "huber" else 1.0 / (1.0 + 0.25))


@pytest.mark.slow
def test_slam_figures():
    from rasls.slam_bench import slam_figures

    figures = slam_figures(keyframes=300)
    assert figures["keyframes"] == 300
    assert figures["slam_update_ms"] > 0 and figures["map_redraw_ms"] > 0
