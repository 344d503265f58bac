"""The procedural office generator and the embedded scene sets."""

from __future__ import annotations

import dataclasses
import math
from functools import cache

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rasls.scene.embedded
from rasls.config import ConfigError
from rasls.scene import Scene, SceneObject
from rasls.scene.embedded import (
    EMBEDDED_SETS,
    SPLITS,
    embedded_scene_paths,
    generate_embedded,
    load_embedded,
)
from rasls.scene.generator import (
    GENERATOR_PRESETS,
    OfficeGeneratorConfig,
    generate_office,
    generator_preset,
)
from rasls.scene.loader import scene_from_dict, scene_to_dict
from rasls.scene.raster import rasterize_scene, robot_reachable, swept_area
from rasls.scene.shapes import object_footprint, wall_box
from rasls.scene.validation import check_scene

TRAIN = GENERATOR_PRESETS["train"]
VAL = GENERATOR_PRESETS["val"]
SEEDS = range(16)


@cache
def office(seed: int, style: str = "train") -> Scene:
    return generate_office(seed, GENERATOR_PRESETS[style])


def aabb(corners: np.ndarray) -> tuple[float, float, float, float]:
    return (*corners.min(axis=0), *corners.max(axis=0))


def overlap_m(a: tuple[float, ...], b: tuple[float, ...]) -> float:
    """The smaller side of the intersection of two boxes (x0, y0, x1, y1); <= 0 when apart."""
    return min(min(a[2], b[2]) - max(a[0], b[0]), min(a[3], b[3]) - max(a[1], b[1]))


def distance_to_box(point: np.ndarray, box: tuple[float, ...]) -> float:
    dx = max(box[0] - point[0], 0.0, point[0] - box[2])
    dy = max(box[1] - point[1], 0.0, point[1] - box[3])
    return math.hypot(dx, dy)


def heading(obj: SceneObject) -> np.ndarray:
    return np.array([math.cos(obj.yaw), math.sin(obj.yaw)])


def of(scene: Scene, category: str) -> list[SceneObject]:
    return [o for o in scene.objects if o.category == category]


def assert_connected(scene: Scene) -> None:
    """The robot reaches (sweeps) most of the free floor that the lidar can reach from the start."""
    raster = rasterize_scene(scene)
    centres = robot_reachable(raster)
    assert centres[raster.start_cell]
    swept = swept_area(centres, raster.grid, raster.robot_radius_m) & raster.reachable_free
    assert np.count_nonzero(swept) >= TRAIN.min_swept_fraction * raster.reachable_free_count
    # Every free cell inside the outer walls is reachable: nothing is closed off.
    assert raster.reachable_free_count >= 0.99 * np.count_nonzero(raster.free)


@pytest.mark.parametrize("seed", SEEDS)
def test_training_offices_are_valid_and_connected(seed: int) -> None:
    scene = office(seed)
    check_scene(scene)
    assert scene_from_dict(scene_to_dict(scene)) == scene
    width, height = scene.size_m
    assert TRAIN.side_m[0] <= width <= TRAIN.side_m[1]
    assert TRAIN.side_m[0] <= height <= TRAIN.side_m[1]
    assert_connected(scene)


def test_same_seed_same_scene_and_seeds_differ() -> None:
    assert generate_office(7) == generate_office(7, OfficeGeneratorConfig())
    assert generate_office(7) == office(7)
    assert len({scene_to_dict(office(s))["walls"].__repr__() for s in SEEDS}) == len(SEEDS)
    assert office(1) != office(2)


@pytest.mark.parametrize("seed", SEEDS)
def test_layout_habits(seed: int) -> None:
    scene = office(seed)
    chairs = of(scene, "office_chair")
    for desk in of(scene, "office_desk"):
        box = aabb(object_footprint(desk))
        near = [c for c in chairs if distance_to_box(np.array(c.position), box) <= 1.0]
        assert near, f"desk at {desk.position} has no chair"
        # A chair faces its desk: its heading (+x, away from its back) points at the desk.
        assert any(heading(c) @ (np.array(desk.position) - c.position) > 0 for c in near)
    for table in of(scene, "breakfast_table"):
        box = aabb(object_footprint(table))
        seats = [c for c in of(scene, "breakfast_chair")
                 if distance_to_box(np.array(c.position), box) <= 0.6]
        assert 2 <= len(seats) <= 4
        assert all(heading(c) @ (np.array(table.position) - c.position) > 0 for c in seats)
    for sofa in of(scene, "sofa"):
        front = np.array([-math.sin(sofa.yaw), math.cos(sofa.yaw)])  # the sofa's local +y
        side = np.array([front[1], -front[0]])
        facing = [t for t in of(scene, "coffee_table")
                  if 0 < front @ (np.array(t.position) - sofa.position) <= 2.0
                  and abs(side @ (np.array(t.position) - sofa.position)) < 0.3]
        assert facing, f"sofa at {sofa.position} faces no coffee table"
        ahead = front @ (np.array(facing[0].position) - sofa.position)
        gap = ahead - sofa.size[1] / 2 - facing[0].size[1] / 2
        assert TRAIN.coffee_table_gap_m[0] - 1e-6 <= gap <= TRAIN.coffee_table_gap_m[1] + 1e-6


@pytest.mark.parametrize("seed", SEEDS)
def test_furniture_overlaps_neither_walls_nor_other_furniture(seed: int) -> None:
    scene = office(seed)
    boxes = [aabb(object_footprint(o)) for o in scene.objects]
    walls = [aabb(wall_box(w).footprint()) for w in scene.walls]
    tolerance = 1e-6
    for i, box in enumerate(boxes):
        assert all(overlap_m(box, wall) <= tolerance for wall in walls)
        assert all(overlap_m(box, other) <= tolerance for other in boxes[i + 1:])


