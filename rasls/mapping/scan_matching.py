"""Correlative scan matching of a lidar scan on a likelihood field.

The map a scan is matched on is a set of hit points (the end points of earlier scans, or the
occupied cells of a grid) rasterised on a fine grid. :func:`cv2.distanceTransformWithLabels`
gives every cell its nearest hit cell; a hit's position is the mean of the points that fell in
it (or the cell's centre for an occupancy grid). The *likelihood* of a point is
``exp(-d² / (2 sigma²))``, ``d`` the distance from the point to the nearest hit of its cell, and a
candidate pose scores the mean likelihood of the scan's end points moved by it.

:func:`match_scan` searches a window of ``x``, ``y`` and ``yaw`` around a predicted pose, coarse to
fine: an exhaustive grid at the coarse steps, scored on a subset of the points by the likelihood
tabulated at cell centres (translations in whole cells); then ``refine_levels`` levels that halve
the steps around the best pose so far and score all points by their exact likelihood, so that
the optimum is not drawn to cell centres (3 x 3 x 3 candidates a level). Each level is one numba
kernel.

The *quality* of a match is the share of the scan's end points that lie, at the best pose, within
``inlier_distance_m`` of a hit of the map: about 1 for a scan of a place the map holds, low for a
scan forced onto another place. Callers accept a match only above a quality threshold.

Poses are ``(x m, y m, yaw rad)``; scan points are ``[n, 2]`` metres in the frame the pose maps
from (the robot's, see :func:`scan_points`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numba
import numpy as np

from rasls.config import SlamConfig
from rasls.mapping.slam import LidarScan, transform_points, wrap_angle

REFINE_HALF_STEPS = 1
"""A refinement level searches ``-1..1`` of its (halved) steps around the best pose so far: half
the previous step either side, so that all levels together reach about one coarse step."""
FIELD_CUTOFF = 18.0
"""The likelihood is 0 beyond ``d² / (2 sigma²) = 18`` (6 sigma, below 2e-8)."""
NO_PRIOR = np.zeros(5)
"""The search kernel's ``prior`` argument for a search without a motion prior."""
_STEP_EPS = 1e-9
"""Slack when counting how many steps fit in a window (a window of exactly k steps holds k)."""

Bounds = tuple[tuple[float, float], tuple[float, float]]
"""A rectangle ``((x_min, y_min), (x_max, y_max))`` in metres."""


