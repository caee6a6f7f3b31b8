"""Figures of the singularity and tension-boundary curves (paper Fig 2-3 style)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from tdesign.plots.style import COLORS, LINESTYLES, new_figure, torus_axes

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from tdesign.curves import CurveSet

__all__ = ["plot_curves"]

_FAMILIES: tuple[tuple[str, tuple[str, ...], str], ...] = (
    ("parallel", ("parallel",), "parallel singularity"),
    ("serial", ("serial",), "serial singularity"),
    ("t_central", ("t_central_min", "t_central_max"), "$t_{central}$ at a bound"),
    ("t_left", ("t_left_min", "t_left_max"), "$t_{left}$ at a bound"),
    ("t_right", ("t_right_min", "t_right_max"), "$t_{right}$ at a bound"),
)


def plot_curves(
    curves: CurveSet,
    space: str = "joint",
    workspace: tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.bool_]]
    | None = None,
    workspace_label: str = "static workspace",
) -> Figure:
    """Draw the curves in ``(theta, phi)`` or ``(x, y)`` over the static workspace.

    Parameters
    ----------
    curves : CurveSet
        From :func:`tdesign.curves.trace_curves`.
    space : {"joint", "cartesian"}
    workspace : (a, b, feasible), optional
        Cell centres of the two axes (rad or m) and a boolean mask indexed ``[i_a, j_b]``,
        drawn as the green fill.
    workspace_label : str
        Legend text of the fill (e.g. naming the method that decided it).

    Notes
    -----
    Pieces that bound the static workspace are drawn thick, the others thin and
    faded. Polylines are joined with NaN separators, so no line ever crosses a seam.
    """
    from matplotlib.colors import ListedColormap
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    fig_any, axes = new_figure(1, width=5.6, height=5.0)
    fig: Figure = fig_any
    ax = axes[0]
    handles: list[Any] = []
    if workspace is not None:
        a, b, mask = workspace
        cmap = ListedColormap(["white", COLORS["workspace"]])
        ax.pcolormesh(a, b, mask.T.astype(float), cmap=cmap, vmin=0, vmax=1, shading="nearest")
        handles.append(Patch(facecolor=COLORS["workspace"], label=workspace_label))
    # Tension boundaries first, singularities on top: a t_max boundary hugs the parallel
    # singularity (there det W is tiny), and would hide it otherwise.
    line_handles: dict[str, Any] = {}
    for family, kinds, label in reversed(_FAMILIES):
        color = COLORS[family]
        style: Any = LINESTYLES[family]
        drawn = False
        for kind in kinds:
            for flag, width, alpha in ((False, 0.7, 0.45), (True, 1.8, 1.0)):
                u, v = curves.separated(kind, space, bounds_workspace=flag)
                if u.size:
                    ax.plot(u, v, color=color, linestyle=style, linewidth=width, alpha=alpha)
                    drawn = True
        if drawn:
            line_handles[family] = Line2D(
                [], [], color=color, linestyle=style, linewidth=1.8, label=label
            )
    handles += [line_handles[f] for f, _, _ in _FAMILIES if f in line_handles]
    handles.append(
        Line2D([], [], color="none", label="thick: bounds the workspace; thin: does not")
    )
    d = curves.design
    if space == "joint":
        ax.set_xlim(-np.pi, np.pi)
        ax.set_ylim(-np.pi, np.pi)
        torus_axes(ax)
    else:
        r = d.l0 + d.h1
        ax.set_xlim(-1.05 * r, 1.05 * r)
        ax.set_ylim(d.h0 - 1.05 * r, d.h0 + 1.05 * r)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    ax.set_aspect("equal")
    title_space = r"$(\theta, \phi)$" if space == "joint" else "$(x, y)$"
    ax.set_title(f"{d.name}: singularities and tension boundaries in {title_space}", fontsize=9)
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    return fig
