"""Noisy wheel odometry: the odometry motion model with variances linear in the motion.

The simulation knows the true motion between two lidar scans, ``relative_pose(before, after)``;
:func:`noisy_odometry` turns it into what wheel encoders would report. The increment is split
into a turn ``rot1`` towards the direction of travel, a straight ``trans`` (negative when driving
backwards) and a final turn ``rot2``, and each part gets independent zero-mean Gaussian noise
(Thrun, Burgard and Fox, *Probabilistic Robotics*, Sec. 5.4), with variances

* ``rot1``: ``alpha1 |rot1| + alpha2 |trans| / 2`` (rad²),
* ``trans``: ``alpha3 |trans| + alpha4 (|rot1| + |rot2|)`` (m²),
* ``rot2``: ``alpha1 |rot2| + alpha2 |trans| / 2`` (rad²),

so that the heading variance of a straight metre is ``alpha2`` and of a turned radian ``alpha1``.
Variances linear (not quadratic) in the motion make the drift a random walk: the error over a path
does not depend on how finely odometry is sampled. The ``alpha`` are the fields of
:class:`~rasls.config.OdometryNoiseConfig`.
"""

from __future__ import annotations

import math

import numpy as np

from rasls.config import OdometryNoiseConfig
from rasls.mapping.slam import wrap_angle

HEADING_MIN_TRANSLATION_M = 1e-9
"""Below this translation an increment has no direction of travel (``rot1 = 0``)."""


def odometry_parts(delta_xyyaw: np.ndarray) -> tuple[float, float, float]:
    """``(rot1 rad, trans m, rot2 rad)`` of an increment ``(dx m, dy m, dyaw rad)``.

    ``trans`` is negative for a backward motion, so that ``rot1`` stays within ``[-pi/2, pi/2]``.

    Example:
        >>> [round(v, 6) for v in odometry_parts(np.array([0.0, 1.0, 0.0]))]
        [1.570796, 1.0, -1.570796]
    """
    dx, dy, dyaw = (float(v) for v in np.asarray(delta_xyyaw, dtype=np.float64).reshape(3))
    trans = math.hypot(dx, dy)
    if trans < HEADING_MIN_TRANSLATION_M:
        return 0.0, trans, wrap_angle(dyaw)
    rot1 = math.atan2(dy, dx)
    if abs(rot1) > math.pi / 2:  # driving backwards
        rot1 = wrap_angle(rot1 + math.pi)
        trans = -trans
    return rot1, trans, wrap_angle(dyaw - rot1)


def noisy_odometry(delta_xyyaw: np.ndarray, config: OdometryNoiseConfig,
                   rng: np.random.Generator) -> np.ndarray:
    """The increment ``(dx m, dy m, dyaw rad)`` as noisy odometry reports it; returns ``(3,)``.

    Draws three standard normals from ``rng`` per call unless every variance of ``config`` is 0,
    in which case the increment is returned unchanged (an exact copy) and ``rng`` is not used.

    Example:
        >>> exact = OdometryNoiseConfig(0.0, 0.0, 0.0, 0.0)
        >>> noisy_odometry(np.array([0.1, 0.0, 0.2]), exact, np.random.default_rng(0)).tolist()
        [0.1, 0.0, 0.2]
    """
    delta = np.asarray(delta_xyyaw, dtype=np.float64).reshape(3)
    if config.is_zero:
        return delta.copy()
    rot1, trans, rot2 = odometry_parts(delta)
    a_trans, a_rot1, a_rot2 = abs(trans), abs(rot1), abs(rot2)
    std = np.sqrt([
        config.rot_var_per_rad * a_rot1 + config.rot_var_per_m * a_trans / 2,
        config.trans_var_per_m * a_trans + config.trans_var_per_rad * (a_rot1 + a_rot2),
        config.rot_var_per_rad * a_rot2 + config.rot_var_per_m * a_trans / 2,
    ])
    n_rot1, n_trans, n_rot2 = std * rng.standard_normal(3)
    rot1, trans, rot2 = rot1 + n_rot1, trans + n_trans, rot2 + n_rot2
    return np.array([trans * math.cos(rot1), trans * math.sin(rot1), wrap_angle(rot1 + rot2)])
