"""Global path planning: 8-connected A* (``pyastar2d``, C++) on an inflated costmap.

:func:`plan_path` plans for the robot's centre on a bool ``blocked`` mask (see
:func:`rasls.navigation.costmap.inflate`):

* the start may sit inside the blocked zone (after a close pass): it is snapped to the nearest
  unblocked cell within ``start_snap_radius_m``; the returned path still begins at the true start;
* a blocked goal is snapped to the nearest unblocked cell within ``snap_radius_m`` that is connected
  to the start; a goal that is unblocked but not connected to the start is ``unreachable``, decided
  by a connected-component labelling before A* runs (so a hopeless query costs no search);
* cells near obstacles cost more (``clearance_weight``, fading out at ``clearance_falloff_m``) so
  paths keep off walls when there is room;
* the cell path is shortened by line-of-sight shortcutting: a waypoint is dropped when the straight
  segment that replaces it crosses no blocked cell and (by default) comes no closer to the blocked
  zone than the cells it replaces, less ``shortcut_slack_cells``.

A* moves between 8-neighbours; pyastar2d charges a diagonal step the same as a straight one (the
weight of the entered cell) and lets a diagonal step pass between two blocked cells that share only
a corner. Both are harmless here: shortcutting removes the staircase, and a corner touch keeps the
centre at least the inflation radius minus half a cell diagonal from any obstacle. In the same
spirit, a shortcut is valid when it crosses the interior of no blocked cell (touching a blocked
cell's corner is allowed); see :func:`rasls.mapping.occupancy.traverse_cells`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numba
import numpy as np
import pyastar2d

from rasls.mapping.grid import GridGeometry
from rasls.mapping.occupancy import traverse_cells
from rasls.navigation.costmap import distance_to_mask_m

REASON_OK = "ok"
REASON_START_OUTSIDE = "start_outside_map"
REASON_START_BLOCKED = "start_in_obstacle"
REASON_GOAL_OUTSIDE = "goal_outside_map"
REASON_GOAL_BLOCKED = "goal_in_obstacle"
REASON_UNREACHABLE = "unreachable"


@dataclass(frozen=True, eq=False)
class PlanResult:
    """Outcome of :func:`plan_path`.

    Attributes:
        ok: whether a path was found.
        reason: ``"ok"`` or why planning failed: ``"start_outside_map"``, ``"start_in_obstacle"``,
            ``"goal_outside_map"``, ``"goal_in_obstacle"``, ``"unreachable"``.
        path_xy: ``[n, 2]`` waypoints in metres, from the true start to the (possibly snapped) goal;
            ``[0, 2]`` on failure.
        length_m: polyline length of ``path_xy`` in metres; ``inf`` on failure.
        goal_xy: the goal actually planned to (the snapped cell's centre when snapped), or ``None``.
        start_snapped: the start was blocked and the path leaves through a snapped start cell.
        goal_snapped: the goal was blocked and moved to the nearest reachable free cell.
    """

    ok: bool
    reason: str
    path_xy: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    length_m: float = math.inf
    goal_xy: np.ndarray | None = None
    start_snapped: bool = False
    goal_snapped: bool = False


def _fail(reason: str) -> PlanResult:
    return PlanResult(ok=False, reason=reason)


def nearest_cell(
    candidates: np.ndarray, grid: GridGeometry, xy: np.ndarray, radius_m: float
) -> np.ndarray | None:
    """The ``candidates`` cell (bool ``H x W``) whose centre is nearest ``xy`` within ``radius_m``.

    Returns ``(row, col)`` int64 or ``None``; only the window of the radius is searched.
    """
    res = grid.resolution_m
    r, c = (int(v) for v in grid.world_to_cell(np.asarray(xy, dtype=np.float64)))
    k = math.ceil(radius_m / res) + 1
    r_lo, r_hi = max(0, r - k), min(grid.height_cells, r + k + 1)
    c_lo, c_hi = max(0, c - k), min(grid.width_cells, c + k + 1)
    if r_hi <= r_lo or c_hi <= c_lo:
        return None
    rows, cols = np.nonzero(candidates[r_lo:r_hi, c_lo:c_hi])
    if rows.size == 0:
        return None
    rows = rows + r_lo
    cols = cols + c_lo
    cx = grid.origin_x_m + (cols + 0.5) * res
    cy = grid.origin_y_m + (rows + 0.5) * res
    d2 = (cx - xy[0]) ** 2 + (cy - xy[1]) ** 2
    best = int(np.argmin(d2))
    if d2[best] > radius_m * radius_m:
        return None
    return np.array([rows[best], cols[best]], dtype=np.int64)


@numba.njit(cache=True, nogil=True)
def _segment_clear(
    p: np.ndarray, q: np.ndarray, blocked: np.ndarray, clearance: np.ndarray, use_clearance: bool,
    min_clearance: float, buf: np.ndarray,
) -> bool:
    n = traverse_cells(p[0], p[1], q[0], q[1], buf)
    if n < 0:
        return False
    h, w = blocked.shape
    for k in range(n):
        r = buf[k, 0]
        c = buf[k, 1]
        if r < 0 or r >= h or c < 0 or c >= w or blocked[r, c]:
            return False
        if use_clearance and clearance[r, c] < min_clearance:
            return False
    return True


@numba.njit(cache=True, nogil=True)
def _shortcut(
    pts: np.ndarray, blocked: np.ndarray, clearance: np.ndarray, use_clearance: bool,
    slack: float, first: int,
) -> np.ndarray:
    """Greedy line-of-sight shortcutting of a polyline in cell units; returns the kept mask."""
    n = pts.shape[0]
    keep = np.zeros(n, np.bool_)
    keep[: first + 1] = True
    keep[n - 1] = True
    h, w = blocked.shape
    buf = np.empty((2 * (h + w) + 8, 2), np.int64)
    pc = np.empty(n, np.float64)
    for i in range(n):
        r = min(max(math.floor(pts[i, 1]), 0), h - 1)
        c = min(max(math.floor(pts[i, 0]), 0), w - 1)
        pc[i] = clearance[r, c]
    anchor = first
    j = anchor + 1
    if j >= n:
        return keep
    run_min = min(pc[anchor], pc[j])
    while j < n - 1:
        cand = j + 1
        rm = min(run_min, pc[cand])
        if _segment_clear(pts[anchor], pts[cand], blocked, clearance, use_clearance, rm - slack,
                          buf):
            j = cand
            run_min = rm
        else:
            keep[j] = True
            anchor = j
            j = anchor + 1
            run_min = min(pc[anchor], pc[j])
    return keep


def plan_path(
    blocked: np.ndarray,
    grid: GridGeometry,
    start_xy: np.ndarray,
    goal_xy: np.ndarray,
    snap_radius_m: float,
    *,
    start_snap_radius_m: float | None = None,
    clearance_weight: float = 2.0,
    clearance_falloff_m: float = 0.3,
    simplify: bool = True,
    shortcut_keeps_clearance: bool = True,
    shortcut_slack_cells: float = 1.0,
) -> PlanResult:
    """Plan a collision-free path for the robot's centre from ``start_xy`` to ``goal_xy`` (metres).

    Args:
        blocked: bool ``H x W``, cells the centre must not enter.
        grid: the geometry of ``blocked``.
        start_xy: ``(2,)`` start position, metres.
        goal_xy: ``(2,)`` goal position, metres.
        snap_radius_m: a blocked goal moves to the nearest reachable free cell within this radius
            (``NavigationConfig.goal_snap_radius_m``).
        start_snap_radius_m: same for a blocked start; ``None`` (default) uses ``snap_radius_m``.
        clearance_weight: extra cost per cell, at zero distance from the blocked zone, fading
            linearly to 0 at ``clearance_falloff_m``; 0 disables it. A free cell costs
            ``1 + clearance_weight * max(0, 1 - d / clearance_falloff_m)``, ``d`` its distance in
            metres to the nearest blocked cell centre. The default 2.0 keeps paths about 0.2 m
            off the inflated corners they turn around, for a few percent more length.
        clearance_falloff_m: distance from the blocked zone beyond which cells cost 1 (> 0;
            default 0.3 m).
        simplify: shorten the cell path by line-of-sight shortcutting (default); ``False`` keeps
            every cell centre.
        shortcut_keeps_clearance: a shortcut may not pass closer to the blocked zone than the path
            cells it replaces (less ``shortcut_slack_cells``); ``False`` only requires it to cross
            no blocked cell.
        shortcut_slack_cells: tolerance of that clearance rule, cells.

    Example:
        >>> g = GridGeometry(0.0, 0.0, 0.1, 20, 20)
        >>> blocked = np.zeros(g.shape, dtype=bool); blocked[:15, 10] = True   # wall, gap at top
        >>> res = plan_path(blocked, g, np.array([0.5, 0.5]), np.array([1.5, 0.5]), 0.3)
        >>> res.ok, res.reason, round(res.length_m, 2), bool(res.path_xy[:, 1].max() > 1.5)
        (True, 'ok', 2.38, True)
    """
    blocked = np.asarray(blocked, dtype=bool)
    if blocked.shape != grid.shape:
        raise ValueError(f"blocked shape {blocked.shape} does not match the grid {grid.shape}")
    if clearance_falloff_m <= 0:
        raise ValueError(f"clearance_falloff_m must be positive, got {clearance_falloff_m}")
    start = np.asarray(start_xy, dtype=np.float64).reshape(2)
    goal = np.asarray(goal_xy, dtype=np.float64).reshape(2)
    s_rc = grid.world_to_cell(start)
    g_rc = grid.world_to_cell(goal)
    if not grid.contains_cell(s_rc):
        return _fail(REASON_START_OUTSIDE)
    if not grid.contains_cell(g_rc):
        return _fail(REASON_GOAL_OUTSIDE)
    free = ~blocked

    start_snapped = bool(blocked[s_rc[0], s_rc[1]])
    if start_snapped:
        radius = snap_radius_m if start_snap_radius_m is None else start_snap_radius_m
        snapped = nearest_cell(free, grid, start, radius)
        if snapped is None:
            return _fail(REASON_START_BLOCKED)
        s_rc = snapped

    _, labels = cv2.connectedComponents(free.view(np.uint8), connectivity=8, ltype=cv2.CV_32S)
    component = labels == labels[s_rc[0], s_rc[1]]

    goal_snapped = bool(blocked[g_rc[0], g_rc[1]])
    if goal_snapped:
        if nearest_cell(free, grid, goal, snap_radius_m) is None:
            return _fail(REASON_GOAL_BLOCKED)
        snapped = nearest_cell(component, grid, goal, snap_radius_m)
        if snapped is None:
            return _fail(REASON_UNREACHABLE)
        g_rc = snapped
    elif not component[g_rc[0], g_rc[1]]:
        return _fail(REASON_UNREACHABLE)
    goal_used = grid.cell_to_world(g_rc) if goal_snapped else goal

    use_clearance = clearance_weight > 0
    if use_clearance or (simplify and shortcut_keeps_clearance):
        clearance = distance_to_mask_m(blocked, grid, precise=False)
    else:
        clearance = np.zeros(grid.shape, dtype=np.float32)

    if tuple(s_rc) == tuple(g_rc):
        cells = s_rc[None, :]
    else:
        if use_clearance:
            weights = np.clip(1.0 - clearance / np.float32(clearance_falloff_m), 0.0, 1.0)
            weights *= np.float32(clearance_weight)
            weights += np.float32(1.0)
        else:
            weights = np.ones(grid.shape, dtype=np.float32)
        weights[blocked] = np.inf
        path = pyastar2d.astar_path(weights, (int(s_rc[0]), int(s_rc[1])),
                                    (int(g_rc[0]), int(g_rc[1])), allow_diagonal=True)
        if path is None:  # cannot happen after the component test, kept as a guard
            return _fail(REASON_UNREACHABLE)
        cells = np.asarray(path, dtype=np.int64)

    res = grid.resolution_m
    origin = np.array([grid.origin_x_m, grid.origin_y_m])
    # Polyline in cell units (x = col, y = row): the true start, the A* cell centres, the true
    # goal. Keeping the end cells' centres matters: the straight segment from an off-centre start
    # to the next cell's centre may clip a blocked neighbour; shortcutting drops them when safe.
    centres = np.stack([cells[:, 1] + 0.5, cells[:, 0] + 0.5], axis=1).astype(np.float64)
    start_g = (start - origin) / res
    goal_g = (goal_used - origin) / res
    pts = np.vstack([start_g[None, :], centres, goal_g[None, :]])
    distinct = np.ones(pts.shape[0], dtype=bool)
    distinct[1:] = np.any(np.diff(pts, axis=0) != 0.0, axis=1)
    pts = pts[distinct]
    first = 1 if start_snapped else 0
    if simplify and pts.shape[0] > first + 2:
        keep = _shortcut(pts, blocked.view(np.uint8), clearance / np.float32(res),
                         shortcut_keeps_clearance, float(shortcut_slack_cells), first)
        pts = pts[keep]
    path_xy = origin + pts * res
    length = float(np.linalg.norm(np.diff(path_xy, axis=0), axis=1).sum())
    return PlanResult(
        ok=True, reason=REASON_OK, path_xy=path_xy, length_m=length,
        goal_xy=np.asarray(goal_used, dtype=np.float64).copy(),
        start_snapped=start_snapped, goal_snapped=goal_snapped,
    )
