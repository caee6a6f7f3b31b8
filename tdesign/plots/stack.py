"""Figures of a stack: the arm drawn at an equilibrium, the tip's stiffness as its
compliance ellipse, the tip stiffness along the modulation, and the tip's static workspace
(the map of reached cells coloured by the span of tip orientations, with the cells of the
stack's singular configurations).

Each function takes computed results and draws them; nothing is computed here beyond
what drawing needs (end points of the cables, the ellipse of a 2 x 2 matrix), nothing is
written.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from tdesign.plots.style import COLORS, new_figure

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from tdesign.stack.elastic import StackEquilibrium
    from tdesign.stack.model import Stack
    from tdesign.stack.modulation import StackModulationResult

__all__ = [
    "arm_points",
    "draw_arm",
    "draw_tip_ellipse",
    "draw_tip_workspace",
    "plot_tip_workspace",
    "tip_stiffness_curves",
]

_BODY_COLORS = ("#455a64", "#6d4c41", "#5e35b1", "#00838f", "#ad1457", "#2e7d32")


def _world(pose: np.ndarray, local: np.ndarray) -> np.ndarray:
    c, s = np.cos(pose[2]), np.sin(pose[2])
    return np.asarray(pose[:2] + local @ np.array([[c, s], [-s, c]]))


def arm_points(stack: Stack, q: np.ndarray) -> list[dict[str, np.ndarray]]:
    """Per module, in the world: its fixed triangle ``(A0, B0, C0)`` on body ``k-1`` and its
    moving triangle ``(A1, B1, C1)`` on body ``k`` [m], shape ``(3, 2)`` each, and P_k."""
    out = []
    for k, d in enumerate(stack.modules):
        base = np.zeros(3) if k == 0 else q[k - 1]
        fixed = _world(base, np.array([[-d.b0 / 2, 0.0], [d.b0 / 2, 0.0], [0.0, d.h0]]))
        moving = _world(q[k], np.array([[-d.b1 / 2, 0.0], [d.b1 / 2, 0.0], [0.0, -d.h1]]))
        out.append({"fixed": fixed, "moving": moving, "p": np.asarray(q[k, :2])})
    return out


def draw_arm(
    stack: Stack, pose: StackEquilibrium | np.ndarray, ax: Any = None, *, label: str | None = None
) -> Any:
    """Every module's triangles and cables at a pose; returns the axes.

    ``pose``: an equilibrium, or the world poses ``(x_k, y_k, Theta_k)`` of every body,
    shape ``(N, 3)`` (for a rigid pose, :func:`tdesign.stack.stack_pose`'s positions and
    orientations side by side). Body ``k`` (module ``k``'s moving triangle and module
    ``k+1``'s fixed one, one rigid piece) in one colour, the ground grey, central cables
    dashed, lateral cables solid, the output points ``P_k`` as dots and the tip as a star.
    """
    if ax is None:
        _, axes = new_figure()
        ax = axes[0]
    q = np.asarray(pose.q if hasattr(pose, "q") else pose, dtype=float).reshape(stack.n_modules, 3)
    pts = arm_points(stack, q)
    ground = pts[0]["fixed"]
    ax.fill(ground[:, 0], ground[:, 1], color="0.8", zorder=1)
    span = max(d.b0 for d in stack.modules)
    ax.plot([-span, span], [0.0, 0.0], color="0.3", lw=1.5, zorder=1)
    for k, part in enumerate(pts):
        color = _BODY_COLORS[k % len(_BODY_COLORS)]
        tri = part["moving"]
        ax.fill(tri[:, 0], tri[:, 1], color=color, alpha=0.35, zorder=2)
        ax.plot(*np.vstack([tri, tri[:1]]).T, color=color, lw=1.2, zorder=3)
        if k + 1 < len(pts):
            nxt = pts[k + 1]["fixed"]
            ax.fill(nxt[:, 0], nxt[:, 1], color=color, alpha=0.35, zorder=2)
            ax.plot(*np.vstack([nxt, nxt[:1]]).T, color=color, lw=1.2, zorder=3)
        fixed = part["fixed"]
        # cables: central C0-C1, left A0-A1, right B0-B1
        ax.plot([fixed[2, 0], tri[2, 0]], [fixed[2, 1], tri[2, 1]], color="k", ls="--", lw=0.9, zorder=4)
        for i in range(2):
            ax.plot([fixed[i, 0], tri[i, 0]], [fixed[i, 1], tri[i, 1]], color=COLORS["t_right"], lw=0.9,
                    zorder=4)
        ax.plot(*part["p"], "o", color=color, ms=3, zorder=5)
    tip = pts[-1]["p"]
    ax.plot(*tip, "*", color=COLORS["pose"], ms=9, zorder=6, label=label)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return ax


def draw_tip_ellipse(
    equilibrium: StackEquilibrium, ax: Any, force: float = 1.0, magnify: float = 1.0, **style: Any
) -> Any:
    """The tip's compliance ellipse: where a force of ``force`` [N] in any direction moves the
    tip, ``K_tip^-1 f`` with ``|f| = force``, magnified ``magnify`` times, about the tip.

    Its semi-axes are ``force / k_tip_min`` (along the softest direction) and
    ``force / k_tip_max``, along the eigenvectors of ``K_tip``.
    """
    t = np.linspace(0.0, 2.0 * np.pi, 181)
    values, vectors = np.linalg.eigh(equilibrium.k_tip)
    ring = vectors @ ((force * magnify / values)[:, None] * np.stack([np.cos(t), np.sin(t)]))
    tip = equilibrium.tip
    ax.plot(tip[0] + ring[0], tip[1] + ring[1], **{"color": COLORS["parallel"], "lw": 1.0, **style})
    return ax


def tip_stiffness_curves(results: Mapping[str, StackModulationResult], ax: Any = None) -> Figure:
    """``k_tip_min`` (solid) and ``k_tip_max`` (dashed, right axis) against the level ``F`` for
    each stack, the stretch ``[F_lo, F_max]`` marked; returns the figure."""
    if ax is None:
        _, axes = new_figure(width=6.0)
        ax = axes[0]
    fig = cast("Figure", ax.figure)
    right = ax.twinx()
    for i, (name, r) in enumerate(results.items()):
        if not r.ok:
            continue
        color = _BODY_COLORS[i % len(_BODY_COLORS)]
        ax.plot(r.curve_f, r.curve_k_tip_min, color=color, lw=1.5, label=f"{name}: k_tip_min")
        right.plot(r.curve_f, r.curve_k_tip_max, color=color, lw=1.0, ls="--")
        sel = (r.curve_f >= r.f_lo) & (r.curve_f <= r.f_max)
        ax.plot(r.curve_f[sel], r.curve_k_tip_min[sel], color=color, lw=4, alpha=0.3)
        ax.plot([r.f_lo, r.f_max], [r.k_tip_min_lo, r.k_tip_min_max], "o", color=color, ms=4)
    ax.set_xlabel("level F = t_left [N]")
    ax.set_ylabel("k_tip_min [N/m] (solid; thick: F_lo to F_max)")
    right.set_ylabel("k_tip_max [N/m] (dashed)")
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(alpha=0.3)
    return fig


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
