"""Loading, checking and saving ``rasls-scene/1`` files."""

from __future__ import annotations

import copy
import dataclasses
import math
import pickle
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import rasls.scene
from rasls.config import RobotConfig
from rasls.scene import CATEGORIES, SCENE_FORMAT, RobotStart, Scene, SceneObject, Wall
from rasls.scene.formats import load_scene
from rasls.scene.loader import save_scene, scene_from_dict, scene_to_dict
from rasls.scene.validation import START_CLEARANCE_M, SceneError, check_scene


def valid_document() -> dict[str, Any]:
    """The format's example: a 12 x 10 m room, a partition, a desk with its chair, a cabinet."""
    return {
        "format": SCENE_FORMAT,
        "name": "office_small_a",
        "bounds": [[0.0, 0.0], [12.0, 10.0]],
        "walls": [
            {"start": [0.0, 0.0], "end": [12.0, 0.0]},
            {"start": [6.0, 0.0], "end": [6.0, 3.8], "thickness": 0.12},
        ],
        "objects": [
            {"category": "office_desk", "position": [2.0, 3.0], "yaw": 0.0,
             "size": [1.4, 0.7, 0.75]},
            {"category": "office_chair", "position": [2.0, 2.4], "yaw": 1.57,
             "size": [0.5, 0.5, 1.0]},
            {"category": "obstacle", "position": [11.5, 9.5], "size": [0.5, 0.9, 1.8]},
        ],
        "robot": {"start": [1.0, 1.0, 0.0]},
    }


def write(tmp_path: Path, document: Any, name: str = "bad_scene.yaml") -> Path:
    path = tmp_path / name
    text = document if isinstance(document, str) else yaml.safe_dump(document, sort_keys=False)
    path.write_text(text, encoding="utf-8")
    return path


def mutated(change: Callable[[dict[str, Any]], None]) -> dict[str, Any]:
    document = copy.deepcopy(valid_document())
    change(document)
    return document


def test_valid_example_loads(tmp_path: Path) -> None:
    scene = load_scene(write(tmp_path, valid_document(), "office.yaml"))
    assert scene.name == "office_small_a"
    assert scene.bounds == ((0.0, 0.0), (12.0, 10.0))
    assert scene.walls[0] == Wall((0.0, 0.0), (12.0, 0.0))  # default thickness and height
    assert scene.walls[1].thickness_m == 0.12
    assert scene.objects[2] == SceneObject("obstacle", (11.5, 9.5), (0.5, 0.9, 1.8), 0.0)
    assert scene.robot_start == RobotStart(1.0, 1.0, 0.0)
    assert scene.source == tmp_path / "office.yaml"


def test_package_exports_the_loader() -> None:
    assert rasls.scene.load_scene is load_scene
    assert rasls.scene.save_scene is save_scene
    assert rasls.scene.SceneError is SceneError
    assert issubclass(SceneError, ValueError)


def _set(path: str, value: Any) -> Callable[[dict[str, Any]], None]:
    """A change that sets ``document[k1][k2]... = value`` (integers index lists)."""
    keys = [int(k) if k.isdigit() else k for k in path.split("/")]

    def change(document: dict[str, Any]) -> None:
        target: Any = document
        for key in keys[:-1]:
            target = target[key]
        target[keys[-1]] = value

    return change


def _drop(path: str) -> Callable[[dict[str, Any]], None]:
    keys = [int(k) if k.isdigit() else k for k in path.split("/")]

    def change(document: dict[str, Any]) -> None:
        target: Any = document
        for key in keys[:-1]:
            target = target[key]
        del target[keys[-1]]

    return change


