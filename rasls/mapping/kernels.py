"""Structuring elements on a map grid, shared by the planning costmap and the ground-truth raster.

Both inflate obstacles by the robot's disc with :func:`cv2.dilate`; using one kernel keeps the
cells the planner blocks and the cells the ground truth counts as reachable the same.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

_KERNEL_CACHE_SIZE = 32
_RADIUS_TOLERANCE_CELLS = 1e-9
"""Float noise allowed on a radius in cells (``0.15 / 0.05`` is ``2.9999999999999996``)."""


@lru_cache(maxsize=_KERNEL_CACHE_SIZE)
def disc_kernel(radius_cells: float) -> np.ndarray:
    """``uint8`` ``(2k+1) x (2k+1)`` disc: offsets ``(di, dj)`` with ``di^2 + dj^2 <= radius^2``.

    ``radius_cells`` is in cells (a radius in metres divided by the resolution); ``k`` is its
    floor. The result is cached and read-only: copy it before changing it.

    Example:
        >>> disc_kernel(1.0).tolist()
        [[0, 1, 0], [1, 1, 1], [0, 1, 0]]
        >>> disc_kernel(0.22 / 0.05).shape, int(disc_kernel(0.22 / 0.05).sum())
        ((9, 9), 61)
        >>> disc_kernel(1.0).flags.writeable
        False
    """
    k = int(np.floor(radius_cells + _RADIUS_TOLERANCE_CELLS))
    di, dj = np.mgrid[-k:k + 1, -k:k + 1]
    limit = radius_cells * radius_cells + _RADIUS_TOLERANCE_CELLS
    kernel = ((di * di + dj * dj) <= limit).astype(np.uint8)
    kernel.flags.writeable = False
    return kernel
