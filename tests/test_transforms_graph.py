"""GraphAugmentation: nodes, edges, utility, visited, action mask, inverse action, TorchRL specs."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest
import torch
from conftest import box_room
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from tensordict import TensorDict
from torchrl.data import Composite
from torchrl.envs import ActionMask, Compose, SerialEnv, TransformedEnv
from torchrl.envs.utils import check_env_specs

from rasls.config import EpisodeConfig, WorldConfig
from rasls.env import RASLSEnv
from rasls.mapping import FREE, OCCUPIED, UNKNOWN
from rasls.mapping.frontiers import frontier_mask
from rasls.mapping.grid import GridGeometry
from rasls.transforms import keys as K
from rasls.transforms.graph import GraphAugmentation, distance_to_polyline, lattice_positions

RES = 0.05
REACH_M = 0.22 + 0.05  # robot radius + inflation margin


def brute_blocked(belief: np.ndarray) -> np.ndarray:
    """Cells within REACH_M (centre to centre) of an occupied cell, or unknown: by distances."""
    h, w = belief.shape
    occ = np.argwhere(belief == OCCUPIED)
    rr, cc = np.mgrid[:h, :w]
    blocked = belief == UNKNOWN
    for r, c in occ:
        blocked |= ((rr - r) ** 2 + (cc - c) ** 2) * RES * RES <= REACH_M ** 2 + 1e-12
    return blocked


def segment_cells(grid: GridGeometry, a: np.ndarray, b: np.ndarray, n: int = 2000) -> np.ndarray:
    t = np.linspace(0.0, 1.0, n)[:, None]
    return grid.world_to_cell(a + t * (b - a))


def l_room() -> tuple[GridGeometry, np.ndarray]:
    """4 m x 4 m: an L of free space (x < 2 everywhere, plus y < 2), walls around it, and an
    inner wall at x = 1.0 .. 1.05 from y = 2.5 to the top."""
    grid = GridGeometry(0.0, 0.0, RES, 80, 80)
    belief = np.full(grid.shape, OCCUPIED, np.uint8)
    belief[1:79, 1:39] = FREE
    belief[1:39, 1:79] = FREE
    belief[50:, 20] = OCCUPIED
    return grid, belief


def test_l_room_nodes_and_edges_respect_the_wall():
    grid, belief = l_room()
    t = GraphAugmentation(grid, lattice_shape=(8, 8), k=8, unknown_gap_cells=0)
    g = t.graph_observation(belief, np.array([0.75, 0.75, 0.0]))
    xy = lattice_positions(grid, (8, 8))
    blocked = brute_blocked(belief)
    rc = grid.world_to_cell(xy)
    expected = (belief[rc[:, 0], rc[:, 1]] == FREE) & ~blocked[rc[:, 0], rc[:, 1]]
    active = g[K.NODE_MASK].numpy()
    np.testing.assert_array_equal(active, expected)
    assert 10 < active.sum() < 40
    nb, edge = g[K.NEIGHBORS].numpy(), g[K.NEIGHBOR_MASK].numpy()
    crossing = 0
    for i, s in zip(*np.nonzero(edge), strict=True):
        cells = segment_cells(grid, xy[i], xy[nb[i, s]])
        assert not blocked[cells[:, 0], cells[:, 1]].any(), (i, nb[i, s])
    # Some k-nearest candidates are rejected because the inner wall lies between them.
    for i, s in zip(*np.nonzero(~edge & (nb != np.arange(64)[:, None])), strict=True):
        cells = segment_cells(grid, xy[i], xy[nb[i, s]])
        crossing += int(blocked[cells[:, 0], cells[:, 1]].any())
    assert crossing > 0
    assert (nb[~active] == np.arange(64)[~active, None]).all()
    assert not edge[~active].any()


def test_neighbours_are_the_k_nearest_on_an_open_map():
    grid = GridGeometry(0.0, 0.0, RES, 60, 100)  # 5 m x 3 m, all free, no walls
    belief = np.full(grid.shape, FREE, np.uint8)
    lattice, k = (5, 7), 6
    t = GraphAugmentation(grid, lattice_shape=lattice, k=k, unknown_gap_cells=0)
    g = t.graph_observation(belief, np.array([2.5, 1.5, 0.0]))
    assert g[K.NODE_MASK].all() and g[K.NEIGHBOR_MASK].all()
    xy = lattice_positions(grid, lattice)
    d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    nb = g[K.NEIGHBORS].numpy()
    for i in range(len(xy)):
        assert i not in nb[i] and len(set(nb[i].tolist())) == k
        others = np.sort(np.delete(d[i], i))[:k]
        np.testing.assert_allclose(d[i, nb[i]], others, atol=1e-9)  # nearest first


def frontier_scene() -> tuple[GridGeometry, np.ndarray]:
    """3 m x 3 m free; unknown beyond x = 2.95 (frontier: the column x = 2.9 .. 2.95); a wall at
    x = 2.0 .. 2.05 across the whole map hides the frontier from x < 2."""
    grid = GridGeometry(0.0, 0.0, RES, 60, 60)
    belief = np.full(grid.shape, FREE, np.uint8)
    belief[:, 59] = UNKNOWN
    belief[:, 40] = OCCUPIED
    return grid, belief


def test_utility_counts_visible_frontier_cells_in_range():
    grid, belief = frontier_scene()
    assert frontier_mask(belief).sum() == 60
    t = GraphAugmentation(grid, lattice_shape=(3, 3), k=2, sensor_range_m=5.0,
                          unknown_gap_cells=1)
    g = t.graph_observation(belief, np.array([0.5, 0.5, 0.0]))  # robot at node 0
    util = g[K.NODE_UTILITY].numpy().reshape(3, 3)  # [row = y, col = x]
    assert g[K.NODE_MASK].all()
    # Column x = 2.5 sees the whole frontier line; x = 0.5 and 1.5 are behind the wall.
    np.testing.assert_array_equal(util[:, 2], [60, 60, 60])
    np.testing.assert_array_equal(util[:, :2], 0)
    # Within 0.5 m only: the frontier cells whose centres lie within range, counted directly.
    short = GraphAugmentation(grid, lattice_shape=(3, 3), k=2, sensor_range_m=0.5)
    g = short.graph_observation(belief, np.array([0.5, 0.5, 0.0]))
    fy = (np.arange(60) + 0.5) * RES
    dist = np.hypot(2.925 - 2.5, fy - 1.5)
    assert float(g[K.NODE_UTILITY][5]) == int((dist <= 0.5).sum()) == 10
    np.testing.assert_allclose(g[K.NODE_GRAPH_FEATURES][5].numpy(), [2.5 / 3, 1.5 / 3, 0.1, 0.0],
                               rtol=1e-6)
    # Below min_utility, and at a visited node, the utility is 0.
    high = GraphAugmentation(grid, lattice_shape=(3, 3), k=2, sensor_range_m=0.5, min_utility=11)
    assert float(high.graph_observation(belief, np.array([0.5, 0.5, 0.0]))
                 [K.NODE_UTILITY].sum()) == 0
    there = GraphAugmentation(grid, lattice_shape=(3, 3), k=2, sensor_range_m=5.0)
    g = there.graph_observation(belief, np.array([2.5, 1.5, 0.0]))
    assert g[K.NODE_VISITED][5] and float(g[K.NODE_UTILITY][5]) == 0
    assert float(g[K.NODE_UTILITY][2]) == 60


def test_visited_follows_a_straight_drive_and_reset_clears_it():
    grid = GridGeometry(0.0, 0.0, RES, 80, 80)
    belief = np.full(grid.shape, FREE, np.uint8)
    t = GraphAugmentation(grid, lattice_shape=(10, 10), k=4, visited_radius_m=0.31)
    a, b = np.array([0.3, 0.5]), np.array([3.5, 2.9])
    t.graph_observation(belief, np.array([*a, 0.0]))
    g = t.graph_observation(belief, np.array([*b, 0.0]))
    xy = lattice_positions(grid, (10, 10))
    s = np.linspace(0, 1, 5000)[:, None]
    path = a + s * (b - a)
    expected = (np.linalg.norm(xy[:, None] - path[None], axis=-1).min(axis=1) <= 0.31)
    np.testing.assert_array_equal(g[K.NODE_VISITED].numpy(), expected)
    assert 5 <= expected.sum() < 40
    np.testing.assert_array_equal(g[K.NODE_GRAPH_FEATURES][:, 3].numpy(), expected)
    t.reset_state()
    g = t.graph_observation(belief, np.array([*b, 0.0]))
    expected = np.linalg.norm(xy - b, axis=1) <= 0.31
    np.testing.assert_array_equal(g[K.NODE_VISITED].numpy(), expected)


def test_visited_follows_the_reported_path_around_a_corner():
    grid = GridGeometry(0.0, 0.0, RES, 80, 80)
    belief = np.full(grid.shape, FREE, np.uint8)
    t = GraphAugmentation(grid, lattice_shape=(10, 10), k=4, visited_radius_m=0.31)
    start, corner, end = np.array([0.3, 0.3]), np.array([3.7, 0.3]), np.array([3.7, 3.7])
    t.graph_observation(belief, np.array([*start, 0.0]))
    path = np.stack([start, corner, end])
    g = t.graph_observation(belief, np.array([*end, 0.0]), torch.tensor(path))
    xy = lattice_positions(grid, (10, 10))
    s = np.linspace(0, 1, 5000)[:, None]
    dense = np.concatenate([start + s * (corner - start), corner + s * (end - corner)])
    expected = np.linalg.norm(xy[:, None] - dense[None], axis=-1).min(axis=1) <= 0.31
    np.testing.assert_array_equal(g[K.NODE_VISITED].numpy(), expected)
    # The chord from start to end was not driven: the lattice node at (2.2, 1.8) lies by it.
    near_chord = np.argmin(np.linalg.norm(xy - [2.2, 1.8], axis=1))
    assert not g[K.NODE_VISITED][near_chord]


def test_current_node_action_mask_and_inverse():
    grid, belief = l_room()
    t = GraphAugmentation(grid, lattice_shape=(8, 8), k=8, unknown_gap_cells=0)
    pose = np.array([1.3, 2.6, 0.0])
    g = t.graph_observation(belief, pose)
    xy = g[K.NODE_XY].numpy()
    active = g[K.NODE_MASK].numpy()
    cur = int(g[K.CURRENT_NODE])
    d = np.linalg.norm(xy - pose[:2], axis=1)
    assert active[cur] and d[cur] == d[active].min()
    mask = g[K.ACTION_MASK].numpy()
    np.testing.assert_array_equal(mask, g[K.NEIGHBOR_MASK][cur].numpy())
    nb = g[K.NEIGHBORS][cur].numpy()
    assert mask.any() and (nb[mask] != cur).all()
    td = TensorDict({"action": torch.tensor(int(np.flatnonzero(mask)[-1])), **g}, [])
    out = t._inv_call(td.clone())
    assert out["action"].dtype == torch.float32 and out["action"].shape == (2,)
    np.testing.assert_allclose(out["action"].numpy(), xy[nb[np.flatnonzero(mask)[-1]]])
    # Shape [1] works; without the graph keys the last observation is used.
    out = t._inv_call(TensorDict({"action": torch.tensor([0])}, []))
    np.testing.assert_allclose(out["action"].numpy(), xy[nb[0]])
    with pytest.raises(ValueError, match="integer decision slot"):
        t._inv_call(TensorDict({"action": torch.tensor([0.5, 0.5])}, []))
    with pytest.raises(ValueError, match=r"\[0, 8\)"):
        t._inv_call(TensorDict({"action": torch.tensor(8)}, []))


def pockets(centres_xy, grid: GridGeometry, half_m: float = 0.4) -> np.ndarray:
    """Occupied everywhere but free squares around the given points."""
    belief = np.full(grid.shape, OCCUPIED, np.uint8)
    for x, y in centres_xy:
        r0, c0 = grid.world_to_cell(np.array([x - half_m, y - half_m]))
        r1, c1 = grid.world_to_cell(np.array([x + half_m, y + half_m]))
        belief[r0:r1 + 1, c0:c1 + 1] = FREE
    return belief


def test_action_mask_fallbacks():
    grid = GridGeometry(0.0, 0.0, RES, 60, 60)
    xy = lattice_positions(grid, (3, 3))
    # Every node in its own pocket: neighbours exist but no segment is clear.
    t = GraphAugmentation(grid, lattice_shape=(3, 3), k=3, unknown_gap_cells=0)
    g = t.graph_observation(pockets(xy, grid), np.array([0.5, 0.5, 0.0]))
    assert g[K.NODE_MASK].all() and not g[K.NEIGHBOR_MASK].any()
    assert int(g[K.CURRENT_NODE]) == 0
    assert g[K.ACTION_MASK].all() and 0 not in g[K.NEIGHBORS][0].tolist()
    # One active node: slot 0, which holds the node itself.
    g = t.graph_observation(pockets(xy[4:5], grid), np.array([0.5, 0.5, 0.0]))
    assert g[K.NODE_MASK].sum() == 1 and int(g[K.CURRENT_NODE]) == 4
    assert g[K.ACTION_MASK].tolist() == [True, False, False]
    assert g[K.NEIGHBORS][4].tolist() == [4, 4, 4]
    # No active node at all: the nearest candidate, slot 0.
    g = t.graph_observation(np.zeros(grid.shape, np.uint8), np.array([2.6, 0.4, 0.0]))
    assert not g[K.NODE_MASK].any() and int(g[K.CURRENT_NODE]) == 2
    assert g[K.ACTION_MASK].tolist() == [True, False, False]
    assert not g[K.NODE_GRAPH_FEATURES].any() and not g[K.NODE_UTILITY].any()


def test_mask_visited_slots_leaves_the_unvisited_slots_while_there_are_any():
    grid = GridGeometry(0.0, 0.0, RES, 80, 80)  # 4 m x 4 m, all free
    belief = np.full(grid.shape, FREE, np.uint8)
    kwargs = {"lattice_shape": (10, 10), "visited_radius_m": 0.31}  # nodes 0.4 m apart
    plain = GraphAugmentation(grid, k=4, **kwargs)
    masked = GraphAugmentation(grid, k=4, mask_visited_slots=True, **kwargs)
    # Driven along y = 0.2 m from the node at x = 0.2 m to the one at x = 1.0 m (node 2): nodes
    # 0, 1 and 2 are visited. Node 2's slots hold its neighbours 1 (visited), 3 and 12 (0.4 m
    # away), then 11 (the nearer diagonal, by lattice index).
    for t in (plain, masked):
        t.graph_observation(belief, np.array([0.2, 0.2, 0.0]))
    g_plain, g = (t.graph_observation(belief, np.array([1.0, 0.2, 0.0])) for t in (plain, masked))
    assert np.flatnonzero(g[K.NODE_VISITED].numpy()).tolist() == [0, 1, 2]
    assert int(g[K.CURRENT_NODE]) == 2 and g[K.ACTION_NODES].tolist() == [1, 3, 12, 11]
    assert g_plain[K.ACTION_MASK].tolist() == [True, True, True, True]
    assert g[K.ACTION_MASK].tolist() == [False, True, True, True]
    # Everything else is the plain graph's.
    for key in (K.NODE_MASK, K.NEIGHBORS, K.NEIGHBOR_MASK, K.NODE_UTILITY, K.ACTION_NODES):
        torch.testing.assert_close(g[key], g_plain[key])
    # With one slot, holding visited node 1, the mask keeps it: never empty.
    one = GraphAugmentation(grid, k=1, mask_visited_slots=True, **kwargs)
    one.graph_observation(belief, np.array([0.2, 0.2, 0.0]))
    g = one.graph_observation(belief, np.array([1.0, 0.2, 0.0]))
    assert g[K.ACTION_NODES].tolist() == [1] and g[K.ACTION_MASK].tolist() == [True]
    assert "mask_visited_slots=True" in repr(masked.graph)
    assert masked.graph.copy().mask_visited_slots


def test_bad_input_is_refused():
    grid = GridGeometry(0.0, 0.0, RES, 20, 20)
    for k in (0, 9, 2.5):
        with pytest.raises(ValueError, match="k must be"):
            GraphAugmentation(grid, lattice_shape=(3, 3), k=k)
    with pytest.raises(ValueError, match="lattice_shape"):
        GraphAugmentation(grid, lattice_shape=(1, 9), k=2)
    with pytest.raises(ValueError, match="sensor_range_m"):
        GraphAugmentation(grid, lattice_shape=(3, 3), k=2, sensor_range_m=0.0)
    t = GraphAugmentation(grid, lattice_shape=(3, 3), k=2)
    with pytest.raises(ValueError, match=r"'belief' must have shape \(20, 20\)"):
        t.graph_observation(np.zeros((20, 21), np.uint8), np.zeros(3))
    with pytest.raises(ValueError, match="'belief' must be uint8"):
        t.graph_observation(np.zeros((20, 20), np.float32), np.zeros(3))
    with pytest.raises(ValueError, match="'pose' must have shape"):
        t.graph_observation(np.zeros((20, 20), np.uint8), np.zeros(2))
    with pytest.raises(RuntimeError, match="no graph observation"):
        t._inv_call(TensorDict({"action": torch.tensor(0)}, []))


def make_graph_env(**graph_kwargs) -> TransformedEnv:
    """A 4 m x 3 m box room with the graph (8 x 10 lattice, k = 6) and the action mask."""
    config = WorldConfig(episode=EpisodeConfig(max_decision_steps=6, success_coverage=1.0,
                                               crash_after_failures=6),
                         mapping=dataclasses.replace(WorldConfig().mapping, map_size_m=(4.0, 3.0)))
    base = RASLSEnv(box_room(4.0, 3.0, start=(1.0, 1.0, 0.0)), config)
    graph = GraphAugmentation(base.grid, lattice_shape=(8, 10), k=6, **graph_kwargs)
    return TransformedEnv(base, Compose(graph, ActionMask()))


@pytest.fixture
def graph_env():
    env = make_graph_env()
    yield env
    env.close()


def test_in_a_transformed_environment(graph_env):
    env = graph_env
    assert env.full_action_spec["action"].shape == () and env.action_spec.n == 6
    env.set_seed(0)
    check_env_specs(env)
    torch.manual_seed(0)
    data = env.rollout(5)
    assert data["action"].dtype == torch.int64 and data["action"].shape[1:] == ()
    steps = data.shape[0]
    assert steps == 5  # success needs full coverage and failures do not end it: no early end
    masks = data[K.ACTION_MASK]
    assert masks[torch.arange(steps), data["action"]].all()  # every action was allowed
    # The robot drove to the chosen neighbour (or as near as the navigator got).
    first = data[0]
    target = first[K.NODE_XY][first[K.NEIGHBORS][int(first[K.CURRENT_NODE])][first["action"]]]
    nxt = data["next"][0]
    assert not bool(nxt["nav_failed"])  # seeded: a neighbour in an empty room is reached
    assert torch.linalg.norm(nxt["pose"][:2] - target) < 0.3
    assert data["next", K.NODE_VISITED][-1].sum() >= data[K.NODE_VISITED][0].sum()
    # Reset clears the visited set to the start's neighbourhood.
    td = env.reset()
    start = torch.linalg.norm(td[K.NODE_XY] - td["pose"][:2], dim=1) <= 0.5
    assert torch.equal(td[K.NODE_VISITED], start)


GRAPH_KEYS = (K.NODE_XY, K.NODE_MASK, K.NEIGHBORS, K.NEIGHBOR_MASK, K.NODE_UTILITY,
              K.NODE_VISITED, K.CURRENT_NODE, K.ACTION_NODES, K.ACTION_MASK,
              K.NODE_GRAPH_FEATURES)


def assert_same_graph(a: dict, b: dict, where: str = "") -> None:
    for key in GRAPH_KEYS:
        assert a[key].dtype == b[key].dtype, (where, key)
        assert torch.equal(a[key], b[key]), (where, key)


def test_incremental_update_equals_a_rebuild_over_a_random_rollout():
    from rasls.baselines.random_waypoint import RandomWaypointPlanner
    from rasls.scene.embedded import load_embedded

    env = RASLSEnv(load_embedded("val")[1])
    planner = RandomWaypointPlanner(env.grid, np.random.default_rng(3))
    inc = GraphAugmentation(env.grid)
    full = GraphAugmentation(env.grid, incremental=False)
    inc_small = GraphAugmentation(env.grid, lattice_shape=(17, 23), k=7, unknown_gap_cells=0,
                                  sensor_range_m=2.0, min_utility=3.0)
    full_small = GraphAugmentation(env.grid, lattice_shape=(17, 23), k=7, unknown_gap_cells=0,
                                   sensor_range_m=2.0, min_utility=3.0, incremental=False)
    env.set_seed(3)
    td = env.reset()
    partial = 0
    for step in range(36):
        belief, pose = td["belief"], td["pose"]
        for a, b in ((inc, full), (inc_small, full_small)):
            assert_same_graph(a.graph_observation(belief, pose), b.graph_observation(belief, pose),
                              f"step {step}")
            assert b.last_recomputed["neighbors"].all()
        partial += int(not inc.last_recomputed["edges"].all())
        td = env.step(planner(td))["next"]
        if bool(td["done"]):
            td = env.reset()
            for t in (inc, full, inc_small, full_small):
                t.reset_state()
    assert partial > 10  # most steps did not recompute everything
    env.close()


def test_incremental_update_recomputes_only_near_a_change():
    grid, belief = l_room()
    belief[1:79, 39:79] = UNKNOWN  # the unexplored upper right
    belief[1:39, 1:79] = FREE
    inc = GraphAugmentation(grid, lattice_shape=(16, 16), k=8, sensor_range_m=1.0)
    full = GraphAugmentation(grid, lattice_shape=(16, 16), k=8, sensor_range_m=1.0,
                             incremental=False)
    pose = np.array([0.75, 0.75, 0.0])
    assert_same_graph(inc.graph_observation(belief, pose), full.graph_observation(belief, pose))
    assert inc.last_recomputed["activity"].all() and inc.last_recomputed["edges"].all()
    # The same belief again: nothing to recompute.
    assert_same_graph(inc.graph_observation(belief, pose), full.graph_observation(belief, pose))
    assert not any(mask.any() for mask in inc.last_recomputed.values())
    # A patch of the far corner gets explored: a little free space and a wall.
    belief[60:70, 60:72] = FREE
    belief[70, 60:72] = OCCUPIED
    g = inc.graph_observation(belief, pose)
    assert_same_graph(g, full.graph_observation(belief, pose))
    rec = inc.last_recomputed
    n = 16 * 16
    assert 0 < rec["activity"].sum() < n // 4
    assert rec["neighbors"].sum() < n // 4 and rec["edges"].sum() < n // 4
    assert rec["utility"].sum() < n // 4
    # Nodes far from the change kept their lists and utilities.
    xy = lattice_positions(grid, (16, 16))
    far = np.linalg.norm(xy - np.array([3.3, 3.25]), axis=1) > 2.0
    assert not (rec["neighbors"] | rec["edges"] | rec["utility"])[far].any()
    # A reset rebuilds everything.
    inc.reset_state()
    inc.graph_observation(belief, pose)
    assert inc.last_recomputed["activity"].all() and inc.last_recomputed["neighbors"].all()


def test_a_clone_shares_no_state_with_the_original():
    grid = GridGeometry(0.0, 0.0, RES, 80, 80)
    belief = np.full(grid.shape, FREE, np.uint8)
    original = GraphAugmentation(grid, lattice_shape=(10, 10), k=4)
    original.graph_observation(belief, np.array([0.3, 0.3, 0.0]))
    visited = original.graph_observation(belief, np.array([3.5, 3.5, 0.0]))[K.NODE_VISITED]
    copy = original.clone()
    copy.graph_observation(belief, np.array([0.3, 3.5, 0.0]))
    copy.reset_state()
    again = original.graph_observation(belief, np.array([3.5, 3.5, 0.0]))[K.NODE_VISITED]
    np.testing.assert_array_equal(again.numpy(), visited.numpy())


coords = st.floats(-5.0, 5.0, allow_nan=False, allow_infinity=False)


@settings(max_examples=60, deadline=None)
@given(points=arrays(np.float64, st.tuples(st.integers(1, 6), st.just(2)), elements=coords),
       path=arrays(np.float64, st.tuples(st.integers(1, 5), st.just(2)), elements=coords))
def test_distance_to_polyline_matches_dense_sampling(points, path):
    """The vectorised distance equals the distance to a dense sampling of the polyline (to the
    sampling step) and never exceeds the distance to any vertex."""
    d = distance_to_polyline(points, path)
    samples = np.concatenate([a + np.linspace(0.0, 1.0, 401)[:, None] * (b - a)
                              for a, b in itertools.pairwise(path)]
                             or [path])
    dense = np.linalg.norm(points[:, None] - samples[None], axis=2).min(axis=1)
    step = max([np.linalg.norm(b - a) / 400 for a, b in itertools.pairwise(path)]
               or [0.0])
    assert np.all(d <= dense + 1e-9)
    assert np.all(dense <= d + step / 2 + 1e-9)
    vertex = np.linalg.norm(points[:, None] - path[None], axis=2).min(axis=1)
    assert np.all(d <= vertex + 1e-9)


def test_keys_are_configurable():
    grid, belief = l_room()
    renamed = [("graph", str(key)) for key in GRAPH_KEYS]
    t = GraphAugmentation(grid, lattice_shape=(8, 8), k=8, in_keys=["map", "where", "driven"],
                          out_keys=renamed)
    td = t._call(TensorDict({"map": torch.from_numpy(belief),
                             "where": torch.tensor([0.5, 0.5, 0.0])}, []))
    reference = GraphAugmentation(grid, lattice_shape=(8, 8), k=8).graph_observation(
        belief, np.array([0.5, 0.5, 0.0]))
    for key, new in zip(GRAPH_KEYS, renamed, strict=True):
        assert torch.equal(td[new], reference[key]), key
    assert not any(key in td for key in GRAPH_KEYS)
    with pytest.raises(KeyError, match="'map'"):
        t._call(TensorDict({"belief": torch.from_numpy(belief)}, []))
    with pytest.raises(ValueError, match="out_keys must be 10 keys"):
        GraphAugmentation(grid, out_keys=["a"])


def test_a_batched_parent_is_refused_with_a_clear_error():
    config = WorldConfig(mapping=dataclasses.replace(WorldConfig().mapping, map_size_m=(4.0, 3.0)))
    scene = box_room(4.0, 3.0, start=(1.0, 1.0, 0.0))
    batched = SerialEnv(2, lambda: RASLSEnv(scene, config))
    try:
        with pytest.raises(ValueError, match=r"cannot run on a batched environment.*SerialEnv"):
            TransformedEnv(batched, GraphAugmentation(RASLSEnv(scene, config).grid))
    finally:
        batched.close(raise_if_closed=False)


def open_corner_office() -> tuple[GridGeometry, np.ndarray]:
    """6 m x 6 m, free, walls on the left and bottom edges, unknown beyond the right and top
    edges (frontiers along x = 5.9 and y = 5.9), and a sealed 1.2 m pocket around (2.5, 3.5)
    whose inside holds an unknown patch (frontier cells that no path reaches)."""
    grid = GridGeometry(0.0, 0.0, RES, 120, 120)
    belief = np.full(grid.shape, FREE, np.uint8)
    belief[:, 0] = belief[0, :] = OCCUPIED
    belief[:, -1] = belief[-1, :] = UNKNOWN
    belief[56:84, 36:64] = OCCUPIED          # the pocket's walls, 1.4 m square
    belief[58:82, 38:62] = FREE              # its inside, 1.2 m square
    belief[60:64, 40:44] = UNKNOWN          # 0.4 m from the pocket's node (2.5, 3.5)
    return grid, belief


def test_far_targets_are_the_most_useful_reachable_nodes_spread_apart():
    grid, belief = open_corner_office()
    kwargs = dict(lattice_shape=(6, 6), k=4, sensor_range_m=1.0, unknown_gap_cells=0,
                  far_order="utility")
    nearest = GraphAugmentation(grid, **kwargs).graph_observation(belief, np.array([0.5, 0.5, 0]))
    reach = GraphAugmentation(grid, far_slots=2, far_separation_m=1.5, **kwargs)
    g = reach.graph_observation(belief, np.array([0.5, 0.5, 0.0]))
    xy, utility = g[K.NODE_XY].numpy(), g[K.NODE_UTILITY].numpy()
    # The paper's design: the slots are the current node's neighbours and edges.
    assert int(nearest[K.CURRENT_NODE]) == 0
    assert nearest[K.ACTION_NODES].tolist() == nearest[K.NEIGHBORS][0].tolist() == [1, 6, 7, 2]
    assert nearest[K.ACTION_MASK].tolist() == nearest[K.NEIGHBOR_MASK][0].tolist()
    # Two nearest slots (1 m away), then two far targets.
    nodes, mask = g[K.ACTION_NODES].tolist(), g[K.ACTION_MASK].tolist()
    assert nodes[:2] == [1, 6] and mask == [True, True, True, True]
    # The corner node 35 at (5.5, 5.5) sees both frontiers: the most useful of all.
    assert nodes[2] == 35 and utility[35] == utility.max() > 0
    # The second: the most useful node at least 1.5 m from the corner, the pocket's node 20 at
    # (2.5, 3.5) excluded although it sees the unknown patch (no edge leads into the pocket).
    assert utility[20] > 0 and 20 not in nodes
    spread = np.linalg.norm(xy - xy[35], axis=1) >= 1.5
    candidates = np.flatnonzero(spread & (utility > 0) & (np.arange(36) != 20))
    assert utility[nodes[3]] == utility[candidates].max()
    # The inverse drives to the chosen far target.
    out = reach._inv_call(TensorDict({"action": torch.tensor(2), **g}, []))
    np.testing.assert_allclose(out["action"].numpy(), xy[35])


def test_far_targets_per_metre_prefer_a_near_frontier_and_mixed_takes_both():
    """Worked example, from node 0 at (0.5, 0.5) of the open corner office. Its edges go to
    1 and 6 (1 m) and diagonally to 7 (1.41 m); inside, the lattice is linked along its axes.
    The corner node 35 sees the most frontier cells (53), but its shortest path of edges is
    1.41 + 6 + 1.41 = 8.83 m: 6.0 cells per metre. Node 11 at (5.5, 1.5) sees 36 cells at
    1.41 + 4 = 5.41 m: 6.65 per metre, as does node 31 at (1.5, 5.5) (the tie goes to the lower
    index). The corner is therefore not offered: the utility order spends a slot on it. The
    mixed order (the default) takes the best of each order in turn: 11, then the corner."""
    grid, belief = open_corner_office()
    kwargs = dict(lattice_shape=(6, 6), k=4, sensor_range_m=1.0, unknown_gap_cells=0,
                  far_slots=2, far_separation_m=1.5)
    pose = np.array([0.5, 0.5, 0.0])
    per_metre = GraphAugmentation(grid, far_order="utility_per_metre", **kwargs
                                  ).graph_observation(belief, pose)
    mixed = GraphAugmentation(grid, **kwargs).graph_observation(belief, pose)
    by_utility = GraphAugmentation(grid, far_order="utility", **kwargs).graph_observation(
        belief, pose)
    utility = per_metre[K.NODE_UTILITY].numpy()
    assert (utility[35], utility[11], utility[31]) == (53, 36, 36)
    assert per_metre[K.ACTION_NODES].tolist() == [1, 6, 11, 31]
    assert by_utility[K.ACTION_NODES].tolist() == [1, 6, 35, 11]
    assert mixed[K.ACTION_NODES].tolist() == [1, 6, 11, 35]
    with pytest.raises(ValueError, match="far_order must be one of"):
        GraphAugmentation(grid, far_order="nearest", **kwargs)


def test_far_targets_lead_out_of_a_pocket_that_no_edge_leaves():
    """From inside the pocket no edge leads anywhere; the far targets then come from the real
    nearest-neighbour links (the navigator plans around the walls), the most useful first,
    instead of leaving the policy no way out."""
    grid, belief = open_corner_office()
    kwargs = dict(lattice_shape=(6, 6), k=4, sensor_range_m=1.0, unknown_gap_cells=0,
                  far_order="utility")
    reach = GraphAugmentation(grid, far_slots=2, far_separation_m=1.5, **kwargs)
    g = reach.graph_observation(belief, np.array([2.5, 3.5, 0.0]))
    nodes, mask = g[K.ACTION_NODES].tolist(), g[K.ACTION_MASK].tolist()
    assert int(g[K.CURRENT_NODE]) == 20
    assert not g[K.NEIGHBOR_MASK][20].any()            # no edge leaves the pocket
    assert mask == [False, False, True, True]          # but both far slots are filled
    utility = g[K.NODE_UTILITY].numpy()
    assert nodes[2] == 35 and utility[35] == utility.max()
    assert 20 not in nodes[2:] and all(utility[n] > 0 for n in nodes[2:])


def test_far_slots_stay_empty_without_useful_nodes_and_are_validated():
    grid, belief = open_corner_office()
    belief[belief == UNKNOWN] = OCCUPIED  # no frontier anywhere
    t = GraphAugmentation(grid, lattice_shape=(6, 6), k=4, far_slots=2, unknown_gap_cells=0)
    g = t.graph_observation(belief, np.array([0.5, 0.5, 0.0]))
    assert g[K.ACTION_NODES].tolist()[2:] == [0, 0] and g[K.ACTION_MASK].tolist()[2:] == [False] * 2
    with pytest.raises(ValueError, match="far_slots must be an integer with 0 <= far_slots < k"):
        GraphAugmentation(grid, lattice_shape=(6, 6), k=4, far_slots=4)
    with pytest.raises(ValueError, match="far_separation_m must be finite and > 0"):
        GraphAugmentation(grid, lattice_shape=(6, 6), k=4, far_slots=1, far_separation_m=0.0)


def test_graph_distances_walk_edges_both_ways():
    from rasls.transforms.graph_kernels import graph_distance_kernel

    # A path 0 - 1 - 2 listed by one end only (1 -> 0, 1 -> 2), and node 3 with no edge.
    xy = np.array([[0.0, 0.0], [3.0, 4.0], [3.0, 5.0], [9.0, 9.0]])
    neighbors = np.array([[0, 0], [0, 2], [2, 2], [3, 3]], dtype=np.int64)
    edge = np.array([[False, False], [True, True], [False, False], [False, False]])
    distance = np.empty(4)
    graph_distance_kernel(xy, neighbors, edge, 0, distance)
    assert distance.tolist() == [0.0, 5.0, 6.0, np.inf]


def test_the_path_feature_is_the_graph_path_from_the_current_node():
    """Worked example on the open corner office from node 0 at (0.5, 0.5) (the paths of the
    per-metre example above): node 1 at 1 m, node 7 at 1.41 m, node 11 at 1.41 + 4 = 5.41 m,
    the corner 35 at 8.83 m, per ``path_scale_m`` = 4 m; the pocket's node 20, which no edge
    reaches, gets the cap. The first four columns are those without the feature."""
    from rasls.transforms.viewpoint_graph import PATH_FEATURE_CAP

    grid, belief = open_corner_office()
    kwargs = dict(lattice_shape=(6, 6), k=4, sensor_range_m=1.0, unknown_gap_cells=0,
                  far_slots=2, far_separation_m=1.5)
    pose = np.array([0.5, 0.5, 0.0])
    plain = GraphAugmentation(grid, **kwargs).graph_observation(belief, pose)
    t = GraphAugmentation(grid, path_feature=True, path_scale_m=4.0, **kwargs)
    g = t.graph_observation(belief, pose)
    features = g[K.NODE_GRAPH_FEATURES].numpy()
    assert features.shape == (36, 5)
    torch.testing.assert_close(g[K.NODE_GRAPH_FEATURES][:, :4], plain[K.NODE_GRAPH_FEATURES])
    assert g[K.ACTION_NODES].tolist() == plain[K.ACTION_NODES].tolist() == [1, 6, 11, 35]
    path = features[:, 4]
    assert path[0] == 0.0
    np.testing.assert_allclose(path[[1, 7, 11, 35]],
                               np.array([1.0, 2 ** 0.5, 4 + 2 ** 0.5, 6 + 2 * 2 ** 0.5]) / 4.0,
                               rtol=1e-6)
    assert g[K.NODE_MASK][20] and path[20] == PATH_FEATURE_CAP
    # From the corner, the paths start there: node 35 is 0 and node 0 is 8.83 m away.
    g = t.graph_observation(belief, np.array([5.5, 5.5, 0.0]))
    path = g[K.NODE_GRAPH_FEATURES][:, 4].numpy()
    assert int(g[K.CURRENT_NODE]) == 35 and path[35] == 0.0
    np.testing.assert_allclose(path[0], (6 + 2 * 2 ** 0.5) / 4.0, rtol=1e-6)
    assert (path[~g[K.NODE_MASK].numpy()] == 0.0).all()
    spec = t.transform_observation_spec(Composite())[K.NODE_GRAPH_FEATURES]
    assert spec.shape == (36, 5) and spec.is_in(g[K.NODE_GRAPH_FEATURES])
    assert float(spec.space.high[0, 4]) == PATH_FEATURE_CAP
    with pytest.raises(ValueError, match="path_scale_m must be finite and > 0"):
        GraphAugmentation(grid, path_feature=True, path_scale_m=0.0, **kwargs)


def test_the_path_feature_passes_the_env_specs():
    env = make_graph_env(path_feature=True, far_slots=2)
    try:
        env.set_seed(0)
        check_env_specs(env)
        td = env.reset()
        features = td[K.NODE_GRAPH_FEATURES]
        assert features.shape[-1] == 5
        assert features[int(td[K.CURRENT_NODE]), 4] == 0.0
        active = td[K.NODE_MASK]
        # An open room: every active node is reached, at least as far as in a straight line.
        straight = torch.linalg.norm(td[K.NODE_XY] - td[K.NODE_XY][int(td[K.CURRENT_NODE])],
                                     dim=1)
        assert (features[active, 4] * 10.0 >= straight[active] - 1e-5).all()
        assert (features[active, 4] < 1.0).all() and (features[~active] == 0).all()
    finally:
        env.close()


def test_frontier_first_puts_the_nearest_frontier_explorers_goal_in_the_first_far_slot(
        monkeypatch):
    """Worked example on the open corner office from node 0 at (0.5, 0.5). The frontier is one
    L-shaped cluster along x = 5.9 and y = 5.9 (235 cells, 11.75 m); the candidates within a
    lattice spacing (1 m) of it are the nodes of column x = 5.5 and row y = 5.5. Of those, nodes 5
    at (5.5, 0.5) and 30 at (0.5, 5.5) are nearest along the graph (5 m along the bottom row and
    the left column): the same ``explore_lite`` cost, 3 x 5 - 11.75, so the lower index, 5,
    takes the first far slot (``mixed`` offers 11 and the corner instead). The second slot is
    the best per metre at least 1.5 m from it: 31 (11 lies 1 m from 5)."""
    grid, belief = open_corner_office()
    kwargs = dict(lattice_shape=(6, 6), k=4, sensor_range_m=1.0, unknown_gap_cells=0,
                  far_slots=2, far_separation_m=1.5)
    pose = np.array([0.5, 0.5, 0.0])
    first = GraphAugmentation(grid, far_order="frontier_first", **kwargs).graph_observation(
        belief, pose)
    mixed = GraphAugmentation(grid, **kwargs).graph_observation(belief, pose)
    assert first[K.ACTION_NODES].tolist() == [1, 6, 5, 31]
    assert mixed[K.ACTION_NODES].tolist() == [1, 6, 11, 35]
    assert first[K.ACTION_MASK].all()
    # A second, small cluster (12 frontier cells, 0.6 m, round an unknown block at (3, 1)) next
    # to node 2, 2 m along the bottom row: 3 x 2 - 0.6 = 5.4 against the L's 3 x 5 - 11.75 =
    # 3.25, so node 5 stays first; each node is charged its own cluster's size.
    belief[19:22, 59:62] = UNKNOWN
    two = GraphAugmentation(grid, far_order="frontier_first", **kwargs).graph_observation(
        belief, pose)
    assert two[K.NODE_UTILITY][2] > 0 and two[K.ACTION_NODES].tolist() == [1, 6, 5, 31]
    # A cluster of fewer than 8 cells does not count (here one unknown cell at (4.525, 1.525),
    # 4 frontier cells, and the edges known): the order is mixed's. Counted, it would put its
    # neighbour 9 at (3.5, 1.5) first.
    belief[belief == UNKNOWN] = FREE
    belief[:, -1] = belief[-1, :] = OCCUPIED
    belief[30, 90] = UNKNOWN

    def slots(order: str) -> list[int]:
        return GraphAugmentation(grid, far_order=order, **kwargs).graph_observation(
            belief, pose)[K.ACTION_NODES].tolist()

    assert slots("frontier_first") == slots("mixed") == [1, 6, 16, 4]
    monkeypatch.setattr("rasls.transforms.viewpoint_graph.EXPLORE_LITE_MIN_FRONTIER_CELLS", 1)
    assert slots("frontier_first") == [1, 6, 9, 11]
