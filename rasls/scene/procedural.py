"""Procedural training offices: a new generated office for every episode, and the test offices.

Layouts (:data:`LAYOUTS`) are named generator settings: the two embedded styles' wall
topologies (``grid``, ``l_corridor``) and ``open_plan`` (free-standing screens), ``hallway``
(private offices along a hallway), ``ring`` (an island block inside a corridor loop),
``l_u_floor`` (an L- or U-shaped floor) and ``crowded`` (a small, densely furnished office).

Seeds are kept apart by construction. Every procedural or test office is generated from a
``numpy.random.SeedSequence`` whose spawn key starts with its domain (:data:`SEED_DOMAINS`):
``(0, episode)`` with the environment's seed as entropy for the training stream, ``(1, index)``
with :data:`TEST_ENTROPY` for the test offices. Two seed sequences with different spawn keys are
different inputs to numpy's seeding hash, so the training stream never regenerates a test office,
whatever the environment seed; and neither meets the embedded offices, which were generated from
plain integer seeds (spawn key ``()``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from rasls.config import MappingConfig, is_finite_number, require
from rasls.scene.generator import OfficeGeneratorConfig, generate_office
from rasls.scene.layouts import Range, uniform_step
from rasls.scene.model import Point2, Scene

# --------------------------------------------------------------------------------------------------
# Layouts


@dataclass(frozen=True)
class Layout:
    """A named kind of office: generator settings and the least furniture density it gets.

    ``generator.side_m`` is the layout's own range of outer sides (metres); an office draws its
    sides from that range intersected with the configured :attr:`ProceduralConfig.size_m`.
    """

    generator: OfficeGeneratorConfig
    min_density: float = 0.0
    """The office is furnished at least this densely (in [0, 1]), whatever the drawn density."""


MIN_OFFICE_SIDE_M = 6.0
"""The smallest outer side a procedural office may have (every layout tiles it)."""
MAX_OFFICE_SIDE_M = MappingConfig().map_size_m[0]
"""The largest outer side by default: the belief map's side."""
_FULL_SIDES: Range = (MIN_OFFICE_SIDE_M, 16.0)

LAYOUTS: dict[str, Layout] = {
    "grid": Layout(OfficeGeneratorConfig(side_m=_FULL_SIDES)),
    "l_corridor": Layout(OfficeGeneratorConfig(wall_style="l_corridor", side_m=_FULL_SIDES,
                                               room_side_m=(2.2, 5.0))),
    "open_plan": Layout(OfficeGeneratorConfig(
        side_m=_FULL_SIDES, room_side_m=(3.0, 5.0), corridor_probability=0.0,
        open_partition_probability=1.0, extra_open_probability=0.85, screen_probability=0.6,
        extra_doorway_probability=0.3)),
    "hallway": Layout(OfficeGeneratorConfig(
        wall_style="hallway", side_m=_FULL_SIDES, room_side_m=(2.6, 4.0), corridor_width_m=1.8,
        extra_doorway_probability=0.1, open_partition_probability=0.0,
        room_function_weights=(0.8, 0.1, 0.1))),
    "ring": Layout(OfficeGeneratorConfig(wall_style="ring", side_m=_FULL_SIDES,
                                         room_side_m=(2.5, 5.0), corridor_width_m=1.4)),
    "l_u_floor": Layout(OfficeGeneratorConfig(wall_style="l_u_floor", side_m=_FULL_SIDES,
                                              room_side_m=(2.5, 5.0))),
    "crowded": Layout(OfficeGeneratorConfig(
        side_m=(MIN_OFFICE_SIDE_M, 9.0), room_side_m=(2.5, 4.5), corridor_probability=0.3,
        group_clearance_m=0.6, doorway_keepout_m=0.7), min_density=0.75),
}
"""Every layout the procedural source draws from, by name."""
LAYOUT_NAMES: tuple[str, ...] = tuple(LAYOUTS)


@dataclass(frozen=True)
class DensityEffect:
    """How the furniture density d in [0, 1] sets the generator's furnishing constants: each pair
    is (value at d = 0, value at d = 1), interpolated linearly (integers rounded)."""

    desk_area_per_group_m2: Range = (14.0, 4.0)
    max_desk_groups_per_room: tuple[int, int] = (2, 6)
    max_obstacles_per_room: tuple[int, int] = (0, 4)
    max_obstacles_per_corridor: tuple[int, int] = (0, 2)
    desk_pair_probability: Range = (0.1, 0.6)
    second_sofa_probability: Range = (0.1, 0.6)

    def apply(self, cfg: OfficeGeneratorConfig, density: float) -> OfficeGeneratorConfig:
        """``cfg`` furnished at ``density``."""

        def lerp(pair: Sequence[float]) -> float:
            return pair[0] + density * (pair[1] - pair[0])

        return replace(
            cfg,
            desk_area_per_group_m2=lerp(self.desk_area_per_group_m2),
            max_desk_groups_per_room=round(lerp(self.max_desk_groups_per_room)),
            obstacles_per_room=(0, round(lerp(self.max_obstacles_per_room))),
            obstacles_per_corridor=(0, round(lerp(self.max_obstacles_per_corridor))),
            desk_pair_probability=lerp(self.desk_pair_probability),
            second_sofa_probability=lerp(self.second_sofa_probability),
        )


