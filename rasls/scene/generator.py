"""Procedural small offices in the manner of the 3DGEMS office worlds.

An office is an outer rectangle cut into rooms by partition walls with doorways, optionally with a
corridor, furnished by layout habits: a desk with its office chair in front of it, a breakfast table
ringed by two to four breakfast chairs, a sofa facing a coffee table, and cabinets or shelves
(category ``obstacle``), often against walls.

The wall topology follows :attr:`OfficeGeneratorConfig.wall_style` (the tilings of
:mod:`rasls.scene.layouts`):

* ``"grid"`` -- rooms on an aligned grid of partitions, sometimes split by a straight corridor
  (the training style);
* ``"l_corridor"`` -- an L-shaped corridor with rooms on both of its sides (the validation style);
* ``"hallway"`` -- private offices along a straight hallway;
* ``"ring"`` -- an island block of rooms with a corridor loop around it;
* ``"l_u_floor"`` -- an L- or U-shaped floor (a notch outside the building),

so evaluation scenes can share the layout habits of the training scenes and differ in their walls.
A boundary between two rooms becomes a wall, a wall with a doorway, an opening, or (in open plans)
a free-standing screen with a gap at both ends.

Every scene is checked before it is returned: furniture groups keep ``group_clearance_m`` from each
other and from walls (or stand flush against a wall), doorways stay clear, and all open floor is
reachable for the robot from its start (the floor outside walls and furniture footprints, eroded by
the robot radius, forms one region). A layout that fails is repaired deterministically by taking
furniture groups out, cabinets first. The same seed always gives the same scene: the only source of
randomness is ``numpy.random.default_rng(seed)``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, fields, replace

import cv2
import numpy as np

from rasls.config import ConfigError, LidarConfig, MappingConfig, RobotConfig, is_finite_number
from rasls.mapping.grid import GridGeometry
from rasls.scene.layouts import (
    EPS_M,
    TILINGS,
    WALL_STYLES,
    Range,
    Rect,
    Room,
    least_side_m,
    uniform_step,
)
from rasls.scene.model import OBSTACLE, RobotStart, Scene, SceneObject, Wall
from rasls.scene.raster import (
    component_of,
    configuration_space,
    footprint_occupancy,
    occupied_at_height,
    swept_area,
)
from rasls.scene.validation import check_scene

ROOM_FUNCTIONS: tuple[str, ...] = ("office", "kitchen", "lounge")
"""What a room is furnished as: desks, a breakfast table, or a sofa corner."""


@dataclass(frozen=True)
class OfficeGeneratorConfig:
    """Every constant of the office generator (metres, radians, probabilities in [0, 1]).

    A ``(low, high)`` pair is a range sampled uniformly.
    """

    # ---- outer shape and walls ----
    wall_style: str = "grid"
    """One of :data:`WALL_STYLES`."""
    side_m: Range = (8.0, 14.0)
    """Range of each side of the outer rectangle."""
    side_step_m: float = 0.5
    """Outer sides are rounded to multiples of this."""
    outer_wall_thickness_m: float = 0.15
    partition_thickness_m: float = 0.10
    wall_height_m: float = 2.5
    room_side_m: Range = (3.0, 6.0)
    """Preferred range of a room's side; the lower end is a hard minimum."""
    room_size_concentration: float = 4.0
    """Dirichlet concentration of room sizes along a cut line (large: equal rooms)."""
    cut_step_m: float = 0.05
    """Partition lines and doorway centres are rounded to multiples of this."""
    corridor_width_m: float = 1.6
    corridor_probability: float = 0.5
    """Chance that a ``grid`` office has a straight corridor."""
    doorway_width_m: float = 1.0
    """Clear width of a doorway (between the wall ends' faces)."""
    door_jamb_m: float = 0.3
    """Least wall between a doorway and the end of its partition."""
    extra_doorway_probability: float = 0.3
    """Chance that a partition not needed for connectivity still gets a doorway."""
    open_partition_probability: float = 0.15
    """Chance that a partition between two rooms is left out (an open-plan area)."""
    extra_open_probability: float = 0.0
    """Chance that a partition not needed for connectivity is left out too (open plans)."""
    screen_probability: float = 0.0
    """Chance that a left-out partition is a free-standing screen, with a gap at both ends."""
    screen_gap_m: float = 1.0
    """Clear gap between each end of a screen and the next wall or screen line."""
    screen_min_length_m: float = 1.0
    """Shortest screen built (a shorter stretch stays open)."""
    screen_height_m: float = 1.5
    end_room_probability: float = 0.5
    """Chance that a ``hallway`` office has a large room closing one end of the hallway."""
    ring_strip_probability: float = 0.7
    """Chance, per side, that a ``ring`` office has a strip of rooms outside the ring."""
    notch_side_m: Range = (2.5, 6.0)
    """Range of the sides of the notch cut from an ``l_u_floor`` office."""
    u_shape_probability: float = 0.5
    """Chance that an ``l_u_floor`` office is U-shaped (where its side fits), else L-shaped."""

    # ---- robot and clearances ----
    robot_radius_m: float = RobotConfig.radius_m
    passage_margin_m: float = 0.15
    """Doorways and gaps between furniture groups are at least the robot's diameter plus this."""
    group_clearance_m: float = 0.7
    """Least gap between two furniture groups, or between a group and a wall it does not touch."""
    doorway_keepout_m: float = 0.9
    """Depth, on each side of a doorway, kept free of furniture."""
    doorway_keepout_margin_m: float = 0.2
    """Extra width beside a doorway kept free of furniture."""
    start_clearance_m: float = 0.3
    """Least gap between the robot's disc at its start and any obstacle."""

    # ---- rooms ----
    room_function_weights: tuple[float, float, float] = (0.6, 0.2, 0.2)
    """Weights of :data:`ROOM_FUNCTIONS` for rooms beyond the first three (which get one each)."""
    desk_area_per_group_m2: float = 7.0
    """An office room gets one desk group per this much floor (at least one)."""
    max_desk_groups_per_room: int = 4
    obstacles_per_room: tuple[int, int] = (0, 2)
    obstacles_per_corridor: tuple[int, int] = (0, 1)
    wall_placement_probability: float = 0.6
    """Chance that a single desk or a sofa group stands against a wall."""
    breakfast_wall_probability: float = 0.3
    """Chance that a breakfast table stands against a wall (with no chair on that side)."""
    obstacle_against_wall_probability: float = 0.8
    placement_attempts: int = 60
    """Random placements tried per furniture group before it is left out."""
    size_step_m: float = 0.01
    """Furniture sizes and free positions are rounded to multiples of this."""

    # ---- furniture (length along the heading, width across it, height) ----
    desk_length_m: Range = (1.2, 1.6)
    desk_width_m: Range = (0.6, 0.8)
    desk_height_m: float = 0.75
    office_chair_size_m: tuple[float, float, float] = (0.5, 0.5, 1.0)
    office_chair_offset_m: Range = (0.3, 0.6)
    """Distance from the desk's front edge to its chair's centre."""
    office_chair_jitter_m: float = 0.15
    """Largest sideways shift of an office chair from the desk's middle."""
    desk_pair_probability: float = 0.35
    """Chance that a desk group is two desks back to back (free standing)."""
    breakfast_table_length_m: Range = (0.8, 1.2)
    breakfast_table_aspect: Range = (0.75, 1.0)
    """Width over length of a breakfast table."""
    breakfast_table_height_m: float = 0.75
    breakfast_chair_size_m: tuple[float, float, float] = (0.45, 0.45, 0.9)
    breakfast_chairs: tuple[int, int] = (2, 4)
    breakfast_chair_offset_m: Range = (0.3, 0.45)
    """Distance from the table's edge to a breakfast chair's centre."""
    sofa_length_m: Range = (1.6, 2.2)
    sofa_width_m: Range = (0.8, 0.9)
    sofa_height_m: float = 0.85
    coffee_table_length_m: Range = (0.9, 1.2)
    coffee_table_width_m: Range = (0.5, 0.6)
    coffee_table_height_m: float = 0.45
    coffee_table_gap_m: Range = (0.4, 0.8)
    """Gap between a sofa's front edge and its coffee table."""
    second_sofa_probability: float = 0.3
    """Chance of a second sofa facing the first across the coffee table."""
    obstacle_length_m: Range = (0.4, 1.2)
    obstacle_width_m: Range = (0.3, 0.6)
    obstacle_height_m: Range = (1.2, 2.0)

    # ---- connectivity check ----
    raster_resolution_m: float = MappingConfig.resolution_m
    lidar_height_m: float = LidarConfig.mount_height_m
    max_island_area_m2: float = 0.5
    """Largest robot-reachable pocket allowed apart from the main region (e.g. under a table)."""
    min_swept_fraction: float = 0.9
    """Least share of the open floor (outside walls and furniture) the robot's disc can sweep."""
    layout_attempts: int = 20
    """Wall layouts tried before giving up (a layout fails when its rooms cannot all connect)."""
    coordinate_decimals: int = 3
    """Decimals of the coordinates written to a scene."""

    def __post_init__(self) -> None:
        _validate(self)

    @property
    def min_passage_m(self) -> float:
        """The narrowest gap the generator leaves for the robot to pass."""
        return 2 * self.robot_radius_m + self.passage_margin_m


