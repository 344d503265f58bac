"""Log-odds occupancy grid with a cached trinary belief, fed by planar lidar scans.

A scan is integrated by casting every beam through the grid with an exact cell traversal
(Amanatides & Woo): each cell whose interior the segment from the sensor to the beam's end
point passes through is a *miss*, except the cell holding the end point of a beam that returned,
which is a *hit*. How one scan changes a cell is ``MappingConfig.scan_update``:

* ``per_cell`` (the default): at most once, by ``log_odds_hit`` if any beam ended in it, otherwise
  by ``log_odds_miss`` if any beam crossed it. One short return (range noise) makes the free cell
  before a wall a hit, however many beams of the scan crossed it.
* ``per_beam``: by every beam, ``hits * log_odds_hit + misses * log_odds_miss``, so the beams of a
  scan that crossed a cell outvote the few that ended in it.

Log-odds are clamped to ``[log_odds_min, log_odds_max]``.

Beam conventions (ranges in metres, along the beam from the sensor):

* ``min_range <= r < max_range`` (and ``r > 0``): a return; misses up to the hit cell, one hit.
* ``r >= max_range`` or ``r == +inf``: no return; misses along ``no_return_range_m`` (the full
  ``max_range`` by default), no hit.
* ``NaN``, ``-inf``, ``r <= 0`` or ``r < min_range``: an invalid reading; the beam is skipped.

All the per-beam and per-cell work runs in one numba kernel, restricted to the window of cells the
scan can reach, and the cached belief is rewritten only where log-odds changed, so both
:meth:`OccupancyGrid.insert_scan` and :meth:`OccupancyGrid.belief` stay far below a millisecond on
office-sized maps.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from rasls.config import MappingConfig
from rasls.mapping.cells import BELIEF_DTYPE, FREE, OCCUPIED, UNKNOWN
from rasls.mapping.grid import GridGeometry

_EMPTY_WINDOW: tuple[slice, slice] = (slice(0, 0), slice(0, 0))


@numba.njit(cache=True, nogil=True, inline="always")
def walk_start(gx0: float, gy0: float, gx1: float, gy1: float, c: int, r: int, c_end: int,
                r_end: int) -> tuple[int, int, float, float, float, float]:
    """Amanatides-Woo set-up of a walk from cell ``(r, c)`` towards ``(r_end, c_end)``: the steps
    and, per axis, the segment parameter per cell and to the first cell boundary."""
    dx = gx1 - gx0
    dy = gy1 - gy0
    step_c = 1 if c_end > c else -1
    step_r = 1 if r_end > r else -1
    if dx != 0.0:
        t_delta_x = abs(1.0 / dx)
        t_max_x = ((c + 1.0 - gx0) if dx > 0 else (gx0 - c)) * t_delta_x
    else:
        t_delta_x = np.inf
        t_max_x = np.inf
    if dy != 0.0:
        t_delta_y = abs(1.0 / dy)
        t_max_y = ((r + 1.0 - gy0) if dy > 0 else (gy0 - r)) * t_delta_y
    else:
        t_delta_y = np.inf
        t_max_y = np.inf
    return step_c, step_r, t_delta_x, t_max_x, t_delta_y, t_max_y


@numba.njit(cache=True, nogil=True, inline="always")
def walk_step(c: int, r: int, t_max_x: float, t_max_y: float, nx: int, ny: int, step_c: int,
              step_r: int, t_delta_x: float, t_delta_y: float
              ) -> tuple[int, int, float, float, int, int]:
    """One Amanatides-Woo step to the next cell crossed (diagonally when the segment passes
    exactly through a corner); ``nx``/``ny`` count the column/row steps left, which guarantee the
    walk ends in the end cell even if rounding disagrees."""
    if nx > 0 and ny > 0 and t_max_x == t_max_y:
        return c + step_c, r + step_r, t_max_x + t_delta_x, t_max_y + t_delta_y, nx - 1, ny - 1
    if nx > 0 and (ny == 0 or t_max_x < t_max_y):
        return c + step_c, r, t_max_x + t_delta_x, t_max_y, nx - 1, ny
    return c, r + step_r, t_max_x, t_max_y + t_delta_y, nx, ny - 1


@numba.njit(cache=True, nogil=True)
def traverse_cells(gx0: float, gy0: float, gx1: float, gy1: float, out: np.ndarray) -> int:
    """Cells crossed by a segment, in order; coordinates in *cell units* (``x / res``, ``y / res``).

    Writes ``(row, col)`` pairs into ``out`` (int64 ``[M, 2]``) from the cell holding
    ``(gx0, gy0)`` to the cell holding ``(gx1, gy1)`` and returns how many it wrote, or ``-1`` when
    ``out`` is too short (it needs ``|dcol| + |drow| + 1`` rows). These are exactly the cells whose
    interior the segment crosses: consecutive cells share an edge, except where the segment passes
    exactly through a cell corner, where the walk steps diagonally and the two cells that only
    touch the segment at that corner are not visited.
    Row grows with ``y`` and column with ``x``, as in :class:`~rasls.mapping.grid.GridGeometry`.
    """
    c = math.floor(gx0)
    r = math.floor(gy0)
    c_end = math.floor(gx1)
    r_end = math.floor(gy1)
    nx = abs(c_end - c)
    ny = abs(r_end - r)
    n = nx + ny + 1
    if n > out.shape[0]:
        return -1
    step_c, step_r, t_delta_x, t_max_x, t_delta_y, t_max_y = walk_start(gx0, gy0, gx1, gy1,
                                                                          c, r, c_end, r_end)
    out[0, 0] = r
    out[0, 1] = c
    k = 1
    while nx > 0 or ny > 0:
        c, r, t_max_x, t_max_y, nx, ny = walk_step(c, r, t_max_x, t_max_y, nx, ny, step_c,
                                                   step_r, t_delta_x, t_delta_y)
        out[k, 0] = r
        out[k, 1] = c
        k += 1
    return k


@numba.njit(cache=True, nogil=True)
def _insert_scan_kernel(
    log_odds: np.ndarray,
    belief: np.ndarray,
    origin_x: float,
    origin_y: float,
    res: float,
    sensor_x: float,
    sensor_y: float,
    sensor_yaw: float,
    ranges: np.ndarray,
    angles: np.ndarray,
    max_range: float,
    no_return_range: float,
    min_range: float,
    hit_offset: float,
    per_beam: bool,
    lo_hit: float,
    lo_miss: float,
    lo_min: float,
    lo_max: float,
    free_threshold: float,
    occupied_threshold: float,
    r_lo: int,
    r_hi: int,
    c_lo: int,
    c_hi: int,
) -> tuple[int, int, int, int]:
    wh = r_hi - r_lo
    ww = c_hi - c_lo
    hits = np.zeros((wh, ww), np.int32)
    misses = np.zeros((wh, ww), np.int32)
    gx0 = (sensor_x - origin_x) / res
    gy0 = (sensor_y - origin_y) / res
    c0 = math.floor(gx0)
    r0 = math.floor(gy0)
    for b in range(ranges.shape[0]):
        rng = ranges[b]
        if math.isnan(rng) or rng <= 0.0 or rng < min_range:
            continue
        hit = rng < max_range
        if hit:
            rng += hit_offset
        else:
            rng = no_return_range
            if rng <= 0.0:
                continue
        a = sensor_yaw + angles[b]
        dx = rng * math.cos(a) / res
        dy = rng * math.sin(a) / res
        gx1 = gx0 + dx
        gy1 = gy0 + dy
        # The traversal of traverse_cells, fused with the marking (no cell buffer).
        c_end = math.floor(gx1)
        r_end = math.floor(gy1)
        nx = abs(c_end - c0)
        ny = abs(r_end - r0)
        step_c, step_r, t_delta_x, t_max_x, t_delta_y, t_max_y = walk_start(
            gx0, gy0, gx1, gy1, c0, r0, c_end, r_end)
        rr = r0 - r_lo
        cc = c0 - c_lo
        while nx > 0 or ny > 0:
            if 0 <= rr < wh and 0 <= cc < ww:
                misses[rr, cc] += 1
            cc, rr, t_max_x, t_max_y, nx, ny = walk_step(cc, rr, t_max_x, t_max_y, nx, ny,
                                                         step_c, step_r, t_delta_x, t_delta_y)
        if 0 <= rr < wh and 0 <= cc < ww:
            if hit:
                hits[rr, cc] += 1
            else:
                misses[rr, cc] += 1
    rmin = wh
    rmax = -1
    cmin = ww
    cmax = -1
    for rr in range(wh):
        for cc in range(ww):
            n_hit = hits[rr, cc]
            n_miss = misses[rr, cc]
            if n_hit == 0 and n_miss == 0:
                continue
            r = rr + r_lo
            c = cc + c_lo
            if per_beam:
                change = n_hit * lo_hit + n_miss * lo_miss
            else:
                change = lo_hit if n_hit > 0 else lo_miss
            v = log_odds[r, c] + change
            v = min(max(v, lo_min), lo_max)
            log_odds[r, c] = v
            if v < free_threshold:
                belief[r, c] = FREE
            elif v > occupied_threshold:
                belief[r, c] = OCCUPIED
            else:
                belief[r, c] = UNKNOWN
            rmin = min(rmin, rr)
            rmax = max(rmax, rr)
            cmin = min(cmin, cc)
            cmax = max(cmax, cc)
    if rmax < 0:
        return 0, 0, 0, 0
    return rmin + r_lo, rmax + r_lo + 1, cmin + c_lo, cmax + c_lo + 1


class OccupancyGrid:
    """A log-odds occupancy grid over ``grid`` with the thresholds of ``config``.

    The belief (:data:`~rasls.mapping.UNKNOWN` / :data:`~rasls.mapping.FREE` /
    :data:`~rasls.mapping.OCCUPIED`, ``uint8`` ``H x W``) is cached and rewritten only in the cells
    a scan changed, so :meth:`belief` costs nothing per call.

    Args:
        grid: the raster geometry; its resolution must equal ``config.resolution_m``.
        config: log-odds increments, clamps and belief thresholds.

    Example:
        >>> grid = GridGeometry.from_bounds(((0.0, 0.0), (2.0, 2.0)), 0.05)
        >>> ogm = OccupancyGrid(grid)
        >>> ogm.insert_scan(np.array([0.52, 1.02, 0.0]), np.array([0.5]), np.array([0.0]), 3.5)
        >>> ogm.belief()[20, 10:22].tolist()
        [1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 2, 0]
    """

    def __init__(self, grid: GridGeometry, config: MappingConfig | None = None) -> None:
        config = config if config is not None else MappingConfig()
        if not math.isclose(grid.resolution_m, config.resolution_m, rel_tol=1e-9):
            raise ValueError(
                f"grid resolution {grid.resolution_m} m differs from MappingConfig.resolution_m "
                f"{config.resolution_m} m"
            )
        self._grid = grid
        self._config = config
        self._log_odds = np.zeros(grid.shape, dtype=np.float32)
        self._belief = np.full(grid.shape, UNKNOWN, dtype=BELIEF_DTYPE)
        self._log_odds_view = self._log_odds.view()
        self._log_odds_view.flags.writeable = False
        self._belief_view = self._belief.view()
        self._belief_view.flags.writeable = False
        self._changed: tuple[slice, slice] = _EMPTY_WINDOW
        self._scan_count = 0

    @property
    def grid(self) -> GridGeometry:
        return self._grid

    @property
    def config(self) -> MappingConfig:
        return self._config

    @property
    def log_odds(self) -> np.ndarray:
        """Read-only float32 ``H x W`` log-odds (0 = never observed)."""
        return self._log_odds_view

    @property
    def changed_window(self) -> tuple[slice, slice]:
        """``(rows, cols)`` slices bounding every cell the last :meth:`insert_scan` changed.

        Empty slices when the last scan changed nothing, and after :meth:`reset`.
        """
        return self._changed

    @property
    def scan_count(self) -> int:
        """Scans inserted since construction or the last :meth:`reset`."""
        return self._scan_count

    def reset(self) -> None:
        """Forget everything: all cells back to log-odds 0 (UNKNOWN)."""
        self._log_odds.fill(0.0)
        self._belief.fill(UNKNOWN)
        self._changed = _EMPTY_WINDOW
        self._scan_count = 0

    def belief(self, copy: bool = False) -> np.ndarray:
        """The trinary belief, ``uint8`` ``H x W`` with values in {UNKNOWN, FREE, OCCUPIED}.

        A cell is FREE when its log-odds is below ``free_threshold``, OCCUPIED when above
        ``occupied_threshold``, UNKNOWN otherwise.

        Args:
            copy: ``False`` (default) returns a read-only view of the cache, which later scans
                change in place; pass ``True`` (or copy it) to keep a snapshot, e.g. the map
                before an action.
        """
        return self._belief.copy() if copy else self._belief_view

    def known_mask(self) -> np.ndarray:
        """Bool ``H x W``: cells that are FREE or OCCUPIED."""
        return self._belief != UNKNOWN

    def insert_scan(
        self,
        pose_xyyaw: np.ndarray,
        ranges_m: np.ndarray,
        angles_rad: np.ndarray,
        max_range_m: float,
        *,
        min_range_m: float = 0.0,
        no_return_range_m: float | None = None,
    ) -> None:
        """Integrate one planar scan taken from ``pose_xyyaw``.

        Args:
            pose_xyyaw: sensor pose ``(x m, y m, yaw rad)`` in the map frame.
            ranges_m: ``(B,)`` measured ranges in metres (see the module doc for ``inf``/``NaN``).
            angles_rad: ``(B,)`` beam angles in radians relative to the sensor's heading.
            max_range_m: the sensor's maximum range; readings at or beyond it are no-returns.
            min_range_m: readings below this are invalid and skipped (default 0: keep all
                positive readings).
            no_return_range_m: how far a no-return beam marks free space; ``None`` (default)
                means ``max_range_m``, 0 means no-return beams mark nothing.

        Cells outside the grid are ignored; :attr:`changed_window` then bounds what changed.
        """
        pose = np.asarray(pose_xyyaw, dtype=np.float64).reshape(3)
        ranges = np.ascontiguousarray(ranges_m, dtype=np.float64).reshape(-1)
        angles = np.ascontiguousarray(angles_rad, dtype=np.float64).reshape(-1)
        if ranges.shape != angles.shape:
            raise ValueError(
                f"ranges_m has {ranges.shape[0]} beams but angles_rad has {angles.shape[0]}"
            )
        if not max_range_m > 0:
            raise ValueError(f"max_range_m must be positive, got {max_range_m}")
        free_range = float(max_range_m if no_return_range_m is None else no_return_range_m)
        self._scan_count += 1
        self._changed = _EMPTY_WINDOW
        if ranges.size == 0 or not np.all(np.isfinite(pose)):
            return
        g = self._grid
        res = g.resolution_m
        reach_cells = math.ceil(max(float(max_range_m), free_range) / res) + 1
        col = math.floor((pose[0] - g.origin_x_m) / res)
        row = math.floor((pose[1] - g.origin_y_m) / res)
        r_lo = max(0, row - reach_cells)
        r_hi = min(g.height_cells, row + reach_cells + 1)
        c_lo = max(0, col - reach_cells)
        c_hi = min(g.width_cells, col + reach_cells + 1)
        if r_hi <= r_lo or c_hi <= c_lo:
            return
        cfg = self._config
        r0, r1, c0, c1 = _insert_scan_kernel(
            self._log_odds, self._belief, g.origin_x_m, g.origin_y_m, res,
            float(pose[0]), float(pose[1]), float(pose[2]), ranges, angles,
            float(max_range_m), free_range, float(min_range_m), cfg.hit_offset_m,
            cfg.scan_update == "per_beam", cfg.log_odds_hit, cfg.log_odds_miss, cfg.log_odds_min,
            cfg.log_odds_max, cfg.free_threshold, cfg.occupied_threshold, r_lo, r_hi, c_lo, c_hi,
        )  # fmt: skip
        self._changed = (slice(r0, r1), slice(c0, c1))


def segment_cells(grid: GridGeometry, start_xy: np.ndarray, end_xy: np.ndarray) -> np.ndarray:
    """The ``(row, col)`` cells ``[n, 2]`` a segment crosses, from start to end (not clipped).

    Uses the same traversal as :meth:`OccupancyGrid.insert_scan`.

    Example:
        >>> g = GridGeometry(0.0, 0.0, 1.0, 3, 3)
        >>> segment_cells(g, np.array([0.5, 0.5]), np.array([2.5, 0.5])).tolist()
        [[0, 0], [0, 1], [0, 2]]
    """
    res = grid.resolution_m
    gx0 = (float(start_xy[0]) - grid.origin_x_m) / res
    gy0 = (float(start_xy[1]) - grid.origin_y_m) / res
    gx1 = (float(end_xy[0]) - grid.origin_x_m) / res
    gy1 = (float(end_xy[1]) - grid.origin_y_m) / res
    n_max = abs(math.floor(gx1) - math.floor(gx0)) + abs(math.floor(gy1) - math.floor(gy0)) + 1
    out = np.empty((n_max, 2), dtype=np.int64)
    n = traverse_cells(gx0, gy0, gx1, gy1, out)
    return out[:n]
