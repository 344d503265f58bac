"""Draw an episode: belief map, detected objects, executed trajectory and decision points."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from rasls.mapping.cells import FREE, OCCUPIED, UNKNOWN
from rasls.mapping.grid import GridGeometry
from rasls.scene.model import SEMANTIC_CLASSES
from rasls.scene.render import CLASS_COLOURS

_BELIEF_GREY = {UNKNOWN: 0.6, FREE: 1.0, OCCUPIED: 0.0}
_MARGIN_M = 0.5
"""Margin around the mapped area in the picture."""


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
    rgb = np.zeros((*belief.shape, 3))
    for value, grey in _BELIEF_GREY.items():
        rgb[belief == value] = grey
    for index, name in enumerate(SEMANTIC_CLASSES):
        cells = (semantic.astype(np.int64) >> index) & 1 > 0
        colour = np.array(matplotlib.colors.to_rgb(CLASS_COLOURS[name]))
        rgb[cells] = 0.5 * rgb[cells] + 0.5 * colour
    x0, y0 = grid.origin_x_m, grid.origin_y_m
    sx, sy = grid.size_m
    # Show the mapped part of the (possibly larger) map, with a margin of a few cells.
    rows, cols = np.nonzero(belief != UNKNOWN)
    if len(rows):
        lo = grid.cell_to_world(np.array([rows.min(), cols.min()])) - _MARGIN_M
        hi = grid.cell_to_world(np.array([rows.max(), cols.max()])) + _MARGIN_M
    else:
        lo, hi = np.array([x0, y0]), np.array([x0 + sx, y0 + sy])
    width_m, height_m = hi - lo
    fig, ax = plt.subplots(figsize=(8.5, 6.5 * height_m / max(width_m, 1e-6) + 0.5))
    ax.imshow(rgb, origin="lower", extent=(x0, x0 + sx, y0, y0 + sy), interpolation="nearest")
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
    handles = [plt.Line2D([], [], marker="s", ls="", color=CLASS_COLOURS[n], label=n)
               for n in SEMANTIC_CLASSES]
    ax.legend(handles=[*ax.get_legend_handles_labels()[0], *handles], fontsize=7,
              loc="upper left", bbox_to_anchor=(1.01, 1.0), framealpha=0.8)
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)
    plt.close(fig)
    return out_png
