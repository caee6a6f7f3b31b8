"""The tip's static workspace of a stack: the map of reached cells coloured by the span of
tip orientations, with the cells of the stack's singular configurations."""

from __future__ import annotations

from typing import Any

import numpy as np

from tdesign.plots.style import COLORS, new_figure

__all__ = ["draw_tip_workspace", "plot_tip_workspace"]


def draw_tip_workspace(ax: Any, tip: Any) -> Any:
    """Draw a :class:`tdesign.stack.tip.TipWorkspace` on ``ax``; returns the colour mesh."""
    from tdesign.stack.tip import PARALLEL, SERIAL

    dx = float(tip.x[1] - tip.x[0])
    extent = (tip.x[0] - dx / 2, tip.x[-1] + dx / 2, tip.y[0] - dx / 2, tip.y[-1] + dx / 2)
    span = np.ma.masked_invalid(tip.orientation_range.T)
    mesh = ax.imshow(span, origin="lower", extent=extent, interpolation="nearest", cmap="viridis",
                     vmin=0.0, vmax=2 * np.pi)
    for bit, key, label in ((PARALLEL, "parallel", "det $W_k$ = 0"),
                            (SERIAL, "serial", r"$\phi_k = \theta_k \pm \pi/2$")):
        mask = ((tip.flags & bit) > 0).T
        if mask.any():
            ax.contour(np.linspace(extent[0], extent[1], mask.shape[1]), np.linspace(extent[2], extent[3],
                       mask.shape[0]), mask.astype(float), levels=[0.5], colors=COLORS[key], linewidths=0.8)
            ax.plot([], [], color=COLORS[key], lw=0.8, label=f"reached only near {label}")
    circle = np.linspace(0, 2 * np.pi, 400)
    reach = tip.stack.height
    ax.plot(reach * np.cos(circle), reach * np.sin(circle), color="0.6", lw=0.6, ls=":", label="reach")
    ax.axhline(0.0, color="0.3", lw=0.6)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="lower left", fontsize=7, frameon=False)
    return mesh


def plot_tip_workspace(tip: Any) -> Any:
    """A figure of the tip workspace with its orientation-span colour bar and its area."""
    fig, axes = new_figure(1, width=6.0, height=5.2)
    ax = axes[0]
    mesh = draw_tip_workspace(ax, tip)
    bar = fig.colorbar(mesh, ax=ax, shrink=0.85)
    bar.set_label("span of tip orientations [rad]")
    ax.set_title(f"{tip.stack.name}: tip static workspace, {tip.stack.n_modules} module(s)\n"
                 f"area {tip.area:.4g} +- {tip.area_error:.2g} m^2 ({tip.method})", fontsize=9)
    return fig
