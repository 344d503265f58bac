"""The navigator's obstacle layer: the last scans' returns block the plan beside the SLAM map."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import box_room, clean_lidar

from rasls.config import ConfigError, NavigationConfig, WorldConfig
from rasls.env.simulation import OfficeSimulation
from rasls.mapping.cells import OCCUPIED
from rasls.mapping.grid import GridGeometry
from rasls.mapping.slam import LidarScan
from rasls.navigation.costmap import inflate_for
from rasls.navigation.obstacle_layer import RecentReturns, scan_returns_robot_xy
from rasls.scene.model import SceneObject


def _one_return_ahead(range_m: float) -> LidarScan:
    return LidarScan(np.array([range_m]), np.array([0.0]), max_range_m=8.0)


def test_only_the_last_scans_are_kept_and_each_follows_its_pose():
    grid = GridGeometry(0.0, 0.0, 0.1, 60, 60)
    layer = RecentReturns(scans=2)
    for pose_index in range(3):  # returns 1, 2 and 3 m ahead of poses 0, 1 and 2
        layer.add(pose_index, _one_return_ahead(1.0 + pose_index))
    trajectory = np.array([[0.5, 0.5, 0.0], [0.5, 1.5, 0.0], [0.5, 2.5, np.pi / 2]])
    cells = {tuple(int(v) for v in c) for c in np.argwhere(layer.cells(trajectory, grid))}
    # Pose 0's scan has dropped out; pose 1 sees (2.5, 1.5), pose 2 (facing +y) sees (0.5, 5.5).
    assert cells == {(15, 25), (55, 5)}
    # The SLAM moves pose 1 by 1 m along y (a loop closure): its return moves with it.
    trajectory[1, 1] += 1.0
    cells = {tuple(int(v) for v in c) for c in np.argwhere(layer.cells(trajectory, grid))}
    assert cells == {(25, 25), (55, 5)}
    layer.reset()
    assert not layer.cells(trajectory, grid).any()


def test_a_layer_of_no_scans_keeps_nothing():
    layer = RecentReturns(scans=0)
    layer.add(0, _one_return_ahead(1.0))
    assert not layer.enabled
    assert not layer.cells(np.zeros((1, 3)), GridGeometry(0.0, 0.0, 0.1, 30, 30)).any()


def test_a_scan_on_a_pose_the_trajectory_lacks_is_refused():
    layer = RecentReturns(scans=1)
    layer.add(3, _one_return_ahead(1.0))
    with pytest.raises(ValueError, match="pose 3, the trajectory has 2"):
        layer.cells(np.zeros((2, 3)), GridGeometry(0.0, 0.0, 0.1, 30, 30))


def test_no_returns_and_invalid_readings_are_left_out_and_the_sensor_offset_applies():
    scan = LidarScan(np.array([1.0, 8.0, np.inf, np.nan]), np.zeros(4), max_range_m=8.0,
                     sensor_offset_xyyaw=np.array([0.1, 0.0, np.pi]))
    np.testing.assert_allclose(scan_returns_robot_xy(scan), [[-0.9, 0.0]], atol=1e-12)


@pytest.mark.parametrize("scans", [-1, 1.5, True])
def test_a_bad_scan_count_is_refused_by_name(scans):
    with pytest.raises(ConfigError, match="obstacle_layer_scans"):
        NavigationConfig(obstacle_layer_scans=scans)


def test_returns_the_map_does_not_hold_occupied_still_block_the_plan():
    """A map that never draws a cell occupied (its threshold is the log-odds ceiling) leaves the
    box in the room open to the planner; the obstacle layer closes it again."""
    box = SceneObject("obstacle", (2.0, 1.5), (0.4, 0.4, 1.0))
    scene = box_room(4.0, 3.0, objects=(box,), start=(0.8, 1.5, 0.0))
    base = WorldConfig(lidar=clean_lidar(max_range_m=6.0))
    mapping = dataclasses.replace(base.mapping, map_size_m=(4.0, 3.0),
                                  occupied_threshold=base.mapping.log_odds_max)
    face = np.array([1.75, 1.5])  # the box's face towards the robot, 0.05 m in front of it
    for scans, blocks in ((0, False), (5, True)):
        config = dataclasses.replace(
            base, mapping=mapping,
            navigation=dataclasses.replace(base.navigation, obstacle_layer_scans=scans))
        sim = OfficeSimulation(scene, config, np.random.default_rng(0))
        try:
            assert not (sim.belief() == OCCUPIED).any()
            row, col = sim.grid.world_to_cell(face)
            assert sim.blocked(use_detections=False)[row, col] == blocks
            # Exactly the map's costmap plus the inflated cells of the scan's returns.
            expected = inflate_for(sim.belief(), sim.grid, config.robot, config.navigation,
                                   extra_obstacles=sim.recent_returns.cells(
                                       sim.slam.trajectory, sim.grid))
            np.testing.assert_array_equal(sim.blocked(use_detections=False), expected)
        finally:
            sim.close()