def _fail(name: str, value: object, rule: str) -> ConfigError:
    return ConfigError(f"OfficeGeneratorConfig.{name} = {value!r}: {rule}")


def _validate(cfg: OfficeGeneratorConfig) -> None:
    """Check every field of ``cfg``; raise :class:`ConfigError` naming the field and the rule."""
    for f in fields(cfg):
        value = getattr(cfg, f.name)
        if f.name == "wall_style":
            if value not in WALL_STYLES:
                raise _fail(f.name, value, f"must be one of {', '.join(WALL_STYLES)}")
        elif f.name == "room_function_weights":
            if len(value) != len(ROOM_FUNCTIONS) or min(value) < 0 or sum(value) <= 0:
                raise _fail(f.name, value, "must be non-negative weights, one per room function "
                                           f"{ROOM_FUNCTIONS}, not all zero")
        elif f.name.endswith("_probability"):
            if not (is_finite_number(value) and 0 <= value <= 1):
                raise _fail(f.name, value, "must lie in [0, 1]")
        elif isinstance(f.default, tuple):
            _validate_tuple(f.name, value, integral=isinstance(f.default[0], int))
        elif isinstance(f.default, int):
            if not (isinstance(value, int) and not isinstance(value, bool) and value >= 1):
                raise _fail(f.name, value, "must be an integer >= 1")
        elif not (is_finite_number(value) and value > 0):
            raise _fail(f.name, value, "must be a positive number")
    _validate_relations(cfg)


def _validate_tuple(name: str, value: object, integral: bool) -> None:
    """A size ``(length, width, height)`` or a range ``(low, high)`` (of integers if integral)."""
    if not isinstance(value, (tuple, list)):
        raise _fail(name, value, "must be a tuple")
    if name.endswith("_size_m"):
        if len(value) != 3 or not all(is_finite_number(v) and v > 0 for v in value):
            raise _fail(name, value, "must be three positive numbers (length, width, height)")
        return
    if (len(value) != 2 or not all(is_finite_number(v) and v >= 0 for v in value)
            or value[0] > value[1]):
        raise _fail(name, value, "must be a range (low, high) of non-negative numbers, low <= high")
    if integral and not all(isinstance(v, int) for v in value):
        raise _fail(name, value, "must be a range of integers")
    if not integral and value[0] <= 0:
        raise _fail(name, value, "must be a range of positive numbers")


