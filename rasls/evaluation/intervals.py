"""95 % confidence intervals of the evaluation's means, over training seeds and episodes.

A method's episodes come in groups: one group per policy (a training seed of a learned method),
or a single group (a baseline, or one policy file). Two sources of spread are in the result, the
episode (scene, sensor and odometry noise) and, for a learned method, the training seed, so the
interval is a two-level (cluster) percentile bootstrap: each resample draws the groups with
replacement, then each drawn group's episodes with replacement, and takes the mean of all drawn
episodes. With one group it is the ordinary bootstrap over episodes.

A success rate of 8 out of 8 has a bootstrap interval of [1, 1], which claims a certainty that 8
episodes cannot give; the success interval is therefore the union of the bootstrap's and the
Wilson score interval over all episodes (Wilson, 1927), so it is never narrower than what the
number of episodes allows.

Example:
    >>> lo, hi = wilson_interval(successes=8, trials=8)
    >>> round(lo, 3), hi
    (0.676, 1.0)
    >>> groups = [np.array([1.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0])]
    >>> lo, hi = cluster_bootstrap_interval(groups, resamples=2000, seed=0)
    >>> 0.0 <= lo <= 0.5 <= hi <= 1.0
    True
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

CONFIDENCE = 0.95
"""Coverage probability of every interval the evaluation reports."""
BOOTSTRAP_RESAMPLES = 10_000
"""Resamples of the cluster bootstrap (the percentile error at 95 % is below 0.5 % of the range)."""
BOOTSTRAP_SEED = 0
"""Seed of the bootstrap's generator, so the same episodes give the same interval."""
WILSON_Z = 1.959963984540054
"""The standard normal's 97.5 % quantile, for the two-sided 95 % Wilson interval."""


def wilson_interval(successes: int, trials: int, z: float = WILSON_Z) -> tuple[float, float]:
    """The Wilson score interval of a success rate of ``successes`` out of ``trials``.

    Raises:
        ValueError: ``trials`` is not positive or ``successes`` is outside ``[0, trials]``.
    """
    if trials <= 0 or not 0 <= successes <= trials:
        raise ValueError(f"wilson_interval: need 0 <= successes <= trials and trials > 0, got "
                         f"{successes} of {trials}")
    p = successes / trials
    denominator = 1 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denominator
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denominator
    return max(centre - half, 0.0), min(centre + half, 1.0)


def cluster_bootstrap_interval(groups: Sequence[np.ndarray], resamples: int = BOOTSTRAP_RESAMPLES,
                               seed: int = BOOTSTRAP_SEED,
                               confidence: float = CONFIDENCE) -> tuple[float, float]:
    """The percentile interval of the mean of all episodes when the groups (policies) and then
    each group's episodes are resampled with replacement.

    Raises:
        ValueError: no group, or an empty group.
    """
    if not groups or any(len(g) == 0 for g in groups):
        raise ValueError("cluster_bootstrap_interval: needs at least one group and no empty group")
    rng = np.random.default_rng(seed)
    sizes = np.array([len(g) for g in groups])
    picked = rng.integers(0, len(groups), size=(resamples, len(groups)))
    sums = np.zeros(resamples)
    counts = np.zeros(resamples)
    for index, values in enumerate(groups):
        values = np.asarray(values, dtype=np.float64)
        # Every resample draws this group's episodes once; it enters the resample's mean as
        # many times as the group itself was drawn.
        draws = values[rng.integers(0, len(values), size=(resamples, len(values)))].sum(axis=1)
        times = (picked == index).sum(axis=1)
        sums += times * draws
        counts += times * sizes[index]
    means = sums / counts
    tail = (1 - confidence) / 2
    low, high = np.quantile(means, [tail, 1 - tail])
    return float(low), float(high)


def mean_interval(groups: Sequence[Sequence[float]]) -> tuple[float, float]:
    """The 95 % interval of a continuous mean (time, path length, coverage) over ``groups``."""
    return cluster_bootstrap_interval([np.asarray(g, dtype=np.float64) for g in groups])


def success_interval(groups: Sequence[Sequence[bool]]) -> tuple[float, float]:
    """The 95 % interval of a success rate: the cluster bootstrap's, widened to the Wilson
    interval over all episodes where that is wider (see the module docstring)."""
    arrays = [np.asarray(g, dtype=np.float64) for g in groups]
    boot_low, boot_high = cluster_bootstrap_interval(arrays)
    outcomes = np.concatenate(arrays)
    wilson_low, wilson_high = wilson_interval(int(outcomes.sum()), len(outcomes))
    return min(boot_low, wilson_low), max(boot_high, wilson_high)
