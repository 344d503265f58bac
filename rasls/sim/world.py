"""The pybullet office world: static geometry built from a scene, and a kinematic robot in it.

The world runs pybullet in ``DIRECT`` mode (no GUI) and keeps two representations of the same boxes
(from :mod:`rasls.scene.shapes`):

* one static, collision-only triangle mesh of all walls and furniture, which the lidar's
  ``rayTestBatch`` and the robot's contact test run against (one bounding-volume hierarchy is about
  three times faster for ray casts than one body per part);
* one visual-only body per object (and one for all walls), which the camera renders; the
  segmentation mask gives the body id, and :attr:`OfficeWorld.body_labels` maps it to the object
  and its class.

The robot is a collision cylinder moved kinematically as a unicycle (no dynamics are stepped):
:meth:`OfficeWorld.drive` integrates one control tick and refuses any pose that touches the static
geometry, which is reported as a collision.
"""

from __future__ import annotations

import contextlib
import math
import operator
from dataclasses import dataclass

import numpy as np

from rasls.config import RobotConfig
from rasls.mapping.slam import wrap_angle
from rasls.scene.model import Scene
from rasls.scene.shapes import Box, object_boxes, wall_box
from rasls.sim.bullet import pb

# Triangles of a unit box with corners indexed by the bits (x, y, z) of the index.
_BOX_CORNERS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
_BOX_TRIANGLES = np.array(
    [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1),
     (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)],
    dtype=np.int64,
)
_WALL_RGBA = (0.75, 0.75, 0.72, 1.0)
_FURNITURE_RGBA = (0.55, 0.40, 0.25, 1.0)
_STATIC_GROUP = 1
"""Collision group of the static geometry; rays test only this group, not the robot itself."""
_ROBOT_GROUP = 2
_MAX_SHAPES_PER_BODY = 16
"""pybullet's ``createVisualShapeArray`` overruns a buffer (and crashes) past 16 coloured shapes."""
_HIT_FRACTION = operator.itemgetter(2)
"""Field of a ``rayTestBatch`` result: the hit fraction along the ray."""
_ROBOT_MASS_KG = 1.0
"""Non-zero so that Bullet computes contacts against the static mesh; no dynamics are stepped."""


@dataclass(frozen=True)
class BodyLabel:
    """What a rendered body is: ``object_index`` into ``scene.objects`` (``None`` for a wall)."""

    object_index: int | None
    class_index: int | None


@dataclass(frozen=True)
class DriveResult:
    """One control tick: the pose after it and whether the motion was stopped by a contact."""

    pose: np.ndarray
    collided: bool


def _box_vertices(box: Box) -> np.ndarray:
    c, s = math.cos(box.yaw), math.sin(box.yaw)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return (_BOX_CORNERS * np.array(box.half_extents)) @ rot.T + np.array(box.center)


def _quaternion_z(yaw: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))