def _validate_relations(cfg: OfficeGeneratorConfig) -> None:
    if cfg.doorway_width_m < cfg.min_passage_m:
        raise _fail("doorway_width_m", cfg.doorway_width_m,
                    f"must be at least the robot diameter plus passage_margin_m "
                    f"({cfg.min_passage_m:.2f} m)")
    if cfg.group_clearance_m < cfg.min_passage_m:
        raise _fail("group_clearance_m", cfg.group_clearance_m,
                    f"must be at least the robot diameter plus passage_margin_m "
                    f"({cfg.min_passage_m:.2f} m)")
    if cfg.door_jamb_m < cfg.partition_thickness_m / 2:
        raise _fail("door_jamb_m", cfg.door_jamb_m, "must be at least half partition_thickness_m")
    if cfg.room_side_m[0] < cfg.doorway_width_m + 2 * cfg.door_jamb_m:
        raise _fail("room_side_m", cfg.room_side_m,
                    "its low end must fit a doorway and its two jambs")
    if cfg.screen_gap_m < cfg.min_passage_m:
        raise _fail("screen_gap_m", cfg.screen_gap_m,
                    f"must be at least the robot diameter plus passage_margin_m "
                    f"({cfg.min_passage_m:.2f} m)")
    least_side, fits = least_side_m(cfg)
    if cfg.side_m[0] < least_side - EPS_M:
        raise _fail("side_m", cfg.side_m, f"its low end must fit {fits} ({least_side:.2f} m) for "
                                          f"wall_style {cfg.wall_style!r}")
    if not 0 < cfg.breakfast_table_aspect[0] <= cfg.breakfast_table_aspect[1] <= 1:
        raise _fail("breakfast_table_aspect", cfg.breakfast_table_aspect, "must lie in (0, 1]")
    if not 1 <= cfg.breakfast_chairs[0] <= cfg.breakfast_chairs[1] <= 4:
        raise _fail("breakfast_chairs", cfg.breakfast_chairs, "must lie within 1 to 4 chairs")
    if cfg.office_chair_offset_m[0] < cfg.office_chair_size_m[0] / 2:
        raise _fail("office_chair_offset_m", cfg.office_chair_offset_m,
                    "must keep the chair clear of the desk (at least half its length)")
    if cfg.breakfast_chair_offset_m[0] < cfg.breakfast_chair_size_m[0] / 2:
        raise _fail("breakfast_chair_offset_m", cfg.breakfast_chair_offset_m,
                    "must keep the chair clear of the table (at least half its length)")


GENERATOR_PRESETS: dict[str, OfficeGeneratorConfig] = {
    "train": OfficeGeneratorConfig(),
    "val": OfficeGeneratorConfig(wall_style="l_corridor", side_m=(8.5, 11.0)),
}
"""The training style (grid partitions, 8-14 m) and the validation style (L corridor, 8.5-11 m)."""


def generator_preset(style: str) -> OfficeGeneratorConfig:
    """The generator configuration of a named style, ``"train"`` or ``"val"``."""
    if style not in GENERATOR_PRESETS:
        raise ConfigError(f"unknown scene style {style!r}; known: {', '.join(GENERATOR_PRESETS)}")
    return GENERATOR_PRESETS[style]


# --------------------------------------------------------------------------------------------------
# Boundaries between rooms


@dataclass(frozen=True)
class _Boundary:
    """A stretch of partition shared by two rooms: ``x = at`` (vertical) or ``y = at``, lo..hi."""

    rooms: tuple[int, int]
    vertical: bool
    at: float
    lo: float
    hi: float

    @property
    def length(self) -> float:
        return self.hi - self.lo

    def point(self, along: float) -> tuple[float, float]:
        return (self.at, along) if self.vertical else (along, self.at)

    def band(self, lo: float, hi: float, half_depth: float) -> Rect:
        """The rectangle over [lo, hi] along the boundary, ``half_depth`` to each side of it."""
        if self.vertical:
            return Rect(self.at - half_depth, lo, self.at + half_depth, hi)
        return Rect(lo, self.at - half_depth, hi, self.at + half_depth)



def _boundaries(rooms: Sequence[Room]) -> list[_Boundary]:
    """Every stretch of partition shared by two rooms."""
    found = []
    for i, a in enumerate(rooms):
        for j in range(i + 1, len(rooms)):
            b = rooms[j]
            for vertical in (True, False):
                ra, rb = ((a.rect, b.rect) if vertical
                          else (a.rect.transposed(), b.rect.transposed()))
                touching = [x for x in (ra.x1, ra.x0) if abs(x - rb.x0) < EPS_M
                            or abs(x - rb.x1) < EPS_M]
                lo, hi = max(ra.y0, rb.y0), min(ra.y1, rb.y1)
                if touching and hi - lo > EPS_M:
                    found.append(_Boundary((i, j), vertical, touching[0], lo, hi))
    return found


# --------------------------------------------------------------------------------------------------
# Walls


@dataclass(frozen=True)
class _Partitions:
    walls: tuple[Wall, ...]
    keepouts: tuple[Rect, ...]
    """Areas furniture must not cover: doorway approaches and open partitions."""


