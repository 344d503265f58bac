"""Top-down pictures of scenes: walls, furniture by class, the robot's start.

Drawn with matplotlib's Agg canvas directly (no pyplot state, no display needed). Underneath the
vector drawing lies the ground-truth raster at the lidar's height, so the picture also shows what a
perfect lidar map of the scene holds (desk legs, not desk tops).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, FancyArrow, Patch, Polygon

from rasls.config import MappingConfig, RobotConfig
from rasls.mapping.cells import OCCUPIED
from rasls.scene.model import OBSTACLE, SEMANTIC_CLASSES, Scene
from rasls.scene.raster import rasterize_scene
from rasls.scene.shapes import object_boxes, object_footprint, wall_box

CLASS_COLOURS: dict[str, str] = {
    "office_desk": "#1f77b4",
    "office_chair": "#6baed6",
    "breakfast_table": "#2ca02c",
    "breakfast_chair": "#98df8a",
    "sofa": "#d62728",
    "coffee_table": "#ff9896",
    OBSTACLE: "#8c8c8c",
}
"""The fill colour of each category (fixed, so pictures of different scenes compare)."""
WALL_COLOUR = "#222222"
START_COLOUR = "#ff7f0e"
RASTER_COLOUR = (0.55, 0.35, 0.55)
"""RGB of the lidar-height occupied cells drawn underneath."""
RASTER_ALPHA = 0.35

FIGURE_INCHES_PER_M = 0.6
"""Figure size per metre of scene; the legend adds a fixed margin."""
LEGEND_INCHES = 2.3
DPI = 120


def render_scene(scene: Scene, out_png: str | Path,
                 resolution_m: float = MappingConfig.resolution_m) -> Path:
    """Draw ``scene`` from above into the PNG file ``out_png``; returns its path.

    Args:
        scene: the scene to draw.
        out_png: where to write the picture (parent folders are created).
        resolution_m: cell size of the lidar-height raster drawn underneath, in metres.
    """
    out = Path(out_png)
    out.parent.mkdir(parents=True, exist_ok=True)
    width_m, height_m = scene.size_m
    figure = Figure(figsize=(width_m * FIGURE_INCHES_PER_M + LEGEND_INCHES,
                             height_m * FIGURE_INCHES_PER_M + 1.0), dpi=DPI)
    FigureCanvasAgg(figure)
    axes = figure.add_subplot(1, 1, 1)
    _draw_raster(axes, scene, resolution_m)
    _draw_walls(axes, scene)
    _draw_objects(axes, scene)
    _draw_start(axes, scene)
    (x0, y0), (x1, y1) = scene.bounds
    axes.set_xlim(x0 - 0.2, x1 + 0.2)
    axes.set_ylim(y0 - 0.2, y1 + 0.2)
    axes.set_aspect("equal")
    axes.set_xlabel("x (m)")
    axes.set_ylabel("y (m)")
    axes.set_title(f"{scene.name}  ({width_m:g} x {height_m:g} m)")
    axes.legend(handles=_legend(), loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8,
                frameon=False)
    figure.tight_layout()
    figure.savefig(out)
    return out


def _draw_raster(axes, scene: Scene, resolution_m: float) -> None:
    raster = rasterize_scene(scene, resolution_m=resolution_m)
    rgba = np.zeros((*raster.grid.shape, 4))
    occupied = raster.occupancy == OCCUPIED
    rgba[occupied, :3] = RASTER_COLOUR
    rgba[occupied, 3] = RASTER_ALPHA
    gx, gy = raster.grid.origin_x_m, raster.grid.origin_y_m
    ex, ey = raster.grid.size_m
    axes.imshow(rgba, origin="lower", extent=(gx, gx + ex, gy, gy + ey), interpolation="nearest",
                zorder=0)


def _draw_walls(axes, scene: Scene) -> None:
    for wall in scene.walls:
        axes.add_patch(Polygon(wall_box(wall).footprint(), closed=True, facecolor=WALL_COLOUR,
                               edgecolor=WALL_COLOUR, linewidth=0.5, zorder=3))


def _draw_objects(axes, scene: Scene) -> None:
    """Each object's footprint in its class colour, with the outlines of its parts on top."""
    for obj in scene.objects:
        colour = CLASS_COLOURS[obj.category]
        axes.add_patch(Polygon(object_footprint(obj), closed=True, facecolor=colour, alpha=0.55,
                               edgecolor=colour, linewidth=0.8, zorder=1))
        for box in object_boxes(obj):
            axes.add_patch(Polygon(box.footprint(), closed=True, fill=False, edgecolor="black",
                                   linewidth=0.3, zorder=2))


def _draw_start(axes, scene: Scene) -> None:
    start = scene.robot_start
    radius = RobotConfig.radius_m
    axes.add_patch(Circle((start.x, start.y), radius, facecolor=START_COLOUR, edgecolor="black",
                          linewidth=0.8, alpha=0.9, zorder=4))
    axes.add_patch(FancyArrow(start.x, start.y, 1.8 * radius * math.cos(start.yaw),
                              1.8 * radius * math.sin(start.yaw), width=0.04,
                              head_width=0.16, head_length=0.12, length_includes_head=True,
                              color="black", zorder=5))


def _legend() -> list[Patch]:
    handles = [Patch(facecolor=CLASS_COLOURS[name], alpha=0.8, label=name)
               for name in (*SEMANTIC_CLASSES, OBSTACLE)]
    handles.append(Patch(facecolor=WALL_COLOUR, label="wall"))
    handles.append(Patch(facecolor=(*RASTER_COLOUR, RASTER_ALPHA),
                         label="occupied at lidar height"))
    handles.append(Patch(facecolor=START_COLOUR, edgecolor="black", label="robot start"))
    return handles
