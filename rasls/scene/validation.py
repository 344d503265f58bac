"""The value rules of a scene, and the error every refusal raises.

:func:`check_scene` checks a scene in memory, whatever its source (a ``rasls-scene/1`` file,
an occupancy image, a generator): numbers finite; bounds ordered and at most
:data:`MAX_SCENE_EXTENT_M` on a side; walls and objects of positive size inside the bounds; a
robot start that keeps :data:`START_CLEARANCE_M` from every obstacle below the robot's body.

Every refusal is a :class:`SceneError` whose message reads ``<file>: <entry>: <rule>``. The
message helpers (:func:`number_problem`, :func:`show_value`, ...) are shared by the format
readers (:mod:`rasls.scene.loader`, :mod:`rasls.scene.occupancy_image`).
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

from rasls.config import RobotConfig
from rasls.scene.model import CATEGORIES, Scene, SceneObject, Wall
from rasls.scene.shapes import Box, object_boxes, wall_box

WALL_BOUNDS_TOLERANCE_M = 0.05
"""How far a wall's end point may lie outside the bounds (one map cell)."""
MAX_SCENE_EXTENT_M = 100.0
"""The largest side of a scene's bounds, and the largest wall thickness, wall height or object
size: a ground-truth raster of 100 x 100 m at 0.05 m holds 4 million cells."""
START_CLEARANCE_M = 0.01
"""The least gap between the robot's disc at its start and any wall or furniture part below the
robot's body height. The simulator reports contact from a millimetre or two before two shapes
touch, so a start closer than this could not move."""
CLEARANCE_TOLERANCE_M = 1e-9
"""Float noise forgiven when a gap is compared with :data:`START_CLEARANCE_M`."""


class SceneError(ValueError):
    """A scene that breaks the ``rasls-scene/1`` format; the message names the file, entry and rule.

    Attributes:
        source: the file (or other origin) of the scene.
        entry: the entry that breaks a rule, e.g. ``objects[3].size`` or ``robot.start``.
        rule: what is wrong with it.
    """

    def __init__(self, source: str, entry: str, rule: str) -> None:
        super().__init__(source, entry, rule)
        self.source = source
        self.entry = entry
        self.rule = rule

    def __str__(self) -> str:
        return f"{self.source}: {self.entry}: {self.rule}"


def check_scene(scene: Scene, source: str | None = None, robot: RobotConfig | None = None) -> None:
    """Check the value rules of a scene in memory (what the format readers check after parsing).

    Rules: every number finite; bounds ordered, at most :data:`MAX_SCENE_EXTENT_M` on a side;
    walls of positive length, thickness and height (thickness and height at most
    :data:`MAX_SCENE_EXTENT_M`), with end points inside the bounds (within
    :data:`WALL_BOUNDS_TOLERANCE_M`); objects of a known category, positive size (at most
    :data:`MAX_SCENE_EXTENT_M`) and a position inside the bounds; a robot start inside the bounds
    whose disc (radius ``robot.radius_m``) keeps at least :data:`START_CLEARANCE_M` from every
    wall or furniture part reaching below ``robot.body_height_m``.

    Args:
        scene: the scene.
        source: the name used in messages; the scene's file (or ``<scene>``) by default.
        robot: the robot whose disc must fit at the start; :class:`RobotConfig` by default, so an
            environment configured with a larger robot re-checks with
            ``check_scene(scene, robot=config.robot)``.

    Raises:
        SceneError: naming ``source``, the entry and the rule.
    """
    if source is None:
        source = str(scene.source) if scene.source is not None else "<scene>"
    robot = robot or RobotConfig()
    _check_finite(scene, source)
    (x0, y0), (x1, y1) = scene.bounds
    if not (x0 < x1 and y0 < y1):
        raise SceneError(source, "bounds", f"min corner {[x0, y0]} must lie below max corner "
                                           f"{[x1, y1]} on both axes")
    if max(x1 - x0, y1 - y0) > MAX_SCENE_EXTENT_M:
        raise SceneError(source, "bounds", f"extent {x1 - x0:g} x {y1 - y0:g} m is larger than "
                                           f"{MAX_SCENE_EXTENT_M:g} m on a side (the largest "
                                           "scene supported)")
    for i, wall in enumerate(scene.walls):
        _check_wall(wall, f"walls[{i}]", scene.bounds, source)
    for i, obj in enumerate(scene.objects):
        _check_object(obj, f"objects[{i}]", scene.bounds, source)
    _check_robot_start(scene, robot, source)


