"""Occupancy images as scenes: ROS ``map_server`` maps and plain floor-plan pictures.

Two inputs are supported:

* a ROS ``map_server`` map: a YAML file next to (or naming) its PGM or PNG image::

      image: office.pgm            # relative to the YAML file's folder, or absolute
      resolution: 0.05             # metres per pixel
      origin: [-3.0, -2.5, 0.0]    # x, y (metres) of the image's lower-left corner; yaw (rad)
      negate: 0
      occupied_thresh: 0.65
      free_thresh: 0.196
      mode: trinary                # optional

  :func:`load_map_yaml` reads it, and :func:`rasls.scene.load_scene` hands such a file here (a
  mapping with an ``image`` key and no ``format`` key);
* a plain PNG or PGM floor plan with a resolution given by the caller
  (:func:`load_occupancy_image`): dark pixels are walls.

Pixels are classified as ``map_server`` does. With ``v`` the grey value (the mean of the colour
channels of a colour image; the alpha channel is not part of it) on a scale whose maximum ``M`` is
255 for 8-bit and 65535 for 16-bit images, the occupancy probability is ``p = (M - v) / M``, or
``p = v / M`` with ``negate: 1``; ``p > occupied_thresh`` is occupied, ``p < free_thresh`` free,
anything else unknown. Modes: ``trinary`` (the default) exactly so; ``scale`` also treats every
pixel that is not fully opaque as unknown, and its in-between probabilities (which ``map_server``
keeps as 1..99) as unknown too, since a scene has no partial walls; ``raw`` is refused (its cell
values are not brightness). ``occupied_thresh`` and ``free_thresh`` default to ``map_server``'s
0.65 and 0.196, ``negate`` to 0; other keys of the YAML file are ignored.

Geometry: image row 0 is the top of the map (largest ``y``); cell ``(r, c)`` of an ``H``-row
image spans ``x`` in ``[x0 + c * res, x0 + (c + 1) * res]`` and ``y`` in
``[y0 + (H - r - 1) * res, y0 + (H - r) * res]``, where ``(x0, y0)`` is the origin. A rotated
origin (non-zero yaw) is refused. The scene's bounds are the image's extent, its name the file's
stem, its :attr:`~rasls.scene.model.Scene.source` the file.

Occupied cells (and unknown ones unless ``unknown="free"``: the robot cannot enter space the map
does not know, and outside a building is usually unknown) become walls: the cells are covered by
disjoint rectangles (:func:`occupied_rectangles`), and each rectangle becomes one
:class:`~rasls.scene.model.Wall` whose box (:func:`rasls.scene.shapes.wall_box`) covers exactly the
rectangle. The scene holds no objects. Without a given start the robot starts at the free cell of
the largest free region farthest from anything blocked (:func:`choose_start`), yaw 0.

Every refusal is a :class:`~rasls.scene.validation.SceneError` naming the file, the entry and the
rule. Mind that an environment's belief map has a fixed size (``mapping.map_size_m``, 16 x 16 m by
default, so at most 320 x 320 pixels at 0.05 m): :func:`rasls.env.simulation.map_grid_for` refuses
a larger scene.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, NamedTuple

import cv2
import numpy as np
import yaml

from rasls.config import RobotConfig
from rasls.scene.model import DEFAULT_WALL_HEIGHT_M, RobotStart, Scene, Wall
from rasls.scene.validation import SceneError, check_scene, number_problem, show_value

FREE_CELL = 0
"""A free cell of an occupancy grid (ROS ``nav_msgs/OccupancyGrid`` value)."""
OCCUPIED_CELL = 100
"""An occupied cell."""
UNKNOWN_CELL = -1
"""A cell neither free nor occupied."""
CELL_DTYPE = np.int8

DEFAULT_OCCUPIED_THRESH = 0.65
"""``map_server``'s usual ``occupied_thresh``."""
DEFAULT_FREE_THRESH = 0.196
"""``map_server``'s usual ``free_thresh``."""
MAP_MODES: tuple[str, ...] = ("trinary", "scale")
"""The ``map_server`` modes supported (``raw`` is not)."""
UNKNOWN_POLICIES: tuple[str, ...] = ("occupied", "free")
"""What unknown cells become."""
IMAGE_SUFFIXES: tuple[str, ...] = (".png", ".pgm")
"""File suffixes read as occupancy images."""
MAP_YAML_KEYS: tuple[str, ...] = ("image", "resolution", "origin", "negate", "occupied_thresh",
                                  "free_thresh", "mode")