DENSITY_EFFECT = DensityEffect()
DENSITY_STEP = 0.01
"""Drawn densities are rounded to this step."""

# --------------------------------------------------------------------------------------------------
# Configuration


@dataclass
class ProceduralConfig:
    """What the procedural source draws: layouts (names of :data:`LAYOUTS`, uniformly), outer
    sides (metres, each side uniformly in ``size_m``) and furniture density (uniformly in
    ``density``, within [0, 1])."""

    layouts: tuple[str, ...] = LAYOUT_NAMES
    """Layout names (``python -m rasls.scenes styles``), drawn uniformly."""
    size_m: Range = (MIN_OFFICE_SIDE_M, MAX_OFFICE_SIDE_M)
    """Range of the outer sides, metres (6 up to the belief map's side)."""
    density: Range = (0.2, 0.9)
    """Range of the furniture density, in [0, 1]."""

    def __post_init__(self) -> None:
        self.layouts, self.size_m, self.density = (
            tuple(v) if isinstance(v, list) else v
            for v in (self.layouts, self.size_m, self.density))
        check_procedural(self.layouts, self.size_m, self.density, "ProceduralConfig")

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any] | None,
                     where: str = "procedural") -> ProceduralConfig:
        """The config of a (YAML) mapping; a bad key or value raises :class:`ConfigError`
        naming ``where.<key>`` and the allowed values (:func:`rasls.structured.build`)."""
        from rasls.structured import build

        return build(cls, values, where)

    def check_map(self, map_size_m: Sequence[float], where: str = "ProceduralConfig") -> None:
        """Refuse sides larger than the belief map (``mapping.map_size_m``)."""
        require(self.size_m[1] <= min(map_size_m), where, "size_m",
                f"the high end must fit the belief map (mapping.map_size_m = "
                f"{list(map_size_m)}), i.e. lie in [{MIN_OFFICE_SIDE_M:g}, "
                f"{min(map_size_m):g}] m", list(self.size_m))


def _range_problem(value: Any, lo: float, hi: float) -> str | None:
    if (not isinstance(value, (tuple, list)) or len(value) != 2
            or not all(is_finite_number(v) for v in value)):
        return "must be a range [low, high] of two numbers"
    if value[0] > value[1]:
        return "its low end must not exceed its high end"
    if value[0] < lo or value[1] > hi:
        return f"must lie within [{lo:g}, {hi:g}]"
    return None


def check_procedural(layouts: Any, size_m: Any, density: Any, where: str) -> None:
    """Raise :class:`ConfigError` ``"<where>.<key> = <value>: <rule>"`` for the first bad value."""
    names = ", ".join(LAYOUT_NAMES)
    if (isinstance(layouts, str) or not isinstance(layouts, (tuple, list)) or not layouts
            or not all(isinstance(n, str) for n in layouts)):
        require(False, where, "layouts", f"must be a non-empty list of layout names, from: "
                f"{names}", layouts)
    unknown = [n for n in layouts if n not in LAYOUTS]
    require(not unknown, where, "layouts", f"unknown layout(s) {unknown}; known: {names}",
            list(layouts))
    rule = _range_problem(size_m, MIN_OFFICE_SIDE_M, MAX_OFFICE_SIDE_M)
    require(rule is None, where, "size_m", f"{rule} (outer sides in metres)", size_m)
    rule = _range_problem(density, 0.0, 1.0)
    require(rule is None, where, "density", f"{rule} (furniture density)", density)


# --------------------------------------------------------------------------------------------------
# Seeds and offices


SEED_DOMAINS: dict[str, int] = {"procedural": 0, "test": 1}
"""First spawn-key entry of each office seed domain; training and test never share one."""
TEST_ENTROPY = 0x7E57_0FF1CE
"""Entropy of the test offices' seed sequences."""
TEST_OFFICES = 20
"""Number of test offices (``scenes=test``)."""