def _connect(rng: np.random.Generator, cfg: OfficeGeneratorConfig, rooms: Sequence[Room],
             boundaries: Sequence[_Boundary]) -> list[str] | None:
    """A kind per boundary, ``door``, ``open``, ``screen``, ``solid`` or ``none``, such that all
    rooms connect.

    A random spanning tree (Kruskal, corridor boundaries first) gets doorways or openings; every
    other boundary gets an opening or a doorway by chance. Openings long enough may become
    free-standing screens. A boundary of a void is ``solid`` (the building's outline), or
    ``none`` between two voids. ``None`` when the rooms cannot all connect.
    """
    parent = list(range(len(rooms)))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    kinds = ["solid"] * len(boundaries)
    keys = rng.random(len(boundaries))
    door_fits = cfg.doorway_width_m + 2 * cfg.door_jamb_m
    corridor = [sum(rooms[k].is_corridor for k in b.rooms) for b in boundaries]
    voids = [sum(rooms[k].is_void for k in b.rooms) for b in boundaries]
    order = sorted(range(len(boundaries)), key=lambda k: (-corridor[k], keys[k]))
    for k in order:
        i, j = boundaries[k].rooms
        if voids[k]:
            kinds[k] = "none" if voids[k] == 2 else "solid"
            continue
        if corridor[k] == 2:
            kinds[k] = "open"
        elif boundaries[k].length < door_fits:
            continue
        elif find(i) != find(j):
            open_plan = corridor[k] == 0 and rng.random() < cfg.open_partition_probability
            kinds[k] = "open" if open_plan else "door"
        elif (corridor[k] == 0 and cfg.extra_open_probability > 0
              and rng.random() < cfg.extra_open_probability):
            kinds[k] = "open"
        elif rng.random() < cfg.extra_doorway_probability:
            kinds[k] = "door"
        if (kinds[k] == "open" and corridor[k] == 0 and cfg.screen_probability > 0
                and boundaries[k].length >= 2 * cfg.screen_gap_m + cfg.screen_min_length_m
                and rng.random() < cfg.screen_probability):
            kinds[k] = "screen"
        if kinds[k] != "solid":
            parent[find(i)] = find(j)
    roots = {find(i) for i, room in enumerate(rooms) if not room.is_void}
    return kinds if len(roots) == 1 else None


def _outer_walls(cfg: OfficeGeneratorConfig, width: float, height: float,
                 rooms: Sequence[Room]) -> list[Wall]:
    """Walls along the outer rectangle's sides, except where a void (outside floor) meets it."""
    corners = [(0.0, 0.0), (width, 0.0), (width, height), (0.0, height)]
    walls = []
    for a, b in zip(corners, corners[1:] + corners[:1], strict=True):
        covered = _floor_along(a, b, [r.rect for r in rooms if not r.is_void])
        if covered == [(0.0, 1.0)]:
            walls.append(Wall(a, b, cfg.outer_wall_thickness_m, cfg.wall_height_m))
            continue
        for t0, t1 in covered:
            ends = [tuple(_round(p + t * (q - p), cfg.coordinate_decimals)
                          for p, q in zip(a, b, strict=True)) for t in (t0, t1)]
            walls.append(Wall(ends[0], ends[1],  # type: ignore[arg-type]
                              cfg.outer_wall_thickness_m, cfg.wall_height_m))
    return walls


def _floor_along(a: tuple[float, float], b: tuple[float, float],
                 floor: Sequence[Rect]) -> list[tuple[float, float]]:
    """The merged stretches ``(t0, t1)`` (fractions from ``a`` to ``b``) of the outer side ``a``-
    ``b`` that a floor rectangle touches."""
    vertical = abs(a[0] - b[0]) < EPS_M
    at, start, end = (a[0], a[1], b[1]) if vertical else (a[1], a[0], b[0])
    spans = []
    for r in floor:
        lo_edge, hi_edge, lo, hi = (r.x0, r.x1, r.y0, r.y1) if vertical else (r.y0, r.y1, r.x0,
                                                                               r.x1)
        if abs(lo_edge - at) < EPS_M or abs(hi_edge - at) < EPS_M:
            t = sorted(((lo - start) / (end - start), (hi - start) / (end - start)))
            spans.append((max(t[0], 0.0), min(t[1], 1.0)))
    merged: list[tuple[float, float]] = []
    for t0, t1 in sorted(spans):
        if merged and t0 <= merged[-1][1] + EPS_M:
            merged[-1] = (merged[-1][0], max(merged[-1][1], t1))
        else:
            merged.append((t0, t1))
    return [(round(t0, 9), round(t1, 9)) for t0, t1 in merged]


def _partitions(rng: np.random.Generator, cfg: OfficeGeneratorConfig,
                boundaries: Sequence[_Boundary], kinds: Sequence[str]) -> _Partitions:
    """Partition walls (with their doorways) and the areas furniture must keep clear."""
    walls: list[Wall] = []
    keepouts: list[Rect] = []
    t = cfg.partition_thickness_m
    half_door = cfg.doorway_width_m / 2

    def wall(b: _Boundary, lo: float, hi: float) -> Wall:
        start, end = (tuple(_round(v, cfg.coordinate_decimals) for v in b.point(at))
                      for at in (lo, hi))
        return Wall(start, end, t, cfg.wall_height_m)  # type: ignore[arg-type]

    for b, kind in zip(boundaries, kinds, strict=True):
        if kind == "none":
            continue
        if kind == "open":
            keepouts.append(b.band(b.lo, b.hi, cfg.group_clearance_m / 2))
        elif kind == "screen":
            lo, hi = b.lo + cfg.screen_gap_m, b.hi - cfg.screen_gap_m
            walls.append(replace(wall(b, lo + t / 2, hi - t / 2), height_m=cfg.screen_height_m))
            reach = cfg.screen_gap_m + cfg.doorway_keepout_margin_m
            keepouts += [b.band(b.lo, b.lo + reach, cfg.doorway_keepout_m),
                         b.band(b.hi - reach, b.hi, cfg.doorway_keepout_m)]
        elif kind == "solid":
            walls.append(wall(b, b.lo, b.hi))
        else:
            margin = cfg.door_jamb_m + half_door
            centre = uniform_step(rng, b.lo + margin, b.hi - margin, cfg.cut_step_m)
            # A wall's box reaches half a thickness past its end: stop short so the gap stays clear.
            walls += [wall(b, b.lo, centre - half_door - t / 2),
                      wall(b, centre + half_door + t / 2, b.hi)]
            reach = half_door + cfg.doorway_keepout_margin_m
            keepouts.append(b.band(centre - reach, centre + reach, cfg.doorway_keepout_m))
    return _Partitions(tuple(walls), tuple(keepouts))


def _interior(cfg: OfficeGeneratorConfig, rect: Rect, width: float, height: float) -> Rect:
    """A room's floor inside the faces of its walls."""
    outer, inner = cfg.outer_wall_thickness_m / 2, cfg.partition_thickness_m / 2

    def inset(at: float, edge: float) -> float:
        return outer if abs(at - edge) < EPS_M else inner

    return Rect(rect.x0 + inset(rect.x0, 0.0), rect.y0 + inset(rect.y0, 0.0),
                rect.x1 - inset(rect.x1, width), rect.y1 - inset(rect.y1, height))


