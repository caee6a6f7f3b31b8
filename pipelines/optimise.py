"""Table and figure (beyond the paper): the geometry that maximises the modulation range M.

    python pipelines/optimise.py [--spec examples/optimise.toml] [--workers 2] [--seed S]
        [--best reports/tables/optimise_best.csv] [--design reports/optimum.toml]
        [--history reports/tables/optimise_history.csv] [--out-dir reports/figures]

Runs the optimisation spec (default: congruent designs around fig5, seeded DE + Nelder-Mead,
about 1.5 to 3 minutes on 2 cores) and writes

- ``reports/tables/optimise_best.csv``: metric, fig5 value, optimum value (the searched
  geometry, every metric of tdesign.metrics.evaluate, the active bounds and constraints,
  and evaluations; the run time is printed, not tabled, so the table is reproducible);
- ``reports/optimum.toml``: the optimum as a flat design file (``tdesign evaluate`` it);
- ``reports/figures/optimum_workspace.png``/``.pdf``: static workspaces of the base design and
  the optimum in (x, y), side by side;
- ``reports/tables/optimise_history.csv``: every evaluation, in order;
- ``reports/figures/optimise.png`` and ``.pdf``: convergence and the searched space
  (and the Pareto front when the spec has a ``[pareto]`` table).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import pandas as pd

from tdesign.design import Design, load_design
from tdesign.io import atomic_open, provenance, write_csv, write_figure
from tdesign.optimise import GEOMETRY, OBJECTIVES, OptimiseResult, design_toml, optimise, parse_spec
from tdesign.plots.optimise import plot_optimise
from tdesign.plots.style import COLORS, new_figure
from tdesign.plots.workspace import draw_cartesian
from tdesign.workspace import cartesian_workspace

ROOT = Path(__file__).resolve().parents[1]


def best_table(result: OptimiseResult) -> pd.DataFrame:
    """One row per metric: ``metric``, ``fig5`` (the base design) and ``optimum`` values."""
    base, best = result.base_design, result.best_design
    rows: list[dict[str, Any]] = []
    for name in GEOMETRY:
        rows.append({"metric": name, "fig5": getattr(base, name), "optimum": getattr(best, name)})
    for key, value in result.best_metrics.items():
        rows.append({"metric": key, "fig5": result.base_metrics.get(key, ""), "optimum": value})
    rows.append({"metric": "feasible", "fig5": result.base_feasible,
                 "optimum": result.best_feasible})
    active = result.active
    rows.append({"metric": "active_bounds", "fig5": "",
                 "optimum": " ".join(f"{k}={v}" for k, v in active["bounds"].items())})
    rows.append({"metric": "active_constraints", "fig5": "",
                 "optimum": " ".join(active["constraints"])})
    for key, margin in active["margins"].items():
        rows.append({"metric": f"margin_{key}", "fig5": "", "optimum": margin})
    rows.append({"metric": "evaluations", "fig5": "", "optimum": len(result.history)})
    frame = pd.DataFrame(rows)
    # mixed columns: keep numbers exact, strings as they are
    return frame.astype({"fig5": object, "optimum": object})


def workspace_comparison(base: Design, best: Design, grid: int) -> Any:
    """Static workspaces of the base design and the optimum in (x, y), on the same axes scale."""
    from matplotlib.patches import Patch

    fig, axes = new_figure(2)
    n = max(grid, 400)
    limits = []
    for ax, design, label in ((axes[0], base, base.name), (axes[1], best, "optimum")):
        draw_cartesian(ax, cartesian_workspace(design, n))
        ax.set_title(f"{label}: b = {design.b0:.3g} m, h = {design.h0:.3g} m, l0 = {design.l0:.3g} m",
                     fontsize=9)
        limits.append((ax.get_xlim(), ax.get_ylim()))
    span = max(max(x[1] - x[0], y[1] - y[0]) for x, y in limits) / 2
    for ax, (x, y) in zip(axes, limits, strict=True):
        cx, cy = sum(x) / 2, sum(y) / 2
        ax.set_xlim(cx - span, cx + span)
        ax.set_ylim(cy - span, cy + span)
    handles = [Patch(color=COLORS["workspace"], label="static workspace (suspended)"),
               Patch(color=COLORS["narrow"], label="narrow region")]
    axes[1].legend(handles=handles, loc="upper right", fontsize=8)
    fig.tight_layout()
    return fig


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spec", type=Path, default=ROOT / "examples" / "optimise.toml")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=None)
    parser.add_argument("--best", type=Path, default=Path("reports/tables/optimise_best.csv"))
    parser.add_argument("--design", type=Path, default=Path("reports/optimum.toml"))
    parser.add_argument("--history", type=Path,
                        default=Path("reports/tables/optimise_history.csv"))
    parser.add_argument("--out-dir", type=Path, default=Path("reports/figures"))
    args = parser.parse_args(argv)
    spec = parse_spec(args.spec.read_text(encoding="utf-8"), source=str(args.spec))
    base = load_design(spec.base)

    def progress(event: dict[str, Any]) -> None:
        b = event["best"]
        print(f"optimise: {event['stage']} {event['generation']} evals {event['evaluations']} "
              f"best objective {b['objective']:.6g}", flush=True)

    result = optimise(spec, base, workers=args.workers, seed=args.seed, progress=progress)
    meta = provenance(result.best_design, spec.method, spec=spec.to_dict(),
                      spec_sha256=spec.digest(), seed=result.seed)
    write_csv(args.best, best_table(result), meta)
    with atomic_open(args.design) as fh:
        fh.write(design_toml(result.best_design, (
            f"pipelines/optimise.py {args.spec.name}: {spec.objective} = {result.value:.6g} "
            f"(base {base.name}: {result.base_value:.6g})",
            f"spec_sha256 {spec.digest()}, seed {result.seed}",
        )))
    write_csv(args.history, pd.DataFrame(result.history), meta)
    fig = plot_optimise(result)
    for ext in ("png", "pdf"):
        write_figure(args.out_dir / f"optimise.{ext}", fig, meta)
    fig = workspace_comparison(base, result.best_design, spec.grid)
    for ext in ("png", "pdf"):
        write_figure(args.out_dir / f"optimum_workspace.{ext}", fig, meta)
    print(f"{OBJECTIVES[spec.objective]}: {result.base_value:.6g} ({base.name}) -> "
          f"{result.value:.6g}; {len(result.history)} evaluations in {result.seconds:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
