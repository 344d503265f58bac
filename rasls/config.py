"""Validated configuration of the office world, its sensors, mapping, navigation and episodes.

Every tunable number of the world lives here, with its unit in the field name or docstring. The
dataclasses double as OmegaConf/Hydra structured configs (``OmegaConf.structured(WorldConfig)``;
:func:`rasls.structured.build` fills them from nested mappings, :func:`rasls.structured.
parse_command_line` from ``a.b.c=value`` words). Each one checks its values on construction and
raises :class:`ConfigError` naming the field and the rule it broke.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar, TypeVar

T = TypeVar("T")


class ConfigError(ValueError):
    """A configuration value is missing, of the wrong kind, or out of range.

    Raised by a range check (:func:`require`), it knows the field (``name``, dotted below its
    dataclass), the ``value`` and the ``rule``, so that :meth:`under` can name the key as a
    mapping or command line spells it."""

    def __init__(self, message: str, *, name: str | None = None, value: Any = None,
                 rule: str | None = None) -> None:
        super().__init__(message)
        self.name, self.value, self.rule = name, value, rule

    def under(self, where: str) -> ConfigError:
        """This error with its key below the dotted key ``where`` (``"env.world.lidar"``)."""
        if self.name is None:
            return ConfigError(f"{where}: {self}" if where else str(self))
        key = f"{where}.{self.name}" if where else self.name
        return ConfigError(f"{key} = {self.value!r}: {self.rule}", name=key, value=self.value,
                           rule=self.rule)


def require(cond: bool, owner: str, name: str, rule: str, value: Any) -> None:
    """Raise :class:`ConfigError` ``"<owner>.<name> = <value>: <rule>"`` unless ``cond``."""
    if not cond:
        raise ConfigError(f"{owner}.{name} = {value!r}: {rule}", name=name, value=value,
                          rule=rule)


def is_finite_number(value: Any) -> bool:
    """A finite int or float (a bool is not a number here)."""
    return (isinstance(value, (int, float)) and not isinstance(value, bool)
            and math.isfinite(value))


def require_positive(obj: Any, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        require(is_finite_number(value) and value > 0, type(obj).__name__, name,
                "must be a finite positive number", value)


def require_int(obj: Any, least: int, *names: str) -> None:
    """Each field ``names`` of ``obj`` is an integer (not a bool) of at least ``least``."""
    for name in names:
        value = getattr(obj, name)
        require(isinstance(value, int) and not isinstance(value, bool) and value >= least,
                type(obj).__name__, name, f"must be an integer >= {least}", value)


def require_non_negative(obj: Any, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        require(is_finite_number(value) and value >= 0, type(obj).__name__, name,
                "must be a finite non-negative number", value)


def require_non_empty(obj: Any, *names: str) -> None:
    """Each field ``names`` of ``obj`` is a non-empty string (a path, a name)."""
    for name in names:
        value = getattr(obj, name)
        require(isinstance(value, str) and value != "", type(obj).__name__, name,
                "must not be empty", value)


def require_unit_interval(obj: Any, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        require(is_finite_number(value) and 0 <= value <= 1, type(obj).__name__, name,
                "must lie in [0, 1]", value)


@dataclass
class RobotConfig:
    """A TurtleBot3 Waffle Pi sized differential-drive robot, moved kinematically as a unicycle."""

    radius_m: float = 0.22
    """Footprint radius (collision cylinder and costmap inflation)."""
    body_height_m: float = 0.18
    """Height of the collision cylinder (below the lidar)."""
    max_linear_speed_mps: float = 0.26
    max_angular_speed_radps: float = 1.82
    control_period_s: float = 0.1
    """Simulated time between two velocity commands (one control tick)."""

    def __post_init__(self) -> None:
        require_positive(self, "radius_m", "body_height_m", "max_linear_speed_mps",
                         "max_angular_speed_radps", "control_period_s")


SCAN_UPDATES = ("per_cell", "per_beam")
"""Values of :attr:`MappingConfig.scan_update`."""
LIDAR_DROPOUT_READINGS = ("invalid", "no_return")
"""Values of :attr:`LidarConfig.dropout_reading`."""


@dataclass
class LidarConfig:
    """A planar 2D lidar cast with pybullet ``rayTestBatch``, with the noise of a small
    triangulation lidar (the TurtleBot3's LDS-01/LDS-02, an RPLidar A1/A2).

    The defaults are the ``realistic`` sensing profile (:func:`world_profile`): range noise of
    standard deviation ``range_noise_std_m + range_noise_fraction * r`` (1 cm + 1 % of the range;
    the LDS-02 datasheet gives an accuracy of +-3 % of the range from 0.3 to 6 m, the RPLidar A1
    datasheet a resolution below 1 % of the range, the Hokuyo URG-04LX +-3 % from 1 to 4 m; a
    one-sigma of 1 % reads those bounds as about 3 sigma, an estimate), 1 % of beams without a
    return at random, and more dropouts on surfaces hit at a glancing angle (Kneip et al., ICRA
    2009, and Okubo, Ye and Borenstein, SPIE 2009, found the URG-04LX failing on dark surfaces
    and at high incidence angles; the 70 degree onset and the 50 % rate at 90 degrees are
    estimates). The ``clean`` profile sets all of them to 0.
    """

    num_beams: int = 360
    max_range_m: float = 3.5
    min_range_m: float = 0.12
    mount_height_m: float = 0.2
    range_noise_std_m: float = 0.01
    """Range-independent part of the range noise's standard deviation, in metres."""
    range_noise_fraction: float = 0.01
    """Range noise's standard deviation per metre of range (0.01: 1 cm more at 1 m)."""
    dropout_rate: float = 0.01
    """Probability that a beam which hit something returns nothing, whatever it hit."""
    grazing_dropout_start_deg: float = 70.0
    """Incidence angle (degrees from the surface normal) above which glancing dropouts start."""
    grazing_dropout_rate: float = 0.5
    """Dropout probability of a beam hitting a surface edge-on (90 degrees); it rises linearly
    from 0 at ``grazing_dropout_start_deg``."""
    dropout_reading: str = "invalid"
    """What a dropped beam reads: ``invalid`` (NaN, skipped by the mapping; the LDS-01 driver
    reports 0 m, below the minimum range) or ``no_return`` (``inf``, as if nothing were within
    range; some drivers report that, and the mapping then clears free space along it)."""
    rate_hz: float = 5.0
    """Scans per simulated second while driving."""

    def __post_init__(self) -> None:
        require(isinstance(self.num_beams, int) and self.num_beams >= 4, "LidarConfig",
                "num_beams", "must be an integer >= 4", self.num_beams)
        require_positive(self, "max_range_m", "mount_height_m", "rate_hz")
        require_non_negative(self, "min_range_m", "range_noise_std_m", "range_noise_fraction")
        require(self.min_range_m < self.max_range_m, "LidarConfig", "min_range_m",
                "must be below max_range_m", self.min_range_m)
        require_unit_interval(self, "dropout_rate", "grazing_dropout_rate")
        require(is_finite_number(self.grazing_dropout_start_deg)
                and 0 <= self.grazing_dropout_start_deg < 90, "LidarConfig",
                "grazing_dropout_start_deg", "must lie in [0, 90)",
                self.grazing_dropout_start_deg)
        require(self.dropout_reading in LIDAR_DROPOUT_READINGS, "LidarConfig",
                "dropout_reading", f"must be one of {list(LIDAR_DROPOUT_READINGS)}",
                self.dropout_reading)


@dataclass
class CameraConfig:
    """A forward-looking depth camera rendered with pybullet's CPU renderer.

    The default 64 x 48 keeps the world above 100 simulated seconds per wall second with the camera
    at 2 Hz; the CPU renderer's cost grows with the pixel count (``python -m rasls.bench
    camera=160x120`` measures a larger image).
    """

    width_px: int = 64
    height_px: int = 48
    horizontal_fov_deg: float = 60.0
    near_m: float = 0.1
    far_m: float = 5.0
    mount_height_m: float = 0.3
    rate_hz: float = 2.0
    """Frames per simulated second while driving."""

    def __post_init__(self) -> None:
        for name in ("width_px", "height_px"):
            value = getattr(self, name)
            require(isinstance(value, int) and 8 <= value <= 1024, "CameraConfig", name,
                    "must be an integer in [8, 1024]", value)
        require(0 < self.horizontal_fov_deg < 180, "CameraConfig", "horizontal_fov_deg",
                "must lie in (0, 180)", self.horizontal_fov_deg)
        require_positive(self, "near_m", "far_m", "mount_height_m", "rate_hz")
        require(self.near_m < self.far_m, "CameraConfig", "near_m", "must be below far_m",
                self.near_m)

    @property
    def vertical_fov_deg(self) -> float:
        half_h = math.tan(math.radians(self.horizontal_fov_deg) / 2)
        return math.degrees(2 * math.atan(half_h * self.height_px / self.width_px))


@dataclass
class DetectorConfig:
    """The segmentation-based detector and its noise model (:mod:`rasls.sim.detector`).

    An object with enough visible pixels is detected with probability ``(1 - m(d)) * o(v)``: the
    miss rate ``m`` rises linearly with the object's median depth ``d`` from ``miss_rate`` (up to
    ``miss_rise_start_m``) to ``far_miss_rate`` (at ``max_depth_m``), and the occlusion factor
    ``o`` of its visible fraction ``v`` (visible pixels over the pixels its parts would cover
    unoccluded in the image) rises linearly from 0 at ``occlusion_min_visibility`` to 1 at
    ``occlusion_full_visibility``.

    The defaults are the ``realistic`` profile (:func:`world_profile`), the levels of a small
    real-time detector such as YOLOv3-tiny (33.1 % AP50 on COCO test-dev over all 80 classes and
    sizes, Redmon and Farhadi 2018) on large indoor furniture: a recall of 0.85 for a close, fully
    visible object, falling to 0.6 at 4 m, where a chair is a COCO "medium" object in a 640 px
    image (estimates: COCO's per-size APs put medium objects well below large ones); occlusion
    bins as in the Caltech pedestrian benchmark (Dollar et al., PAMI 2012: up to 35 % occluded
    is "partial", 35-80 % "heavy", more is not counted as visible), so no penalty at 65 % visible
    and no detection below 20 %; one false detection every 20 frames; box jitter of one pixel of
    the simulated image; and a depth error per detection of standard deviation ``depth_jitter_m
    + depth_jitter_per_m2 * d**2`` (1 cm + 0.5 cm/m^2: stereo and structured-light depth error
    grows with the square of the distance; Khoshelham and Oude Elberink, Sensors 2012, measured
    the Kinect's random error growing from a few mm to 4 cm at 5 m, and Intel's D400 datasheet
    gives an absolute error below 2 % at 2 m; the coefficient is an estimate between the two).
    The ``clean`` profile sets every noise figure to 0: every visible object within
    ``max_depth_m`` is detected, exactly.
    """

    min_pixels: int = 12
    """Smallest visible object, in pixels, that is detected."""
    max_depth_m: float = 4.0
    """Objects farther than this are not detected."""
    miss_rate: float = 0.15
    """Probability that a close (up to ``miss_rise_start_m``), fully visible object is missed."""
    far_miss_rate: float = 0.4
    """Probability that a fully visible object at ``max_depth_m`` is missed."""
    miss_rise_start_m: float = 1.5
    """Median depth, in metres, from which the miss rate rises towards ``far_miss_rate`` (at or
    beyond ``max_depth_m``: it stays at ``miss_rate``)."""
    occlusion_full_visibility: float = 0.65
    """Visible fraction at and above which occlusion does not make a miss more likely."""
    occlusion_min_visibility: float = 0.2
    """Visible fraction at and below which an object is never detected (0: never for occlusion)."""
    false_detection_rate: float = 0.05
    """Expected number of false detections per frame (Poisson)."""
    box_jitter_px: float = 1.0
    """Standard deviation of the noise on each image-box corner, in pixels (the box only; the
    footprint comes from the pixels' depth)."""
    depth_jitter_m: float = 0.01
    """Range-independent standard deviation of one depth offset per detection, in metres: it
    shifts the whole footprint along the viewing rays, as a biased range estimate would."""
    depth_jitter_per_m2: float = 0.005
    """Growth of that standard deviation with the square of the median depth, metres per m^2."""
    silhouette_near_m: float = 0.1
    """Parts of an object closer to the camera than this (metres along the optical axis, the
    camera's near plane) are left out of its unoccluded silhouette."""
    confidence: float = 0.9
    """Confidence reported for a true detection."""
    false_detection_min_confidence: float = 0.3
    """False detections get a confidence drawn uniformly between this and ``confidence``."""
    footprint_points: int = 256
    """At most this many of an object's pixels (evenly strided) are back-projected for its
    footprint."""
    class_depth_prior_m: tuple[float, ...] = (0.7, 0.5, 0.9, 0.45, 0.85, 0.55)
    """Typical footprint depth of each semantic class (desk, office chair, breakfast table,
    breakfast chair, sofa, coffee table), in metres: a footprint seen only from its near side is
    extended away from the camera to this depth."""

    def __post_init__(self) -> None:
        for name in ("min_pixels", "footprint_points"):
            value = getattr(self, name)
            require(isinstance(value, int) and value >= 1, "DetectorConfig", name,
                    "must be an integer >= 1", value)
        require_positive(self, "max_depth_m", "silhouette_near_m")
        require_unit_interval(self, "miss_rate", "far_miss_rate", "occlusion_full_visibility",
                              "occlusion_min_visibility", "confidence",
                              "false_detection_min_confidence")
        require_non_negative(self, "false_detection_rate", "box_jitter_px", "depth_jitter_m",
                             "depth_jitter_per_m2", "miss_rise_start_m")
        require(self.occlusion_min_visibility <= self.occlusion_full_visibility,
                "DetectorConfig", "occlusion_min_visibility",
                "must not exceed occlusion_full_visibility", self.occlusion_min_visibility)
        require(self.false_detection_min_confidence <= self.confidence, "DetectorConfig",
                "false_detection_min_confidence", "must not exceed confidence",
                self.false_detection_min_confidence)
        require(len(self.class_depth_prior_m) >= 1
                and all(is_finite_number(v) and v > 0 for v in self.class_depth_prior_m),
                "DetectorConfig", "class_depth_prior_m",
                "must be positive lengths, one per semantic class", self.class_depth_prior_m)


@dataclass
class MappingConfig:
    """The log-odds occupancy grid and its trinary belief."""

    resolution_m: float = 0.05
    log_odds_hit: float = 0.85
    log_odds_miss: float = -0.4
    log_odds_min: float = -2.0
    log_odds_max: float = 3.5
    free_threshold: float = -0.3
    """A cell with log-odds below this is FREE."""
    occupied_threshold: float = 0.6
    """A cell with log-odds above this is OCCUPIED."""
    hit_offset_m: float = 0.0
    """How far beyond its measured range a return's end point is taken, metres, before its cell
    is marked a hit (0: the plain end point). The surface a beam stops at bounds the occupied
    cell behind the point; with range noise of a few centimetres (:class:`LidarConfig`) about
    half the returns from a wall whose face lies on a cell boundary end in the free cell before
    it, and one such return per scan makes that cell a hit. Measured over the SLAM suite's 14
    offices: 0.02 m raised the oracle's map accuracy from 0.974-0.987 to 0.978-0.991, but under
    the pose graph the lowest office's accuracy, which the trajectory error sets, did not rise
    (episode seeds 0, 1, 2: 0.949, 0.928, 0.954 at 0; 0.938, 0.937, 0.934 at 0.02), so the
    default stays 0 (see the README's SLAM section)."""
    scan_update: str = "per_cell"
    """How one scan changes a cell's log-odds (:mod:`rasls.mapping.occupancy`): ``per_cell``
    once, by ``log_odds_hit`` if any beam ended in it, else by ``log_odds_miss`` if any crossed it;
    ``per_beam`` by every beam that ended in it or crossed it. Under range noise ``per_cell``
    draws walls a cell thick on their free side (one short return of the many beams that reach a
    wall suffices); ``per_beam`` lets the beams that crossed a cell outvote the few short ones
    (measured figures in the README's SLAM section). The shipped policies were trained on
    ``per_cell`` maps, so it stays the default."""
    semantic_min_observations: int = 2
    """Detections of a class that must cover a cell before the semantic layer marks it there
    (filters one-off footprints from grazing views and false detections)."""
    map_size_m: tuple[float, float] = (16.0, 16.0)
    """Extent (x, y) of the belief map laid from the scene's minimum corner; fixed so that every
    scene of a training set gives observations of one shape. A larger scene is refused."""

    def __post_init__(self) -> None:
        require_positive(self, "resolution_m", "log_odds_hit", "log_odds_max")
        require_non_negative(self, "hit_offset_m")
        require(self.scan_update in SCAN_UPDATES, "MappingConfig", "scan_update",
                f"must be one of {list(SCAN_UPDATES)}", self.scan_update)
        require(self.log_odds_miss < 0, "MappingConfig", "log_odds_miss", "must be negative",
                self.log_odds_miss)
        require(self.log_odds_min < 0, "MappingConfig", "log_odds_min", "must be negative",
                self.log_odds_min)
        require(self.log_odds_min <= self.free_threshold < 0, "MappingConfig",
                "free_threshold", "must lie in [log_odds_min, 0)", self.free_threshold)
        require(0 < self.occupied_threshold <= self.log_odds_max, "MappingConfig",
                "occupied_threshold", "must lie in (0, log_odds_max]", self.occupied_threshold)
        require(isinstance(self.semantic_min_observations, int)
                and 1 <= self.semantic_min_observations <= 255, "MappingConfig",
                "semantic_min_observations", "must be an integer in [1, 255]",
                self.semantic_min_observations)
        require(len(self.map_size_m) == 2 and all(v > 0 for v in self.map_size_m),
                "MappingConfig", "map_size_m", "must be two positive lengths (x, y)",
                self.map_size_m)


@dataclass
class NavigationConfig:
    """Global A* planning on the inflated belief and the path follower."""

    inflation_margin_m: float = 0.05
    """Clearance kept beyond the robot radius around occupied cells."""
    unknown_is_free: bool = False
    """Whether A* may plan through unknown cells (optimistic planning)."""
    unknown_gap_cells: int = 1
    """Unknown slivers up to about twice this many cells wide inside mapped free space (gaps
    between diverging beams, leg shadows) are planned through as free; 0 blocks every unknown
    cell."""
    goal_tolerance_m: float = 0.15
    lookahead_m: float = 0.4
    """Pure-pursuit lookahead distance along the path."""
    heading_tolerance_rad: float = 0.6
    """Above this heading error the robot turns in place before driving."""
    replan_period_s: float = 1.0
    """Simulated time between two checks of the rest of the path against the map; the path is
    replanned when newly mapped obstacles block it."""
    timeout_s: float = 120.0
    """A navigation that has not arrived after this much simulated time fails."""
    goal_snap_radius_m: float = 0.5
    """A goal inside an obstacle moves to the nearest free cell within this radius."""
    start_snap_radius_m: float = 0.3
    """A robot standing inside the inflated zone (after a close pass) plans from the nearest
    free cell within this radius."""
    recovery_inflation_margin_m: float = 0.0
    """Clearance beyond the robot radius of the last recovery plan, metres. When no plan exists
    even on the lidar's obstacles alone, the navigator plans once more with the obstacles
    inflated by the radius plus this margin (and the frontier-driven baselines judge their goals
    the same way), as a costmap reset to a smaller inflation would: a robot that drove into a
    tight spot while the map was incomplete (between a table's legs, say) can drive out again.
    Equal to ``inflation_margin_m``, the recovery is off."""
    clearance_weight: float = 2.0
    """A* cost added to a cell next to the blocked zone, fading to 0 at ``clearance_falloff_m``
    (0 disables it), so that paths keep off walls when there is room."""
    clearance_falloff_m: float = 0.3
    shortcut_slack_cells: float = 1.0
    """A line-of-sight shortcut of the A* path may pass this many cells closer to the blocked zone
    than the cells it replaces."""
    shortcut_keeps_clearance: bool = True
    """Whether shortcuts must keep the clearance of the cells they replace (less the slack)."""
    slowdown_distance_m: float = 0.5
    """Within this distance of the goal the follower's speed scales down linearly (0: never)."""
    turn_gain_per_s: float = 2.0
    """Angular speed per radian of heading error when turning in place, 1/s."""
    turn_resume_fraction: float = 0.5
    """Turning in place ends below this share of ``heading_tolerance_rad`` (hysteresis)."""
    max_corner_cut_m: float = 0.05
    """The pursuit point is pulled back so the robot cuts path corners by at most this (0: plain
    pure pursuit)."""
    obstacle_layer_scans: int = 0
    """The returns of this many most recent lidar scans also block the plan, inflated like
    occupied cells, each laid at the SLAM's current estimate of the pose it was taken from
    (:mod:`rasls.navigation.obstacle_layer`): a costmap's obstacle layer beside the SLAM map,
    which keeps a box's corner that a grazing beam found where the map's update wore it away.
    0 (the default): the map's obstacles alone. Meant for map updates that draw faces thinner
    (``mapping.scan_update=per_beam``, ``mapping.hit_offset_m``), where it was measured (the
    README's *The navigator's obstacle layer*)."""

    def __post_init__(self) -> None:
        require_non_negative(self, "inflation_margin_m", "goal_snap_radius_m",
                             "start_snap_radius_m", "clearance_weight", "slowdown_distance_m",
                             "max_corner_cut_m", "shortcut_slack_cells")
        require(0 <= self.recovery_inflation_margin_m <= self.inflation_margin_m,
                "NavigationConfig", "recovery_inflation_margin_m",
                "must lie in [0, inflation_margin_m]", self.recovery_inflation_margin_m)
        require_positive(self, "goal_tolerance_m", "lookahead_m", "heading_tolerance_rad",
                         "replan_period_s", "timeout_s", "clearance_falloff_m", "turn_gain_per_s")
        require_int(self, 0, "obstacle_layer_scans")
        require(0 < self.turn_resume_fraction <= 1, "NavigationConfig", "turn_resume_fraction",
                "must lie in (0, 1]", self.turn_resume_fraction)
        require(isinstance(self.unknown_gap_cells, int) and self.unknown_gap_cells >= 0,
                "NavigationConfig", "unknown_gap_cells", "must be an integer >= 0",
                self.unknown_gap_cells)


@dataclass
class EpisodeConfig:
    """Episode budget and termination."""

    max_decision_steps: int = 64
    success_coverage: float = 0.95
    crash_after_failures: int = 2
    """Consecutive failed navigations that end the episode as a crash."""
    episodes_per_scene: int = 5
    """With several scenes, the environment moves to the next one after this many episodes."""
    path_points: int = 32
    """Points of the step's executed path (``path_xy``, evenly spaced by arc length) in the
    observation."""

    def __post_init__(self) -> None:
        require(isinstance(self.max_decision_steps, int) and self.max_decision_steps >= 1,
                "EpisodeConfig", "max_decision_steps", "must be an integer >= 1",
                self.max_decision_steps)
        require(0 < self.success_coverage <= 1, "EpisodeConfig", "success_coverage",
                "must lie in (0, 1]", self.success_coverage)
        for name in ("crash_after_failures", "episodes_per_scene", "path_points"):
            value = getattr(self, name)
            require(isinstance(value, int) and value >= 1, "EpisodeConfig", name,
                    "must be an integer >= 1", value)


@dataclass
class OdometryNoiseConfig:
    """Wheel-odometry drift: the odometry motion model (Thrun et al., *Probabilistic Robotics*,
    Sec. 5.4) with variances that grow linearly with the motion (a random walk, so the drift over a
    path does not depend on how often odometry is read).

    An increment ``(dx, dy, dyaw)`` is split into a turn ``rot1`` towards the direction of travel,
    a straight ``trans`` and a final turn ``rot2``; each part gets zero-mean Gaussian noise of
    variance ``alpha1 |rot| + alpha2 |trans|`` (the turns, rad²) or ``alpha3 |trans| + alpha4
    (|rot1| + |rot2|)`` (the straight part, m²). After ``D`` metres straight the position error is
    about ``sqrt(alpha3 * D)`` m along the path; all zero gives exact odometry. The defaults, a few
    percent of drift, suit a small differential-drive robot (a TurtleBot3) without a gyro.
    """

    rot_var_per_rad: float = 5e-4
    """``alpha1``: rad² of heading variance per radian turned (a full turn: about 3 degrees)."""
    rot_var_per_m: float = 2e-4
    """``alpha2``: rad² of heading variance per metre driven (10 m: about 2.6 degrees)."""
    trans_var_per_m: float = 1e-3
    """``alpha3``: m² of distance variance per metre driven (10 m: about 0.1 m)."""
    trans_var_per_rad: float = 1e-4
    """``alpha4``: m² of distance variance per radian turned."""

    def __post_init__(self) -> None:
        require_non_negative(self, "rot_var_per_rad", "rot_var_per_m", "trans_var_per_m",
                             "trans_var_per_rad")

    @property
    def is_zero(self) -> bool:
        """Whether every variance is 0 (odometry is the exact relative motion)."""
        return not (self.rot_var_per_rad or self.rot_var_per_m or self.trans_var_per_m
                    or self.trans_var_per_rad)


SLAM_BACKENDS = ("oracle", "pose_graph")
"""Values of :attr:`SlamConfig.backend`."""
LOOP_ROBUST_KERNELS = ("none", "huber", "cauchy")
"""Values of :attr:`SlamConfig.loop_robust_kernel`."""


@dataclass
class SlamConfig:
    """The SLAM back end: ``"oracle"`` (true poses) or ``"pose_graph"``
    (:class:`rasls.mapping.pose_graph.PoseGraphSlam`: keyframes, correlative scan matching on a
    likelihood field, a gtsam pose graph with loop closures, map redraws).

    Windows are half-widths around the prediction: a search over ``x`` spans
    ``[x - window, x + window]``. Match quality is the share of a scan's end points that land
    within ``match_inlier_distance_m`` of the map they are matched against (the keyframe scans
    drawn as polylines).

    Example:
        >>> from_mapping(SlamConfig, {"backend": "pose_graph", "loop_closure": False}).backend
        'pose_graph'
    """

    backend: str = "oracle"
    """``"oracle"`` (the default: perfect localisation) or ``"pose_graph"``."""
    keyframe_distance_m: float = 0.2
    """A new keyframe after this much odometry travel since the last one (metres). With the
    30-keyframe local map, 0.2 m took the worst trajectory error of the SLAM suite's seven large
    offices (``rasls.slam_suite``, seed 0) from 0.102 m (0.3 m, 8 keyframes) to 0.045 m; 0.5 m
    with 8 keyframes raised it to 0.136 m..."""
    keyframe_angle_rad: float = 0.3
    """...or this much turn."""
    match_resolution_m: float = 0.025
    """Cell side of the likelihood field scans are matched on (finer than the map)."""
    match_sigma_m: float = 0.05
    """Width of the likelihood field: ``exp(-d² / (2 sigma²))`` at ``d`` metres from a hit."""
    match_window_xy_m: float = 0.05
    """Search half-width in x and y around the odometry prediction of a keyframe (the refinement
    levels reach about one coarse step beyond). The odometry between keyframes 0.2 m apart errs
    by about 1.5 cm; 0.1 m let a match slide 10 cm along a corridor in one suite office."""
    match_window_yaw_rad: float = 0.08
    """Search half-width in yaw around the odometry prediction of a keyframe."""
    match_step_xy_m: float = 0.05
    """Coarse search step in x and y (rounded to whole likelihood-field cells)."""
    match_step_yaw_rad: float = 0.02
    """Coarse search step in yaw."""
    match_refine_levels: int = 5
    """Finer levels after the coarse search; each halves the steps around the best pose (5 end
    at 1.6 mm and 0.6 mrad)."""
    match_coarse_points: int = 120
    """At most this many scan points (evenly strided) score the coarse search."""
    match_prior_weight: float = 0.003
    """Weight of the motion prior of keyframe matches (0: none;
    :class:`rasls.mapping.scan_matching.SearchWindow`): a candidate pose's mean likelihood is
    lowered by this times its squared offset from the odometry prediction in units of
    ``match_prior_sigma_xy_m`` and ``match_prior_sigma_yaw_rad`` (halved), so that along a
    featureless corridor the match keeps the odometry instead of sliding within the window.
    Under the realistic profile, nearest-frontier exploration of the six corridor maps
    (``scenes=maps``) had a median trajectory error of 0.247 m without it (worst 0.444 m, one
    false closure) and 0.068 m with 0.003 (worst 0.321 m, none); with episode seed 1, 0.160 and
    0.078 m. On the SLAM suite's offices the median went 0.048 -> 0.045 m (seed 1: 0.047 ->
    0.040 m). 0.01 and 0.05 pinned the match too hard (suite median 0.061 m; maps 0.092 and
    0.172 m), 0.001 too little (maps 0.091 m, two false closures)."""
    match_prior_sigma_xy_m: float = 0.015
    """Width in x and y of that prior: the odometry's error between keyframes (metres)."""
    match_prior_sigma_yaw_rad: float = 0.01
    """Width in yaw of that prior (radians)."""
    match_max_gap_m: float = 0.2
    """Keyframe scans are drawn into the maps they are matched on as polylines: consecutive
    returns at most this far apart are joined (a larger gap is a depth jump)."""
    match_polyline_spacing_m: float = 0.025
    """Sample spacing along those polylines (one likelihood-field cell by default)."""
    match_polyline_smoothing: int = 2
    """Each return of a keyframe polyline is the mean of the returns up to this many beams either
    side along the polyline (0: raw returns; :func:`rasls.mapping.scan_matching.densify_scan`),
    so that the map scans are matched on is not a band as wide as the range noise. Replaying
    oracle exploration paths of the medium grid and ring SLAM-suite offices under the realistic
    profile (three seeds), 2 took the mean trajectory error from 0.146 to 0.098 m and from
    0.087 to 0.055 m (with ``match_polyline_bridge_beams`` 2 in both)."""
    match_polyline_bridge_beams: int = 2
    """A keyframe polyline joins a return to the next valid one across up to this many beams
    that dropped out (``NaN``; within ``match_max_gap_m``), instead of breaking there (0: a
    dropout breaks it). In the medium grid office of that replay, bridging alone took the mean
    trajectory error from 0.166 to 0.146 m."""
    match_inlier_distance_m: float = 0.075
    """An end point this close to a map hit counts as an inlier of the match quality."""
    match_range_noise_std_m: float = 0.01
    """Range noise the scan matcher assumes, standard deviation ``match_range_noise_std_m +
    match_range_noise_fraction * r`` at range ``r`` (the lidar's datasheet figures; the defaults
    are the ``realistic`` profile's, :class:`LidarConfig`): each point of a scan weighs
    ``1 / sigma(r)²`` (scaled to a mean of 1) in the match's score, so that far, noisy returns
    pull less than near ones. A fraction of 0 (the default) weighs all points alike."""
    match_range_noise_fraction: float = 0.0
    """See ``match_range_noise_std_m``. Off by default: replaying oracle exploration paths of
    two medium SLAM-suite offices under the realistic profile (three seeds each), weighting by
    the realistic 1 % raised the trajectory error (0.233 against 0.166 m in one of them)."""
    match_map_reach: bool = True
    """Keyframe matches leave out the scan points that lie (at the prediction) beyond the
    lidar's range, less ``match_map_reach_margin_m``, from every keyframe of the local map:
    the map cannot hold what none of its keyframes could see, and such points, nothing to
    match at the true pose, pull the match back towards the keyframes behind. Nearest-frontier
    exploration of three SLAM-suite offices (large crowded, medium grid, large hallway; loop
    closures off, seed 0): the mean error of the distance between consecutive keyframes went
    from -0.30 / -1.08 / -0.82 mm (a map too small by up to 0.5 %) to -0.15 / -0.13 / -0.11 mm.
    (In a synthetic straight corridor with door gaps it pushed the matches forward instead, by
    about 2 mm per 0.2 m keyframe.) Without wall-axes headings it had raised the suite's worst
    trajectory error (0.079 to 0.172 m, seed 0)."""
    match_map_reach_margin_m: float = 0.2
    """See ``match_map_reach`` (metres)."""
    match_min_points: int = 40
    """Scans with fewer valid returns are not matched (odometry is used)."""
    min_match_quality: float = 0.5
    """A keyframe match below this quality is ignored and odometry is used instead."""
    keyframe_matching: bool = True
    """Whether keyframes are scan matched on the local map (``False``: raw-odometry factors only,
    an ablation; loop closures still match scans)."""
    local_map_keyframes: int = 30
    """Keyframes (the most recent ones) whose scans form the map a new keyframe is matched on
    (30 at 0.2 m spacing: about 6 m of travel, so that a wall stays the reference for as long as
    the lidar sees it; see ``keyframe_distance_m`` for what it measured)."""
    local_map_reuse_keyframes: int = 3
    """Keyframes taken while turning in place (within ``local_map_reuse_distance_m`` of where the
    local map's likelihood field was drawn) reuse that field, up to this many in a row (0: a
    fresh field for every keyframe). A field drawn elsewhere would lack what the robot has just
    seen, e.g. through a door."""
    local_map_reuse_distance_m: float = 0.05
    local_map_reuse_margin_m: float = 0.2
    """Margin, beyond what the scan can reach, of a local-map field drawn for reuse."""
    loop_closure: bool = True
    """Whether to search for loop closures at all."""
    loop_radius_m: float = 1.5
    """Loop-closure candidates: earlier keyframes whose estimate lies within this distance..."""
    loop_min_keyframe_gap: int = 20
    """...and at least this many keyframes back."""
    loop_interval_keyframes: int = 5
    """At most one loop-closure attempt every this many keyframes (the search costs time). Under
    the realistic profile, 5 instead of 10 took the SLAM suite's median trajectory error from
    0.051 to 0.048 m (episode seed 0) and from 0.059 to 0.047 m (seed 1), its worst from 0.122 to
    0.106 m and from 0.107 to 0.103 m, with no false closure in either."""
    loop_submap_keyframes: int = 2
    """A candidate is matched on its scan and this many neighbouring keyframe scans each side..."""
    loop_submap_radius_m: float = 1.0
    """...and on the old keyframes (``loop_min_keyframe_gap`` back) whose estimates lie within
    this distance of the candidate's (metres)..."""
    loop_submap_max_keyframes: int = 8
    """...the nearest this many of them (0: index neighbours only)."""
    loop_candidates: int = 2
    """Candidates tried per attempt (the nearest, then the oldest within ``loop_radius_m``),
    until one is accepted: 1 or 2, since there are no others."""
    loop_window_xy_m: float = 0.3
    """Loop-closure search half-width in x and y (the drift it can correct)."""
    loop_window_yaw_rad: float = 0.2
    """Loop-closure search half-width in yaw."""
    loop_step_xy_m: float = 0.05
    """Coarse loop-closure search step in x and y."""
    loop_step_yaw_rad: float = 0.02
    """Coarse loop-closure search step in yaw."""
    loop_min_quality: float = 0.85
    """A loop closure is accepted only at or above this match quality. On an embedded office,
    scans forced onto places 2 m or more away reached 0.83 at most, while 90 % of true revisits
    (within ``loop_radius_m``) scored above 0.84."""
    loop_max_correction_m: float = 0.05
    """A loop closure may move the latest keyframe from its estimate by at most this (metres)...
    """
    loop_max_correction_per_m: float = 0.02
    """...plus this much per metre of keyframe path from the candidate to the latest keyframe:
    the drift the front end can have gathered on the way. A match that asks for more has slid
    along a corridor. With wall-axes headings, nearest-frontier exploration of the
    ``figure_eight`` corridor map (seed 0) accepted two closures 20 keyframes (4 m) apart that
    moved the keyframe 0.24 and 0.29 m along a straight corridor, one of them 0.5 m off the
    truth."""
    prior_sigma_xy_m: float = 1e-3
    """Prior on the first keyframe (the map frame is the start pose)."""
    prior_sigma_yaw_rad: float = 1e-3
    match_sigma_xy_m: float = 0.02
    """Standard deviation of a scan-matched keyframe-to-keyframe factor, x and y."""
    match_sigma_yaw_rad: float = 0.01
    odometry_sigma_xy_m: float = 0.05
    """Standard deviation of a raw-odometry factor (when the match fails), x and y."""
    odometry_sigma_yaw_rad: float = 0.05
    loop_sigma_xy_m: float = 0.04
    """Standard deviation of a loop-closure factor, x and y."""
    loop_sigma_yaw_rad: float = 0.02
    loop_robust_kernel: str = "huber"
    """M-estimator on loop-closure factors: ``"none"``, ``"huber"`` or ``"cauchy"``."""
    loop_robust_k: float = 1.345
    """The M-estimator's threshold, in standard deviations of the whitened error."""
    match_covariance: bool = False
    """Loop-closure factors get an anisotropic covariance in x and y, shaped by the curvature of
    the match's score: ``loop_sigma_xy_m`` across the direction the scan pins best, more along
    one it pins poorly (the axis of a corridor), so that a closure in a corridor does not drag
    the graph along it. Off by default: over the seven large SLAM-suite offices it raised the
    worst trajectory error from 0.045 to 0.076 m (and shaping the keyframe factors too, to
    0.080 m); ``False``: isotropic sigmas."""
    match_covariance_step_m: float = 0.05
    """Finite-difference step of that curvature, metres (whole likelihood-field cells)."""
    match_covariance_max_ratio: float = 10.0
    """The sigma along the poorest direction is at most this many times the configured one."""
    loop_extra_iterations: int = 3
    """Extra iSAM2 iterations after a loop closure (each relinearises and re-solves)."""
    relinearize_threshold: float = 0.01
    """iSAM2 relinearises a variable whose update exceeds this (m or rad)."""
    redraw_tolerance_m: float = 0.02
    """The map is redrawn when an optimisation moves a keyframe by more than this..."""
    redraw_tolerance_rad: float = 0.006
    """...or turns one by more than this (0.006 rad moves a point 3.5 m away by 2 cm)."""
    manhattan_heading: bool = True
    """Whether keyframes get a heading factor from the office's wall directions (the
    Manhattan-world assumption, :mod:`rasls.mapping.manhattan`). The direction of the office's
    axes is a variable of the graph, first set where the first keyframe scan that shows them
    sees them (that keyframe's heading is the start's, exact); every keyframe whose scan shows
    them within ``manhattan_window_rad`` of where its matched heading puts them gets a factor
    of ``manhattan_sigma_yaw_rad`` tying its heading, modulo a quarter turn, to it. A scan that
    shows no axes there (a wall at another angle, clutter) adds nothing. In the medium grid
    SLAM-suite office (seed 0) the keyframes' heading error fell from 0.33 to 0.10 degrees rms;
    the suite's figures with it, ``match_map_reach`` and the loop-correction limit are in the
    README (*SLAM suite*)."""
    manhattan_sigma_yaw_rad: float = 0.003
    """Standard deviation of a wall-axes heading factor (radians). On the keyframes of a large
    crowded SLAM-suite office the axes' direction erred by 0.08 degrees rms (1.4 mrad)."""
    manhattan_window_rad: float = 0.035
    """The axes are searched this far either side of where the matched heading puts them; found
    on the edge, the keyframe gets no factor (radians)."""
    manhattan_step_rad: float = 0.0035
    """Step of that search, refined by a parabola (radians)."""
    manhattan_min_contrast: float = 1.5
    """A scan shows wall axes when its projections on them are at least this many times sharper
    than an eighth of a turn away (:attr:`rasls.mapping.manhattan.WallAxes.contrast`)."""
    manhattan_bin_m: float = 0.01
    """Histogram bin of the projected scan points (metres)."""
    manhattan_blur_m: float = 0.01
    """Half-width of the two box blurs of that histogram, about the lidar's range noise
    (metres)."""

    def __post_init__(self) -> None:
        require(self.backend in SLAM_BACKENDS, "SlamConfig", "backend",
                f"must be one of {list(SLAM_BACKENDS)}", self.backend)
        require_positive(self, "keyframe_distance_m", "keyframe_angle_rad", "match_resolution_m",
                         "match_sigma_m", "match_step_xy_m", "match_step_yaw_rad",
                         "match_max_gap_m", "match_polyline_spacing_m",
                         "match_inlier_distance_m", "loop_radius_m", "loop_step_xy_m",
                         "loop_step_yaw_rad", "prior_sigma_xy_m", "prior_sigma_yaw_rad",
                         "match_sigma_xy_m", "match_sigma_yaw_rad", "odometry_sigma_xy_m",
                         "odometry_sigma_yaw_rad", "loop_sigma_xy_m", "loop_sigma_yaw_rad",
                         "loop_robust_k", "relinearize_threshold",
                         "loop_submap_radius_m", "match_covariance_step_m",
                         "match_prior_sigma_xy_m", "match_prior_sigma_yaw_rad",
                         "manhattan_sigma_yaw_rad", "manhattan_window_rad",
                         "manhattan_step_rad", "manhattan_bin_m", "loop_max_correction_m")
        require_non_negative(self, "match_window_xy_m", "match_window_yaw_rad",
                             "manhattan_blur_m", "loop_max_correction_per_m",
                             "match_map_reach_margin_m",
                             "match_range_noise_std_m", "match_range_noise_fraction",
                             "loop_window_xy_m", "loop_window_yaw_rad", "redraw_tolerance_m",
                             "local_map_reuse_margin_m", "local_map_reuse_distance_m",
                             "redraw_tolerance_rad", "match_prior_weight")
        require_unit_interval(self, "min_match_quality", "loop_min_quality")
        for name in ("match_window_yaw_rad", "loop_window_yaw_rad"):
            require(getattr(self, name) < math.pi, "SlamConfig", name, "must be below pi",
                    getattr(self, name))
        for name, low in (("match_refine_levels", 0), ("match_coarse_points", 1),
                          ("match_polyline_smoothing", 0), ("match_polyline_bridge_beams", 0),
                          ("match_min_points", 1),
                          ("local_map_keyframes", 1), ("local_map_reuse_keyframes", 0),
                          ("loop_min_keyframe_gap", 1),
                          ("loop_interval_keyframes", 1), ("loop_submap_keyframes", 0),
                          ("loop_submap_max_keyframes", 0), ("loop_candidates", 1),
                          ("loop_extra_iterations", 0)):
            require_int(self, low, name)
        require(self.loop_candidates <= 2, "SlamConfig", "loop_candidates",
                "must be 1 or 2 (the nearest, then the oldest candidate)", self.loop_candidates)
        require(self.match_covariance_max_ratio >= 1, "SlamConfig", "match_covariance_max_ratio",
                "must be at least 1", self.match_covariance_max_ratio)
        require(self.manhattan_min_contrast >= 1, "SlamConfig", "manhattan_min_contrast",
                "must be at least 1", self.manhattan_min_contrast)
        for name in ("keyframe_matching", "loop_closure", "match_covariance",
                     "manhattan_heading", "match_map_reach"):
            require(isinstance(getattr(self, name), bool), "SlamConfig", name,
                    "must be true or false", getattr(self, name))
        require(self.loop_robust_kernel in LOOP_ROBUST_KERNELS, "SlamConfig",
                "loop_robust_kernel", f"must be one of {list(LOOP_ROBUST_KERNELS)}",
                self.loop_robust_kernel)


WORLD_PROFILES: tuple[str, ...] = ("realistic", "clean")
"""The sensing profiles (:func:`world_profile`); the config defaults are ``realistic``."""
SENSING_NOISE_KEYS: dict[str, tuple[str, ...]] = {
    "lidar": ("range_noise_std_m", "range_noise_fraction", "dropout_rate",
              "grazing_dropout_rate"),
    "detector": ("miss_rate", "far_miss_rate", "occlusion_full_visibility",
                 "occlusion_min_visibility", "false_detection_rate", "box_jitter_px",
                 "depth_jitter_m", "depth_jitter_per_m2"),
}
"""The noise figures a sensing profile sets, per :class:`WorldConfig` section; the ``clean``
profile sets each to 0 (for the occlusion bounds: no object is missed for occlusion)."""
_SECTION_TYPES: dict[str, type] = {"lidar": LidarConfig, "detector": DetectorConfig}


def world_profile(name: str) -> dict[str, dict[str, float]]:
    """The :class:`WorldConfig` overrides of sensing profile ``name``, a nested mapping of the
    :data:`SENSING_NOISE_KEYS`: ``realistic`` (their defaults, see :class:`LidarConfig` and
    :class:`DetectorConfig` for the figures and where they come from) or ``clean`` (no noise:
    exact ranges, no dropouts, every visible object detected, no false detections, no jitter).

    A profile sets only sensing noise; everything else (the robot, odometry drift, SLAM, the
    episode budget) keeps the value it had. Command lines select one as ``world=clean`` (the
    training's Hydra config group ``world``); keys given beside it apply after it.

    Example:
        >>> world_profile("clean")["detector"]["miss_rate"]
        0.0
        >>> from_mapping(WorldConfig, world_profile("clean")).lidar.dropout_rate
        0.0
    """
    if name not in WORLD_PROFILES:
        raise ConfigError(f"world = {name!r}: must be one of {list(WORLD_PROFILES)}",
                          name="world", value=name, rule=f"must be one of {list(WORLD_PROFILES)}")
    profile: dict[str, dict[str, float]] = {}
    for section, keys in SENSING_NOISE_KEYS.items():
        defaults = _SECTION_TYPES[section]()
        profile[section] = {key: (float(getattr(defaults, key)) if name == "realistic" else 0.0)
                            for key in keys}
    return profile


def matching_profile(world: WorldConfig) -> str | None:
    """The sensing profile whose figures ``world`` has, or ``None`` (a mix or other values)."""
    for name in WORLD_PROFILES:
        if all(getattr(getattr(world, section), key) == value
               for section, values in world_profile(name).items()
               for key, value in values.items()):
            return name
    return None


@dataclass
class WorldConfig:
    """Everything the waypoint environment needs besides the scene.

    The defaults sense as the ``realistic`` profile does (:func:`world_profile`)."""

    PROFILES: ClassVar[tuple[str, ...]] = WORLD_PROFILES
    """Names a command line may give for the whole section (``world=clean``); see
    :func:`rasls.structured.parse_command_line`."""

    robot: RobotConfig = field(default_factory=RobotConfig)
    lidar: LidarConfig = field(default_factory=LidarConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)
    detector: DetectorConfig = field(default_factory=DetectorConfig)
    mapping: MappingConfig = field(default_factory=MappingConfig)
    navigation: NavigationConfig = field(default_factory=NavigationConfig)
    episode: EpisodeConfig = field(default_factory=EpisodeConfig)
    odometry: OdometryNoiseConfig = field(default_factory=OdometryNoiseConfig)
    slam: SlamConfig = field(default_factory=SlamConfig)

    @staticmethod
    def profile(name: str) -> dict[str, dict[str, float]]:
        """The overrides of profile ``name`` (:func:`world_profile`)."""
        return world_profile(name)


FAR_ORDERS: tuple[str, ...] = ("mixed", "utility_per_metre", "utility", "frontier_first")
"""Values of :attr:`ChainConfig.far_order`, how the viewpoint graph ranks far targets before
the separation rule thins them:

- ``utility_per_metre``: frontier cells seen per metre of graph path from the current node (a
  target across the office must see proportionally more to be offered before a near one);
- ``utility``: frontier cells seen, wherever the node lies;
- ``mixed`` (the default): the two in turn, so the slots hold both the cheapest views and the
  richest ones and the policy weighs the drive against the view;
- ``frontier_first``: first the nodes next to a frontier cluster, by the nearest-frontier
  explorer's own cost (``explore_lite``'s: 3 per metre of graph path minus the cluster's size in
  metres), then the two rankings of ``mixed`` in turn, so the first far slot holds where that
  explorer would drive and the policy may take it or better it."""

TRAVEL_READINGS: tuple[str, ...] = ("step", "episode")
"""Values of :attr:`ChainConfig.travel_reading`: the path the travel term prices at each
decision, this decision's drive (the default) or the episode's so far (the paper's)."""

SEMANTIC_NORMALIZATIONS: tuple[str, ...] = ("scaled", "log", "index")
"""Values of :attr:`ChainConfig.semantic_normalization` (see
:data:`rasls.transforms.semantic.NORMALIZATIONS`)."""


@dataclass
class ChainConfig:
    """The standard transform chain (:mod:`rasls.env.chain`): the graph, the semantic code and
    the reward terms. The defaults are the project's design (the reach slots with the visited
    nodes' slots masked, ``chain=reach_unvisited``; the travel term per metre driven); the
    ``paper`` chain and experiment set the paper's graph and travel term."""

    lattice_rows: int = 30
    lattice_cols: int = 30
    neighbours: int = 20
    """``k``: each node's nearest-neighbour edges and the decision slots per step."""
    far_slots: int = 8
    """Decision slots (of the ``neighbours``) that hold far targets, useful nodes beyond the
    nearest ring, instead of nearest neighbours (see
    :class:`~rasls.transforms.viewpoint_graph.ViewpointGraph`); 0 is the paper's design, every
    slot a nearest neighbour (the ``paper`` chain)."""
    far_separation_m: float = 1.5
    """Least distance between two far targets, metres."""
    far_order: str = "mixed"
    """How far targets are ranked (:data:`FAR_ORDERS`): ``mixed`` (the default),
    ``utility_per_metre`` or ``utility`` (the design the first reach-slot policies trained
    on)."""
    path_feature: bool = False
    """Give the policy each node's shortest path along the graph's edges from the current node
    as a node feature (the paper has none: its policy sees positions only, so a target behind
    a wall looks as near as one in the open)."""
    path_scale_m: float = 10.0
    """The path, metres, that makes the path feature 1 (it is capped at
    :data:`~rasls.transforms.viewpoint_graph.PATH_FEATURE_CAP`)."""
    mask_visited_slots: bool = True
    """Make the decision slots of visited nodes invalid while a slot of an unvisited node is
    valid (a visited node sees no frontier, so a decision that targets one reveals nothing where
    it ends; see :class:`~rasls.transforms.viewpoint_graph.ViewpointGraph`). On by default; the
    paper has no such mask (``chain=paper``, and ``chain=reach`` keeps the reach slots without
    it), and without it a policy can spend its decisions between two visited nodes."""
    budget_feature: bool = False
    """Give the policy the share of the episode's decision budget still left
    (``episode.max_decision_steps``) as a node feature, the same on every active node
    (:class:`~rasls.transforms.DecisionBudgetFeature`). The budget is part of the task (the
    comparison allows 32 decisions), and without it in the state a policy cannot tell an early
    decision from the last one; the paper's policy does not see it. A policy trained with it
    reads the budget it was trained with, so train it on the evaluation's budget."""
    utility_scale: float = 100.0
    """Frontier cells that make a node's utility feature 1."""
    visited_radius_m: float = 0.5
    semantics: bool = True
    """The semantic code column and the layout-match reward (off: the paper's ablation)."""
    semantic_normalization: str = "log"
    map_reward_scale: float = 1.0
    """``r_p`` per square metre of reliable new area (0 drops the term)."""
    map_reward_threshold: float = 0.18
    map_reward_open_kernel: int = 3
    layout_alpha: float = 1.0
    layout_depth: int = 3
    travel_scale: float = 0.3
    """``r_a`` per metre of what :attr:`travel_reading` reads (the paper leaves the scale open).
    With ``step`` (the default), 0.3 per metre driven, each metre paid once: by an estimate from
    the logged travel term, about what the paper's reading at 0.03 summed to over a training
    episode (1.0 per metre with a finishing bonus was measured and not kept: README, *Reproducing
    the paper's comparison*). With ``episode`` (the ``paper`` experiment), 0.03 per metre of the
    path so far: at 0.01 the first reach-slot policies drove 50 % farther than nearest frontier
    on the test offices."""
    travel_reading: str = "step"
    """What the travel term reads at each decision (:data:`TRAVEL_READINGS`): ``step`` (the
    default), this decision's drive only (each metre paid once, ``travel_scale`` per metre: the
    episode's total is its path times the scale), or ``episode``, the path since the episode
    began (the paper's ``r_a = -B(p_1, ..., p_i)``: every metre is paid again at every later
    decision, so each decision's reward depends on a path the policy does not observe, and a
    policy saves by making fewer, longer drives). Trained on seed 0 with the default slots,
    ``step`` at 0.3 explored the validation offices in 137.8 s against 151.2 s for ``episode``
    at 0.03 and the test offices in 294.3 against 292.0 s, with the same successes (README,
    *Reproducing the paper's comparison*)."""
    time_scale: float = 0.0
    """Reward per simulated second of a decision's drive, subtracted (0 drops the term, as the
    paper has it): the square metres of new area one second must reveal to pay for itself
    (:class:`~rasls.transforms.TimePenalty`)."""
    collision_penalty: float = -20.0
    frontier_reward_scale: float = 0.0
    """The ARiADNE-style reward per removed frontier cell (0: not in the chain)."""
    finish_bonus: float = 0.0
    """Reward on the decision that completes the exploration (coverage reaches
    ``episode.success_coverage``; :class:`~rasls.transforms.FinishBonus`), 0: not in the chain
    (the paper has none). ARiADNE pays +20 against 1/50 per frontier cell; the ``ariadne``
    experiment keeps that ratio, 10 at 0.01 per frontier cell."""

    def __post_init__(self) -> None:
        for name, least in (("lattice_rows", 2), ("lattice_cols", 2), ("neighbours", 1),
                            ("layout_depth", 0), ("map_reward_open_kernel", 0)):
            require_int(self, least, name)
        require_int(self, 0, "far_slots")
        require(self.far_slots < self.neighbours, "ChainConfig", "far_slots",
                f"must be below neighbours = {self.neighbours} (at least one nearest slot)",
                self.far_slots)
        require_positive(self, "utility_scale", "visited_radius_m", "far_separation_m",
                         "path_scale_m")
        require_non_negative(self, "map_reward_scale", "travel_scale", "time_scale",
                             "frontier_reward_scale", "finish_bonus", "map_reward_threshold")
        require(self.far_order in FAR_ORDERS, "ChainConfig", "far_order",
                f"must be one of {FAR_ORDERS}", self.far_order)
        require(self.travel_reading in TRAVEL_READINGS, "ChainConfig", "travel_reading",
                f"must be one of {TRAVEL_READINGS}", self.travel_reading)
        require(self.semantic_normalization in SEMANTIC_NORMALIZATIONS, "ChainConfig",
                "semantic_normalization", f"must be one of {SEMANTIC_NORMALIZATIONS}",
                self.semantic_normalization)


def from_mapping(cls: type[T], values: Mapping[str, Any] | None, where: str = "") -> T:
    """Config ``cls`` from a (possibly nested, partial) mapping of its fields; see
    :func:`rasls.structured.build`.

    Example:
        >>> from_mapping(WorldConfig, {"lidar": {"max_range_m": 5.0}}).lidar.max_range_m
        5.0
    """
    from rasls.structured import build

    return build(cls, values, where)
