"""Static workspace figures: (theta, phi) and (x, y) side by side, in the paper's green."""

from __future__ import annotations

from typing import Any

import numpy as np

from tdesign.design import Design
from tdesign.plots.style import COLORS, new_figure, torus_axes
from tdesign.regions import Regions
from tdesign.workspace import CartesianWorkspace, GridClassification

__all__ = ["draw_cartesian", "draw_indeterminate", "draw_joint", "outline", "plot_workspace"]


def _rgba(mask: np.ndarray, color: str) -> np.ndarray:
    from matplotlib.colors import to_rgba

    img = np.zeros((*mask.shape, 4))
    img[mask] = to_rgba(color)
    return img


def draw_joint(ax: Any, grid: GridClassification, regions: Regions | None = None) -> None:
    """Fill the feasible cells of ``grid`` on ``ax`` (theta horizontal, phi vertical).

    With ``regions``, the narrow region is drawn in its own colour and outlined, and
    the indeterminate poses are marked.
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
        outline(ax, regions.theta, regions.phi, regions.narrow)
        draw_indeterminate(ax, regions, space="joint")
    torus_axes(ax)


def outline(ax: Any, a: np.ndarray, b: np.ndarray, mask: np.ndarray, color: str = COLORS["pose"],
            width: float = 1.0) -> None:
    """Outline the cells of ``mask`` (indexed ``[i_a, j_b]``, cell centres ``a``, ``b``) on ``ax``.

    A region one or two cells wide (the narrow region in (x, y)) is a hairline as a fill;
    its outline stays visible at any figure size.
    """
    if not mask.any():
        return
    padded = np.pad(mask.T.astype(float), 1)
    da, db = a[1] - a[0], b[1] - b[0]
    aa = np.concatenate([[a[0] - da], a, [a[-1] + da]])
    bb = np.concatenate([[b[0] - db], b, [b[-1] + db]])
    ax.contour(aa, bb, padded, levels=[0.5], colors=color, linewidths=width)


def draw_cartesian(ax: Any, cart: CartesianWorkspace, narrow: bool = True) -> None:
    """Fill the static workspace in (x, y) [m] on ``ax``, the narrow region filled and outlined."""
    dx = cart.x[1] - cart.x[0]
    extent = (cart.x[0] - dx / 2, cart.x[-1] + dx / 2, cart.y[0] - dx / 2, cart.y[-1] + dx / 2)
    ax.imshow(_rgba(cart.feasible.T, COLORS["workspace"]), origin="lower", extent=extent,
              interpolation="nearest")
    if narrow:
        ax.imshow(_rgba(cart.narrow.T, COLORS["narrow"]), origin="lower", extent=extent,
                  interpolation="nearest")
        outline(ax, cart.x, cart.y, cart.narrow)
    pad = 0.04 * (extent[1] - extent[0])  # markers on the annulus' edge stay inside the frame
    ax.set_xlim(extent[0] - pad, extent[1] + pad)
    ax.set_ylim(extent[2] - pad, extent[3] + pad)
    ax.set_aspect("equal")
    from matplotlib.ticker import MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(5))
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
            label="indeterminate poses", zorder=5, clip_on=False)  # some lie on the frame (theta = pi)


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
        Patch(facecolor=COLORS["narrow"], edgecolor=COLORS["pose"], label="narrow region (outlined)"),
        Line2D([], [], linestyle="none", marker="x", color="k", label="indeterminate poses"),
    ]
    fig.tight_layout(rect=(0.0, 0.07, 1.0, 1.0))
    fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=8, frameon=False)  # off the data
    return fig
