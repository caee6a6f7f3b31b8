"""``result.plot(ax=None)``: each result type's figure drawn on one axes, for notebooks.

One drawing function per type, keyed by the class name (:data:`_DRAW`). Importing this
module registers each with :func:`tdesign.display.register_drawer`, which is how
:meth:`tdesign.display.Plotted.plot` finds it (the result modules never import the
plotting layer). The registered function takes the user's axes (or makes a figure with
pyplot, so that a notebook shows it under its own backend), draws and returns the axes;
:func:`plot_result` is the same for any result.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from tdesign.display import drawer, register_drawer
from tdesign.plots.style import COLORS, torus_axes

__all__ = ["plot_result"]


def _axes(ax: Any) -> Any:
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    return plt.subplots(figsize=(5.2, 4.4))[1]


def _space(space: str) -> str:
    if space not in ("joint", "cartesian"):
        from tdesign.errors import InputError

        raise InputError("space", f"must be 'joint' or 'cartesian', got {space!r}")
    return space


def _workspace(ax: Any, s: Any, space: str = "joint") -> None:
    """The static workspace, narrow region darker, indeterminate poses as crosses."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from tdesign.plots.workspace import draw_cartesian, draw_indeterminate, draw_joint

    if _space(space) == "joint":
        draw_joint(ax, s.grid, s.regions)
    else:
        draw_cartesian(ax, s.cartesian)
        draw_indeterminate(ax, s.regions, space="cartesian")
    ax.set_title(f"static workspace in {'joint space' if space == 'joint' else 'the plane'} (grid {s.grid.n})")
    ax.legend(handles=[
        Patch(color=COLORS["workspace"], label="suspended region"),
        Patch(color=COLORS["narrow"], label="narrow region"),
        Line2D([], [], linestyle="none", marker="x", color="k", label="indeterminate poses"),
    ], loc="upper right", fontsize=7)


def _curves(ax: Any, c: Any, space: str = "joint") -> None:
    from tdesign.plots.curves import draw_curves

    handles = draw_curves(ax, c, _space(space))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)


def _modulation(ax: Any, m: Any) -> None:
    """``k_perp`` along the narrow branch against the level F, the two ends marked."""
    if not m.ok:
        ax.text(0.5, 0.5, f"no modulation range: {m.status}", ha="center", va="center",
                transform=ax.transAxes)
        ax.set_axis_off()
        return
    ax.plot(m.curve_f, m.curve_k_perp, color=COLORS["workspace_edge"], lw=1.5, label=r"$k_\perp$ along the branch")
    ax.plot([m.f_lo], [m.k_perp_lo], "o", color=COLORS["t_left"], mec="k",
            label=f"F_lo = {m.f_lo:.4g} N ({m.f_lo_limit})")
    ax.plot([m.f_max], [m.k_perp_max], "s", color=COLORS["parallel"], mec="k",
            label=f"F_max = {m.f_max:.4g} N ({m.f_max_limit})")
    ax.set_xlabel(r"level F = $t_{left}$ [N]")
    ax.set_ylabel(r"$k_\perp$ at P [N/m]")
    ax.set_title(f"stiffness modulation, M = {m.modulation_range:.4g} (ratio {m.ratio:g})")
    ax.legend(fontsize=7)


def _capacity(ax: Any, c: Any, space: str = "joint") -> None:
    from tdesign.plots.capacity import _TORUS, _plane_extent, draw_capacity

    vmax = float(max(c.joint.max(), c.plane.max(), 1e-12))
    if _space(space) == "joint":
        image = draw_capacity(ax, c.joint, c.grid.feasible, _TORUS, vmax)
        torus_axes(ax)
    else:
        image = draw_capacity(ax, c.plane, c.plane_feasible, _plane_extent(c.x, c.y), vmax)
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    ax.figure.colorbar(image, ax=ax, label="capacity margin [N]")
    ax.set_title(f"capacity margin in {'joint space' if space == 'joint' else 'the plane'}")


def _certified(ax: Any, s: Any) -> None:
    from tdesign.plots.certified import draw_certified

    w = s.workspace
    draw_certified(ax, f"certified: [{w.inner_rad2:.5g}, {w.outer_rad2:.5g}] rad$^2$", w.boxes)