def scan_points(scan: LidarScan) -> np.ndarray:
    """End points ``[n, 2]`` (metres, robot frame) of the scan's valid returns.

    A return is ``min_range_m <= r < max_range_m`` and ``r > 0``; no-returns and invalid readings
    are dropped. The sensor's mounting offset is applied.

    Example:
        >>> scan = LidarScan(np.array([1.0, np.inf, 2.0]), np.array([0.0, 1.0, np.pi / 2]), 3.5)
        >>> scan_points(scan).round(6).tolist()
        [[1.0, 0.0], [0.0, 2.0]]
    """
    ranges = np.asarray(scan.ranges_m, dtype=np.float64)
    angles = np.asarray(scan.angles_rad, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        valid = (np.isfinite(ranges) & (ranges > 0) & (ranges >= scan.min_range_m)
                 & (ranges < scan.max_range_m))
    r, a = ranges[valid], angles[valid]
    points = np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
    if scan.sensor_offset_xyyaw is not None:
        points = transform_points(np.asarray(scan.sensor_offset_xyyaw, dtype=np.float64), points)
    return points


def range_weights(points_xy: np.ndarray, noise_std_m: float, noise_fraction: float) -> np.ndarray:
    """Weights ``[n]`` of scan points ``[n, 2]`` (robot frame) in a match's score: the inverse
    variance ``1 / sigma(r)²`` of a return at range ``r`` under range noise of standard deviation
    ``sigma(r) = noise_std_m + noise_fraction * r``, scaled to a mean of 1 (all 1 without noise).

    Under a noise that grows with the range, a far return says less about the pose than a near
    one; an unweighted score lets the far ones, which also are the many along a corridor, pull
    the match about.

    Example:
        >>> range_weights(np.array([[1.0, 0.0], [0.0, 3.0]]), 0.01, 0.01).round(3).tolist()
        [1.6, 0.4]
    """
    points = np.asarray(points_xy, dtype=np.float64).reshape(-1, 2)
    if len(points) == 0 or noise_fraction <= 0:
        return np.ones(len(points))
    sigma = noise_std_m + noise_fraction * np.hypot(points[:, 0], points[:, 1])
    weights = 1.0 / np.maximum(sigma, 1e-6) ** 2
    return weights / weights.mean()


def densify_scan(scan: LidarScan, max_gap_m: float, spacing_m: float,
                 smoothing: int = 0, bridge: int = 0) -> np.ndarray:
    """The scan as a dense polyline: points ``[m, 2]`` (metres, robot frame) every at most
    ``spacing_m`` along the segments joining consecutive valid returns (in beam order, the last
    beam to the first) that lie at most ``max_gap_m`` apart, plus every valid return.

    A map drawn from these points holds the surfaces between the beams, so that a scan matched on
    it lines up with the surfaces (point to line), not with the earlier scan's beam directions
    (point to point, which biases the yaw by up to half the beam spacing).

    With ``smoothing`` ``k > 0`` each return is first replaced by the mean of the returns up to
    ``k`` beams either side that the polyline joins to it (fewer at a gap or a depth jump): along
    a surface this averages the range noise down (by about ``sqrt(2k + 1)``), so that a map drawn
    from noisy scans stays a thin line instead of a band as wide as the noise, on which a match
    has no gradient.

    With ``bridge`` ``b > 0`` a return joins the next valid one across up to ``b`` beams that
    read ``NaN`` (dropouts: the surface is there, the beam just did not come back), still only
    within ``max_gap_m``; a no-return (``inf``) always breaks the polyline.

    Example:
        >>> scan = LidarScan(np.array([1.0, 1.0]), np.array([0.0, 0.1]), 3.5)
        >>> densify_scan(scan, 0.2, 0.05).round(3).tolist()
        [[1.0, 0.0], [0.998, 0.05], [0.995, 0.1]]
    """
    ranges = np.asarray(scan.ranges_m, dtype=np.float64)
    angles = np.asarray(scan.angles_rad, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        valid = (np.isfinite(ranges) & (ranges > 0) & (ranges >= scan.min_range_m)
                 & (ranges < scan.max_range_m))
    r = np.where(valid, ranges, 0.0)
    ends = np.stack([r * np.cos(angles), r * np.sin(angles)], axis=1)
    index = np.arange(len(ranges))
    step = np.roll(index, -1)
    nxt = step.copy()
    dropped = np.isnan(ranges)
    for _ in range(bridge):  # skip dropouts: nxt[i] is the next beam that did not drop out
        nxt = np.where(dropped[nxt], step[nxt], nxt)
    gap = np.linalg.norm(ends[nxt] - ends, axis=1)
    joined = valid & valid[nxt] & (gap <= max_gap_m) & (nxt != index)
    if len(ranges) > 1:  # the last beam joins the first only if the scan closes the circle
        wrap_step = (angles[0] - angles[-1]) % (2 * math.pi)
        joined[nxt <= index] &= bool(wrap_step <= np.max(np.abs(np.diff(angles))) + _STEP_EPS)
    else:
        joined[:] = False
    if smoothing > 0:
        ends = _smooth_along(ends, joined, valid, nxt, smoothing)
        gap = np.linalg.norm(ends[nxt] - ends, axis=1)
    starts = np.flatnonzero(joined)
    counts = np.maximum(np.ceil(gap[starts] / spacing_m).astype(np.int64), 1)
    which = np.repeat(starts, counts)  # one row per sample; samples 1..count-1 are interior
    t = (np.arange(len(which)) - np.repeat(np.cumsum(counts) - counts, counts)) / np.repeat(
        counts, counts)
    interior = t > 0
    samples = ends[which[interior]] + (ends[nxt[which[interior]]] - ends[which[interior]]) * t[
        interior, None]
    # Interleave: each return followed by the interior samples of its segment.
    points = np.concatenate([ends[valid], samples]) if len(samples) else ends[valid]
    order = np.argsort(np.concatenate([np.flatnonzero(valid).astype(np.float64),
                                       which[interior] + t[interior]]), kind="stable")
    points = points[order]
    if scan.sensor_offset_xyyaw is not None:
        points = transform_points(np.asarray(scan.sensor_offset_xyyaw, dtype=np.float64), points)
    return points


def _smooth_along(ends: np.ndarray, joined: np.ndarray, valid: np.ndarray, nxt: np.ndarray,
                  k: int) -> np.ndarray:
    """``ends`` with each valid return replaced by the mean of the returns up to ``k`` steps
    either side along the ``joined`` chain (``joined[i]``: beam ``i`` joins beam ``nxt[i]``),
    the window symmetric: near the end of a chain it shrinks to the steps left on the shorter
    side, so that a chain's ends stay where they were measured."""
    n = len(ends)
    prv = np.roll(np.arange(n), 1)  # the beam whose chain link leads into each beam
    prv[nxt[joined]] = np.flatnonzero(joined)
    sides = []
    for step, link in ((nxt, joined), (prv, joined[prv])):
        at = np.arange(n)
        connected = valid.copy()
        reach = np.zeros(n, dtype=np.int64)
        points = []
        for _ in range(k):
            connected &= link[at]
            at = step[at]
            reach += connected
            points.append(ends[at])
        sides.append((reach, points))
    half = np.minimum(sides[0][0], sides[1][0])  # symmetric half-width of each beam's window
    total = ends.copy()
    for _, points in sides:
        for offset, p in enumerate(points, start=1):
            total += np.where((half >= offset)[:, None], p, 0.0)
    out = ends.copy()
    out[valid] = total[valid] / (2 * half[valid, None] + 1)
    return out


@numba.njit(cache=True, nogil=True)
def _field_kernel(labels: np.ndarray, hit_xy: np.ndarray, x0: float, y0: float, res: float,
                  inv_two_sigma2: float) -> np.ndarray:
    """Likelihood ``float32 H x W`` of every cell from its nearest hit, at
    ``hit_xy[labels[r, c]]`` (metres); 0 beyond :data:`FIELD_CUTOFF` (squared, whitened)."""
    h, w = labels.shape
    likelihood = np.zeros((h, w), np.float32)
    for r in range(h):
        cy = y0 + (r + 0.5) * res
        for c in range(w):
            k = labels[r, c]
            dx = hit_xy[k, 0] - (x0 + (c + 0.5) * res)
            dy = hit_xy[k, 1] - cy
            e = (dx * dx + dy * dy) * inv_two_sigma2
            if e < FIELD_CUTOFF:
                likelihood[r, c] = math.exp(-e)
    return likelihood


@dataclass(frozen=True, eq=False)
class LikelihoodField:
    """A likelihood field on a grid of ``resolution_m`` cells from ``(origin_x_m, origin_y_m)``.

    Attributes:
        likelihood: ``float32 H x W``, ``exp(-d² / (2 sigma²))`` with ``d`` the distance in metres
            from the cell's centre to its nearest hit (0 everywhere without hits).
        labels: ``int32 H x W``, the nearest hit of each cell, an index into ``hit_xy``.
        hit_xy: ``float64 [hit_count + 1, 2]``, positions (metres) of the hits; row 0 unused.
        origin_x_m, origin_y_m: the minimum corner; row grows with ``y``, column with ``x``.
        resolution_m: cell side.
        sigma_m: the width ``sigma`` of the likelihood.
        hit_count: number of hit cells.
    """

    likelihood: np.ndarray
    labels: np.ndarray
    hit_xy: np.ndarray
    origin_x_m: float
    origin_y_m: float
    resolution_m: float
    sigma_m: float
    hit_count: int

    @classmethod
    def from_hits(cls, hits: np.ndarray, origin_xy: tuple[float, float], resolution_m: float,
                  sigma_m: float) -> LikelihoodField:
        """The field of a bool ``H x W`` mask of hit cells (e.g. a belief's OCCUPIED cells),
        distances measured between cell centres.

        Example:
            >>> hits = np.zeros((5, 5), dtype=bool); hits[2, 2] = True
            >>> field = LikelihoodField.from_hits(hits, (0.0, 0.0), 0.1, 0.1)
            >>> field.distance_at(np.array([[0.45, 0.25]])).round(6).tolist()
            [0.2]
            >>> round(float(field.likelihood[2, 3]), 4)
            0.6065
        """
        hits = np.asarray(hits, dtype=bool)
        x0, y0, res = float(origin_xy[0]), float(origin_xy[1]), float(resolution_m)
        rows, cols = np.nonzero(hits)  # row-major
        return cls._build(hits.shape, rows * hits.shape[1] + cols, x0 + (cols + 0.5) * res,
                          y0 + (rows + 0.5) * res, x0, y0, res, sigma_m)

    @classmethod
    def from_points(cls, points_xy: np.ndarray, bounds: Bounds, resolution_m: float,
                    sigma_m: float) -> LikelihoodField:
        """The field of hit points ``[n, 2]`` (metres) over the rectangle ``bounds``
        (``((x0, y0), (x1, y1))``, its minimum corner snapped down to a multiple of
        ``resolution_m`` so that fields built at different places share their cells); points
        outside it are ignored. Distances are measured to the mean point of each hit cell, so
        the field has no bias of up to half a cell.

        Example:
            >>> field = LikelihoodField.from_points(np.array([[0.55, 0.55]]),
            ...                                     ((0.0, 0.0), (1.0, 1.0)), 0.1, 0.1)
            >>> field.likelihood.shape, field.hit_count, round(float(field.likelihood[5, 5]), 6)
            ((10, 10), 1, 1.0)
        """
        (x0, y0), (x1, y1) = bounds
        res = float(resolution_m)
        x0 = math.floor(x0 / res) * res
        y0 = math.floor(y0 / res) * res
        width = max(1, math.ceil((x1 - x0) / res))
        height = max(1, math.ceil((y1 - y0) / res))
        points = np.asarray(points_xy, dtype=np.float64).reshape(-1, 2)
        cols = np.floor((points[:, 0] - x0) / res).astype(np.int64)
        rows = np.floor((points[:, 1] - y0) / res).astype(np.int64)
        inside = (rows >= 0) & (rows < height) & (cols >= 0) & (cols < width)
        flat = rows[inside] * width + cols[inside]
        # Per-cell counts and sums over the whole grid (no sort): the hit cells come out in
        # increasing order, as _build wants them.
        counts = np.bincount(flat, minlength=height * width)
        cells = np.flatnonzero(counts)
        n = counts[cells]
        hx = np.bincount(flat, points[inside, 0], height * width)[cells] / n
        hy = np.bincount(flat, points[inside, 1], height * width)[cells] / n
        return cls._build((height, width), cells, hx, hy, x0, y0, res, sigma_m)

    @classmethod
    def _build(cls, shape: tuple[int, int], cells: np.ndarray, hit_x: np.ndarray,
               hit_y: np.ndarray, x0: float, y0: float, res: float,
               sigma_m: float) -> LikelihoodField:
        """The field of the hit cells ``cells`` (flat row-major indices, increasing) whose hits
        lie at ``(hit_x, hit_y)`` metres."""
        if len(cells) == 0:
            return cls(np.zeros(shape, np.float32), np.zeros(shape, np.int32),
                       np.full((1, 2), np.inf), x0, y0, res, float(sigma_m), 0)
        # distanceTransform measures to the nearest zero pixel: the hits are the zeros. With
        # DIST_LABEL_PIXEL each zero pixel gets its own label, 1..n in row-major order.
        source = np.full(shape, 255, dtype=np.uint8)
        source.reshape(-1)[cells] = 0
        _, labels = cv2.distanceTransformWithLabels(source, cv2.DIST_L2, cv2.DIST_MASK_5,
                                                    labelType=cv2.DIST_LABEL_PIXEL)
        hit_xy = np.empty((len(cells) + 1, 2))
        hit_xy[0] = np.inf
        hit_xy[1:, 0], hit_xy[1:, 1] = hit_x, hit_y
        likelihood = _field_kernel(labels, hit_xy, x0, y0, res, 0.5 / sigma_m**2)
        return cls(likelihood, labels, hit_xy, x0, y0, res, float(sigma_m), len(cells))

    @property
    def shape(self) -> tuple[int, int]:
        return self.likelihood.shape

    @property
    def bounds(self) -> Bounds:
        """The rectangle ``((x_min, y_min), (x_max, y_max))`` the field covers, metres."""
        h, w = self.shape
        return ((self.origin_x_m, self.origin_y_m),
                (self.origin_x_m + w * self.resolution_m, self.origin_y_m + h * self.resolution_m))

    def covers(self, bounds: Bounds) -> bool:
        """Whether the rectangle ``bounds`` lies inside the field."""
        (x0, y0), (x1, y1) = bounds
        (fx0, fy0), (fx1, fy1) = self.bounds
        return fx0 <= x0 and fy0 <= y0 and x1 <= fx1 and y1 <= fy1

    def likelihood_of(self, distance_m: np.ndarray) -> np.ndarray:
        """``exp(-d² / (2 sigma²))`` of distances ``d`` (metres), 0 beyond the cut-off."""
        e = np.square(np.asarray(distance_m, dtype=np.float64)) * (0.5 / self.sigma_m**2)
        return np.where(e < FIELD_CUTOFF, np.exp(-np.minimum(e, FIELD_CUTOFF)), 0.0)

    def distance_at(self, points_xy: np.ndarray) -> np.ndarray:
        """Distance (metres) from each point ``[n, 2]`` to the nearest hit of the cell it falls
        in; ``inf`` outside the field or without hits."""
        points = np.asarray(points_xy, dtype=np.float64).reshape(-1, 2)
        cols = np.floor((points[:, 0] - self.origin_x_m) / self.resolution_m).astype(np.int64)
        rows = np.floor((points[:, 1] - self.origin_y_m) / self.resolution_m).astype(np.int64)
        h, w = self.shape
        inside = (rows >= 0) & (rows < h) & (cols >= 0) & (cols < w)
        out = np.full(len(points), np.inf)
        nearest = self.hit_xy[self.labels[rows[inside], cols[inside]]]
        out[inside] = np.hypot(*(points[inside] - nearest).T)
        return out


@dataclass(frozen=True)
class SearchWindow:
    """Where :func:`match_scan` looks: half-widths and coarse steps around the prediction.

    Attributes:
        xy_m: half-width of the search in ``x`` and in ``y``, metres.
        yaw_rad: half-width of the search in yaw, radians.
        step_xy_m: coarse step in ``x`` and ``y`` (rounded to whole field cells, at least one).
        step_yaw_rad: coarse yaw step.
        refine_levels: finer levels after the coarse grid, each halving the steps.
        coarse_points: at most this many scan points (evenly strided) score the coarse grid;
            the refinement levels use them all.
        prior_weight: weight of the motion prior (0: none). A candidate's mean likelihood is
            lowered by ``prior_weight * (|d_xy|² / (2 prior_sigma_xy_m²) + d_yaw² /
            (2 prior_sigma_yaw_rad²))``, ``d`` its offset from the prediction: where the map
            does not pin the pose (along a featureless corridor) the match then stays at the
            prediction instead of wandering within the window, and where it does, the
            likelihood's slope outweighs the prior (as the motion prior of Olson's
            correlative scan matching).
        prior_sigma_xy_m, prior_sigma_yaw_rad: the prior's widths (the prediction's error).
    """

    xy_m: float
    yaw_rad: float
    step_xy_m: float
    step_yaw_rad: float
    refine_levels: int = 4
    coarse_points: int = 120
    prior_weight: float = 0.0
    prior_sigma_xy_m: float = SlamConfig.match_prior_sigma_xy_m
    prior_sigma_yaw_rad: float = SlamConfig.match_prior_sigma_yaw_rad

    def __post_init__(self) -> None:
        for name in ("xy_m", "yaw_rad"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"SearchWindow.{name} must be >= 0, got {getattr(self, name)}")
        for name in ("step_xy_m", "step_yaw_rad"):
            if not getattr(self, name) > 0:
                raise ValueError(f"SearchWindow.{name} must be positive, got "
                                 f"{getattr(self, name)}")
        if self.refine_levels < 0:
            raise ValueError(f"SearchWindow.refine_levels must be >= 0, got {self.refine_levels}")
        if self.coarse_points < 1:
            raise ValueError(f"SearchWindow.coarse_points must be >= 1, got {self.coarse_points}")
        if not self.prior_weight >= 0:
            raise ValueError(f"SearchWindow.prior_weight must be >= 0, got {self.prior_weight}")
        for name in ("prior_sigma_xy_m", "prior_sigma_yaw_rad"):
            if not getattr(self, name) > 0:
                raise ValueError(f"SearchWindow.{name} must be positive, got "
                                 f"{getattr(self, name)}")

    def prior_coefficients(self) -> tuple[float, float]:
        """``(a_xy, a_yaw)``: the prior lowers a candidate's mean likelihood by
        ``a_xy |d_xy|² + a_yaw d_yaw²``."""
        return (self.prior_weight / (2.0 * self.prior_sigma_xy_m**2),
                self.prior_weight / (2.0 * self.prior_sigma_yaw_rad**2))

    @property
    def reach_m(self) -> float:
        """How far a point at the origin can move over the window, metres (``sqrt(2) xy_m``)."""
        return math.sqrt(2.0) * self.xy_m


@dataclass(frozen=True, eq=False)
class MatchResult:
    """The outcome of :func:`match_scan`.

    Attributes:
        pose: ``(3,)`` the best pose ``(x m, y m, yaw rad)`` found.
        score: mean likelihood of the scan points at ``pose``, in ``[0, 1]``.
        quality: share of the scan points within the inlier distance of a hit, in ``[0, 1]``.
        n_points: scan points matched.
        prediction: ``(3,)`` the pose the search was centred on.
        curvature_xy: see below.
    """

    pose: np.ndarray
    score: float
    quality: float
    n_points: int
    prediction: np.ndarray
    curvature_xy: np.ndarray | None = None
    """``2 x 2`` :func:`score_curvature` at ``pose`` when the caller computed it."""

    @property
    def correction(self) -> np.ndarray:
        """``(dx m, dy m, dyaw rad)`` from the prediction to the match, in the map frame."""
        d = self.pose - self.prediction
        d[2] = wrap_angle(float(d[2]))
        return d


@numba.njit(cache=True, nogil=True)
def _search_kernel(likelihood: np.ndarray, labels: np.ndarray, hit_xy: np.ndarray,
                   origin_x: float, origin_y: float, res: float, inv_two_sigma2: float,
                   px: np.ndarray, py: np.ndarray, pw: np.ndarray, cx: float, cy: float,
                   cyaw: float, n_xy: int, n_yaw: int, step_cells: int, step_xy: float,
                   step_yaw: float, exact: bool, prior: np.ndarray,
                   ) -> tuple[float, float, float, float]:
    """Best ``(x, y, yaw, summed likelihood)`` over the candidates ``c + i * step`` for
    ``i in -n..n`` per axis, point ``p``'s likelihood weighted by ``pw[p]``; ties go to the
    candidate nearest the centre. ``prior`` is ``(x, y, yaw, a_xy, a_yaw)``: each candidate's sum
    is lowered by ``sum(pw) * (a_xy |d_xy|² + a_yaw d_yaw²)``, ``d`` its offset from
    ``(x, y, yaw)`` (:meth:`SearchWindow.prior_coefficients`; zeros: no prior).

    ``exact=False`` (the coarse grid) reads ``likelihood`` at the cell of each point and moves
    the points by ``i * step_cells`` whole cells (``step_xy`` is then ``step_cells`` cells).
    ``exact=True`` (refinement) evaluates ``exp(-d² / (2 sigma²))`` with ``d`` the distance from
    the point itself to the nearest hit of its cell, so the optimum is not drawn to cell
    centres."""
    h, w = likelihood.shape
    inv_res = 1.0 / res
    n = px.shape[0]
    gx = np.empty(n)
    gy = np.empty(n)
    best = -np.inf
    best_d2 = np.inf
    bx, by, byaw = cx, cy, cyaw
    weight_sum = 0.0
    for p in range(n):
        weight_sum += pw[p]
    a_xy = prior[3] * weight_sum
    a_yaw = prior[4] * weight_sum
    for k in range(-n_yaw, n_yaw + 1):
        yaw = cyaw + k * step_yaw
        c = math.cos(yaw)
        s = math.sin(yaw)
        dyaw = yaw - prior[2]
        yaw_penalty = a_yaw * dyaw * dyaw
        for p in range(n):  # the points at this yaw, relative to the field's corner, metres
            gx[p] = c * px[p] - s * py[p] + cx - origin_x
            gy[p] = s * px[p] + c * py[p] + cy - origin_y
        for i in range(-n_xy, n_xy + 1):
            for j in range(-n_xy, n_xy + 1):
                total = 0.0
                if exact:
                    ox = i * step_xy
                    oy = j * step_xy
                    for p in range(n):
                        fx = gx[p] + ox
                        fy = gy[p] + oy
                        col = math.floor(fx * inv_res)
                        row = math.floor(fy * inv_res)
                        if 0 <= col < w and 0 <= row < h:
                            hit = labels[row, col]
                            dx = fx + origin_x - hit_xy[hit, 0]
                            dy = fy + origin_y - hit_xy[hit, 1]
                            e = (dx * dx + dy * dy) * inv_two_sigma2
                            if e < FIELD_CUTOFF:
                                total += pw[p] * math.exp(-e)
                else:
                    oc = i * step_cells
                    orow = j * step_cells
                    for p in range(n):
                        col = math.floor(gx[p] * inv_res) + oc
                        row = math.floor(gy[p] * inv_res) + orow
                        if 0 <= col < w and 0 <= row < h:
                            total += pw[p] * likelihood[row, col]
                if a_xy > 0.0 or yaw_penalty > 0.0:
                    ddx = cx + i * step_xy - prior[0]
                    ddy = cy + j * step_xy - prior[1]
                    total -= a_xy * (ddx * ddx + ddy * ddy) + yaw_penalty
                d2 = float(i * i + j * j) + float(k * k)
                if total > best or (total == best and d2 < best_d2):
                    best = total
                    best_d2 = d2
                    bx = cx + i * step_xy
                    by = cy + j * step_xy
                    byaw = yaw
    return bx, by, byaw, best


def match_scan(field: LikelihoodField, points_xy: np.ndarray, prediction_xyyaw: np.ndarray,
               window: SearchWindow, inlier_distance_m: float,
               weights: np.ndarray | None = None) -> MatchResult:
    """The pose, near ``prediction_xyyaw``, that best lays ``points_xy`` on ``field``.

    Args:
        field: the map to match on.
        points_xy: ``[n, 2]`` scan end points (metres) in the frame the pose maps from.
        prediction_xyyaw: ``(3,)`` the search centre (the odometry prediction).
        window: search half-widths, coarse steps and refinement levels.
        inlier_distance_m: a point this close to a hit counts towards the quality.
        weights: ``[n]`` non-negative weights of the points in the search's score (e.g.
            :func:`range_weights`: a noisier return counts less); ``None``: all 1. The score
            and quality of the result stay unweighted.

    Returns:
        the best pose with its score and quality (score and quality 0 without points).

    Example (a wall 1 m ahead; the prediction is 6 cm too far forward):
        >>> wall = np.stack([np.full(41, 2.0), np.linspace(-1, 1, 41)], axis=1)
        >>> side = np.stack([np.linspace(0, 2, 41), np.full(41, 1.0)], axis=1)
        >>> field = LikelihoodField.from_points(np.vstack([wall, side]),
        ...                                     ((-1.0, -2.0), (3.0, 2.0)), 0.02, 0.05)
        >>> scan = np.vstack([wall, side]) - np.array([1.0, 0.0])   # seen from (1, 0)
        >>> result = match_scan(field, scan, np.array([1.06, 0.0, 0.0]),
        ...                     SearchWindow(0.1, 0.05, 0.02, 0.01), 0.05)
        >>> result.pose.round(2).tolist(), result.quality
        ([1.0, 0.0, 0.0], 1.0)
    """
    prediction = np.asarray(prediction_xyyaw, dtype=np.float64).reshape(3).copy()
    points = np.ascontiguousarray(np.asarray(points_xy, dtype=np.float64).reshape(-1, 2))
    n = len(points)
    if n == 0 or field.hit_count == 0:
        return MatchResult(prediction.copy(), 0.0, 0.0, n, prediction)
    res = field.resolution_m
    px, py = np.ascontiguousarray(points[:, 0]), np.ascontiguousarray(points[:, 1])
    pw = (np.ones(n) if weights is None
          else np.ascontiguousarray(np.asarray(weights, dtype=np.float64).reshape(n)))
    step_cells = max(1, round(window.step_xy_m / res))
    step_xy = step_cells * res
    step_yaw = window.step_yaw_rad
    n_xy = math.floor(window.xy_m / step_xy + _STEP_EPS)
    n_yaw = math.floor(window.yaw_rad / step_yaw + _STEP_EPS)
    stride = max(1, math.ceil(n / window.coarse_points))
    head = (field.likelihood, field.labels, field.hit_xy, field.origin_x_m, field.origin_y_m,
            res, 0.5 / field.sigma_m**2)
    prior = np.array([*prediction, *window.prior_coefficients()])
    x, y, yaw, _ = _search_kernel(*head, px[::stride].copy(), py[::stride].copy(),
                                  pw[::stride].copy(), prediction[0], prediction[1],
                                  prediction[2], n_xy, n_yaw,
                                  step_cells, step_xy, step_yaw, False, prior)
    for _ in range(window.refine_levels):
        step_xy /= 2.0
        step_yaw /= 2.0
        x, y, yaw, _ = _search_kernel(*head, px, py, pw, x, y, yaw, REFINE_HALF_STEPS,
                                      REFINE_HALF_STEPS, 0, step_xy, step_yaw, True, prior)
    pose = np.array([x, y, wrap_angle(yaw)])
    placed = transform_points(pose, points)
    distance = field.distance_at(placed)
    score = float(np.sum(field.likelihood_of(distance))) / n
    quality = float(np.count_nonzero(distance <= inlier_distance_m)) / n
    return MatchResult(pose, score, quality, n, prediction)


def reach_bounds(scan_points_xy: np.ndarray, prediction_xyyaw: np.ndarray,
                 window: SearchWindow, margin_m: float = 0.0) -> Bounds:
    """The rectangle the scan ``scan_points_xy`` can reach when placed anywhere in ``window``
    around ``prediction_xyyaw``: its bounding box at the prediction grown by the window's reach,
    the yaw window's sweep at the scan's radius and ``margin_m``.

    Example:
        >>> reach_bounds(np.array([[1.0, 0.0]]), np.zeros(3), SearchWindow(0.0, 0.0, 0.1, 0.1))
        ((1.0, 0.0), (1.0, 0.0))
    """
    placed = transform_points(prediction_xyyaw, scan_points_xy)
    origin = np.asarray(prediction_xyyaw, dtype=np.float64)[:2]
    radius = float(np.max(np.linalg.norm(placed - origin, axis=1))) if len(placed) else 0.0
    sweep = 2.0 * radius * math.sin(min(window.yaw_rad, math.pi / 2) / 2.0)
    grow = window.reach_m + sweep + margin_m
    lo = (placed.min(axis=0) if len(placed) else origin) - grow
    hi = (placed.max(axis=0) if len(placed) else origin) + grow
    return (float(lo[0]), float(lo[1])), (float(hi[0]), float(hi[1]))


def field_around(points_xy: np.ndarray, scan_points_xy: np.ndarray,
                 prediction_xyyaw: np.ndarray, window: SearchWindow, resolution_m: float,
                 sigma_m: float, margin_m: float) -> LikelihoodField:
    """The likelihood field of the hit points ``points_xy`` (map frame) over
    :func:`reach_bounds` of the scan ``scan_points_xy`` (with ``margin_m``)."""
    bounds = reach_bounds(scan_points_xy, prediction_xyyaw, window, margin_m)
    return LikelihoodField.from_points(points_xy, bounds, resolution_m, sigma_m)


def score_curvature(field: LikelihoodField, points_xy: np.ndarray, pose_xyyaw: np.ndarray,
                    step_m: float) -> np.ndarray:
    """``2 x 2``: minus the Hessian in ``(x, y)`` (per square metre) of the summed likelihood of
    ``points_xy`` (``[n, 2]``, robot frame) placed at ``pose_xyyaw`` on ``field``, by central
    differences of ``step_m`` metres. Large along directions the map pins down, near 0 along one
    it does not (the axis of a corridor), so its eigenvectors give the shape of the match's
    uncertainty.

    Use a step of whole field cells: the nearest hit of a point along a surface then moves by
    whole hits, and the curvature along the surface cancels.

    Example (a wall 1 m ahead pins x, not y):
        >>> wall = np.stack([np.full(201, 1.0), np.linspace(-2, 2, 201)], axis=1)
        >>> field = LikelihoodField.from_points(wall, ((-1.0, -3.0), (2.0, 3.0)), 0.02, 0.05)
        >>> h = score_curvature(field, wall[50:150:3], np.zeros(3), 0.04)
        >>> bool(h[0, 0] > 100 * abs(h[1, 1]))
        True
    """
    points = np.ascontiguousarray(np.asarray(points_xy, dtype=np.float64).reshape(-1, 2))
    pose = np.asarray(pose_xyyaw, dtype=np.float64).reshape(3)
    head = (field.likelihood, field.labels, field.hit_xy, field.origin_x_m, field.origin_y_m,
            field.resolution_m, 0.5 / field.sigma_m**2)
    px, py = np.ascontiguousarray(points[:, 0]), np.ascontiguousarray(points[:, 1])

    def score(dx: float, dy: float) -> float:
        return _search_kernel(*head, px, py, np.ones(len(px)), pose[0] + dx, pose[1] + dy,
                              pose[2], 0, 0, 0, step_m, step_m, True, NO_PRIOR)[3]

    h = float(step_m)
    centre = score(0.0, 0.0)
    hxx = (score(h, 0.0) - 2.0 * centre + score(-h, 0.0)) / (h * h)
    hyy = (score(0.0, h) - 2.0 * centre + score(0.0, -h)) / (h * h)
    hxy = (score(h, h) - score(h, -h) - score(-h, h) + score(-h, -h)) / (4.0 * h * h)
    return -np.array([[hxx, hxy], [hxy, hyy]])
