"""Static workspace figures: (theta, phi) and (x, y) side by side, in the paper's green."""

from __future__ import annotations

from typing import Any

import numpy as np

from tdesign.design import Design
from tdesign.plots.style import COLORS, new_figure, torus_axes
from tdesign.workspace import CartesianWorkspace, GridClassification

__all__ = ["draw_cartesian", "draw_joint", "plot_workspace"]


def _rgba(mask: np.ndarray, color: str) -> np.ndarray:
    from matplotlib.colors import to_rgba

    img = np.zeros((*mask.shape, 4))
    img[mask] = to_rgba(color)
    return img


def draw_joint(ax: Any, grid: GridClassification, narrow: bool = True) -> None:
    """Fill the feasible cells of ``grid`` on ``ax`` (theta horizontal, phi vertical)."""
    ax.imshow(
        _rgba(grid.feasible.T, COLORS["workspace"]), origin="lower",
        extent=(-np.pi, np.pi, -np.pi, np.pi), interpolation="nearest", aspect="auto",
    )
    if narrow:
        ax.imshow(
            _rgba((grid.feasible & grid.antagonistic).T, COLORS["narrow"]), origin="lower",
            extent=(-np.pi, np.pi, -np.pi, np.pi), interpolation="nearest", aspect="auto",
        )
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


def plot_workspace(design: Design, grid: GridClassification, cart: CartesianWorkspace) -> Any:
    """Figure with the static workspace in (theta, phi) and in (x, y)."""
    from matplotlib.patches import Patch

    fig, (ax_j, ax_c) = new_figure(2)
    draw_joint(ax_j, grid)
    draw_cartesian(ax_c, cart)
    ax_j.set_title(f"{design.name}: static workspace in joint space")
    ax_c.set_title(f"{design.name}: static workspace in the plane")
    handles = [
        Patch(color=COLORS["workspace"], label="suspended region"),
        Patch(color=COLORS["narrow"], label="narrow region"),
    ]
    ax_c.legend(handles=handles, loc="upper right", fontsize=8)
    ax_j.legend(handles=handles, loc="upper right", fontsize=8)
    fig.tight_layout()
    return fig
