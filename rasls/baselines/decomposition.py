"""Dual-space decomposition (DUDE) of a free-space mask into nearly convex regions.

Pure mask geometry on numpy and OpenCV, with no planner, environment or torch: the
region-by-region explorer of :mod:`rasls.baselines.dude` calls :func:`decompose_free_space`
on the belief's free space at every decision.

**Method** (:func:`decompose_free_space`), after Lien and Amato's approximate convex
decomposition (ACD) and Liu, Xi and Lien's dual-space decomposition (DUDE):

1. The free space is the known-free cells, after a morphological opening with a square of side
   ``2 * opening_cells + 1`` so that slivers between lidar beams make no concavities.
2. Each 8-connected piece of it is traced with ``cv2.findContours`` (``RETR_CCOMP``: the outer
   boundary and its holes). The *concavity* of an outer-boundary point is its distance to the
   convex hull: the depth of the pocket of the dual space (hull minus shape) it lies in, from
   ``cv2.convexHull(..., returnPoints=False)`` and ``cv2.convexityDefects`` (whose depth is in
   1/256 cells; :func:`decompose_free_space` converts it to metres with the cell size).
3. Holes (obstacles or unknown patches inside the piece) are components of DUDE's dual space in
   their own right. A hole's concavity is taken to be its *diameter* (the largest distance between
   two of its boundary points): an obstacle that wide hides that much free space behind it, and
   once it is joined to the outer boundary it becomes a pocket about that deep. Holes no wider than
   the threshold are DUDE's *topological noise* (a desk, a pillar, an unobserved patch): they are
   filled before the analysis and never cut to. Wider holes are *structural*: resolved, as in ACD,
   by a *bridge*, the shortest free segment from the hole to the outer boundary or to another
   structural hole; after the bridge the hole is part of the outer boundary and its pocket is
   measured like any other.
4. The most concave feature deeper than ``concavity_threshold_m`` is resolved with a cut: from the
   deepest point ``p`` of a pocket to the nearest boundary point ``q`` that it sees through free
   space and that lies *opposite* it: the cut's direction lies in the notch's cone (between the
   extensions of the two boundary edges at ``p``, estimated over ``notch_tangent_m`` of boundary,
   give or take ``cut_cone_tolerance_deg``, so that both angles at ``p`` become convex), and the
   boundary from ``p`` to ``q`` is at least ``cut_detour_ratio`` times longer than the cut (so a
   cut never runs along the wall it starts from). A cut is made only if it leaves two pieces of at
   least ``min_region_area_m2`` (a bridge, which splits nothing, one); otherwise the piece's next
   feature is tried. The cut is drawn as a 4-connected obstacle line ``cut_width_cells`` wide
   (which separates 8-connected pieces), the pieces it leaves are traced again, and so on until no
   piece has a feature deeper than the threshold or ``max_cuts`` cuts are made (the largest
   components are cut first).
5. Regions are the 8-connected components of the cut free space (``cv2.connectedComponents``).
   Pieces smaller than ``min_region_area_m2`` that a cut left over, and the cells of the cut lines,
   join the region they touch; two regions are adjacent when they touch across a cut line. Free
   cells that the opening removed join the region they touch, so the labels cover every free cell
   reachable from a region through free cells.

This is a raster reading of the papers, not their polygon algorithms: concavities are measured
on pixel contours; a hole's concavity is its diameter (DUDE classifies holes by their concavity in
the dual space without one closed formula); and each cut goes to the nearest visible opposite
boundary point rather than to a pair of notches chosen by ACD's cut score.

References:
    J.-M. Lien and N. M. Amato, "Approximate convex decomposition of polygons", Computational
    Geometry 35(1-2), 2006. G. Liu, Z. Xi and J.-M. Lien, "Dual-space decomposition of 2D complex
    shapes", CVPR 2014.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import cv2
import numpy as np

from rasls.config import (
    is_finite_number,
    require,
    require_int,
    require_non_negative,
    require_positive,
)

__all__ = ["Decomposition", "DecompositionConfig", "decompose_free_space"]

_SAMPLES_PER_CELL = 4
"""Points per cell at which a candidate cut is checked to lie in free space (a sampling density
of the check, not a tuning knob)."""
_CANDIDATE_BATCH = 64
"""Candidate cuts checked for free space at once, nearest first."""
_DEPTH_SCALE = 256.0
"""``cv2.convexityDefects`` reports depths in 1/256 of a cell."""


@dataclass(frozen=True)
class DecompositionConfig:
    """The decomposition's thresholds."""

    concavity_threshold_m: float = 2.5
    """Pockets and holes deeper (wider) than this are cut (the published DUDE setting)."""
    opening_cells: int = 1
    """Half-side of the square that opens the free space first (0: no opening)."""
    max_cuts: int = 64
    """Cap on the cuts of one decomposition."""
    min_region_area_m2: float = 1.0
    """A cut must leave two pieces of at least this area; smaller leftovers join a neighbour."""
    cut_width_cells: int = 1
    """Width of the obstacle line drawn for a cut."""
    notch_tangent_m: float = 0.25
    """Length of boundary over which the edge directions at a notch are estimated."""
    cut_cone_tolerance_deg: float = 15.0
    """How far outside the notch's cone a cut may point."""
    cut_detour_ratio: float = 1.25
    """The boundary between a cut's ends must be at least this many times longer than the cut."""

    def __post_init__(self) -> None:
        owner = type(self).__name__
        require_positive(self, "concavity_threshold_m", "notch_tangent_m")
        require_non_negative(self, "min_region_area_m2")
        require_int(self, 0, "opening_cells", "max_cuts")
        require_int(self, 1, "cut_width_cells")
        tol = self.cut_cone_tolerance_deg
        require(is_finite_number(tol) and 0 <= tol < 90, owner, "cut_cone_tolerance_deg",
                "must lie in [0, 90)", tol)
        ratio = self.cut_detour_ratio
        require(is_finite_number(ratio) and ratio >= 1, owner, "cut_detour_ratio",
                "must be a finite number >= 1", ratio)


