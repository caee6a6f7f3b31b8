"""Tables and figures (beyond the paper): the shape with the widest stiffness range at fig5's scale.

    python pipelines/optimise.py [--spec examples/optimise.toml] [--workers 2] [--seed S]
        [--best reports/tables/optimise_best.csv] [--design reports/optimum.toml]
        [--history reports/tables/optimise_history.csv] [--front reports/tables/optimise_front.csv]
        [--analysis reports/tables/optimise_analysis.csv] [--out-dir reports/figures]

Runs the optimisation spec (default: fig5's envelope, payload and actuators, all five lengths
searched, M against k_perp_max by an epsilon-constraint sweep), then the same problem with
congruent triangles, and writes

- ``reports/tables/optimise_best.csv``: metric, fig5, optimum and congruent optimum values
  (geometry, every metric of tdesign.metrics.evaluate, feasibility, evaluations; the run
  time is printed, not tabled, so the table is reproducible);
- ``reports/tables/optimise_analysis.csv``: the active set (every bound, envelope limit and
  constraint with its margin and whether it binds), the sensitivities d ln m / d ln p and the
  bounds the optimum is pinned to, for both optima;
- ``reports/tables/optimise_front.csv``: the non-dominated designs in (M, k_perp_max), with
  the level of every run in its provenance (``pareto_runs``);
- ``reports/optimum.toml``: the optimum as a flat design file (``tdesign evaluate`` it);
- ``reports/tables/optimise_history.csv``: every evaluation of the main run, in order;
- ``reports/figures/optimise.png``/``.pdf``: convergence, searched space and the front with
  fig5 and the optimum marked;
- ``reports/figures/optimum_workspace.png``/``.pdf``: static workspaces of fig5, the optimum
  and the congruent optimum in (x, y), side by side.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import pandas as pd

from tdesign.design import Design, load_design
from tdesign.io import atomic_open, provenance, write_csv, write_figure
from tdesign.optimise import (
    OBJECTIVES,
    OptimiseResult,
    OptimiseSpec,
    design_toml,
    optimise,
    parse_spec,
    spec_from_mapping,
)
from tdesign.plots.optimise import plot_optimise
from tdesign.plots.style import COLORS, new_figure
from tdesign.plots.workspace import draw_cartesian
from tdesign.spec import load_toml
from tdesign.workspace import cartesian_workspace

ROOT = Path(__file__).resolve().parents[1]


def best_table(result: OptimiseResult, congruent: OptimiseResult | None = None) -> pd.DataFrame:
    """One row per metric: ``metric``, ``fig5`` (the base design), ``optimum`` and
    ``congruent`` (the congruent optimum, empty without one) values."""
    other = {m: best for m, _, best in congruent.comparison().itertuples(index=False)} if congruent else {}
    rows: list[dict[str, Any]] = [{"metric": m, "fig5": base, "optimum": best, "congruent": other.get(m, "")}
                                  for m, base, best in result.comparison().itertuples(index=False)]
    rows.append({"metric": "evaluations", "fig5": "", "optimum": len(result.history),
                 "congruent": len(congruent.history) if congruent else ""})
    rows.append({"metric": "front_size", "fig5": "", "optimum": len(result.front), "congruent": ""})
    frame = pd.DataFrame(rows)
    # mixed columns: numbers, strings and flags as they are (digits: tdesign.digits)
    return frame.astype({"fig5": object, "optimum": object, "congruent": object})


def analysis_table(results: dict[str, OptimiseResult]) -> pd.DataFrame:
    """Active set, sensitivities and pinned bounds of each optimum (``design`` column).

    ``kind``: ``bound``, ``derived``, ``envelope``, ``constraint``, ``modulation`` (the
    active set: ``key``, ``name``, ``side``, ``value``, ``limit``, ``margin``,
    ``binding``), ``limit`` (what sets F_max and F_lo: ``name``, ``key`` = the condition),
    ``sensitivity`` (``name`` = parameter, ``key`` = metric, ``value`` = d ln m / d ln p,
    ``side`` = the scheme: central, forward or backward, ``limit`` = its relative step,
    ``binding`` = smooth: the left and right derivatives agree; rows where it is
    undefined are left out) and ``switch`` (a limit of the modulation that switches
    within the steps: ``name`` = parameter, ``key`` = the limit, e.g. f_max_limit,
    ``side`` = up or down, ``limit`` = the smallest relative step that switches it,
    ``detail`` = "from -> to", ``value`` = d ln M / d ln p beyond the switch and
    ``binding`` = whether that slope was resolved, else ``value`` is 0) and ``first_order``
    (the first-order check: ``value`` = its residual, ``limit`` = the tolerance, ``binding`` =
    converged, ``detail`` = the limits that hold the optimum).
    """
    rows: list[dict[str, Any]] = []

    def add(design: str, kind: str, key: str, name: str, side: str, value: float, limit: float,
            margin: float = 0.0, binding: bool = False, pinned: bool = False,
            detail: str = "") -> None:
        rows.append({"design": design, "kind": kind, "key": key, "name": name, "side": side,
                     "value": value, "limit": limit, "margin": margin, "binding": binding,
                     "pinned": pinned, "detail": detail})

    for design, r in results.items():
        pinned = {(p["name"], p["key"]) for p in r.pinned_to_bounds}
        for d in r.active["details"]:
            add(design, d["kind"], d["key"], d["name"], d["side"], d["value"], d["limit"],
                d["margin"], d["binding"], (d["name"], d["key"]) in pinned)
        for end in ("f_max_limit", "f_lo_limit"):
            add(design, "limit", r.active[end], end, "", 0.0, 0.0, binding=True)
        fo = r.first_order
        if fo is not None:  # the first-order check: residual, converged, what holds the optimum
            add(design, "first_order", "converged", "first_order", "", fo.residual, 0.05,
                binding=fo.converged, detail="; ".join(fo.holding))
        objective = OBJECTIVES[r.spec.objective]
        for name, s in r.sensitivity_detail.items():
            for metric, v in s["value"].items():
                if v is not None:
                    add(design, "sensitivity", metric, name, s["scheme"], v, s["step"],
                        binding=s["smooth"])
            for sw in s["switches"]:
                slope = sw["slope"][objective] if sw["slope"] is not None else None
                add(design, "switch", sw["limit"], name, sw["side"],
                    slope if slope is not None else 0.0, sw["step"], binding=slope is not None,
                    detail=f"{sw['from']} -> {sw['to'] or '-'}")
    return pd.DataFrame(rows)


def congruent_spec(spec_text: str, source: str) -> OptimiseSpec:
    """The spec's problem with congruent triangles: b1 and h1 tied, no Pareto sweep."""
    data = load_toml(spec_text, source)
    data["congruent"] = True
    data["params"] = {k: v for k, v in data.get("params", {}).items() if k not in ("b1", "h1")}
    data.pop("pareto", None)
    return spec_from_mapping(data)


