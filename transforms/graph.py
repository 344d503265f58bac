"""The viewpoint graph over a belief map, and the action that picks a neighbour on it.

:class:`GraphAugmentation` turns any TorchRL environment that emits a trinary belief map and a pose
(and takes a waypoint in metres as its action) into the paper's graph problem:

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
- *action*: a slot ``0..k-1`` of the current node's neighbour list; the inverse transform turns it
  into the waypoint the environment expects.

The geometry runs in three small numba kernels (the k-nearest search over lattice offsets, the
edge segments, the frontier lines of sight) so that a full rebuild takes a few milliseconds on an
office map. After a step the graph is by default updated incrementally: only the masks near the
cells that changed since the previous belief, and the nodes, neighbour lists, edges and utilities
that those changes can affect, are recomputed; the result equals a full rebuild exactly.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numba
import numpy as np
import torch
from tensordict import TensorDictBase
from torchrl.data import Binary, Bounded, Categorical, Composite, TensorSpec
from torchrl.envs.transforms import Transform

from rasls.mapping.cells import FREE, OCCUPIED, UNKNOWN
from rasls.mapping.frontiers import frontier_mask
from rasls.mapping.grid import GridGeometry
from rasls.mapping.kernels import disc_kernel
from rasls.mapping.occupancy import walk_start, walk_step
from rasls.navigation.costmap import fill_unknown_gaps, inflate

from . import keys as K

NODE_FEATURE_NAMES: tuple[str, ...] = ("x", "y", "utility", "visited")
"""Columns of ``NODE_FEATURES``."""


@numba.njit(cache=True, nogil=True)
def _knn_kernel(active: np.ndarray, offsets: np.ndarray, k: int, nodes: np.ndarray,
                neighbors: np.ndarray, real: np.ndarray) -> None:
    """For the lattice nodes ``nodes``, their ``k`` nearest active nodes.

    ``active`` is bool ``[rows, cols]``; ``offsets`` int64 ``[O, 2]`` lattice offsets
    ``(drow, dcol)`` sorted by metric distance (ties: by row, then column, i.e. by lattice index),
    without ``(0, 0)``. Rewrites rows ``nodes`` of ``neighbors`` ``[N, k]`` (lattice indices; the
    node's own index as padding, and in every slot of an inactive node) and of ``real`` (``True``
    where a slot holds another node).
    """
    rows, cols = active.shape
    for m in range(nodes.shape[0]):
        i = nodes[m]
        r = i // cols
        c = i % cols
        for s in range(k):
            neighbors[i, s] = i
            real[i, s] = False
        if not active[r, c]:
            continue
        n = 0
        for o in range(offsets.shape[0]):
            rr = r + offsets[o, 0]
            cc = c + offsets[o, 1]
            if rr < 0 or rr >= rows or cc < 0 or cc >= cols or not active[rr, cc]:
                continue
            neighbors[i, n] = rr * cols + cc
            real[i, n] = True
            n += 1
            if n == k:
                break


@numba.njit(cache=True, nogil=True)
def _batch_knn_kernel(active: np.ndarray, offsets: np.ndarray, k: int,
                      neighbors: np.ndarray) -> None:
    """:func:`_knn_kernel` for every node of every lattice ``active[b]`` (``[B, rows, cols]``),
    into ``neighbors`` ``[B, N, k]``."""
    n = active.shape[1] * active.shape[2]
    nodes = np.arange(n)
    real = np.zeros((n, k), dtype=np.bool_)
    for b in range(active.shape[0]):
        _knn_kernel(active[b], offsets, k, nodes, neighbors[b], real)


@numba.njit(cache=True, nogil=True, inline="always")
def _line_clear(blocked: np.ndarray, gx0: float, gy0: float, gx1: float, gy1: float) -> bool:
    """Whether the segment (cell units) crosses no ``True`` cell of ``blocked``.

    The cells are those of :func:`rasls.mapping.occupancy.traverse_cells` (the same walk, stopped
    at the first blocked cell). A segment with an end outside the grid is not clear; the walk
    between two cells of the grid stays inside their bounding box, so it needs no further bounds
    checks.
    """
    h, w = blocked.shape
    c = math.floor(gx0)
    r = math.floor(gy0)
    c_end = math.floor(gx1)
    r_end = math.floor(gy1)
    if not (0 <= r < h and 0 <= c < w and 0 <= r_end < h and 0 <= c_end < w):
        return False
    nx = abs(c_end - c)
    ny = abs(r_end - r)
    step_c, step_r, t_delta_x, t_max_x, t_delta_y, t_max_y = walk_start(gx0, gy0, gx1, gy1,
                                                                          c, r, c_end, r_end)
    while True:
        if blocked[r, c]:
            return False
        if nx == 0 and ny == 0:
            return True
        c, r, t_max_x, t_max_y, nx, ny = walk_step(c, r, t_max_x, t_max_y, nx, ny, step_c,
                                                   step_r, t_delta_x, t_delta_y)


@numba.njit(cache=True, nogil=True)
def _edges_kernel(blocked: np.ndarray, node_g: np.ndarray, neighbors: np.ndarray,
                  real: np.ndarray, nodes: np.ndarray, out: np.ndarray) -> None:
    """``out[i, s]`` for ``i`` in ``nodes`` (ascending): slot ``s`` of node ``i`` is real and its
    segment is clear of ``blocked``.

    ``node_g`` float64 ``[N, 2]``: node positions in cell units ``(x / res, y / res)`` from the grid
    origin. A segment is always walked from its lower-index end, so ``out[i, s]`` depends only on
    the pair and ``blocked``; when the lower-index end ``j < i`` lists ``i`` too, its value is
    copied (it is current: either ``j`` was rewritten earlier in this call or its row is still
    valid).
    """
    k = neighbors.shape[1]
    for m in range(nodes.shape[0]):
        i = nodes[m]
        for s in range(k):
            if not real[i, s]:
                out[i, s] = False
                continue
            j = neighbors[i, s]
            a = i
            b = j
            if j < i:
                found = -1
                for t in range(k):
                    if real[j, t] and neighbors[j, t] == i:
                        found = t
                        break
                if found >= 0:
                    out[i, s] = out[j, found]
                    continue
                a = j
                b = i
            out[i, s] = _line_clear(blocked, node_g[a, 0], node_g[a, 1],
                                    node_g[b, 0], node_g[b, 1])


@numba.njit(cache=True, nogil=True)
def _utility_kernel(occupied: np.ndarray, node_g: np.ndarray, nodes: np.ndarray,
                    frontier_rc: np.ndarray, range_cells: float, out: np.ndarray) -> None:
    """``out[nodes[m]]``: frontier cells within ``range_cells`` of node ``nodes[m]`` (distance to
    the cell centre) seen along a straight line crossing no ``occupied`` cell."""
    r2 = range_cells * range_cells
    for m in range(nodes.shape[0]):
        i = nodes[m]
        gx = node_g[i, 0]
        gy = node_g[i, 1]
        count = 0
        for f in range(frontier_rc.shape[0]):
            fx = frontier_rc[f, 1] + 0.5
            fy = frontier_rc[f, 0] + 0.5
            dx = fx - gx
            dy = fy - gy
            if dx * dx + dy * dy > r2:
                continue
            if _line_clear(occupied, gx, gy, fx, fy):
                count += 1
        out[i] = count


# --------------------------------------------------------------------------- helpers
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


def _sorted_offsets(lattice_shape: tuple[int, int], spacing_xy: tuple[float, float]) -> np.ndarray:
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


# --------------------------------------------------------------------------- transform
class GraphAugmentation(Transform):
    """Viewpoint graph observations and a neighbour-slot action for a belief-map environment.

    Reads ``belief`` (``uint8 [H, W]``, ``rasls.mapping.UNKNOWN / FREE / OCCUPIED`` on ``grid``)
    and ``pose`` (``float32 [3]``, metres and radians in the map frame) from every reset and step
    and writes, with ``N = rows * cols`` lattice candidates:

    - ``node_xy`` ``float32 [N, 2]``: candidate positions, metres (fixed);
    - ``node_mask`` ``bool [N]``: active nodes (cell known FREE, not blocked after inflation);
    - ``neighbors`` ``int64 [N, k]``: for an active node, its ``k`` nearest active nodes by
      Euclidean distance, nearest first (equal distances: lower lattice index first); slots beyond
      the number of other active nodes, and every slot of an inactive node, hold the node's own
      index (padding);
    - ``neighbor_mask`` ``bool [N, k]``: the slots that are edges: a real neighbour whose straight
      segment crosses no blocked cell of the inflated belief. A ``False`` slot holds either the
      padding or a k-nearest candidate rejected by that check, so slot ``s`` always means the
      ``s``-th nearest node and consumers must read the mask;
    - ``node_utility`` ``float32 [N]``: frontier cells within ``sensor_range_m`` of the node that it
      sees along a straight line crossing no OCCUPIED cell (unknown cells do not block sight, so
      unknown slivers inside mapped space hide nothing); 0 for inactive and visited nodes and below
      ``min_utility``. Frontiers are those of
      :func:`rasls.mapping.frontiers.frontier_mask` on the belief with unknown slivers of up to
      ``unknown_gap_cells`` filled (as the navigator and the frontier planner see it; 0 uses the
      raw belief);
    - ``node_visited`` ``bool [N]``: candidates within ``visited_radius_m`` of the path driven since
      the reset: the polyline ``path_xy`` when the environment reports it (the waypoint
      environment does), else the straight segments between consecutive observed poses (exact
      point-to-segment distances either way);
    - ``current_node`` ``int64 [1]``: the active node nearest the robot (the nearest candidate when
      no node is active);
    - ``action_mask`` ``bool [k]``: the current node's valid slots, ``neighbor_mask[current]``.
      When that is empty it falls back to the current node's real k-nearest slots without the
      segment check (the navigator plans around what lies between), and when the current node
      has no other active node, to slot 0 alone, which holds the node itself (the robot drives
      to the current node); never empty, as TorchRL's ``ActionMask`` needs;
    - ``node_features`` ``float32 [N, 4]``: ``(x, y)`` normalised to ``[0, 1]`` over the map from
      the grid origin, ``utility / utility_scale``, visited flag; all zeros for inactive nodes.

    The inverse maps the policy's ``action``, a :class:`~torchrl.data.Categorical` slot
    ``int64`` of shape ``[]`` (what ``ActionMask`` needs with an ``action_mask`` of shape
    ``[k]``; shape ``[1]`` is accepted as well), to the environment's waypoint
    ``node_xy[neighbors[current_node, slot]]`` (``float32 [2]``). It reads ``current_node``,
    ``neighbors`` and ``node_xy`` from the input tensordict when they are there (as in rollouts
    and collectors), otherwise from the last observation this transform produced.

    The transform is stateful (the visited set, the previous pose and, for the incremental
    update, the previous belief with the graph derived from it) and for one unbatched
    environment; ``reset`` clears the state, so the first observation of an episode is always a
    full rebuild.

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
        robot_radius_m, inflation_margin_m: obstacle inflation for nodes and edges.
        unknown_gap_cells: unknown slivers closed before blocking unknown cells and finding
            frontiers (see :func:`rasls.navigation.costmap.fill_unknown_gaps`).
        sensor_range_m: utility range.
        min_utility: utilities below it become 0.
        utility_scale: divisor of the utility feature.
        visited_radius_m: distance from the driven path within which a node counts as visited.
        belief_key, pose_key, action_key: input and action keys.
        path_key: the step's driven path ``float32 [P, 2]`` (metres), used for the visited flags
            when the environment provides it; otherwise the straight segment between consecutive
            poses stands for the path.
        incremental: update the graph from the previous step's (default) rather than rebuilding
            it; both give the same observations.

    Example:
        >>> from rasls.mapping import FREE, OCCUPIED
        >>> grid = GridGeometry(0.0, 0.0, 0.05, 60, 60)  # a 3 m x 3 m free room, walls around
        >>> belief = np.full((60, 60), FREE, np.uint8)
        >>> belief[[0, -1], :] = OCCUPIED; belief[:, [0, -1]] = OCCUPIED
        >>> t = GraphAugmentation(grid, lattice_shape=(6, 6), k=4)  # candidates 0.5 m apart
        >>> td = t.graph_observation(belief, np.array([0.8, 0.8, 0.0]))
        >>> td["node_mask"].sum().item(), td["current_node"].tolist()  # the outer ring is inflated
        (16, [7])
        >>> td["neighbors"][7].tolist(), td["action_mask"].tolist()
        ([8, 13, 14, 9], [True, True, True, True])

        In an environment (``RASLSEnv`` or any with ``belief``, ``pose`` and a waypoint action)::

            from torchrl.envs import ActionMask, Compose, TransformedEnv
            env = TransformedEnv(base, Compose(GraphAugmentation(base.grid), ActionMask()))
            data = env.rollout(5)  # random valid neighbour slots; data["action"] is the slot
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
        belief_key: str = K.BELIEF,
        pose_key: str = K.POSE,
        action_key: str = "action",
        path_key: str = "path_xy",
        incremental: bool = True,
    ) -> None:
        lattice_shape = tuple(int(v) for v in lattice_shape)
        if len(lattice_shape) != 2 or min(lattice_shape) < 2:
            raise ValueError("GraphAugmentation: lattice_shape must be two dimensions >= 2, "
                             f"got {lattice_shape}")
        n = lattice_shape[0] * lattice_shape[1]
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 1 <= k < n:
            raise ValueError(f"GraphAugmentation: k must be an integer with 1 <= k < {n} "
                             f"(the number of candidates), got {k!r}")
        for name, value in (("robot_radius_m", robot_radius_m),
                            ("inflation_margin_m", inflation_margin_m),
                            ("min_utility", min_utility)):
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"GraphAugmentation: {name} must be finite and >= 0, got {value}")
        for name, value in (("sensor_range_m", sensor_range_m),
                            ("utility_scale", utility_scale),
                            ("visited_radius_m", visited_radius_m)):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"GraphAugmentation: {name} must be finite and > 0, got {value}")
        if not isinstance(unknown_gap_cells, (int, np.integer)) or unknown_gap_cells < 0:
            raise ValueError("GraphAugmentation: unknown_gap_cells must be an integer >= 0, "
                             f"got {unknown_gap_cells!r}")
        self.out_graph_keys = [K.NODE_XY, K.NODE_MASK, K.NEIGHBORS, K.NEIGHBOR_MASK,
                               K.NODE_UTILITY, K.NODE_VISITED, K.CURRENT_NODE, K.ACTION_MASK,
                               K.NODE_FEATURES]
        super().__init__(in_keys=[belief_key, pose_key], out_keys=list(self.out_graph_keys),
                         in_keys_inv=[action_key], out_keys_inv=[action_key])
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
        self.belief_key = belief_key
        self.pose_key = pose_key
        self.action_key = action_key
        self.path_key = path_key

        rows, cols = lattice_shape
        sx, sy = grid.size_m
        self._node_xy = lattice_positions(grid, lattice_shape)
        origin = np.array([grid.origin_x_m, grid.origin_y_m])
        self._node_g = np.ascontiguousarray((self._node_xy - origin) / grid.resolution_m)
        rc = grid.world_to_cell(self._node_xy)
        rc[:, 0] = np.clip(rc[:, 0], 0, grid.height_cells - 1)
        rc[:, 1] = np.clip(rc[:, 1], 0, grid.width_cells - 1)
        self._node_flat = rc[:, 0] * grid.width_cells + rc[:, 1]
        self._offsets = _sorted_offsets(lattice_shape, (sx / cols, sy / rows))
        self._xy_norm = (self._node_xy - origin) / np.array([sx, sy])
        self._node_xy_t = torch.as_tensor(self._node_xy, dtype=torch.float32)
        self._node_rc = rc
        # The cells the segment walks start and end in (rows, columns of the floored positions).
        self._seg_rc = np.floor(self._node_g[:, ::-1]).astype(np.int64)
        self._visited = np.zeros(n, dtype=bool)
        self._prev_xy: np.ndarray | None = None
        self._last: dict[str, torch.Tensor] | None = None
        self.incremental = bool(incremental)
        self._prev_belief: np.ndarray | None = None
        self.last_recomputed: dict[str, np.ndarray] = {}

    # ------------------------------------------------------------------ graph
    def _check_inputs(self, belief: torch.Tensor | np.ndarray,
                      pose: torch.Tensor | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        shape = tuple(self.grid.shape)
        if tuple(belief.shape) != shape:
            raise ValueError(f"GraphAugmentation: {self.belief_key!r} must have shape {shape} "
                             f"(the grid's [H, W], unbatched), got {tuple(belief.shape)}")
        if belief.dtype not in (torch.uint8, np.uint8):
            raise ValueError(f"GraphAugmentation: {self.belief_key!r} must be uint8 of shape "
                             f"{shape}, got dtype {belief.dtype}")
        if tuple(pose.shape) != (3,):
            raise ValueError(f"GraphAugmentation: {self.pose_key!r} must have shape (3,) "
                             f"(x, y, yaw), got {tuple(pose.shape)}")
        if isinstance(belief, torch.Tensor):
            belief = belief.detach().cpu().numpy()
        if isinstance(pose, torch.Tensor):
            pose = pose.detach().cpu().numpy()
        pose = np.asarray(pose, dtype=np.float64)
        if not np.all(np.isfinite(pose[:2])):
            raise ValueError(f"GraphAugmentation: {self.pose_key!r} must be finite, got "
                             f"{pose.tolist()}")
        return np.ascontiguousarray(belief), pose

    def _update_visited(self, xy: np.ndarray, path_xy: np.ndarray | None = None) -> None:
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

    def _update_graph(self, belief: np.ndarray) -> None:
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
            _knn_kernel(self._active.reshape(rows, cols), self._offsets, k,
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
            _edges_kernel(self._blocked, self._node_g, self._neighbors, self._real,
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
                _utility_kernel(self._occupied, self._node_g, need.astype(np.int64),
                                frontier_rc, self.sensor_range_m / self.grid.resolution_m,
                                self._raw_utility)
            else:
                self._raw_utility[need] = 0
            self._utility_valid[need] = True
        utility_mask = np.zeros(n, dtype=bool)
        utility_mask[need] = True
        self.last_recomputed = {"activity": in_window, "neighbors": knn, "edges": edges,
                                "utility": utility_mask}

    def graph_observation(self, belief: torch.Tensor | np.ndarray,
                          pose: torch.Tensor | np.ndarray,
                          path_xy: torch.Tensor | np.ndarray | None = None,
                          ) -> dict[str, torch.Tensor]:
        """The graph keys for one belief and pose (also updates the visited set with the path
        driven since the last call, ``path_xy`` ``[P, 2]`` metres, or the pose alone).

        Usable without an environment; :meth:`reset_state` starts a new episode (and makes the
        next call rebuild the graph from scratch).
        """
        belief, pose = self._check_inputs(belief, pose)
        xy = pose[:2]
        if isinstance(path_xy, torch.Tensor):
            path_xy = path_xy.detach().cpu().numpy()
        self._update_visited(xy, None if path_xy is None
                             else np.asarray(path_xy, dtype=np.float64).reshape(-1, 2))
        n = self.num_nodes
        self._update_graph(belief)
        active = self._active.copy()
        neighbors = self._neighbors.copy()
        real = self._real
        edge = self._edge.copy()
        utility = np.where(active & ~self._visited, self._raw_utility, 0).astype(np.float64)
        utility[utility < self.min_utility] = 0.0

        d2 = ((self._node_xy - xy) ** 2).sum(axis=1)
        if active.any():
            current = int(np.flatnonzero(active)[np.argmin(d2[active])])
        else:
            current = int(np.argmin(d2))
        action_mask = edge[current].copy()
        if not action_mask.any():
            action_mask = real[current].copy()
            if not action_mask.any():
                action_mask[0] = True

        features = np.zeros((n, 4), dtype=np.float32)
        features[:, :2] = self._xy_norm
        features[:, 2] = utility / self.utility_scale
        features[:, 3] = self._visited
        features[~active] = 0.0

        self._last = {
            K.NODE_XY: self._node_xy_t.clone(),
            K.NODE_MASK: torch.from_numpy(active),
            K.NEIGHBORS: torch.from_numpy(neighbors),
            K.NEIGHBOR_MASK: torch.from_numpy(edge),
            K.NODE_UTILITY: torch.from_numpy(utility.astype(np.float32)),
            K.NODE_VISITED: torch.from_numpy(self._visited.copy()),
            K.CURRENT_NODE: torch.tensor([current], dtype=torch.int64),
            K.ACTION_MASK: torch.from_numpy(action_mask),
            K.NODE_FEATURES: torch.from_numpy(features),
        }
        return self._last

    def neighbors_for(self, node_mask: np.ndarray) -> np.ndarray:
        """Int64 ``[..., N, k]``: the ``neighbors`` entry this transform gives for the active
        nodes ``node_mask`` (bool ``[..., N]``); the k-nearest lists depend on the active set
        and the lattice alone, so stored observations need not keep them."""
        mask = np.asarray(node_mask, dtype=bool)
        if mask.shape[-1:] != (self.num_nodes,):
            raise ValueError(f"GraphAugmentation.neighbors_for: node_mask must be [..., "
                             f"{self.num_nodes}], got {mask.shape}")
        batch = mask.shape[:-1]
        active = np.ascontiguousarray(mask.reshape(-1, *self.lattice_shape))
        out = np.empty((active.shape[0], self.num_nodes, self.k), dtype=np.int64)
        _batch_knn_kernel(active, self._offsets, self.k, out)
        return out.reshape(*batch, self.num_nodes, self.k)

    def reset_state(self) -> None:
        """Forget the visited set, the previous pose and the previous belief (a new episode).

        New arrays, not cleared ones: a clone of the transform must never share its state.
        """
        self._visited = np.zeros(self.num_nodes, dtype=bool)
        self._prev_xy = None
        self._last = None
        self._prev_belief = None

    # ------------------------------------------------------------------ TorchRL hooks
    def clone(self) -> GraphAugmentation:
        """A copy for another environment, starting from a fresh episode state (TorchRL's
        default clone is shallow and would share the visited set and the graph caches)."""
        copy = super().clone()
        copy.reset_state()
        return copy

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        belief = next_tensordict.get(self.belief_key, None)
        pose = next_tensordict.get(self.pose_key, None)
        if belief is None or pose is None:
            missing = self.belief_key if belief is None else self.pose_key
            raise KeyError(f"GraphAugmentation: the tensordict has no {missing!r} entry")
        graph = self.graph_observation(belief, pose, next_tensordict.get(self.path_key, None))
        device = next_tensordict.device
        if device is not None:
            graph = {key: value.to(device) for key, value in graph.items()}
        next_tensordict.update(graph)
        return next_tensordict

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase
               ) -> TensorDictBase:
        self.reset_state()
        return self._call(tensordict_reset)

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        raise RuntimeError(
            "GraphAugmentation is stateful (visited nodes) and runs only inside an environment; "
            "use graph_observation() for a single belief outside one")

    def waypoint_for(self, slot: torch.Tensor, tensordict: TensorDictBase | None = None
                     ) -> torch.Tensor:
        """Float32 ``[2]``: the waypoint of neighbour ``slot`` of the current node."""
        if slot.dtype.is_floating_point or slot.dtype == torch.bool or slot.numel() != 1 \
                or slot.dim() > 1:
            raise ValueError(f"GraphAugmentation: {self.action_key!r} must be an integer "
                             f"neighbour slot of shape [] or [1], got dtype {slot.dtype} and "
                             f"shape {tuple(slot.shape)}")
        s = int(slot.reshape(()))
        if not 0 <= s < self.k:
            raise ValueError(f"GraphAugmentation: {self.action_key!r} slot must lie in "
                             f"[0, {self.k}), got {s}")
        source: dict | TensorDictBase | None = None
        if tensordict is not None and all(
                key in tensordict for key in (K.CURRENT_NODE, K.NEIGHBORS, K.NODE_XY)):
            source = tensordict
        elif self._last is not None:
            source = self._last
        if source is None:
            raise RuntimeError("GraphAugmentation: no graph observation yet; reset the "
                               "environment before stepping")
        current = int(source[K.CURRENT_NODE].reshape(-1)[0])
        target = int(source[K.NEIGHBORS][current, s])
        return source[K.NODE_XY][target].to(torch.float32).clone()

    def _inv_call(self, tensordict: TensorDictBase) -> TensorDictBase:
        slot = tensordict.get(self.action_key, None)
        if slot is None:
            raise KeyError(f"GraphAugmentation: the tensordict has no {self.action_key!r} entry")
        waypoint = self.waypoint_for(slot, tensordict)
        tensordict.set(self.action_key, waypoint.to(slot.device))
        return tensordict

    def transform_action_spec(self, action_spec: TensorSpec) -> TensorSpec:
        spec = action_spec[self.action_key] if isinstance(action_spec, Composite) else action_spec
        if tuple(spec.shape) != (2,) or spec.dtype.is_floating_point is False:
            raise ValueError(f"GraphAugmentation: the environment's {self.action_key!r} must be "
                             f"a float waypoint of shape (2,), got {spec}")
        slot_spec = Categorical(self.k, shape=(), dtype=torch.int64, device=spec.device)
        if isinstance(action_spec, Composite):
            action_spec[self.action_key] = slot_spec
            return action_spec
        return slot_spec

    def transform_observation_spec(self, observation_spec: TensorSpec) -> TensorSpec:
        shape = tuple(self.grid.shape)
        if self.belief_key in observation_spec:
            got = tuple(observation_spec[self.belief_key].shape)
            if got != shape:
                raise ValueError(f"GraphAugmentation: {self.belief_key!r} has shape {got}, "
                                 f"expected {shape} (the grid's [H, W])")
        device = observation_spec.device
        n, k = self.num_nodes, self.k
        g = self.grid
        sx, sy = g.size_m
        low = torch.tensor([g.origin_x_m, g.origin_y_m], dtype=torch.float32).expand(n, 2)
        high = torch.tensor([g.origin_x_m + sx, g.origin_y_m + sy],
                            dtype=torch.float32).expand(n, 2)
        max_utility = float(g.height_cells * g.width_cells)
        feat_high = torch.tensor([1.0, 1.0, max_utility / self.utility_scale, 1.0],
                                 dtype=torch.float32).expand(n, 4)
        observation_spec[K.NODE_XY] = Bounded(low.clone(), high.clone(), shape=(n, 2),
                                              dtype=torch.float32, device=device)
        observation_spec[K.NODE_MASK] = Binary(n, shape=(n,), dtype=torch.bool, device=device)
        observation_spec[K.NEIGHBORS] = Bounded(0, n - 1, shape=(n, k), dtype=torch.int64,
                                                device=device)
        observation_spec[K.NEIGHBOR_MASK] = Binary(k, shape=(n, k), dtype=torch.bool,
                                                   device=device)
        observation_spec[K.NODE_UTILITY] = Bounded(0.0, max_utility, shape=(n,),
                                                   dtype=torch.float32, device=device)
        observation_spec[K.NODE_VISITED] = Binary(n, shape=(n,), dtype=torch.bool, device=device)
        observation_spec[K.CURRENT_NODE] = Bounded(0, n - 1, shape=(1,), dtype=torch.int64,
                                                   device=device)
        observation_spec[K.ACTION_MASK] = Binary(k, shape=(k,), dtype=torch.bool, device=device)
        observation_spec[K.NODE_FEATURES] = Bounded(torch.zeros(n, 4), feat_high.clone(),
                                                    shape=(n, 4), dtype=torch.float32,
                                                    device=device)
        return observation_spec

    def __repr__(self) -> str:
        return (f"{type(self).__name__}(lattice_shape={self.lattice_shape}, k={self.k}, "
                f"grid={self.grid.shape})")
