"""The corridor maps of ``scenes=maps``: drawn from a seed, shipped as ``map_server`` files, each
with a loop, explorable everywhere, and evaluated end to end."""

from __future__ import annotations

import csv
import zipfile
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from rasls.config import RobotConfig, WorldConfig
from rasls.env.simulation import map_grid_for
from rasls.scene import embedded
from rasls.scene.corridor_maps import (
    CORRIDOR_LAYOUT_NAMES,
    CORRIDOR_WIDTH_M,
    DOOR_WIDTH_M,
    FREE_THRESH,
    MAP_RESOLUTION_M,
    OCCUPIED_THRESH,
    WALL_THICKNESS_M,
    corridor_map,
    occupancy_pixels,
)
from rasls.scene.embedded import MAPS, embedded_map_paths, load_embedded_maps
from rasls.scene.formats import load_scene
from rasls.scene.occupancy_image import (
    OCCUPIED_CELL,
    UNKNOWN_CELL,
    OccupancyImageOptions,
    occupancy_from_pixels,
)
from rasls.scene.resolve import SCENE_SET_NAMES, resolve_scenes
from rasls.scenes import EXIT_OK
from rasls.scenes import main as scenes_main

MAP_PATHS = embedded_map_paths()
MAX_WALL_BODIES = 100
"""A map's walls stay few: the loader merges occupied cells into rectangles."""
OTHER_SEEDS = range(1, 9)


def _cells(path: Path) -> np.ndarray:
    """The cells of the shipped map ``path`` as its YAML file's thresholds classify them."""
    data = yaml.safe_load(path.read_text())
    options = OccupancyImageOptions(occupied_thresh=data["occupied_thresh"],
                                    free_thresh=data["free_thresh"])
    pixels = cv2.imread(str(path.parent / data["image"]), cv2.IMREAD_UNCHANGED)
    return occupancy_from_pixels(pixels, options)


def _islands(occupied: np.ndarray) -> int:
    """The occupied components that do not touch the map's border: blocks with free space all
    around them, each the centre of a loop."""
    count, labels = cv2.connectedComponents(occupied.astype(np.uint8), connectivity=8)
    border = set(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]).tolist())
    return len(set(range(1, count)) - border)


def _reachable(free: np.ndarray, resolution_m: float) -> np.ndarray:
    """The cells where the robot's disc fits, in the largest 8-connected region of them."""
    radius = round(RobotConfig().radius_m / resolution_m)
    disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))
    fits = cv2.erode(free.astype(np.uint8), disc, borderValue=0)
    count, labels = cv2.connectedComponents(fits, connectivity=8)
    assert count >= 2, "the robot fits nowhere"
    largest = 1 + int(np.argmax(np.bincount(labels.ravel())[1:]))
    return labels == largest


def test_scenes_maps_gives_the_six_layouts_fitting_the_belief_map() -> None:
    assert MAPS in SCENE_SET_NAMES
    scenes = resolve_scenes(MAPS)
    assert sorted(s.name for s in scenes) == sorted(CORRIDOR_LAYOUT_NAMES)
    assert len(scenes) == 6
    for scene in scenes:
        assert scene.objects == ()
        width, height = scene.size_m
        assert width <= 16.0 and height <= 12.0
        map_grid_for(scene, WorldConfig())  # refuses a scene larger than the belief map
        assert 0 < len(scene.walls) < MAX_WALL_BODIES


def test_regenerated_maps_equal_the_shipped_files(tmp_path: Path) -> None:
    assert scenes_main(["maps", f"out={tmp_path}"]) == EXIT_OK
    shipped = MAP_PATHS[0].parent
    names = sorted(p.name for p in shipped.iterdir() if p.suffix in (".yaml", ".png"))
    assert sorted(p.name for p in tmp_path.iterdir()) == names
    assert len(names) == 12
    for name in names:
        if name.endswith(".yaml"):
            assert (tmp_path / name).read_bytes() == (shipped / name).read_bytes(), name
        else:  # pixels, not bytes: another zlib may compress the same image differently
            written = cv2.imread(str(tmp_path / name), cv2.IMREAD_UNCHANGED)
            expected = cv2.imread(str(shipped / name), cv2.IMREAD_UNCHANGED)
            assert written.dtype == expected.dtype == np.uint8, name
            np.testing.assert_array_equal(written, expected, err_msg=name)