@dataclass(frozen=True, eq=False)
class Decomposition:
    """Regions of a free-space mask.

    Attributes:
        labels: int32 ``H x W``: 0 off the free space, else the region ``1 .. num_regions``.
        num_regions: the number of regions.
        adjacency: pairs ``(i, j)``, ``i < j``, of regions that touch across a cut line.
        cuts_rc: int64 ``[n, 2, 2]``: the end cells ``((row, col), (row, col))`` of each cut, in
            the order they were made.
        cut_concavity_m: float64 ``[n]``: the concavity (pocket depth or hole diameter) each cut
            resolved, metres.
        free: bool ``H x W``: the free space after the opening.
    """

    labels: np.ndarray
    num_regions: int
    adjacency: frozenset[tuple[int, int]]
    cuts_rc: np.ndarray
    cut_concavity_m: np.ndarray
    free: np.ndarray

    def neighbours(self, region: int) -> set[int]:
        """The regions adjacent to ``region``."""
        return {j if i == region else i for i, j in self.adjacency if region in (i, j)}


@dataclass(frozen=True)
class _Limits:
    """The decomposition's thresholds in cells."""

    concavity_cells: float
    min_area_cells: float
    tangent_cells: int
    cone_tolerance_rad: float
    detour_ratio: float
    cut_width_cells: int


@dataclass(frozen=True)
class _Cut:
    """A cut of one piece, in the piece's crop coordinates ``(x, y)``."""

    p_xy: tuple[int, int]
    q_xy: tuple[int, int]
    concavity_cells: float
    remaining: np.ndarray
    """The piece's mask with the cut removed."""
    sub_labels: np.ndarray
    sub_stats: np.ndarray


def _feret_diameter_cells(points_xy: np.ndarray) -> float:
    """The largest distance between two of ``points_xy`` (``[n, 2]``), cells."""
    hull = cv2.convexHull(points_xy.astype(np.int32)).reshape(-1, 2).astype(np.float64)
    if len(hull) < 2:
        return 0.0
    d = np.linalg.norm(hull[:, None, :] - hull[None, :, :], axis=-1)
    return float(d.max())


