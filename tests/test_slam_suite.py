"""The SLAM suite and what it measures: per-keyframe truth, the loop-closure audit, semantic
redraws after the SLAM corrects past poses, and the suite's figures on a tiny office."""

from __future__ import annotations

import math
from dataclasses import replace as dataclasses_replace

import numpy as np
import pytest

from rasls.config import EpisodeConfig, SlamConfig, WorldConfig
from rasls.env.simulation import OfficeSimulation, map_grid_for
from rasls.mapping.footprint_history import FootprintHistory
from rasls.mapping.grid import GridGeometry
from rasls.mapping.loop_audit import (
    FALSE_CLOSURE_M,
    false_closure_count,
    loop_closure_errors,
)
from rasls.mapping.pose_graph import PoseGraphSlam
from rasls.mapping.semantic import SemanticLayer
from rasls.mapping.slam import OracleSlam
from rasls.scene.embedded import load_embedded
from rasls.scene.procedural import LAYOUT_NAMES, layout_office
from rasls.sim.tour import LONG_TOUR_VAL_00, record_tour, run_slam, tour_poses
from rasls.slam_suite import SUITE_OFFICES, explore_office, slam_suite_figures, suite_offices


@pytest.fixture(scope="module")
def office():
    return load_embedded("val")[0]


# ------------------------------------------------------------------ loop-closure audit
def test_keyframe_truth_and_closure_audit_on_a_long_tour(office):
    world = WorldConfig()
    tour = record_tour(office, tour_poses(office, LONG_TOUR_VAL_00, world), world,
                       np.random.default_rng(0))
    slam = PoseGraphSlam(map_grid_for(office, world), world.mapping,
                         SlamConfig(backend="pose_graph"))
    run_slam(slam, tour, world.odometry, np.random.default_rng(0))
    truth = slam.keyframe_truth
    assert truth.shape == (slam.keyframe_count, 3) and np.isfinite(truth).all()
    # Each keyframe's truth is one of the tour's poses, the first one the start.
    np.testing.assert_allclose(truth[0], tour.poses[0])
    assert all(np.min(np.linalg.norm(tour.poses - row, axis=1)) < 1e-9 for row in truth)
    errors = loop_closure_errors(slam.loop_closures, slam.loop_closure_measurements, truth)
    assert len(errors) == slam.stats.loop_closures >= 1
    assert false_closure_count(errors) == 0 and errors[:, 0].max() < 0.1
    # A closure measured 0.4 m off the truth is counted as false.
    corrupted = slam.loop_closure_measurements
    corrupted[0, 0] += FALSE_CLOSURE_M + 0.1
    assert false_closure_count(loop_closure_errors(slam.loop_closures, corrupted, truth)) == 1
    # ...and so is one turned 11 degrees.
    turned = slam.loop_closure_measurements
    turned[-1, 2] += math.radians(11.0)
    assert false_closure_count(loop_closure_errors(slam.loop_closures, turned, truth)) == 1


def test_unknown_truth_is_not_counted():
    truth = np.array([[0.0, 0.0, 0.0], [np.nan, np.nan, np.nan]])
    errors = loop_closure_errors([(0, 1)], np.array([[5.0, 0.0, 0.0]]), truth)
    assert np.isnan(errors).all() and false_closure_count(errors) == 0
    with pytest.raises(ValueError, match="pairs"):
        loop_closure_errors([(0, 1)], np.zeros((2, 3)), truth)