# --------------------------------------------------------------------------------------------------
# Furniture groups, built in a local frame whose -y side is the group's back


@dataclass(frozen=True)
class _Part:
    """One piece of a furniture group in the group's frame; heading = ``quarter_turns`` x 90 deg."""

    category: str
    x: float
    y: float
    quarter_turns: int
    size: tuple[float, float, float]

    def turned(self, turns: int) -> _Part:
        """The part after turning the whole group ``turns`` x 90 degrees counter-clockwise."""
        x, y = self.x, self.y
        for _ in range(turns % 4):
            x, y = -y, x
        return replace(self, x=x, y=y, quarter_turns=(self.quarter_turns + turns) % 4)

    def rect(self) -> Rect:
        half_l, half_w = self.size[0] / 2, self.size[1] / 2
        if self.quarter_turns % 2:
            half_l, half_w = half_w, half_l
        return Rect(self.x - half_l, self.y - half_w, self.x + half_l, self.y + half_w)


_QUARTER_YAWS = (0.0, math.pi / 2, math.pi, -math.pi / 2)
"""Yaw of 0-3 quarter turns, in (-pi, pi]."""

# Headings of a chair that faces its table from the table's +x, -x, +y or -y side.
_FACING_TABLE = {"+x": 2, "-x": 0, "+y": 3, "-y": 1}


@dataclass(frozen=True)
class _Request:
    """A furniture group to place: its parts, whether it stands against a wall, and its kind."""

    parts: tuple[_Part, ...]
    against_wall: bool
    is_obstacle: bool = False
    fallback: _Request | None = None
    """What to try instead when the group does not fit (a smaller group, or one at a wall)."""


class _Sampler:
    """Sizes and offsets drawn from the generator's ranges, rounded to ``size_step_m``."""

    def __init__(self, rng: np.random.Generator, cfg: OfficeGeneratorConfig) -> None:
        self.rng = rng
        self.cfg = cfg

    def __call__(self, span: Range) -> float:
        return uniform_step(self.rng, span[0], span[1], self.cfg.size_step_m)

    def chance(self, probability: float) -> bool:
        return bool(self.rng.random() < probability)


def _desk_group(draw: _Sampler, pair: bool) -> tuple[_Part, ...]:
    """A desk with its back at y = 0 and an office chair in front (+y), facing it; or two such."""
    cfg = draw.cfg
    size = (draw(cfg.desk_length_m), draw(cfg.desk_width_m), cfg.desk_height_m)
    jitter = (-cfg.office_chair_jitter_m, cfg.office_chair_jitter_m)
    chair_y = size[1] + draw(cfg.office_chair_offset_m)
    parts = [_Part("office_desk", 0.0, size[1] / 2, 0, size),
             _Part("office_chair", draw(jitter), chair_y, 3, cfg.office_chair_size_m)]
    if pair:
        other_y = -size[1] - draw(cfg.office_chair_offset_m)
        parts += [_Part("office_desk", 0.0, -size[1] / 2, 2, size),
                  _Part("office_chair", draw(jitter), other_y, 1, cfg.office_chair_size_m)]
    return tuple(parts)


def _breakfast_group(draw: _Sampler, against_wall: bool) -> tuple[_Part, ...]:
    """A breakfast table with 2-4 chairs around, facing it; none on its back when at a wall."""
    cfg = draw.cfg
    length = draw(cfg.breakfast_table_length_m)
    size = (length, draw((length * cfg.breakfast_table_aspect[0],
                          length * cfg.breakfast_table_aspect[1])), cfg.breakfast_table_height_m)
    lo, hi = cfg.breakfast_chairs
    count = int(draw.rng.integers(lo, min(hi, 3 if against_wall else 4) + 1))
    across = "+y" if not against_wall and draw.rng.integers(2) else "+x"  # axis of a chair pair
    pairs = {"+x": ["+x", "-x"], "+y": ["+y", "-y"]}
    sides = {1: [across], 2: pairs[across], 3: ["+x", "-x", "+y"], 4: ["+x", "-x", "+y", "-y"]}
    table_y = size[1] / 2
    parts = [_Part("breakfast_table", 0.0, table_y, 0, size)]
    for side in sides[count]:
        reach = (size[0] if side[1] == "x" else size[1]) / 2 + draw(cfg.breakfast_chair_offset_m)
        sign = 1.0 if side[0] == "+" else -1.0
        x, y = (sign * reach, table_y) if side[1] == "x" else (0.0, table_y + sign * reach)
        parts.append(_Part("breakfast_chair", x, y, _FACING_TABLE[side],
                           cfg.breakfast_chair_size_m))
    return tuple(parts)


def _lounge_group(draw: _Sampler) -> tuple[_Part, ...]:
    """A sofa with its back at y = 0 facing +y, a coffee table in front, maybe a second sofa."""
    cfg = draw.cfg
    sofa = (draw(cfg.sofa_length_m), draw(cfg.sofa_width_m), cfg.sofa_height_m)
    table = (draw(cfg.coffee_table_length_m), draw(cfg.coffee_table_width_m),
             cfg.coffee_table_height_m)
    table_near = sofa[1] + draw(cfg.coffee_table_gap_m)
    parts = [_Part("sofa", 0.0, sofa[1] / 2, 0, sofa),
             _Part("coffee_table", 0.0, table_near + table[1] / 2, 0, table)]
    if draw.chance(cfg.second_sofa_probability):
        other_back = table_near + table[1] + draw(cfg.coffee_table_gap_m) + sofa[1]
        parts.append(_Part("sofa", 0.0, other_back - sofa[1] / 2, 2, sofa))
    return tuple(parts)


