"""Figure of a tolerance study: the distributions of the key metrics and their sensitivities.

One histogram per key metric (the nominal value dashed, p5 / p50 / p95 dotted), then a
bar chart of the first-order sensitivity index of every toleranced parameter on each of
those metrics (:mod:`tdesign.sensitivity`). Failed samples are left out of the
histograms.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from tdesign.plots.style import COLORS, new_figure

__all__ = ["KEY_METRICS", "plot_robustness"]

#: Metrics drawn when present, in this order (at most three).
KEY_METRICS: tuple[str, ...] = (
    "narrow_joint_fraction",
    "modulation_range",
    "k_perp_max",
    "joint_fraction",
    "cartesian_area_m2",
)

_LABELS = {
    "narrow_joint_fraction": "narrow share of the torus [-]",
    "modulation_range": "modulation range M [-]",
    "k_perp_max": "k_perp at F_max [N/m]",
    "joint_fraction": "feasible share of the torus [-]",
    "cartesian_area_m2": "Cartesian workspace [m^2]",
}
_BAR_COLORS = ("#1b5e20", "#1f77b4", "#ff7f0e")


def plot_robustness(frame: Any, summary: Mapping[str, Any], params: Sequence[str]) -> Any:
    """Draw a study's distributions and sensitivities.

    Parameters
    ----------
    frame : pandas.DataFrame
        The study's CSV, read with ``keep_default_na=False`` (failed rows hold ``""``).
    summary : mapping
        :func:`tdesign.robustness.summarize_study` of the same rows.
    params : sequence of str
        The toleranced parameters, in table order.
    """
    stats = summary["statistics"]
    keys = [k for k in KEY_METRICS if k in stats and stats[k]["p50"] is not None][:3]
    from matplotlib.ticker import MaxNLocator

    fig, axes = new_figure(ncols=len(keys) + 1, width=4.2, height=3.6)
    ok = frame["error"].astype(str) == ""
    for ax, key in zip(axes, keys, strict=False):
        values = frame.loc[ok, key].astype(float).to_numpy()
        ax.hist(values, bins=min(40, max(5, values.size // 8)), color=COLORS["workspace"],
                edgecolor=COLORS["workspace_edge"], linewidth=0.5)
        ax.axvline(stats[key]["nominal"], color="black", linestyle="--", linewidth=1.2, label="nominal")
        for p in ("p5", "p50", "p95"):
            ax.axvline(stats[key][p], color="0.4", linestyle=":", linewidth=1.0)
        ax.xaxis.set_major_locator(MaxNLocator(4))
        ax.ticklabel_format(axis="x", style="sci", scilimits=(-2, 4), useOffset=False)
        ax.set_xlabel(_LABELS.get(key, key))
        ax.set_ylabel("samples")
        ax.set_title(f"p5 {stats[key]['p5']:.4g}  p50 {stats[key]['p50']:.4g}  p95 {stats[key]['p95']:.4g}",
                     fontsize=8)
    if keys:
        axes[0].legend(fontsize=8)
    ax = axes[-1]
    x = np.arange(len(params))
    width = 0.8 / max(1, len(keys))
    for i, key in enumerate(keys):
        first = stats[key]["first_order"]
        ax.bar(x + (i - (len(keys) - 1) / 2) * width, [first[p] for p in params], width,
               color=_BAR_COLORS[i % len(_BAR_COLORS)], label=key)
    ax.set_xticks(x, list(params))
    ax.set_ylim(0.0, 1.0)
    ax.set_ylabel("first-order index S_i [-]")
    probs = summary["probabilities"]
    title = ", ".join(f"P({k}) {v:.2f}" for k, v in probs.items() if v is not None)
    ax.set_title(title or "sensitivity", fontsize=8)
    if keys:
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig
