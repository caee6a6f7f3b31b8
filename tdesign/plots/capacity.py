"""Capacity-margin maps and the wrench-feasible workspace, in (theta, phi) and in (x, y)."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from tdesign.design import Design
from tdesign.plots.style import COLORS, new_figure, torus_axes
from tdesign.plots.workspace import _rgba, draw_cartesian, draw_joint, outline
from tdesign.workspace import CartesianWorkspace, GridClassification
from tdesign.wrench.branch import BranchCapacity
from tdesign.wrench.maps import CapacityMap

__all__ = ["draw_capacity", "plot_branch_capacity", "plot_capacity", "plot_wrench_workspace"]

_TORUS = (-np.pi, np.pi, -np.pi, np.pi)


def _plane_extent(x: npt.NDArray[np.float64], y: npt.NDArray[np.float64]) -> tuple[float, float, float, float]:
    dx, dy = x[1] - x[0], y[1] - y[0]
    return (float(x[0] - dx / 2), float(x[-1] + dx / 2), float(y[0] - dy / 2), float(y[-1] + dy / 2))


def draw_capacity(
    ax: Any, values: npt.NDArray[np.float64], feasible: npt.NDArray[np.bool_],
    extent: tuple[float, float, float, float], vmax: float, narrow: npt.NDArray[np.bool_] | None = None,
) -> Any:
    """Colour the capacity margin [N] of the feasible cells (``[i_x, j_y]`` arrays); return the image."""
    shown = np.ma.masked_where(~feasible.T, values.T)
    image = ax.imshow(shown, origin="lower", extent=extent, interpolation="nearest", aspect="auto",
                      cmap="viridis", vmin=0.0, vmax=vmax)
    if narrow is not None and narrow.any():
        nx, ny = narrow.shape
        xs = np.linspace(extent[0], extent[1], nx + 1)
        ys = np.linspace(extent[2], extent[3], ny + 1)
        outline(ax, (xs[:-1] + xs[1:]) / 2, (ys[:-1] + ys[1:]) / 2, narrow, width=0.8)
    return image


def plot_capacity(
    design: Design, cmap: CapacityMap, narrow: npt.NDArray[np.bool_] | None = None,
    plane_narrow: npt.NDArray[np.bool_] | None = None,
) -> Any:
    """Capacity margin over the static workspace: joint space left, the plane of P right.

    ``narrow`` (the narrow region on the torus grid) is outlined in the joint panel,
    ``plane_narrow`` (on the plane grid of ``cmap``; default: the narrow region of
    :func:`tdesign.workspace.cartesian_workspace` on that grid) in the plane panel.
    """
    from matplotlib.ticker import MaxNLocator

    if plane_narrow is None and narrow is not None:
        from tdesign.workspace import cartesian_workspace

        plane_narrow = cartesian_workspace(design, int(cmap.x.size)).narrow
    fig, (ax_j, ax_c) = new_figure(2, width=5.4)
    fig.set_layout_engine("constrained")
    vmax = float(max(cmap.joint.max(), cmap.plane.max(), 1e-12))
    draw_capacity(ax_j, cmap.joint, cmap.grid.feasible, _TORUS, vmax, narrow)
    image = draw_capacity(ax_c, cmap.plane, cmap.plane_feasible, _plane_extent(cmap.x, cmap.y), vmax,
                          plane_narrow)
    torus_axes(ax_j)
    ax_c.set_aspect("equal")
    ax_c.xaxis.set_major_locator(MaxNLocator(5))
    ax_c.set_xlabel("x [m]")
    ax_c.set_ylabel("y [m]")
    ax_j.set_title("joint space")
    ax_c.set_title("plane of P (better branch)")
    outlined = " (narrow region outlined)" if narrow is not None else ""
    fig.suptitle(f"{design.name}: capacity margin{outlined}")
    fig.colorbar(image, ax=[ax_j, ax_c], label="largest force radius resisted [N]", shrink=0.9)
    return fig


def plot_wrench_workspace(
    design: Design, grid: GridClassification, cart: CartesianWorkspace,
    joint: npt.NDArray[np.bool_], plane: npt.NDArray[np.bool_], label: str,
) -> Any:
    """The static workspace (light) with its wrench-feasible part for the set ``label`` (dark)."""
    from matplotlib.patches import Patch

    fig, (ax_j, ax_c) = new_figure(2)
    draw_joint(ax_j, grid)
    draw_cartesian(ax_c, cart, narrow=False)
    ax_j.imshow(_rgba(joint.T, COLORS["narrow"]), origin="lower", extent=_TORUS, interpolation="nearest",
                aspect="auto")
    ax_c.imshow(_rgba(plane.T, COLORS["narrow"]), origin="lower", extent=_plane_extent(cart.x, cart.y),
                interpolation="nearest")
    ax_j.set_title(f"{design.name}: wrench-feasible workspace, joint space")
    ax_c.set_title(f"{design.name}: wrench-feasible workspace, plane")
    handles = [Patch(color=COLORS["workspace"], label="static workspace"),
               Patch(color=COLORS["narrow"], label=f"wrench-feasible, {label}")]
    ax_c.legend(handles=handles, loc="upper right", fontsize=8)
    fig.tight_layout()
    return fig


def plot_branch_capacity(design: Design, branch: BranchCapacity) -> Any:
    """Capacity margin [N] against the stiffness felt at P [N/m] along a modulation branch."""
    fig, (ax,) = new_figure(1, width=5.6)
    ax.plot(branch.k_perp, branch.capacity, color=COLORS["workspace_edge"], marker=".", ms=4)
    ax.axhline(design.weight, color="0.5", ls=":", lw=1)
    ax.text(branch.k_perp[0], design.weight, " weight m g", va="bottom", fontsize=8, color="0.4")
    for f, label in ((branch.f_lo, "F_lo"), (branch.f_max, "F_max")):
        k = float(np.interp(f, branch.force, branch.k_perp))
        ax.axvline(k, color="0.7", lw=0.8)
        ax.text(k, 0.75 * design.weight, f" {label} = {f:.3g} N", rotation=90, va="top", fontsize=8, color="0.4")
    ax.set_xlabel(r"$k_\perp$ at P [N/m]")
    ax.set_ylabel("capacity margin [N]")
    ax.set_ylim(0.0, 1.1 * design.weight)
    ax.set_title(f"{design.name}: load capacity along the modulation branch (ratio {branch.ratio:g})")
    fig.tight_layout()
    return fig