# (change to the valid document, entry named in the message, words of the rule)
RULES: list[tuple[str, Callable[[dict[str, Any]], None], str, tuple[str, ...]]] = [
    ("format missing", _drop("format"), "format", ("required key is missing",)),
    ("format wrong", _set("format", "rasls-scene/2"), "format",
     ("unsupported format", "rasls-scene/2", SCENE_FORMAT)),
    ("name missing", _drop("name"), "name", ("required key is missing",)),
    ("name empty", _set("name", ""), "name", ("non-empty string",)),
    ("bounds missing", _drop("bounds"), "bounds", ("required key is missing",)),
    ("robot missing", _drop("robot"), "robot", ("required key is missing",)),
    ("robot start missing", _drop("robot/start"), "robot.start", ("required key is missing",)),
    ("wall end missing", _drop("walls/1/end"), "walls[1].end", ("required key is missing",)),
    ("object size missing", _drop("objects/0/size"), "objects[0].size",
     ("required key is missing",)),
    ("unknown top key", _set("colour", "red"), "top level",
     ("unknown key(s) colour", "known keys: format, name, bounds, walls, objects, robot")),
    ("unknown object key", _set("objects/1/colour", "red"), "objects[1]",
     ("unknown key(s) colour", "known keys: category, position, yaw, size")),
    ("unknown wall key", _set("walls/0/material", "glass"), "walls[0]",
     ("unknown key(s) material", "known keys: start, end, thickness, height")),
    ("unknown robot key", _set("robot/speed", 1.0), "robot", ("unknown key(s) speed",)),
    ("bounds one corner", _set("bounds", [[0.0, 0.0]]), "bounds", ("[[x_min, y_min], [x_max",)),
    ("bounds corner short", _set("bounds", [[0.0], [12.0, 10.0]]), "bounds[0]",
     ("list of 2 numbers",)),
    ("bounds reversed", _set("bounds", [[12.0, 0.0], [0.0, 10.0]]), "bounds",
     ("must lie below max corner",)),
    ("bounds empty", _set("bounds", [[0.0, 0.0], [12.0, 0.0]]), "bounds",
     ("must lie below max corner",)),
    ("wall without length", _set("walls/1/end", [6.0, 0.0]), "walls[1]",
     ("start and end coincide",)),
    ("wall thickness negative", _set("walls/1/thickness", -0.1), "walls[1].thickness",
     ("must be positive",)),
    ("wall height zero", _set("walls/0/height", 0.0), "walls[0].height", ("must be positive",)),
    ("wall outside bounds", _set("walls/0/end", [13.0, 0.0]), "walls[0].end",
     ("outside the bounds",)),
    ("walls not a list", _set("walls", {"start": [0, 0]}), "walls", ("must be a list",)),
    ("unknown category", _set("objects/0/category", "lamp"), "objects[0].category",
     ("unknown category 'lamp'", "valid categories", *CATEGORIES)),
    ("category not text", _set("objects/0/category", 3), "objects[0].category",
     ("must be a category name",)),
    ("negative size", _set("objects/2/size", [0.5, -0.9, 1.8]), "objects[2].size",
     ("must be positive",)),
    ("zero size", _set("objects/1/size", [0.5, 0.5, 0.0]), "objects[1].size",
     ("must be positive",)),
    ("size too short", _set("objects/1/size", [0.5, 0.5]), "objects[1].size",
     ("list of 3 numbers",)),
    ("object outside bounds", _set("objects/1/position", [2.0, 10.5]), "objects[1].position",
     ("outside the bounds",)),
    ("start outside bounds", _set("robot/start", [-1.0, 1.0, 0.0]), "robot.start",
     ("outside the bounds",)),
    ("start in a cabinet", _set("robot/start", [11.5, 9.5, 0.0]), "robot.start",
     ("inside an obstacle", "objects[2] (obstacle)", "radius 0.22 m")),
    ("start disc over a cabinet", _set("robot/start", [11.1, 9.5, 0.0]), "robot.start",
     ("inside an obstacle", "objects[2]")),
    ("start in a wall", _set("robot/start", [6.1, 1.0, 0.0]), "robot.start",
     ("inside an obstacle", "walls[1]")),
    ("start on a desk leg", _set("robot/start", [2.7, 3.35, 0.0]), "robot.start",
     ("inside an obstacle", "objects[0] (office_desk)")),
    ("start too short", _set("robot/start", [1.0]), "robot.start", ("[x, y, yaw]",)),
    ("position not numeric", _set("objects/0/position", ["two", 3.0]), "objects[0].position[0]",
     ("must be a number", "'two'")),
    ("thickness not numeric", _set("walls/1/thickness", "thick"), "walls[1].thickness",
     ("must be a number",)),
    ("yaw boolean", _set("objects/0/yaw", True), "objects[0].yaw", ("must be a number",)),
    ("start not finite", _set("robot/start", [1.0, float("nan"), 0.0]), "robot.start[1]",
     ("finite number",)),
    ("start touching a wall", _set("robot/start", [1.0, 0.27, 0.0]), "robot.start",
     ("too close to an obstacle", "within 0.01 m of walls[0]", "radius 0.22 m")),
    ("start 1 mm from a wall", _set("robot/start", [1.0, 0.271, 0.0]), "robot.start",
     ("within 0.01 m of walls[0]", "gap 0.0010 m")),
    ("start 5 mm from a cabinet", _set("robot/start", [11.5, 8.825, 0.0]), "robot.start",
     ("within 0.01 m of objects[2] (obstacle)", "gap 0.0050 m")),
    ("bounds too large", _set("bounds", [[0.0, 0.0], [100000.0, 10.0]]), "bounds",
     ("extent 100000 x 10 m", "larger than 100 m on a side")),
    ("bounds too large far out", _set("bounds", [[-1e308, 0.0], [1e308, 10.0]]), "bounds",
     ("larger than 100 m",)),
    ("bounds infinite", _set("bounds", [[0.0, 0.0], [float("inf"), 10.0]]), "bounds[1][0]",
     ("must be a finite number", "inf")),
    ("thickness infinite", _set("walls/1/thickness", float("-inf")), "walls[1].thickness",
     ("must be a finite number",)),
    ("yaw not a number", _set("objects/0/yaw", float("nan")), "objects[0].yaw",
     ("must be a finite number", "nan")),
    ("size a huge integer", _set("objects/0/size", [10**400, 0.7, 0.75]), "objects[0].size[0]",
     ("must be a finite number", "digits, too large for a float")),
    ("thickness a huge integer", _set("walls/1/thickness", int("9" * 400)),
     "walls[1].thickness", ("must be a finite number", "an integer of 400 digits, too large")),
    ("start a huge integer", _set("robot/start", [-(10**400), 1.0]), "robot.start[0]",
     ("must be a finite number",)),
    ("bounds a huge integer", _set("bounds", [[0, 0], [10**400, 10]]), "bounds[1][0]",
     ("must be a finite number",)),
    ("object larger than a scene", _set("objects/2/size", [0.5, 0.9, 1000.0]), "objects[2].size",
     ("must be at most 100 m on every axis",)),
    ("wall thicker than a scene", _set("walls/1/thickness", 150.0), "walls[1].thickness",
     ("must be at most 100 m",)),
    ("wall higher than a scene", _set("walls/1/height", 1e300), "walls[1].height",
     ("must be at most 100 m",)),
    ("robot not a mapping", _set("robot", [1.0, 1.0]), "robot", ("must be a mapping",)),
    ("object not a mapping", _set("objects/0", "desk"), "objects[0]", ("must be a mapping",)),
]