"""The keys of a ``map_server`` YAML file read here (others are ignored)."""
ORIGIN_YAW_TOLERANCE_RAD = 1e-9
"""An origin yaw closer to 0 than this counts as 0."""
_DISTANCE_TIE = 1e-3
"""Distances (cells) closer than this to the largest count as equally far for the start."""

UnknownPolicy = Literal["occupied", "free"]
StartPose = tuple[float, float, float] | tuple[float, float]


@dataclass(frozen=True)
class OccupancyImageOptions:
    """How pixels become cells and cells become walls.

    Attributes:
        occupied_thresh: occupancy probability above which a pixel is occupied, in [0, 1].
        free_thresh: probability below which a pixel is free, in [0, 1], below
            ``occupied_thresh``.
        negate: ``False``: dark pixels are occupied (``p = (M - v) / M``); ``True``: light ones
            are (``p = v / M``).
        mode: ``"trinary"`` or ``"scale"`` (see the module's description).
        unknown: ``"occupied"`` (walls, the default) or ``"free"``: what unknown cells become.
        wall_height_m: the height of every wall, metres.
    """

    occupied_thresh: float = DEFAULT_OCCUPIED_THRESH
    free_thresh: float = DEFAULT_FREE_THRESH
    negate: bool = False
    mode: str = "trinary"
    unknown: UnknownPolicy = "occupied"
    wall_height_m: float = DEFAULT_WALL_HEIGHT_M


class CellRect(NamedTuple):
    """A rectangle of image cells: top row, left column, and its size in rows and columns."""

    row: int
    col: int
    rows: int
    cols: int


# --------------------------------------------------------------------------------------------------
# Loading


