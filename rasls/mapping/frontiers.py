"""Frontiers: FREE cells of a belief map that border UNKNOWN space, and their clusters.

Definition used throughout RASLS: a *frontier cell* is a FREE cell with at least one UNKNOWN
**4-neighbour** (up, down, left, right) inside the grid. The 4-neighbourhood is the default because
an 8-neighbourhood also flags free cells that touch unknown space only through a diagonal, which
mostly happens at the outside corners of walls whose far side is unknown and cannot be observed
from there. Cells beyond the grid edge are not unknown. Pass ``neighbourhood=8`` for the other
reading.

Frontier cells are clustered with 8-connectivity (a frontier line running diagonally stays one
cluster).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import cv2
import numpy as np

from rasls.mapping.cells import FREE, UNKNOWN
from rasls.mapping.grid import GridGeometry

EXPLORE_LITE_DISTANCE_WEIGHT = 3.0
"""``explore_lite``'s ``potential_scale``: a frontier's cost per metre of path to it."""
EXPLORE_LITE_SIZE_WEIGHT = 1.0
"""``explore_lite``'s ``gain_scale``: a frontier's gain per metre of its size (cells times the
cell side)."""
EXPLORE_LITE_MIN_FRONTIER_CELLS = 8
"""Frontier clusters of fewer cells are ignored by the nearest-frontier explorer (and by the
viewpoint graph's ``frontier_first`` far targets, which stand for its choice)."""


@cache
def _neighbour_kernel(neighbourhood: int) -> np.ndarray:
    if neighbourhood == 4:
        return cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
    if neighbourhood == 8:
        return np.ones((3, 3), dtype=np.uint8)
    raise ValueError(f"neighbourhood must be 4 or 8, got {neighbourhood}")


def frontier_mask(belief: np.ndarray, neighbourhood: int = 4) -> np.ndarray:
    """Bool ``H x W``: FREE cells with an UNKNOWN neighbour (4- or 8-neighbourhood).

    Example:
        >>> b = np.array([[1, 1, 0], [1, 1, 1], [2, 1, 1]], dtype=np.uint8)
        >>> frontier_mask(b).astype(int).tolist()
        [[0, 1, 0], [0, 0, 1], [0, 0, 0]]
    """
    belief = np.asarray(belief)
    unknown = (belief == UNKNOWN).view(np.uint8)
    # Dilation's default border is the minimum value, so outside the grid counts as not unknown.
    near_unknown = cv2.dilate(unknown, _neighbour_kernel(neighbourhood))
    return (belief == FREE) & (near_unknown != 0)


@dataclass(frozen=True, eq=False)
class FrontierCluster:
    """One 8-connected group of frontier cells.

    Attributes:
        cells_rc: ``[n, 2]`` int64 ``(row, col)`` of the cells, in row-major order.
        size: ``n``, the number of cells.
        centroid_xy: ``(2,)`` mean cell centre, metres (may lie off the frontier for curved ones).
        centroid_rc: ``(2,)`` mean ``(row, col)``, fractional cells.
        anchor_rc: ``(2,)`` int64: the cluster's cell nearest to the centroid, a goal on the
            frontier itself.
        anchor_xy: ``(2,)`` metres: the centre of ``anchor_rc``.
    """

    cells_rc: np.ndarray
    size: int
    centroid_xy: np.ndarray
    centroid_rc: np.ndarray
    anchor_rc: np.ndarray
    anchor_xy: np.ndarray


def frontier_clusters(
    belief: np.ndarray,
    grid: GridGeometry,
    min_size_cells: int = 1,
    *,
    neighbourhood: int = 4,
    mask: np.ndarray | None = None,
) -> list[FrontierCluster]:
    """Connected frontier clusters of at least ``min_size_cells`` cells, largest first.

    Args:
        belief: trinary belief map ``H x W``.
        grid: its geometry (for the metre coordinates).
        min_size_cells: clusters with fewer cells are dropped (default 1: keep all).
        neighbourhood: frontier definition, 4 (default) or 8; see :func:`frontier_mask`.
        mask: a precomputed :func:`frontier_mask` to reuse; computed when ``None``.

    Ties in size keep OpenCV's label order (the cluster whose first cell in row-major order comes
    first).
    """
    fmask = frontier_mask(belief, neighbourhood) if mask is None else np.asarray(mask, dtype=bool)
    if fmask.shape != grid.shape:
        raise ValueError(f"belief shape {fmask.shape} does not match the grid {grid.shape}")
    fmask = np.ascontiguousarray(fmask)
    n_labels, labels = cv2.connectedComponents(fmask.view(np.uint8), connectivity=8,
                                               ltype=cv2.CV_32S)
    if n_labels <= 1:
        return []
    # Statistics from the (few) frontier cells rather than OpenCV's full-image pass.
    flat = np.flatnonzero(fmask)
    labs = labels.reshape(-1)[flat]
    by_label = np.argsort(labs, kind="stable")  # keeps row-major order inside each cluster
    labs = labs[by_label]
    rows, cols = np.divmod(flat[by_label], fmask.shape[1])
    cells_all = np.stack([rows, cols], axis=1).astype(np.int64)
    sizes = np.bincount(labs, minlength=n_labels)
    keep = np.flatnonzero(sizes >= min_size_cells)
    keep = keep[keep > 0]
    if keep.size == 0:
        return []
    order = keep[np.argsort(-sizes[keep], kind="stable")]
    starts = np.searchsorted(labs, np.arange(n_labels + 1))
    counts = np.maximum(sizes, 1)
    centroids_rc = np.stack([np.bincount(labs, weights=rows, minlength=n_labels) / counts,
                             np.bincount(labs, weights=cols, minlength=n_labels) / counts], axis=1)
    d2 = ((cells_all - centroids_rc[labs]) ** 2).sum(axis=1)
    nearest_first = np.lexsort((d2, labs))  # by label, then by distance to the centroid
    anchors = cells_all[nearest_first[starts[order]]]
    res = grid.resolution_m
    origin_xy = np.array([grid.origin_x_m, grid.origin_y_m])
    centroid_xy = origin_xy + (centroids_rc[order, ::-1] + 0.5) * res
    anchor_xy = origin_xy + (anchors[:, ::-1] + 0.5) * res
    return [
        FrontierCluster(
            cells_rc=cells_all[starts[lab]:starts[lab + 1]],
            size=int(sizes[lab]),
            centroid_xy=centroid_xy[k],
            centroid_rc=centroids_rc[lab],
            anchor_rc=anchors[k],
            anchor_xy=anchor_xy[k],
        )
        for k, lab in enumerate(order)
    ]
