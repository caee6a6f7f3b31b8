"""Figures of the singularity and tension-boundary curves (paper Fig 2-3 style)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from tdesign.plots.style import COLORS, new_figure, torus_axes

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from tdesign.curves import CurveSet

__all__ = ["draw_curves", "plot_curves"]

#: (family, kinds, legend text, colour): each cable its own hue, far from the others and
#: from the singularities' red and black (the paper's figures keep its own colours).
_FAMILIES: tuple[tuple[str, tuple[str, ...], str, str], ...] = (
    ("parallel", ("parallel",), "parallel singularity", COLORS["parallel"]),
    ("serial", ("serial",), "serial singularity", COLORS["serial"]),
    ("t_central", ("t_central_min", "t_central_max"), "$t_{central}$", "#7b3294"),  # purple
    ("t_left", ("t_left_min", "t_left_max"), "$t_{left}$", "#e08214"),  # orange
    ("t_right", ("t_right_min", "t_right_max"), "$t_{right}$", "#2166ac"),  # blue
)
#: Line style of a tension boundary by the bound it reaches; singularities are solid.
_BOUND_STYLE: dict[str, str] = {"min": "-", "max": "--"}


def _style(kind: str) -> str:
    return _BOUND_STYLE.get(kind.rsplit("_", 1)[-1], "-") if kind.startswith("t_") else "-"


def draw_curves(ax: Any, curves: CurveSet, space: str = "joint") -> list[Any]:
    """Draw the curves of ``curves`` on ``ax`` in ``(theta, phi)`` or ``(x, y)``; return legend handles.

    Each family has its colour; a tension boundary is solid where the cable is at its
    lower bound and dashed at its upper bound. Pieces that bound the static workspace
    are thick, the others thin (the legend shows both widths). Polylines are joined
    with NaN separators, so no line ever crosses a seam.
    """
    from matplotlib.lines import Line2D

    d = curves.design
    handles: list[Any] = []
    # Tension boundaries first, singularities on top: a t_max boundary hugs the parallel
    # singularity (there det W is tiny), and would hide it otherwise.
    drawn: dict[str, list[Any]] = {}
    for family, kinds, label, color in reversed(_FAMILIES):
        for kind in kinds:
            style: Any = _style(kind)
            present = False
            for flag, width, alpha in ((False, 0.7, 0.55), (True, 2.0, 1.0)):
                u, v = curves.separated(kind, space, bounds_workspace=flag)
                if u.size:
                    ax.plot(u, v, color=color, linestyle=style, linewidth=width, alpha=alpha, label=f"_{kind}")
                    present = True
            if present:
                text = label if family in ("parallel", "serial") else (
                    f"{label} = {'$t_{min}$' if kind.endswith('min') else '$t_{max}$'}")
                drawn.setdefault(family, []).append(
                    Line2D([], [], color=color, linestyle=style, linewidth=2.0, label=text))
    for family, _, _, _ in _FAMILIES:
        handles += drawn.get(family, [])
    handles += [
        Line2D([], [], color="0.3", linewidth=2.0, label="thick: bounds the static workspace"),
        Line2D([], [], color="0.3", linewidth=0.7, alpha=0.55, label="thin: does not bound it"),
    ]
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
    return handles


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
    See :func:`draw_curves` for the colours and line styles. In (x, y) the serial
    singularities are the circles about C0 of radii ``|l0 - h1|`` and ``l0 + h1``, the
    edges of the reachable annulus; the legend says so.
    """
    from matplotlib.colors import ListedColormap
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
    handles += draw_curves(ax, curves, space)
    if space != "joint":
        for h in handles:
            if h.get_label() == "serial singularity":
                h.set_label("serial singularity (circles about $C_0$:\nedges of the reachable annulus)")
    d = curves.design
    title_space = r"$(\theta, \phi)$" if space == "joint" else "$(x, y)$"
    ax.set_title(f"{d.name}: singularities and tension boundaries in {title_space}", fontsize=9)
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    return fig