def office_seed(domain: str, entropy: int, index: int) -> np.random.SeedSequence:
    """The seed sequence of office ``index`` of ``domain`` (see :data:`SEED_DOMAINS`)."""
    if domain not in SEED_DOMAINS:
        raise ValueError(f"unknown seed domain {domain!r}; known: {', '.join(SEED_DOMAINS)}")
    return np.random.SeedSequence(entropy, spawn_key=(SEED_DOMAINS[domain], index))


TEST_SEEDS: tuple[np.random.SeedSequence, ...] = tuple(
    office_seed("test", TEST_ENTROPY, i) for i in range(TEST_OFFICES))
"""The seeds of the test offices; training draws from another domain and never uses them."""


def _sides(layout: Layout, size_m: Range) -> Range:
    """The layout's side range within ``size_m`` (the nearest end of ``size_m`` when apart)."""
    lo, hi = max(layout.generator.side_m[0], size_m[0]), min(layout.generator.side_m[1], size_m[1])
    if lo <= hi:
        return (lo, hi)
    end = size_m[0] if layout.generator.side_m[1] < size_m[0] else size_m[1]
    return (end, end)


def layout_office(seed: np.random.SeedSequence, layout: str, size_m: Range, density: Range,
                  name: str, robot_radius_m: float | None = None) -> Scene:
    """One office of ``layout``: sides within ``size_m``, density drawn from ``density``.

    ``seed`` spawns two streams, one for the sides' range and the density, one for the
    generator. ``robot_radius_m`` (metres) replaces the generator's robot when given.
    """
    choice, walls = seed.spawn(2)
    rng = np.random.default_rng(choice)
    spec = LAYOUTS[layout]
    drawn = uniform_step(rng, density[0], density[1], DENSITY_STEP) if density[1] > density[0] \
        else density[0]
    cfg = DENSITY_EFFECT.apply(spec.generator, max(drawn, spec.min_density))
    cfg = replace(cfg, side_m=_sides(spec, size_m))
    if robot_radius_m is not None:
        cfg = replace(cfg, robot_radius_m=robot_radius_m)
    return generate_office(walls, cfg, name=name)


class ProceduralScenes:
    """A new generated office for every episode (a :class:`~rasls.scene.source.SceneSource`).

    Episode ``e`` of an environment seeded ``s`` runs in the office of seed
    ``office_seed("procedural", s, e)``, of a layout drawn uniformly from ``config.layouts``.
    All offices have their minimum corner at (0, 0).
    """

    origin_m: Point2 = (0.0, 0.0)

    def __init__(self, config: ProceduralConfig | None = None,
                 robot_radius_m: float | None = None) -> None:
        self.config = config or ProceduralConfig()
        self.robot_radius_m = robot_radius_m

    def scene_for_episode(self, episode: int, seed: int) -> Scene:
        office = office_seed("procedural", seed, episode)
        pick = np.random.default_rng(office.spawn(1)[0])
        layout = self.config.layouts[int(pick.integers(len(self.config.layouts)))]
        return layout_office(office, layout, self.config.size_m, self.config.density,
                             f"procedural_{layout}_{seed}_{episode}", self.robot_radius_m)

    def __iter__(self):
        raise TypeError("'procedural' is an endless scene source (a new office every episode); "
                        "for a fixed set use scenes=test or `python -m rasls.scenes generate`")

    def __repr__(self) -> str:
        return f"ProceduralScenes({self.config!r})"


def generate_test_offices(count: int = TEST_OFFICES) -> list[Scene]:
    """The test offices (``scenes=test``): office ``i`` is of layout ``LAYOUT_NAMES[i % 7]``
    (every layout in turn), seeded ``TEST_SEEDS[i]``, over the full size and default density
    ranges."""
    if not 1 <= count <= TEST_OFFICES:
        raise ValueError(f"count = {count}: there are {TEST_OFFICES} test offices")
    defaults = ProceduralConfig()
    return [layout_office(office_seed("test", TEST_ENTROPY, i),
                          LAYOUT_NAMES[i % len(LAYOUT_NAMES)], defaults.size_m, defaults.density,
                          f"test_{i:02d}_{LAYOUT_NAMES[i % len(LAYOUT_NAMES)]}")
            for i in range(count)]


def generate_layout_set(layout: str, count: int, seed: int = 0) -> list[Scene]:
    """``count`` offices of ``layout``, seeds ``seed .. seed + count - 1`` (plain integer seed
    sequences), over the default size and density ranges; named ``office_<layout>_<index>``."""
    if layout not in LAYOUTS:
        raise ValueError(f"unknown layout {layout!r}; known: {', '.join(LAYOUT_NAMES)}")
    defaults = ProceduralConfig()
    return [layout_office(np.random.SeedSequence(seed + i), layout, defaults.size_m,
                          defaults.density, f"office_{layout}_{i:02d}") for i in range(count)]
