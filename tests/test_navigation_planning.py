"""Costmap inflation, A* planning and the pure-pursuit follower."""

from __future__ import annotations

import dataclasses
import itertools
import math

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rasls.config import NavigationConfig, RobotConfig
from rasls.mapping import FREE, OCCUPIED, UNKNOWN, GridGeometry
from rasls.navigation import (
    PathFollower,
    clearance_m,
    distance_to_mask_m,
    inflate,
    inflate_for,
    plan_path,
)

# ---------------------------------------------------------------- helpers


def sample_polyline(path: np.ndarray, step: float) -> np.ndarray:
    """Points along a polyline, offset from the vertices (so exact cell corners are avoided)."""
    pts = []
    for a, b in itertools.pairwise(path):
        n = max(1, math.ceil(np.linalg.norm(b - a) / step))
        t = (np.arange(n) + 0.37) / n
        pts.append(a + t[:, None] * (b - a))
    return np.concatenate(pts) if pts else path.copy()


def crosses_blocked(path: np.ndarray, blocked: np.ndarray, grid: GridGeometry) -> bool:
    pts = sample_polyline(path, grid.resolution_m / 20)
    rc = grid.world_to_cell(pts)
    inside = grid.contains_cell(rc)
    return (not inside.all()) or bool(blocked[rc[:, 0], rc[:, 1]].any())


def dist_to_polyline(points: np.ndarray, path: np.ndarray) -> np.ndarray:
    a, b = path[:-1], path[1:]
    ab = b - a
    t = np.clip(((points[:, None, :] - a) * ab).sum(-1) / (ab * ab).sum(-1), 0.0, 1.0)
    proj = a + t[..., None] * ab
    return np.linalg.norm(points[:, None, :] - proj, axis=-1).min(axis=1)


def free_belief(shape: tuple[int, int]) -> np.ndarray:
    return np.full(shape, FREE, dtype=np.uint8)


# ---------------------------------------------------------------- costmap


def test_inflate_single_cell_by_an_exact_disc() -> None:
    grid = GridGeometry(0.0, 0.0, 0.1, 11, 11)
    b = free_belief(grid.shape)
    b[5, 5] = OCCUPIED
    blocked = inflate(b, grid, robot_radius_m=0.15, margin_m=0.05)  # 2 cells
    di, dj = np.nonzero(blocked)
    offsets = sorted(zip((di - 5).tolist(), (dj - 5).tolist(), strict=True))
    expected = sorted((i, j) for i in range(-2, 3) for j in range(-2, 3) if i * i + j * j <= 4)
    assert offsets == expected and len(expected) == 13


def test_unknown_is_blocked_but_not_inflated_unless_free() -> None:
    grid = GridGeometry(0.0, 0.0, 0.1, 6, 6)
    b = free_belief(grid.shape)
    b[0, 0] = UNKNOWN
    blocked = inflate(b, grid, 0.2, 0.0)
    assert np.argwhere(blocked).tolist() == [[0, 0]]
    assert not inflate(b, grid, 0.2, 0.0, unknown_is_free=True).any()


def test_extra_obstacles_are_inflated_too() -> None:
    grid = GridGeometry(0.0, 0.0, 0.1, 7, 7)
    extra = np.zeros(grid.shape, dtype=bool)
    extra[3, 3] = True
    blocked = inflate(free_belief(grid.shape), grid, 0.1, 0.0, extra_obstacles=extra)
    assert np.argwhere(blocked).tolist() == [[2, 3], [3, 2], [3, 3], [3, 4], [4, 3]]
    with pytest.raises(ValueError, match="extra_obstacles"):
        inflate(free_belief(grid.shape), grid, 0.1, 0.0, extra_obstacles=np.zeros((2, 2), bool))


def test_inflate_for_reads_the_configs() -> None:
    grid = GridGeometry(0.0, 0.0, 0.05, 30, 30)
    b = free_belief(grid.shape)
    b[15, 15] = OCCUPIED
    b[0, 0] = UNKNOWN
    robot, nav = RobotConfig(radius_m=0.1), NavigationConfig(inflation_margin_m=0.05)
    blocked = inflate_for(b, grid, robot, nav)
    np.testing.assert_array_equal(blocked, inflate(b, grid, 0.1, 0.05))
    assert blocked[15, 18] and not blocked[15, 19]  # 3 cells = 0.15 m
    assert not inflate_for(b, grid, robot, NavigationConfig(unknown_is_free=True))[0, 0]


