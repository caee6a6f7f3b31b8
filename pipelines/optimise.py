"""Table and figure (beyond the paper): the geometry that maximises the modulation range M.

    python pipelines/optimise.py [--spec examples/optimise.toml] [--workers 2] [--seed S]
        [--best reports/tables/optimise_best.csv] [--design reports/optimum.toml]
        [--history reports/tables/optimise_history.csv] [--out-dir reports/figures]

Runs the optimisation spec (default: congruent designs around fig5, seeded DE + Nelder-Mead,
about 1.5 to 3 minutes on 2 cores) and writes

- ``reports/tables/optimise_best.csv``: metric, fig5 value, optimum value (the searched
  geometry, every metric of tdesign.metrics.evaluate, the active bounds and constraints,
  run time and evaluations);
- ``reports/optimum.toml``: the optimum as a flat design file (``tdesign evaluate`` it);
- ``reports/tables/optimise_history.csv``: every evaluation, in order;
- ``reports/figures/optimise.png`` and ``.pdf``: convergence and the searched space
  (and the Pareto front when the spec has a ``[pareto]`` table).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import pandas as pd

from tdesign.design import load_design
from tdesign.io import atomic_open, provenance, write_csv, write_figure
from tdesign.optimise import GEOMETRY, OBJECTIVES, OptimiseResult, design_toml, optimise, parse_spec
from tdesign.plots.optimise import plot_optimise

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
    rows.append({"metric": "seconds", "fig5": "", "optimum": result.seconds})
    frame = pd.DataFrame(rows)
    # mixed columns: keep numbers exact, strings as they are
    return frame.astype({"fig5": object, "optimum": object})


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
    print(f"{OBJECTIVES[spec.objective]}: {result.base_value:.6g} ({base.name}) -> "
          f"{result.value:.6g}; {len(result.history)} evaluations in {result.seconds:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
