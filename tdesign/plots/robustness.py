"""Figures of tolerance studies: distributions of the key metrics and their sensitivities.

:func:`plot_robustness` (one study): one histogram per key metric (the nominal value
dashed, p5 / p50 / p95 dotted), then a bar chart of the first-order sensitivity index
of every toleranced parameter on each of those metrics (:mod:`tdesign.sensitivity`).
:func:`plot_comparison` (several designs under the same tolerances): the narrow share
and ``M`` relative to each design's nominal value, and the first-order indices of ``M``.
Failed samples are left out of the histograms.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from tdesign.plots.style import COLORS, new_figure

__all__ = ["KEY_METRICS", "draw_distribution", "draw_sensitivity", "key_metrics", "plot_comparison", "plot_robustness"]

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


def key_metrics(summary: Mapping[str, Any]) -> list[str]:
    """The :data:`KEY_METRICS` a study's summary has statistics of (at most three)."""
    stats = summary["statistics"]
    return [k for k in KEY_METRICS if k in stats and stats[k]["p50"] is not None][:3]


def draw_distribution(ax: Any, frame: Any, stats: Mapping[str, Any], key: str) -> None:
    """Histogram of one metric over the samples that did not fail, its nominal value dashed,
    p5 / p50 / p95 dotted."""
    from matplotlib.ticker import MaxNLocator

    ok = frame["error"].astype(str) == ""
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


def draw_sensitivity(ax: Any, summary: Mapping[str, Any], keys: Sequence[str], params: Sequence[str]) -> None:
    """Bars of the first-order index of every parameter on each metric of ``keys``; the
    probabilities in the title."""
    stats = summary["statistics"]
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
    keys = key_metrics(summary)
    fig, axes = new_figure(ncols=len(keys) + 1, width=4.2, height=3.6)
    for ax, key in zip(axes, keys, strict=False):
        draw_distribution(ax, frame, summary["statistics"], key)
    if keys:
        axes[0].legend(fontsize=8)
    draw_sensitivity(axes[-1], summary, keys, params)
    fig.tight_layout()
    return fig


def _relative(frame: Any, key: str, nominal: float) -> Any:
    ok = frame["error"].astype(str) == ""
    values = frame.loc[ok, key].astype(float).to_numpy()
    return values / nominal if nominal > 0.0 else values


def plot_comparison(
    frames: Sequence[Any], summaries: Sequence[Mapping[str, Any]], labels: Sequence[str],
    params: Sequence[str],
) -> Any:
    """Several designs' studies side by side: narrow share and ``M`` over nominal, indices of ``M``.

    Parameters
    ----------
    frames, summaries : sequences
        Each design's study table and :func:`tdesign.robustness.summarize_study`, with the
        workspace and modulation metrics.
    labels : sequence of str
        Design names for the legends.
    params : sequence of str
        The toleranced parameters (the same for every study).
    """
    fig, axes = new_figure(ncols=3, width=4.4, height=3.6)
    panels = ((axes[0], "narrow_joint_fraction", "narrow_region"),
              (axes[1], "modulation_range", "modulation_ok"))
    relative = {key: [_relative(f, key, float(s["statistics"][key]["nominal"]))
                      for f, s in zip(frames, summaries, strict=True)] for _, key, _ in panels}
    edges = {key: np.histogram_bin_edges(np.concatenate(v), bins=30) for key, v in relative.items()}
    for i, (summary, label) in enumerate(zip(summaries, labels, strict=True)):
        color = _BAR_COLORS[i % len(_BAR_COLORS)]
        stats, probs = summary["statistics"], summary["probabilities"]
        for ax, key, prob in panels:
            ax.hist(relative[key][i], bins=edges[key], histtype="step", color=color, linewidth=1.4,
                    label=f"{label} (P = {probs[prob]:.2f})")
        first = stats["modulation_range"]["first_order"]
        width = 0.8 / len(labels)
        x = np.arange(len(params)) + (i - (len(labels) - 1) / 2) * width
        axes[2].bar(x, [first[p] for p in params], width, color=color, label=label)
    for ax, name in ((axes[0], "narrow share / nominal [-]"), (axes[1], "M / nominal M [-]")):
        ax.axvline(1.0, color="black", linestyle="--", linewidth=1.0)
        ax.set_xlabel(name)
        ax.set_ylabel("samples")
        ax.legend(fontsize=7)
    axes[0].set_title("narrow region (P: it exists)", fontsize=9)
    axes[1].set_title("modulation range (P: status ok)", fontsize=9)
    axes[2].set_xticks(np.arange(len(params)), list(params))
    axes[2].set_ylim(0.0, 1.0)
    axes[2].set_ylabel("first-order index of M [-]")
    axes[2].set_title("what matters for M", fontsize=9)
    axes[2].legend(fontsize=7)
    fig.tight_layout()
    return fig