@settings(max_examples=80, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), radius=st.floats(0.0, 0.4))
def test_property_inflation_equals_the_brute_force_disc(seed: int, radius: float) -> None:
    rng = np.random.default_rng(seed)
    grid = GridGeometry(0.0, 0.0, 0.05, 16, 13)
    b = rng.choice(np.array([FREE, OCCUPIED, UNKNOWN], dtype=np.uint8), size=grid.shape,
                   p=[0.85, 0.05, 0.1])
    blocked = inflate(b, grid, radius, 0.0, unknown_is_free=True)
    occ = np.argwhere(b == OCCUPIED)
    rr, cc = np.mgrid[0:grid.height_cells, 0:grid.width_cells]
    expected = np.zeros(grid.shape, dtype=bool)
    for r, c in occ:
        expected |= ((rr - r) ** 2 + (cc - c) ** 2) * 0.05**2 <= radius**2 + 1e-9
    np.testing.assert_array_equal(blocked, expected)


def test_clearance_worked_example() -> None:
    grid = GridGeometry(0.0, 0.0, 0.1, 10, 10)
    b = free_belief(grid.shape)
    b[5, 5] = OCCUPIED
    clear = clearance_m(b, grid)
    assert clear[5, 5] == 0.0
    assert clear[5, 8] == pytest.approx(0.3, abs=1e-5)
    assert clear[9, 8] == pytest.approx(0.5, abs=1e-5)  # 3-4-5
    assert np.isinf(clearance_m(free_belief(grid.shape), grid)).all()
    b[0, 0] = UNKNOWN
    assert clearance_m(b, grid, unknown_is_obstacle=True)[0, 1] == pytest.approx(0.1, abs=1e-5)


# ---------------------------------------------------------------- planner


def test_open_space_gives_the_straight_segment() -> None:
    grid = GridGeometry(0.0, 0.0, 0.1, 20, 20)
    blocked = np.zeros(grid.shape, dtype=bool)
    start, goal = np.array([0.25, 0.35]), np.array([1.65, 1.05])
    res = plan_path(blocked, grid, start, goal, 0.3)
    assert res.ok and res.reason == "ok"
    np.testing.assert_allclose(res.path_xy, [start, goal])
    assert res.length_m == pytest.approx(math.hypot(1.4, 0.7))
    assert not res.start_snapped and not res.goal_snapped


def test_start_and_goal_in_one_cell() -> None:
    grid = GridGeometry(0.0, 0.0, 0.1, 5, 5)
    res = plan_path(np.zeros(grid.shape, bool), grid, np.array([0.21, 0.22]),
                    np.array([0.28, 0.27]), 0.3)
    assert res.ok
    np.testing.assert_allclose(res.path_xy, [[0.21, 0.22], [0.28, 0.27]])


def test_path_goes_through_the_gap_without_crossing_the_wall() -> None:
    grid = GridGeometry(0.0, 0.0, 0.1, 20, 20)
    blocked = np.zeros(grid.shape, dtype=bool)
    blocked[:15, 10] = True  # wall x in [1.0, 1.1), gap above y = 1.5
    for simplify in (True, False):
        res = plan_path(blocked, grid, np.array([0.5, 0.5]), np.array([1.5, 0.5]), 0.3,
                        simplify=simplify)
        assert res.ok
        assert res.path_xy[:, 1].max() > 1.5
        assert not crosses_blocked(res.path_xy, blocked, grid)
        seg = np.linalg.norm(np.diff(res.path_xy, axis=0), axis=1)
        assert res.length_m == pytest.approx(seg.sum())
    # The geometric shortest path around the wall tip is 2 * hypot(0.5, 1.0) = 2.24 m.
    short = plan_path(blocked, grid, np.array([0.5, 0.5]), np.array([1.5, 0.5]), 0.3)
    assert 2.2 < short.length_m < 2.5


def test_failures_outside_the_map() -> None:
    grid = GridGeometry(0.0, 0.0, 0.1, 10, 10)
    blocked = np.zeros(grid.shape, dtype=bool)
    res = plan_path(blocked, grid, np.array([0.5, 0.5]), np.array([-0.1, 0.5]), 0.3)
    assert (res.ok, res.reason) == (False, "goal_outside_map")
    assert res.path_xy.shape == (0, 2) and math.isinf(res.length_m)
    res = plan_path(blocked, grid, np.array([0.5, 1.2]), np.array([0.5, 0.5]), 0.3)
    assert (res.ok, res.reason) == (False, "start_outside_map")