class OfficeWorld:
    """A scene built in its own pybullet physics server, with a kinematic robot.

    Args:
        scene: the office to build.
        robot: robot size, speed limits and control period.

    Example:
        >>> from rasls.scene.model import RobotStart, Scene, Wall
        >>> room = Scene("box", ((0, 0), (4, 3)), (Wall((0, 0), (4, 0)),), (), RobotStart(2, 1.5))
        >>> world = OfficeWorld(room)
        >>> world.drive(0.26, 0.0, 0.1).collided
        False
        >>> world.close()
    """

    def __init__(self, scene: Scene, robot: RobotConfig | None = None) -> None:
        self.scene = scene
        self.robot_config = robot or RobotConfig()
        self.client = pb.connect(pb.DIRECT)
        self.body_labels: dict[int, BodyLabel] = {}
        self._static_body = self._build_static_mesh()
        self._build_visual_bodies()
        self._robot_body = self._build_robot()
        start = scene.robot_start
        self._pose = np.array([start.x, start.y, start.yaw], dtype=np.float64)
        self.time_s = 0.0
        self.set_robot_pose(self._pose)

    # ------------------------------------------------------------------ construction
    def _all_boxes(self) -> list[Box]:
        boxes = [wall_box(w) for w in self.scene.walls]
        for obj in self.scene.objects:
            boxes.extend(object_boxes(obj))
        return boxes

    def _build_static_mesh(self) -> int:
        boxes = self._all_boxes()
        if not boxes:
            return -1
        vertices = np.concatenate([_box_vertices(b) for b in boxes])
        indices = np.concatenate(
            [_BOX_TRIANGLES.reshape(-1) + 8 * i for i in range(len(boxes))]
        )
        shape = pb.createCollisionShape(
            pb.GEOM_MESH,
            vertices=vertices.tolist(),
            indices=indices.tolist(),
            flags=pb.GEOM_FORCE_CONCAVE_TRIMESH,
            physicsClientId=self.client,
        )
        body = pb.createMultiBody(0, shape, -1, [0, 0, 0], physicsClientId=self.client)
        pb.setCollisionFilterGroupMask(body, -1, _STATIC_GROUP, _STATIC_GROUP | _ROBOT_GROUP,
                                       physicsClientId=self.client)
        return body

    def _visual_body(self, boxes: list[Box], rgba: tuple[float, ...]) -> int:
        """One visual-only body made of ``boxes`` (world poses, at most 16), at the origin."""
        if len(boxes) > _MAX_SHAPES_PER_BODY:
            raise ValueError(f"a visual body holds at most {_MAX_SHAPES_PER_BODY} boxes")
        shape = pb.createVisualShapeArray(
            shapeTypes=[pb.GEOM_BOX] * len(boxes),
            halfExtents=[list(b.half_extents) for b in boxes],
            visualFramePositions=[list(b.center) for b in boxes],
            visualFrameOrientations=[list(_quaternion_z(b.yaw)) for b in boxes],
            rgbaColors=[list(rgba)] * len(boxes),
            physicsClientId=self.client,
        )
        return pb.createMultiBody(0, -1, shape, [0, 0, 0], physicsClientId=self.client)

    def _build_visual_bodies(self) -> None:
        # Walls share as few bodies as possible: the renderer's cost grows with the number of
        # bodies, and walls need no instance segmentation.
        walls = [wall_box(w) for w in self.scene.walls]
        for first in range(0, len(walls), _MAX_SHAPES_PER_BODY):
            uid = self._visual_body(walls[first:first + _MAX_SHAPES_PER_BODY], _WALL_RGBA)
            self.body_labels[uid] = BodyLabel(None, None)
        for index, obj in enumerate(self.scene.objects):
            uid = self._visual_body(object_boxes(obj), _FURNITURE_RGBA)
            self.body_labels[uid] = BodyLabel(index, obj.class_index)

    def _build_robot(self) -> int:
        cfg = self.robot_config
        shape = pb.createCollisionShape(
            pb.GEOM_CYLINDER, radius=cfg.radius_m, height=cfg.body_height_m,
            physicsClientId=self.client,
        )
        pb.setGravity(0, 0, 0, physicsClientId=self.client)
        body = pb.createMultiBody(_ROBOT_MASS_KG, shape, -1, [0, 0, 0],
                                  physicsClientId=self.client)
        pb.setCollisionFilterGroupMask(body, -1, _ROBOT_GROUP, _STATIC_GROUP,
                                       physicsClientId=self.client)
        return body

    # ------------------------------------------------------------------ robot
    @property
    def robot_pose(self) -> np.ndarray:
        """True pose ``(x_m, y_m, yaw_rad)`` (a copy)."""
        return self._pose.copy()

    def _place_robot(self, pose: np.ndarray) -> None:
        x, y, yaw = pose.tolist()
        pb.resetBasePositionAndOrientation(
            self._robot_body, (x, y, self.robot_config.body_height_m / 2), _quaternion_z(yaw),
            physicsClientId=self.client,
        )

    def _placed_robot_touches(self) -> bool:
        if self._static_body < 0:
            return False
        contacts = pb.getClosestPoints(
            self._robot_body, self._static_body, 0.0, physicsClientId=self.client
        )
        return any(c[8] < 0.0 for c in contacts)

    def in_collision(self, pose: np.ndarray) -> bool:
        """Whether the robot placed at ``pose`` would touch any wall or furniture."""
        self._place_robot(np.asarray(pose, dtype=np.float64))
        touches = self._placed_robot_touches()
        self._place_robot(self._pose)
        return touches

    def set_robot_pose(self, pose: np.ndarray) -> None:
        """Teleport the robot (no collision check); for resets and tests."""
        self._pose = np.asarray(pose, dtype=np.float64).copy()
        self._place_robot(self._pose)

    def drive(self, linear_mps: float, angular_radps: float, duration_s: float) -> DriveResult:
        """Move as a unicycle for ``duration_s`` at the commanded (clipped) velocities.

        The motion is integrated exactly along its arc. A pose that touches the static geometry is
        refused: the robot stays where it was and the tick reports ``collided``. Simulated time
        advances by ``duration_s`` either way.
        """
        cfg = self.robot_config
        v = min(max(float(linear_mps), -cfg.max_linear_speed_mps), cfg.max_linear_speed_mps)
        w = min(max(float(angular_radps), -cfg.max_angular_speed_radps),
                cfg.max_angular_speed_radps)
        x, y, yaw = self._pose.tolist()
        new_yaw = yaw + w * duration_s
        if abs(w) > 1e-9:
            x += v / w * (math.sin(new_yaw) - math.sin(yaw))
            y -= v / w * (math.cos(new_yaw) - math.cos(yaw))
        else:
            x += v * duration_s * math.cos(yaw)
            y += v * duration_s * math.sin(yaw)
        candidate = np.array([x, y, wrap_angle(new_yaw)])
        self.time_s += duration_s
        self._place_robot(candidate)
        if self._placed_robot_touches():
            self._place_robot(self._pose)
            return DriveResult(self._pose.copy(), True)
        self._pose = candidate
        return DriveResult(candidate.copy(), False)

    # ------------------------------------------------------------------ sensing helpers
    def ray_cast(self, origins: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """Hit fractions ``[B]`` in [0, 1] along the segments ``origins -> ends`` (1: no hit)."""
        if self._static_body < 0:
            return np.ones(len(origins))
        hits = pb.rayTestBatch(origins, ends, numThreads=1, collisionFilterMask=_STATIC_GROUP,
                               physicsClientId=self.client)
        # pybullet reports a hit fraction of 1.0 for a ray that met nothing.
        return np.fromiter(map(_HIT_FRACTION, hits), dtype=np.float64, count=len(hits))

    def close(self) -> None:
        """Disconnect the physics server (idempotent)."""
        if self.client >= 0 and pb.isConnected(self.client):
            pb.disconnect(self.client)
        self.client = -1

    def __enter__(self) -> OfficeWorld:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        with contextlib.suppress(Exception):  # at interpreter shutdown pybullet may be gone
            self.close()