def _optimise(ax: Any, r: Any) -> None:
    """Every evaluation's metric (feasible ones filled), the best so far and the base."""
    from tdesign.optimise import OBJECTIVES

    metric = OBJECTIVES[r.spec.objective]
    rows = r.history
    index = np.array([float(h["evaluation"]) for h in rows])
    value = np.array([float(h[metric]) for h in rows])
    feasible = np.array([bool(h["feasible"]) for h in rows])
    ax.scatter(index[~feasible], value[~feasible], s=6, facecolors="none", edgecolors="0.6", label="infeasible")
    ax.scatter(index[feasible], value[feasible], s=6, color=COLORS["workspace_edge"], label="feasible")
    if feasible.any():
        best = np.where(feasible, value, -np.inf)
        ax.step(index, np.maximum.accumulate(best), where="post", color="k", lw=1.2, label="best so far")
    ax.axhline(r.base_value, color=COLORS["parallel"], ls="--", lw=1, label=f"base ({r.base_design.name})")
    ax.set_xlabel("evaluation")
    ax.set_ylabel(metric)
    ax.set_title(f"optimisation of {metric}: best {r.value:.5g}")
    ax.legend(fontsize=7)


def _robustness(ax: Any, r: Any, metric: str | None = None, kind: str = "histogram") -> None:
    """One metric's distribution over the samples (``kind="histogram"``), or the first-order
    sensitivity indices of every toleranced field (``kind="sensitivity"``) on ``metric`` or,
    when it is ``None``, on the key metrics."""
    from tdesign.errors import InputError
    from tdesign.plots.robustness import draw_distribution, draw_sensitivity, key_metrics

    if kind not in ("histogram", "sensitivity"):
        raise InputError("kind", f"must be 'histogram' or 'sensitivity', got {kind!r}")
    stats = r.summary["statistics"]
    known = [k for k in stats if stats[k]["p50"] is not None]
    if metric is not None and metric not in known:
        raise InputError("metric", f"no distribution of {metric!r} in this study "
                                   f"(it has: {', '.join(known) or 'none'})")
    keys = (key_metrics(r.summary) or known[:1]) if metric is None else [metric]
    if kind == "sensitivity":
        draw_sensitivity(ax, r.summary, keys, r.parameters)
        return
    if not keys:
        raise InputError("metric", "no metric of this study has a distribution")
    draw_distribution(ax, r.table, stats, keys[0])
    ax.set_title(f"{r.design.name}, {r.samples} samples: " + ax.get_title(), fontsize=8)
    ax.legend(fontsize=7)


def _stack_workspace(ax: Any, s: Any) -> None:
    """The tip map of a stack: orientation span, cells reached only near a singularity."""
    from tdesign.plots.stack import draw_tip_workspace

    draw_tip_workspace(ax, s.tip)


_DRAW: dict[str, Callable[..., None]] = {
    "WorkspaceSummary": _workspace,
    "CurveSet": _curves,
    "ModulationResult": _modulation,
    "CapacityMap": _capacity,
    "CertifiedSummary": _certified,
    "OptimiseResult": _optimise,
    "RobustnessStudy": _robustness,
    "StackWorkspaceSummary": _stack_workspace,
}


def _registered(draw: Callable[..., None]) -> Callable[..., Any]:
    def plot(result: Any, ax: Any = None, **options: Any) -> Any:
        target = _axes(ax)
        draw(target, result, **options)
        return target

    return plot


for _name, _draw in _DRAW.items():
    register_drawer(_name)(_registered(_draw))


def plot_result(result: Any, ax: Any = None, **options: Any) -> Any:
    """Draw ``result`` on ``ax`` (a new figure's axes when ``None``); return the axes.

    Parameters
    ----------
    result : any result type with a figure (:data:`_DRAW`)
    ax : matplotlib.axes.Axes, optional
    **options
        ``space="joint"`` or ``"cartesian"`` for a workspace, curves or a capacity map.

    Raises
    ------
    TypeError
        The result has no figure.
    """
    return drawer(type(result).__name__)(result, ax, **options)
