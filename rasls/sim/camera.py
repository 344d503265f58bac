"""A forward-looking depth camera with a segmentation mask, rendered by pybullet's CPU renderer."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rasls.config import CameraConfig
from rasls.sim.bullet import pb
from rasls.sim.world import OfficeWorld


@dataclass(frozen=True)
class CameraFrame:
    """One depth frame.

    Attributes:
        depth_m: ``[H, W]`` float32 distance along the optical axis in metres (``inf`` where the
            ray met nothing before the far plane).
        body_ids: ``[H, W]`` int32 pybullet body id seen at each pixel (-1 for background).
        eye_xyz: camera centre in the world frame, metres.
        yaw_rad: heading of the optical axis (the camera looks level).
        fx_px, fy_px, cx_px, cy_px: pinhole intrinsics in pixels; ``u`` is the column from the
            left, ``v`` the row from the top.
        timestamp_s: simulated time of capture.
    """

    depth_m: np.ndarray
    body_ids: np.ndarray
    eye_xyz: np.ndarray
    yaw_rad: float
    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float
    timestamp_s: float

    def points_world(self, rows: np.ndarray, cols: np.ndarray,
                     depth_m: np.ndarray | None = None) -> np.ndarray:
        """Back-project pixels ``(rows, cols)`` to world points ``[n, 3]`` in metres.

        ``depth_m`` overrides the frame's depth for these pixels (a detector's noisy depth).
        """
        z = self.depth_m[rows, cols] if depth_m is None else depth_m
        right = (cols + 0.5 - self.cx_px) / self.fx_px * z
        up = (self.cy_px - (rows + 0.5)) / self.fy_px * z
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        x = self.eye_xyz[0] + z * c + right * s
        y = self.eye_xyz[1] + z * s - right * c
        return np.stack([x, y, self.eye_xyz[2] + up], axis=-1)


class DepthCamera:
    """Renders :class:`CameraFrame` s from the robot's pose with ``ER_TINY_RENDERER``.

    Example:
        >>> from rasls.scene.model import RobotStart, Scene, SceneObject
        >>> sofa = SceneObject("sofa", (3.0, 1.5), (2.0, 0.9, 0.85), yaw=-math.pi / 2)
        >>> scene = Scene("s", ((0, 0), (5, 3)), (), (sofa,), RobotStart(1.0, 1.5))
        >>> with OfficeWorld(scene) as world:
        ...     frame = DepthCamera(world).capture()
        >>> int((frame.body_ids >= 0).sum()) > 0
        True
    """

    def __init__(self, world: OfficeWorld, config: CameraConfig | None = None) -> None:
        self.world = world
        self.config = cfg = config or CameraConfig()
        self._projection = pb.computeProjectionMatrixFOV(
            cfg.vertical_fov_deg, cfg.width_px / cfg.height_px, cfg.near_m, cfg.far_m
        )
        self.fx_px = (cfg.width_px / 2) / math.tan(math.radians(cfg.horizontal_fov_deg) / 2)
        self.fy_px = (cfg.height_px / 2) / math.tan(math.radians(cfg.vertical_fov_deg) / 2)

    def capture(self) -> CameraFrame:
        """Render one frame from the robot's true pose."""
        cfg = self.config
        x, y, yaw = self.world.robot_pose
        eye = np.array([x, y, cfg.mount_height_m])
        target = eye + np.array([math.cos(yaw), math.sin(yaw), 0.0])
        view = pb.computeViewMatrix(eye.tolist(), target.tolist(), [0, 0, 1])
        _, _, _, depth_buffer, seg = pb.getCameraImage(
            cfg.width_px, cfg.height_px, view, self._projection,
            renderer=pb.ER_TINY_RENDERER, physicsClientId=self.world.client,
        )
        buffer = np.asarray(depth_buffer, dtype=np.float32).reshape(cfg.height_px, cfg.width_px)
        body_ids = np.asarray(seg, dtype=np.int32).reshape(cfg.height_px, cfg.width_px)
        near, far = cfg.near_m, cfg.far_m
        depth = far * near / (far - (far - near) * buffer)
        depth[body_ids < 0] = np.inf
        return CameraFrame(
            depth_m=depth,
            body_ids=body_ids,
            eye_xyz=eye,
            yaw_rad=float(yaw),
            fx_px=self.fx_px,
            fy_px=self.fy_px,
            cx_px=cfg.width_px / 2,
            cy_px=cfg.height_px / 2,
            timestamp_s=self.world.time_s,
        )
