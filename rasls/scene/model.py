"""The in-memory form of a ``rasls-scene/1`` scene: walls, furniture and the robot's start.

Units: metres and radians; ``x``/``y`` in the floor plane, ``z`` up.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

SCENE_FORMAT = "rasls-scene/1"

SEMANTIC_CLASSES: tuple[str, ...] = (
    "office_desk",
    "office_chair",
    "breakfast_table",
    "breakfast_chair",
    "sofa",
    "coffee_table",
)
"""The six detected object classes, in the order that fixes their class index (and prime)."""

OBSTACLE = "obstacle"
"""Furniture without a semantic class (cabinets, shelves, boxes)."""

CATEGORIES: tuple[str, ...] = (*SEMANTIC_CLASSES, OBSTACLE)

DEFAULT_WALL_THICKNESS_M = 0.10
DEFAULT_WALL_HEIGHT_M = 2.5

Point2 = tuple[float, float]


@dataclass(frozen=True)
class Wall:
    """A straight wall segment of ``thickness_m`` centred on the segment ``start``-``end``."""

    start: Point2
    end: Point2
    thickness_m: float = DEFAULT_WALL_THICKNESS_M
    height_m: float = DEFAULT_WALL_HEIGHT_M


@dataclass(frozen=True)
class SceneObject:
    """A piece of furniture: footprint centre, heading and ``size`` (length, width, height), metres.

    ``length`` runs along the object's heading ``yaw``, ``width`` across it.
    """

    category: str
    position: Point2
    size: tuple[float, float, float]
    yaw: float = 0.0

    @property
    def class_index(self) -> int | None:
        """Index into :data:`SEMANTIC_CLASSES`, or ``None`` for an obstacle."""
        return SEMANTIC_CLASSES.index(self.category) if self.category in SEMANTIC_CLASSES else None


@dataclass(frozen=True)
class RobotStart:
    x: float
    y: float
    yaw: float = 0.0


@dataclass(frozen=True)
class Scene:
    """An office: floor rectangle ``bounds`` ((x_min, y_min), (x_max, y_max)), walls, objects,
    and the robot's start."""

    name: str
    bounds: tuple[Point2, Point2]
    walls: tuple[Wall, ...]
    objects: tuple[SceneObject, ...]
    robot_start: RobotStart
    source: Path | None = field(default=None, compare=False)

    @property
    def size_m(self) -> tuple[float, float]:
        (x0, y0), (x1, y1) = self.bounds
        return (x1 - x0, y1 - y0)