def test_blocked_goal_snaps_within_the_radius_or_fails() -> None:
    grid = GridGeometry(0.0, 0.0, 0.1, 20, 20)
    blocked = np.zeros(grid.shape, dtype=bool)
    blocked[5:10, 5:10] = True  # x, y in [0.5, 1.0)
    start, goal = np.array([0.15, 0.15]), np.array([0.72, 0.75])
    res = plan_path(blocked, grid, start, goal, 0.3)
    assert res.ok and res.goal_snapped
    np.testing.assert_allclose(res.goal_xy, [0.45, 0.75])  # 0.27 m away, column 4
    np.testing.assert_allclose(res.path_xy[-1], [0.45, 0.75])
    assert not crosses_blocked(res.path_xy, blocked, grid)
    res = plan_path(blocked, grid, start, goal, 0.2)
    assert (res.ok, res.reason) == (False, "goal_in_obstacle")


def test_goal_snaps_to_the_side_the_start_can_reach() -> None:
    grid = GridGeometry(0.0, 0.0, 0.1, 20, 20)
    blocked = np.zeros(grid.shape, dtype=bool)
    blocked[:, 9:12] = True  # a thick wall with no door
    start, goal = np.array([0.35, 1.05]), np.array([1.18, 1.05])  # goal near the far side
    res = plan_path(blocked, grid, start, goal, 0.4)
    assert res.ok and res.goal_snapped
    np.testing.assert_allclose(res.goal_xy, [0.85, 1.05])  # column 8, not the nearer column 12
    res = plan_path(blocked, grid, start, goal, 0.2)  # only the far side is within reach
    assert (res.ok, res.reason) == (False, "unreachable")


def test_enclosed_goal_is_unreachable() -> None:
    grid = GridGeometry(0.0, 0.0, 0.1, 20, 20)
    blocked = np.zeros(grid.shape, dtype=bool)
    blocked[10:16, 10:16] = True
    blocked[11:15, 11:15] = False  # a closed box with free space inside
    res = plan_path(blocked, grid, np.array([0.2, 0.2]), np.array([1.25, 1.25]), 0.3)
    assert (res.ok, res.reason) == (False, "unreachable")


def test_blocked_start_snaps_out_of_the_inflated_zone() -> None:
    grid = GridGeometry(0.0, 0.0, 0.05, 40, 40)
    b = free_belief(grid.shape)
    b[20, 24] = OCCUPIED  # 0.2 m to the right of the robot's cell
    blocked = inflate(b, grid, 0.22, 0.05)
    start, goal = np.array([1.025, 1.025]), np.array([0.3, 1.8])
    assert blocked[20, 20]
    res = plan_path(blocked, grid, start, goal, 0.3)
    assert res.ok and res.start_snapped
    np.testing.assert_allclose(res.path_xy[0], start)
    first = grid.world_to_cell(res.path_xy[1])
    assert not blocked[first[0], first[1]]
    assert not crosses_blocked(res.path_xy[1:], blocked, grid)
    res = plan_path(blocked, grid, start, goal, 0.3, start_snap_radius_m=0.05)
    assert (res.ok, res.reason) == (False, "start_in_obstacle")


def l_corridor() -> tuple[GridGeometry, np.ndarray, np.ndarray, np.ndarray]:
    grid = GridGeometry(0.0, 0.0, 0.05, 60, 60)
    blocked = np.ones(grid.shape, dtype=bool)
    blocked[5:25, 5:55] = False  # along x, y in [0.25, 1.25)
    blocked[5:55, 35:55] = False  # along y, x in [1.75, 2.75)
    return grid, blocked, np.array([0.5, 0.75]), np.array([2.25, 2.5])


def test_clearance_cost_keeps_the_path_off_the_inner_corner() -> None:
    grid, blocked, start, goal = l_corridor()
    clear = distance_to_mask_m(blocked, grid)

    def min_clearance(path: np.ndarray) -> float:
        rc = grid.world_to_cell(sample_polyline(path, 0.005))
        return float(clear[rc[:, 0], rc[:, 1]].min())

    hug = plan_path(blocked, grid, start, goal, 0.3, clearance_weight=0.0)
    keep = plan_path(blocked, grid, start, goal, 0.3)
    assert hug.ok and keep.ok
    assert min_clearance(hug.path_xy) == pytest.approx(0.05)  # one cell off the corner
    assert min_clearance(keep.path_xy) >= 0.15
    assert keep.length_m < 1.15 * hug.length_m


