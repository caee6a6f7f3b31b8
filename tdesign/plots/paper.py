"""The paper's figures (Fig 2-5) and the stiffness-modulation figure of the report.

Each function takes computed results (curves, workspace grids, equilibria) and returns a
matplotlib figure; nothing is computed here beyond what drawing needs, nothing is written.
Colours and line styles are those of :mod:`tdesign.plots.style`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from tdesign.plots.style import COLORS, LINESTYLES, new_figure, torus_axes

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from tdesign.curves import CurveSet
    from tdesign.design import Design
    from tdesign.modulation import ModulationResult
    from tdesign.regions import IndeterminatePose, Regions
    from tdesign.workspace import CartesianWorkspace, GridClassification

__all__ = [
    "CURVE_LABELS",
    "fig2",
    "fig3",
    "fig4",
    "fig5",
    "modulation_overview",
]

#: Legend text of each curve kind drawn in the paper's figures.
CURVE_LABELS: dict[str, str] = {
    "parallel": "parallel singularity",
    "serial": "serial singularity",
    "t_central_min": r"$t_{central} = 0$",
    "t_left_min": r"$t_{left} = 0$",
    "t_right_min": r"$t_{right} = 0$",
    "t_central_max": r"$t_{central} = t_{max}$",
    "t_left_max": r"$t_{left} = t_{max}$",
    "t_right_max": r"$t_{right} = t_{max}$",
}
_STYLE_KEY = {f"t_{c}_{b}": f"t_{c}" for c in ("central", "left", "right") for b in ("min", "max")}

def _rgba(mask: np.ndarray, color: str) -> np.ndarray:
    from matplotlib.colors import to_rgba

    img = np.zeros((*mask.shape, 4))
    img[mask] = to_rgba(color)
    return img


def _draw_curves(ax: Any, curves: CurveSet, kinds: Sequence[str], space: str,
                 width: float = 1.4, bounds_only: bool = False) -> list[Any]:
    """Draw curve kinds (NaN-separated, so never across a seam); legend handles."""
    from matplotlib.lines import Line2D

    handles = []
    for kind in kinds:
        key = _STYLE_KEY.get(kind, kind)
        u, v = curves.separated(kind, space, bounds_workspace=True if bounds_only else None)
        if not u.size:
            continue
        # t = t_min keeps the paper's style; t = t_max (not in the paper's figures) is dashed.
        dashes = "-." if key == "t_central" else "--"
        line = dashes if kind.endswith("_max") else LINESTYLES[key]
        style: dict[str, Any] = dict(color=COLORS[key], linestyle=line, linewidth=width)
        ax.plot(u, v, **style)
        handles.append(Line2D([], [], label=CURVE_LABELS.get(kind, kind), **style))
    return handles


def _draw_serial(ax: Any, design: Design, space: str, width: float = 1.4) -> Any:
    """The serial singularity, exactly: ``phi = theta +- pi/2`` on the torus, or the circles
    of radii ``|l0 - h1|`` and ``l0 + h1`` about C0; a legend handle."""
    from matplotlib.lines import Line2D

    style: dict[str, Any] = dict(color=COLORS["serial"], linestyle=LINESTYLES["serial"], linewidth=width)
    if space == "joint":
        from tdesign.curves import serial_lines

        for theta, phi in serial_lines(720):
            ax.plot(theta, phi, **style)
    else:
        a = np.linspace(0.0, 2.0 * np.pi, 721)
        for r in (abs(design.l0 - design.h1), design.l0 + design.h1):
            ax.plot(r * np.cos(a), design.h0 + r * np.sin(a), **style)
    return Line2D([], [], label=CURVE_LABELS["serial"], **style)


def _joint_axes(ax: Any) -> None:
    ax.set_xlim(-np.pi, np.pi)
    ax.set_ylim(-np.pi, np.pi)
    torus_axes(ax)
    ax.set_aspect("equal")


def _cartesian_axes(ax: Any, design: Design, margin: float = 1.06) -> None:
    r = (design.l0 + design.h1) * margin
    ax.set_xlim(-r, r)
    ax.set_ylim(design.h0 - r, design.h0 + r)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def _fill_joint(ax: Any, grid: GridClassification, mask: np.ndarray, color: str) -> None:
    ax.imshow(_rgba(mask.T, color), origin="lower", extent=(-np.pi, np.pi, -np.pi, np.pi),
              interpolation="nearest", aspect="equal")


def _fill_cartesian(ax: Any, cart: CartesianWorkspace, mask: np.ndarray, color: str) -> None:
    dx = float(cart.x[1] - cart.x[0])
    extent = (cart.x[0] - dx / 2, cart.x[-1] + dx / 2, cart.y[0] - dx / 2, cart.y[-1] + dx / 2)
    ax.imshow(_rgba(mask.T, color), origin="lower", extent=extent, interpolation="nearest")


def _legend(ax: Any, handles: list[Any], **kwargs: Any) -> None:
    ax.legend(handles=handles, fontsize=8, framealpha=0.9, **kwargs)


def fig2(curves: CurveSet, space: str = "joint") -> Figure:
    """Fig 2: parallel (red) and serial (black) singularities in (theta, phi) or (x, y)."""
    fig, axes = new_figure(1, width=5.2, height=5.0)
    ax = axes[0]
    d = curves.design
    handles = [_draw_serial(ax, d, space), *_draw_curves(ax, curves, ("parallel",), space)]
    if space == "joint":
        _joint_axes(ax)
        title = rf"Fig 2a: {d.name} singularities in $(\theta, \phi)$"
    else:
        _cartesian_axes(ax, d)
        title = f"Fig 2b: {d.name} singularities in (x, y)"
    ax.set_title(title, fontsize=10)
    _legend(ax, handles[::-1], loc="upper center", bbox_to_anchor=(0.5, -0.11), ncol=2)
    fig.tight_layout()
    figure: Figure = fig
    return figure


_FIG3_KINDS = ("t_central_min", "t_left_min", "t_right_min", "parallel")


def _draw_indeterminate(ax: Any, poses: Sequence[IndeterminatePose], space: str) -> Any:
    from matplotlib.lines import Line2D

    u = [z.theta if space == "joint" else z.x for z in poses]
    v = [z.phi if space == "joint" else z.y for z in poses]
    style: dict[str, Any] = dict(marker="x", color="k", ls="none", mew=1.3)
    ax.plot(u, v, ms=6, zorder=6, **style)
    return Line2D([], [], ms=6, label="indeterminate poses (Z)", **style)


def fig3(curves: CurveSet, workspace: GridClassification | CartesianWorkspace,
         space: str = "joint", regions: Regions | None = None) -> Figure:
    """Fig 3: static workspace (green) with the parallel singularity and ``t_i = 0`` curves.

    With ``regions`` the narrow region is highlighted and the indeterminate poses, where
    the regions touch, are marked.
    """
    from matplotlib.patches import Patch

    fig, axes = new_figure(1, width=5.2, height=5.0)
    ax = axes[0]
    d = curves.design
    if space == "joint":
        grid: Any = workspace
        _fill_joint(ax, grid, grid.feasible, COLORS["workspace"])
        if regions is not None:
            _fill_joint(ax, grid, regions.narrow, COLORS["narrow"])
    else:
        cart: Any = workspace
        _fill_cartesian(ax, cart, cart.feasible, COLORS["workspace"])
        if regions is not None:
            _fill_cartesian(ax, cart, cart.narrow, COLORS["narrow"])
    handles: list[Any] = [Patch(color=COLORS["workspace"], label="static workspace")]
    if regions is not None:
        handles.append(Patch(color=COLORS["narrow"], label="narrow region"))
        handles.append(_draw_indeterminate(ax, regions.poses, space))
    handles += _draw_curves(ax, curves, _FIG3_KINDS, space, width=1.2)
    if space != "joint":
        handles.append(_draw_serial(ax, d, space, width=1.0))
    if space == "joint":
        _joint_axes(ax)
        title = rf"Fig 3a: {d.name} static workspace in $(\theta, \phi)$"
    else:
        _cartesian_axes(ax, d)
        title = f"Fig 3b: {d.name} static workspace in (x, y)"
    ax.set_title(title + f"\nm = {d.mass:g} kg, t in [{d.t_min:g}, {d.t_max:g}] N",
                 fontsize=10)
    _legend(ax, handles, loc="upper center", bbox_to_anchor=(0.5, -0.11), ncol=3)
    fig.tight_layout()
    figure: Figure = fig
    return figure


_BOUNDARY_KINDS = ("t_central_min", "t_left_min", "t_right_min", "t_central_max",
                   "t_left_max", "t_right_max", "parallel")


def fig4(design: Design, scan_xy: np.ndarray, curves: CurveSet, scan_n: int) -> Figure:
    """Fig 4: the static workspace by scanning (points) beside its boundary curves, in (x, y).

    Parameters
    ----------
    scan_xy : ndarray, shape (k, 2)
        Output points of the feasible poses of the scan [m].
    curves : CurveSet
        Only the pieces that bound the static workspace are drawn (right panel).
    scan_n : int
        Poses per angle of the scan (for the title).
    """
    from matplotlib.lines import Line2D

    fig, (ax_s, ax_c) = new_figure(2, width=4.8, height=4.8)
    ax_s.plot(scan_xy[:, 0], scan_xy[:, 1], ".", color=COLORS["workspace_edge"], ms=0.8,
              mew=0, rasterized=True)
    ax_s.set_title(f"Fig 4: {design.name} scanned, {scan_n} x {scan_n} poses\n"
                   f"({len(scan_xy)} statically feasible)", fontsize=10)
    handles = [_draw_serial(ax_c, design, "cartesian", width=0.6)]
    handles[0].set_label("serial singularity (reachable annulus)")
    handles += _draw_curves(ax_c, curves, _BOUNDARY_KINDS, "cartesian", width=1.0,
                            bounds_only=True)
    ax_c.set_title(f"{design.name}: boundary curves (pieces that bound it)", fontsize=10)
    for ax in (ax_s, ax_c):
        _cartesian_axes(ax, design)
    scan_handle = Line2D([], [], marker=".", color=COLORS["workspace_edge"], ls="none",
                         label="feasible pose (scan)")
    _legend(ax_s, [scan_handle], loc="upper right")
    _legend(ax_c, handles, loc="upper center", bbox_to_anchor=(0.5, -0.11), ncol=2)
    fig.tight_layout()
    figure: Figure = fig
    return figure


def fig5(design: Design, cart: CartesianWorkspace, curves: CurveSet,
         poses: Sequence[tuple[str, float, float]], zoom: CartesianWorkspace,
         rigid: Sequence[tuple[float, float]] = (),
         indeterminate: Sequence[IndeterminatePose] = ()) -> Figure:
    """Fig 5: the congruent design's static workspace in (x, y) with the §5 poses marked.

    Parameters
    ----------
    poses : sequence of (label, x, y)
        Points to mark [m].
    zoom : CartesianWorkspace
        The workspace on the window of the right panel (finer cells).
    rigid : sequence of (x, y)
        Where each pose's angles put P with a rigid central cable [m] (small dots).
    indeterminate : sequence of IndeterminatePose
        Marked with crosses (where the regions touch).
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    fig, (ax, ax_zoom) = new_figure(2, width=4.9, height=4.9)
    for a, ws in ((ax, cart), (ax_zoom, zoom)):
        _fill_cartesian(a, ws, ws.feasible, COLORS["workspace"])
        _fill_cartesian(a, ws, ws.narrow, COLORS["narrow"])
    handles: list[Any] = [
        Patch(color=COLORS["workspace"], label="static workspace (suspended)"),
        Patch(color=COLORS["narrow"], label="narrow region"),
    ]
    for a in (ax, ax_zoom):
        h = _draw_curves(a, curves, _FIG3_KINDS, "cartesian", width=0.9)
        h.append(_draw_serial(a, design, "cartesian", width=0.9))
    handles += h
    if indeterminate:
        handles.append(_draw_indeterminate(ax, indeterminate, "cartesian"))
    markers = ("o", "s", "^", "D")
    for k, (label, x, y) in enumerate(poses):
        style: dict[str, Any] = dict(marker=markers[k % len(markers)], color=COLORS["pose"], ls="none",
                     mfc="none", mew=1.4)
        ax.plot([x], [y], ms=7, **style)
        ax_zoom.plot([x], [y], ms=9, **style)
        handles.append(Line2D([], [], ms=7, label=label, **style))
    if rigid:
        r = np.array(rigid)
        ax_zoom.plot(r[:, 0], r[:, 1], ".", color=COLORS["pose"], ms=4)
        handles.append(Line2D([], [], marker=".", color=COLORS["pose"], ls="none", ms=4,
                              label="same angles, rigid central cable"))
    _cartesian_axes(ax, design)
    ax.set_title(f"Fig 5: {design.name} static workspace in (x, y)", fontsize=10)
    x0, x1 = float(zoom.x[0]), float(zoom.x[-1])
    y0, y1 = float(zoom.y[0]), float(zoom.y[-1])
    ax_zoom.set_xlim(x0, x1)
    ax_zoom.set_ylim(y0, y1)
    ax_zoom.set_aspect("equal")
    ax_zoom.set_xlabel("x [m]")
    ax_zoom.set_ylabel("y [m]")
    ax_zoom.set_title("zoom on the §5 poses (narrow region)", fontsize=10)
    ax_zoom.ticklabel_format(useOffset=False)
    from matplotlib.patches import Rectangle

    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ec="0.3", lw=0.8))
    fig.legend(handles=handles, fontsize=8, loc="lower center", ncol=3, frameon=False,
               bbox_to_anchor=(0.5, -0.13))
    fig.tight_layout()
    figure: Figure = fig
    return figure