def _obstacle_group(draw: _Sampler) -> tuple[_Part, ...]:
    cfg = draw.cfg
    size = (draw(cfg.obstacle_length_m), draw(cfg.obstacle_width_m), draw(cfg.obstacle_height_m))
    return (_Part(OBSTACLE, 0.0, size[1] / 2, 0, size),)


def _room_requests(draw: _Sampler, functions: Sequence[str], room: Room,
                   interior: Rect) -> list[_Request]:
    """The furniture groups wanted in one room, largest first, cabinets last (none in a void)."""
    cfg = draw.cfg
    wanted: list[_Request] = []
    if room.is_void:
        return wanted
    if "lounge" in functions:
        lounge = _lounge_group(draw)
        at_wall = _Request(lounge, against_wall=True,
                           fallback=_Request(lounge[:2], against_wall=True)  # one sofa only
                           if len(lounge) > 2 else None)
        free = draw.chance(1 - cfg.wall_placement_probability)
        wanted.append(_Request(lounge, against_wall=False, fallback=at_wall) if free else at_wall)
    if "kitchen" in functions:
        at_wall = _Request(_breakfast_group(draw, against_wall=True), against_wall=True)
        free = draw.chance(1 - cfg.breakfast_wall_probability)
        wanted.append(_Request(_breakfast_group(draw, against_wall=False), against_wall=False,
                               fallback=at_wall) if free else at_wall)
    if "office" in functions:
        desks = int(np.clip(interior.area // cfg.desk_area_per_group_m2, 1,
                            cfg.max_desk_groups_per_room))
        for _ in range(desks):
            single = _desk_group(draw, pair=False)
            at_wall = _Request(single, against_wall=True)
            if draw.chance(cfg.desk_pair_probability):
                pair = _Request(_desk_group(draw, pair=True), against_wall=False, fallback=at_wall)
                wanted.append(pair)
            elif draw.chance(cfg.wall_placement_probability):
                wanted.append(at_wall)
            else:
                wanted.append(_Request(single, against_wall=False, fallback=at_wall))
    lo, hi = cfg.obstacles_per_corridor if room.is_corridor else cfg.obstacles_per_room
    for _ in range(int(draw.rng.integers(lo, hi + 1))):
        wall = room.is_corridor or draw.chance(cfg.obstacle_against_wall_probability)
        wanted.append(_Request(_obstacle_group(draw), wall, is_obstacle=True))
    return wanted


def _room_functions(rng: np.random.Generator, cfg: OfficeGeneratorConfig,
                    rooms: Sequence[Room]) -> list[list[str]]:
    """What each room is furnished as; every function appears at least once when rooms allow."""
    functions: list[list[str]] = [[] for _ in rooms]
    usable = [i for i, room in enumerate(rooms) if not (room.is_corridor or room.is_void)]
    order = [usable[k] for k in rng.permutation(len(usable))]
    weights = np.asarray(cfg.room_function_weights, dtype=np.float64)
    for n, index in enumerate(order):
        if n < len(ROOM_FUNCTIONS):
            functions[index].append(ROOM_FUNCTIONS[n])
        else:
            pick = rng.choice(len(weights), p=weights / weights.sum())
            functions[index].append(ROOM_FUNCTIONS[pick])
    for n in range(len(order), len(ROOM_FUNCTIONS)):  # fewer rooms than functions: share them
        if order:
            functions[order[n % len(order)]].append(ROOM_FUNCTIONS[n])
    return functions


# --------------------------------------------------------------------------------------------------
# Placement


@dataclass(frozen=True)
class _Placed:
    objects: tuple[SceneObject, ...]
    rect: Rect
    is_obstacle: bool


def _along(rng: np.random.Generator, cfg: OfficeGeneratorConfig, lo: float,
           hi: float) -> float | None:
    """A shift in [lo, hi]: flush with an end, or at least ``group_clearance_m`` from both ends."""
    span = hi - lo
    if span < -EPS_M:
        return None
    if span < cfg.group_clearance_m:
        return lo if span < EPS_M else None
    value = uniform_step(rng, lo, hi, cfg.size_step_m)
    if value - lo < cfg.group_clearance_m:
        return lo
    return hi if hi - value < cfg.group_clearance_m else value


def _wall_shift(rng: np.random.Generator, cfg: OfficeGeneratorConfig, box: Rect, room: Rect,
                turns: int) -> tuple[float, float] | None:
    """The shift that puts a group's back (turned ``turns`` quarter turns) flush with a wall."""
    c = cfg.group_clearance_m
    if turns % 2 == 0:  # back against the south (turns 0) or north (turns 2) wall
        dy = room.y0 - box.y0 if turns == 0 else room.y1 - box.y1
        front_gap = (room.y1 - box.y1 - dy) if turns == 0 else (box.y0 + dy - room.y0)
        dx = _along(rng, cfg, room.x0 - box.x0, room.x1 - box.x1)
    else:  # back against the east (turns 1) or west (turns 3) wall
        dx = room.x1 - box.x1 if turns == 1 else room.x0 - box.x0
        front_gap = (box.x0 + dx - room.x0) if turns == 1 else (room.x1 - box.x1 - dx)
        dy = _along(rng, cfg, room.y0 - box.y0, room.y1 - box.y1)
    if dx is None or dy is None or front_gap < c - EPS_M:
        return None
    return (dx, dy)


def _free_shift(rng: np.random.Generator, cfg: OfficeGeneratorConfig, box: Rect,
                room: Rect) -> tuple[float, float] | None:
    """A shift that keeps a free-standing group ``group_clearance_m`` from every wall."""
    inner = room.expanded(-cfg.group_clearance_m)
    lo_x, hi_x = inner.x0 - box.x0, inner.x1 - box.x1
    lo_y, hi_y = inner.y0 - box.y0, inner.y1 - box.y1
    if hi_x < lo_x or hi_y < lo_y:
        return None
    return (uniform_step(rng, lo_x, hi_x, cfg.size_step_m),
            uniform_step(rng, lo_y, hi_y, cfg.size_step_m))


