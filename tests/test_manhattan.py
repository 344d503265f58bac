"""Wall axes from a scan (:mod:`rasls.mapping.manhattan`) on synthetic rooms, worked examples of
the heading they give, and the pose graph's heading factors on a recorded tour."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rasls.config import ConfigError, SlamConfig, WorldConfig, from_mapping
from rasls.env.simulation import map_grid_for
from rasls.mapping.manhattan import (
    axes_direction,
    heading_from_axes,
    projection_sharpness,
    wall_axes,
    wrap_quarter,
)
from rasls.mapping.pose_graph import PoseGraphSlam
from rasls.mapping.slam import wrap_angle
from rasls.scene.embedded import load_embedded
from rasls.sim.tour import LONG_TOUR_VAL_00, record_tour, run_slam, tour_poses

SEARCH = {"bin_m": 0.01, "blur_m": 0.01, "step_rad": math.radians(0.2), "min_points": 40}
"""The defaults of ``SlamConfig``'s ``manhattan_*`` search."""


def rotate(points_xy: np.ndarray, angle_rad: float) -> np.ndarray:
    """``points_xy`` ``[n, 2]`` turned by ``angle_rad`` about the origin."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return points_xy @ np.array([[c, s], [-s, c]])


def room_scan(width_m: float, depth_m: float, spacing_m: float) -> np.ndarray:
    """End points every ``spacing_m`` on the four walls of a ``width_m`` x ``depth_m`` room
    centred on the origin, walls along x and y."""
    hx, hy = width_m / 2, depth_m / 2
    along_x = np.arange(-hx, hx, spacing_m)
    along_y = np.arange(-hy, hy, spacing_m)
    return np.concatenate([
        np.column_stack([along_x, np.full_like(along_x, -hy)]),
        np.column_stack([along_x, np.full_like(along_x, hy)]),
        np.column_stack([np.full_like(along_y, -hx), along_y]),
        np.column_stack([np.full_like(along_y, hx), along_y])])


@settings(max_examples=25, deadline=None)
@given(yaw_deg=st.floats(-44.0, 44.0), width=st.floats(3.0, 7.0), depth=st.floats(3.0, 7.0),
       seed=st.integers(0, 2**16))
def test_wall_axes_recover_a_rooms_turn_under_noise_and_clutter(yaw_deg, width, depth, seed):
    """A room turned by ``yaw_deg``, its walls seen with 1 cm range noise and a fifth as many
    clutter points scattered inside: the axes come out within 0.3 degrees of the turn."""
    rng = np.random.default_rng(seed)
    walls = room_scan(width, depth, 0.03)
    walls = walls + rng.normal(0.0, 0.01, walls.shape)
    clutter = rng.uniform(-1.0, 1.0, (len(walls) // 5, 2)) * np.array([width, depth]) / 2.5
    points = rotate(np.concatenate([walls, clutter]), math.radians(yaw_deg))
    axes = wall_axes(points, **SEARCH)
    assert axes is not None and axes.contrast > 2.0
    error = float(wrap_quarter(axes.angle_rad - math.radians(yaw_deg)))
    assert abs(math.degrees(error)) < 0.3


def test_wall_axes_searched_near_the_prediction_only():
    points = rotate(room_scan(4.0, 5.0, 0.03), math.radians(12.0))
    near = wall_axes(points, **SEARCH, around_rad=math.radians(11.0),
                     within_rad=math.radians(2.0))
    assert near is not None and math.degrees(near.angle_rad) == pytest.approx(12.0, abs=0.05)
    # 12 degrees lies outside 5 +- 2: the sharpest direction of that search is on its edge.
    assert wall_axes(points, **SEARCH, around_rad=math.radians(5.0),
                     within_rad=math.radians(2.0)) is None


def test_wall_axes_need_points_and_a_preferred_direction():
    assert wall_axes(room_scan(4.0, 4.0, 1.0), **SEARCH) is None  # 16 points, fewer than 40
    circle = np.column_stack([np.cos(np.linspace(0, 2 * math.pi, 400, endpoint=False)),
                              np.sin(np.linspace(0, 2 * math.pi, 400, endpoint=False))]) * 2.0
    axes = wall_axes(circle, **SEARCH)
    assert axes is None or axes.contrast < 1.2  # a round room has no axes to show
    with_nans = np.vstack([room_scan(4.0, 5.0, 0.03), np.full((50, 2), np.nan)])
    assert wall_axes(with_nans, **SEARCH) is not None


def test_projection_sharpness_counts_squares_of_the_histogram():
    """Three points 0.5 m apart on a line along x, bins of 0.1 m, no blur: projected on x they
    fill three bins of one point each (1 + 1 + 1), on y one bin of three (9). Turned a quarter,
    the two projections swap and the sum is the same."""
    points = np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]])
    score = projection_sharpness(points, np.array([0.0, math.pi / 2]), 0.1, 0)
    assert score == pytest.approx([12.0, 12.0])


def test_heading_from_axes_worked_examples():
    """Office axes at 0 in the map frame. Axes seen at -10 degrees in the scan: the robot heads
    10 degrees modulo a quarter turn; the one of 10, 100, 190, 280 nearest the prediction."""
    for near_deg, expected_deg in ((12.0, 10.0), (95.0, 100.0), (-100.0, -80.0),
                                   (175.0, 190.0)):
        yaw = heading_from_axes(0.0, math.radians(-10.0), math.radians(near_deg))
        assert math.degrees(yaw) == pytest.approx(expected_deg)
    # Axes at 30 degrees in the map frame, seen at 5 in a scan taken at 25 (or 115).
    assert math.degrees(axes_direction(math.radians(25.0), math.radians(5.0))) == \
        pytest.approx(30.0)
    assert math.degrees(axes_direction(math.radians(115.0), math.radians(5.0))) == \
        pytest.approx(30.0)
    assert math.degrees(float(wrap_quarter(math.radians(45.0)))) == pytest.approx(-45.0)


@pytest.mark.parametrize(("values", "message"), [
    ({"slam": {"manhattan_sigma_yaw_rad": 0.0}}, r"^slam\.manhattan_sigma_yaw_rad = 0\.0"),
    ({"slam": {"manhattan_min_contrast": 0.5}}, r"^slam\.manhattan_min_contrast = 0\.5: must "
                                                r"be at least 1"),
    ({"slam": {"manhattan_heading": "often"}}, r"^slam\.manhattan_heading = 'often': must be "
                                              r"true or false"),
    ({"slam": {"manhattan_blur_m": -0.01}}, r"^slam\.manhattan_blur_m = -0\.01"),
])
def test_manhattan_config_errors_name_the_field(values, message):
    with pytest.raises(ConfigError, match=message):
        from_mapping(WorldConfig, values)


def test_heading_factors_keep_the_heading_from_drifting():
    """The long tour of the first validation office (axis-aligned walls; the map frame is the
    world's) under the realistic profile, loop closures off so that nothing else mends the
    heading: with wall-axes factors the keyframe headings err by less than half as much at
    worst, and the office's axes come out along the world's."""
    office = load_embedded("val")[0]
    world = WorldConfig()
    tour = record_tour(office, tour_poses(office, LONG_TOUR_VAL_00, world), world,
                       np.random.default_rng(0))
    grid = map_grid_for(office, world)
    worst = {}
    for manhattan in (False, True):
        slam = PoseGraphSlam(grid, world.mapping, SlamConfig(
            backend="pose_graph", loop_closure=False, manhattan_heading=manhattan))
        run_slam(slam, tour, world.odometry, np.random.default_rng(3))
        errors = wrap_angle(slam.keyframe_poses[:, 2] - slam.keyframe_truth[:, 2])
        worst[manhattan] = float(np.abs(errors).max())
        if manhattan:
            assert slam.office_axes_rad is not None
            assert abs(math.degrees(slam.office_axes_rad)) < 0.3
            assert slam.stats.heading_factors >= 0.8 * (slam.keyframe_count - 1)
        else:
            assert slam.office_axes_rad is None and slam.stats.heading_factors == 0
    assert worst[True] < 0.5 * worst[False]
