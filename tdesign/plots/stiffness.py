"""Figure of a stiffness-modulation analysis: ``k2(F)`` and ``drift(F)``."""

from __future__ import annotations

from typing import TYPE_CHECKING

from tdesign.plots.style import COLORS, new_figure

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from tdesign.modulation import ModulationResult

__all__ = ["modulation_figure"]


def modulation_figure(result: ModulationResult, title: str = "") -> Figure:
    """Two panels over the force level ``F = t_left``: perpendicular stiffness and drift.

    Parameters
    ----------
    result : ModulationResult
        An analysis with ``status == "ok"``.
    title : str
        Figure title (e.g. the design name).

    Raises
    ------
    ValueError
        If the result holds no curve.
    """
    if not result.ok or len(result.curve_f) == 0:
        raise ValueError(f"nothing to plot: modulation status {result.status!r}")
    fig, (ax_k, ax_d) = new_figure(ncols=2, width=4.8, height=3.8)
    f = result.curve_f
    ax_k.plot(f, result.curve_k2, color=COLORS["t_right"], lw=1.8)
    ax_k.set_ylabel(r"perpendicular stiffness $k_2$ [N/m]")
    ax_d.plot(f, result.curve_drift * 1e3, color=COLORS["t_right"], lw=1.8)
    delta_label = rf"$\delta$ = {result.delta * 1e3:g} mm"
    ax_d.axhline(result.delta * 1e3, color="0.4", ls="--", lw=1.0, label=delta_label)
    ax_d.set_ylabel(r"drift $|P(F) - P(F_{max})|$ [mm]")
    for ax in (ax_k, ax_d):
        ax.set_xscale("log")
        ax.set_xlabel(r"force level $F = t_{left}$ [N]" + f"  (ratio {result.ratio:g})")
        ax.axvspan(result.f_lo, result.f_max, color=COLORS["workspace"], alpha=0.25, lw=0)
        labels = (
            (result.f_lo, r"$F_{lo}$", 0.97, "left", 3),
            (result.f_max, r"$F_{max}$", 0.89, "right", -3),
        )
        for value, name, height, align, dx in labels:
            ax.axvline(value, color=COLORS["narrow"], lw=1.0)
            ax.annotate(
                f"{name} = {value:.3g} N",
                xy=(value, height),
                xycoords=("data", "axes fraction"),
                xytext=(dx, -4),
                textcoords="offset points",
                fontsize=8,
                color=COLORS["narrow"],
                ha=align,
                va="top",
            )
        ax.grid(True, which="both", alpha=0.3, lw=0.5)
    ax_k.set_yscale("log")
    ends_f, ends_k = [result.f_lo, result.f_max], [result.k2_lo, result.k2_max]
    ax_k.plot(ends_f, ends_k, "o", color=COLORS["pose"], ms=5)
    ax_k.set_title(f"M = k2(F_max)/k2(F_lo) = {result.modulation_range:.3g}", fontsize=9)
    ax_d.set_ylim(bottom=0.0)
    ax_d.legend(loc="center right", fontsize=8, frameon=False)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    figure: Figure = fig
    return figure
