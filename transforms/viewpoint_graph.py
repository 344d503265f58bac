"""The viewpoint graph over a belief map, as plain numpy state (no torch, no TorchRL).

:class:`ViewpointGraph` is the paper's graph problem on an occupancy grid:

- *candidates*: a fixed uniform lattice over the map rectangle (cell centres of a ``rows x cols``
  partition of it, 30 x 30 by default). Node ``i`` is lattice index ``i`` (row-major, row = y,
  column = x), stable for the whole episode;
- *nodes*: the candidates whose belief cell is known FREE and not blocked by the inflated
  obstacles (``rasls.navigation.costmap.inflate``; unknown cells blocked);
- *edges*: each node to its ``k`` nearest nodes (Euclidean), kept where the straight segment
  between them crosses no blocked cell of the inflated belief;
- *utility*: the number of frontier cells within sensor range that a node sees along a straight
  line through cells that are not OCCUPIED (unknown cells do not block sight);
- *visited*: nodes within ``visited_radius_m`` of the path driven so far;
- *path* (``path_feature=True``): each node's shortest path from the current node along the
  edges, a column of the node features, so that a policy sees what a target costs to reach
  (behind a wall it costs more than its straight-line distance says);
- *decision slots*: the ``k`` nodes one decision can choose from. The paper's are the current
  node's ``k`` nearest neighbours (``far_slots=0``). With ``far_slots > 0`` the first
  ``k - far_slots`` slots stay the nearest neighbours and the others hold *far targets*: nodes
  beyond the nearest ring that see frontier cells (utility above 0) and that a path of edges
  leads to, ranked by ``far_order`` (:data:`~rasls.config.FAR_ORDERS`; by default the most
  frontier cells per metre of graph path and the most frontier cells in turn), each at least
  ``far_separation_m`` from the ones taken before it (so that they spread over the map's open
  frontiers instead of crowding one); the navigator's A* drives to whichever the policy picks.
  With ``mask_visited_slots`` a slot whose node is visited is invalid while a slot with an
  unvisited node is valid: a visited node sees no frontier (its utility is 0), so a decision
  that targets one reveals nothing where it ends, and a policy could spend its budget between
  two of them.

The geometry runs in the numba kernels of :mod:`rasls.transforms.graph_kernels`, so that a full
rebuild takes a few milliseconds on an office map. After a step the graph is by default updated
incrementally: only the masks near the cells that changed since the previous belief, and the
nodes, neighbour lists, edges and utilities that those changes can affect, are recomputed; the
result equals a full rebuild exactly.

:class:`~rasls.transforms.GraphAugmentation` is the TorchRL transform around it; the replay
buffer rebuilds neighbour lists with :meth:`ViewpointGraph.neighbors_for`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from rasls.config import FAR_ORDERS
from rasls.mapping.cells import FREE, OCCUPIED, UNKNOWN
from rasls.mapping.frontiers import (
    EXPLORE_LITE_DISTANCE_WEIGHT,
    EXPLORE_LITE_MIN_FRONTIER_CELLS,
    EXPLORE_LITE_SIZE_WEIGHT,
    frontier_mask,
)
from rasls.mapping.grid import GridGeometry
from rasls.mapping.kernels import disc_kernel
from rasls.navigation.costmap import fill_unknown_gaps, inflate

from .graph_kernels import (
    batch_knn_kernel,
    edges_kernel,
    graph_distance_kernel,
    knn_kernel,
    utility_kernel,
)

NODE_FEATURE_NAMES: tuple[str, ...] = ("x", "y", "utility", "visited")
"""Columns of :attr:`GraphObservation.node_features` (``path`` follows with ``path_feature``)."""

PATH_FEATURE_NAME = "path"
"""The column ``path_feature=True`` appends: the graph path from the current node."""

PATH_FEATURE_CAP = 4.0
"""The largest value of the path column, in units of ``path_scale_m``; also the value of nodes
that no path of edges reaches from the current node."""


def node_feature_names(path_feature: bool = False) -> tuple[str, ...]:
    """The columns of the graph's node features: :data:`NODE_FEATURE_NAMES`, then
    :data:`PATH_FEATURE_NAME` with ``path_feature``.

    Example:
        >>> node_feature_names(path_feature=True)
        ('x', 'y', 'utility', 'visited', 'path')
    """
    return NODE_FEATURE_NAMES + ((PATH_FEATURE_NAME,) if path_feature else ())


def lattice_positions(grid: GridGeometry, lattice_shape: tuple[int, int]) -> np.ndarray:
    """Float64 ``[rows * cols, 2]``: ``(x, y)`` metres of the lattice candidates, row-major.

    The centres of a ``rows x cols`` partition of the grid's rectangle (row = y, column = x).

    Example:
        >>> g = GridGeometry(0.0, 0.0, 0.05, 20, 40)  # 2 m x 1 m
        >>> lattice_positions(g, (2, 2)).tolist()
        [[0.5, 0.25], [1.5, 0.25], [0.5, 0.75], [1.5, 0.75]]
    """
    rows, cols = lattice_shape
    sx, sy = grid.size_m
    xs = grid.origin_x_m + (np.arange(cols) + 0.5) * (sx / cols)
    ys = grid.origin_y_m + (np.arange(rows) + 0.5) * (sy / rows)
    gx, gy = np.meshgrid(xs, ys)
    return np.stack([gx.ravel(), gy.ravel()], axis=1)


def sorted_offsets(lattice_shape: tuple[int, int], spacing_xy: tuple[float, float]) -> np.ndarray:
    """Int64 ``[O, 2]`` lattice offsets ``(drow, dcol)`` but ``(0, 0)``, nearest first; ties by
    ``drow`` then ``dcol`` (for any node: by the neighbour's lattice index)."""
    rows, cols = lattice_shape
    dr, dc = np.mgrid[-(rows - 1):rows, -(cols - 1):cols]
    dr, dc = dr.ravel(), dc.ravel()
    sx, sy = spacing_xy
    unit = min(sx, sy)
    # Rounded so that equal distances compare equal (e.g. (3, 4) and (5, 0) on a square lattice).
    d2 = np.round((dr * (sy / unit)) ** 2 + (dc * (sx / unit)) ** 2, 9)
    order = np.lexsort((dc, dr, d2))
    offsets = np.stack([dr[order], dc[order]], axis=1).astype(np.int64)
    return np.ascontiguousarray(offsets[1:])  # offsets[0] is (0, 0)


def distance_to_polyline(points: np.ndarray, path: np.ndarray) -> np.ndarray:
    """Float64 ``[N]``: distance of each point ``[N, 2]`` to the polyline ``path`` ``[P, 2]``
    (``P >= 1``; one point is a degenerate segment), over all its segments at once.

    Example:
        >>> path = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]])
        >>> distance_to_polyline(np.array([[1.0, 1.0], [3.0, 1.0], [-1.0, 0.0]]), path).tolist()
        [1.0, 1.0, 1.0]
    """
    if len(path) == 1:
        path = np.concatenate([path, path])
    a, ab = path[:-1], np.diff(path, axis=0)                       # [S, 2]
    denom = (ab * ab).sum(axis=1)
    rel = points[:, None, :] - a[None]                             # [N, S, 2]
    t = np.clip((rel * ab).sum(axis=2) / np.where(denom > 0.0, denom, 1.0), 0.0, 1.0)
    gap = rel - t[..., None] * ab
    return np.sqrt((gap * gap).sum(axis=2).min(axis=1))


@dataclass(frozen=True, eq=False)
class GraphObservation:
    """The graph for one belief and pose, with ``N`` lattice candidates and ``k`` slots.

    Attributes:
        node_xy: float32 ``[N, 2]`` candidate positions, metres (fixed).
        node_mask: bool ``[N]`` active nodes (cell known FREE, not blocked after inflation).
        neighbors: int64 ``[N, k]`` for an active node its ``k`` nearest active nodes, nearest
            first (equal distances: lower lattice index first); padding (slots beyond the other
            active nodes, every slot of an inactive node) holds the node's own index.
        neighbor_mask: bool ``[N, k]`` the slots that are edges (a real neighbour whose straight
            segment crosses no blocked cell of the inflated belief).
        node_utility: float32 ``[N]`` frontier cells within sensor range seen from the node; 0
            for inactive and visited nodes and below ``min_utility``.
        node_visited: bool ``[N]`` candidates within ``visited_radius_m`` of the driven path.
        current_node: the active node nearest the robot (the nearest candidate when none is).
        action_nodes: int64 ``[k]`` the nodes of the decision slots: the current node's
            nearest neighbours, then (``far_slots > 0``) the far targets; an empty far slot
            holds the current node.
        action_mask: bool ``[k]`` the valid decision slots, never empty (see
            :class:`~rasls.transforms.GraphAugmentation`); with ``mask_visited_slots``, no
            visited node's slot while an unvisited node's is valid.
        node_features: float32 ``[N, F]`` (:attr:`ViewpointGraph.feature_names`): ``(x, y)``
            normalised to ``[0, 1]`` over the map, ``utility / utility_scale``, visited flag and,
            with ``path_feature``, the graph path from the current node over ``path_scale_m``
            (at most :data:`PATH_FEATURE_CAP`, which nodes no path of edges reaches get); all
            zeros for inactive nodes.
    """

    node_xy: np.ndarray
    node_mask: np.ndarray
    neighbors: np.ndarray
    neighbor_mask: np.ndarray
    node_utility: np.ndarray
    node_visited: np.ndarray
    current_node: int
    action_nodes: np.ndarray
    action_mask: np.ndarray
    node_features: np.ndarray


class ViewpointGraph:
    """The viewpoint graph of one episode on a belief map (see the module docstring).

    Stateful: the visited set, the previous pose and, for the incremental update, the previous
    belief with the graph derived from it. :meth:`reset` clears it, so the first observation of
    an episode is always a full rebuild.

    *Incremental update* (``incremental=True``): the cells where the belief differs from the
    previous one give a bounding box; the blocked (inflated), frontier and occupied masks are
    recomputed in that box enlarged by the inflation and gap-closing reach (computed on a window
    larger still and its inner part written back). Node activity is recomputed for the lattice
    nodes in that window; neighbour lists for nodes whose activity flipped and for active nodes
    with a flipped node no farther than their current ``k``-th neighbour; edges for those nodes
    and for every node with a real segment whose cells' bounding box meets the box of cells whose
    blocked status changed; utilities (counts cached per node) for nodes within sensor range (plus
    a cell) of the box of cells whose frontier or occupied status changed, and for nodes that
    become active and unvisited without a current count. The visited set depends on the pose
    only. ``last_recomputed`` holds, after each observation, bool ``[N]`` masks of the nodes
    recomputed in that call under ``"activity"``, ``"neighbors"``, ``"edges"`` and
    ``"utility"`` (all nodes, or all active unvisited ones for ``"utility"``, after a rebuild).
    ``incremental=False`` rebuilds everything at every step through the same code.

    Args:
        grid: the belief map's geometry.
        lattice_shape: ``(rows, cols)`` of the candidate lattice, each at least 2.
        k: neighbour slots per node, ``1 <= k < rows * cols``.
        robot_radius_m, inflation_margin_m: obstacle inflation for nodes and edges, metres.
        unknown_gap_cells: unknown slivers closed before blocking unknown cells and finding
            frontiers (see :func:`rasls.navigation.costmap.fill_unknown_gaps`), cells.
        sensor_range_m: utility range, metres.
        min_utility: utilities below it (frontier cells) become 0.
        utility_scale: divisor of the utility feature (frontier cells that make it 1).
        visited_radius_m: distance from the driven path within which a node counts as visited.
        far_slots: decision slots (of the ``k``) that hold far targets instead of nearest
            neighbours; 0 (the paper's design): all ``k`` are nearest neighbours.
        far_separation_m: least distance between two far targets, metres.
        far_order: how far targets are ranked, one of :data:`FAR_ORDERS`.
        path_feature: append the graph path from the current node to the node features.
        path_scale_m: the path that makes that feature 1, metres.
        mask_visited_slots: make the slots of visited nodes invalid while a slot of an
            unvisited node is valid.
        incremental: update the graph from the previous step's (default) rather than rebuilding
            it; both give the same observations.
        owner: the name error messages start with.

    Example:
        >>> from rasls.mapping import FREE, OCCUPIED
        >>> grid = GridGeometry(0.0, 0.0, 0.05, 60, 60)  # a 3 m x 3 m free room, walls around
        >>> belief = np.full((60, 60), FREE, np.uint8)
        >>> belief[[0, -1], :] = OCCUPIED; belief[:, [0, -1]] = OCCUPIED
        >>> graph = ViewpointGraph(grid, lattice_shape=(6, 6), k=4)  # candidates 0.5 m apart
        >>> obs = graph.observe(belief, np.array([0.8, 0.8, 0.0]))
        >>> int(obs.node_mask.sum()), obs.current_node  # the outer ring is inflated
        (16, 7)
        >>> obs.neighbors[7].tolist(), obs.action_mask.tolist()
        ([8, 13, 14, 9], [True, True, True, True])
    """

    def __init__(
        self,
        grid: GridGeometry,
        lattice_shape: Sequence[int] = (30, 30),
        k: int = 20,
        *,
        robot_radius_m: float = 0.22,
        inflation_margin_m: float = 0.05,
        unknown_gap_cells: int = 1,
        sensor_range_m: float = 3.5,
        min_utility: float = 0.0,
        utility_scale: float = 100.0,
        visited_radius_m: float = 0.5,
        far_slots: int = 0,
        far_separation_m: float = 1.5,
        far_order: str = "mixed",
        path_feature: bool = False,
        path_scale_m: float = 10.0,
        mask_visited_slots: bool = False,
        incremental: bool = True,
        owner: str = "ViewpointGraph",
    ) -> None:
        self.owner = owner
        lattice_shape = tuple(int(v) for v in lattice_shape)
        if len(lattice_shape) != 2 or min(lattice_shape) < 2:
            raise ValueError(f"{owner}: lattice_shape must be two dimensions >= 2, "
                             f"got {lattice_shape}")
        n = lattice_shape[0] * lattice_shape[1]
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 1 <= k < n:
            raise ValueError(f"{owner}: k must be an integer with 1 <= k < {n} "
                             f"(the number of candidates), got {k!r}")
        for name, value in (("robot_radius_m", robot_radius_m),
                            ("inflation_margin_m", inflation_margin_m),
                            ("min_utility", min_utility)):
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{owner}: {name} must be finite and >= 0, got {value}")
        if isinstance(far_slots, bool) or not isinstance(far_slots, (int, np.integer)) \
                or not 0 <= far_slots < k:
            raise ValueError(f"{owner}: far_slots must be an integer with 0 <= far_slots < k "
                             f"= {k} (at least one nearest-neighbour slot), got {far_slots!r}")
        for name, value in (("sensor_range_m", sensor_range_m),
                            ("utility_scale", utility_scale),
                            ("visited_radius_m", visited_radius_m),
                            ("far_separation_m", far_separation_m),
                            ("path_scale_m", path_scale_m)):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{owner}: {name} must be finite and > 0, got {value}")
        if far_order not in FAR_ORDERS:
            raise ValueError(f"{owner}: far_order must be one of {FAR_ORDERS}, got {far_order!r}")
        if not isinstance(unknown_gap_cells, (int, np.integer)) or unknown_gap_cells < 0:
            raise ValueError(f"{owner}: unknown_gap_cells must be an integer >= 0, "
                             f"got {unknown_gap_cells!r}")
        self.grid = grid
        self.lattice_shape = lattice_shape
        self.num_nodes = n
        self.k = int(k)
        self.robot_radius_m = float(robot_radius_m)
        self.inflation_margin_m = float(inflation_margin_m)
        self.unknown_gap_cells = int(unknown_gap_cells)
        self.sensor_range_m = float(sensor_range_m)
        self.min_utility = float(min_utility)
        self.utility_scale = float(utility_scale)
        self.visited_radius_m = float(visited_radius_m)
        self.far_slots = int(far_slots)
        self.far_separation_m = float(far_separation_m)
        self.far_order = far_order
        self.path_feature = bool(path_feature)
        self.path_scale_m = float(path_scale_m)
        self.mask_visited_slots = bool(mask_visited_slots)
        self.feature_names = node_feature_names(self.path_feature)

        rows, cols = lattice_shape
        sx, sy = grid.size_m
        self._node_xy = lattice_positions(grid, lattice_shape)
        origin = np.array([grid.origin_x_m, grid.origin_y_m])
        self._node_g = np.ascontiguousarray((self._node_xy - origin) / grid.resolution_m)
        rc = grid.world_to_cell(self._node_xy)
        rc[:, 0] = np.clip(rc[:, 0], 0, grid.height_cells - 1)
        rc[:, 1] = np.clip(rc[:, 1], 0, grid.width_cells - 1)
        self._node_flat = rc[:, 0] * grid.width_cells + rc[:, 1]
        self._offsets = sorted_offsets(lattice_shape, (sx / cols, sy / rows))
        self._xy_norm = (self._node_xy - origin) / np.array([sx, sy])
        self._spacing_m = max(sx / cols, sy / rows)
        self._node_rc = rc
        # The cells the segment walks start and end in (rows, columns of the floored positions).
        self._seg_rc = np.floor(self._node_g[:, ::-1]).astype(np.int64)
        self._visited = np.zeros(n, dtype=bool)
        self._prev_xy: np.ndarray | None = None
        self.last: GraphObservation | None = None
        self.incremental = bool(incremental)
        self._prev_belief: np.ndarray | None = None
        self.last_recomputed: dict[str, np.ndarray] = {}

    def check_inputs(self, belief: np.ndarray, pose: np.ndarray, belief_name: str = "belief",
                     pose_name: str = "pose") -> tuple[np.ndarray, np.ndarray]:
        """``belief`` (``uint8 [H, W]`` on the grid) as a C-contiguous array and ``pose``
        (``[3]``, metres and radians) as float64; the names are used in the messages.

        Raises:
            ValueError: a wrong shape or dtype, or a non-finite position.
        """
        shape = tuple(self.grid.shape)
        if tuple(belief.shape) != shape:
            raise ValueError(f"{self.owner}: {belief_name!r} must have shape {shape} (the grid's "
                             f"[H, W], unbatched), got {tuple(belief.shape)}")
        if belief.dtype != np.uint8:
            raise ValueError(f"{self.owner}: {belief_name!r} must be uint8 of shape {shape}, got "
                             f"dtype {belief.dtype}")
        if tuple(pose.shape) != (3,):
            raise ValueError(f"{self.owner}: {pose_name!r} must have shape (3,) (x, y, yaw), got "
                             f"{tuple(pose.shape)}")
        pose = np.asarray(pose, dtype=np.float64)
        if not np.all(np.isfinite(pose[:2])):
            raise ValueError(f"{self.owner}: {pose_name!r} must be finite, got {pose.tolist()}")
        return np.ascontiguousarray(belief), pose

    def update_visited(self, xy: np.ndarray, path_xy: np.ndarray | None = None) -> None:
        """Mark the nodes near the path driven since the last call: ``path_xy`` ``[P, 2]`` when
        the environment reports it, else the straight segment from the previous pose."""
        if path_xy is None or len(path_xy) == 0:
            start = xy if self._prev_xy is None else self._prev_xy
            path_xy = np.stack([start, xy])
        # Only unvisited candidates inside the path's bounding box enlarged by the radius.
        lo = path_xy.min(axis=0) - self.visited_radius_m
        hi = path_xy.max(axis=0) + self.visited_radius_m
        near = np.flatnonzero(~self._visited & np.all((self._node_xy >= lo)
                                                       & (self._node_xy <= hi), axis=1))
        if near.size:
            d = distance_to_polyline(self._node_xy[near], path_xy)
            self._visited[near[d <= self.visited_radius_m]] = True
        self._prev_xy = xy.copy()

    def _influence_cells(self) -> int:
        """Cells beyond which a belief change cannot alter the blocked or the frontier mask.

        The inflation reaches the disc kernel's half-width; the unknown-gap closing (a dilation
        and an erosion by ``unknown_gap_cells``) reaches ``2 * unknown_gap_cells`` and the frontier
        test one cell further; one more cell of margin.
        """
        radius_cells = (self.robot_radius_m + self.inflation_margin_m) / self.grid.resolution_m
        half = disc_kernel(radius_cells).shape[0] // 2
        return max(half, 2 * self.unknown_gap_cells + 1) + 1

    def _refresh_maps(self, belief: np.ndarray, window: tuple[int, int, int, int]
                      ) -> tuple[np.ndarray, np.ndarray]:
        """Recompute the blocked, frontier and occupied masks inside ``window``.

        ``window`` ``(r0, r1, c0, c1)`` must cover every cell whose masks can change. The masks
        are computed on the window enlarged by :meth:`_influence_cells` (clipped to the grid, whose
        own edge the kernels treat like the full map does) and its inner part written back, so
        the result equals a computation on the whole belief. Returns the bool masks (window-sized)
        of cells whose blocked status changed and of cells whose frontier or occupied status
        changed.
        """
        h, w = belief.shape
        r0, r1, c0, c1 = window
        m = self._influence_cells()
        e0, e1, f0, f1 = max(r0 - m, 0), min(r1 + m, h), max(c0 - m, 0), min(c1 + m, w)
        sub = np.ascontiguousarray(belief[e0:e1, f0:f1])
        sub_grid = GridGeometry(0.0, 0.0, self.grid.resolution_m, e1 - e0, f1 - f0)
        # ``inflate`` with unknown cells blocked, but sharing the gap filling with the frontiers.
        planning = fill_unknown_gaps(sub, self.unknown_gap_cells)
        blocked = inflate(sub, sub_grid, self.robot_radius_m, self.inflation_margin_m,
                          unknown_is_free=True) | (planning == UNKNOWN)
        frontier = frontier_mask(planning)
        inner = (slice(r0 - e0, r1 - e0), slice(c0 - f0, c1 - f0))
        win = (slice(r0, r1), slice(c0, c1))
        blocked, frontier = blocked[inner], frontier[inner]
        occupied = belief[win] == OCCUPIED
        blocked_changed = blocked != self._blocked[win]
        seen_changed = (frontier != self._frontier[win]) | (occupied != self._occupied[win])
        self._blocked[win] = blocked
        self._frontier[win] = frontier
        self._occupied[win] = occupied
        return blocked_changed, seen_changed

    @staticmethod
    def _bbox(mask: np.ndarray, r_off: int, c_off: int) -> tuple[int, int, int, int] | None:
        """``(r0, r1, c0, c1)`` (half-open, offset) of the ``True`` cells, or ``None``."""
        rows = np.flatnonzero(mask.any(axis=1))
        if rows.size == 0:
            return None
        cols = np.flatnonzero(mask.any(axis=0))
        return (int(rows[0]) + r_off, int(rows[-1]) + 1 + r_off,
                int(cols[0]) + c_off, int(cols[-1]) + 1 + c_off)

    def update(self, belief: np.ndarray) -> None:
        """Bring the graph state up to date with ``belief``.

        A full rebuild on the first call after a reset (or always without ``incremental``);
        otherwise only what the cells that differ from the previous belief can change is
        recomputed (see the class docstring). Records the recomputed nodes in
        ``last_recomputed``.
        """
        n, k = self.num_nodes, self.k
        rows, cols = self.lattice_shape
        h, w = belief.shape
        full = not self.incremental or self._prev_belief is None
        if full:
            self._blocked = np.zeros((h, w), dtype=bool)
            self._frontier = np.zeros((h, w), dtype=bool)
            self._occupied = np.zeros((h, w), dtype=bool)
            self._active = np.zeros(n, dtype=bool)
            self._neighbors = np.repeat(np.arange(n, dtype=np.int64)[:, None], k, axis=1)
            self._real = np.zeros((n, k), dtype=bool)
            self._edge = np.zeros((n, k), dtype=bool)
            self._raw_utility = np.zeros(n, dtype=np.int64)
            self._utility_valid = np.zeros(n, dtype=bool)
            window: tuple[int, int, int, int] | None = (0, h, 0, w)
        else:
            changed = self._bbox(belief != self._prev_belief, 0, 0)
            if changed is None:
                window = None
            else:
                m = self._influence_cells()
                window = (max(changed[0] - m, 0), min(changed[1] + m, h),
                          max(changed[2] - m, 0), min(changed[3] + m, w))
        self._prev_belief = belief.copy()
        in_window, knn, edges = (np.zeros(n, dtype=bool) for _ in range(3))
        if window is not None:
            r0, r1, c0, c1 = window
            blocked_changed, seen_changed = self._refresh_maps(belief, window)
            nr, nc = self._node_rc[:, 0], self._node_rc[:, 1]
            in_window = (nr >= r0) & (nr < r1) & (nc >= c0) & (nc < c1)
            idx = np.flatnonzero(in_window)
            flat = self._node_flat[idx]
            new_active = (belief.reshape(-1)[flat] == FREE) & ~self._blocked.reshape(-1)[flat]
            flipped = idx[new_active != self._active[idx]]
            self._active[idx] = new_active
            # k-NN lists: a node's list changes only when its own activity flips or a flipped
            # node lies no farther than its current k-th neighbour (any, if it has fewer).
            if full:
                knn = np.ones(n, dtype=bool)
            else:
                knn = np.zeros(n, dtype=bool)
                if flipped.size:
                    cand = np.flatnonzero(self._active)
                    last = self._neighbors[cand, k - 1]
                    kth2 = np.where(self._real[cand, k - 1],
                                    ((self._node_xy[cand] - self._node_xy[last]) ** 2).sum(axis=1),
                                    np.inf)
                    fx, fy = self._node_xy[flipped, 0], self._node_xy[flipped, 1]
                    d2 = (self._node_xy[cand, 0, None] - fx) ** 2 \
                        + (self._node_xy[cand, 1, None] - fy) ** 2
                    knn[cand[(d2 <= kth2[:, None] * (1 + 1e-9) + 1e-12).any(axis=1)]] = True
                    knn[flipped] = True
            knn_kernel(self._active.reshape(rows, cols), self._offsets, k,
                        np.flatnonzero(knn).astype(np.int64), self._neighbors, self._real)
            # Edges: the new lists, and every real segment whose cells' bounding box meets the
            # bounding box of the cells whose blocked status changed.
            edges = knn.copy()
            bb = self._bbox(blocked_changed, r0, c0)
            if bb is not None and not full:
                rows_with = np.flatnonzero(self._real[:, 0])  # nodes with a real slot
                sr, sc = self._seg_rc[:, 0], self._seg_rc[:, 1]
                ri, ci = sr[rows_with, None], sc[rows_with, None]
                nb = self._neighbors[rows_with]
                rj, cj = sr[nb], sc[nb]
                meets = (np.minimum(ri, rj) < bb[1]) & (np.maximum(ri, rj) >= bb[0]) \
                    & (np.minimum(ci, cj) < bb[3]) & (np.maximum(ci, cj) >= bb[2])
                edges[rows_with[(meets & self._real[rows_with]).any(axis=1)]] = True
            edges_kernel(self._blocked, self._node_g, self._neighbors, self._real,
                          np.flatnonzero(edges).astype(np.int64), self._edge)
            # Utilities go stale within sensor range (plus a cell) of a cell whose frontier or
            # occupied status changed: the rectangle around those cells, in cell units.
            bb = self._bbox(seen_changed, r0, c0)
            if bb is not None:
                gx, gy = self._node_g[:, 0], self._node_g[:, 1]
                dx = np.maximum(np.maximum(bb[2] - gx, gx - bb[3]), 0.0)
                dy = np.maximum(np.maximum(bb[0] - gy, gy - bb[1]), 0.0)
                reach = self.sensor_range_m / self.grid.resolution_m + 1.0
                self._utility_valid &= dx * dx + dy * dy > reach * reach
        need = np.flatnonzero(self._active & ~self._visited & ~self._utility_valid)
        if need.size:
            flat = np.flatnonzero(self._frontier)  # row-major, as np.argwhere
            frontier_rc = np.stack(np.divmod(flat, w), axis=1).astype(np.int64)
            if frontier_rc.size:
                utility_kernel(self._occupied, self._node_g, need.astype(np.int64),
                                frontier_rc, self.sensor_range_m / self.grid.resolution_m,
                                self._raw_utility)
            else:
                self._raw_utility[need] = 0
            self._utility_valid[need] = True
        utility_mask = np.zeros(n, dtype=bool)
        utility_mask[need] = True
        self.last_recomputed = {"activity": in_window, "neighbors": knn, "edges": edges,
                                "utility": utility_mask}

    def observe(self, belief: np.ndarray, pose: np.ndarray, path_xy: np.ndarray | None = None
                ) -> GraphObservation:
        """The graph for one belief (``uint8 [H, W]``) and pose (``[3]``, metres, radians);
        also marks as visited the nodes near the path driven since the last call (``path_xy``
        ``[P, 2]`` metres, or the straight segment from the previous pose).

        :meth:`reset` starts a new episode (and makes the next call rebuild the graph).
        """
        belief, pose = self.check_inputs(belief, pose)
        xy = pose[:2]
        self.update_visited(xy, None if path_xy is None
                            else np.asarray(path_xy, dtype=np.float64).reshape(-1, 2))
        n = self.num_nodes
        self.update(belief)
        active = self._active.copy()
        utility = np.where(active & ~self._visited, self._raw_utility, 0).astype(np.float64)
        utility[utility < self.min_utility] = 0.0

        d2 = ((self._node_xy - xy) ** 2).sum(axis=1)
        if active.any():
            current = int(np.flatnonzero(active)[np.argmin(d2[active])])
        else:
            current = int(np.argmin(d2))
        path_m = self._path_lengths(current) if self.far_slots or self.path_feature else None
        action_nodes, action_mask = self._decision_slots(current, active, utility, path_m)

        features = np.zeros((n, len(self.feature_names)), dtype=np.float32)
        features[:, :2] = self._xy_norm
        features[:, 2] = utility / self.utility_scale
        features[:, 3] = self._visited
        if self.path_feature:
            features[:, 4] = np.minimum(path_m / self.path_scale_m, PATH_FEATURE_CAP)
        features[~active] = 0.0
        self.last = GraphObservation(
            node_xy=self._node_xy.astype(np.float32), node_mask=active,
            neighbors=self._neighbors.copy(), neighbor_mask=self._edge.copy(),
            node_utility=utility.astype(np.float32), node_visited=self._visited.copy(),
            current_node=current, action_nodes=action_nodes, action_mask=action_mask,
            node_features=features)
        return self.last

    def _path_lengths(self, current: int, links: np.ndarray | None = None) -> np.ndarray:
        """Float64 ``[N]``: shortest paths (metres) from ``current`` along ``links`` (by
        default the edges), ``inf`` where none leads."""
        distance = np.empty(self.num_nodes, dtype=np.float64)
        graph_distance_kernel(self._node_xy, self._neighbors,
                              self._edge if links is None else links, current, distance)
        return distance

    def _decision_slots(self, current: int, active: np.ndarray, utility: np.ndarray,
                        path_m: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """``(action_nodes [k], action_mask [k])`` of the current node (see the module
        docstring and :class:`GraphObservation`); ``path_m`` the paths along the edges from
        ``current`` (needed with far slots).

        The nearest slots are valid where they are edges. When no slot at all is valid, the
        current node's real nearest neighbours are (the navigator plans around what lies
        between), and when it has none, slot 0 alone, which then holds the node itself. With
        ``mask_visited_slots``, the valid slots that hold visited nodes are then made invalid
        unless every valid slot holds one.
        """
        k, near = self.k, self.k - self.far_slots
        nodes = np.full(k, current, dtype=np.int64)
        nodes[:near] = self._neighbors[current, :near]
        mask = np.zeros(k, dtype=bool)
        mask[:near] = self._edge[current, :near]
        if self.far_slots:
            far = self._far_targets(current, active, utility, path_m)
            nodes[near:near + far.size] = far
            mask[near:near + far.size] = True
        if not mask.any():
            mask[:near] = self._real[current, :near]
            if not mask.any():
                mask[0] = True
        if self.mask_visited_slots:
            unvisited = mask & ~self._visited[nodes]
            if unvisited.any():
                mask = unvisited
        return nodes, mask

    def _far_targets(self, current: int, active: np.ndarray, utility: np.ndarray,
                     path_m: np.ndarray) -> np.ndarray:
        """Int64 ``[<= far_slots]``: the far targets of the current node in ``far_order``
        (the most frontier cells per metre of graph path, the most frontier cells, or the two
        in turn, after the nearest frontier's node with ``frontier_first``; ties: nearer along
        the graph, then lower index), each at least
        ``far_separation_m`` from those before it. Candidates are active nodes with utility
        above 0 that a path of edges leads to from ``current`` and that lie beyond its farthest
        real nearest slot (which the nearest slots cover).

        When no such node is led to by edges (the current node's edges close a pocket: a door
        that no straight segment between two lattice nodes passes through, for one), the
        candidates are those a path of real nearest-neighbour links leads to, collisions
        unchecked, as for the nearest slots when none is valid: the navigator plans around what
        lies between, and without this a policy in such a pocket could never leave it."""
        xy = self._node_xy
        near = self.k - self.far_slots
        ring = self._neighbors[current, :near][self._real[current, :near]]
        reach2 = float(((xy[ring] - xy[current]) ** 2).sum(axis=1).max()) if ring.size else 0.0
        away2 = ((xy - xy[current]) ** 2).sum(axis=1)
        useful_far = active & (utility > 0) & (away2 > reach2 * (1 + 1e-9))
        distance = path_m
        candidates = np.flatnonzero(useful_far & np.isfinite(distance))
        if not candidates.size:
            distance = self._path_lengths(current, self._real)
            candidates = np.flatnonzero(useful_far & np.isfinite(distance))
        seen = utility[candidates].astype(np.float64)
        by_utility = candidates[np.lexsort((candidates, distance[candidates], -seen))]
        # > 0: every candidate lies beyond the ring
        per_metre = seen / distance[candidates]
        by_per_metre = candidates[np.lexsort((candidates, distance[candidates], -per_metre))]
        if self.far_order == "frontier_first":
            queues = [self._nearest_frontier_node(candidates, distance), by_per_metre,
                      by_utility]
        else:
            queues = {"utility": [by_utility], "utility_per_metre": [by_per_metre],
                      "mixed": [by_per_metre, by_utility]}[self.far_order]
        return self._spread(queues)

    def _nearest_frontier_node(self, candidates: np.ndarray, path_m: np.ndarray) -> np.ndarray:
        """Int64 ``[<= 1]``: of ``candidates``, the node where a nearest-frontier explorer
        would drive, as near as the lattice gets: among the candidates within one lattice
        spacing of a cell of a frontier cluster of at least
        :data:`~rasls.mapping.frontiers.EXPLORE_LITE_MIN_FRONTIER_CELLS` cells, the one of least
        ``explore_lite`` cost, ``EXPLORE_LITE_DISTANCE_WEIGHT`` times its graph path
        (``path_m``, metres) minus ``EXPLORE_LITE_SIZE_WEIGHT`` times the size of the cluster of
        its nearest frontier cell (cells times the cell side, metres); ties: the lower index.
        Empty when no candidate lies next to such a cluster."""
        _, labels, stats, _ = cv2.connectedComponentsWithStats(
            self._frontier.view(np.uint8), connectivity=8, ltype=cv2.CV_32S)
        sizes = stats[:, cv2.CC_STAT_AREA].copy()
        sizes[0] = 0  # label 0 is everything but the frontier
        large = sizes >= EXPLORE_LITE_MIN_FRONTIER_CELLS
        if not large[1:].any() or candidates.size == 0:
            return np.zeros(0, dtype=np.int64)
        # Distance from every cell to the nearest cell of a large cluster, and that cell.
        away = np.ascontiguousarray(~large[labels], dtype=np.uint8)
        cells, nearest = cv2.distanceTransformWithLabels(away, cv2.DIST_L2, cv2.DIST_MASK_5,
                                                         labelType=cv2.DIST_LABEL_PIXEL)
        flat = self._node_flat[candidates]
        near = cells.reshape(-1)[flat] * self.grid.resolution_m <= self._spacing_m
        if not near.any():
            return np.zeros(0, dtype=np.int64)
        nodes, flat = candidates[near], flat[near]
        # DIST_LABEL_PIXEL numbers the zero cells (those of large clusters) from 1 in raster
        # order.
        cluster_cells = np.flatnonzero(away.reshape(-1) == 0)
        cluster = labels.reshape(-1)[cluster_cells[nearest.reshape(-1)[flat] - 1]]
        cost = (EXPLORE_LITE_DISTANCE_WEIGHT * path_m[nodes]
                - EXPLORE_LITE_SIZE_WEIGHT * sizes[cluster] * self.grid.resolution_m)
        return nodes[np.lexsort((nodes, cost))][:1]

    def _spread(self, queues: list[np.ndarray]) -> np.ndarray:
        """Int64 ``[<= far_slots]``: nodes taken from the ranked ``queues`` in turn (the best
        remaining of each), skipping any closer than ``far_separation_m`` to one taken."""
        xy = self._node_xy
        separation2 = self.far_separation_m ** 2
        picked: list[int] = []

        def apart(node: int) -> bool:
            return not picked or bool((((xy[picked] - xy[node]) ** 2).sum(axis=1)
                                       >= separation2).all())

        # A node skipped as too close stays too close, so each queue is walked once.
        pending = [iter(queue.tolist()) for queue in queues]
        while pending and len(picked) < self.far_slots:
            for queue in list(pending):
                node = next((n for n in queue if apart(n)), None)
                if node is None:
                    pending.remove(queue)
                    continue
                picked.append(node)
                if len(picked) == self.far_slots:
                    break
        return np.asarray(picked, dtype=np.int64)

    def neighbors_for(self, node_mask: np.ndarray) -> np.ndarray:
        """Int64 ``[..., N, k]``: the ``neighbors`` entry this transform gives for the active
        nodes ``node_mask`` (bool ``[..., N]``); the k-nearest lists depend on the active set
        and the lattice alone, so stored observations need not keep them."""
        mask = np.asarray(node_mask, dtype=bool)
        if mask.shape[-1:] != (self.num_nodes,):
            raise ValueError(f"ViewpointGraph.neighbors_for: node_mask must be [..., "
                             f"{self.num_nodes}], got {mask.shape}")
        batch = mask.shape[:-1]
        active = np.ascontiguousarray(mask.reshape(-1, *self.lattice_shape))
        out = np.empty((active.shape[0], self.num_nodes, self.k), dtype=np.int64)
        batch_knn_kernel(active, self._offsets, self.k, out)
        return out.reshape(*batch, self.num_nodes, self.k)

    def reset(self) -> None:
        """Forget the visited set, the previous pose and the previous belief (a new episode).

        New arrays, not cleared ones: a copy of the graph must never share its state.
        """
        self._visited = np.zeros(self.num_nodes, dtype=bool)
        self._prev_xy = None
        self.last = None
        self._prev_belief = None

    def copy(self) -> ViewpointGraph:
        """A graph with the same parameters and a fresh episode state."""
        return ViewpointGraph(
            self.grid, self.lattice_shape, self.k, robot_radius_m=self.robot_radius_m,
            inflation_margin_m=self.inflation_margin_m, unknown_gap_cells=self.unknown_gap_cells,
            sensor_range_m=self.sensor_range_m, min_utility=self.min_utility,
            utility_scale=self.utility_scale, visited_radius_m=self.visited_radius_m,
            far_slots=self.far_slots, far_separation_m=self.far_separation_m,
            far_order=self.far_order, path_feature=self.path_feature,
            path_scale_m=self.path_scale_m, mask_visited_slots=self.mask_visited_slots,
            incremental=self.incremental, owner=self.owner)

    def __repr__(self) -> str:
        return (f"{type(self).__name__}(lattice_shape={self.lattice_shape}, k={self.k}, "
                f"far_slots={self.far_slots}, far_order={self.far_order!r}, "
                f"path_feature={self.path_feature}, "
                f"mask_visited_slots={self.mask_visited_slots}, grid={self.grid.shape})")
