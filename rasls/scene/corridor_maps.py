"""Corridor maps with loops, drawn from a seed as ROS ``map_server`` occupancy images.

A corridor map is a floor carved out of solid ground: corridors, rooms and the doors between
them are free rectangles (metres, ``y`` up, the map's lower-left corner at the origin), and
everything else is occupied, so a wall is the strip of ground left between a room and a
corridor, :data:`WALL_THICKNESS_M` thick (``loop_dead_ends``' core and the ground beside
``narrow_loop``'s narrow section are solid blocks). Every room has a door onto a corridor, and every
layout's corridors close at least one loop around a block of rooms or a solid core:

* ``ring_rooms``: a ring corridor around a block of two rows of rooms;
* ``figure_eight``: two loops sharing a middle corridor, each around a block of two rooms;
* ``corridor_grid``: a 2 x 3 grid of blocks (one room each) inside a grid of corridors;
* ``loop_dead_ends``: a ring corridor around a solid core, with rows of dead-end rooms above and
  below it;
* ``ladder``: three parallel corridors joined by two or three cross links per band, rooms
  between the links;
* ``narrow_loop``: a long ring corridor around a row of rooms, narrowed to
  :data:`NARROW_SECTION_WIDTH_M` for a stretch of its bottom side.

Lengths are drawn on a :data:`LAYOUT_STEP_M` step (a whole number of cells at 0.025 and
0.05 m per pixel) from the ranges below; the seed fixes every draw. Pixels follow ``map_server``'s
trinary convention (:data:`OCCUPIED_PIXEL` black, :data:`FREE_PIXEL` white, no unknown pixels) and
are read back with the thresholds :data:`OCCUPIED_THRESH` and :data:`FREE_THRESH`. The maps have
no objects. The package ships one map of each layout, drawn from :data:`MAP_SET_SEED` at
:data:`MAP_RESOLUTION_M` (``rasls/scene/data/maps``, ``scenes=maps``); this writes them again::

    python -m rasls.scenes maps out=rasls/scene/data/maps

Example:
    >>> plan = corridor_map("ring_rooms", seed=0)
    >>> plan.size_m, len(plan.rooms) == len(plan.doors)
    ((16.0, 12.0), True)
    >>> pixels = occupancy_pixels(plan)  # 0.025 m per pixel, row 0 at the top
    >>> pixels.shape, sorted(np.unique(pixels).tolist())
    ((480, 640), [0, 254])
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import cv2
import numpy as np

from rasls.scene.layouts import EPS_M, SNAP_DECIMALS, Range, Rect, uniform_step

Side = Literal["bottom", "top", "left", "right"]
SIDES: tuple[Side, ...] = ("bottom", "top", "left", "right")

MAP_RESOLUTION_M = 0.025
"""Metres per pixel of the shipped maps."""
LAYOUT_STEP_M = 0.05
"""Every drawn length is a multiple of this, metres."""
MAP_SIZE_M = (16.0, 12.0)
"""Width and height of most layouts, metres (within the default 16 x 16 m belief map)."""
LONG_LOOP_SIZE_M = (16.0, 8.0)
"""Width and height of ``narrow_loop``, metres."""
WALL_THICKNESS_M: Range = (0.10, 0.20)
"""Thickness of every wall of a map (one draw per map), metres."""
CORRIDOR_WIDTH_M: Range = (1.2, 2.0)
"""Width of the corridors (one draw per map; cross links of ``ladder`` one per band), metres."""
WIDE_CORRIDOR_WIDTH_M: Range = (1.6, 2.0)
"""Corridor width of ``narrow_loop``, so that its narrow section is a clear bottleneck, metres."""
NARROW_SECTION_WIDTH_M = 1.0
"""Width of ``narrow_loop``'s narrow section, metres."""
NARROW_SECTION_LENGTH_M: Range = (2.0, 3.0)
"""Length of ``narrow_loop``'s narrow section, metres."""
NARROW_SECTION_CLEARANCE_M = 1.0
"""Least straight corridor between the narrow section and a corner of the loop, metres."""
DOOR_WIDTH_M: Range = (0.9, 1.2)
"""Width of a door, metres (the default robot is 0.44 m across)."""
DOOR_CORNER_MARGIN_M = 0.2
"""Least wall between a door and the corner of its room, metres."""
DEAD_END_ROOM_DEPTH_M: Range = (2.5, 3.0)
"""Depth of ``loop_dead_ends``' rooms, metres."""
RING_ROOM_COLUMNS = (2, 3)
"""Least and most columns of rooms in ``ring_rooms``' block (two rows)."""
DEAD_END_ROOMS_PER_ROW = (3, 4)
"""Least and most rooms in each row of ``loop_dead_ends``."""
LONG_LOOP_ROOMS = (3, 4)
"""Least and most rooms inside ``narrow_loop``."""
LADDER_CROSS_LINKS = (2, 3)
"""Least and most cross links between two parallel corridors of ``ladder``."""

