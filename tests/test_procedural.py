"""Procedural training offices: layouts, the per-episode source, test seeds and configuration."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml
from hypothesis import example, given, settings
from hypothesis import strategies as st

import rasls
from rasls.config import ConfigError, WorldConfig
from rasls.env.waypoint_env import RASLSEnv
from rasls.scene.embedded import load_embedded
from rasls.scene.model import Scene
from rasls.scene.procedural import (
    LAYOUT_NAMES,
    LAYOUTS,
    MAX_OFFICE_SIDE_M,
    MIN_OFFICE_SIDE_M,
    SEED_DOMAINS,
    TEST_ENTROPY,
    TEST_OFFICES,
    TEST_SEEDS,
    ProceduralConfig,
    ProceduralScenes,
    generate_test_offices,
    layout_office,
    office_seed,
)
from rasls.scene.raster import (
    footprint_occupancy,
    rasterize_scene,
    robot_reachable,
    swept_area,
)
from rasls.scene.source import SceneList, SceneSource
from rasls.scene.validation import check_scene
from rasls.structured import build
from rasls.training.config import EnvSection, settings_from

CONFIG_DIR = Path(__file__).resolve().parents[1] / "configs"
SIZES = {"smallest": (MIN_OFFICE_SIDE_M, MIN_OFFICE_SIDE_M),
         "largest": (MAX_OFFICE_SIDE_M, MAX_OFFICE_SIDE_M)}


def geometry(scene: Scene) -> tuple:
    """A scene without its name: what makes two offices the same office."""
    return (scene.bounds, scene.walls, scene.objects, scene.robot_start)


@cache
def held_out_offices() -> tuple[Scene, ...]:
    return tuple(generate_test_offices())


def assert_connected(scene: Scene, layout: str) -> None:
    """The robot sweeps the open floor the lidar reaches from the start (the floor outside the
    furniture's footprints: the lidar sees under a table, the robot does not drive there, as
    the generator's own check says); nothing inside the building is closed off (only the notch
    outside an L- or U-shaped floor)."""
    raster = rasterize_scene(scene)
    centres = robot_reachable(raster)
    assert centres[raster.start_cell]
    cfg = LAYOUTS[layout].generator
    open_floor = raster.reachable_free & ~footprint_occupancy(scene, raster.grid)
    swept = swept_area(centres, raster.grid, raster.robot_radius_m) & open_floor
    assert np.count_nonzero(swept) >= cfg.min_swept_fraction * np.count_nonzero(open_floor)
    closed_off = raster.free & ~raster.reachable_free
    count, _labels, stats, _ = cv2.connectedComponentsWithStats(closed_off.astype(np.uint8), 8)
    h, w = closed_off.shape
    for k in range(1, count):
        x, y, bw, bh, cells = stats[k]
        if cells * raster.grid.cell_area_m2 <= cfg.max_island_area_m2:
            continue
        assert layout == "l_u_floor", f"{scene.name}: a closed-off area of {cells} cells"
        assert x == 0 or y == 0 or x + bw == w or y + bh == h, "the notch lies on the outside"


@pytest.mark.parametrize("size", list(SIZES))
@pytest.mark.parametrize("layout", LAYOUT_NAMES)
@settings(max_examples=2, deadline=None)
@given(index=st.integers(min_value=0, max_value=2**20))
@example(index=38906)  # a 6 m L floor whose breakfast table and chairs cover 12% of the floor
def test_every_layout_gives_valid_connected_offices(layout: str, size: str, index: int) -> None:
    sides = SIZES[size]
    scene = layout_office(office_seed("procedural", index, 0), layout, sides, (0.0, 1.0), "x")
    check_scene(scene, scene.name)
    assert scene.bounds[0] == (0.0, 0.0)
    assert scene.size_m == sides  # within the configured range, even for the small crowded layout
    assert_connected(scene, layout)


def test_layouts_keep_the_layout_habits() -> None:
    categories = {o.category for layout in LAYOUT_NAMES for i in range(2)
                  for o in layout_office(office_seed("procedural", 7, i), layout, (9.0, 12.0),
                                         (0.5, 0.5), "x").objects}
    assert {"office_desk", "office_chair", "breakfast_table", "breakfast_chair", "sofa",
            "coffee_table"} <= categories


def test_density_furnishes_more() -> None:
    counts = {d: sum(len(layout_office(office_seed("procedural", i, 0), "grid", (12.0, 12.0),
                                       (d, d), "x").objects) for i in range(3))
              for d in (0.0, 1.0)}
    assert counts[1.0] > counts[0.0]


def test_open_plan_has_free_standing_screens_and_ring_a_loop() -> None:
    cfg = LAYOUTS["open_plan"].generator
    screens = [w for i in range(3) for w in layout_office(
        office_seed("procedural", i, 0), "open_plan", (14.0, 14.0), (0.3, 0.3), "x").walls
        if w.height_m == cfg.screen_height_m]
    assert screens
    ring = layout_office(office_seed("procedural", 0, 0), "ring", (12.0, 12.0), (0.3, 0.3), "x")
    raster = rasterize_scene(ring)
    # A loop: the reachable floor has a hole (the island block) that is not the outside.
    free = robot_reachable(raster).astype(np.uint8)
    _contours, hierarchy = cv2.findContours(free, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_SIMPLE)
    assert hierarchy is not None and (hierarchy[0][:, 3] >= 0).any()


# --------------------------------------------------------------------------------------------------
# The source


def test_the_same_seed_gives_the_same_offices_and_other_seeds_others() -> None:
    source = ProceduralScenes()
    first = [geometry(source.scene_for_episode(e, 5)) for e in range(3)]
    assert first == [geometry(ProceduralScenes().scene_for_episode(e, 5)) for e in range(3)]
    assert len(set(first)) == 3
    assert not set(first) & {geometry(source.scene_for_episode(e, 6)) for e in range(3)}


def test_the_environment_draws_a_new_office_every_episode() -> None:
    config = ProceduralConfig(layouts=("crowded", "hallway"), size_m=(6.0, 7.0))
    world = WorldConfig()
    env = RASLSEnv(ProceduralScenes(config), world)
    assert isinstance(env.scene_source, SceneSource)
    env.set_seed(3)
    names = []
    for _ in range(3):
        env.reset()
        names.append(env.scene.name)
        assert env.sim is not None and env.sim.scene is env.scene
    assert len(set(names)) == 3
    env.set_seed(3)
    env.reset()
    assert env.scene.name == names[0]
    env.close()


def test_make_env_seed_draws_the_same_offices_and_first_observations() -> None:
    def first(seed: int) -> tuple[tuple, dict[str, np.ndarray]]:
        env = rasls.make_env("procedural", seed=seed, chain={"semantics": False},
                             procedural={"layouts": ["crowded"], "size_m": [6.0, 6.5]})
        try:
            td = env.reset()
            return geometry(env.base_env.scene), {k: td[k].numpy() for k in ("belief", "pose")}
        finally:
            env.close()

    (office_a, obs_a), (office_b, obs_b), (office_c, _) = first(5), first(5), first(6)
    assert office_a == office_b and office_a != office_c
    for key, value in obs_a.items():
        np.testing.assert_array_equal(value, obs_b[key], err_msg=key)


def test_make_env_takes_procedural_with_its_config() -> None:
    env = rasls.make_env("procedural", chain={"semantics": False},
                         procedural={"layouts": ["crowded"], "size_m": [6.0, 6.5]})
    env.set_seed(0)
    env.reset()
    assert env.base_env.scene.name.startswith("procedural_crowded_0_0")
    with pytest.raises(ConfigError, match=r"procedural\.density"):
        rasls.make_env("procedural", procedural={"density": [0.0, 2.0]})
    with pytest.raises(ConfigError, match=r"procedural\.size_m"):
        rasls.make_env("procedural", mapping={"map_size_m": [10.0, 10.0]})
    env.close()


def test_resolve_scenes_knows_procedural_and_test_in_both_places() -> None:
    from rasls.env.gym import resolve_scenes as old_place
    from rasls.scene.resolve import resolve_scenes

    assert old_place is resolve_scenes
    assert isinstance(resolve_scenes("procedural"), ProceduralScenes)
    with pytest.raises(ValueError, match="procedural"):
        resolve_scenes(["val", "procedural"])
    with pytest.raises(TypeError, match="endless"):
        list(resolve_scenes("procedural"))
    assert isinstance(SceneList(load_embedded("val"), 2), SceneSource)


# --------------------------------------------------------------------------------------------------
# Test offices


def test_test_offices_cover_every_layout_and_are_valid() -> None:
    scenes = held_out_offices()
    assert len(scenes) == TEST_OFFICES == len(TEST_SEEDS)
    assert {s.name.split("_", 2)[2] for s in scenes} == set(LAYOUT_NAMES)
    for scene in scenes:
        check_scene(scene, scene.name)
    assert len({geometry(s) for s in scenes}) == TEST_OFFICES
    sides = [side for s in scenes for side in s.size_m]
    assert min(sides) < 9.0 and max(sides) > 13.0


def test_training_never_draws_a_test_office() -> None:
    # Structurally: another spawn-key domain, whatever the environment's seed (even the test
    # entropy itself, where only the domain differs).
    assert SEED_DOMAINS["procedural"] != SEED_DOMAINS["test"]
    test_states = {tuple(s.generate_state(4)) for s in TEST_SEEDS}
    for seed in (*range(40), TEST_ENTROPY):
        for episode in range(TEST_OFFICES):
            office = office_seed("procedural", seed, episode)
            assert office.spawn_key[0] == SEED_DOMAINS["procedural"]
            assert tuple(office.generate_state(4)) not in test_states
    # And in fact: the offices the stream draws are none of the test or validation offices.
    held_out = {geometry(s) for s in (*held_out_offices(), *load_embedded("val"))}
    source = ProceduralScenes()
    drawn = {geometry(source.scene_for_episode(e, seed)) for seed in (0, TEST_ENTROPY)
             for e in range(4)}
    assert not drawn & held_out


def test_resolve_scenes_gives_the_test_offices() -> None:
    from rasls.scene.resolve import resolve_scenes

    assert [s.name for s in resolve_scenes("test")] == [s.name for s in held_out_offices()]


# --------------------------------------------------------------------------------------------------
# Configuration


@pytest.mark.parametrize(("key", "value", "words"), [
    ("layouts", ["grid", "maze"], "known: grid, l_corridor"),
    ("layouts", [], "layout names"),
    ("layouts", "grid", "must be a list of strings (Layout names"),
    ("size_m", [4.0, 10.0], "[6, 16]"),
    ("size_m", [6.0, 20.0], "[6, 16]"),
    ("size_m", [12.0, 8.0], "low end"),
    ("density", [-0.1, 0.5], "[0, 1]"),
    ("density", [0.5, 1.5], "[0, 1]"),
    ("density", "dense", "must be a list of 2 numbers"),
])
def test_bad_procedural_config_is_refused_naming_the_key(key: str, value: object,
                                                         words: str) -> None:
    with pytest.raises(ConfigError, match=rf"env\.procedural\.{key}") as err:
        settings_from({"env": {"procedural": {key: value}}})
    assert words in str(err.value)
    with pytest.raises(ConfigError, match=rf"ProceduralConfig\.{key}"):
        ProceduralConfig(**{key: value})


def test_unknown_procedural_key_and_a_small_map_are_refused() -> None:
    with pytest.raises(ConfigError, match=r"env\.procedural\.colour: unknown key; known keys "
                       r"here: density, layouts, size_m"):
        settings_from({"env": {"procedural": {"colour": 1}}})
    with pytest.raises(ConfigError, match=r"^env\.procedural\.size_m = .*map_size_m"):
        settings_from({"env": {"world": {"mapping": {"map_size_m": [12.0, 12.0]}}}})


def test_procedural_is_the_default_training_source() -> None:
    env_yaml = yaml.safe_load((CONFIG_DIR / "env" / "office.yaml").read_text())
    assert env_yaml["train_scenes"] == "procedural" == EnvSection().train_scenes
    section = build(EnvSection, env_yaml)
    assert section.procedural == ProceduralConfig()