def _place(rng: np.random.Generator, cfg: OfficeGeneratorConfig, request: _Request, room: Rect,
           taken: Sequence[_Placed], keepouts: Sequence[Rect]) -> _Placed | None:
    """Try random headings and positions for a group until one fits, or give up."""
    for _ in range(cfg.placement_attempts):
        turns = int(rng.integers(4))
        parts = [p.turned(turns) for p in request.parts]
        box = _union(p.rect() for p in parts)
        shift = (_wall_shift(rng, cfg, box, room, turns) if request.against_wall
                 else _free_shift(rng, cfg, box, room))
        if shift is None:
            continue
        placed = box.shifted(*shift)
        if any(placed.overlaps(k) for k in keepouts):
            continue
        if any(placed.expanded(cfg.group_clearance_m).overlaps(t.rect) for t in taken):
            continue
        objects = tuple(_scene_object(p, *shift, cfg.coordinate_decimals) for p in parts)
        return _Placed(objects, placed, request.is_obstacle)
    return None


def _union(rects: Iterable[Rect]) -> Rect:
    rects = list(rects)
    return Rect(min(r.x0 for r in rects), min(r.y0 for r in rects),
                max(r.x1 for r in rects), max(r.y1 for r in rects))


def _scene_object(part: _Part, dx: float, dy: float, decimals: int) -> SceneObject:
    return SceneObject(
        category=part.category,
        position=(_round(part.x + dx, decimals), _round(part.y + dy, decimals)),
        size=tuple(_round(v, decimals) for v in part.size),  # type: ignore[arg-type]
        yaw=_QUARTER_YAWS[part.quarter_turns % 4],
    )


def _round(value: float, decimals: int) -> float:
    return round(float(value), decimals) + 0.0  # + 0.0 turns -0.0 into 0.0


# --------------------------------------------------------------------------------------------------
# Connectivity, repair and the start


@dataclass(frozen=True)
class _Reach:
    """The robot's view of a layout on the check raster."""

    ok: bool
    main_region: np.ndarray
    """Bool H x W: the largest region of cells the robot's centre can reach."""
    clearance_m: np.ndarray
    """Float H x W: distance from each cell centre to the nearest occupied cell centre."""


def _reach(cfg: OfficeGeneratorConfig, layout: Scene, voids: Sequence[Rect] = ()) -> _Reach:
    """Whether the open floor of ``layout`` is one region for the robot.

    Open floor is the floor outside walls and furniture footprints; eroded by the robot radius it
    must form one main region (other pockets at most ``max_island_area_m2``) whose swept area
    covers ``min_swept_fraction`` of the open floor around it. Pockets under a table top that its
    chairs close off are not open floor: the lidar sees them between the legs, the robot does not
    drive there. Voids (``voids``: outside an L- or U-shaped building) are not floor.
    """
    grid = GridGeometry.from_bounds(layout.bounds, cfg.raster_resolution_m)
    open_floor = ~footprint_occupancy(layout, grid) & ~_cells_in(grid, voids)
    cspace = configuration_space(open_floor, grid, cfg.robot_radius_m)
    count, labels = cv2.connectedComponents(cspace.astype(np.uint8), connectivity=8)
    if count < 2:
        return _Reach(False, cspace, np.zeros(grid.shape))
    areas = np.bincount(labels[cspace], minlength=count)[1:] * grid.cell_area_m2
    main = int(np.argmax(areas))
    main_region = labels == main + 1
    seed_cell = tuple(int(v) for v in np.argwhere(main_region)[0])
    floor = component_of(open_floor, seed_cell)  # type: ignore[arg-type]
    swept = swept_area(main_region, grid, cfg.robot_radius_m) & floor
    swept_share = np.count_nonzero(swept) / max(np.count_nonzero(floor), 1)
    islands_small = bool(np.all(np.delete(areas, main) <= cfg.max_island_area_m2))
    lidar_free = ~occupied_at_height(layout, grid, cfg.lidar_height_m)
    clearance = cv2.distanceTransform(lidar_free.astype(np.uint8), cv2.DIST_L2,
                                      cv2.DIST_MASK_PRECISE) * grid.resolution_m
    return _Reach(islands_small and swept_share >= cfg.min_swept_fraction, main_region, clearance)


def _cells_in(grid: GridGeometry, rects: Sequence[Rect]) -> np.ndarray:
    """Bool H x W: the cells whose centres lie inside one of ``rects``."""
    xs = grid.origin_x_m + (np.arange(grid.width_cells) + 0.5) * grid.resolution_m
    ys = grid.origin_y_m + (np.arange(grid.height_cells) + 0.5) * grid.resolution_m
    inside = np.zeros(grid.shape, dtype=bool)
    for r in rects:
        inside |= (((ys > r.y0) & (ys < r.y1))[:, None] & ((xs > r.x0) & (xs < r.x1))[None, :])
    return inside


def _repair(cfg: OfficeGeneratorConfig, shell: Scene, placed: list[_Placed],
            voids: Sequence[Rect] = ()) -> tuple[list[_Placed], _Reach]:
    """Take groups out (the last-placed cabinet first, then the last group) until connected."""
    placed = list(placed)
    while True:
        reach = _reach(cfg, _with_objects(shell, placed), voids)
        if reach.ok:
            return placed, reach
        if not placed:
            raise RuntimeError(f"generated walls of {shell.name!r} do not connect; this is a bug")
        obstacles = [k for k, p in enumerate(placed) if p.is_obstacle]
        placed.pop(obstacles[-1] if obstacles else -1)


def _with_objects(shell: Scene, placed: Sequence[_Placed]) -> Scene:
    return replace(shell, objects=tuple(o for p in placed for o in p.objects))


