"""Pure-pursuit path follower for a unicycle (differential-drive) robot.

Each :meth:`PathFollower.command` projects the robot onto the path (never moving backwards along
it), takes the *lookahead point* ``lookahead_m`` further along the path (pulled back to a sharp
corner's vertex while going straight for the lookahead point would cut the corner by more than
``max_corner_cut_m``), and steers towards it:

* if the heading error to the lookahead point exceeds ``heading_tolerance_rad`` the robot turns in
  place (angular speed proportional to the error, capped) until the error falls below
  ``resume_fraction * heading_tolerance_rad``;
* otherwise it drives the pure-pursuit arc of curvature ``2 sin(alpha) / d`` (``alpha`` the heading
  error, ``d`` the distance to the lookahead point) at the highest speed within both limits, slowed
  linearly within ``slowdown_distance_m`` of the goal;
* it stops once within ``goal_tolerance_m`` of the path's last point.

No simulator is involved: the follower maps a pose to a ``(v, w)`` command.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from rasls.config import NavigationConfig, RobotConfig
from rasls.mapping.slam import wrap_angle


@numba.njit(cache=True, nogil=True)
def _point_at(path: np.ndarray, cum: np.ndarray, s: float) -> tuple[float, float]:
    """The path point at arc length ``s`` (clamped to the path)."""
    n = path.shape[0]
    if n == 1:
        return path[0, 0], path[0, 1]
    s = min(max(s, 0.0), cum[n - 1])
    i = min(max(np.searchsorted(cum, s, side="right") - 1, 0), n - 2)
    seg = cum[i + 1] - cum[i]
    t = (s - cum[i]) / seg if seg > 0.0 else 0.0
    return (path[i, 0] + t * (path[i + 1, 0] - path[i, 0]),
            path[i, 1] + t * (path[i + 1, 1] - path[i, 1]))


@numba.njit(cache=True, nogil=True)
def _project(path: np.ndarray, cum: np.ndarray, x: float, y: float, progress: float,
             lookahead: float) -> float:
    """Arc length of the nearest path point at or ahead of ``progress``.

    Only the stretch up to ``progress + lookahead + distance to the current point`` is searched,
    so the projection cannot jump to a later part of a path that passes close by.
    """
    n = path.shape[0]
    if n == 1:
        return 0.0
    px, py = _point_at(path, cum, progress)
    horizon = progress + lookahead + math.hypot(px - x, py - y)
    best_d = np.inf
    best_s = progress
    for i in range(n - 1):
        if cum[i + 1] < progress:
            continue
        if cum[i] > horizon:
            break
        ax, ay = path[i, 0], path[i, 1]
        dx, dy = path[i + 1, 0] - ax, path[i + 1, 1] - ay
        length = cum[i + 1] - cum[i]
        t = min(max(((x - ax) * dx + (y - ay) * dy) / (length * length), 0.0), 1.0)
        s = max(cum[i] + t * length, progress)
        if s > horizon:
            continue
        t = (s - cum[i]) / length
        d = math.hypot(ax + t * dx - x, ay + t * dy - y)
        if d < best_d:
            best_d = d
            best_s = s
    return best_s


@numba.njit(cache=True, nogil=True)
def _lookahead_point(path: np.ndarray, cum: np.ndarray, x: float, y: float, progress: float,
                     lookahead: float, max_cut: float) -> tuple[float, float]:
    """The pursuit target: ``lookahead`` past ``progress``, pulled back to the first path vertex
    that would lie more than ``max_cut`` off the straight line from the robot (``max_cut <= 0``:
    never pulled back)."""
    n = path.shape[0]
    s_t = min(progress + lookahead, cum[n - 1])
    tx, ty = _point_at(path, cum, s_t)
    if max_cut <= 0.0:
        return tx, ty
    while True:
        cx, cy = tx - x, ty - y
        c2 = cx * cx + cy * cy
        pulled = False
        for i in range(1, n - 1):
            if cum[i] <= progress:
                continue
            if cum[i] >= s_t:
                break
            vx, vy = path[i, 0] - x, path[i, 1] - y
            t = min(max((vx * cx + vy * cy) / c2, 0.0), 1.0) if c2 > 0.0 else 0.0
            if math.hypot(vx - t * cx, vy - t * cy) > max_cut:
                s_t = cum[i]
                tx, ty = path[i, 0], path[i, 1]
                pulled = True
                break
        if not pulled:
            return tx, ty


class PathFollower:
    """Pure pursuit with turn-in-place, within the robot's speed limits.

    Args:
        robot: speed limits (``max_linear_speed_mps``, ``max_angular_speed_radps``).
        config: ``lookahead_m``, ``heading_tolerance_rad``, ``goal_tolerance_m``,
            ``slowdown_distance_m`` (linear slow-down near the goal), ``turn_gain_per_s`` (turning
            in place, capped at the robot's limit), ``turn_resume_fraction`` (turning ends below
            this share of the heading tolerance: hysteresis against dithering) and
            ``max_corner_cut_m`` (the lookahead point is pulled back to the first path vertex that
            would lie more than this far off the straight line from the robot, so the robot drives
            into sharp corners and turns there instead of cutting them by up to half the
            lookahead; 0: plain pure pursuit).

    Example:
        >>> f = PathFollower(RobotConfig(), NavigationConfig())
        >>> f.set_path(np.array([[0.0, 0.0], [2.0, 0.0]]))
        >>> v, w = f.command(np.array([0.0, 0.0, 0.0]))
        >>> round(v, 2), round(w, 2)
        (0.26, 0.0)
    """

    def __init__(
        self,
        robot: RobotConfig,
        config: NavigationConfig,
    ) -> None:
        self.robot = robot
        self.config = config
        self.slowdown_distance_m = float(config.slowdown_distance_m)
        self.turn_gain_per_s = float(config.turn_gain_per_s)
        self.resume_fraction = float(config.turn_resume_fraction)
        self.max_corner_cut_m = float(config.max_corner_cut_m)
        self._path = np.zeros((0, 2))
        self._cum = np.zeros(0)
        self._progress_m = 0.0
        self._turning = False

    def set_path(self, path_xy: np.ndarray) -> None:
        """Follow ``path_xy`` (``[n, 2]`` metres, n >= 1) from its start; resets the progress."""
        path = np.asarray(path_xy, dtype=np.float64).reshape(-1, 2)
        if path.shape[0] == 0:
            raise ValueError("path_xy must hold at least one point")
        # Drop repeated points so every segment has a direction.
        keep = np.ones(path.shape[0], dtype=bool)
        keep[1:] = np.linalg.norm(np.diff(path, axis=0), axis=1) > 0
        self._path = path[keep]
        seg = np.linalg.norm(np.diff(self._path, axis=0), axis=1)
        self._cum = np.concatenate([[0.0], np.cumsum(seg)])
        self._progress_m = 0.0
        self._turning = False

    @property
    def path(self) -> np.ndarray:
        """The path being followed, ``[n, 2]`` metres."""
        return self._path

    @property
    def progress_m(self) -> float:
        """Arc length along the path of the robot's last projection, metres."""
        return self._progress_m

    @property
    def length_m(self) -> float:
        return float(self._cum[-1]) if self._cum.size else 0.0

    def remaining_path(self) -> np.ndarray:
        """The part of the path still ahead of the robot's projection, ``[m, 2]`` metres."""
        if self._path.shape[0] == 0:
            return self._path
        here = np.array(_point_at(self._path, self._cum, self._progress_m))
        return np.vstack([here[None, :], self._path[self._cum > self._progress_m]])

    def done(self, pose_xyyaw: np.ndarray) -> bool:
        """Whether the robot is within ``goal_tolerance_m`` of the path's end (True if no path)."""
        if self._path.shape[0] == 0:
            return True
        gx, gy = self._path[-1]
        dist = math.hypot(float(gx) - float(pose_xyyaw[0]), float(gy) - float(pose_xyyaw[1]))
        return dist <= self.config.goal_tolerance_m

    def command(self, pose_xyyaw: np.ndarray) -> tuple[float, float]:
        """The velocity command ``(v m/s, w rad/s)`` for the robot at ``pose_xyyaw``.

        ``0 <= v <= max_linear_speed_mps`` and ``|w| <= max_angular_speed_radps``; ``(0, 0)``
        when :meth:`done`.
        """
        if self.done(pose_xyyaw):
            self._turning = False
            return 0.0, 0.0
        x, y, yaw = float(pose_xyyaw[0]), float(pose_xyyaw[1]), float(pose_xyyaw[2])
        cfg = self.config
        self._progress_m = _project(self._path, self._cum, x, y, self._progress_m,
                                    cfg.lookahead_m)
        tx, ty = _lookahead_point(self._path, self._cum, x, y, self._progress_m, cfg.lookahead_m,
                                  self.max_corner_cut_m)
        gx, gy = float(self._path[-1, 0]), float(self._path[-1, 1])
        dist_target = math.hypot(tx - x, ty - y)
        if dist_target <= 0.0:
            # The lookahead point is where the robot stands (path end): aim at the goal.
            tx, ty = gx, gy
            dist_target = math.hypot(tx - x, ty - y)
        alpha = wrap_angle(math.atan2(ty - y, tx - x) - yaw)
        v_max = self.robot.max_linear_speed_mps
        w_max = self.robot.max_angular_speed_radps
        tol = cfg.heading_tolerance_rad
        if abs(alpha) > tol:
            self._turning = True
        elif abs(alpha) < self.resume_fraction * tol:
            self._turning = False
        if self._turning:
            return 0.0, min(max(self.turn_gain_per_s * alpha, -w_max), w_max)
        v = v_max
        if self.slowdown_distance_m > 0:
            v *= min(1.0, math.hypot(gx - x, gy - y) / self.slowdown_distance_m)
        curvature = 2.0 * math.sin(alpha) / dist_target
        w = curvature * v
        if abs(w) > w_max:
            v = w_max / abs(curvature)
            w = math.copysign(w_max, curvature)
        return float(v), float(w)