@pytest.mark.parametrize("path", MAP_PATHS, ids=lambda p: p.stem)
def test_each_map_is_a_trinary_map_server_map_with_a_loop(path: Path) -> None:
    data = yaml.safe_load(path.read_text())
    assert data["image"] == f"{path.stem}.png"
    assert (data["resolution"], data["occupied_thresh"], data["free_thresh"], data["mode"]) \
        == (MAP_RESOLUTION_M, OCCUPIED_THRESH, FREE_THRESH, "trinary")
    cells = _cells(path)
    assert not (cells == UNKNOWN_CELL).any()
    occupied = cells == OCCUPIED_CELL
    assert occupied[[0, -1], :].all() and occupied[:, [0, -1]].all()  # closed by an outer wall
    assert _islands(occupied) >= 1
    scene = load_scene(path)
    start = scene.robot_start
    row = cells.shape[0] - 1 - int(start.y / MAP_RESOLUTION_M)
    assert _reachable(~occupied, MAP_RESOLUTION_M)[row, int(start.x / MAP_RESOLUTION_M)]


@pytest.mark.parametrize("path", MAP_PATHS, ids=lambda p: p.stem)
def test_each_map_validates_without_warnings(path: Path, capsys: pytest.CaptureFixture) -> None:
    assert scenes_main(["validate", f"scene={path}"]) == EXIT_OK
    captured = capsys.readouterr()
    assert captured.out.startswith(f"OK {path}: {path.stem}, ")
    assert captured.err == ""


@pytest.mark.parametrize("layout", CORRIDOR_LAYOUT_NAMES)
def test_every_seed_draws_a_loop_with_every_room_reachable(layout: str) -> None:
    for seed in OTHER_SEEDS:
        plan = corridor_map(layout, seed)
        assert WALL_THICKNESS_M[0] <= plan.wall_m <= WALL_THICKNESS_M[1]
        assert len(plan.doors) == len(plan.rooms) >= 1
        for door in plan.doors:
            width = max(door.width, door.height)
            assert DOOR_WIDTH_M[0] - 1e-9 <= width <= DOOR_WIDTH_M[1] + 1e-9
            assert min(door.width, door.height) == pytest.approx(plan.wall_m)
        assert min(min(c.width, c.height) for c in plan.corridors) >= 1.0 - 1e-9
        assert max(min(c.width, c.height) for c in plan.corridors) <= CORRIDOR_WIDTH_M[1] + 1e-9
        free = occupancy_pixels(plan) != 0
        assert _islands(~free) >= 1, (layout, seed)
        reachable = _reachable(free, MAP_RESOLUTION_M)
        rows = free.shape[0]
        for room in plan.rooms:  # the robot can drive into every room
            r0, r1 = (rows - round(v / MAP_RESOLUTION_M) for v in (room.y1, room.y0))
            c0, c1 = (round(v / MAP_RESOLUTION_M) for v in (room.x0, room.x1))
            assert reachable[r0:r1, c0:c1].any(), (layout, seed, room)


def test_a_seed_fixes_the_map() -> None:
    assert corridor_map("ladder", 3) == corridor_map("ladder", 3)
    assert corridor_map("ladder", 3) != corridor_map("ladder", 4)
    plans = [corridor_map(layout, 0) for layout in CORRIDOR_LAYOUT_NAMES]
    widths = {(p.wall_m, min(p.corridors[0].width, p.corridors[0].height)) for p in plans}
    assert len(widths) > 1  # the layouts draw from seeds of their own


def test_bad_layout_and_resolution_are_refused() -> None:
    with pytest.raises(ValueError, match="unknown corridor layout 'maze'; known layouts: ring_"):
        corridor_map("maze")
    with pytest.raises(ValueError, match=r"resolution_m = 0.04: must divide the layout step"):
        occupancy_pixels(corridor_map("ring_rooms"), 0.04)


def test_maps_load_from_an_installation_without_plain_files(tmp_path: Path,
                                                            monkeypatch: pytest.MonkeyPatch
                                                            ) -> None:
    archive = tmp_path / "maps.zip"
    with zipfile.ZipFile(archive, "w") as zipped:
        for path in MAP_PATHS[0].parent.iterdir():
            zipped.write(path, f"maps/{path.name}")
    plain = load_embedded_maps()
    monkeypatch.setattr(embedded, "_data_folder", lambda name: zipfile.Path(archive, f"{name}/"))
    zipped_scenes = load_embedded_maps()
    assert [s.name for s in zipped_scenes] == [s.name for s in plain]
    assert zipped_scenes == plain
    assert all(s.source is None for s in zipped_scenes)  # read from the archive, not the files
    with pytest.raises(RuntimeError, match="use load_embedded_maps"):
        embedded_map_paths()


def test_frontier_evaluation_runs_on_a_map(tmp_path: Path) -> None:
    from rasls.evaluate import main as evaluate_main

    path = next(p for p in MAP_PATHS if p.stem == "narrow_loop")
    out = tmp_path / "eval"
    assert evaluate_main([f"scenes={path}", "methods=[frontier]",
                          "world.episode.max_decision_steps=2", "world.slam.backend=oracle",
                          "animations=false", f"out={out}"]) == 0
    (row,) = csv.DictReader((out / "episodes.csv").open())
    assert row["scene"] == "narrow_loop" and float(row["final_coverage"]) > 0.0
