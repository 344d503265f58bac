"""The ground-truth raster on hand-built scenes whose cells can be counted by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rasls.mapping.cells import FREE, OCCUPIED
from rasls.mapping.grid import GridGeometry
from rasls.mapping.kernels import disc_kernel
from rasls.navigation import inflate
from rasls.scene import SEMANTIC_CLASSES, RobotStart, Scene, SceneObject, Wall
from rasls.scene.raster import (
    GroundTruthRaster,
    configuration_space,
    fill_polygons,
    rasterize_scene,
    robot_reachable,
    swept_area,
)
from rasls.scene.shapes import object_boxes

RES = 0.05
WALL_T = 0.1
ROOM = ((0.0, 0.0), (4.0, 3.0))
DESK = SceneObject("office_desk", (2.0, 1.5), (1.4, 0.7, 0.75))


def room_walls(x1: float = 4.0, y1: float = 3.0) -> tuple[Wall, ...]:
    corners = [(0.0, 0.0), (x1, 0.0), (x1, y1), (0.0, y1)]
    return tuple(Wall(a, b, WALL_T) for a, b in zip(corners, corners[1:] + corners[:1],
                                                    strict=True))


def desk_room(*extra_walls: Wall) -> Scene:
    """A 4 x 3 m room walled on its bounds, one 1.4 x 0.7 m desk in the middle."""
    return Scene("desk_room", ROOM, (*room_walls(), *extra_walls), (DESK,),
                 RobotStart(0.5, 0.5, 0.0))


@pytest.fixture(scope="module")
def raster() -> GroundTruthRaster:
    return rasterize_scene(desk_room(), resolution_m=RES)


def cell(raster: GroundTruthRaster, x: float, y: float) -> tuple[int, int]:
    row, col = raster.grid.world_to_cell(np.array([x, y]))
    return int(row), int(col)


def test_grid_and_dtypes(raster: GroundTruthRaster) -> None:
    assert raster.grid == GridGeometry.from_bounds(ROOM, RES)
    assert raster.occupancy.shape == raster.class_layer.shape == (60, 80)
    assert raster.occupancy.dtype == np.uint8 and raster.class_layer.dtype == np.uint8
    assert set(np.unique(raster.occupancy).tolist()) == {FREE, OCCUPIED}
    assert raster.footprint_occupancy.dtype == bool and raster.reachable_free.dtype == bool
    assert raster.start_cell == (10, 10)


def test_walls_take_one_cell_row_inside_the_bounds(raster: GroundTruthRaster) -> None:
    occupied = raster.occupancy == OCCUPIED
    # Walls 0.1 m thick centred on the bounds reach 0.05 m (one cell) inside them.
    assert occupied[0, :].all() and occupied[-1, :].all()
    assert occupied[:, 0].all() and occupied[:, -1].all()
    assert not occupied[1, 1:-1].any() and not occupied[1:-1, 1].any()


def test_desk_legs_are_occupied_and_the_floor_under_the_top_is_free(
        raster: GroundTruthRaster) -> None:
    legs = object_boxes(DESK)[1:]
    for leg in legs:
        assert raster.occupancy[cell(raster, *leg.center[:2])] == OCCUPIED
    # Between the legs, under the top (0.71-0.75 m, above the 0.2 m lidar): free floor.
    assert raster.occupancy[cell(raster, 2.0, 1.5)] == FREE
    r0, c0 = cell(raster, 1.42, 1.27)  # just inside the legs' inner faces (1.39 m, 1.24 m)
    r1, c1 = cell(raster, 2.58, 1.73)
    assert (raster.occupancy[r0:r1 + 1, c0:c1 + 1] == FREE).all()
    # Inside the desk's footprint only its four legs are occupied: at most 2 x 2 cells each.
    inside = raster.class_mask(SEMANTIC_CLASSES.index("office_desk"))
    leg_cells = np.count_nonzero(inside & (raster.occupancy == OCCUPIED))
    assert 4 <= leg_cells <= 16


def test_the_top_is_occupied_when_sliced_at_its_height() -> None:
    high = rasterize_scene(desk_room(), resolution_m=RES, lidar_height_m=0.74)
    assert high.occupancy[cell(high, 2.0, 1.5)] == OCCUPIED


def test_class_layer_bits_cover_the_desk_footprint(raster: GroundTruthRaster) -> None:
    desk_bit = 1 << SEMANTIC_CLASSES.index("office_desk")
    under = raster.class_layer == desk_bit
    # The footprint 1.3..2.7 x 1.15..1.85 m lies on cell borders: exactly 28 x 14 cells.
    assert np.count_nonzero(under) == round(1.4 * 0.7 / RES**2) == 392
    assert np.count_nonzero(raster.class_layer) == 392
    r0, c0 = cell(raster, 1.31, 1.16)
    r1, c1 = cell(raster, 2.69, 1.84)
    assert under[r0:r1 + 1, c0:c1 + 1].all()
    assert raster.footprint_occupancy[under].all()


def test_class_layer_sets_one_bit_per_class() -> None:
    chair = SceneObject("office_chair", (2.0, 1.5), (0.5, 0.5, 1.0))
    sofa = SceneObject("sofa", (0.9, 2.2), (1.0, 0.6, 0.8))
    scene = Scene("two", ROOM, room_walls(), (DESK, chair, sofa), RobotStart(3.5, 0.5))
    layer = rasterize_scene(scene, resolution_m=RES).class_layer
    both = (1 << SEMANTIC_CLASSES.index("office_desk")) | (1 << SEMANTIC_CLASSES.index(
        "office_chair"))
    assert np.count_nonzero(layer == both) == round(0.5 * 0.5 / RES**2)
    assert np.count_nonzero(layer == 1 << SEMANTIC_CLASSES.index("sofa")) == round(
        1.0 * 0.6 / RES**2)


def test_reachable_area_matches_a_hand_count(raster: GroundTruthRaster) -> None:
    # Floor inside the walls' faces: 3.9 x 2.9 m; minus four legs of 0.05 x 0.05 m, each taking
    # up to 2 x 2 cells because they straddle cell borders.
    inside_cells = (4.0 - WALL_T) * (3.0 - WALL_T) / RES**2
    assert inside_cells - 16 <= raster.reachable_free_count <= inside_cells - 4
    assert raster.reachable_free_count == np.count_nonzero(raster.reachable_free)
    assert raster.reachable_free_area_m2 == pytest.approx(raster.reachable_free_count * RES**2)
    assert not (raster.reachable_free & (raster.occupancy == OCCUPIED)).any()


def test_a_closed_off_closet_is_free_but_not_reachable() -> None:
    closet = (Wall((3.0, 2.0), (4.0, 2.0), WALL_T), Wall((3.0, 2.0), (3.0, 3.0), WALL_T))
    raster = rasterize_scene(desk_room(*closet), resolution_m=RES)
    inside_closet = cell(raster, 3.5, 2.5)
    assert raster.occupancy[inside_closet] == FREE
    assert not raster.reachable_free[inside_closet]
    # The closet's floor (0.9 x 0.9 m inside its walls' faces) no longer counts.
    open_room = rasterize_scene(desk_room(), resolution_m=RES)
    lost = open_room.reachable_free_count - raster.reachable_free_count
    closet_cells = 0.9 * 0.9 / RES**2
    wall_cells = (1.0 + 1.0) * WALL_T / RES**2
    assert lost == pytest.approx(closet_cells + wall_cells, rel=0.1)


def test_robot_reachable_is_the_start_component_of_the_eroded_free_space(
        raster: GroundTruthRaster) -> None:
    centres = robot_reachable(raster)
    assert centres[raster.start_cell]
    assert not (centres & ~raster.reachable_free).any()
    assert not centres[cell(raster, 0.12, 1.5)]  # 0.07 m from the wall's face
    assert centres[cell(raster, 0.4, 1.5)]
    assert not centres[cell(raster, 1.45, 1.3)]  # 0.1 m from a desk leg's centre
    # Under the desk, its legs stand 0.26 m from its long axis: a 0.22 m robot fits between.
    assert centres[cell(raster, 2.0, 1.5)]
    # A bigger robot fits in fewer places.
    assert np.count_nonzero(robot_reachable(raster, 0.4)) < np.count_nonzero(centres)


def test_a_start_cell_inside_a_thin_part_takes_the_surrounding_component() -> None:
    # A lidar-height bar (0.15-0.3 m above the floor) under the start: the robot body passes under
    # it, the lidar plane cuts it.
    bar = Wall((0.3, 0.5), (0.7, 0.5), 0.04, height_m=0.3)
    scene = Scene("bar", ROOM, (*room_walls(), bar), (), RobotStart(0.5, 0.5))
    raster = rasterize_scene(scene, resolution_m=RES)
    assert raster.occupancy[raster.start_cell] == OCCUPIED
    assert raster.reachable_free_count > 0.9 * (3.9 * 2.9 / RES**2)


def test_rotated_boxes_fill_about_their_area() -> None:
    grid = GridGeometry.from_bounds(((0.0, 0.0), (4.0, 4.0)), RES)
    angle = math.radians(30)
    c, s = math.cos(angle), math.sin(angle)
    half = np.array([[1.0, 0.5], [-1.0, 0.5], [-1.0, -0.5], [1.0, -0.5]])
    corners = half @ np.array([[c, -s], [s, c]]).T + 2.0
    cells = np.count_nonzero(fill_polygons([corners], grid))
    # Overlap semantics: the area plus about half a cell along the perimeter.
    area_cells = 2.0 * 1.0 / RES**2
    perimeter_cells = 6.0 / RES
    assert area_cells <= cells <= area_cells + perimeter_cells


def test_disc_kernel_is_a_disc() -> None:
    kernel = disc_kernel(0.22 / RES)  # 4.4 cells
    assert kernel.shape == (9, 9)
    assert kernel[4, 0] == 1 and kernel[0, 0] == 0 and kernel.sum() == 61
    assert kernel[1, 1] == 1 and kernel[0, 3] == 1  # offsets (3, 3): 4.24 cells; (4, 1): 4.12
    assert kernel[0, 2] == 0  # offset (4, 2): 4.47 cells
    assert disc_kernel(0.22 / RES) is kernel and not kernel.flags.writeable


def test_robot_disc_reaches_a_radius_that_is_a_whole_number_of_cells() -> None:
    # 0.15 / 0.05 is 2.9999999999999996 in floating point; the cell 3 away is still in reach.
    grid = GridGeometry.from_bounds(((0.0, 0.0), (1.0, 1.0)), RES)
    centre = np.zeros(grid.shape, dtype=bool)
    centre[10, 10] = True
    swept = swept_area(centre, grid, 0.15)
    assert swept[10, 13] and swept[13, 10] and swept[7, 10] and swept[10, 7]
    assert swept[12, 12] and not swept[12, 13]  # offsets (2, 2): 2.83 cells; (2, 3): 3.61
    assert np.count_nonzero(swept) == 29  # the 5 x 5 square and the 4 axis cells at 3


def test_configuration_space_blocks_what_the_costmap_blocks() -> None:
    grid = GridGeometry.from_bounds(((0.0, 0.0), (2.0, 2.0)), RES)
    rng = np.random.default_rng(3)
    free = rng.random(grid.shape) > 0.01
    belief = np.where(free, FREE, OCCUPIED).astype(np.uint8)
    for radius in (0.1, 0.15, 0.22, 0.3):
        cspace = configuration_space(free, grid, radius)
        blocked = inflate(belief, grid, radius, 0.0)
        k = int(radius / RES + 1e-9)  # the raster also blocks the disc's reach along the border
        interior = (slice(k, -k), slice(k, -k))
        assert np.array_equal(cspace[interior], ~blocked[interior]), radius