def _defects(contour: np.ndarray) -> list[tuple[int, float]]:
    """``(far point index, depth in cells)`` of each pocket of a closed contour ``[n, 1, 2]``.

    ``cv2.convexityDefects`` refuses a few pixel contours that run back over themselves (one-cell
    wide spurs) with "hull indices are not monotonous"; those are measured directly: the distance
    of every contour point between two consecutive hull points to the chord joining them.
    """
    if len(contour) < 4:
        return []
    hull = cv2.convexHull(contour, returnPoints=False)
    if hull is None or len(hull) < 3:
        return []
    try:
        found = cv2.convexityDefects(contour, hull)
    except cv2.error:
        return _defects_direct(contour.reshape(-1, 2).astype(np.float64),
                               np.sort(hull.reshape(-1)))
    if found is None:
        return []
    return [(int(far), float(depth) / _DEPTH_SCALE) for _, _, far, depth in found.reshape(-1, 4)]


def _defects_direct(points: np.ndarray, hull_idx: np.ndarray) -> list[tuple[int, float]]:
    out: list[tuple[int, float]] = []
    n = len(points)
    for k in range(len(hull_idx)):
        i, j = int(hull_idx[k]), int(hull_idx[(k + 1) % len(hull_idx)])
        idx = np.arange(i + 1, j if j > i else j + n) % n
        if idx.size == 0:
            continue
        a, b = points[i], points[j]
        chord = b - a
        length = float(np.hypot(*chord))
        rel = points[idx] - a
        if length == 0:
            depth = np.hypot(rel[:, 0], rel[:, 1])
        else:
            depth = np.abs(chord[0] * rel[:, 1] - chord[1] * rel[:, 0]) / length
        far = int(np.argmax(depth))
        if depth[far] > 0:
            out.append((int(idx[far]), float(depth[far])))
    return out


