"""Parsing and writing the ``rasls-scene/1`` format.

A scene file is YAML in metres and radians::

    format: rasls-scene/1
    name: office_small_a
    bounds: [[0.0, 0.0], [12.0, 10.0]]
    walls:
      - {start: [0.0, 0.0], end: [12.0, 0.0]}        # thickness 0.10 m, height 2.5 m by default
      - {start: [6.0, 0.0], end: [6.0, 3.8], thickness: 0.12}
    objects:
      - {category: office_desk, position: [2.0, 3.0], yaw: 0.0, size: [1.4, 0.7, 0.75]}
    robot:
      start: [1.0, 1.0, 0.0]                         # x, y, yaw

``format``, ``name``, ``bounds`` and ``robot`` are required; ``walls`` and ``objects`` may be left
out (or empty) for a scene without them. ``robot.start`` may give ``[x, y]`` alone, with yaw 0.

Every refusal is a :class:`~rasls.scene.validation.SceneError` whose message reads
``<file>: <entry>: <rule>``, e.g. ``office.yaml: objects[3].category: unknown category 'lamp';
valid categories: ...``; the value rules are :func:`~rasls.scene.validation.check_scene`'s.
Reading a file of either scene format (this one or an occupancy map's YAML) goes through
:mod:`rasls.scene.formats`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from rasls.scene.model import (
    CATEGORIES,
    DEFAULT_WALL_HEIGHT_M,
    DEFAULT_WALL_THICKNESS_M,
    SCENE_FORMAT,
    RobotStart,
    Scene,
    SceneObject,
    Wall,
)
from rasls.scene.validation import (
    SceneError,
    check_scene,
    clip_text,
    describe_kind,
    number_problem,
    show_value,
)

TOP_KEYS: tuple[str, ...] = ("format", "name", "bounds", "walls", "objects", "robot")
"""Keys of a scene file's top level, in the order they are written."""
REQUIRED_TOP_KEYS: tuple[str, ...] = ("format", "name", "bounds", "robot")
WALL_KEYS: tuple[str, ...] = ("start", "end", "thickness", "height")
REQUIRED_WALL_KEYS: tuple[str, ...] = ("start", "end")
OBJECT_KEYS: tuple[str, ...] = ("category", "position", "yaw", "size")
REQUIRED_OBJECT_KEYS: tuple[str, ...] = ("category", "position", "size")
ROBOT_KEYS: tuple[str, ...] = ("start",)
REQUIRED_ROBOT_KEYS: tuple[str, ...] = ("start",)

_YAML_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
"""libyaml's safe loader where PyYAML was built with it (ten times faster), else PyYAML's."""
_SAVE_LINE_WIDTH = 120
"""Line width of saved YAML, wide enough that one wall or object stays on one line."""


# --------------------------------------------------------------------------------------------------
# Loading


def parse_yaml(text: str, source: str = "<scene>") -> Any:
    """The plain data of the YAML ``text`` (a safe loader: no Python objects).

    Raises:
        SceneError: the text is not valid YAML, naming ``source`` and the place.
    """
    try:
        return yaml.load(text, Loader=_YAML_LOADER)
    except yaml.YAMLError as err:
        raise SceneError(source, _yaml_error_place(err),
                         f"invalid YAML ({_yaml_problem(err)})") from err
    except ValueError as err:  # a value the YAML constructor cannot build, e.g. a 5000-digit int
        raise SceneError(source, "document", f"invalid YAML value ({clip_text(str(err))})") from err