def modulation_overview(result: ModulationResult, cart: CartesianWorkspace | None,
                        paper: Sequence[tuple[float, float, float, float]] = (),
                        k_central: float | None = None) -> Figure:
    """Stiffness ``k_perp(F)`` at P, drift and the path ``P(F)`` along a force ratio (beyond the paper).

    The left panel shows the stiffness felt at P perpendicular to the central cable
    (``k_perp``, the design figure) and, dashed, the paper's eigenvalue ``k2``.

    Parameters
    ----------
    result : ModulationResult
        With ``status == "ok"``.
    cart : CartesianWorkspace, optional
        The static workspace on the window of the path panel (drawn under the path, the
        narrow region highlighted); the window is its extent.
    paper : sequence of (F, k2, x, y)
        The paper's §5 points at their force level ``F = t_left`` [N, N/m, m, m] (``k2``
        drawn on the dashed eigenvalue curve).
    k_central : float, optional
        The central cable's stiffness [N/m]: the path panel then states the stretch
        ``t_central / k_central`` that moves the elastic P(F) off the rigid-cable regions.

    Every length is drawn in mm.

    Raises
    ------
    ValueError
        If the result holds no curve.
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    if not result.ok or len(result.curve_f) == 0:
        raise ValueError(f"nothing to plot: modulation status {result.status!r}")
    fig, (ax_k, ax_d, ax_p) = new_figure(3, width=4.3, height=4.0)
    f = result.curve_f
    line: dict[str, Any] = dict(color=COLORS["t_right"], lw=1.6)
    ax_k.plot(f, result.curve_k_perp, **line)
    ax_k.plot(f, result.curve_k2, color=COLORS["t_right"], lw=1.0, ls="--", alpha=0.7)
    ax_d.plot(f, result.curve_drift * 1e3, **line)
    ax_d.axhline(result.delta * 1e3, color="0.4", ls="--", lw=1.0)
    ax_d.annotate(rf"$\delta$ = {result.delta * 1e3:g} mm", (f[0], result.delta * 1e3),
                  xytext=(2, 3), textcoords="offset points", fontsize=8, color="0.3")
    for ax in (ax_k, ax_d):
        ax.set_xscale("log")
        ax.set_xlabel(rf"$F = t_{{left}}$ [N]  ($t_{{right}} = F/{result.ratio:g}$)")
        ax.axvspan(result.f_lo, result.f_max, color=COLORS["narrow"], alpha=0.15, lw=0)
        ax.grid(True, which="both", alpha=0.3, lw=0.5)
    ax_k.set_yscale("log")
    ax_k.set_ylabel(r"$k_\perp$ at P (solid), eigenvalue $k_2$ (dashed) [N/m]")
    ax_d.set_ylabel(r"drift $|P(F) - P(F_{max})|$ [mm]")
    ax_d.set_ylim(bottom=0.0)
    ax_k.plot([result.f_lo, result.f_max], [result.k_perp_lo, result.k_perp_max], "o",
              color=COLORS["narrow"], ms=5)
    ax_k.set_title(rf"M = x{result.modulation_range:.3g} ($M_{{eig}}$ = x"
                   rf"{result.modulation_range_eig:.3g}) over "
                   rf"[{result.f_lo:.3g}, {result.f_max:.3g}] N",
                   fontsize=9)
    ax_d.set_title("drift of the end point P", fontsize=9)
    # the path P(F) over the workspace, zoomed on the narrow region
    if cart is not None:
        _fill_cartesian(ax_p, cart, cart.feasible, COLORS["workspace"])
        _fill_cartesian(ax_p, cart, cart.narrow, COLORS["narrow"])
    sel = (f >= result.f_lo) & (f <= result.f_max)
    ax_p.plot(result.curve_x, result.curve_y, color=COLORS["t_right"], lw=1.0, alpha=0.6)
    ax_p.plot(result.curve_x[sel], result.curve_y[sel], color=COLORS["pose"], lw=2.2,
              zorder=3)
    handles: list[Any] = [
        Patch(color=COLORS["workspace"], label="static workspace"),
        Patch(color=COLORS["narrow"], label="narrow region"),
        Line2D([], [], color=COLORS["t_right"], lw=1.0, label="P(F), admissible levels"),
        Line2D([], [], color=COLORS["pose"], lw=2.2, label=r"P(F), $F_{lo} \leq F \leq F_{max}$"),
    ]
    if paper:
        pf = np.array(paper)
        for ax, yk in ((ax_k, pf[:, 1]),):
            ax.plot(pf[:, 0], yk, "x", color="red", ms=8, mew=1.6)
        ax_p.plot(pf[:, 2], pf[:, 3], "x", color="red", ms=6, mew=1.2, zorder=4)
        paper_handle = Line2D([], [], marker="x", color="red", ls="none", mew=1.6,
                              label="paper §5 (20, 10) and (100, 50) N")
        handles.append(paper_handle)
        _legend(ax_k, [paper_handle], loc="lower right")
    if cart is not None:
        ax_p.set_xlim(float(cart.x[0]), float(cart.x[-1]))
        ax_p.set_ylim(float(cart.y[0]), float(cart.y[-1]))
    ax_p.set_aspect("equal")
    from matplotlib.ticker import FuncFormatter

    in_mm = FuncFormatter(lambda v, _pos: f"{1e3 * v:.4g}")  # data in m, ticks in mm
    ax_p.xaxis.set_major_formatter(in_mm)
    ax_p.yaxis.set_major_formatter(in_mm)
    ax_p.set_xlabel("x [mm]")
    ax_p.set_ylabel("y [mm]")
    ax_p.set_title("end point P(F) in the narrow region", fontsize=9)
    note = "P(F): elastic equilibria; regions:\nthe rigid-cable model. The stretched\ncentral cable"
    if k_central is not None and len(result.curve_t_central):
        stretch = float(np.max(result.curve_t_central)) / k_central
        note += f" (up to {1e3 * stretch:.3g} mm)"
    note += "\nmoves P off the band"
    ax_p.annotate(note, (0.02, 0.02), xycoords="axes fraction", fontsize=6.5, color="0.25",
                  va="bottom")
    fig.legend(handles=handles, fontsize=8, loc="lower center", ncol=5, frameon=False,
               bbox_to_anchor=(0.5, -0.08))
    fig.tight_layout()
    figure: Figure = fig
    return figure
