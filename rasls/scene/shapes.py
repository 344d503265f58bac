"""How each scene element is built in 3D, as a list of oriented boxes.

The simulator builds its bodies from these boxes and the ground-truth raster slices the same
boxes at the lidar's height, so what the lidar sees in simulation and what the raster says agree by
construction. A desk or table is a top on four legs (a low lidar sees only the legs), a chair is a
seat and a back on four legs, a sofa is a solid base with a back and arms, a coffee table is a
top on legs, an obstacle (cabinet, shelf) is a solid box.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rasls.scene.model import OBSTACLE, SceneObject, Wall

LEG_WIDTH_M = 0.05
"""Side of a square furniture leg."""
TOP_THICKNESS_M = 0.04
"""Thickness of a table or desk top."""
LEG_INSET_M = 0.04
"""Distance from a top's edge to its legs' outer faces."""
SEAT_HEIGHT_FRACTION = 0.45
"""A chair's seat height as a share of its full height."""
SOFA_SEAT_HEIGHT_FRACTION = 0.5
"""A sofa's seat height as a share of its full height."""
SOFA_BACK_DEPTH_FRACTION = 0.2
"""A sofa's back (and arms) as a share of its width (length)."""


@dataclass(frozen=True)
class Box:
    """An oriented box: centre (x, y, z), half extents (along its heading, across, up), heading."""

    center: tuple[float, float, float]
    half_extents: tuple[float, float, float]
    yaw: float = 0.0

    @property
    def z_range(self) -> tuple[float, float]:
        return (self.center[2] - self.half_extents[2], self.center[2] + self.half_extents[2])

    def footprint(self) -> np.ndarray:
        """The four floor-plane corners ``[4, 2]`` (counter-clockwise) in metres."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        hx, hy = self.half_extents[0], self.half_extents[1]
        local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
        rot = np.array([[c, -s], [s, c]])
        return local @ rot.T + np.array(self.center[:2])


def wall_box(wall: Wall) -> Box:
    """The box of a wall segment (its ends extended by half a thickness, so corners close)."""
    (x0, y0), (x1, y1) = wall.start, wall.end
    length = math.hypot(x1 - x0, y1 - y0)
    yaw = math.atan2(y1 - y0, x1 - x0)
    half_t = wall.thickness_m / 2
    return Box(
        center=((x0 + x1) / 2, (y0 + y1) / 2, wall.height_m / 2),
        half_extents=(length / 2 + half_t, half_t, wall.height_m / 2),
        yaw=yaw,
    )


def _local_box(obj: SceneObject, dx: float, dy: float, z0: float, z1: float,
               half_x: float, half_y: float) -> Box:
    """A box in the object's frame: offset ``dx``, ``dy`` from its centre, from ``z0`` to ``z1``."""
    c, s = math.cos(obj.yaw), math.sin(obj.yaw)
    x = obj.position[0] + c * dx - s * dy
    y = obj.position[1] + s * dx + c * dy
    return Box(center=(x, y, (z0 + z1) / 2), half_extents=(half_x, half_y, (z1 - z0) / 2),
               yaw=obj.yaw)


def _legs(obj: SceneObject, leg_top_m: float) -> list[Box]:
    length, width, _ = obj.size
    half_leg = min(LEG_WIDTH_M, length / 4, width / 4) / 2
    ox = max(length / 2 - LEG_INSET_M - half_leg, half_leg)
    oy = max(width / 2 - LEG_INSET_M - half_leg, half_leg)
    return [
        _local_box(obj, sx * ox, sy * oy, 0.0, leg_top_m, half_leg, half_leg)
        for sx in (-1, 1)
        for sy in (-1, 1)
    ]


def object_boxes(obj: SceneObject) -> list[Box]:
    """The boxes that make up one piece of furniture, shaped by its category."""
    length, width, height = obj.size
    if obj.category in ("office_desk", "breakfast_table", "coffee_table"):
        top_z0 = max(height - TOP_THICKNESS_M, 0.0)
        top = _local_box(obj, 0.0, 0.0, top_z0, height, length / 2, width / 2)
        return [top, *_legs(obj, top_z0)]
    if obj.category in ("office_chair", "breakfast_chair"):
        seat_z = height * SEAT_HEIGHT_FRACTION
        seat = _local_box(obj, 0.0, 0.0, seat_z - TOP_THICKNESS_M, seat_z, length / 2, width / 2)
        # The back stands on the chair's rear edge (the -x side in its own frame).
        back = _local_box(obj, -length / 2 + LEG_WIDTH_M / 2, 0.0, seat_z, height,
                          LEG_WIDTH_M / 2, width / 2)
        return [seat, back, *_legs(obj, seat_z - TOP_THICKNESS_M)]
    if obj.category == "sofa":
        seat_z = height * SOFA_SEAT_HEIGHT_FRACTION
        back_depth = width * SOFA_BACK_DEPTH_FRACTION
        arm = length * SOFA_BACK_DEPTH_FRACTION / 2
        base = _local_box(obj, 0.0, 0.0, 0.0, seat_z, length / 2, width / 2)
        # The back runs along the sofa's length on its -y side; it faces +y.
        back = _local_box(obj, 0.0, -width / 2 + back_depth / 2, seat_z, height,
                          length / 2, back_depth / 2)
        arms = [
            _local_box(obj, sx * (length / 2 - arm / 2), 0.0, seat_z,
                       seat_z + (height - seat_z) / 2, arm / 2, width / 2)
            for sx in (-1, 1)
        ]
        return [base, back, *arms]
    if obj.category == OBSTACLE:
        return [_local_box(obj, 0.0, 0.0, 0.0, height, length / 2, width / 2)]
    raise ValueError(f"no 3D shape for category {obj.category!r}")


def object_footprint(obj: SceneObject) -> np.ndarray:
    """The object's whole floor footprint ``[4, 2]`` (what a camera-based costmap marks)."""
    return Box(center=(*obj.position, 0.0), half_extents=(obj.size[0] / 2, obj.size[1] / 2, 0.0),
               yaw=obj.yaw).footprint()
