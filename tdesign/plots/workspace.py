"""Static workspace figures: (theta, phi) and (x, y) side by side, in the paper's green."""

from __future__ import annotations

from typing import Any

import numpy as np

from tdesign.design import Design
from tdesign.plots.style import COLORS, new_figure, torus_axes
from tdesign.regions import Regions
from tdesign.workspace import CartesianWorkspace, GridClassification

__all__ = ["draw_cartesian", "draw_indeterminate", "draw_joint", "plot_workspace"]


def _rgba(mask: np.ndarray, color: str) -> np.ndarray:
    from matplotlib.colors import to_rgba

    img = np.zeros((*mask.shape, 4))
    img[mask] = to_rgba(color)
    return img


def draw_joint(ax: Any, grid: GridClassification, regions: Regions | None = None) -> None:
    """Fill the feasible cells of ``grid`` on ``ax`` (theta horizontal, phi vertical).

    With ``regions``, the narrow region is drawn in its own colour and the
    indeterminate poses are marked.
    """
    ax.imshow(
        _rgba(grid.feasible.T, COLORS["workspace"]), origin="lower",
        extent=(-np.pi, np.pi, -np.pi, np.pi), interpolation="nearest", aspect="auto",
    )
    if regions is not None:
        ax.imshow(
            _rgba(regions.narrow.T, COLORS["narrow"]), origin="lower",
            extent=(-np.pi, np.pi, -np.pi, np.pi), interpolation="nearest", aspect="auto",
        )
        draw_indeterminate(ax, regions, space="joint")
    torus_axes(ax)


def draw_cartesian(ax: Any, cart: CartesianWorkspace, narrow: bool = True) -> None:
    """Fill the static workspace in (x, y) [m] on ``ax``."""
    dx = cart.x[1] - cart.x[0]
    extent = (cart.x[0] - dx / 2, cart.x[-1] + dx / 2, cart.y[0] - dx / 2, cart.y[-1] + dx / 2)
    ax.imshow(_rgba(cart.feasible.T, COLORS["workspace"]), origin="lower", extent=extent,
              interpolation="nearest")
    if narrow:
        ax.imshow(_rgba(cart.narrow.T, COLORS["narrow"]), origin="lower", extent=extent,
                  interpolation="nearest")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def draw_indeterminate(ax: Any, regions: Regions, space: str = "joint") -> None:
    """Mark the indeterminate poses (``space`` ``"joint"``: theta, phi; ``"cartesian"``: x, y)."""
    if not regions.poses:
        return
    if space == "joint":
        u = [z.theta for z in regions.poses]
        v = [z.phi for z in regions.poses]
    else:
        u = [z.x for z in regions.poses]
        v = [z.y for z in regions.poses]
    ax.plot(u, v, linestyle="none", marker="x", color="k", markersize=6, mew=1.2,
            label="indeterminate poses", zorder=5)


def plot_workspace(
    design: Design, grid: GridClassification, cart: CartesianWorkspace, regions: Regions
) -> Any:
    """Figure with the static workspace in (theta, phi) and in (x, y), regions and Z marked."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    fig, (ax_j, ax_c) = new_figure(2)
    draw_joint(ax_j, grid, regions)
    draw_cartesian(ax_c, cart)
    draw_indeterminate(ax_c, regions, space="cartesian")
    ax_j.set_title(f"{design.name}: static workspace in joint space")
    ax_c.set_title(f"{design.name}: static workspace in the plane")
    handles = [
        Patch(color=COLORS["workspace"], label="suspended region"),
        Patch(color=COLORS["narrow"], label="narrow region"),
        Line2D([], [], linestyle="none", marker="x", color="k", label="indeterminate poses"),
    ]
    ax_c.legend(handles=handles, loc="upper right", fontsize=8)
    ax_j.legend(handles=handles, loc="upper right", fontsize=8)
    fig.tight_layout()
    return fig