def test_unsimplified_path_is_an_eight_connected_cell_walk() -> None:
    grid, blocked, start, goal = l_corridor()
    res = plan_path(blocked, grid, start, goal, 0.3, simplify=False)
    np.testing.assert_allclose(res.path_xy[[0, -1]], [start, goal])
    inner = res.path_xy[1:-1]
    np.testing.assert_allclose(inner, grid.cell_to_world(grid.world_to_cell(inner)))  # centres
    rc = grid.world_to_cell(res.path_xy)
    steps = np.abs(np.diff(rc, axis=0)).max(axis=1)
    assert (steps[1:-1] == 1).all() and steps[0] <= 1 and steps[-1] <= 1
    assert not blocked[rc[:, 0], rc[:, 1]].any()


def random_blocked(rng: np.random.Generator, shape: tuple[int, int], n_rect: int) -> np.ndarray:
    blocked = np.zeros(shape, dtype=bool)
    for _ in range(n_rect):
        r, c = rng.integers(0, shape[0]), rng.integers(0, shape[1])
        h, w = rng.integers(1, shape[0] // 2), rng.integers(1, shape[1] // 2)
        blocked[r:r + h, c:c + w] = True
    return blocked


@settings(max_examples=80, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n_rect=st.integers(0, 12),
       weight=st.sampled_from([0.0, 2.0]))
def test_property_paths_never_cross_blocked_cells(seed: int, n_rect: int, weight: float) -> None:
    rng = np.random.default_rng(seed)
    grid = GridGeometry(0.0, 0.0, 0.05, 36, 44)
    blocked = random_blocked(rng, grid.shape, n_rect)
    free_cells = np.argwhere(~blocked)
    if len(free_cells) < 2:
        return
    i, j = rng.choice(len(free_cells), size=2)
    jitter = rng.uniform(-0.02, 0.02, size=(2, 2))
    start = grid.cell_to_world(free_cells[i]) + jitter[0]
    goal = grid.cell_to_world(free_cells[j]) + jitter[1]
    res = plan_path(blocked, grid, start, goal, 0.3, clearance_weight=weight)
    _, labels = cv2.connectedComponents((~blocked).astype(np.uint8), connectivity=8)
    same = labels[tuple(free_cells[i])] == labels[tuple(free_cells[j])]
    assert res.ok == same
    if not res.ok:
        assert res.reason == "unreachable"
        return
    np.testing.assert_allclose(res.path_xy[0], start)
    np.testing.assert_allclose(res.path_xy[-1], goal)
    assert not crosses_blocked(res.path_xy, blocked, grid)
    seg = np.linalg.norm(np.diff(res.path_xy, axis=0), axis=1)
    assert res.length_m == pytest.approx(seg.sum())
    assert res.length_m >= np.linalg.norm(goal - start) - 1e-9


def test_planning_through_a_cluttered_320_cell_map() -> None:
    """A path exists between two cleared corners of a map strewn with random boxes."""
    rng = np.random.default_rng(0)
    grid = GridGeometry(0.0, 0.0, 0.05, 320, 320)
    blocked = random_blocked(rng, grid.shape, 0)
    for _ in range(40):
        r, c = rng.integers(0, 300, size=2)
        h, w = rng.integers(2, 40, size=2)
        blocked[r:r + h, c:c + w] = True
    blocked[5:15, 5:15] = False
    blocked[305:315, 305:315] = False
    start, goal = np.array([0.5, 0.5]), np.array([15.5, 15.5])
    assert plan_path(blocked, grid, start, goal, 0.5).ok


# ---------------------------------------------------------------- follower


def unicycle_step(pose: np.ndarray, v: float, w: float, dt: float) -> np.ndarray:
    """Exact unicycle integration over one control period."""
    x, y, th = pose
    if abs(w) < 1e-12:
        return np.array([x + v * dt * math.cos(th), y + v * dt * math.sin(th), th])
    return np.array([x + v / w * (math.sin(th + w * dt) - math.sin(th)),
                     y - v / w * (math.cos(th + w * dt) - math.cos(th)), th + w * dt])


def drive(follower: PathFollower, pose: np.ndarray, robot: RobotConfig, max_steps: int = 3000):
    poses, commands = [pose], []
    for _ in range(max_steps):
        if follower.done(pose):
            break
        v, w = follower.command(pose)
        commands.append((v, w))
        pose = unicycle_step(pose, v, w, robot.control_period_s)
        poses.append(pose)
    return np.array(poses), np.array(commands).reshape(-1, 2)


L_PATH = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]])


