"""The navigator's loop: arrival, replanning around new obstacles, timeout, collision, bad goals."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from conftest import box_room

from rasls.config import ConfigError, LidarConfig, NavigationConfig, RobotConfig, WorldConfig
from rasls.env.simulation import OfficeSimulation
from rasls.mapping.grid import GridGeometry
from rasls.navigation.navigator import NavigationStatus, Navigator
from rasls.scene.model import SceneObject

ROBOT = RobotConfig()
NAV = NavigationConfig()


class FakeBase:
    """A point robot on a known 6 x 4 m grid; ``wall_after_s`` drops a wall across the direct path
    at that time, ``collide_after_s`` reports a collision then."""

    def __init__(self, wall_after_s: float = math.inf, collide_after_s: float = math.inf,
                 wall_rows: slice = slice(20, 70)) -> None:
        self.grid = GridGeometry(0.0, 0.0, 0.05, 80, 120)
        self._blocked = np.zeros(self.grid.shape, dtype=bool)
        self.detections = np.zeros(self.grid.shape, dtype=bool)  # the camera's footprints
        self.margin_only = np.zeros(self.grid.shape, dtype=bool)  # open on the tight costmap
        self.detections_after_s = 0.0  # the footprints count from this time on
        self.pose = np.array([0.5, 2.0, 0.0])
        self.t = 0.0
        self.wall_after_s = wall_after_s
        self.wall_rows = wall_rows  # y = 1.0..3.5 m by default; slice(None) closes the corridor
        self.collide_after_s = collide_after_s

    @property
    def time_s(self) -> float:
        return self.t

    @property
    def pose_estimate(self) -> np.ndarray:
        return self.pose.copy()

    @property
    def true_pose(self) -> np.ndarray:
        return self.pose.copy()

    def blocked(self, use_detections: bool = True, tight: bool = False) -> np.ndarray:
        blocked = self._blocked.copy()
        if not tight:
            blocked |= self.margin_only
        if use_detections and self.t >= self.detections_after_s:
            blocked |= self.detections
        if self.t >= self.wall_after_s:
            blocked[self.wall_rows, 58:62] = True  # x = 2.9..3.1 m
        return blocked

    def tick(self, v: float, w: float) -> bool:
        dt = ROBOT.control_period_s
        self.t += dt
        if self.t >= self.collide_after_s:
            return True
        x, y, yaw = self.pose
        self.pose = np.array([x + v * dt * math.cos(yaw), y + v * dt * math.sin(yaw), yaw + w * dt])
        return False


def test_reaches_a_goal_in_open_space_with_the_expected_time_and_length():
    base = FakeBase()
    result = Navigator(ROBOT, NAV).navigate(base, np.array([5.0, 2.0]))
    assert result.reached
    assert np.linalg.norm(base.pose[:2] - [5.0, 2.0]) <= NAV.goal_tolerance_m
    assert result.path_length_m == pytest.approx(4.5, abs=0.2)
    assert result.duration_s >= 4.3 / ROBOT.max_linear_speed_mps
    assert result.replans == 0
    np.testing.assert_allclose(result.trajectory[0, :2], [0.5, 2.0])


def test_replans_when_a_new_obstacle_blocks_the_path():
    base = FakeBase(wall_after_s=3.0)
    result = Navigator(ROBOT, NAV).navigate(base, np.array([5.0, 2.0]))
    assert result.reached
    assert result.replans >= 1
    # It went around the wall's end at y = 1.0 or y = 3.5, not through it.
    crossing = result.trajectory[np.argmin(np.abs(result.trajectory[:, 0] - 3.0))]
    assert crossing[1] < 1.0 or crossing[1] > 3.5


def test_footprints_that_close_the_only_passage_are_cleared_for_that_navigation():
    base = FakeBase()
    base.detections[:, 58:62] = True  # a footprint across the whole corridor at x = 3 m
    result = Navigator(ROBOT, NAV).navigate(base, np.array([5.0, 2.0]))
    assert result.reached and result.replans == 0
    base = FakeBase()
    base._blocked[:, 58:62] = True  # the same wall seen by the lidar stays closed
    assert Navigator(ROBOT, NAV).navigate(base, np.array([5.0, 2.0])).status == \
        NavigationStatus.UNREACHABLE


def test_footprints_that_close_the_passage_during_the_drive_are_cleared_at_the_replan():
    base = FakeBase()
    base.detections[:, 58:62] = True  # seen across the whole corridor only after 3 s of driving
    base.detections_after_s = 3.0
    result = Navigator(ROBOT, NAV).navigate(base, np.array([5.0, 2.0]))
    assert result.reached and result.replans == 1
    assert np.linalg.norm(base.pose[:2] - [5.0, 2.0]) <= NAV.goal_tolerance_m
    # The same closure mapped by the lidar fails the navigation where the robot stands.
    closed = FakeBase(wall_after_s=3.0, wall_rows=slice(None))
    result = Navigator(ROBOT, NAV).navigate(closed, np.array([5.0, 2.0]))
    assert result.status == NavigationStatus.UNREACHABLE and result.path_length_m > 0.5


def test_a_gap_that_only_the_inflation_margin_closes_is_driven_through_on_the_tight_costmap():
    def walled_in() -> FakeBase:
        base = FakeBase()
        base._blocked[:, 58:62] = True  # a wall across the corridor at x = 3 m ...
        base._blocked[38:42, 58:62] = False  # ... with a gap at y = 1.9..2.1 m that only the
        base.margin_only[38:42, 58:62] = True  # full inflation margin closes
        return base

    base = walled_in()
    result = Navigator(ROBOT, NAV).navigate(base, np.array([5.0, 2.0]))
    # The tight costmap is kept for the rest of the drive: the checks against the map every
    # second would otherwise find the path blocked and fail it.
    assert result.reached and result.replans == 0
    assert result.duration_s > 3 * NAV.replan_period_s
    assert np.linalg.norm(base.pose[:2] - [5.0, 2.0]) <= NAV.goal_tolerance_m
    no_recovery = dataclasses.replace(NAV, recovery_inflation_margin_m=NAV.inflation_margin_m)
    assert Navigator(ROBOT, no_recovery).navigate(walled_in(), np.array([5.0, 2.0])).status == \
        NavigationStatus.UNREACHABLE


@pytest.mark.parametrize("margin_m", [-0.01, NAV.inflation_margin_m + 0.01])
def test_a_recovery_margin_outside_zero_to_the_inflation_margin_is_refused(margin_m):
    with pytest.raises(ConfigError, match="recovery_inflation_margin_m"):
        dataclasses.replace(NAV, recovery_inflation_margin_m=margin_m)


def test_timeout_fails_the_navigation():
    base = FakeBase()
    nav = dataclasses.replace(NAV, timeout_s=2.0)
    result = Navigator(ROBOT, nav).navigate(base, np.array([5.0, 2.0]))
    assert result.status == NavigationStatus.TIMEOUT
    assert result.duration_s == pytest.approx(2.0, abs=ROBOT.control_period_s + 1e-9)


def test_collision_fails_the_navigation():
    base = FakeBase(collide_after_s=1.0)
    result = Navigator(ROBOT, NAV).navigate(base, np.array([5.0, 2.0]))
    assert result.status == NavigationStatus.COLLISION and result.collided


@pytest.mark.parametrize(("goal", "status"), [
    ((7.0, 2.0), NavigationStatus.GOAL_OUTSIDE_MAP),
    ((3.0, 2.0), NavigationStatus.GOAL_IN_OBSTACLE),
])
def test_bad_goals_fail_without_moving(goal, status):
    base = FakeBase(wall_after_s=0.0)
    base._blocked[30:50, 40:80] = True  # a 2 x 1 m block around (3, 2), wider than the snap radius
    result = Navigator(ROBOT, NAV).navigate(base, np.array(goal))
    assert result.status == status
    assert result.path_length_m == 0.0 and result.duration_s == 0.0


def test_camera_footprints_keep_the_robot_out_from_under_a_table():
    """A table seen only by its legs is avoided once the camera has seen its footprint."""
    table = SceneObject("breakfast_table", (2.5, 2.0), (1.2, 1.2, 0.75))
    scene = box_room(5.0, 4.0, objects=(table,), start=(0.8, 2.0, 0.0))
    config = WorldConfig(mapping=dataclasses.replace(WorldConfig().mapping, map_size_m=(5.0, 4.0)),
                         lidar=LidarConfig(max_range_m=6.0))  # the first scan sees the room
    sim = OfficeSimulation(scene, config, np.random.default_rng(0))
    try:
        under = sim.grid.world_to_cell(np.array([2.5, 2.0]))
        assert sim.semantic.bits[under[0], under[1]] == 0  # one frame is not enough evidence
        while sim.time_s < 1.0 / config.camera.rate_hz:  # wait for the second frame
            sim.tick(0.0, 0.0)
        assert sim.semantic.bits[under[0], under[1]] != 0
        assert sim.blocked()[under[0], under[1]]
        # Straight through under the top would be shortest; the lidar alone sees free floor there.
        goal = np.array([4.1, 2.0])  # behind the table
        result = Navigator(config.robot, config.navigation).navigate(sim, goal)
        assert result.reached
        x, y = result.trajectory[:, 0], result.trajectory[:, 1]
        reach = 0.6 + ROBOT.radius_m - 0.05
        assert not ((np.abs(x - 2.5) < reach) & (np.abs(y - 2.0) < reach)).any()
    finally:
        sim.close()


def test_footprints_are_drawn_in_the_slam_frame():
    from rasls.env.simulation import _frame_change

    true_pose, estimate = np.array([1.0, 0.0, 0.0]), np.array([1.0, 1.0, math.pi / 2])
    # A point 1 m ahead of the true robot lies 1 m ahead of the estimated robot on the map.
    np.testing.assert_allclose(_frame_change(true_pose, estimate)(np.array([[2.0, 0.0]])),
                               [[1.0, 2.0]], atol=1e-12)
    same = np.array([[3.0, 4.0]])
    assert _frame_change(true_pose, true_pose.copy())(same) is same