# ------------------------------------------------------------------ semantic redraws
def test_footprint_history_redraw_reproduces_then_moves_the_layer():
    grid = GridGeometry(0.0, 0.0, 0.05, 120, 120)
    rng = np.random.default_rng(0)
    trajectory = np.column_stack([rng.uniform(2.0, 3.0, (30, 2)), rng.uniform(-3, 3, 30)])
    direct = SemanticLayer(grid, num_classes=6, min_observations=2)
    history = FootprintHistory()
    for _ in range(60):
        index, cls = int(rng.integers(30)), int(rng.integers(6))
        corner = rng.uniform(0.3, 1.5, 2)
        polygon = corner + np.array([[0.0, 0.0], [0.4, 0.0], [0.4, 0.3], [0.0, 0.3]])
        history.add(index, cls, polygon)
        pose = trajectory[index]
        c, s = math.cos(pose[2]), math.sin(pose[2])
        direct.add_footprint(cls, polygon @ np.array([[c, s], [-s, c]]) + pose[:2])
    layer = SemanticLayer(grid, num_classes=6, min_observations=2)
    history.redraw(layer, trajectory)
    np.testing.assert_array_equal(layer.bits, direct.bits)
    assert layer.bits.any()
    # Every pose moved 0.5 m (10 cells) along x: the whole layer moves with them.
    shifted = trajectory + np.array([0.5, 0.0, 0.0])
    history.redraw(layer, shifted)
    np.testing.assert_array_equal(layer.bits[:, 10:], direct.bits[:, :-10])
    assert not layer.bits[:, :10].any()
    with pytest.raises(ValueError, match="trajectory"):
        history.redraw(layer, trajectory[:5])


class _ShiftingSlam(OracleSlam):
    """The oracle, until :meth:`shift`: then the next update moves every past pose (and all
    later ones) by ``offset`` and counts a redraw, as a loop closure would."""

    offset = np.array([0.5, 0.0, 0.0])

    def __init__(self, grid: GridGeometry) -> None:
        super().__init__(grid)
        self._pending = False
        self._applied = np.zeros(3)

    def shift(self) -> None:
        self._pending = True

    def update(self, odometry_delta, scan=None, *, true_pose=None):
        if self._pending:
            self._pending = False
            self._applied = self.offset.copy()
            self._trajectory = [pose + self.offset for pose in self._trajectory]
            self._map_revision += 1
        return self._record(np.asarray(true_pose) + self._applied, scan)


def test_semantic_layer_is_redrawn_when_the_slam_moves_past_poses(office):
    config = WorldConfig()
    grid = map_grid_for(office, config)
    slam = _ShiftingSlam(grid)
    sim = OfficeSimulation(office, config, np.random.default_rng(0), slam=slam)
    try:
        for _ in range(200):  # turn on the spot until furniture has been seen
            sim.tick(0.0, 0.5)
            if sim.semantic.bits.any() and len(sim.footprints) >= 3:
                break
        before = sim.semantic.bits.copy()
        assert before.any() and len(sim.footprints) >= 3
        slam.shift()
        sim.tick(0.0, 0.0)
        after = sim.semantic.bits
        cells = round(float(slam.offset[0]) / grid.resolution_m)
        moved = np.zeros_like(before)
        moved[:, cells:] = before[:, :-cells]
        # Every earlier footprint now lies where the shifted poses put it...
        assert np.all(after[moved > 0] & moved[moved > 0] == moved[moved > 0])
        # ...and none is left where the old poses had put it.
        left_behind = (before > 0) & (moved == 0)
        assert left_behind.any() and not after[left_behind].any()
    finally:
        sim.close()


# ------------------------------------------------------------------ the suite
def test_suite_offices_cover_every_layout_up_to_16_m():
    assert len(SUITE_OFFICES) >= 12
    assert {office.layout for office in SUITE_OFFICES} == set(LAYOUT_NAMES)
    assert max(office.side_m[1] for office in SUITE_OFFICES) == 16.0
    first, again = suite_offices(2), suite_offices(2)
    assert [s.name for s in first] == [s.name for s in again]
    assert first[0].walls == again[0].walls  # seeded: the same office every time
    with pytest.raises(ValueError, match="suite"):
        suite_offices(len(SUITE_OFFICES) + 1)


def _tiny_office():
    return layout_office(np.random.SeedSequence(3), "crowded", (6.0, 6.0), (0.3, 0.3), "tiny")


def test_suite_figures_on_a_tiny_office():
    config = WorldConfig(episode=EpisodeConfig(max_decision_steps=3))
    figures = slam_suite_figures(config=config, scenes=[_tiny_office()])
    for key in ("ate_median_m", "ate_max_m", "map_accuracy_min", "loop_closures",
                "false_loop_closures", "decision_step_ratio"):
        assert key in figures
    (row,) = figures["offices"]
    assert row["steps"] <= 3 and row["oracle_ate_m"] == 0.0
    assert figures["ate_max_m"] == row["ate_m"] < 0.1
    assert figures["false_loop_closures"] == 0
    assert 0.9 < figures["map_accuracy_min"] <= 1.0
    assert figures["decision_step_ratio"] > 0
    assert row["crashed"] is row["oracle_crashed"] is False  # the budget ended both
    assert figures["crashes"] == figures["oracle_crashes"] == 0
    # Where each map is wrong accounts for all of its inaccuracy.
    for prefix in ("", "oracle_"):
        assert sum(row[f"{prefix}map_errors"].values()) == pytest.approx(
            1.0 - row[f"{prefix}map_accuracy"])