OCCUPIED_PIXEL = 0
"""Grey value of occupied ground (black)."""
FREE_PIXEL = 254
"""Grey value of free floor (white, as ``map_saver`` writes it)."""
OCCUPIED_THRESH = 0.45
"""``occupied_thresh`` of the maps' YAML files (occupancy probability)."""
FREE_THRESH = 0.40
"""``free_thresh`` of the maps' YAML files (occupancy probability)."""
MAP_SET_SEED = 0
"""The seed every shipped map is drawn from."""
IMAGE_SUFFIX = ".png"
YAML_SUFFIX = ".yaml"


@dataclass(frozen=True)
class CorridorMap:
    """A corridor map in metres: the free rectangles carved out of a solid ``size_m`` block.

    Attributes:
        name: the map's name (its files' stem).
        size_m: width and height, metres; the lower-left corner is at the origin.
        wall_m: the thickness of every wall, metres.
        corridors: the corridors.
        rooms: the rooms' floors, walls excluded.
        doors: one gap per room, through the wall between the room and a corridor.
    """

    name: str
    size_m: tuple[float, float]
    wall_m: float
    corridors: tuple[Rect, ...]
    rooms: tuple[Rect, ...]
    doors: tuple[Rect, ...]

    @property
    def free(self) -> tuple[Rect, ...]:
        """Every free rectangle: corridors, rooms and doors."""
        return (*self.corridors, *self.rooms, *self.doors)


# --------------------------------------------------------------------------------------------------
# Drawing helpers


def _draw(rng: np.random.Generator, span: Range) -> float:
    """A length drawn uniformly from ``span`` on the layout step, metres."""
    return uniform_step(rng, span[0], span[1], LAYOUT_STEP_M)


def _count(rng: np.random.Generator, span: tuple[int, int]) -> int:
    """A whole number drawn uniformly from ``span`` (both ends included)."""
    return int(rng.integers(span[0], span[1] + 1))


def _snap(value: float) -> float:
    return round(value, SNAP_DECIMALS)


def _floor_step(length_m: float) -> float:
    """``length_m`` rounded down to the layout step."""
    return _snap(math.floor(length_m / LAYOUT_STEP_M + EPS_M) * LAYOUT_STEP_M)


def _lanes(lo: float, hi: float, lane_m: float, blocks: int, *, ends: bool = True
           ) -> tuple[list[Range], list[Range]]:
    """Cut ``[lo, hi]`` into ``blocks`` equal blocks with lanes ``lane_m`` wide between them (and
    at both ends when ``ends``); the last block takes what the layout step leaves over.

    Returns the lanes' and the blocks' intervals, metres.

    Raises:
        ValueError: the blocks would be empty.
    """
    lanes_count = blocks + 1 if ends else blocks - 1
    block_m = _floor_step((hi - lo - lanes_count * lane_m) / blocks)
    if block_m <= 0:
        raise ValueError(f"{lanes_count} lanes {lane_m} m wide leave no room for {blocks} "
                         f"blocks in [{lo}, {hi}] m")
    lanes: list[Range] = []
    spans: list[Range] = []
    at = lo
    if ends:
        lanes.append((at, _snap(at + lane_m)))
        at = lanes[-1][1]
    for index in range(blocks):
        last = index == blocks - 1
        end = _snap(hi - (lane_m if ends else 0.0)) if last else _snap(at + block_m)
        spans.append((at, end))
        at = end
        if not last or ends:
            lanes.append((at, _snap(at + lane_m)))
            at = lanes[-1][1]
    return lanes, spans