def _pick_start(rng: np.random.Generator, cfg: OfficeGeneratorConfig, scene: Scene,
                reach: _Reach) -> Scene:
    """Put the robot on a cell of the main region with ``start_clearance_m`` around its disc."""
    grid = GridGeometry.from_bounds(scene.bounds, cfg.raster_resolution_m)
    roomy = reach.main_region & (reach.clearance_m >= cfg.robot_radius_m + cfg.start_clearance_m)
    cells = np.argwhere(roomy if roomy.any() else reach.main_region)
    for index in rng.permutation(len(cells)):
        x, y = grid.cell_to_world(cells[index])
        yaw = float(rng.uniform(-math.pi, math.pi))
        start = RobotStart(*(_round(v, cfg.coordinate_decimals) for v in (x, y, yaw)))
        candidate = replace(scene, robot_start=start)
        try:
            check_scene(candidate, f"<generated {scene.name}>")
        except ValueError:
            continue
        return candidate
    raise RuntimeError(f"no free start in generated scene {scene.name!r}; this is a bug")


# --------------------------------------------------------------------------------------------------
# The generator


def generate_office(seed: int | np.random.SeedSequence, config: OfficeGeneratorConfig | None = None,
                    name: str | None = None) -> Scene:
    """A procedural office; the same ``seed`` and ``config`` always give the same scene.

    Args:
        seed: seed of ``numpy.random.default_rng`` (an integer or a ``SeedSequence``), the only
            source of randomness.
        config: the generator's constants; :data:`GENERATOR_PRESETS` ``["train"]`` by default.
        name: the scene's name; ``office_<wall_style>_<seed>`` by default (``office_<wall_style>``
            for a ``SeedSequence``).

    Returns:
        A scene that passes :func:`rasls.scene.validation.check_scene`, with connected free floor.
    """
    cfg = config or GENERATOR_PRESETS["train"]
    rng = np.random.default_rng(seed)
    name = name or (f"office_{cfg.wall_style}_{seed}" if isinstance(seed, int)
                    else f"office_{cfg.wall_style}")
    width, height = (uniform_step(rng, *cfg.side_m, cfg.side_step_m) for _ in range(2))
    rooms, kinds, boundaries = _layout(rng, cfg, width, height)
    partitions = _partitions(rng, cfg, boundaries, kinds)
    shell = Scene(name=name, bounds=((0.0, 0.0), (width, height)),
                  walls=(*_outer_walls(cfg, width, height, rooms), *partitions.walls), objects=(),
                  robot_start=RobotStart(width / 2, height / 2))
    placed = _furnish(rng, cfg, rooms, partitions.keepouts, width, height)
    placed, reach = _repair(cfg, shell, placed, [r.rect for r in rooms if r.is_void])
    return _pick_start(rng, cfg, _with_objects(shell, placed), reach)


def _layout(rng: np.random.Generator, cfg: OfficeGeneratorConfig, width: float,
            height: float) -> tuple[list[Room], list[str], list[_Boundary]]:
    """Rooms, and how each shared boundary is built, drawn until all rooms connect."""
    for _ in range(cfg.layout_attempts):
        rooms = [replace(room, rect=room.rect.snapped())
                 for room in TILINGS[cfg.wall_style](rng, cfg, width, height)]
        boundaries = _boundaries(rooms)
        kinds = _connect(rng, cfg, rooms, boundaries)
        if kinds is not None:
            return rooms, kinds, boundaries
    raise RuntimeError(f"no connected {cfg.wall_style!r} layout of {width} x {height} m found in "
                       f"{cfg.layout_attempts} attempts; widen room_side_m or side_m")


def _furnish(rng: np.random.Generator, cfg: OfficeGeneratorConfig, rooms: Sequence[Room],
             keepouts: Sequence[Rect], width: float, height: float) -> list[_Placed]:
    """Furniture groups for every room, placed one by one.

    Rooms take turns: first every room's main group, then every room's second group, and so on
    (cabinets come last), so that small rooms are not filled before each has its main group. A
    group that fits nowhere in its room is tried in the other rooms, largest first, when no group
    of its kind stands anywhere yet (so every office has each layout habit where it can);
    otherwise it is left out.
    """
    draw = _Sampler(rng, cfg)
    interiors = [_interior(cfg, room.rect, width, height) for room in rooms]
    wanted = [_room_requests(draw, functions, room, interior)
              for room, interior, functions in zip(rooms, interiors,
                                                   _room_functions(rng, cfg, rooms), strict=True)]
    by_area = sorted((k for k, room in enumerate(rooms)
                      if not (room.is_corridor or room.is_void)),
                     key=lambda k: -interiors[k].area)
    placed: list[_Placed] = []
    for rank in range(max(map(len, wanted), default=0)):
        homeless = []
        for requests, interior in zip(wanted, interiors, strict=True):
            if rank < len(requests) and not _place_with_fallbacks(
                    rng, cfg, requests[rank], interior, placed, keepouts):
                homeless.append(requests[rank])
        for request in homeless:
            kind = request.parts[0].category
            if request.is_obstacle or any(o.category == kind for p in placed for o in p.objects):
                continue
            for k in by_area:
                if _place_with_fallbacks(rng, cfg, request, interiors[k], placed, keepouts):
                    break
    return placed


def _place_with_fallbacks(rng: np.random.Generator, cfg: OfficeGeneratorConfig,
                          request: _Request, interior: Rect, placed: list[_Placed],
                          keepouts: Sequence[Rect]) -> bool:
    """Place ``request`` (or its fallbacks, in turn) in ``interior``; append it to ``placed``."""
    attempt: _Request | None = request
    while attempt is not None:
        group = _place(rng, cfg, attempt, interior, placed, keepouts)
        if group is not None:
            placed.append(group)
            return True
        attempt = attempt.fallback
    return False


def generate_set(style: str, count: int, seed: int = 0) -> list[Scene]:
    """``count`` scenes of a preset style, seeds ``seed .. seed + count - 1``.

    Scenes are named ``office_<style>_<index>`` (index from 00), so a set written to a folder with
    one file per name is the same on every run.
    """
    cfg = generator_preset(style)
    return [generate_office(seed + i, cfg, name=f"office_{style}_{i:02d}") for i in range(count)]