def test_the_suite_counts_the_crashes_of_each_back_end(monkeypatch):
    from rasls import slam_suite

    def fake_exploration(scene, world, seed):  # the oracle crashes in the first office only
        crashed = world.slam.backend == "oracle" and scene.name == "first"
        return {"steps": 4, "step_s": 1.0, "sim_s": 10.0, "coverage": 0.4 if crashed else 0.96,
                "crashed": crashed, "ate_m": 0.0, "map_accuracy": 0.98, "map_errors": {},
                "loop_closures": 0, "false_loop_closures": 0}

    monkeypatch.setattr(slam_suite, "explore_office", fake_exploration)
    scenes = [dataclasses_replace(_tiny_office(), name=name) for name in ("first", "second")]
    figures = slam_suite_figures(scenes=scenes)
    assert (figures["crashes"], figures["oracle_crashes"]) == (0, 1)
    assert [row["oracle_crashed"] for row in figures["offices"]] == [True, False]


def test_the_suite_explores_the_corridor_maps_when_asked(monkeypatch, capsys):
    import json

    from rasls import bench

    explored = []

    def fake_suite(offices, seed, config, scenes=None):  # the bench's call, without exploring
        explored.extend(scene.name for scene in scenes)
        return {"ate_median_m": 0.0}

    monkeypatch.setattr(bench, "slam_suite_figures", fake_suite)
    assert bench.main(["slam_suite=true", "slam_suite_scenes=maps", "environment=false",
                       "training=false", "slam=false", "collector=false"]) == 0
    assert len(explored) == 6 and "ring_rooms" in explored
    assert json.loads(capsys.readouterr().out)["slam_suite"] == {"ate_median_m": 0.0}


@pytest.mark.slow
def test_explore_a_large_suite_office_within_the_targets():
    scene = suite_offices(1)[0]
    figures = explore_office(scene, WorldConfig(slam=SlamConfig(backend="pose_graph")))
    assert figures["false_loop_closures"] == 0 and figures["loop_closures"] >= 1
    assert figures["ate_m"] < 0.15 and figures["map_accuracy"] > 0.95


# ------------------------------------------------------------------ match covariances
@pytest.mark.parametrize("yaw", [0.0, math.pi / 2])
def test_loop_noise_is_long_along_a_corridor(office, yaw):
    """A match pinned in map x only (a corridor along y) gets the loop sigma across the corridor
    and ``match_covariance_max_ratio`` times it along, in the matched pose's frame."""
    from rasls.mapping.scan_matching import MatchResult

    world = WorldConfig()
    cfg = SlamConfig(backend="pose_graph", match_covariance=True)
    slam = PoseGraphSlam(map_grid_for(office, world), world.mapping, cfg)
    result = MatchResult(np.array([1.0, 2.0, yaw]), 0.9, 0.9, 100, np.zeros(3),
                         curvature_xy=np.diag([1e4, 1e-3]))
    covariance = slam._shaped_noise(result, 0.04, 0.02).covariance()
    along = (cfg.match_covariance_max_ratio * 0.04) ** 2
    expected = np.diag([0.04**2, along]) if yaw == 0.0 else np.diag([along, 0.04**2])
    np.testing.assert_allclose(covariance[:2, :2], expected, atol=1e-9)
    assert covariance[2, 2] == pytest.approx(0.02**2)
    # Pinned equally in both directions: isotropic.
    round_result = dataclasses_replace(result, curvature_xy=np.diag([5e3, 5e3]))
    np.testing.assert_allclose(slam._shaped_noise(round_result, 0.04, 0.02).covariance()[:2, :2],
                               np.diag([0.04**2, 0.04**2]), atol=1e-9)