def test_sizes_are_realistic() -> None:
    ranges = {
        "office_desk": (TRAIN.desk_length_m, TRAIN.desk_width_m),
        "sofa": (TRAIN.sofa_length_m, TRAIN.sofa_width_m),
        "coffee_table": (TRAIN.coffee_table_length_m, TRAIN.coffee_table_width_m),
        "obstacle": (TRAIN.obstacle_length_m, TRAIN.obstacle_width_m),
    }
    for scene in (office(s) for s in SEEDS):
        for obj in scene.objects:
            if obj.category in ranges:
                for value, (lo, hi) in zip(obj.size[:2], ranges[obj.category], strict=True):
                    assert lo - 1e-9 <= value <= hi + 1e-9
            if obj.category == "office_chair":
                assert obj.size == TRAIN.office_chair_size_m
            if obj.category == "breakfast_table":
                assert 0.8 <= obj.size[0] <= 1.2 and obj.size[2] == 0.75


def test_every_office_has_each_layout_habit() -> None:
    for seed in SEEDS:
        categories = {o.category for o in office(seed).objects}
        assert {"office_desk", "office_chair", "obstacle"} <= categories


def test_validation_style_walls_differ() -> None:
    val = [generate_office(s, VAL) for s in range(4)]
    train_walls = {scene_to_dict(office(s))["walls"].__repr__() for s in SEEDS}
    for scene in val:
        assert scene_to_dict(scene)["walls"].__repr__() not in train_walls
        width, height = scene.size_m
        assert VAL.side_m[0] <= min(width, height) <= max(width, height) <= VAL.side_m[1]
        assert_connected(scene)


@settings(max_examples=8, deadline=None)
@given(seed=st.integers(min_value=0, max_value=2**31 - 1), style=st.sampled_from(["train", "val"]))
def test_any_seed_gives_a_valid_connected_office(seed: int, style: str) -> None:
    scene = generate_office(seed, generator_preset(style))
    check_scene(scene)
    assert_connected(scene)


@pytest.mark.parametrize(("field", "value", "words"), [
    ("wall_style", "spiral", "must be one of grid, l_corridor"),
    ("doorway_width_m", 0.5, "robot diameter"),
    ("group_clearance_m", 0.4, "robot diameter"),
    ("side_m", (5.0, 6.0), "must fit two rooms"),
    ("desk_length_m", (1.6, 1.2), "low <= high"),
    ("corridor_probability", 1.5, "[0, 1]"),
    ("placement_attempts", 0, "integer >= 1"),
    ("breakfast_chairs", (2, 6), "1 to 4 chairs"),
    ("obstacles_per_room", (0.5, 2.0), "integers"),
    ("office_chair_size_m", (0.5, 0.5), "three positive numbers"),
    ("partition_thickness_m", -0.1, "positive number"),
    ("room_function_weights", (0.0, 0.0, 0.0), "not all zero"),
])
def test_bad_generator_config_is_refused(field: str, value: object, words: str) -> None:
    with pytest.raises(ConfigError, match=rf"OfficeGeneratorConfig\.{field}") as caught:
        dataclasses.replace(TRAIN, **{field: value})
    assert words in str(caught.value)


def test_unknown_style_is_refused() -> None:
    with pytest.raises(ConfigError, match="unknown scene style 'test'"):
        generator_preset("test")


# ---- the embedded sets


def test_embedded_sets_have_16_train_and_4_val_scenes() -> None:
    train, val = embedded_scene_paths("train"), embedded_scene_paths("val")
    assert [p.name for p in train] == [f"office_train_{i:02d}.yaml" for i in range(16)]
    assert [p.name for p in val] == [f"office_val_{i:02d}.yaml" for i in range(4)]
    assert [s.name for s in load_embedded("val")] == [p.stem for p in val]


def test_embedded_sets_are_what_the_generator_writes() -> None:
    assert SPLITS == ("train", "val")
    for split, (count, seed) in EMBEDDED_SETS.items():
        assert len(embedded_scene_paths(split)) == count
        assert load_embedded(split) == generate_embedded(split)
        assert generate_embedded(split)[0] == generate_office(
            seed, GENERATOR_PRESETS[split], f"office_{split}_00")


def test_the_documented_commands_write_the_embedded_sets() -> None:
    for split, (count, seed) in EMBEDDED_SETS.items():
        command = (f"python -m rasls.scenes generate out=rasls/scene/data/{split} n={count} "
                   f"seed={seed} style={split}")
        assert command in (rasls.scene.embedded.__doc__ or ""), command


def test_embedded_val_walls_differ_from_train_walls() -> None:
    train_walls = {s.walls for s in load_embedded("train")}
    val = load_embedded("val")
    assert all(s.walls not in train_walls for s in val)
    assert min(min(s.size_m) for s in val) <= 10.0
    assert max(max(s.size_m) for s in load_embedded("train")) <= 14.0


def test_unknown_split_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown scene split 'test'"):
        embedded_scene_paths("test")
    with pytest.raises(ValueError, match="known splits: train, val"):
        load_embedded("validation")


def test_new_wall_styles_and_screens_are_checked() -> None:
    with pytest.raises(ConfigError, match="screen_gap_m"):
        OfficeGeneratorConfig(screen_gap_m=0.3)
    with pytest.raises(ConfigError, match="a room and the ring corridor"):
        OfficeGeneratorConfig(wall_style="ring", side_m=(4.0, 8.0))
    with pytest.raises(ConfigError, match="wall_style"):
        OfficeGeneratorConfig(wall_style="maze")