def scene_from_dict(data: Any, source: str = "<scene>", path: Path | None = None) -> Scene:
    """Build and check a scene from the parsed YAML document ``data``.

    Args:
        data: the document, a mapping shaped as the format describes.
        source: the name used in error messages (a file name, or ``<scene>``).
        path: stored as :attr:`Scene.source`.

    Raises:
        SceneError: ``data`` breaks a rule of the format.
    """
    reader = _Reader(source)
    top = reader.mapping(data, "top level", TOP_KEYS, REQUIRED_TOP_KEYS)
    fmt = top["format"]
    if fmt != SCENE_FORMAT:
        raise SceneError(source, "format", f"unsupported format {show_value(fmt)}; expected "
                                           f"{SCENE_FORMAT!r}")
    name = top["name"]
    if not isinstance(name, str) or not name.strip():
        raise SceneError(source, "name", f"must be a non-empty string, got {show_value(name)}")
    if not name.isprintable():
        raise SceneError(source, "name", f"must hold printable characters only (no line breaks "
                                         f"or control characters), got {name!r}")
    bounds = reader.bounds(top["bounds"], "bounds")
    walls = tuple(
        reader.wall(item, f"walls[{i}]") for i, item in enumerate(reader.sequence(top, "walls"))
    )
    objects = tuple(
        reader.scene_object(item, f"objects[{i}]")
        for i, item in enumerate(reader.sequence(top, "objects"))
    )
    robot = reader.mapping(top["robot"], "robot", ROBOT_KEYS, REQUIRED_ROBOT_KEYS)
    start = reader.robot_start(robot["start"], "robot.start")
    scene = Scene(name=name, bounds=bounds, walls=walls, objects=objects, robot_start=start,
                  source=path)
    check_scene(scene, source)
    return scene


def _yaml_error_place(err: yaml.YAMLError) -> str:
    mark = getattr(err, "problem_mark", None)
    return f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else "document"


def _yaml_problem(err: yaml.YAMLError) -> str:
    problem = getattr(err, "problem", None)
    return str(problem) if problem else str(err).splitlines()[0]


class _Reader:
    """Type checks of the parsed document; every failure names ``source`` and the entry."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, entry: str, rule: str) -> SceneError:
        return SceneError(self.source, entry, rule)

    def mapping(self, value: Any, entry: str, known: Sequence[str],
                required: Sequence[str]) -> Mapping[str, Any]:
        if not isinstance(value, Mapping):
            raise self.fail(entry, f"must be a mapping with keys {', '.join(known)}; got "
                                   f"{describe_kind(value)}")
        unknown = [clip_text(k) if isinstance(k, str) else show_value(k)
                   for k in value if k not in known]
        if unknown:
            raise self.fail(entry, f"unknown key(s) {', '.join(unknown)}; known keys: "
                                   f"{', '.join(known)}")
        prefix = "" if entry == "top level" else f"{entry}."
        for key in required:
            if key not in value:
                raise self.fail(f"{prefix}{key}", f"required key is missing (required: "
                                                  f"{', '.join(required)})")
        return value

    def sequence(self, top: Mapping[str, Any], key: str) -> list[Any]:
        value = top.get(key)
        if value is None:
            return []
        if not isinstance(value, list):
            raise self.fail(key, f"must be a list, got {describe_kind(value)}")
        return value

    def number(self, value: Any, entry: str) -> float:
        rule = number_problem(value)
        if rule:
            raise self.fail(entry, rule)
        return float(value)

    def numbers(self, value: Any, entry: str, lengths: Sequence[int], meaning: str) -> list[float]:
        if not isinstance(value, list) or len(value) not in lengths:
            raise self.fail(entry, f"must be a list {meaning}, got {show_value(value)}")
        return [self.number(v, f"{entry}[{i}]") for i, v in enumerate(value)]

    def point(self, value: Any, entry: str) -> tuple[float, float]:
        x, y = self.numbers(value, entry, (2,), "of 2 numbers [x, y]")
        return (x, y)

    def bounds(self, value: Any, entry: str) -> tuple[tuple[float, float], tuple[float, float]]:
        if not isinstance(value, list) or len(value) != 2:
            raise self.fail(entry, "must be [[x_min, y_min], [x_max, y_max]], got "
                                   f"{show_value(value)}")
        return (self.point(value[0], f"{entry}[0]"), self.point(value[1], f"{entry}[1]"))

    def wall(self, value: Any, entry: str) -> Wall:
        item = self.mapping(value, entry, WALL_KEYS, REQUIRED_WALL_KEYS)
        return Wall(
            start=self.point(item["start"], f"{entry}.start"),
            end=self.point(item["end"], f"{entry}.end"),
            thickness_m=self.number(item.get("thickness", DEFAULT_WALL_THICKNESS_M),
                                    f"{entry}.thickness"),
            height_m=self.number(item.get("height", DEFAULT_WALL_HEIGHT_M), f"{entry}.height"),
        )

    def scene_object(self, value: Any, entry: str) -> SceneObject:
        item = self.mapping(value, entry, OBJECT_KEYS, REQUIRED_OBJECT_KEYS)
        category = item["category"]
        if not isinstance(category, str):
            raise self.fail(f"{entry}.category",
                            f"must be a category name (one of {', '.join(CATEGORIES)}), got "
                            f"{show_value(category)}")
        length, width, height = self.numbers(item["size"], f"{entry}.size", (3,),
                                             "of 3 numbers [length, width, height]")
        return SceneObject(
            category=category,
            position=self.point(item["position"], f"{entry}.position"),
            size=(length, width, height),
            yaw=self.number(item.get("yaw", 0.0), f"{entry}.yaw"),
        )

    def robot_start(self, value: Any, entry: str) -> RobotStart:
        values = self.numbers(value, entry, (2, 3), "[x, y, yaw] (or [x, y])")
        return RobotStart(*values)


# --------------------------------------------------------------------------------------------------
# Saving


def scene_to_dict(scene: Scene) -> dict[str, Any]:
    """The YAML document of a scene; wall thickness and height are left out where default."""
    return {
        "format": SCENE_FORMAT,
        "name": scene.name,
        "bounds": [list(scene.bounds[0]), list(scene.bounds[1])],
        "walls": [_wall_to_dict(wall) for wall in scene.walls],
        "objects": [_object_to_dict(obj) for obj in scene.objects],
        "robot": {"start": [scene.robot_start.x, scene.robot_start.y, scene.robot_start.yaw]},
    }


def save_scene(scene: Scene, path: str | Path) -> Path:
    """Write ``scene`` as a ``rasls-scene/1`` YAML file, creating parent folders; returns the path.

    Loading the file gives a scene equal to ``scene``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = scene_to_dict(scene)
    document = {
        **data,
        "bounds": _Flow(_Flow(p) for p in data["bounds"]),
        "walls": [_flow_entry(w) for w in data["walls"]],
        "objects": [_flow_entry(o) for o in data["objects"]],
        "robot": {"start": _Flow(data["robot"]["start"])},
    }
    text = yaml.dump(document, Dumper=_SceneDumper, sort_keys=False, width=_SAVE_LINE_WIDTH,
                     allow_unicode=True)
    path.write_text(text, encoding="utf-8")
    return path


