"""Summary figure of a sweep: every metric over the swept parameters.

One parameter: a line per metric. Two: a heat map per metric on a full grid (a
coloured scatter for sampled designs). More: a matrix of scatter plots, one row per
metric and one column per parameter. Failed designs are left out; metrics that do
not vary over the sweep are listed in the title instead of plotted.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from tdesign.plots.style import COLORS

__all__ = ["DEFAULT_METRICS", "LABELS", "label", "plot_sweep"]

#: Metrics drawn by default, when present and varying.
DEFAULT_METRICS: tuple[str, ...] = (
    "joint_fraction",
    "narrow_joint_fraction",
    "cartesian_area_m2",
    "narrow_cartesian_area_m2",
    "n_components",
    "n_narrow_components",
    "narrow_theta_span",
    "narrow_mean_width",
    "modulation_range",
    "f_lo",
    "f_max",
    "k_perp_max",
    # a stack's (tdesign.stack.metrics)
    "tip_area_m2",
    "median_orientation_range_rad",
    "tip_f_lo",
    "tip_range",
    "k_tip_min_max",
)


#: Axis and colour-bar labels with units; a column not named here is labelled by its name.
LABELS: dict[str, str] = {
    **{f: f"{f} [m]" for f in ("b0", "b1", "h0", "h1", "l0")},
    "mass": "mass [kg]", "t_min": "t_min [N]", "t_max": "t_max [N]", "g": "g [m/s^2]",
    "k_central": "k_central [N/m]", "k_lateral": "k_lateral [N/m]",
    "joint_fraction": "joint fraction [1]", "joint_area_rad2": "joint area [rad^2]",
    "narrow_joint_fraction": "narrow joint fraction [1]",
    "narrow_joint_area_rad2": "narrow joint area [rad^2]",
    "suspended_joint_area_rad2": "suspended joint area [rad^2]",
    "narrow_antagonistic_share": "narrow antagonistic share [1]",
    "cartesian_area_m2": "Cartesian area [m^2]", "narrow_cartesian_area_m2": "narrow Cartesian area [m^2]",
    "suspended_cartesian_area_m2": "suspended Cartesian area [m^2]",
    "n_components": "components [count]", "n_narrow_components": "narrow components [count]",
    "n_indeterminate_poses": "indeterminate poses [count]",
    "narrow_theta_span": "narrow theta span [rad]", "narrow_mean_width": "narrow mean width [rad]",
    "f_lo": "F_lo [N]", "f_max": "F_max [N]", "drift": "drift [m]",
    "modulation_range": "modulation range M [1]", "modulation_range_eig": "M_eig [1]",
    "k_perp_lo": "k_perp at F_lo [N/m]", "k_perp_max": "k_perp at F_max [N/m]",
    "k2_lo": "k2 at F_lo (mixed units)", "k2_max": "k2 at F_max (mixed units)",
    "wrench_feasible_fraction": "wrench-feasible fraction [1]",
    "capacity_narrow_median": "narrow capacity median [N]", "capacity_narrow_max": "narrow capacity max [N]",
    "tip_area_m2": "tip area [m^2]", "median_orientation_range_rad": "median orientation span [rad]",
    "tip_f_lo": "F_lo at the tip [N]", "tip_range": "tip stiffness range [1]",
    "k_tip_min_max": "k_tip_min at F_max [N/m]",
}


def label(name: str) -> str:
    """The axis label of a sweep column, with its unit (``module.2.l0``: module 2's ``l0``)."""
    if name.startswith("module.") and name.count(".") == 2:
        _, k, field = name.split(".")
        return f"module {k} {LABELS.get(field, field)}"
    return LABELS.get(name, name)


def _plain(ax: Any) -> None:
    """Tick labels as the numbers themselves: no offset (``+1.33e2``) to add in one's head."""
    for axis in (ax.xaxis, ax.yaxis):
        fmt = axis.get_major_formatter()
        if hasattr(fmt, "set_useOffset"):
            fmt.set_useOffset(False)


def _colorbar(fig: Any, mappable: Any, ax: Any, name: str) -> None:
    bar = fig.colorbar(mappable, ax=ax, label=label(name))
    fmt = bar.ax.yaxis.get_major_formatter()
    if hasattr(fmt, "set_useOffset"):
        fmt.set_useOffset(False)


def _varying(frame: Any, names: Sequence[str]) -> tuple[list[str], list[str]]:
    varying: list[str] = []
    constant: list[str] = []
    for name in names:
        if name not in frame.columns:
            continue
        col = frame[name].astype(float)
        if col.notna().sum() == 0:
            continue
        (varying if col.nunique(dropna=True) > 1 else constant).append(name)
    return varying, constant


def plot_sweep(
    frame: Any, params: Sequence[str], metrics: Sequence[str] | None = None
) -> Any:
    """Draw ``metrics`` of a sweep table over its swept ``params``.

    Parameters
    ----------
    frame : pandas.DataFrame
        The sweep CSV (``index``, parameters, metrics, ``error``).
    params : sequence of str
        Swept parameter columns (design field names).
    metrics : sequence of str, optional
        Metric columns; default :data:`DEFAULT_METRICS` that vary.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if "error" in frame:
        err = frame["error"]
        ok = frame[err.isna().to_numpy() | (err.astype(str) == "").to_numpy()]
    else:
        ok = frame
    names, constant = _varying(ok, metrics if metrics is not None else DEFAULT_METRICS)
    params = list(params)
    if not names:
        names = constant[:1]
    n_par = len(params)
    if n_par <= 2:
        ncols = min(3, max(1, len(names)))
        nrows = max(1, math.ceil(len(names) / ncols))
        fig, axes = plt.subplots(
            nrows, ncols, figsize=(4.2 * ncols, 3.4 * nrows), squeeze=False, layout="constrained"
        )
        flat = list(axes.ravel())
        for ax in flat[len(names):]:
            ax.set_visible(False)
        for ax, name in zip(flat, names, strict=False):
            if n_par == 1:
                _line(ax, ok, params[0], name)
            else:
                _heat(fig, ax, ok, params[0], params[1], name)
    else:
        fig, axes = plt.subplots(
            len(names), n_par, figsize=(2.6 * n_par, 2.2 * len(names)), squeeze=False,
            layout="constrained", sharex="col",
        )
        for r, name in enumerate(names):
            for c, par in enumerate(params):
                ax = axes[r, c]
                ax.scatter(ok[par], ok[name], s=8, color=COLORS["workspace_edge"], alpha=0.7)
                if c == 0:
                    ax.set_ylabel(label(name), fontsize=8)
                if r == len(names) - 1:
                    ax.set_xlabel(label(par))
                ax.tick_params(labelsize=7)
                _plain(ax)
    failed = len(frame) - len(ok)
    title = f"sweep of {len(frame)} designs over {', '.join(params)}"
    if failed:
        title += f" ({failed} failed)"
    if constant:
        title += "\nconstant: " + ", ".join(
            f"{c} = {float(ok[c].iloc[0]):.4g}" for c in constant if c not in names
        )
    fig.suptitle(title, fontsize=10)
    return fig


def _line(ax: Any, frame: Any, par: str, name: str) -> None:
    data = frame[[par, name]].astype(float).sort_values(par)
    ax.plot(data[par], data[name], "o-", color=COLORS["workspace_edge"], markersize=3)
    ax.set_xlabel(label(par))
    ax.set_ylabel(label(name))
    ax.grid(alpha=0.3)
    _plain(ax)


def _heat(fig: Any, ax: Any, frame: Any, px: str, py: str, name: str) -> None:
    xs = np.unique(frame[px].astype(float))
    ys = np.unique(frame[py].astype(float))
    if len(xs) * len(ys) == len(frame) and len(xs) > 1 and len(ys) > 1:
        table = frame.pivot_table(index=py, columns=px, values=name, aggfunc="first")
        z = table.reindex(index=ys, columns=xs).to_numpy(dtype=float)
        mesh = ax.pcolormesh(_edges(xs), _edges(ys), np.ma.masked_invalid(z), cmap="viridis")
    else:
        mesh = ax.scatter(frame[px], frame[py], c=frame[name].astype(float), cmap="viridis", s=18)
    _colorbar(fig, mesh, ax, name)
    ax.set_xlabel(label(px))
    ax.set_ylabel(label(py))
    ax.set_title(label(name), fontsize=9)
    _plain(ax)


def _edges(centres: np.ndarray[Any, np.dtype[np.float64]]) -> np.ndarray[Any, np.dtype[np.float64]]:
    mid = (centres[1:] + centres[:-1]) / 2.0
    first = centres[0] - (mid[0] - centres[0])
    last = centres[-1] + (centres[-1] - mid[-1])
    return np.concatenate([[first], mid, [last]])