def _pieces(lo: float, hi: float, count: int, gap_m: float) -> list[Range]:
    """``[lo, hi]`` cut into ``count`` equal pieces with ``gap_m`` between them (walls)."""
    return _lanes(lo, hi, gap_m, count, ends=False)[1]


def _edge(rect: Rect, side: Side) -> float:
    return {"bottom": rect.y0, "top": rect.y1, "left": rect.x0, "right": rect.x1}[side]


def _door(room: Rect, side: Side, wall_m: float, rng: np.random.Generator) -> Rect:
    """A door through the wall on ``side`` of ``room``, at a drawn place along that side."""
    along = (room.x0, room.x1) if side in ("bottom", "top") else (room.y0, room.y1)
    width = _draw(rng, DOOR_WIDTH_M)
    lo, hi = along[0] + DOOR_CORNER_MARGIN_M, along[1] - DOOR_CORNER_MARGIN_M - width
    if hi < lo - EPS_M:
        raise ValueError(f"a room side of {along[1] - along[0]:.2f} m is too short for a "
                         f"{width} m door {DOOR_CORNER_MARGIN_M} m from the corners")
    start = uniform_step(rng, lo, max(lo, hi), LAYOUT_STEP_M)
    end = _snap(start + width)
    if side == "bottom":
        return Rect(start, _snap(room.y0 - wall_m), end, room.y0)
    if side == "top":
        return Rect(start, room.y1, end, _snap(room.y1 + wall_m))
    if side == "left":
        return Rect(_snap(room.x0 - wall_m), start, room.x0, end)
    return Rect(room.x1, start, _snap(room.x1 + wall_m), end)


def _block_rooms(block: Rect, rows: int, columns: int, wall_m: float, open_sides: Sequence[Side],
                 rng: np.random.Generator) -> list[tuple[Rect, Rect]]:
    """Fill ``block`` (walls included) with ``rows`` x ``columns`` rooms, each with a door on a
    drawn one of its sides that lie on the block's ``open_sides`` (those facing a corridor).

    Returns each room with its door.

    Raises:
        ValueError: a room with no side on an open side of the block.
    """
    inner = block.expanded(-wall_m).snapped()
    rooms: list[tuple[Rect, Rect]] = []
    for y0, y1 in _pieces(inner.y0, inner.y1, rows, wall_m):
        for x0, x1 in _pieces(inner.x0, inner.x1, columns, wall_m):
            room = Rect(x0, y0, x1, y1)
            sides = [s for s in open_sides if abs(_edge(room, s) - _edge(inner, s)) < EPS_M]
            if not sides:
                raise ValueError(f"room {room} has no side on an open side of its block "
                                 f"({', '.join(open_sides)})")
            rooms.append((room, _door(room, sides[int(rng.integers(len(sides)))], wall_m, rng)))
    return rooms


def _network(size_m: tuple[float, float], wall_m: float, corridor_m: float, blocks: tuple[int, int]
             ) -> tuple[list[Rect], list[Rect]]:
    """Corridors on the lines of a grid of ``blocks`` (columns, rows) inside the outer wall,
    the outer ring included; returns the corridors and the blocks between them."""
    width, height = size_m
    x_lanes, x_blocks = _lanes(wall_m, _snap(width - wall_m), corridor_m, blocks[0])
    y_lanes, y_blocks = _lanes(wall_m, _snap(height - wall_m), corridor_m, blocks[1])
    corridors = [Rect(x0, wall_m, x1, _snap(height - wall_m)) for x0, x1 in x_lanes]
    corridors += [Rect(wall_m, y0, _snap(width - wall_m), y1) for y0, y1 in y_lanes]
    cells = [Rect(x0, y0, x1, y1) for y0, y1 in y_blocks for x0, x1 in x_blocks]
    return corridors, cells


