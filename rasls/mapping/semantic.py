"""Semantic layer: per-cell bit sets of the object classes whose footprints cover each cell.

Bit ``i`` of a cell is set once the cell has been covered by a footprint of class ``i`` at least
``min_observations`` times (each :meth:`SemanticLayer.add_footprint` call counts once per cell),
so a single false detection can be made to need confirmation. Footprints are rasterised with
OpenCV's ``fillPoly`` inside the polygon's bounding window only. Coverage is centre sampling up to
the rasteriser's rounding at slanted edges: a cell whose centre lies inside the polygon by more than
about half a cell is covered, a covered cell's centre is never more than a cell diagonal outside
the polygon, a polygon smaller than a cell still covers the cell it lies in, and an edge lying
exactly on a cell boundary covers the cells on its inner side only.
"""

from __future__ import annotations

from collections.abc import Iterable

import cv2
import numpy as np

from rasls.mapping.grid import GridGeometry

_FIXED_POINT_SHIFT = 8
"""Fractional bits of the fixed-point vertex coordinates handed to ``cv2.fillPoly``."""
_FIXED_POINT_SCALE = 1 << _FIXED_POINT_SHIFT


def bits_dtype(num_classes: int) -> np.dtype:
    """The smallest unsigned integer dtype with ``num_classes`` bits (at most 64 classes)."""
    for dtype in (np.uint8, np.uint16, np.uint32, np.uint64):
        if num_classes <= np.iinfo(dtype).bits:
            return np.dtype(dtype)
    raise ValueError(f"num_classes must be at most 64, got {num_classes}")


class SemanticLayer:
    """Per-cell class bits over ``grid``.

    Args:
        grid: the raster geometry shared with the belief map.
        num_classes: number of semantic classes; bit ``i`` stands for class ``i``. The bit array is
            ``uint8`` up to 8 classes, ``uint16`` up to 16, and so on.
        min_observations: how many footprints of a class must cover a cell before its bit is set
            (1: at once). Above 1 the layer keeps a saturating ``uint8`` counter per class and cell.

    Example:
        >>> grid = GridGeometry(0.0, 0.0, 0.1, 10, 10)
        >>> layer = SemanticLayer(grid)
        >>> layer.add_footprint(2, np.array([[0.2, 0.1], [0.5, 0.1], [0.5, 0.3], [0.2, 0.3]]))
        >>> bool(layer.class_mask(2)[1:3, 2:5].all()), int(layer.class_mask(2).sum())
        (True, 6)
    """

    def __init__(self, grid: GridGeometry, num_classes: int = 6, min_observations: int = 1) -> None:
        if num_classes < 1:
            raise ValueError(f"num_classes must be at least 1, got {num_classes}")
        if not 1 <= min_observations <= np.iinfo(np.uint8).max:
            raise ValueError(f"min_observations must lie in [1, 255], got {min_observations}")
        self._grid = grid
        self._num_classes = int(num_classes)
        self._min_obs = int(min_observations)
        self._dtype = bits_dtype(num_classes)
        self._bits = np.zeros(grid.shape, dtype=self._dtype)
        self._bits_view = self._bits.view()
        self._bits_view.flags.writeable = False
        self._counts = (
            np.zeros((num_classes, *grid.shape), dtype=np.uint8) if min_observations > 1 else None
        )

    @property
    def grid(self) -> GridGeometry:
        return self._grid

    @property
    def num_classes(self) -> int:
        return self._num_classes

    @property
    def min_observations(self) -> int:
        return self._min_obs

    @property
    def bits(self) -> np.ndarray:
        """Read-only ``H x W`` unsigned bit sets (bit ``i`` = class ``i`` present); copy to keep."""
        return self._bits_view

    def class_mask(self, class_index: int) -> np.ndarray:
        """Bool ``H x W``: cells where class ``class_index`` is present."""
        self._check_class(class_index)
        return (self._bits & self._dtype.type(1 << class_index)) != 0

    def reset(self) -> None:
        """Clear every bit (and evidence counter)."""
        self._bits.fill(0)
        if self._counts is not None:
            self._counts.fill(0)

    def footprint_window(
        self, polygon_xy: np.ndarray
    ) -> tuple[tuple[slice, slice], np.ndarray] | None:
        """Rasterise a polygon: ``((rows, cols), bool mask)`` over its bounding window in the grid.

        ``None`` when the polygon lies wholly outside the grid. ``polygon_xy`` is ``[P, 2]`` metres
        ``(x, y)``, P >= 1, in either winding order.
        """
        poly = np.asarray(polygon_xy, dtype=np.float64).reshape(-1, 2)
        if poly.shape[0] == 0 or not np.all(np.isfinite(poly)):
            raise ValueError("polygon_xy must be a non-empty [P, 2] array of finite metres")
        g = self._grid
        # Pixel coordinates with cell centres at integer positions (OpenCV's convention).
        px = (poly[:, 0] - g.origin_x_m) / g.resolution_m - 0.5
        py = (poly[:, 1] - g.origin_y_m) / g.resolution_m - 0.5
        c_lo = max(0, int(np.floor(px.min())))
        c_hi = min(g.width_cells, int(np.ceil(px.max())) + 1)
        r_lo = max(0, int(np.floor(py.min())))
        r_hi = min(g.height_cells, int(np.ceil(py.max())) + 1)
        if c_hi <= c_lo or r_hi <= r_lo:
            return None
        # Fixed point, nudged one unit towards the centroid so that an edge lying exactly on a cell
        # boundary does not also mark the cells beyond it (fillPoly draws closed edges).
        fx = (px - c_lo) * _FIXED_POINT_SCALE
        fy = (py - r_lo) * _FIXED_POINT_SCALE
        pts = np.stack([fx, fy], axis=-1)
        centre = pts.mean(axis=0)
        pts = np.round(pts) - np.sign(np.round(pts) - np.round(centre))
        mask = np.zeros((r_hi - r_lo, c_hi - c_lo), dtype=np.uint8)
        cv2.fillPoly(mask, [pts.astype(np.int32)], 1, lineType=cv2.LINE_8,
                     shift=_FIXED_POINT_SHIFT)
        return (slice(r_lo, r_hi), slice(c_lo, c_hi)), mask.astype(bool)

    def add_footprint(self, class_index: int, polygon_xy: np.ndarray) -> None:
        """Record one observation of class ``class_index`` over ``polygon_xy`` ([P, 2] metres)."""
        self._check_class(class_index)
        raster = self.footprint_window(polygon_xy)
        if raster is None:
            return
        window, mask = raster
        bit = self._dtype.type(1 << class_index)
        if self._counts is None:
            self._bits[window][mask] |= bit
            return
        counts = self._counts[class_index][window]
        np.add(counts, 1, out=counts, where=mask & (counts < np.iinfo(np.uint8).max))
        self._bits[window][counts >= self._min_obs] |= bit

    def add_footprints(self, footprints: Iterable[tuple[int, np.ndarray]]) -> None:
        """:meth:`add_footprint` for each ``(class_index, polygon_xy)`` pair."""
        for class_index, polygon in footprints:
            self.add_footprint(class_index, polygon)

    def _check_class(self, class_index: int) -> None:
        if not 0 <= int(class_index) < self._num_classes:
            raise ValueError(
                f"class_index {class_index} outside [0, {self._num_classes}) for this layer"
            )
