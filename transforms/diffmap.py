"""The paper's map reward ``r_p``: newly known area that survives an uncertainty filter.

A SLAM back end that corrects its pose re-draws the map a cell or two off: walls move, free
space spills into unknown space beside them, and a plain count of newly free cells rewards the
jitter. The paper (Sec. "Reward Space", eq. (4), Fig. 3) filters the frame-to-frame difference of
the belief map instead:

1. classify each cell's change between ``before`` and ``after``; a change is *consistent* when the
   cell is unchanged, or was UNKNOWN (unknown-to-free, unknown-to-occupied); it is *inconsistent*
   otherwise (free-to-occupied, occupied-to-free, known-to-unknown);
2. take the unknown-to-free cells, their 8-connected regions and each region's outer contour;
3. score each region by eq. (4): the mean, over its contour's pixels ``J``, of the number of
   8-neighbours whose change is consistent;
4. drop the regions whose score says they are unreliable, then open the kept mask
   morphologically (a square kernel) to remove slivers narrower than the kernel.

**Reading of the threshold.** The paper leaves the normalisation of eq. (4) and the direction of
its threshold (0.18) implicit. This module uses the reading of the authors' public code: the
*inconsistency* of a region is the share of inconsistent neighbours along its contour,

    ``inconsistency = 1 - mean_J(consistent 8-neighbours) / 8``,

a number in ``[0, 1]``, and a region is dropped when ``inconsistency > threshold`` (kept when
equal). Neighbours outside the map count as consistent (the map's edge is not a change). The
authors' code used 0.15; the paper, and the default here, is 0.18.

Example:
    >>> import numpy as np
    >>> before = np.zeros((7, 7), dtype=np.uint8)
    >>> after = before.copy()
    >>> after[1:6, 1:6] = 1                       # a 5 x 5 room seen for the first time
    >>> int(filter_new_area(before, after).sum())
    25
"""

from __future__ import annotations

import math
from functools import cache

import cv2
import numpy as np
import torch
from tensordict import TensorDictBase
from tensordict.utils import NestedKey

from rasls.mapping.cells import FREE, OCCUPIED, UNKNOWN

from .keys import BELIEF, REWARD
from .reward_term import RewardTermTransform

MAP_TERM = "map"
DEFAULT_THRESHOLD = 0.18
"""The paper's inconsistency threshold."""
DEFAULT_OPEN_KERNEL = 3
"""Side of the square opening kernel, cells."""
N_NEIGHBOURS = 8
"""Size of the 8-neighbourhood eq. (4) counts over."""


@cache
def _neighbour_offsets(row_stride: int) -> np.ndarray:
    """Flat offsets of the 8 neighbours of a cell in a C-ordered image of ``row_stride`` columns."""
    return np.array([dr * row_stride + dc for dr in (-1, 0, 1) for dc in (-1, 0, 1)
                     if (dr, dc) != (0, 0)], dtype=np.intp)


@cache
def _open_kernel(side: int) -> np.ndarray:
    return np.ones((side, side), dtype=np.uint8)


def _check_beliefs(before: np.ndarray, after: np.ndarray, owner: str) -> tuple[np.ndarray,
                                                                              np.ndarray]:
    before, after = np.asarray(before), np.asarray(after)
    for name, belief in (("before", before), ("after", after)):
        if belief.dtype != np.uint8:
            raise TypeError(f"{owner}: {name!r} must be a uint8 belief map, got {belief.dtype}")
        if belief.ndim != 2:
            raise ValueError(f"{owner}: {name!r} must be 2-D (H x W), got shape {belief.shape}")
        if belief.size and int(belief.max()) > OCCUPIED:
            raise ValueError(f"{owner}: {name!r} holds {int(belief.max())}; belief cells must be "
                             f"UNKNOWN={UNKNOWN}, FREE={FREE} or OCCUPIED={OCCUPIED}")
    if before.shape != after.shape:
        raise ValueError(f"{owner}: 'before' and 'after' shapes differ: {before.shape} vs "
                         f"{after.shape}")
    return np.ascontiguousarray(before), np.ascontiguousarray(after)


def _check_params(threshold: float, open_kernel: int, owner: str) -> tuple[float, int]:
    if isinstance(threshold, bool) or not isinstance(threshold, (int, float, np.floating)):
        raise TypeError(f"{owner}: 'threshold' must be a number, got {type(threshold).__name__}")
    if not 0.0 <= float(threshold) <= 1.0:  # also refuses NaN
        raise ValueError(f"{owner}: 'threshold' must lie in [0, 1], got {threshold}")
    if isinstance(open_kernel, bool) or not isinstance(open_kernel, (int, np.integer)):
        raise TypeError(f"{owner}: 'open_kernel' must be an int, got "
                        f"{type(open_kernel).__name__}")
    if open_kernel < 0:
        raise ValueError(f"{owner}: 'open_kernel' must be >= 0 (0 or 1 disables the opening), "
                         f"got {open_kernel}")
    if open_kernel > 1 and open_kernel % 2 == 0:
        raise ValueError(f"{owner}: 'open_kernel' must be odd (a centred square), got "
                         f"{open_kernel}")
    return float(threshold), int(open_kernel)