def _plan(name: str, size_m: tuple[float, float], wall_m: float, corridors: Sequence[Rect],
          rooms: Sequence[tuple[Rect, Rect]]) -> CorridorMap:
    return CorridorMap(name, size_m, wall_m, tuple(corridors), tuple(r for r, _ in rooms),
                       tuple(d for _, d in rooms))


# --------------------------------------------------------------------------------------------------
# Layouts


def _ring_rooms(name: str, rng: np.random.Generator) -> CorridorMap:
    wall, corridor = _draw(rng, WALL_THICKNESS_M), _draw(rng, CORRIDOR_WIDTH_M)
    corridors, (block,) = _network(MAP_SIZE_M, wall, corridor, (1, 1))
    rooms = _block_rooms(block, 2, _count(rng, RING_ROOM_COLUMNS), wall, SIDES, rng)
    return _plan(name, MAP_SIZE_M, wall, corridors, rooms)


def _figure_eight(name: str, rng: np.random.Generator) -> CorridorMap:
    wall, corridor = _draw(rng, WALL_THICKNESS_M), _draw(rng, CORRIDOR_WIDTH_M)
    corridors, blocks = _network(MAP_SIZE_M, wall, corridor, (2, 1))
    rooms = [room for block in blocks for room in _block_rooms(block, 2, 1, wall, SIDES, rng)]
    return _plan(name, MAP_SIZE_M, wall, corridors, rooms)


def _corridor_grid(name: str, rng: np.random.Generator) -> CorridorMap:
    wall, corridor = _draw(rng, WALL_THICKNESS_M), _draw(rng, CORRIDOR_WIDTH_M)
    corridors, blocks = _network(MAP_SIZE_M, wall, corridor, (3, 2))
    rooms = [room for block in blocks for room in _block_rooms(block, 1, 1, wall, SIDES, rng)]
    return _plan(name, MAP_SIZE_M, wall, corridors, rooms)


def _loop_dead_ends(name: str, rng: np.random.Generator) -> CorridorMap:
    width, height = MAP_SIZE_M
    wall, corridor = _draw(rng, WALL_THICKNESS_M), _draw(rng, CORRIDOR_WIDTH_M)
    depth = _draw(rng, DEAD_END_ROOM_DEPTH_M)
    band = _snap(2 * wall + depth)  # a row of rooms with the outer wall and the wall to the loop
    loop_lo, loop_hi = band, _snap(height - band)
    x_lanes, _ = _lanes(wall, _snap(width - wall), corridor, 1)
    y_lanes, _ = _lanes(loop_lo, loop_hi, corridor, 1)  # the core between them stays solid
    corridors = [Rect(x0, loop_lo, x1, loop_hi) for x0, x1 in x_lanes]
    corridors += [Rect(wall, y0, _snap(width - wall), y1) for y0, y1 in y_lanes]
    rows: tuple[tuple[Rect, Side], ...] = ((Rect(0.0, 0.0, width, band), "top"),
                                           (Rect(0.0, loop_hi, width, height), "bottom"))
    rooms = [room for block, door_side in rows
             for room in _block_rooms(block, 1, _count(rng, DEAD_END_ROOMS_PER_ROW), wall,
                                      (door_side,), rng)]
    return _plan(name, MAP_SIZE_M, wall, corridors, rooms)