def workspace_comparison(designs: dict[str, Design], grid: int) -> Any:
    """Static workspaces of the designs in (x, y), side by side on the same scale."""
    from matplotlib.patches import Patch

    fig, axes = new_figure(len(designs), width=4.4)
    n = max(grid, 400)
    limits = []
    for ax, (label, design) in zip(axes, designs.items(), strict=True):
        draw_cartesian(ax, cartesian_workspace(design, n))
        ax.set_title(f"{label}: b0 = {design.b0:.3g}, b1 = {design.b1:.3g}\n"
                     f"h0 = {design.h0:.3g}, l0 = {design.l0:.3g}, h1 = {design.h1:.3g} m", fontsize=8)
        limits.append((ax.get_xlim(), ax.get_ylim()))
    span = max(max(x[1] - x[0], y[1] - y[0]) for x, y in limits) / 2
    for ax, (x, y) in zip(axes, limits, strict=True):
        cx, cy = sum(x) / 2, sum(y) / 2
        ax.set_xlim(cx - span, cx + span)
        ax.set_ylim(cy - span, cy + span)
    handles = [Patch(color=COLORS["workspace"], label="static workspace (suspended)"),
               Patch(color=COLORS["narrow"], label="narrow region")]
    axes[-1].legend(handles=handles, loc="upper right", fontsize=7)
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
    parser.add_argument("--front", type=Path, default=Path("reports/tables/optimise_front.csv"))
    parser.add_argument("--analysis", type=Path,
                        default=Path("reports/tables/optimise_analysis.csv"))
    parser.add_argument("--out-dir", type=Path, default=Path("reports/figures"))
    args = parser.parse_args(argv)
    text = args.spec.read_text(encoding="utf-8")
    spec = parse_spec(text, source=str(args.spec))
    base = load_design(spec.base)

    def progress(event: dict[str, Any]) -> None:
        b = event["best"]
        print(f"optimise: run {event['run']} {event['stage']} {event['generation']} "
              f"evals {event['evaluations']} best objective {b['objective']:.6g}", flush=True)

    result = optimise(spec, base, workers=args.workers, seed=args.seed, progress=progress)
    print(f"{OBJECTIVES[spec.objective]}: {result.base_value:.6g} ({base.name}) -> "
          f"{result.value:.6g}; {len(result.history)} evaluations, front of {len(result.front)}, "
          f"in {result.seconds:.1f} s", flush=True)
    cspec = congruent_spec(text, str(args.spec))
    congruent = optimise(cspec, base, workers=args.workers, seed=args.seed, progress=progress)
    print(f"congruent: {congruent.value:.6g}; {len(congruent.history)} evaluations in "
          f"{congruent.seconds:.1f} s", flush=True)
    meta = provenance(result.best_design, spec.method, spec=spec.to_dict(),
                      spec_sha256=spec.digest(), seed=result.seed)
    write_csv(args.best, best_table(result, congruent), meta)
    write_csv(args.analysis, analysis_table({"optimum": result, "congruent": congruent}), meta)
    columns = list(result.history[0])
    runs = [{"run": i, "maximise": r["maximise"], "epsilon": r["epsilon"]}
            for i, r in enumerate(result.runs)]
    write_csv(args.front, pd.DataFrame(result.front, columns=columns), {**meta, "pareto_runs": runs})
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
    designs = {base.name: result.base_design, "optimum": result.best_design,
               "congruent optimum": congruent.best_design}
    fig = workspace_comparison(designs, spec.grid)
    for ext in ("png", "pdf"):
        write_figure(args.out_dir / f"optimum_workspace.{ext}", fig, meta)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