def new_free_mask(before: np.ndarray, after: np.ndarray) -> np.ndarray:
    """Bool ``H x W``: cells UNKNOWN in ``before`` and FREE in ``after`` (the raw map gain).

    Example:
        >>> import numpy as np
        >>> before = np.array([[0, 0, 1, 2]], dtype=np.uint8)
        >>> after = np.array([[1, 2, 1, 1]], dtype=np.uint8)
        >>> new_free_mask(before, after).tolist()
        [[True, False, False, False]]
    """
    before, after = _check_beliefs(before, after, "new_free_mask")
    return (before == UNKNOWN) & (after == FREE)


def region_inconsistency(before: np.ndarray, after: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Label the unknown-to-free regions and score each by eq. (4), as an inconsistency.

    Returns:
        ``labels``: ``int32 H x W``, 0 outside the unknown-to-free cells, ``1..n`` for its
        8-connected regions (OpenCV's order);
        ``inconsistency``: ``float64 [n + 1]``, the share of inconsistent 8-neighbours over each
        region's outer contour pixels, ``1 - mean_J(consistent neighbours) / 8``, in ``[0, 1]``;
        entry 0 (the background) is NaN.

    Example (one new cell with one free-to-occupied neighbour: 1 of 8 is inconsistent):
        >>> import numpy as np
        >>> before = np.array([[0, 0, 0], [0, 0, 1], [0, 0, 0]], dtype=np.uint8)
        >>> after = np.array([[0, 0, 0], [0, 1, 2], [0, 0, 0]], dtype=np.uint8)
        >>> labels, inconsistency = region_inconsistency(before, after)
        >>> int(labels[1, 1]), float(inconsistency[1])
        (1, 0.125)
    """
    before, after = _check_beliefs(before, after, "region_inconsistency")
    width = before.shape[1]
    new = ((before == UNKNOWN) & (after == FREE)).view(np.uint8)
    n_labels, labels = cv2.connectedComponents(new, connectivity=8, ltype=cv2.CV_32S)
    inconsistency = np.full(n_labels, np.nan)
    if n_labels <= 1:
        return labels, inconsistency
    # Outer contours of every region: in the two-level hierarchy, the contours without a parent
    # (a region inside another region's hole is top level too).
    contours, hierarchy = cv2.findContours(new, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
    outer = [contours[i] for i in np.flatnonzero(hierarchy[0, :, 3] < 0)]
    xy = np.concatenate(outer).reshape(-1, 2)  # OpenCV points are (column, row)
    pixels = np.sort(xy[:, 1].astype(np.intp) * width + xy[:, 0])
    pixels = pixels[np.r_[True, pixels[1:] != pixels[:-1]]]  # each contour pixel once
    rows, cols = np.divmod(pixels, width)
    # Inconsistent changes, padded with a consistent border (the map's edge is not a change),
    # gathered at the 8 neighbours of every contour pixel.
    inconsistent = ((before != UNKNOWN) & (before != after)).view(np.uint8)
    padded = cv2.copyMakeBorder(inconsistent, 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=0)
    centres = (rows + 1) * (width + 2) + (cols + 1)
    bad_neighbours = padded.reshape(-1)[centres[:, None] + _neighbour_offsets(width + 2)]
    pixel_labels = labels.reshape(-1)[pixels]
    bad_sum = np.bincount(pixel_labels, weights=bad_neighbours.sum(axis=1), minlength=n_labels)
    n_pixels = np.bincount(pixel_labels, minlength=n_labels)
    inconsistency[1:] = bad_sum[1:] / (N_NEIGHBOURS * n_pixels[1:])
    return labels, inconsistency


def filter_new_area(before: np.ndarray, after: np.ndarray, threshold: float = DEFAULT_THRESHOLD,
                    open_kernel: int = DEFAULT_OPEN_KERNEL) -> np.ndarray:
    """Bool ``H x W`` mask of the reliable newly known cells between two belief maps.

    The unknown-to-free cells whose region's inconsistency (:func:`region_inconsistency`) is at
    most ``threshold``, opened with a square kernel of side ``open_kernel``. The mask is always a
    subset of the unknown-to-free cells.

    Args:
        before, after: ``uint8 H x W`` belief maps (UNKNOWN / FREE / OCCUPIED) before and after
            the action.
        threshold: regions whose share of inconsistent contour neighbours exceeds it are dropped;
            in ``[0, 1]`` (1 keeps every region, 0 keeps only fully consistent ones).
        open_kernel: side of the square opening kernel, odd; 0 or 1 disables the opening.

    Raises:
        TypeError: a map is not ``uint8``, or a parameter has the wrong type.
        ValueError: shapes differ or are not 2-D, a cell is not a belief value, ``threshold``
            is outside ``[0, 1]``, ``open_kernel`` is negative or even.

    Example (a one-cell sliver next to a shifted wall is dropped, whatever the opening):
        >>> import numpy as np
        >>> before = np.array([[2, 1, 0, 0]] * 4, dtype=np.uint8)
        >>> after = np.array([[1, 2, 1, 0]] * 4, dtype=np.uint8)  # everything one cell right
        >>> int(filter_new_area(before, after, open_kernel=0).sum())
        0
    """
    threshold, open_kernel = _check_params(threshold, open_kernel, "filter_new_area")
    labels, inconsistency = region_inconsistency(before, after)
    keep = inconsistency <= threshold  # NaN (background) compares False
    # The common case (every region kept) needs no look-up.
    mask = ((labels != 0) if keep[1:].all() else np.take(keep, labels)).view(np.uint8)
    if open_kernel > 1 and mask.any():
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, _open_kernel(open_kernel))
    return mask.view(bool)


class DifferentialMapReward(RewardTermTransform):
    """``r_p``: the newly known area that survives :func:`filter_new_area`, in square metres.

    Reads the belief (``uint8 [*batch, H, W]``) at ``t`` and ``t+1``, computes
    ``r_p = scale * resolution_m**2 * (cells of filter_new_area(belief_t, belief_t+1))``, writes it
    under ``("reward_terms", "map")`` (``float32 [*batch, 1]``) and adds it into ``"reward"``.

    Args:
        resolution_m: side of a map cell, metres (0.05 in the paper).
        threshold: inconsistency threshold of :func:`filter_new_area` (default 0.18).
        open_kernel: opening kernel side of :func:`filter_new_area` (default 3).
        scale: reward per square metre (default 1.0).
        in_key: the belief entry.
        reward_key: the reward entry the term is added into.
        raw_key: when given, also write the raw (unfiltered) number of unknown-to-free cells,
            ``float32 [*batch, 1]``, under this key, for logs (e.g. ``("diffmap", "raw_cells")``);
            keep it out of ``"reward_terms"`` if you sum those entries.

    Example:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> before = torch.zeros(7, 7, dtype=torch.uint8)
        >>> after = before.clone()
        >>> after[1:6, 1:6] = 1                  # 25 new cells of 0.1 m x 0.1 m
        >>> t = TensorDict({"belief": before}, [])
        >>> t1 = TensorDict({"belief": after, "reward": torch.zeros(1)}, [])
        >>> out = DifferentialMapReward(resolution_m=0.1)._step(t, t1)
        >>> round(out["reward_terms", "map"].item(), 6)
        0.25
    """

    def __init__(self, resolution_m: float, threshold: float = DEFAULT_THRESHOLD,
                 open_kernel: int = DEFAULT_OPEN_KERNEL, scale: float = 1.0,
                 in_key: NestedKey = BELIEF, *, reward_key: NestedKey = REWARD,
                 raw_key: NestedKey | None = None) -> None:
        owner = type(self).__name__
        resolution_m = float(resolution_m)
        if not (math.isfinite(resolution_m) and resolution_m > 0.0):
            raise ValueError(f"{owner}: 'resolution_m' must be a positive number, "
                             f"got {resolution_m}")
        if not math.isfinite(float(scale)):
            raise ValueError(f"{owner}: 'scale' must be finite, got {scale}")
        self.threshold, self.open_kernel = _check_params(threshold, open_kernel, owner)
        self.resolution_m = resolution_m
        self.scale = float(scale)
        self.raw_key = raw_key
        super().__init__(MAP_TERM, in_keys=[in_key], reward_key=reward_key,
                         extra_keys=() if raw_key is None else (raw_key,))

    def _term(self, tensordict: TensorDictBase,
              next_tensordict: TensorDictBase) -> torch.Tensor:
        """The filtered new area (and, with ``raw_key``, writes the raw count into ``t+1``)."""
        b0, b1, batch = self._map_pair(tensordict, next_tensordict)
        kept = [int(np.count_nonzero(filter_new_area(x, y, self.threshold, self.open_kernel)))
                for x, y in zip(b0, b1, strict=True)]
        if self.raw_key is not None:
            raw = [int(np.count_nonzero(new_free_mask(x, y))) for x, y in zip(b0, b1, strict=True)]
            next_tensordict.set(self.raw_key, torch.tensor(raw, dtype=torch.float32,
                                                           device=next_tensordict.device)
                                .reshape(*batch, 1))
        cell_area_m2 = self.resolution_m ** 2
        return torch.tensor(kept, dtype=torch.float32).reshape(*batch, 1) * (cell_area_m2
                                                                              * self.scale)