def _ladder(name: str, rng: np.random.Generator) -> CorridorMap:
    width, height = MAP_SIZE_M
    wall, corridor = _draw(rng, WALL_THICKNESS_M), _draw(rng, CORRIDOR_WIDTH_M)
    y_lanes, bands = _lanes(wall, _snap(height - wall), corridor, 2)
    corridors = [Rect(wall, y0, _snap(width - wall), y1) for y0, y1 in y_lanes]
    rooms: list[tuple[Rect, Rect]] = []
    for y0, y1 in bands:
        links = _count(rng, LADDER_CROSS_LINKS)
        link_lanes, spans = _lanes(0.0, width, _draw(rng, CORRIDOR_WIDTH_M), links + 1, ends=False)
        corridors += [Rect(x0, y0, x1, y1) for x0, x1 in link_lanes]
        for index, (x0, x1) in enumerate(spans):
            closed = {"left"} if index == 0 else set()
            closed |= {"right"} if index == len(spans) - 1 else set()
            open_sides = tuple(s for s in SIDES if s not in closed)  # the outer wall is closed
            rooms += _block_rooms(Rect(x0, y0, x1, y1), 1, 1, wall, open_sides, rng)
    return _plan(name, MAP_SIZE_M, wall, corridors, rooms)


def _narrow_loop(name: str, rng: np.random.Generator) -> CorridorMap:
    width, _ = LONG_LOOP_SIZE_M
    wall, corridor = _draw(rng, WALL_THICKNESS_M), _draw(rng, WIDE_CORRIDOR_WIDTH_M)
    corridors, (block,) = _network(LONG_LOOP_SIZE_M, wall, corridor, (1, 1))
    bottom = next(c for c in corridors if c.y0 == wall and c.width > c.height)
    length = _draw(rng, NARROW_SECTION_LENGTH_M)
    margin = _snap(wall + corridor + NARROW_SECTION_CLEARANCE_M)
    start = uniform_step(rng, margin, _snap(width - margin - length), LAYOUT_STEP_M)
    end = _snap(start + length)
    narrow_top = _snap(wall + NARROW_SECTION_WIDTH_M)  # along the outer wall
    corridors.remove(bottom)
    corridors += [Rect(bottom.x0, bottom.y0, start, bottom.y1),
                  Rect(start, bottom.y0, end, narrow_top),
                  Rect(end, bottom.y0, bottom.x1, bottom.y1)]
    # No door on the bottom side: above the narrow section the wall is thicker than a door.
    rooms = _block_rooms(block, 1, _count(rng, LONG_LOOP_ROOMS), wall, ("top", "left", "right"),
                         rng)
    return _plan(name, LONG_LOOP_SIZE_M, wall, corridors, rooms)


CORRIDOR_LAYOUTS: dict[str, Callable[[str, np.random.Generator], CorridorMap]] = {
    "ring_rooms": _ring_rooms,
    "figure_eight": _figure_eight,
    "corridor_grid": _corridor_grid,
    "loop_dead_ends": _loop_dead_ends,
    "ladder": _ladder,
    "narrow_loop": _narrow_loop,
}
"""Every layout by name: ``(name, rng) -> CorridorMap``."""
CORRIDOR_LAYOUT_NAMES: tuple[str, ...] = tuple(CORRIDOR_LAYOUTS)


# --------------------------------------------------------------------------------------------------
# Maps, images and files


def corridor_map(layout: str, seed: int = MAP_SET_SEED) -> CorridorMap:
    """The map of ``layout`` drawn from ``seed``, named after the layout.

    The draws come from a ``numpy.random.SeedSequence`` of ``seed`` whose spawn key is the
    layout's index in :data:`CORRIDOR_LAYOUT_NAMES`, so that two layouts drawn from one seed do not
    share their widths.

    Raises:
        ValueError: an unknown layout.
    """
    if layout not in CORRIDOR_LAYOUTS:
        raise ValueError(f"unknown corridor layout {layout!r}; known layouts: "
                         f"{', '.join(CORRIDOR_LAYOUT_NAMES)}")
    draws = np.random.SeedSequence(seed, spawn_key=(CORRIDOR_LAYOUT_NAMES.index(layout),))
    return CORRIDOR_LAYOUTS[layout](layout, np.random.default_rng(draws))


