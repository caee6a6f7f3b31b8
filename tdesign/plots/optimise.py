"""Figure of an optimisation run: convergence, the searched space and (Pareto mode) the front."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from tdesign.plots.style import COLORS, new_figure

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from tdesign.optimise import OptimiseResult

__all__ = ["plot_optimise"]

_LABELS = {
    "modulation_range": "modulation range M [1]",
    "narrow_joint_area_rad2": "narrow joint area [rad$^2$]",
    "joint_fraction": "joint workspace fraction [1]",
    "narrow_theta_span": r"narrow $\theta$ span [rad]",
    "k_perp_max": r"$k_\perp$ at $F_{max}$ [N/m]",
    "narrow_cartesian_area_m2": r"narrow Cartesian area [m$^2$]",
}


def _column(rows: list[dict[str, Any]], key: str) -> np.ndarray[Any, np.dtype[np.float64]]:
    return np.array([float(r[key]) for r in rows], dtype=float)


def plot_optimise(result: OptimiseResult) -> Figure:
    """Convergence, the first two searched parameters and, in Pareto mode, the front.

    Parameters
    ----------
    result : OptimiseResult

    Returns
    -------
    matplotlib.figure.Figure
    """
    from tdesign.optimise import INFEASIBLE_OFFSET, OBJECTIVES

    spec = result.spec
    metric = OBJECTIVES[spec.objective]
    pareto = spec.pareto is not None
    fig, axes = new_figure(ncols=3 if pareto else 2, width=4.8, height=4.0)
    rows = result.history
    index = _column(rows, "evaluation")
    # feasibility under the base constraints (the Pareto runs add their own)
    score = np.array(
        [result_score(result, r) for r in rows], dtype=float
    )
    feasible = score < INFEASIBLE_OFFSET
    value = _column(rows, metric)
    base_label = result.base_design.name

    # (a) convergence
    ax = axes[0]
    ax.scatter(index[feasible], value[feasible], s=8, color="0.6", label="feasible evaluation",
               zorder=1)
    infeasible = int((~feasible).sum())
    if infeasible:
        ax.scatter(index[~feasible], np.zeros(infeasible), s=8, marker="x", color="0.8",
                   label=f"infeasible ({infeasible})", zorder=1)
    best = np.where(feasible, value, -np.inf)
    best_so_far = np.maximum.accumulate(best)
    shown = np.isfinite(best_so_far)
    ax.step(index[shown], best_so_far[shown], where="post", color=COLORS["narrow"], lw=2,
            label="best so far", zorder=3)
    ax.axhline(result.base_value, color=COLORS["pose"], ls="--", lw=1.2,
               label=f"{base_label}: {result.base_value:.3g}")
    for k, (lo, hi) in enumerate(_blocks(rows, "polish")):
        ax.axvspan(lo - 0.5, hi + 0.5, color="0.93", zorder=0, label="polish" if k == 0 else None)
    starts = [r for r in rows if r["run"] > 0 and r["evaluation"] > 0
              and rows[int(r["evaluation"]) - 1]["run"] != r["run"]]
    for k, r in enumerate(starts):
        ax.axvline(float(r["evaluation"]) - 0.5, color="darkred", lw=0.8, ls=":", zorder=0)
        # the run's number, upright and alternating in height so neighbours do not overlap;
        # what each run maximised and at which level is in the front panel and the report
        ax.annotate(f"{int(r['run'])}", (float(r["evaluation"]), 0.98 - 0.05 * (k % 2)),
                    xycoords=("data", "axes fraction"), fontsize=7, color="darkred", va="top",
                    ha="left", xytext=(2, 0), textcoords="offset points")
    if starts:
        ax.annotate("dotted: start of run k (Pareto levels)", (0.01, 0.02), xycoords="axes fraction",
                    fontsize=7, color="darkred", va="bottom")
    gens = [int(r["evaluation"]) for i, r in enumerate(rows)
            if r["stage"] == "de" and (i == 0 or rows[i - 1]["generation"] != r["generation"])]
    for g in gens[1:]:
        ax.axvline(g - 0.5, color="0.85", lw=0.5, zorder=0)
    ax.set_xlabel("evaluation (grey lines: DE generations)")
    ax.set_ylabel(_LABELS.get(metric, metric))
    ax.set_title(f"convergence: {metric} = {result.value:.3g}")
    ax.legend(fontsize=7, loc="lower right")

    # (b) searched space: the first two parameters (or the only one against the value)
    ax = axes[1]
    names = spec.param_names()
    bx = next(b for b in spec.params if b.name == names[0])
    if len(names) >= 2:
        by = next(b for b in spec.params if b.name == names[1])
        xs, ys = _column(rows, bx.name), _column(rows, by.name)
        ax.scatter(xs[~feasible], ys[~feasible], s=8, marker="x", color="0.8", label="infeasible")
        sc = ax.scatter(xs[feasible], ys[feasible], s=12, c=value[feasible], cmap="viridis",
                        label="feasible")
        fig.colorbar(sc, ax=ax, label=_LABELS.get(metric, metric))
        ax.add_patch(_rectangle(bx.low, by.low, bx.width, by.width))
        ax.plot(getattr(result.best_design, bx.name), getattr(result.best_design, by.name),
                marker="*", ms=14, color="red", mec="k", ls="none", label="optimum")
        ax.plot(getattr(result.base_design, bx.name), getattr(result.base_design, by.name),
                marker="D", ms=7, color=COLORS["pose"], mec="k", ls="none", label=base_label)
        ax.set_xlabel(f"{bx.name} [m]")
        ax.set_ylabel(f"{by.name} [m]")
        others = ", ".join(
            f"{n} = {getattr(result.best_design, n):.4g}" for n in names[2:]
        )
        ax.set_title("searched space" + (f" (optimum {others})" if others else ""), fontsize=9)
    else:
        xs = _column(rows, bx.name)
        ax.scatter(xs[feasible], value[feasible], s=10, color="0.5", label="feasible")
        ax.plot(getattr(result.best_design, bx.name), result.value, marker="*", ms=14,
                color="red", mec="k", ls="none", label="optimum")
        ax.plot(getattr(result.base_design, bx.name), result.base_value, marker="D", ms=7,
                color=COLORS["pose"], mec="k", ls="none", label=base_label)
        ax.set_xlabel(f"{bx.name} [m]")
        ax.set_ylabel(_LABELS.get(metric, metric))
        ax.set_title("searched space")
    ax.legend(fontsize=7, loc="best")

    # (c) Pareto front
    if pareto:
        assert spec.pareto is not None
        second = OBJECTIVES[spec.pareto.objective]
        ax = axes[2]
        sv = _column(rows, second)
        ax.scatter(sv[feasible], value[feasible], s=8, color="0.7", label="feasible evaluation")
        if result.front:
            fx, fy = _column(result.front, second), _column(result.front, metric)
            ax.step(fx, fy, where="post", color=COLORS["narrow"], lw=1.5)
            ax.plot(fx, fy, "o", color=COLORS["narrow"], ms=5, label="non-dominated")
        for run in result.runs:
            if run["feasible"]:
                ax.plot(float(run[second]), float(run[metric]), marker="s", ms=6,
                        mfc="none", mec="red", ls="none")
        for run in result.runs:  # the levels of the runs (given, or spread along the front)
            if run.get("maximise", metric) == metric and float(run["epsilon"]) > 0.0:
                ax.axvline(float(run["epsilon"]), color="red", lw=0.6, ls=":")
        ax.plot([], [], marker="s", mfc="none", mec="red", ls="none",
                label=r"$\epsilon$-constraint optimum")
        ax.plot(float(result.base_metrics[second]), result.base_value, marker="D", ms=8,
                color=COLORS["pose"], mec="k", ls="none", label=f"paper's {base_label}")
        ax.plot(float(result.best_metrics[second]), result.value, marker="*", ms=14,
                color="red", mec="k", ls="none", label="optimum")
        ax.set_xlabel(_LABELS.get(second, second))
        ax.set_ylabel(_LABELS.get(metric, metric))
        ax.set_title("Pareto front (dotted: levels)")
        ax.legend(fontsize=7, loc="lower right")
        if len(result.front) >= 2:
            _zoom(ax, result.front, second, metric, sv[feasible], value[feasible])
    fig.tight_layout()
    out: Figure = fig
    return out


def _zoom(ax: Any, front: list[dict[str, Any]], second: str, metric: str,
          sv: np.ndarray[Any, np.dtype[np.float64]], value: np.ndarray[Any, np.dtype[np.float64]]) -> None:
    """An inset of the front alone when it fills under a quarter of the panel's width."""
    fx, fy = _column(front, second), _column(front, metric)
    lo, hi = ax.get_xlim()
    span = float(fx.max() - fx.min())
    if span <= 0.0 or span > 0.25 * (hi - lo):
        return
    inset = ax.inset_axes((0.07, 0.3, 0.62, 0.62))
    pad_x, pad_y = 0.1 * span, 0.1 * max(float(fy.max() - fy.min()), 1e-12)
    near = (sv >= fx.min() - pad_x) & (sv <= fx.max() + pad_x)
    inset.scatter(sv[near], value[near], s=4, color="0.7")
    inset.step(fx, fy, where="post", color=COLORS["narrow"], lw=1.0)
    inset.plot(fx, fy, "o", color=COLORS["narrow"], ms=3)
    inset.set_xlim(fx.min() - pad_x, fx.max() + pad_x)
    inset.set_ylim(fy.min() - pad_y, fy.max() + pad_y)
    inset.tick_params(labelsize=7)
    inset.locator_params(axis="x", nbins=4)
    inset.set_title("the front, enlarged", fontsize=8)


def _blocks(rows: list[dict[str, Any]], stage: str) -> list[tuple[int, int]]:
    """First and last evaluation of each contiguous stretch of rows in ``stage``."""
    out: list[tuple[int, int]] = []
    for r in rows:
        if r["stage"] != stage:
            continue
        i = int(r["evaluation"])
        if out and out[-1][1] == i - 1:
            out[-1] = (out[-1][0], i)
        else:
            out.append((i, i))
    return out


def result_score(result: OptimiseResult, row: dict[str, Any]) -> float:
    """Score of a history row under the base constraints of ``result.spec``."""
    from tdesign.optimise import score

    spec = result.spec
    status = str(row["modulation_status"])
    if status == "outside_envelope" or status.startswith("error"):
        return float(row["score"])
    return score(row, spec.objective, spec.constraints)[0]


def _rectangle(x: float, y: float, w: float, h: float) -> Any:
    from matplotlib.patches import Rectangle

    return Rectangle((x, y), w, h, fill=False, ls="--", lw=0.8, color="0.4", label="bounds")
