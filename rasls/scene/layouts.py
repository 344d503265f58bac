"""Room tilings of the office generator: how an office's floor is cut into rooms and corridors.

A tiling covers the outer rectangle ``[0, width] x [0, height]`` exactly with axis-aligned
rectangles (:class:`Room`): rooms to furnish, corridors, and voids (floor outside an L- or U-shaped
building). The generator (:mod:`rasls.scene.generator`) turns the stretches of boundary two rooms
share into walls, doorways, openings or free-standing screens, and furnishes the rooms.

Each wall style of :data:`TILINGS` is one function ``(rng, cfg, width, height) -> rooms``; all
lengths are metres, rounded to ``cfg.cut_step_m``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from itertools import pairwise
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from collections.abc import Callable

    from rasls.scene.generator import OfficeGeneratorConfig

EPS_M = 1e-6
"""Geometric comparisons tolerate this much floating-point noise."""
SNAP_DECIMALS = 9
"""Values rounded to a step are also rounded to this many decimals, dropping float noise."""

Range = tuple[float, float]

@dataclass(frozen=True)
class Rect:
    """An axis-aligned rectangle ``[x0, x1] x [y0, y1]`` in metres."""

    x0: float
    y0: float
    x1: float
    y1: float

    @property
    def width(self) -> float:
        return self.x1 - self.x0

    @property
    def height(self) -> float:
        return self.y1 - self.y0

    @property
    def area(self) -> float:
        return self.width * self.height

    def shifted(self, dx: float, dy: float) -> Rect:
        return Rect(self.x0 + dx, self.y0 + dy, self.x1 + dx, self.y1 + dy)

    def expanded(self, margin: float) -> Rect:
        return Rect(self.x0 - margin, self.y0 - margin, self.x1 + margin, self.y1 + margin)

    def overlaps(self, other: Rect) -> bool:
        """Whether the two share more than a boundary."""
        return (self.x0 < other.x1 - EPS_M and other.x0 < self.x1 - EPS_M
                and self.y0 < other.y1 - EPS_M and other.y0 < self.y1 - EPS_M)

    def transposed(self) -> Rect:
        return Rect(self.y0, self.x0, self.y1, self.x1)

    def mirrored_x(self, width: float) -> Rect:
        return Rect(width - self.x1, self.y0, width - self.x0, self.y1)

    def mirrored_y(self, height: float) -> Rect:
        return Rect(self.x0, height - self.y1, self.x1, height - self.y0)

    def snapped(self) -> Rect:
        """The rectangle with float noise rounded away (to ``SNAP_DECIMALS`` decimals)."""
        return Rect(*(round(v, SNAP_DECIMALS) for v in (self.x0, self.y0, self.x1, self.y1)))



@dataclass(frozen=True)
class Room:
    """One rectangle of a tiling: a room, a corridor, or a void (outside the building's floor)."""

    rect: Rect
    is_corridor: bool = False
    is_void: bool = False




# --------------------------------------------------------------------------------------------------
# Rooms


def _split(rng: np.random.Generator, cfg: OfficeGeneratorConfig, length: float) -> list[float]:
    """Cut positions ``[0, ..., length]`` splitting ``length`` into rooms of preferred sides."""
    lo, hi = cfg.room_side_m
    most = max(1, math.floor(length / lo))
    least = min(most, max(1, math.ceil(length / hi)))
    count = int(rng.integers(least, most + 1))
    for _ in range(cfg.layout_attempts):  # redraw rooms longer than preferred, while that helps
        shares = rng.dirichlet(np.full(count, cfg.room_size_concentration))
        sizes = lo + shares * (length - count * lo)
        if sizes.max() <= hi or count * hi < length:
            break
    cuts = np.round(np.round(np.cumsum(sizes)[:-1] / cfg.cut_step_m) * cfg.cut_step_m,
                    SNAP_DECIMALS)
    return [0.0, *(float(c) for c in cuts), float(length)]


def _span(lo: float, hi: float, outer_lo: float, outer_hi: float) -> Range:
    """``[lo, hi]`` narrowed to ``[outer_lo, outer_hi]`` if they overlap, else the outer range."""
    narrowed = (max(lo, outer_lo), min(hi, outer_hi))
    return narrowed if narrowed[0] <= narrowed[1] else (outer_lo, outer_hi)


def uniform_step(rng: np.random.Generator, lo: float, hi: float, step: float) -> float:
    """A uniform draw from [lo, hi] rounded to ``step`` (and kept inside the range)."""
    value = round(round(float(rng.uniform(lo, hi)) / step) * step, SNAP_DECIMALS)
    return min(max(value, lo), hi)


def _grid_rooms(rng: np.random.Generator, cfg: OfficeGeneratorConfig, width: float,
                height: float) -> list[Room]:
    """Rooms on an aligned grid; sometimes one band of it is a corridor along the long side."""
    along_y = height > width
    if along_y:
        width, height = height, width
    lo = cfg.room_side_m[0]
    room_bands = height - cfg.corridor_width_m
    with_corridor = rng.random() < cfg.corridor_probability and room_bands >= 2 * lo
    xs = _split(rng, cfg, width)
    rooms: list[Room] = []
    if with_corridor:
        low, high = _span(room_bands - cfg.room_side_m[1], cfg.room_side_m[1], lo, room_bands - lo)
        y_low = uniform_step(rng, low, high, cfg.cut_step_m)
        y_high = y_low + cfg.corridor_width_m
        bands = [[y_low - y for y in reversed(_split(rng, cfg, y_low))],
                 [y_high + y for y in _split(rng, cfg, height - y_high)]]
        rooms.append(Room(Rect(0.0, y_low, width, y_high), is_corridor=True))
    else:
        bands = [_split(rng, cfg, height)]
    for ys in bands:
        rooms += [Room(Rect(x0, y0, x1, y1))
                  for y0, y1 in pairwise(ys)
                  for x0, x1 in pairwise(xs)]
    if along_y:
        rooms = [replace(room, rect=room.rect.transposed()) for room in rooms]
    return rooms


def _l_corridor_rooms(rng: np.random.Generator, cfg: OfficeGeneratorConfig, width: float,
                      height: float) -> list[Room]:
    """An L-shaped corridor with a strip of rooms on its outside and a block of rooms inside it.

    Canonical shape (then mirrored at random): a vertical arm rising from the bottom wall at
    ``x in [xc, xc + w]`` and a horizontal arm running from it to the right wall at
    ``y in [yc, yc + w]``; rooms fill the left strip, the top strip and the bottom-right block.
    """
    w = cfg.corridor_width_m
    lo, hi = cfg.room_side_m
    xc = uniform_step(rng, *_span(lo, hi, lo, width - w - lo), cfg.cut_step_m)
    yc = uniform_step(rng, *_span(height - w - hi, hi, lo, height - w - lo), cfg.cut_step_m)
    rooms = [Room(Rect(xc, 0.0, xc + w, yc + w), is_corridor=True),
             Room(Rect(xc + w, yc, width, yc + w), is_corridor=True)]
    left = _split(rng, cfg, height)
    rooms += [Room(Rect(0.0, y0, xc, y1)) for y0, y1 in pairwise(left)]
    top = [xc + x for x in _split(rng, cfg, width - xc)]
    rooms += [Room(Rect(x0, yc + w, x1, height)) for x0, x1 in pairwise(top)]
    block_x = [xc + w + x for x in _split(rng, cfg, width - xc - w)]
    block_y = _split(rng, cfg, yc)
    rooms += [Room(Rect(x0, y0, x1, y1))
              for y0, y1 in pairwise(block_y)
              for x0, x1 in pairwise(block_x)]
    flip_x, flip_y = (bool(v) for v in rng.integers(2, size=2))  # which corner the L turns at
    if flip_x:
        rooms = [replace(r, rect=r.rect.mirrored_x(width)) for r in rooms]
    if flip_y:
        rooms = [replace(r, rect=r.rect.mirrored_y(height)) for r in rooms]
    return rooms


def _shifted(rooms: list[Room], dx: float, dy: float) -> list[Room]:
    return [replace(room, rect=room.rect.shifted(dx, dy).snapped()) for room in rooms]


def _mirrored_at_random(rng: np.random.Generator, rooms: list[Room], width: float,
                        height: float) -> list[Room]:
    """The tiling mirrored in x and/or y, each with probability one half."""
    flip_x, flip_y = (bool(v) for v in rng.integers(2, size=2))
    if flip_x:
        rooms = [replace(r, rect=r.rect.mirrored_x(width)) for r in rooms]
    if flip_y:
        rooms = [replace(r, rect=r.rect.mirrored_y(height)) for r in rooms]
    return rooms


def _hallway_rooms(rng: np.random.Generator, cfg: OfficeGeneratorConfig, width: float,
                   height: float) -> list[Room]:
    """Private offices along straight hallways on the long axis.

    The short side is cut into bands of at most two rooms' depth and a hallway each; a band has
    rooms on both sides of its hallway when it fits two rooms, on one side otherwise, so every
    office opens onto a hallway. Several hallways meet a cross hallway at one end; a single one
    ends, with ``end_room_probability``, in a room across the whole short side.
    """
    along_y = height > width
    if along_y:
        width, height = height, width
    w = cfg.corridor_width_m
    lo, hi = cfg.room_side_m
    bands = max(1, min(math.ceil(height / (2 * hi + w)), math.floor(height / (2 * lo + w))))
    end = 0.0
    if bands > 1:
        end = w
    elif width >= 3 * lo and rng.random() < cfg.end_room_probability:
        end = uniform_step(rng, *_span(lo, hi, lo, width - 2 * lo), cfg.cut_step_m)
    length = width - end
    cuts = [round(round(height * k / bands / cfg.cut_step_m) * cfg.cut_step_m, SNAP_DECIMALS)
            for k in range(bands + 1)]
    rooms: list[Room] = []
    for band_y0, band_y1 in pairwise(cuts):
        depth = band_y1 - band_y0
        if depth >= 2 * lo + w:
            y0 = band_y0 + uniform_step(rng, *_span(lo, hi, lo, depth - w - lo), cfg.cut_step_m)
        else:
            y0 = band_y0 if rng.integers(2) else band_y1 - w
        rooms.append(Room(Rect(0.0, y0, length, y0 + w), is_corridor=True))
        for side_lo, side_hi in ((band_y0, y0), (y0 + w, band_y1)):
            if side_hi - side_lo > EPS_M:
                rooms += [Room(Rect(x0, side_lo, x1, side_hi))
                          for x0, x1 in pairwise(_split(rng, cfg, length))]
    if end > 0:
        rooms.append(Room(Rect(length, 0.0, width, height), is_corridor=bands > 1))
    rooms = _mirrored_at_random(rng, rooms, width, height)
    if along_y:
        rooms = [replace(room, rect=room.rect.transposed()) for room in rooms]
    return rooms


def _ring_span(rng: np.random.Generator, cfg: OfficeGeneratorConfig,
               length: float) -> tuple[float, float]:
    """Where the ring corridor's outer edges lie along one axis of ``length``.

    Each end gets a strip of rooms (of a room's depth) outside the ring with
    ``ring_strip_probability`` when the island inside the ring keeps at least a room's side.
    """
    w = cfg.corridor_width_m
    lo, hi = cfg.room_side_m
    ends = [0.0, 0.0]
    for side in (0, 1):
        spare = length - sum(ends) - 2 * w - lo
        if spare >= lo and rng.random() < cfg.ring_strip_probability:
            ends[side] = uniform_step(rng, *_span(lo, hi, lo, spare), cfg.cut_step_m)
    return ends[0], length - ends[1]


def _ring_rooms(rng: np.random.Generator, cfg: OfficeGeneratorConfig, width: float,
                height: float) -> list[Room]:
    """An island block of rooms with a corridor all around it (a loop), maybe rooms outside it.

    The ring is four corridor pieces around the island ``[x0 + w, x1 - w] x [y0 + w, y1 - w]``;
    strips of rooms fill the space between the ring and the outer walls where there is one (the
    bottom and top strips span the whole width, the side strips the ring's height).
    """
    w = cfg.corridor_width_m
    x0, x1 = _ring_span(rng, cfg, width)
    y0, y1 = _ring_span(rng, cfg, height)
    rooms = [Room(Rect(x0, y0, x1, y0 + w), is_corridor=True),
             Room(Rect(x0, y1 - w, x1, y1), is_corridor=True),
             Room(Rect(x0, y0 + w, x0 + w, y1 - w), is_corridor=True),
             Room(Rect(x1 - w, y0 + w, x1, y1 - w), is_corridor=True)]
    for lo_y, hi_y in ((0.0, y0), (y1, height)):  # bottom and top strips
        if hi_y - lo_y > EPS_M:
            rooms += [Room(Rect(a, lo_y, b, hi_y)) for a, b in pairwise(_split(rng, cfg, width))]
    for lo_x, hi_x in ((0.0, x0), (x1, width)):  # side strips
        if hi_x - lo_x > EPS_M:
            rooms += [Room(Rect(lo_x, y0 + a, hi_x, y0 + b))
                      for a, b in pairwise(_split(rng, cfg, y1 - y0))]
    island = Rect(x0 + w, y0 + w, x1 - w, y1 - w)
    xs, ys = _split(rng, cfg, island.width), _split(rng, cfg, island.height)
    rooms += [Room(Rect(island.x0 + a, island.y0 + c, island.x0 + b, island.y0 + d))
              for c, d in pairwise(ys) for a, b in pairwise(xs)]
    return rooms


def _l_u_floor_rooms(rng: np.random.Generator, cfg: OfficeGeneratorConfig, width: float,
                     height: float) -> list[Room]:
    """An L- or U-shaped floor: a notch of ``notch_side_m`` cut from a corner (L) or from the
    middle of a side (U, with ``u_shape_probability`` where the side fits it); the floor's
    rectangular pieces (a base band and one or two arms) are tiled as ``grid`` offices.
    """
    turned = bool(rng.integers(2))  # the notch in a side wall instead of the top wall
    if turned:
        width, height = height, width
    lo = cfg.room_side_m[0]
    n_lo, n_hi = cfg.notch_side_m
    step = cfg.cut_step_m
    u_shape = width >= 2 * lo + n_lo and rng.random() < cfg.u_shape_probability
    arms = 2 * lo if u_shape else lo
    nx = uniform_step(rng, *_span(n_lo, n_hi, n_lo, width - arms), step)
    ny = uniform_step(rng, *_span(n_lo, n_hi, n_lo, height - lo), step)
    left = uniform_step(rng, lo, width - lo - nx, step) if u_shape else width - nx
    base = height - ny
    notch = Rect(left, base, left + nx, height).snapped()
    pieces = [Rect(0.0, 0.0, width, base), Rect(0.0, base, left, height)]
    if u_shape:
        pieces.append(Rect(left + nx, base, width, height))
    rooms = [Room(notch, is_void=True)]
    for piece in pieces:
        rooms += _shifted(_grid_rooms(rng, cfg, piece.width, piece.height), piece.x0, piece.y0)
    rooms = _mirrored_at_random(rng, rooms, width, height)
    if turned:
        rooms = [replace(room, rect=room.rect.transposed()) for room in rooms]
    return rooms


TILINGS: dict[str, Callable[..., list[Room]]] = {
    "grid": _grid_rooms,
    "l_corridor": _l_corridor_rooms,
    "hallway": _hallway_rooms,
    "ring": _ring_rooms,
    "l_u_floor": _l_u_floor_rooms,
}
"""The tiling function of each wall style."""

WALL_STYLES: tuple[str, ...] = tuple(TILINGS)
"""Partition topologies the generator knows."""


def least_side_m(cfg: OfficeGeneratorConfig) -> tuple[float, str]:
    """The shortest outer side a wall style can tile with ``cfg``'s rooms, and what it must fit."""
    lo, w = cfg.room_side_m[0], cfg.corridor_width_m
    return {
        "grid": (2 * lo, "two rooms"),
        "l_corridor": (2 * lo + w, "two rooms and the corridor"),
        "hallway": (lo + w, "a room and the hallway"),
        "ring": (lo + 2 * w, "a room and the ring corridor on both sides"),
        "l_u_floor": (lo + cfg.notch_side_m[0], "a room and the notch"),
    }[cfg.wall_style]

