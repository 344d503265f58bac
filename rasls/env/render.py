"""Draw an episode: belief map, detected objects, executed trajectory and decision points.

Drawn on a :class:`matplotlib.figure.Figure` (no pyplot state, no backend switch), so importing
or calling this module leaves a notebook's or an application's matplotlib backend alone.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from rasls.mapping.cells import FREE, OCCUPIED, UNKNOWN
from rasls.mapping.grid import GridGeometry
from rasls.scene.model import SEMANTIC_CLASSES
from rasls.scene.render import CLASS_COLOURS

_BELIEF_GREY = {UNKNOWN: 0.6, FREE: 1.0, OCCUPIED: 0.0}
_MARGIN_M = 0.5
"""Margin around the mapped area in the picture."""
_CLASS_BLEND = 0.5
"""Weight of a detected class's colour over the belief's grey."""


def render_episode(belief: np.ndarray, semantic: np.ndarray, grid: GridGeometry,
                   trajectory_xy: np.ndarray, decision_xy: np.ndarray, out_png: str | Path,
                   title: str = "") -> Path:
    """Write a PNG of one episode and return its path.

    Args:
        belief: ``uint8 [H, W]`` final belief map.
        semantic: ``[H, W]`` class bits of the semantic layer.
        grid: the maps' grid.
        trajectory_xy: ``[T, 2]`` executed (true) positions in metres.
        decision_xy: ``[D, 2]`` robot positions at each decision.
    """
    out_png = Path(out_png)
    out_png.parent.mkdir(parents=True, exist_ok=True)
    lo, hi = mapped_extent(belief, grid)
    width_m, height_m = hi - lo
    fig = Figure(figsize=(8.5, 6.5 * height_m / max(width_m, 1e-6) + 0.5))
    ax = fig.subplots()
    ax.imshow(belief_rgb(belief, semantic), origin="lower", extent=map_extent(grid),
              interpolation="nearest")
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    if len(trajectory_xy):
        ax.plot(trajectory_xy[:, 0], trajectory_xy[:, 1], "-", color="tab:blue", lw=1.2,
                label="trajectory")
    if len(decision_xy):
        ax.plot(decision_xy[:, 0], decision_xy[:, 1], "o", color="tab:red", ms=4,
                label="decision points")
        ax.plot(decision_xy[:1, 0], decision_xy[:1, 1], "*", color="tab:green", ms=12,
                label="start")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title)
    add_class_legend(ax)
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)
    return out_png


def belief_rgb(belief: np.ndarray, semantic: np.ndarray) -> np.ndarray:
    """``float [H, W, 3]`` picture of a belief map (unknown grey, free white, occupied black)
    with each detected class's colour blended in where the semantic layer has its bit."""
    rgb = np.zeros((*belief.shape, 3))
    for value, grey in _BELIEF_GREY.items():
        rgb[belief == value] = grey
    bits = semantic.astype(np.int64)
    for index, name in enumerate(SEMANTIC_CLASSES):
        cells = (bits >> index) & 1 > 0
        rgb[cells] = (1 - _CLASS_BLEND) * rgb[cells] + _CLASS_BLEND * np.array(
            to_rgb(CLASS_COLOURS[name]))
    return rgb


def map_extent(grid: GridGeometry) -> tuple[float, float, float, float]:
    """``(left, right, bottom, top)`` of the whole map in metres, as ``imshow`` takes it."""
    x0, y0 = grid.origin_x_m, grid.origin_y_m
    sx, sy = grid.size_m
    return x0, x0 + sx, y0, y0 + sy


def mapped_extent(belief: np.ndarray, grid: GridGeometry) -> tuple[np.ndarray, np.ndarray]:
    """The lower-left and upper-right corners (metres) of the known cells with a margin, or of
    the whole map when nothing is known."""
    rows, cols = np.nonzero(belief != UNKNOWN)
    if not len(rows):
        left, right, bottom, top = map_extent(grid)
        return np.array([left, bottom]), np.array([right, top])
    lo = grid.cell_to_world(np.array([rows.min(), cols.min()])) - _MARGIN_M
    hi = grid.cell_to_world(np.array([rows.max(), cols.max()])) + _MARGIN_M
    return lo, hi


def add_class_legend(ax: Axes) -> None:
    """The axes' own labelled artists and one colour swatch per semantic class, right of it."""
    handles = [Line2D([], [], marker="s", ls="", color=CLASS_COLOURS[n], label=n)
               for n in SEMANTIC_CLASSES]
    ax.legend(handles=[*ax.get_legend_handles_labels()[0], *handles], fontsize=7,
              loc="upper left", bbox_to_anchor=(1.01, 1.0), framealpha=0.8)
