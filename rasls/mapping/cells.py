"""Cell values of a trinary belief map (``uint8``, ``H x W``)."""

from __future__ import annotations

import numpy as np

UNKNOWN: int = 0
"""Never observed, or observed too little to decide."""
FREE: int = 1
"""Observed free."""
OCCUPIED: int = 2
"""Observed occupied."""

BELIEF_DTYPE = np.uint8