def _arc_lengths(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Cumulative boundary length at each point of a closed contour, and the total."""
    steps = np.linalg.norm(np.diff(points, axis=0, append=points[:1]), axis=1)
    return np.concatenate([[0.0], np.cumsum(steps[:-1])]), float(steps.sum())


def _signed_area(points: np.ndarray) -> float:
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _in_notch_cone(points: np.ndarray, ip: int, orientation: float, targets: np.ndarray,
                   limits: _Limits) -> np.ndarray:
    """Bool ``[m]``: whether the direction from ``points[ip]`` to each target resolves the notch.

    The cone runs from the extension of the incoming boundary edge, turning towards the interior,
    to the backwards extension of the outgoing edge; ``orientation`` is the contour's signed area
    (positive: interior on the left of the direction of travel).
    """
    n = len(points)
    k = min(limits.tangent_cells, max(1, (n - 1) // 2))
    p = points[ip]
    e_in = p - points[(ip - k) % n]
    e_out = points[(ip + k) % n] - p
    if not e_in.any() or not e_out.any():
        return np.ones(len(targets), dtype=bool)
    sign = 1.0 if orientation >= 0 else -1.0

    def turn(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Angle from ``u`` to ``v`` towards the interior, in ``[0, 2 pi)``."""
        cross = u[0] * v[..., 1] - u[1] * v[..., 0]
        dot = u[0] * v[..., 0] + u[1] * v[..., 1]
        return np.mod(np.arctan2(sign * cross, dot), 2 * math.pi)

    span = float(turn(e_in, -e_out))
    theta = turn(e_in, targets - p)
    tol = limits.cone_tolerance_rad
    return (theta <= span + tol) | (theta >= 2 * math.pi - tol)


def _sees(shape: np.ndarray, p: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """Bool ``[m]``: whether the segment from ``p`` to each target ``(x, y)`` lies in ``shape``."""
    if len(targets) == 0:
        return np.zeros(0, dtype=bool)
    longest = float(np.max(np.linalg.norm(targets - p, axis=1)))
    t = np.linspace(0.0, 1.0, max(2, math.ceil(_SAMPLES_PER_CELL * longest) + 1))
    pts = np.rint(p[None, None, :] + t[None, :, None] * (targets - p)[:, None, :]).astype(np.int64)
    return shape[pts[..., 1], pts[..., 0]].all(axis=1)


def _first_visible(shape: np.ndarray, p: np.ndarray, targets: np.ndarray,
                   order: np.ndarray) -> int | None:
    """Index (into ``targets``) of the first target in ``order`` that ``p`` sees."""
    for start in range(0, len(order), _CANDIDATE_BATCH):
        batch = order[start:start + _CANDIDATE_BATCH]
        seen = np.flatnonzero(_sees(shape, p, targets[batch]))
        if seen.size:
            return int(batch[seen[0]])
    return None


def _pocket_target(shape: np.ndarray, outer: np.ndarray, ip: int, holes: list[np.ndarray],
                   limits: _Limits) -> tuple[np.ndarray, bool] | None:
    """The end of the cut from the pocket point ``outer[ip]``, and whether it lies on a hole."""
    p = outer[ip]
    arc, total = _arc_lengths(outer)
    along = np.abs(arc - arc[ip])
    along = np.minimum(along, total - along)
    d_outer = np.linalg.norm(outer - p, axis=1)
    ok_outer = (d_outer > 0) & (along >= limits.detour_ratio * d_outer)
    hole_pts = np.concatenate(holes) if holes else np.zeros((0, 2))
    targets = np.concatenate([outer[ok_outer], hole_pts])
    if len(targets) == 0:
        return None
    on_hole = np.concatenate([np.zeros(int(ok_outer.sum()), bool), np.ones(len(hole_pts), bool)])
    in_cone = _in_notch_cone(outer, ip, _signed_area(outer), targets, limits)
    targets, on_hole = targets[in_cone], on_hole[in_cone]
    d = np.linalg.norm(targets - p, axis=1)
    k = _first_visible(shape, p, targets, np.argsort(d, kind="stable"))
    return None if k is None else (targets[k], bool(on_hole[k]))


def _bridge(shape: np.ndarray, hole: np.ndarray, others: np.ndarray) -> tuple[np.ndarray,
                                                                              np.ndarray] | None:
    """The shortest segment over ``shape`` from a point of ``hole`` to one of ``others``."""
    if len(others) == 0:
        return None
    d = np.linalg.norm(hole[:, None, :] - others[None, :, :], axis=-1)
    for flat in np.argsort(d, axis=None, kind="stable")[:_CANDIDATE_BATCH * 16]:
        i, j = np.unravel_index(flat, d.shape)
        if _sees(shape, hole[i], others[j:j + 1])[0]:
            return hole[i], others[j]
    return None


def _cut_piece(mask: np.ndarray, limits: _Limits) -> _Cut | None:
    """The cut that resolves the most concave feature of one 8-connected piece, if any.

    ``mask`` is the piece (uint8, with a border of at least one zero cell).
    """
    contours, hierarchy = cv2.findContours(mask, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return None
    links = hierarchy.reshape(-1, 4)
    outer_idx = max((i for i in range(len(contours)) if links[i, 3] < 0),
                    key=lambda i: len(contours[i]))
    shape = mask.copy()
    holes: list[np.ndarray] = []
    hole_concavity: list[float] = []
    noise: list[np.ndarray] = []
    for i in np.flatnonzero(links[:, 3] == outer_idx):
        points = contours[i].reshape(-1, 2)
        _, _, w, h = cv2.boundingRect(points)
        # The box's diagonal bounds the diameter: most holes (furniture legs) stop here.
        diameter = 0.0 if math.hypot(w, h) <= limits.concavity_cells \
            else _feret_diameter_cells(points)
        if diameter > limits.concavity_cells:
            holes.append(points.astype(np.float64))
            hole_concavity.append(diameter)
        else:
            noise.append(contours[i])
    if noise:  # topological noise: filled
        cv2.drawContours(shape, noise, -1, 1, thickness=cv2.FILLED)
    outer = contours[outer_idx].reshape(-1, 2).astype(np.float64)
    features = [(depth, "pocket", ip) for ip, depth in _defects(contours[outer_idx])
                if depth > limits.concavity_cells]
    features += [(c, "hole", k) for k, c in enumerate(hole_concavity)]
    features.sort(key=lambda f: -f[0])
    for concavity, kind, index in features:
        if kind == "pocket":
            found = _pocket_target(shape, outer, index, holes, limits)
            if found is None:
                continue
            p, (q, to_hole) = outer[index], found
        else:
            others = [outer] + [h for k, h in enumerate(holes) if k != index]
            segment = _bridge(shape, holes[index], np.concatenate(others))
            if segment is None:
                continue
            (p, q), to_hole = segment, True
        cut = _apply(mask, p, q, concavity, to_hole, limits)
        if cut is not None:
            return cut
    return None


def _apply(mask: np.ndarray, p: np.ndarray, q: np.ndarray, concavity: float, to_hole: bool,
           limits: _Limits) -> _Cut | None:
    """``mask`` cut from ``p`` to ``q``, unless the cut leaves too small pieces."""
    line = np.zeros_like(mask)
    p_xy = (int(p[0]), int(p[1]))
    q_xy = (int(q[0]), int(q[1]))
    cv2.line(line, p_xy, q_xy, 1, thickness=limits.cut_width_cells, lineType=cv2.LINE_4)
    remaining = mask & (1 - line)
    _, sub_labels, sub_stats, _ = cv2.connectedComponentsWithStats(remaining, connectivity=8)
    big = int(np.count_nonzero(sub_stats[1:, cv2.CC_STAT_AREA] >= limits.min_area_cells))
    if big >= 2 or (to_hole and big >= 1):
        return _Cut(p_xy, q_xy, concavity, remaining, sub_labels, sub_stats)
    return None


def _open(free: np.ndarray, opening_cells: int) -> np.ndarray:
    if opening_cells <= 0:
        return free.copy()
    side = 2 * opening_cells + 1
    kernel = np.ones((side, side), np.uint8)
    return cv2.morphologyEx(free.view(np.uint8), cv2.MORPH_OPEN, kernel).view(bool)


def _spread_labels(labels: np.ndarray, within: np.ndarray) -> np.ndarray:
    """``labels`` grown, one ring of 8-neighbours at a time, over the unlabelled cells of
    ``within`` (a cell reached by several regions at once joins the highest label)."""
    labels = labels.copy()
    todo = within & (labels == 0)
    kernel = np.ones((3, 3), np.uint8)
    while todo.any():
        rows, cols = np.nonzero(todo)
        r0, r1 = max(rows.min() - 1, 0), rows.max() + 2
        c0, c1 = max(cols.min() - 1, 0), cols.max() + 2
        window = labels[r0:r1, c0:c1]
        grown = cv2.dilate(window.astype(np.float32), kernel)
        newly = todo[r0:r1, c0:c1] & (grown > 0)
        if not newly.any():
            break
        window[newly] = grown[newly].astype(np.int32)
        todo[r0:r1, c0:c1] &= ~newly
    return labels


def _touching_pairs(labels: np.ndarray) -> frozenset[tuple[int, int]]:
    """Pairs ``(i, j)``, ``i < j``, of labels on 4-neighbouring cells."""
    pairs = []
    for a, b in ((labels[:, :-1], labels[:, 1:]), (labels[:-1, :], labels[1:, :])):
        m = (a > 0) & (b > 0) & (a != b)
        if m.any():
            pairs.append(np.stack([np.minimum(a[m], b[m]), np.maximum(a[m], b[m])], axis=1))
    if not pairs:
        return frozenset()
    unique = np.unique(np.concatenate(pairs), axis=0)
    return frozenset((int(i), int(j)) for i, j in unique)


def decompose_free_space(free: np.ndarray, resolution_m: float,
                         config: DecompositionConfig | None = None) -> Decomposition:
    """Cut the free space ``free`` (bool ``H x W``) into nearly convex regions (DUDE).

    See the module docstring for the method. ``resolution_m`` is the cell size, which turns the
    config's metres into cells.

    Example:
        >>> free = np.zeros((40, 90), dtype=bool)  # 0.1 m cells
        >>> free[1:39, 1:40] = free[1:39, 50:89] = True  # two 3.9 m x 3.8 m rooms
        >>> free[30:38, 40:50] = True  # joined by a 0.8 m doorway near one end
        >>> d = decompose_free_space(free, 0.1)
        >>> d.num_regions, sorted(d.adjacency), bool(d.labels[20, 20] != d.labels[20, 70])
        (2, [(1, 2)], True)
    """
    config = config or DecompositionConfig()
    free = np.asarray(free, dtype=bool)
    if free.ndim != 2:
        raise ValueError(f"free must be a 2D mask, got shape {free.shape}")
    if not (is_finite_number(resolution_m) and resolution_m > 0):
        raise ValueError(f"resolution_m must be a positive number, got {resolution_m!r}")
    limits = _Limits(
        concavity_cells=config.concavity_threshold_m / resolution_m,
        min_area_cells=config.min_region_area_m2 / resolution_m**2,
        tangent_cells=max(1, math.ceil(config.notch_tangent_m / resolution_m)),
        cone_tolerance_rad=math.radians(config.cut_cone_tolerance_deg),
        detour_ratio=config.cut_detour_ratio,
        cut_width_cells=config.cut_width_cells,
    )
    opened = _open(free, config.opening_cells)
    work = np.pad(opened, 1).astype(np.uint8)  # the zero border keeps contours off the edge
    n_comp, comp, comp_stats, _ = cv2.connectedComponentsWithStats(work, connectivity=8)
    comp_area = comp_stats[:, cv2.CC_STAT_AREA]
    queue: deque[tuple[int, int, np.ndarray]] = deque()
    for k in sorted(range(1, n_comp), key=lambda k: -comp_area[k]):
        if comp_area[k] >= limits.min_area_cells:
            x, y, w, h = comp_stats[k, :4]
            crop = comp[y - 1:y + h + 1, x - 1:x + w + 1] == k
            queue.append((int(x) - 1, int(y) - 1, crop.astype(np.uint8)))
    cuts: list[tuple[tuple[int, int], tuple[int, int]]] = []
    concavities: list[float] = []
    while queue and len(cuts) < config.max_cuts:
        x0, y0, mask = queue.popleft()
        cut = _cut_piece(mask, limits)
        if cut is None:
            continue
        h, w = mask.shape
        removed = (mask == 1) & (cut.remaining == 0)
        work[y0:y0 + h, x0:x0 + w][removed] = 0
        # Padded (x, y) -> unpadded (row, col).
        cuts.append(((y0 + cut.p_xy[1] - 1, x0 + cut.p_xy[0] - 1),
                     (y0 + cut.q_xy[1] - 1, x0 + cut.q_xy[0] - 1)))
        concavities.append(cut.concavity_cells * resolution_m)
        for k in range(1, len(cut.sub_stats)):
            sx, sy, sw, sh, area = cut.sub_stats[k]
            if area >= limits.min_area_cells:
                sub = cut.sub_labels[sy - 1:sy + sh + 1, sx - 1:sx + sw + 1] == k
                queue.append((x0 + int(sx) - 1, y0 + int(sy) - 1, sub.astype(np.uint8)))

    n_pieces, pieces = cv2.connectedComponents(work, connectivity=8, ltype=cv2.CV_32S)
    pieces, comp = pieces[1:-1, 1:-1], comp[1:-1, 1:-1]
    piece_area = np.bincount(pieces.ravel(), minlength=n_pieces)
    piece_comp = np.zeros(n_pieces, dtype=np.int64)
    piece_comp[pieces[opened]] = comp[opened]
    # Leftovers of cuts (pieces below the minimum area in a component above it) join a neighbour.
    keep = (piece_area >= limits.min_area_cells) | (comp_area[piece_comp] < limits.min_area_cells)
    keep[0] = False
    lut = np.zeros(n_pieces, dtype=np.int32)
    lut[keep] = np.arange(1, int(keep.sum()) + 1, dtype=np.int32)
    labels = _spread_labels(lut[pieces], opened)
    adjacency = _touching_pairs(labels)
    labels = _spread_labels(labels, free)
    return Decomposition(
        labels=labels,
        num_regions=int(keep.sum()),
        adjacency=adjacency,
        cuts_rc=np.array(cuts, dtype=np.int64).reshape(-1, 2, 2),
        cut_concavity_m=np.array(concavities, dtype=np.float64),
        free=opened,
    )