def load_map_yaml(path: str | Path, *, unknown: UnknownPolicy = "occupied",
                  start: StartPose | None = None, robot: RobotConfig | None = None,
                  wall_height_m: float = DEFAULT_WALL_HEIGHT_M) -> Scene:
    """Read a ROS ``map_server`` map (YAML file and image) as a scene.

    Args:
        path: the YAML file.
        unknown: what unknown cells become, ``"occupied"`` or ``"free"``.
        start: the robot's start ``(x, y[, yaw])`` in metres and radians; chosen by
            :func:`choose_start` when ``None``.
        robot: the robot that must fit at the start; :class:`RobotConfig` by default.
        wall_height_m: the height of the walls, metres.

    Raises:
        SceneError: the file cannot be read, breaks a rule of the format, or the map has no room
            for the robot.
    """
    path = Path(path)
    source = str(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as err:
        raise SceneError(source, "file", f"cannot be read ({err})") from err
    except (yaml.YAMLError, ValueError) as err:
        raise SceneError(source, "document", f"invalid YAML ({err})") from err
    return scene_from_map_yaml(data, source=source, path=path, unknown=unknown, start=start,
                               robot=robot, wall_height_m=wall_height_m)


def scene_from_map_yaml(data: Any, source: str = "<map>", path: Path | None = None, *,
                        unknown: UnknownPolicy = "occupied", start: StartPose | None = None,
                        robot: RobotConfig | None = None,
                        wall_height_m: float = DEFAULT_WALL_HEIGHT_M) -> Scene:
    """Build a scene from the parsed YAML document ``data`` of a ``map_server`` map.

    Args:
        data: the document, a mapping with at least ``image``, ``resolution`` and ``origin``.
        source: the name used in error messages.
        path: the YAML file: a relative ``image`` is read from its folder (from the working
            folder when ``None``), and it is the scene's name (stem) and source.
        unknown, start, robot, wall_height_m: as for :func:`load_map_yaml`.

    Raises:
        SceneError: as for :func:`load_map_yaml`.
    """
    if not isinstance(data, Mapping):
        raise SceneError(source, "top level", f"a map_server map must be a mapping with keys "
                                              f"{', '.join(MAP_YAML_KEYS)}; got {show_value(data)}")
    for key in ("image", "resolution", "origin"):
        if key not in data:
            raise SceneError(source, key, "required key of a map_server map is missing "
                                          "(required: image, resolution, origin)")
    image = data["image"]
    if not isinstance(image, str) or not image.strip():
        raise SceneError(source, "image", f"must be the image file's path, got {show_value(image)}")
    image_path = Path(image)
    if not image_path.is_absolute():
        image_path = (path.parent if path is not None else Path()) / image_path
    resolution = _resolution(data["resolution"], source)
    origin = _origin(data["origin"], source)
    negate = data.get("negate", 0)
    if isinstance(negate, bool) or negate not in (0, 1):
        raise SceneError(source, "negate", f"must be 0 or 1, got {show_value(negate)}")
    mode = data.get("mode", "trinary")
    options = OccupancyImageOptions(
        occupied_thresh=_number(data.get("occupied_thresh", DEFAULT_OCCUPIED_THRESH),
                                "occupied_thresh", source),
        free_thresh=_number(data.get("free_thresh", DEFAULT_FREE_THRESH), "free_thresh", source),
        negate=bool(negate), mode=mode, unknown=unknown, wall_height_m=wall_height_m)
    _check_options(options, source)
    name = path.stem if path is not None else image_path.stem
    pixels = read_image(image_path, source, f"the image named by `image: {image}`")
    cells = occupancy_from_pixels(pixels, options)
    return scene_from_occupancy(cells, resolution, origin, name=name, start=start,
                                options=options, robot=robot, source=source, path=path)


def load_occupancy_image(path: str | Path, resolution_m: float, *,
                         start: StartPose | None = None,
                         origin: tuple[float, float] = (0.0, 0.0),
                         options: OccupancyImageOptions | None = None,
                         robot: RobotConfig | None = None) -> Scene:
    """Read a PNG or PGM floor plan as a scene: dark pixels are walls (unless negated).

    Args:
        path: the image, 8- or 16-bit, grey or colour (with or without alpha).
        resolution_m: the side of one pixel, metres.
        start: the robot's start ``(x, y[, yaw])`` in metres and radians; chosen by
            :func:`choose_start` when ``None``.
        origin: ``(x, y)`` in metres of the image's lower-left corner.
        options: thresholds and policies; ``map_server``'s defaults when ``None``.
        robot: the robot that must fit at the start; :class:`RobotConfig` by default.

    Raises:
        SceneError: the image cannot be read, an argument breaks a rule, or the map has no room
            for the robot.
    """
    path = Path(path)
    source = str(path)
    options = options or OccupancyImageOptions()
    resolution = _resolution(resolution_m, source)
    origin_xy = _origin(list(origin), source)
    _check_options(options, source)
    pixels = read_image(path, source, "the image")
    cells = occupancy_from_pixels(pixels, options)
    return scene_from_occupancy(cells, resolution, origin_xy, name=path.stem, start=start,
                                options=options, robot=robot, source=source, path=path)


def read_image(path: Path, source: str, what: str = "the image") -> np.ndarray:
    """The pixels of a PNG or PGM file as OpenCV reads them unchanged (``uint8`` or ``uint16``).

    Raises:
        SceneError: naming ``source`` and the image path, when the file is missing, cannot be
            decoded, or has a pixel type other than 8 or 16 bits.
    """
    if not path.is_file():
        raise SceneError(source, "image", f"{what} '{path}' does not exist (or is not a file)")
    pixels = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if pixels is None or pixels.size == 0:
        raise SceneError(source, "image", f"{what} '{path}' cannot be read as an image (OpenCV "
                                          "could not decode it; expected a PGM or PNG file)")
    if pixels.dtype not in (np.uint8, np.uint16):
        raise SceneError(source, "image", f"{what} '{path}' has {pixels.dtype} pixels; only 8- "
                                          "and 16-bit images are supported")
    return pixels


def occupancy_from_pixels(pixels: np.ndarray,
                          options: OccupancyImageOptions | None = None) -> np.ndarray:
    """Classify pixels as ``map_server`` does: ``int8 H x W`` of :data:`FREE_CELL`,
    :data:`OCCUPIED_CELL` and :data:`UNKNOWN_CELL`, in image orientation (row 0 at the top).

    Args:
        pixels: ``uint8`` or ``uint16``, ``H x W`` grey, ``H x W x 2`` grey and alpha,
            ``H x W x 3`` colour or ``H x W x 4`` colour and alpha (OpenCV's channel order; the
            mean of the colour channels is the grey value).
        options: thresholds, ``negate`` and ``mode``.

    Example:
        >>> occupancy_from_pixels(np.array([[0, 80, 128, 254]], dtype=np.uint8)).tolist()
        [[100, 100, -1, 0]]
    """
    options = options or OccupancyImageOptions()
    pixels = np.asarray(pixels)
    full = float(np.iinfo(pixels.dtype).max) if pixels.dtype.kind in "ui" else 1.0
    if pixels.ndim == 3 and pixels.shape[2] == 1:
        pixels = pixels[..., 0]
    alpha: np.ndarray | None = None
    if pixels.ndim == 2:
        grey = pixels.astype(np.float64)
    elif pixels.ndim == 3 and pixels.shape[2] in (2, 3, 4):
        colour = pixels.shape[2] - 1 if pixels.shape[2] in (2, 4) else pixels.shape[2]
        grey = pixels[..., :colour].astype(np.float64).mean(axis=2)
        if colour < pixels.shape[2]:
            alpha = pixels[..., colour]
    else:
        raise ValueError(f"pixels of shape {pixels.shape} are not an image (H x W or H x W x C, "
                         "C = 1..4)")
    probability = grey / full if options.negate else (full - grey) / full
    cells = np.full(grey.shape, UNKNOWN_CELL, dtype=CELL_DTYPE)
    cells[probability > options.occupied_thresh] = OCCUPIED_CELL
    cells[probability < options.free_thresh] = FREE_CELL
    if options.mode == "scale" and alpha is not None:
        cells[alpha < full] = UNKNOWN_CELL
    return cells


# --------------------------------------------------------------------------------------------------
# Cells to a scene


def scene_from_occupancy(cells: np.ndarray, resolution_m: float,
                         origin: tuple[float, float] = (0.0, 0.0), *, name: str = "occupancy",
                         start: StartPose | None = None,
                         options: OccupancyImageOptions | None = None,
                         robot: RobotConfig | None = None, source: str = "<occupancy>",
                         path: Path | None = None) -> Scene:
    """Build a scene from an occupancy grid in image orientation (row 0 at the top).

    Args:
        cells: ``H x W`` of :data:`FREE_CELL`, :data:`OCCUPIED_CELL` and :data:`UNKNOWN_CELL`.
        resolution_m: the side of one cell, metres.
        origin: ``(x, y)`` in metres of the grid's lower-left corner.
        name: the scene's name.
        start: the robot's start ``(x, y[, yaw])``; :func:`choose_start` picks one when ``None``.
        options: ``unknown`` and ``wall_height_m`` are used.
        robot: the robot that must fit at the start; :class:`RobotConfig` by default.
        source: the name used in error messages.
        path: stored as the scene's source.

    Raises:
        SceneError: no free cell, a start outside the free cells or too close to a wall, or a
            scene that breaks :func:`~rasls.scene.validation.check_scene`.

    Example:
        >>> cells = np.full((20, 30), FREE_CELL, dtype=CELL_DTYPE)
        >>> cells[[0, -1], :] = OCCUPIED_CELL  # a closed 3 x 2 m room
        >>> cells[:, [0, -1]] = OCCUPIED_CELL
        >>> scene = scene_from_occupancy(cells, 0.1, name="room")
        >>> scene.bounds, len(scene.walls)
        (((0.0, 0.0), (3.0, 2.0)), 4)
        >>> wall = scene.walls[0]  # the top row: a box 3 m long and one cell thick
        >>> np.round([*wall.start, *wall.end, wall.thickness_m], 6).tolist()
        [0.05, 1.95, 2.95, 1.95, 0.1]
        >>> start = scene.robot_start  # in the middle of the room
        >>> round(start.x, 6), round(start.y, 6), start.yaw
        (1.45, 1.05, 0.0)
    """
    options = options or OccupancyImageOptions()
    robot = robot or RobotConfig()
    _check_options(options, source)
    resolution = _resolution(resolution_m, source)
    cells = np.asarray(cells)
    if cells.ndim != 2 or cells.size == 0:
        raise SceneError(source, "image", f"must be a non-empty 2-D grid, got shape {cells.shape}")
    ox, oy = float(origin[0]), float(origin[1])
    rows, cols = cells.shape
    free = cells == FREE_CELL
    if options.unknown == "free":
        free |= cells == UNKNOWN_CELL
    if not free.any():
        raise SceneError(source, "image", f"the map has no free space: no pixel has an occupancy "
                                          f"probability below free_thresh = {options.free_thresh}"
                                          + ("" if options.unknown == "free" else
                                             " (unknown pixels count as occupied)"))
    walls = tuple(
        wall for rect in occupied_rectangles(~free)
        for wall in rectangle_walls(rect, rows, resolution, (ox, oy), options.wall_height_m))
    bounds = ((ox, oy), (ox + cols * resolution, oy + rows * resolution))
    if start is None:
        robot_start, chosen = choose_start(free, resolution, (ox, oy)), True
    else:
        robot_start, chosen = _given_start(start, free, resolution, (ox, oy), source), False
    scene = Scene(name=name, bounds=bounds, walls=walls, objects=(), robot_start=robot_start,
                  source=path)
    try:
        check_scene(scene, source, robot=robot)
    except SceneError as err:
        if not chosen or err.entry != "robot.start":
            raise
        raise SceneError(source, "robot.start",
                         f"the map has no room for the robot (radius {robot.radius_m} m): even "
                         f"the free cell farthest from walls and unknown space, at "
                         f"{[robot_start.x, robot_start.y]}, is too close to one ({err.rule})"
                         ) from err
    return scene


def occupied_rectangles(mask: np.ndarray) -> list[CellRect]:
    """Disjoint rectangles whose union is the ``True`` cells of ``mask`` (``H x W`` bool).

    A greedy cover: each row's maximal horizontal runs, and runs spanning the same columns in
    consecutive rows are stacked into one rectangle. Sorted by top row, then left column.

    Example:
        >>> mask = np.array([[1, 1, 1, 1],
        ...                  [1, 0, 0, 1],
        ...                  [1, 0, 0, 1]], dtype=bool)
        >>> for rect in occupied_rectangles(mask):
        ...     print(rect)
        CellRect(row=0, col=0, rows=1, cols=4)
        CellRect(row=1, col=0, rows=2, cols=1)
        CellRect(row=1, col=3, rows=2, cols=1)
    """
    mask = np.asarray(mask, dtype=bool)
    rows, cols = mask.shape
    padded = np.zeros((rows, cols + 2), dtype=np.int8)
    padded[:, 1:-1] = mask
    edges = np.diff(padded, axis=1)
    rects: list[CellRect] = []
    open_runs: dict[tuple[int, int], int] = {}  # (first col, end col) -> first row
    for row in range(rows + 1):
        if row < rows:
            line = edges[row]
            runs = set(zip(np.flatnonzero(line == 1).tolist(),
                           np.flatnonzero(line == -1).tolist(), strict=True))
        else:
            runs = set()
        for run in [run for run in open_runs if run not in runs]:
            first = open_runs.pop(run)
            rects.append(CellRect(first, run[0], row - first, run[1] - run[0]))
        for run in runs:
            open_runs.setdefault(run, row)
    rects.sort()
    return rects


def rectangle_walls(rect: CellRect, image_rows: int, resolution_m: float,
                    origin: tuple[float, float] = (0.0, 0.0),
                    height_m: float = DEFAULT_WALL_HEIGHT_M) -> tuple[Wall, ...]:
    """The walls whose boxes cover exactly the rectangle ``rect`` of an ``image_rows``-row grid.

    A wall runs along the rectangle's longer side, as thick as the shorter side, its ends pulled
    in by half the thickness (:func:`~rasls.scene.shapes.wall_box` extends them again). A square
    needs two walls (two halves), since a wall must have a length.

    Args:
        rect: the rectangle, in cells (row 0 at the top).
        image_rows: the grid's number of rows.
        resolution_m: the side of one cell, metres.
        origin: ``(x, y)`` in metres of the grid's lower-left corner.
        height_m: the walls' height, metres.
    """
    # Corners in cell units from the lower-left corner (exact in floating point), then metres.
    u0, u1 = rect.col, rect.col + rect.cols
    v0, v1 = image_rows - rect.row - rect.rows, image_rows - rect.row
    if rect.rows == rect.cols:  # two halves, each twice as long as it is thick
        vm = (v0 + v1) / 2
        return (_box_wall(u0, v0, u1, vm, resolution_m, origin, height_m),
                _box_wall(u0, vm, u1, v1, resolution_m, origin, height_m))
    return (_box_wall(u0, v0, u1, v1, resolution_m, origin, height_m),)


def _box_wall(u0: float, v0: float, u1: float, v1: float, resolution_m: float,
              origin: tuple[float, float], height_m: float) -> Wall:
    """The wall whose box is the rectangle ``[u0, u1] x [v0, v1]`` in cells (not a square)."""
    ox, oy = origin
    width, depth = u1 - u0, v1 - v0
    if width > depth:
        v, half_t = (v0 + v1) / 2, depth / 2
        ends = ((u0 + half_t, v), (u1 - half_t, v))
        thickness = depth
    else:
        u, half_t = (u0 + u1) / 2, width / 2
        ends = ((u, v0 + half_t), (u, v1 - half_t))
        thickness = width
    (ua, va), (ub, vb) = ends
    return Wall((float(ox + ua * resolution_m), float(oy + va * resolution_m)),
                (float(ox + ub * resolution_m), float(oy + vb * resolution_m)),
                thickness_m=float(thickness * resolution_m), height_m=float(height_m))


def choose_start(free: np.ndarray, resolution_m: float,
                 origin: tuple[float, float] = (0.0, 0.0)) -> RobotStart:
    """The centre of the free cell of the largest free region farthest from anything blocked.

    The region is the largest 8-connected component of ``free``; distances come from
    ``cv2.distanceTransform`` (Euclidean, between cell centres), with the grid's border counted as
    blocked. Of equally far cells, the one nearest the region's centroid is taken (the topmost,
    then leftmost of those). The yaw is 0.

    Args:
        free: ``H x W`` bool in image orientation (row 0 at the top), with a free cell.
        resolution_m: the side of one cell, metres.
        origin: ``(x, y)`` in metres of the grid's lower-left corner.
    """
    free = np.asarray(free, dtype=bool)
    count, labels = cv2.connectedComponents(free.astype(np.uint8), connectivity=8)
    if count < 2:
        raise ValueError("choose_start: the grid has no free cell")
    sizes = np.bincount(labels.ravel(), minlength=count)
    sizes[0] = 0  # the blocked cells
    largest = int(np.argmax(sizes))
    padded = np.pad(free, 1, constant_values=False).astype(np.uint8)
    distance = cv2.distanceTransform(padded, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)[1:-1, 1:-1]
    region = labels == largest
    distance[~region] = -1.0
    # Of the farthest cells (ties are common in a rectangular room), the one nearest the region's
    # centroid, so that the robot starts in the middle of the room.
    far_rows, far_cols = np.nonzero(distance >= distance.max() - _DISTANCE_TIE)
    centre_r, centre_c = (float(v.mean()) for v in np.nonzero(region))
    nearest = int(np.argmin((far_rows - centre_r) ** 2 + (far_cols - centre_c) ** 2))
    row, col = int(far_rows[nearest]), int(far_cols[nearest])
    x = origin[0] + (col + 0.5) * resolution_m
    y = origin[1] + (free.shape[0] - row - 0.5) * resolution_m
    return RobotStart(float(x), float(y), 0.0)


# --------------------------------------------------------------------------------------------------
# Checks


def _given_start(start: Sequence[float], free: np.ndarray, resolution_m: float,
                 origin: tuple[float, float], source: str) -> RobotStart:
    """The caller's start, which must be 2 or 3 finite numbers on a free cell."""
    if isinstance(start, (str, bytes)) or not isinstance(start, Sequence) \
            or len(start) not in (2, 3):
        raise SceneError(source, "robot.start", f"must be (x, y) or (x, y, yaw), got "
                                                f"{show_value(start)}")
    values = [_number(v, f"robot.start[{i}]", source) for i, v in enumerate(start)]
    x, y = values[0], values[1]
    yaw = values[2] if len(values) == 3 else 0.0
    rows, cols = free.shape
    col = math.floor((x - origin[0]) / resolution_m)
    row = rows - 1 - math.floor((y - origin[1]) / resolution_m)
    if not (0 <= row < rows and 0 <= col < cols):
        raise SceneError(source, "robot.start", f"start {[x, y]} lies outside the map "
                                                f"(its extent is {cols} x {rows} cells from "
                                                f"{list(origin)}, {resolution_m} m each)")
    if not free[row, col]:
        raise SceneError(source, "robot.start", f"start {[x, y]} is not on a free cell (image "
                                                f"row {row}, column {col} is occupied or "
                                                "unknown)")
    return RobotStart(x, y, yaw)


def _check_options(options: OccupancyImageOptions, source: str) -> None:
    """Thresholds in [0, 1] with ``free_thresh < occupied_thresh``, a known mode and policy."""
    for key in ("occupied_thresh", "free_thresh"):
        value = _number(getattr(options, key), key, source)
        if not 0.0 <= value <= 1.0:
            raise SceneError(source, key, f"must lie in [0, 1] (an occupancy probability), got "
                                          f"{value!r}")
    if not options.free_thresh < options.occupied_thresh:
        raise SceneError(source, "free_thresh", f"must be below occupied_thresh, got "
                                                f"free_thresh = {options.free_thresh!r} and "
                                                f"occupied_thresh = {options.occupied_thresh!r}")
    if options.mode not in MAP_MODES:
        raise SceneError(source, "mode", f"unsupported mode {show_value(options.mode)}; supported: "
                                         f"{', '.join(MAP_MODES)}")
    if options.unknown not in UNKNOWN_POLICIES:
        raise SceneError(source, "unknown", f"must be one of {', '.join(UNKNOWN_POLICIES)}, got "
                                            f"{show_value(options.unknown)}")
    height = _number(options.wall_height_m, "wall_height", source)
    if not height > 0:
        raise SceneError(source, "wall_height", f"must be positive, got {height!r}")


def _number(value: Any, entry: str, source: str) -> float:
    """``value`` as a finite float; a :class:`SceneError` otherwise."""
    rule = number_problem(value)
    if rule:
        raise SceneError(source, entry, rule)
    return float(value)


def _resolution(value: Any, source: str) -> float:
    """``value`` as a positive finite float (metres per pixel); a :class:`SceneError` otherwise."""
    resolution = _number(value, "resolution", source)
    if not resolution > 0:
        raise SceneError(source, "resolution", f"must be positive (metres per pixel), got "
                                               f"{value!r}")
    return resolution


def _origin(value: Any, source: str) -> tuple[float, float]:
    """``[x, y, yaw]`` (or ``[x, y]``) with a zero yaw, as ``(x, y)``."""
    if not isinstance(value, (list, tuple)) or len(value) not in (2, 3):
        raise SceneError(source, "origin", f"must be a list [x, y, yaw] (metres, radians), got "
                                           f"{show_value(value)}")
    numbers = [_number(v, f"origin[{i}]", source) for i, v in enumerate(value)]
    if len(numbers) == 3 and abs(numbers[2]) > ORIGIN_YAW_TOLERANCE_RAD:
        raise SceneError(source, "origin[2]", f"a rotated map (origin yaw {numbers[2]!r} rad) is "
                                              "not supported; only yaw 0 is (rotate the image "
                                              "instead)")
    return (numbers[0], numbers[1])
