"""DUDE baseline: the decomposition (doorways, notches, holes, thresholds in metres, coverage of the
free space), the Tremaux order of the region-by-region planner, and a full episode."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rasls.baselines.decomposition import decompose_free_space
from rasls.baselines.dude import DudeConfig, DudePlanner
from rasls.baselines.frontier import NearestFrontierPlanner
from rasls.config import ConfigError
from rasls.env import RASLSEnv
from rasls.evaluate import run_episode
from rasls.mapping import FREE, OCCUPIED, UNKNOWN, GridGeometry
from rasls.scene.embedded import load_embedded


def paint(grid: np.ndarray, res: float, x0: float, x1: float, y0: float, y1: float,
          value: object = True) -> None:
    """Set the cells whose centres lie in ``[x0, x1] x [y0, y1]`` (metres; row = y)."""
    grid[round(y0 / res):round(y1 / res), round(x0 / res):round(x1 / res)] = value


# --- the decomposition -------------------------------------------------------------------------


def test_two_rooms_split_at_the_doorway():
    # Two 6 m x 7 m rooms, a 0.2 m wall between them with a 1 m doorway in the middle: the pockets
    # above and below the doorway are 3 m deep.
    res = 0.05
    free = np.zeros((144, 250), dtype=bool)
    paint(free, res, 0.1, 6.1, 0.1, 7.1)
    paint(free, res, 6.3, 12.3, 0.1, 7.1)
    paint(free, res, 6.1, 6.3, 3.1, 4.1)  # the doorway
    d = decompose_free_space(free, res, DudeConfig())
    assert d.num_regions == 2 and d.adjacency == frozenset({(1, 2)})
    assert d.labels[70, 60] != d.labels[70, 185]  # the room centres
    assert len(d.cuts_rc) == 1 and d.cut_concavity_m[0] == pytest.approx(3.0, abs=0.1)
    door_rows, door_cols = (62, 82), (122, 126)
    for row, col in d.cuts_rc[0]:
        assert door_rows[0] - 2 <= row < door_rows[1] + 2
        assert door_cols[0] - 2 <= col < door_cols[1] + 2


def test_a_convex_room_stays_one_region():
    free = np.zeros((100, 140), dtype=bool)
    free[1:-1, 1:-1] = True
    d = decompose_free_space(free, 0.05, DudeConfig())
    assert d.num_regions == 1 and not d.adjacency and len(d.cuts_rc) == 0


@pytest.mark.parametrize("res", [0.05, 0.1])
def test_l_shaped_room_splits_only_when_the_notch_is_deeper_than_the_threshold(res):
    def l_room(notch_m: float) -> np.ndarray:
        """A 10 m square without a ``notch_m`` square corner: the notch is notch_m / sqrt(2) deep
        below the hull."""
        n = round(10 / res)
        free = np.zeros((n + 2, n + 2), dtype=bool)
        free[1:-1, 1:-1] = True
        k = round(notch_m / res)
        free[1 + n - k:-1, 1 + n - k:-1] = False
        return free

    deep, shallow = l_room(4.0), l_room(3.0)  # 2.83 m and 2.12 m deep
    published = DudeConfig(concavity_threshold_m=2.5)
    stricter = DudeConfig(concavity_threshold_m=3.0)
    split = decompose_free_space(deep, res, published)
    assert split.num_regions == 2 and split.adjacency == frozenset({(1, 2)})
    assert split.cut_concavity_m[0] == pytest.approx(4.0 / math.sqrt(2), abs=2 * res)
    assert decompose_free_space(shallow, res, published).num_regions == 1
    # The threshold is in metres: the same notch stays whole under a 3 m threshold.
    assert decompose_free_space(deep, res, stricter).num_regions == 1


def test_wide_holes_are_bridged_and_cut_but_small_ones_are_noise():
    res = 0.05
    ring = np.zeros((162, 162), dtype=bool)
    ring[1:-1, 1:-1] = True
    pillar = ring.copy()
    ring[41:121, 41:121] = False  # a 4 m block in an 8 m room: a 2 m corridor around it
    pillar[76:86, 76:86] = False  # a 0.5 m pillar
    d = decompose_free_space(ring, res, DudeConfig())
    assert d.num_regions >= 2
    for region in range(1, d.num_regions + 1):  # no region runs all around the block
        mask = (d.labels == region).astype(np.uint8)
        _, hierarchy = cv2.findContours(mask, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
        assert (hierarchy.reshape(-1, 4)[:, 3] < 0).all()
    assert decompose_free_space(pillar, res, DudeConfig()).num_regions == 1


@st.composite
def rectangle_maps(draw):
    size = 40
    free = np.zeros((size, size), dtype=bool)
    for _ in range(draw(st.integers(1, 4))):
        r0, c0 = draw(st.integers(0, size - 4)), draw(st.integers(0, size - 4))
        h, w = draw(st.integers(3, size - r0)), draw(st.integers(3, size - c0))
        free[r0:r0 + h, c0:c0 + w] = True
    for _ in range(draw(st.integers(0, 6))):  # small obstacles: holes
        r, c, s = draw(st.integers(0, size - 1)), draw(st.integers(0, size - 1)), draw(
            st.integers(1, 3))
        free[r:r + s, c:c + s] = False
    return free


@settings(max_examples=30, deadline=None)
@given(free=rectangle_maps(), threshold_m=st.sampled_from([0.4, 1.0, 2.5]),
       opening_cells=st.integers(0, 1), min_area_m2=st.sampled_from([0.05, 0.5]))
def test_regions_cover_exactly_the_free_space(free, threshold_m, opening_cells, min_area_m2):
    cfg = DudeConfig(concavity_threshold_m=threshold_m, opening_cells=opening_cells,
                     min_region_area_m2=min_area_m2)
    d = decompose_free_space(free, 0.1, cfg)
    labels = d.labels
    assert labels.dtype == np.int32 and labels.shape == free.shape
    assert not (labels > 0)[~free].any()  # only free cells are labelled
    assert (labels > 0)[d.free].all()  # every free cell after the opening belongs to a region
    assert set(np.unique(labels[labels > 0]).tolist()) == set(range(1, d.num_regions + 1))
    for region in range(1, d.num_regions + 1):  # each region is one 8-connected piece
        n, _ = cv2.connectedComponents((labels == region).view(np.uint8), connectivity=8)
        assert n == 2
    assert all(1 <= i < j <= d.num_regions for i, j in d.adjacency)
    assert len(d.cuts_rc) <= cfg.max_cuts and len(d.cut_concavity_m) == len(d.cuts_rc)
    assert (d.cut_concavity_m > threshold_m).all()


# --- the Tremaux order -------------------------------------------------------------------------
# Four 3 m rooms, R1 | R2 | R3 in a row and R4 above R2, doorways near the rooms' south ends (the
# pockets above them are 1.8 m deep: cut under a 1 m threshold). Frontiers are unknown stretches of
# the outer walls.

RES = 0.05
GRID = GridGeometry(0.0, 0.0, RES, 126, 188)
NO_SEMANTICS = np.zeros(GRID.shape, dtype=np.uint8)
ROOMS = {"R1": (0.1, 3.1, 0.1, 3.1), "R2": (3.2, 6.2, 0.1, 3.1), "R3": (6.3, 9.3, 0.1, 3.1),
         "R4": (3.2, 6.2, 3.2, 6.2)}
DOORS = ((3.1, 3.2, 0.3, 1.3), (6.2, 6.3, 0.3, 1.3), (3.4, 4.4, 3.1, 3.2))
FRONTIERS = {"F1": (0.0, 0.1, 1.0, 2.0),  # R1's west wall
             "F2": (3.3, 4.3, 0.0, 0.1),  # R2's south wall, west end
             "F3": (6.6, 7.6, 0.0, 0.1),  # R3's south wall, by the door
             "F4": (4.2, 5.2, 6.2, 6.3),  # R4's north wall
             "F4b": (2.0, 3.2, 4.0, 5.0)}  # unknown space beyond R4's west wall
CENTRES = {name: np.array([(x0 + x1) / 2, (y0 + y1) / 2, 0.0])
           for name, (x0, x1, y0, y1) in ROOMS.items()}
TREMAUX = DudeConfig(concavity_threshold_m=1.0, min_progress_m2=0.0)


def rooms_belief(*frontiers: str, hide: tuple[str, ...] = ()) -> np.ndarray:
    belief = np.full(GRID.shape, OCCUPIED, dtype=np.uint8)
    for x0, x1, y0, y1 in [*ROOMS.values(), *DOORS]:
        paint(belief, RES, x0, x1, y0, y1, FREE)
    for name in frontiers:
        paint(belief, RES, *FRONTIERS[name], UNKNOWN)
    for name in hide:
        paint(belief, RES, *ROOMS[name], UNKNOWN)
    return belief


def room_of(xy: np.ndarray) -> str | None:
    for name, (x0, x1, y0, y1) in ROOMS.items():
        if x0 <= xy[0] <= x1 and y0 <= xy[1] <= y1:
            return name
    return None


def test_the_rooms_map_decomposes_into_its_rooms():
    d = decompose_free_space(rooms_belief() == FREE, RES, TREMAUX)
    at = {name: int(d.labels[round(c[1] / RES), round(c[0] / RES)]) for name, c in CENTRES.items()}
    assert d.num_regions == 4 and len(set(at.values())) == 4
    assert d.adjacency == frozenset(tuple(sorted((at["R2"], at[o]))) for o in ("R1", "R3", "R4"))


def test_the_current_region_comes_first():
    belief = rooms_belief("F2", "F3")
    pose = np.array([5.9, 0.8, 0.0])  # in R2 by the door to R3: F3 is the nearer frontier
    planner = DudePlanner(GRID, TREMAUX)
    assert room_of(planner.choose_goal(belief, NO_SEMANTICS, pose)) == "R2"
    assert planner.last_rule == "current"
    assert room_of(NearestFrontierPlanner(GRID).choose_goal(belief, NO_SEMANTICS, pose)) == "R3"


def test_a_done_region_hands_over_to_an_unvisited_neighbour():
    belief = rooms_belief("F1", "F3")
    planner = DudePlanner(GRID, TREMAUX)
    assert room_of(planner.choose_goal(belief, NO_SEMANTICS, CENTRES["R3"])) == "R3"
    # In R2, which has no frontier: R1 (unvisited) wins over the nearer frontier of visited R3.
    assert room_of(planner.choose_goal(belief, NO_SEMANTICS, CENTRES["R2"])) == "R1"
    assert planner.last_rule == "neighbour"


def test_backtracking_follows_the_stack_of_visited_regions():
    planner = DudePlanner(GRID, TREMAUX)
    for room, frontiers in (("R4", ("F4", "F1")), ("R2", ("F2", "F1")), ("R3", ("F3", "F1"))):
        assert room_of(planner.choose_goal(rooms_belief(*frontiers), NO_SEMANTICS,
                                           CENTRES[room])) == room
        assert planner.last_rule == "current"
    ids = {name: planner.region_of(c[:2]) for name, c in CENTRES.items()}
    assert planner.stack == [ids["R4"], ids["R2"], ids["R3"]]
    # R3 is done and its only neighbour R2 too: back to R2, whose unvisited neighbour R1 has a
    # frontier, although the frontier beyond visited R4's west wall is nearer.
    goal = planner.choose_goal(rooms_belief("F1", "F4b"), NO_SEMANTICS, CENTRES["R3"])
    assert room_of(goal) == "R1" and planner.last_rule == "backtrack"
    assert planner.stack == [ids["R4"], ids["R2"]]
    assert room_of(NearestFrontierPlanner(GRID).choose_goal(
        rooms_belief("F1", "F4b"), NO_SEMANTICS, CENTRES["R3"])) == "R4"
    # No frontier left: no goal (the tensordict interface then sends the robot where it stands).
    assert planner.choose_goal(rooms_belief(), NO_SEMANTICS, CENTRES["R3"]) is None
    assert planner.last_rule == "none"


def test_regions_keep_their_identity_as_the_map_grows():
    planner = DudePlanner(GRID, TREMAUX)
    planner.choose_goal(rooms_belief(hide=("R3",)), NO_SEMANTICS, CENTRES["R2"])
    before = {name: planner.region_of(CENTRES[name][:2]) for name in ("R1", "R2", "R4")}
    assert planner.region_of(CENTRES["R3"][:2]) is None and len(set(before.values())) == 3
    planner.choose_goal(rooms_belief(), NO_SEMANTICS, CENTRES["R2"])
    assert {name: planner.region_of(CENTRES[name][:2]) for name in before} == before
    assert planner.region_of(CENTRES["R3"][:2]) not in {None, *before.values()}
    planner.reset()
    assert planner.stack == [] and planner.visited == set()


# --- a whole episode ---------------------------------------------------------------------------


def test_the_planner_explores_the_smallest_validation_office():
    scene = min(load_embedded("val"), key=lambda s: s.size_m[0] * s.size_m[1])
    env = RASLSEnv(scene)
    try:
        planner = DudePlanner(env.grid, robot=env.world_config.robot,
                              navigation=env.world_config.navigation)
        rec = run_episode(env, planner, "dude", 0, seed=0)
        episode = env.world_config.episode
    finally:
        env.close()
    assert rec.success and not rec.crashed
    assert rec.final_coverage >= episode.success_coverage
    assert rec.decision_steps <= episode.max_decision_steps
    assert planner.decomposition is not None and planner.decomposition.num_regions >= 2


# --- configuration -----------------------------------------------------------------------------


@pytest.mark.parametrize("field, value", [
    ("concavity_threshold_m", 0.0), ("concavity_threshold_m", math.nan),
    ("opening_cells", -1), ("opening_cells", 1.5), ("max_cuts", True),
    ("min_region_area_m2", -1.0), ("cut_width_cells", 0), ("notch_tangent_m", -0.1),
    ("cut_cone_tolerance_deg", 90.0), ("cut_detour_ratio", 0.9), ("min_frontier_cells", 0),
    ("blacklist_radius_m", math.inf), ("min_progress_m2", -0.01),
])
def test_bad_config_values_are_refused(field, value):
    with pytest.raises(ConfigError, match=field):
        DudeConfig(**{field: value})