@pytest.mark.parametrize("start", [[0.0, 0.0, 0.0], [0.0, 0.0, math.pi], [0.05, -0.05, 1.0]])
def test_follower_drives_an_l_shaped_path(start: list[float]) -> None:
    robot, nav = RobotConfig(), NavigationConfig()
    follower = PathFollower(robot, nav)
    follower.set_path(L_PATH)
    poses, cmds = drive(follower, np.array(start), robot)
    assert follower.done(poses[-1])
    assert np.linalg.norm(poses[-1, :2] - L_PATH[-1]) <= nav.goal_tolerance_m
    assert len(cmds) * robot.control_period_s < 30.0  # 4 m at 0.26 m/s plus turning
    assert (cmds[:, 0] >= 0).all() and (cmds[:, 0] <= robot.max_linear_speed_mps + 1e-12).all()
    assert (np.abs(cmds[:, 1]) <= robot.max_angular_speed_radps + 1e-12).all()
    assert dist_to_polyline(poses[:, :2], L_PATH).max() <= 0.15
    assert follower.command(poses[-1]) == (0.0, 0.0)


def test_corner_cut_limit_keeps_the_robot_on_sharp_corners() -> None:
    robot, nav = RobotConfig(), NavigationConfig()
    deviation = {}
    for cut in (None, 0.05):
        follower = PathFollower(robot, dataclasses.replace(nav, max_corner_cut_m=cut or 0.0))
        follower.set_path(L_PATH)
        poses, _ = drive(follower, np.zeros(3), robot)
        assert follower.done(poses[-1])
        deviation[cut] = dist_to_polyline(poses[:, :2], L_PATH).max()
    # Plain pure pursuit cuts the 90 degree corner by about lookahead / 5; the limit stops that.
    assert deviation[None] > 0.06
    assert deviation[0.05] <= 0.05


def test_follower_turns_in_place_when_facing_away() -> None:
    robot, nav = RobotConfig(), NavigationConfig()
    follower = PathFollower(robot, nav)
    follower.set_path(L_PATH)
    v, w = follower.command(np.array([0.0, 0.0, math.pi / 2]))
    assert v == 0.0 and w < 0  # the path heads along +x: turn clockwise
    assert abs(w) == pytest.approx(min(robot.max_angular_speed_radps, 2.0 * math.pi / 2))


def test_follower_slows_down_near_the_goal() -> None:
    robot, nav = RobotConfig(), NavigationConfig()
    follower = PathFollower(robot, dataclasses.replace(nav, slowdown_distance_m=0.5))
    follower.set_path(np.array([[0.0, 0.0], [3.0, 0.0]]))
    v_far, _ = follower.command(np.array([1.0, 0.0, 0.0]))
    v_near, w_near = follower.command(np.array([2.75, 0.0, 0.0]))
    assert v_far == pytest.approx(robot.max_linear_speed_mps)
    assert v_near == pytest.approx(0.5 * robot.max_linear_speed_mps)
    assert w_near == pytest.approx(0.0)
    assert follower.done(np.array([2.9, 0.0, 0.0]))


def test_remaining_path_and_progress() -> None:
    follower = PathFollower(RobotConfig(), NavigationConfig())
    follower.set_path(L_PATH)
    follower.command(np.array([1.0, 0.05, 0.0]))
    assert follower.progress_m == pytest.approx(1.0)
    np.testing.assert_allclose(follower.remaining_path(), [[1.0, 0.0], [2.0, 0.0], [2.0, 2.0]])
    assert follower.length_m == pytest.approx(4.0)
    with pytest.raises(ValueError):
        follower.set_path(np.zeros((0, 2)))


def test_progress_does_not_jump_to_a_later_stretch_passing_nearby() -> None:
    # A U-turn path whose return leg passes 0.3 m from the start.
    path = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 0.3], [0.0, 0.3]])
    follower = PathFollower(RobotConfig(), NavigationConfig())
    follower.set_path(path)
    follower.command(np.array([0.2, 0.2, 0.0]))  # nearer the return leg than the first leg
    assert follower.progress_m == pytest.approx(0.2)


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_property_commands_respect_the_limits(seed: int) -> None:
    rng = np.random.default_rng(seed)
    robot, nav = RobotConfig(), NavigationConfig()
    follower = PathFollower(robot, nav)
    follower.set_path(rng.uniform(-3, 3, size=(int(rng.integers(1, 6)), 2)))
    for _ in range(10):
        v, w = follower.command(np.array([*rng.uniform(-3, 3, size=2), rng.uniform(-7, 7)]))
        assert 0.0 <= v <= robot.max_linear_speed_mps + 1e-12
        assert abs(w) <= robot.max_angular_speed_radps + 1e-12
