"""Nearest-frontier planner: the explore_lite cost, minimum size, blacklist; unknown slivers."""

from __future__ import annotations

import numpy as np
import pytest

from rasls.baselines.frontier import FrontierConfig, NearestFrontierPlanner
from rasls.config import ConfigError, NavigationConfig
from rasls.mapping import FREE, OCCUPIED, UNKNOWN, GridGeometry
from rasls.navigation.costmap import fill_unknown_gaps, inflate

GRID = GridGeometry(0.0, 0.0, 0.05, 60, 200)  # 10 m x 3 m corridor
NO_SEMANTICS = np.zeros(GRID.shape, dtype=np.uint8)


def corridor(left_gap_rows: slice, right_gap_rows: slice) -> np.ndarray:
    """A walled corridor, known free inside, with unknown openings in its west and east walls."""
    belief = np.full(GRID.shape, FREE, dtype=np.uint8)
    belief[[0, -1], :] = OCCUPIED
    belief[:, [0, -1]] = OCCUPIED
    belief[left_gap_rows, 0] = UNKNOWN
    belief[right_gap_rows, -1] = UNKNOWN
    return belief


def test_cost_trades_distance_against_size():
    # Robot at x = 3 m: the west opening (12 cells) is 2.9 m away, the east one (40 cells) 6.9 m.
    belief = corridor(slice(20, 32), slice(10, 50))
    pose = np.array([3.0, 1.5, 0.0])
    near = NearestFrontierPlanner(GRID).choose_goal(belief, NO_SEMANTICS, pose)
    assert near[0] < 1.0  # cost west 3 * 2.9 - 0.6 = 8.1 beats east 3 * 6.9 - 2.0 = 18.7
    greedy_for_size = NearestFrontierPlanner(
        GRID, FrontierConfig(distance_weight=0.1, size_weight=1.0))
    far = greedy_for_size.choose_goal(belief, NO_SEMANTICS, pose)
    assert far[0] > 9.0  # west 0.29 - 0.6 = -0.31 loses to east 0.69 - 2.0 = -1.31


def test_frontiers_below_the_minimum_size_are_ignored():
    belief = corridor(slice(20, 24), slice(10, 50))  # the west opening has 4 cells
    pose = np.array([3.0, 1.5, 0.0])
    goal = NearestFrontierPlanner(GRID).choose_goal(belief, NO_SEMANTICS, pose)
    assert goal[0] > 9.0


def test_goal_without_progress_is_blacklisted():
    belief = corridor(slice(20, 32), slice(10, 50))
    pose = np.array([3.0, 1.5, 0.0])
    planner = NearestFrontierPlanner(GRID)
    first = planner.choose_goal(belief, NO_SEMANTICS, pose)
    assert first[0] < 1.0
    # The next call sees the same map: no area gained, so the west goal is blacklisted.
    second = planner.choose_goal(belief, NO_SEMANTICS, pose)
    assert second[0] > 9.0 and len(planner.blacklist) == 1
    planner.reset()
    assert planner.choose_goal(belief, NO_SEMANTICS, pose)[0] < 1.0


def test_no_reachable_frontier_gives_none():
    belief = corridor(slice(0, 0), slice(0, 0))
    assert NearestFrontierPlanner(GRID).choose_goal(belief, NO_SEMANTICS,
                                                    np.array([3.0, 1.5, 0.0])) is None


def test_a_frontier_behind_a_gap_that_only_the_margin_closes_is_judged_on_the_tight_costmap():
    # The only opening is east; a partition at x = 5 m leaves a 0.5 m gap (rows 25..34), wider
    # than the robot (0.44 m) but closed by its radius plus the 0.05 m margin.
    belief = corridor(slice(0, 0), slice(10, 50))
    belief[1:25, 100] = OCCUPIED
    belief[35:-1, 100] = OCCUPIED
    full, tight = (inflate(belief, GRID, 0.22, margin) for margin in (0.05, 0.0))
    assert full[25:35, 100].all() and not tight[25:35, 100].all()
    pose = np.array([3.0, 1.5, 0.0])
    goal = NearestFrontierPlanner(GRID).choose_goal(belief, NO_SEMANTICS, pose)
    assert goal is not None and goal[0] > 9.0
    no_recovery = NavigationConfig(recovery_inflation_margin_m=0.05)
    assert NearestFrontierPlanner(GRID, navigation=no_recovery).choose_goal(
        belief, NO_SEMANTICS, pose) is None


def test_bad_frontier_config_is_refused():
    with pytest.raises(ConfigError, match="min_frontier_cells"):
        FrontierConfig(min_frontier_cells=0)
    with pytest.raises(ConfigError, match="distance_weight"):
        FrontierConfig(distance_weight=-1.0)


def test_unknown_slivers_inside_free_space_do_not_block_planning():
    belief = corridor(slice(0, 0), slice(0, 0))
    belief[1:-1, 100] = UNKNOWN  # a one-cell line across the corridor, as between two beams
    strict = inflate(belief, GRID, 0.22, 0.05, unknown_gap_cells=0)
    lenient = inflate(belief, GRID, 0.22, 0.05, unknown_gap_cells=1)
    assert strict[30, 100] and not lenient[30, 100]
    assert (fill_unknown_gaps(belief, 1)[1:-1, 100] == FREE).all()
    # A genuine unknown region (wider than the gap) stays blocked, and walls stay walls.
    belief[1:-1, 150:] = UNKNOWN
    filled = fill_unknown_gaps(belief, 1)
    assert (filled[1:-1, 152:] == UNKNOWN).all()
    assert (filled == OCCUPIED).sum() == (belief == OCCUPIED).sum()
    assert NavigationConfig().unknown_gap_cells == 1
