"""SLAM quality metrics: trajectory error and map accuracy (pure functions of arrays).

Both compare in the map frame, with no alignment: every back end starts at the true start pose,
so the estimate and the truth share their frame.
"""

from __future__ import annotations

import cv2
import numpy as np

from rasls.mapping.cells import FREE, OCCUPIED


def absolute_trajectory_error(estimated: np.ndarray, true: np.ndarray) -> float:
    """Absolute trajectory error: the RMSE, in metres, of the estimated positions against the
    true positions at the same instants.

    Args:
        estimated: ``[T, >=2]`` estimated poses (``x m, y m[, yaw]``).
        true: ``[T, >=2]`` true poses at the same instants.

    Raises:
        ValueError: the two trajectories differ in length or are empty.

    Example:
        >>> absolute_trajectory_error(np.array([[0.0, 0.0], [1.0, 0.3]]),
        ...                           np.array([[0.0, 0.0], [1.0, 0.0]])).__round__(6)
        0.212132
    """
    est = np.asarray(estimated, dtype=np.float64)
    ref = np.asarray(true, dtype=np.float64)
    if est.ndim != 2 or ref.ndim != 2 or est.shape[1] < 2 or ref.shape[1] < 2:
        raise ValueError(f"absolute_trajectory_error: trajectories must be [T, >=2], got "
                         f"{est.shape} and {ref.shape}")
    if len(est) != len(ref) or len(est) == 0:
        raise ValueError(f"absolute_trajectory_error: the trajectories must have the same, "
                         f"non-zero length, got {len(est)} and {len(ref)}")
    error = est[:, :2] - ref[:, :2]
    return float(np.sqrt(np.mean(np.sum(error * error, axis=1))))


def map_accuracy(belief: np.ndarray, truth: np.ndarray) -> float:
    """Share of the known belief cells (FREE or OCCUPIED) whose value the ground truth agrees
    with; ``nan`` when no cell is known.

    Args:
        belief: ``uint8 H x W`` trinary belief map.
        truth: ``uint8 h x w`` ground-truth occupancy (FREE / OCCUPIED), laid on the belief's
            grid from the same corner (e.g. :attr:`rasls.scene.raster.GroundTruthRaster.occupancy`
            of the belief map's scene); where it is smaller than the belief, the cells beyond it
            count as FREE (nothing stands there).

    Example:
        >>> belief = np.array([[1, 2, 0], [1, 1, 2]], dtype=np.uint8)
        >>> truth = np.array([[1, 2], [1, 2]], dtype=np.uint8)
        >>> map_accuracy(belief, truth)   # 3 of the 5 known cells agree (column 2 is FREE)
        0.6
    """
    belief = np.asarray(belief)
    truth = np.asarray(truth)
    if belief.ndim != 2 or truth.ndim != 2:
        raise ValueError(f"map_accuracy: belief and truth must be 2-D, got {belief.shape} and "
                         f"{truth.shape}")
    laid = np.full(belief.shape, FREE, dtype=np.uint8)
    h, w = min(truth.shape[0], belief.shape[0]), min(truth.shape[1], belief.shape[1])
    laid[:h, :w] = truth[:h, :w]
    known = (belief == FREE) | (belief == OCCUPIED)
    n_known = int(np.count_nonzero(known))
    if n_known == 0:
        return float("nan")
    return float(np.count_nonzero(known & (belief == laid))) / n_known


EIGHT_NEIGHBOURS = np.ones((3, 3), dtype=np.uint8)
"""Structuring element of a cell and its 8 neighbours."""

MAP_ERROR_KINDS = ("occupied_beside_wall", "occupied_in_free_space", "free_on_wall_edge",
                   "free_inside_wall")
"""Keys of :func:`map_errors`, the four ways a known belief cell can disagree with the truth."""


def map_errors(belief: np.ndarray, truth: np.ndarray) -> dict[str, float]:
    """Where the belief disagrees with the truth, as shares of its known cells (the four shares
    sum to ``1 - map_accuracy(belief, truth)``; all ``nan`` when no cell is known).

    - ``occupied_beside_wall``: drawn OCCUPIED on a free cell that touches (8-neighbourhood) a
      truly occupied one: a wall or piece of furniture drawn a cell too thick or a cell off;
    - ``occupied_in_free_space``: drawn OCCUPIED on a free cell with no occupied neighbour: a
      wall drawn more than a cell from where it stands (a pose error) or a spurious return;
    - ``free_on_wall_edge``: drawn FREE on an occupied cell that touches a free one: a beam
      taken through the edge of a wall;
    - ``free_inside_wall``: drawn FREE on an occupied cell surrounded by occupied ones.

    ``truth`` is laid on the belief's grid as in :func:`map_accuracy`.

    Example:
        >>> truth = np.array([[1, 1, 2, 2, 2]] * 3, dtype=np.uint8)   # a wall from column 2
        >>> belief = np.array([[2, 2, 2, 2, 2],
        ...                    [1, 1, 2, 2, 2],
        ...                    [0, 1, 1, 1, 2]], dtype=np.uint8)
        >>> [round(share * 14, 6) for share in map_errors(belief, truth).values()]  # 14 known
        [1.0, 1.0, 1.0, 1.0]
    """
    belief = np.asarray(belief)
    truth = np.asarray(truth)
    if belief.ndim != 2 or truth.ndim != 2:
        raise ValueError(f"map_errors: belief and truth must be 2-D, got {belief.shape} and "
                         f"{truth.shape}")
    occupied = np.zeros(belief.shape, dtype=bool)
    h, w = min(truth.shape[0], belief.shape[0]), min(truth.shape[1], belief.shape[1])
    occupied[:h, :w] = truth[:h, :w] == OCCUPIED
    known = (belief == FREE) | (belief == OCCUPIED)
    n_known = int(np.count_nonzero(known))
    if n_known == 0:
        return dict.fromkeys(MAP_ERROR_KINDS, float("nan"))
    beside_occupied = _touches(occupied)
    beside_free = _touches(~occupied)
    drawn_occupied = (belief == OCCUPIED) & ~occupied
    drawn_free = (belief == FREE) & occupied
    counts = (drawn_occupied & beside_occupied, drawn_occupied & ~beside_occupied,
              drawn_free & beside_free, drawn_free & ~beside_free)
    return {kind: float(np.count_nonzero(cells)) / n_known
            for kind, cells in zip(MAP_ERROR_KINDS, counts, strict=True)}


def _touches(cells: np.ndarray) -> np.ndarray:
    """Bool mask of the cells with one of ``cells`` in their 8-neighbourhood (themselves
    included); outside the grid counts as not one of them."""
    return cv2.dilate(cells.view(np.uint8), EIGHT_NEIGHBOURS).view(bool)