def _check_finite(scene: Scene, source: str) -> None:
    """Every number of ``scene`` is finite (a scene built in memory skips the reader's check)."""
    start = scene.robot_start
    numbers: list[tuple[str, Any]] = [
        (f"bounds[{i}][{j}]", v) for i, corner in enumerate(scene.bounds)
        for j, v in enumerate(corner)]
    for i, wall in enumerate(scene.walls):
        numbers += [(f"walls[{i}].{key}[{j}]", v) for key, point in
                    (("start", wall.start), ("end", wall.end)) for j, v in enumerate(point)]
        numbers += [(f"walls[{i}].thickness", wall.thickness_m),
                    (f"walls[{i}].height", wall.height_m)]
    for i, obj in enumerate(scene.objects):
        numbers += [(f"objects[{i}].position[{j}]", v) for j, v in enumerate(obj.position)]
        numbers += [(f"objects[{i}].size[{j}]", v) for j, v in enumerate(obj.size)]
        numbers.append((f"objects[{i}].yaw", obj.yaw))
    numbers += [(f"robot.start[{j}]", v) for j, v in enumerate((start.x, start.y, start.yaw))]
    for entry, value in numbers:
        rule = number_problem(value)
        if rule:
            raise SceneError(source, entry, rule)


def number_problem(value: Any) -> str | None:
    """Why ``value`` is not a finite number, or ``None`` when it is one."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):  # numpy's too
        return f"must be a number, got {show_value(value)}"
    try:
        number = float(value)
    except OverflowError:
        return (f"must be a finite number, got an integer of {_digits(value)} digits, too large "
                "for a float")
    if not math.isfinite(number):
        return f"must be a finite number, got {value!r}"
    return None


def _check_wall(wall: Wall, entry: str, bounds: tuple[tuple[float, float], tuple[float, float]],
                source: str) -> None:
    if wall.start == wall.end:
        raise SceneError(source, entry, f"start and end coincide at {list(wall.start)}; a wall "
                                        "needs a length")
    if not wall.thickness_m > 0:
        raise SceneError(source, f"{entry}.thickness", f"must be positive, got {wall.thickness_m}")
    if not wall.height_m > 0:
        raise SceneError(source, f"{entry}.height", f"must be positive, got {wall.height_m}")
    for key, value in (("thickness", wall.thickness_m), ("height", wall.height_m)):
        if value > MAX_SCENE_EXTENT_M:
            raise SceneError(source, f"{entry}.{key}", f"must be at most {MAX_SCENE_EXTENT_M:g} m, "
                                                       f"got {value:g}")
    for key, point in (("start", wall.start), ("end", wall.end)):
        if not _inside(point, bounds, WALL_BOUNDS_TOLERANCE_M):
            raise SceneError(source, f"{entry}.{key}",
                             f"point {list(point)} lies outside the bounds {_bounds_text(bounds)} "
                             f"(tolerance {WALL_BOUNDS_TOLERANCE_M} m)")


def _check_object(obj: SceneObject, entry: str,
                  bounds: tuple[tuple[float, float], tuple[float, float]], source: str) -> None:
    if obj.category not in CATEGORIES:
        raise SceneError(source, f"{entry}.category",
                         f"unknown category {show_value(obj.category)}; valid categories: "
                         f"{', '.join(CATEGORIES)}")
    if not all(v > 0 for v in obj.size):
        raise SceneError(source, f"{entry}.size", "must be positive on every axis (length, width, "
                                                  f"height), got {list(obj.size)}")
    if max(obj.size) > MAX_SCENE_EXTENT_M:
        raise SceneError(source, f"{entry}.size", f"must be at most {MAX_SCENE_EXTENT_M:g} m on "
                                                  f"every axis, got {list(obj.size)}")
    if not _inside(obj.position, bounds, 0.0):
        raise SceneError(source, f"{entry}.position", f"point {list(obj.position)} lies outside "
                                                      f"the bounds {_bounds_text(bounds)}")


def _check_robot_start(scene: Scene, robot: RobotConfig, source: str) -> None:
    start = scene.robot_start
    centre = (start.x, start.y)
    if not _inside(centre, scene.bounds, 0.0):
        raise SceneError(source, "robot.start", f"point {list(centre)} lies outside the bounds "
                                                f"{_bounds_text(scene.bounds)}")
    low = [(entry, box) for entry, box in _obstacle_boxes(scene)
           if box.z_range[0] < robot.body_height_m and box.z_range[1] > 0.0]  # not a desk top
    if not low:
        return
    corners = np.stack([box.footprint() for _, box in low])
    gaps = _disc_gaps(np.array(centre), robot.radius_m, corners)
    nearest = int(np.argmin(gaps))
    entry, gap = low[nearest][0], float(gaps[nearest])
    disc = f"the robot disc (radius {robot.radius_m} m)"
    if gap < -CLEARANCE_TOLERANCE_M:
        raise SceneError(source, "robot.start",
                         f"start {list(centre)} lies inside an obstacle: {disc} overlaps {entry}")
    if gap < START_CLEARANCE_M - CLEARANCE_TOLERANCE_M:
        raise SceneError(source, "robot.start",
                         f"start {list(centre)} is too close to an obstacle: {disc} comes within "
                         f"{START_CLEARANCE_M} m of {entry} (gap {max(gap, 0.0):.4f} m; the "
                         f"simulator would report a collision before the robot moves)")


def _obstacle_boxes(scene: Scene) -> list[tuple[str, Box]]:
    """Every wall box and furniture part, with the entry it comes from."""
    boxes = [(f"walls[{i}]", wall_box(wall)) for i, wall in enumerate(scene.walls)]
    for i, obj in enumerate(scene.objects):
        boxes.extend((f"objects[{i}] ({obj.category})", box) for box in object_boxes(obj))
    return boxes


def _disc_gaps(centre: np.ndarray, radius_m: float, corners: np.ndarray) -> np.ndarray:
    """Float ``[B]``: the gap between a disc and each convex polygon, metres.

    The gap is the distance from the disc's edge to the polygon: positive when they are apart,
    zero when they touch, negative when they overlap (``-radius_m`` or less when the centre lies
    inside the polygon).

    Args:
        centre: the disc's centre ``[2]``, metres.
        radius_m: its radius.
        corners: ``[B, n, 2]`` counter-clockwise corners of ``B`` polygons with positive area.
    """
    edges = np.roll(corners, -1, axis=1) - corners
    rel = centre - corners
    cross = edges[..., 0] * rel[..., 1] - edges[..., 1] * rel[..., 0]
    inside = np.all(cross >= 0, axis=1)
    t = np.clip(np.sum(rel * edges, axis=-1) / np.sum(edges * edges, axis=-1), 0.0, 1.0)
    nearest = corners + t[..., None] * edges
    distance = np.linalg.norm(centre - nearest, axis=-1).min(axis=1)
    return np.where(inside, -distance, distance) - radius_m


def _inside(point: tuple[float, float], bounds: tuple[tuple[float, float], tuple[float, float]],
            tolerance_m: float) -> bool:
    (x0, y0), (x1, y1) = bounds
    x, y = point
    inside_x = x0 - tolerance_m <= x <= x1 + tolerance_m
    return inside_x and y0 - tolerance_m <= y <= y1 + tolerance_m


def _bounds_text(bounds: tuple[tuple[float, float], tuple[float, float]]) -> str:
    return str([list(bounds[0]), list(bounds[1])])


def describe_kind(value: Any) -> str:
    if value is None:
        return "nothing"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, str):
        return f"the text {clip_text(repr(value))}"
    return f"a {type(value).__name__}"


SHOW_CHARS = 80
"""Values quoted in a message are cut to this many characters."""


def show_value(value: Any) -> str:
    """``repr(value)`` cut to :data:`SHOW_CHARS`; an integer too long to print is described."""
    try:
        return clip_text(repr(value))
    except ValueError:  # an int beyond Python's digit limit for str(), possibly nested in a list
        return f"{describe_kind(value)} holding an integer too long to print"


def _digits(value: int) -> int:
    """The number of decimal digits of ``value``, without converting it to text."""
    digits = math.floor(abs(value).bit_length() * math.log10(2)) + 1  # exact or one too many
    return digits - 1 if digits > 1 and abs(value) < 10 ** (digits - 1) else digits


def clip_text(text: str) -> str:
    return text if len(text) <= SHOW_CHARS else f"{text[:SHOW_CHARS - 3]}..."