@pytest.mark.parametrize(("change", "entry", "words"), [r[1:] for r in RULES],
                         ids=[r[0] for r in RULES])
def test_rule_is_refused_with_file_entry_and_rule(tmp_path: Path, change, entry: str,
                                                  words: tuple[str, ...]) -> None:
    path = write(tmp_path, mutated(change))
    with pytest.raises(SceneError) as caught:
        load_scene(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: {entry}: "), message
    assert caught.value.entry == entry
    for word in words:
        assert word in message, (word, message)


def test_unreadable_file_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "missing.yaml"
    with pytest.raises(SceneError, match=r"missing\.yaml: file: cannot be read"):
        load_scene(path)


def test_invalid_yaml_is_refused_with_its_line(tmp_path: Path) -> None:
    path = write(tmp_path, "format: rasls-scene/1\nbounds: [[0, 0], [1, 1]\nname: x\n")
    with pytest.raises(SceneError) as caught:
        load_scene(path)
    assert str(caught.value).startswith(f"{path}: line ")
    assert "invalid YAML" in str(caught.value)


@pytest.mark.parametrize("text", ["- a\n- b\n", "just text\n", ""])
def test_top_level_must_be_a_mapping(tmp_path: Path, text: str) -> None:
    path = write(tmp_path, text)
    with pytest.raises(SceneError, match=r"bad_scene\.yaml: top level: must be a mapping"):
        load_scene(path)


def test_start_under_a_desk_top_between_its_legs_is_free(tmp_path: Path) -> None:
    # A 1.4 x 0.7 desk: its legs' faces stand 0.26 m from its axis, beyond the 0.22 m radius.
    scene = load_scene(write(tmp_path, mutated(_set("robot/start", [2.0, 3.0, 0.0]))))
    assert (scene.robot_start.x, scene.robot_start.y) == (2.0, 3.0)


def test_ints_are_read_as_floats_and_defaults_filled(tmp_path: Path) -> None:
    document = mutated(_set("walls", [{"start": [0, 0], "end": [12, 0]}]))
    document["robot"]["start"] = [1, 1]
    del document["objects"]
    scene = load_scene(write(tmp_path, document))
    assert scene.walls == (Wall((0.0, 0.0), (12.0, 0.0)),)
    assert isinstance(scene.walls[0].start[0], float)
    assert scene.objects == ()
    assert scene.robot_start == RobotStart(1.0, 1.0, 0.0)


def test_scene_error_pickles() -> None:
    err = SceneError("a.yaml", "objects[3]", "unknown category 'lamp'")
    again = pickle.loads(pickle.dumps(err))
    assert str(again) == "a.yaml: objects[3]: unknown category 'lamp'"


def test_an_integer_beyond_the_digit_limit_is_refused(tmp_path: Path) -> None:
    text = yaml.safe_dump(valid_document(), sort_keys=False).replace("thickness: 0.12",
                                                                     f"thickness: {'7' * 5000}")
    path = write(tmp_path, text)
    with pytest.raises(SceneError) as caught:
        load_scene(path)
    assert str(caught.value).startswith(f"{path}: document: invalid YAML value (")
    assert len(str(caught.value)) < 300


def test_a_huge_integer_in_a_list_is_quoted_short() -> None:
    document = mutated(_set("robot/start", [1.0, 1.0, 0.0, 7 ** 6000]))
    with pytest.raises(SceneError) as caught:
        scene_from_dict(document)
    assert caught.value.entry == "robot.start"
    assert "a list holding an integer too long to print" in str(caught.value)


def test_bounds_of_the_largest_extent_load() -> None:
    document = mutated(_set("bounds", [[-50.0, 0.0], [50.0, 100.0]]))
    assert scene_from_dict(document).size_m == (100.0, 100.0)


def test_check_scene_refuses_non_finite_numbers_of_a_scene_in_memory() -> None:
    scene = scene_from_dict(valid_document())
    bad_wall = dataclasses.replace(scene.walls[1], end=(6.0, math.inf))
    with pytest.raises(SceneError, match=r"^<scene>: walls\[1\]\.end\[1\]: must be a finite"):
        check_scene(dataclasses.replace(scene, walls=(scene.walls[0], bad_wall)))
    with pytest.raises(SceneError, match=r"^<scene>: robot\.start\[2\]: must be a finite"):
        check_scene(dataclasses.replace(scene, robot_start=RobotStart(1.0, 1.0, math.nan)))
    with pytest.raises(SceneError, match=r"^<scene>: bounds\[0\]\[0\]: must be a number"):
        check_scene(dataclasses.replace(scene, bounds=((None, 0.0), (12.0, 10.0))))


# ---- the robot's start clearance: the wall along y = 0 (thickness 0.1) has its face at y = 0.05


def start_at(y: float) -> Scene:
    return dataclasses.replace(scene_from_dict(valid_document()), robot_start=RobotStart(1.0, y))


def test_start_one_millimetre_from_a_wall_face_is_refused() -> None:
    with pytest.raises(SceneError) as caught:
        check_scene(start_at(0.05 + 0.22 + 0.001))
    assert caught.value.entry == "robot.start"
    assert f"comes within {START_CLEARANCE_M} m of walls[0] (gap 0.0010 m" in caught.value.rule


def test_start_five_centimetres_from_a_wall_face_is_accepted() -> None:
    check_scene(start_at(0.05 + 0.22 + 0.05))


def test_start_exactly_the_clearance_from_a_wall_face_is_accepted() -> None:
    check_scene(start_at(0.05 + 0.22 + START_CLEARANCE_M))
    with pytest.raises(SceneError, match=r"within 0\.01 m of walls"):
        check_scene(start_at(0.05 + 0.22 + START_CLEARANCE_M - 1e-4))


def test_a_larger_robot_refuses_a_start_the_default_robot_accepts() -> None:
    scene = start_at(0.05 + 0.22 + 0.05)  # a 5 cm gap for the default 0.22 m radius
    check_scene(scene)
    check_scene(scene, robot=RobotConfig(radius_m=0.25))  # a 2 cm gap
    with pytest.raises(SceneError) as caught:
        check_scene(scene, robot=RobotConfig(radius_m=0.265))  # a 5 mm gap
    assert str(caught.value).startswith("<scene>: robot.start: ")
    assert "radius 0.265 m" in str(caught.value)
    assert "within 0.01 m of walls[0]" in str(caught.value)
    with pytest.raises(SceneError, match=r"lies inside an obstacle: .* overlaps walls\[0\]"):
        check_scene(scene, robot=RobotConfig(radius_m=0.3))


def test_a_taller_robot_keeps_its_clearance_from_parts_the_default_robot_passes_under() -> None:
    # Under the desk top (0.75 m) between the legs: the top is above the default 0.18 m body.
    scene = scene_from_dict(mutated(_set("robot/start", [2.0, 3.0, 0.0])))
    check_scene(scene)
    with pytest.raises(SceneError, match=r"inside an obstacle: .* overlaps objects\[0\]"):
        check_scene(scene, robot=RobotConfig(body_height_m=1.0))


def test_check_scene_names_the_scene_file_by_default(tmp_path: Path) -> None:
    scene = load_scene(write(tmp_path, valid_document(), "office.yaml"))
    with pytest.raises(SceneError, match=r"office\.yaml: robot\.start: .*within 0\.01 m"):
        check_scene(scene, robot=RobotConfig(radius_m=0.945))


def test_check_scene_names_its_source() -> None:
    scene = scene_from_dict(valid_document())
    bad = Scene(scene.name, scene.bounds, scene.walls, scene.objects, RobotStart(2.7, 3.35))
    with pytest.raises(SceneError, match=r"^<generated>: robot\.start: "):
        check_scene(bad, "<generated>")


def test_save_then_load_gives_an_equal_scene(tmp_path: Path) -> None:
    scene = scene_from_dict(valid_document())
    path = save_scene(scene, tmp_path / "deep" / "office.yaml")
    again = load_scene(path)
    assert again == scene
    assert scene_from_dict(scene_to_dict(scene)) == scene
    text = path.read_text()
    assert "  - {category: office_desk, position: [2.0, 3.0]" in text  # one entry per line
    assert "thickness: 0.12" in text and text.count("thickness") == 1  # defaults left out


_coordinate = st.floats(min_value=5.0, max_value=10.0, allow_nan=False)
_wall = st.builds(
    Wall,
    start=st.tuples(_coordinate, st.floats(0.0, 10.0)),
    end=st.tuples(st.floats(5.0, 10.0), st.floats(0.0, 10.0)),
    thickness_m=st.floats(0.01, 0.3),
    height_m=st.floats(0.5, 3.0),
)
_object = st.builds(
    SceneObject,
    category=st.sampled_from(CATEGORIES),
    position=st.tuples(_coordinate, st.floats(0.0, 10.0)),
    size=st.tuples(st.floats(0.05, 2.0), st.floats(0.05, 2.0), st.floats(0.05, 2.0)),
    yaw=st.floats(-math.pi, math.pi),
)


_scene_name = st.text(min_size=1, max_size=12).filter(lambda s: s.strip() and s.isprintable())


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(walls=st.lists(_wall, max_size=5), objects=st.lists(_object, max_size=6),
       yaw=st.floats(-math.pi, math.pi), name=_scene_name)
def test_round_trip_property(tmp_path: Path, walls: list[Wall], objects: list[SceneObject],
                             yaw: float, name: str) -> None:
    # Everything stands in the right half (x >= 5 m, at most 1.42 m from its centre); the robot
    # starts at x = 1 m, clear of all of it.
    walls = [w for w in walls if w.start != w.end]
    scene = Scene(name, ((0.0, 0.0), (10.0, 10.0)), tuple(walls), tuple(objects),
                  RobotStart(1.0, 1.0, yaw))
    assert load_scene(save_scene(scene, tmp_path / "round_trip.yaml")) == scene


def test_name_with_a_line_break_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "nel.yaml"
    path.write_text('format: rasls-scene/1\nname: "a\\x85b"\nbounds: [[0, 0], [4, 3]]\n'
                    "robot: {start: [1, 1, 0]}\n")
    with pytest.raises(SceneError, match=r"nel.yaml: name: must hold printable characters"):
        load_scene(path)