def _wall_to_dict(wall: Wall) -> dict[str, Any]:
    out: dict[str, Any] = {"start": list(wall.start), "end": list(wall.end)}
    if wall.thickness_m != DEFAULT_WALL_THICKNESS_M:
        out["thickness"] = wall.thickness_m
    if wall.height_m != DEFAULT_WALL_HEIGHT_M:
        out["height"] = wall.height_m
    return out


def _object_to_dict(obj: SceneObject) -> dict[str, Any]:
    return {"category": obj.category, "position": list(obj.position), "yaw": obj.yaw,
            "size": list(obj.size)}


class _Flow(list):
    """A list written in YAML flow style (``[1.0, 2.0]``)."""


class _FlowMap(dict):
    """A mapping written in YAML flow style (``{start: [..], end: [..]}``)."""


def _flow_entry(item: Mapping[str, Any]) -> _FlowMap:
    return _FlowMap((k, _Flow(v) if isinstance(v, list) else v) for k, v in item.items())


class _SceneDumper(yaml.SafeDumper):
    """A safe dumper that writes points, sizes and entries on one line each, lists indented."""

    def increase_indent(self, flow: bool = False, indentless: bool = False) -> None:
        return super().increase_indent(flow, False)


_SceneDumper.add_representer(
    _Flow, lambda dumper, value: dumper.represent_sequence("tag:yaml.org,2002:seq", value,
                                                           flow_style=True))
_SceneDumper.add_representer(
    _FlowMap, lambda dumper, value: dumper.represent_mapping("tag:yaml.org,2002:map", value,
                                                             flow_style=True))