def _cells(length_m: float, resolution_m: float) -> int:
    """``length_m`` in whole cells of ``resolution_m``."""
    cells = round(length_m / resolution_m)
    if abs(cells * resolution_m - length_m) > EPS_M:
        raise ValueError(f"{length_m} m is not a whole number of {resolution_m} m cells")
    return cells


def occupancy_pixels(plan: CorridorMap, resolution_m: float = MAP_RESOLUTION_M) -> np.ndarray:
    """The map as a ``map_server`` image: ``uint8 H x W``, row 0 at the top (largest ``y``),
    :data:`FREE_PIXEL` on the free rectangles and :data:`OCCUPIED_PIXEL` elsewhere.

    Raises:
        ValueError: ``resolution_m`` does not divide :data:`LAYOUT_STEP_M`.
    """
    if not resolution_m > 0 or abs(LAYOUT_STEP_M / resolution_m
                                   - round(LAYOUT_STEP_M / resolution_m)) > EPS_M:
        raise ValueError(f"resolution_m = {resolution_m!r}: must divide the layout step "
                         f"{LAYOUT_STEP_M} m (e.g. 0.025 or 0.05 m per pixel)")
    width, height = plan.size_m
    rows = _cells(height, resolution_m)
    pixels = np.full((rows, _cells(width, resolution_m)), OCCUPIED_PIXEL, dtype=np.uint8)
    for rect in plan.free:
        pixels[rows - _cells(rect.y1, resolution_m):rows - _cells(rect.y0, resolution_m),
               _cells(rect.x0, resolution_m):_cells(rect.x1, resolution_m)] = FREE_PIXEL
    return pixels


def map_yaml_text(plan: CorridorMap, seed: int, resolution_m: float = MAP_RESOLUTION_M) -> str:
    """The ``map_server`` YAML file of ``plan`` drawn from ``seed``, its image ``<name>.png``
    beside it."""
    return (f"# Corridor map {plan.name}, seed {seed}, drawn by rasls.scene.corridor_maps\n"
            f"image: {plan.name}{IMAGE_SUFFIX}\n"
            f"resolution: {resolution_m:g}\n"
            "origin: [0.0, 0.0, 0.0]\n"
            "negate: 0\n"
            f"occupied_thresh: {OCCUPIED_THRESH:.2f}\n"
            f"free_thresh: {FREE_THRESH:.2f}\n"
            "mode: trinary\n")


def write_corridor_map(layout: str, folder: str | Path, seed: int = MAP_SET_SEED,
                       resolution_m: float = MAP_RESOLUTION_M) -> Path:
    """Draw ``layout`` from ``seed`` and write ``<folder>/<layout>.yaml`` and ``.png``; returns
    the YAML file.

    Raises:
        ValueError: an unknown layout or a resolution that does not divide the layout step.
        OSError: a file cannot be written.
    """
    plan = corridor_map(layout, seed)
    pixels = occupancy_pixels(plan, resolution_m)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    image = folder / f"{plan.name}{IMAGE_SUFFIX}"
    if not cv2.imwrite(str(image), pixels, [cv2.IMWRITE_PNG_COMPRESSION, 9]):
        raise OSError(f"{image}: the image cannot be written")
    path = folder / f"{plan.name}{YAML_SUFFIX}"
    path.write_text(map_yaml_text(plan, seed, resolution_m), encoding="utf-8")
    return path


def write_map_set(folder: str | Path, seed: int = MAP_SET_SEED,
                  resolution_m: float = MAP_RESOLUTION_M) -> list[Path]:
    """Write one map of every layout (:data:`CORRIDOR_LAYOUT_NAMES`) into ``folder``; the
    defaults give the shipped set. Returns the YAML files in layout order."""
    return [write_corridor_map(layout, folder, seed, resolution_m)
            for layout in CORRIDOR_LAYOUT_NAMES]
