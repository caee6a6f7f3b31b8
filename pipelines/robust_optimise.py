"""Table (beyond the paper): a design that stays good when built, against the nominal optimum.

    python pipelines/robust_optimise.py [--spec examples/optimise_robust.toml]
        [--start reports/optimum.toml] [--workers 2] [--design reports/robust_optimum.toml]
        [--table reports/tables/optimise_robust.csv]

Maximises the 10th percentile of M over the spec's builds within tolerance (every length
+-0.1 mm, payload +-5 g; the same scrambled-Sobol deviations for every candidate, common random
numbers), under the constraints of the nominal problem, starting from the nominal optimum
(``--start``, the output of pipelines/optimise.py; the spec's base when it is absent). The start
is a member of the first generation, so the robust optimum's p10 is never below the nominal
optimum's on the same samples; the table says by how much it is above. Writes

- ``reports/robust_optimum.toml``: the robust optimum as a flat design file;
- ``reports/tables/optimise_robust.csv``: one row per metric (geometry, p10 of M on the
  optimiser's samples, every metric of the nominal design): ``nominal_optimum``,
  ``robust_optimum`` and ``difference`` (robust minus nominal).

pipelines/robustness.py then puts both through the larger tolerance study.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import pandas as pd

from tdesign.design import load_design
from tdesign.io import atomic_open, provenance, write_csv
from tdesign.optimise import OBJECTIVES, OptimiseResult, design_toml, optimise, parse_spec

ROOT = Path(__file__).resolve().parents[1]
NAME = "robust-optimum"


def comparison_table(result: OptimiseResult) -> pd.DataFrame:
    """One row per metric of the start (the nominal optimum) and the robust optimum.

    ``robust_value`` is the spec's quantile of the objective over the common samples
    (p10 of M for the default spec); ``feasible`` says whether the nominal design meets
    the spec's constraints. ``difference`` is robust minus nominal (empty for flags).
    """
    rows = [{"metric": m, "nominal_optimum": a, "robust_optimum": b}
            for m, a, b in result.comparison().itertuples(index=False)]
    for r in rows:
        a, b = r["nominal_optimum"], r["robust_optimum"]
        numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (a, b))
        r["difference"] = b - a if numeric else ""
    return pd.DataFrame(rows).astype(object)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spec", type=Path, default=ROOT / "examples" / "optimise_robust.toml")
    parser.add_argument("--start", type=Path, default=Path("reports/optimum.toml"))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--design", type=Path, default=Path("reports/robust_optimum.toml"))
    parser.add_argument("--table", type=Path, default=Path("reports/tables/optimise_robust.csv"))
    args = parser.parse_args(argv)
    spec = parse_spec(args.spec.read_text(encoding="utf-8"), source=str(args.spec))
    if spec.robust is None:
        parser.error(f"{args.spec}: the spec has no [robust] objective")
    start = load_design(args.start if args.start.is_file() else spec.base)

    def progress(event: dict[str, Any]) -> None:
        print(f"robust optimise: {event['stage']} {event['generation']} evals {event['evaluations']} "
              f"best objective {event['best']['objective']:.6g}", flush=True)

    result = optimise(spec, start, workers=args.workers, progress=progress, sensitivity=False)
    best = result.best_design.replace(name=NAME)
    metric = OBJECTIVES[spec.objective]
    print(f"p{100 * spec.robust.quantile:g} of {metric} over {spec.robust.samples} builds: "
          f"{result.base_value:.6g} ({start.name}) -> {result.value:.6g}; nominal {metric} "
          f"{result.base_metrics[metric]:.6g} -> {result.best_metrics[metric]:.6g}; "
          f"{len(result.history)} evaluations in {result.seconds:.1f} s", flush=True)
    meta = provenance(best, spec.method, spec=spec.to_dict(), spec_sha256=spec.digest(),
                      seed=result.seed, start=start.to_dict())
    write_csv(args.table, comparison_table(result), meta)
    with atomic_open(args.design) as fh:
        fh.write(design_toml(best, (
            f"pipelines/robust_optimise.py {args.spec.name}: p{100 * spec.robust.quantile:g} of "
            f"{metric} = {result.value:.6g} (start {start.name}: {result.base_value:.6g})",
            f"spec_sha256 {spec.digest()}, seed {result.seed}",
        )))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
