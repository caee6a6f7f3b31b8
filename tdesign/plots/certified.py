"""Certified workspace figure: inner boxes, undecided boxes, and a grid workspace's outline."""

from __future__ import annotations

from typing import Any

import numpy as np

from tdesign.certified.branch import INSIDE, UNDECIDED, BoxSet
from tdesign.plots.style import COLORS, new_figure, torus_axes
from tdesign.workspace import GridClassification

__all__ = ["draw_boxes", "draw_certified", "plot_certified"]


def draw_boxes(ax: Any, boxes: BoxSet, status: int, color: str, alpha: float = 1.0) -> None:
    """Fill the boxes of one status on ``ax`` (theta horizontal, phi vertical) [rad]."""
    from matplotlib.collections import PolyCollection

    sel = boxes.select(boxes.status == status)
    t0, t1, p0, p1 = sel.edges()
    verts = np.stack([np.stack(c, axis=-1) for c in ((t0, p0), (t1, p0), (t1, p1), (t0, p1))], axis=1)
    ax.add_collection(PolyCollection(list(verts), facecolors=color, edgecolors="none", alpha=alpha, rasterized=True))


def draw_certified(ax: Any, title: str, boxes: BoxSet, grid: GridClassification | None = None) -> None:
    """Inner boxes (green), undecided boxes (red) and, on top, the grid workspace's outline."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    draw_boxes(ax, boxes, INSIDE, COLORS["workspace"])
    draw_boxes(ax, boxes, UNDECIDED, COLORS["parallel"])
    handles: list[Any] = [
        Patch(color=COLORS["workspace"], label="proven feasible"),
        Patch(color=COLORS["parallel"], label="undecided"),
    ]
    if grid is not None:
        ax.contour(grid.theta, grid.phi, grid.feasible.T.astype(float), [0.5],
                   colors="black", linewidths=0.5)
        handles.append(Line2D([], [], color="black", lw=0.5, label=f"grid {grid.n} outline"))
    ax.set_xlim(-np.pi, np.pi)
    ax.set_ylim(-np.pi, np.pi)
    torus_axes(ax)
    ax.set_title(title)
    ax.legend(handles=handles, loc="upper right", fontsize=8)


def plot_certified(title: str, boxes: BoxSet, grid: GridClassification | None = None) -> Any:
    """One-panel figure of :func:`draw_certified`."""
    fig, (ax,) = new_figure(1, width=6.0, height=5.4)
    draw_certified(ax, title, boxes, grid)
    fig.tight_layout()
    return fig
