"""Table and figure (beyond the paper): do fig5's and the optimum's narrow region and modulation
range survive manufacturing tolerances?

    python pipelines/robustness.py [--samples 256] [--grid 300] [--workers 2] [--halfwidth 1e-4]
        [--mass-halfwidth 5e-3] [--optimum reports/optimum.toml]
        [--robust-optimum reports/robust_optimum.toml] [--table reports/tables/robustness.csv]
        [--samples-dir reports/tables] [--out-dir reports/figures]

Every length of the design (b0, b1, h0, h1, l0) uniform in nominal +- halfwidth (0.1 mm, a
laser-cut or printed prototype) and the payload in nominal +- 5 g, sampled by a scrambled Sobol
sequence (seed 0), each sample evaluated with the workspace and modulation metrics as a sweep
(tdesign.robustness). Per design, one row: the survival probability of the narrow region, the
probability that the modulation holds and that M keeps half its nominal value, M's nominal value
and p5 / p10 / p50 / p95, and the most influential parameter (first-order index) of M and of the
narrow share. Every design gets the same deviations (common random numbers), so p10 is the value
of the robust objective (tdesign.tolerance.RobustObjective, quantile 0.1) on these samples. The
per-sample tables are kept (robustness_<design>_samples.csv); an interrupted run resumes from
their journals, a finished one of the same plan is reused. The nominal optimum
(pipelines/optimise.py) and the robust optimum (pipelines/robust_optimise.py, which maximised p10
of M on 32 builds of the same tolerances) are included when their files exist.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from tdesign.design import BUILTIN_DESIGNS, Design, load_design
from tdesign.io import provenance, read_meta, write_csv, write_figure
from tdesign.metrics import evaluate
from tdesign.plots.robustness import plot_comparison
from tdesign.robustness import RobustnessSpec, robustness_plan, summarize_study
from tdesign.sweep_run import journal_path, run_sweep
from tdesign.tolerance import Tolerance

LENGTHS = ("b0", "b1", "h0", "h1", "l0")


def study(design: Design, spec: RobustnessSpec, out: Path, workers: int) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Run (or resume) one design's study; its per-sample table and summary."""
    plan = robustness_plan(spec, design)
    record = evaluate(design, grid=spec.grid, metrics=spec.metrics, ratio=spec.ratio,
                      delta=spec.delta, cable_min=spec.cable_min, f_min=spec.f_min)
    # a finished table of this very plan (its sidecar says which) is kept as it is, unless
    # the record has gained a column since it was written (the package changed under it)
    same_plan = out.is_file() and read_meta(out).get("spec_sha256") == plan.digest()
    if same_plan and not set(record) <= set(pd.read_csv(out, nrows=0).columns):
        out.unlink()
        same_plan = False
    if not same_plan:
        run_sweep(plan, out, workers=workers, resume=journal_path(out).exists())
    frame = pd.read_csv(out, keep_default_na=False)
    return frame, summarize_study(spec, record, {c: frame[c].tolist() for c in frame.columns})


def robust_p10(frame: pd.DataFrame) -> float:
    """p10 of M over every sample, a failed one counting as 0: the value of
    :class:`tdesign.tolerance.RobustObjective` (quantile 0.1) on these common random numbers."""
    ok = frame["error"].astype(str) == ""
    m = np.where(ok, pd.to_numeric(frame["modulation_range"].where(ok, "0")), 0.0)
    return float(np.quantile(m, 0.1))


def row(design: Design, frame: pd.DataFrame, summary: dict[str, Any]) -> dict[str, Any]:
    """The table's row of one study."""
    m = summary["statistics"]["modulation_range"]
    narrow = summary["statistics"]["narrow_joint_fraction"]
    p = summary["probabilities"]
    return {
        "design": design.name, "samples": summary["samples"], "failed": summary["failed"],
        "p_narrow_region": p["narrow_region"], "p_modulation_ok": p["modulation_ok"],
        "p_keep_half_M": "" if p["keep"] is None else p["keep"],
        "narrow_fraction_nominal": narrow["nominal"], "narrow_fraction_p5": narrow["p5"],
        "M_nominal": m["nominal"], "M_p5": m["p5"], "M_p10_crn": robust_p10(frame), "M_p50": m["p50"],
        "M_p95": m["p95"],
        "most_influential_M": m["most_influential"] or "",
        "S_M": max(m["first_order"].values()),
        "most_influential_narrow": narrow["most_influential"] or "",
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=256)
    parser.add_argument("--grid", type=int, default=300)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--halfwidth", type=float, default=1e-4, help="on every length [m]")
    parser.add_argument("--mass-halfwidth", type=float, default=5e-3, help="on the payload [kg]")
    parser.add_argument("--optimum", type=Path, default=Path("reports/optimum.toml"))
    parser.add_argument("--robust-optimum", type=Path, default=Path("reports/robust_optimum.toml"))
    parser.add_argument("--table", type=Path, default=Path("reports/tables/robustness.csv"))
    parser.add_argument("--samples-dir", type=Path, default=Path("reports/tables"))
    parser.add_argument("--out-dir", type=Path, default=Path("reports/figures"))
    args = parser.parse_args(argv)

    tolerances = (*(Tolerance(n, args.halfwidth) for n in LENGTHS), Tolerance("mass", args.mass_halfwidth))
    spec = RobustnessSpec(tolerances=tolerances, samples=args.samples, grid=args.grid)
    designs = [BUILTIN_DESIGNS["fig5"]]
    designs += [load_design(p) for p in (args.optimum, args.robust_optimum) if p.is_file()]
    frames, summaries, rows = [], [], []
    for design in designs:
        frame, summary = study(design, spec, args.samples_dir / f"robustness_{design.name}_samples.csv",
                               args.workers)
        frames.append(frame)
        summaries.append(summary)
        rows.append(row(design, frame, summary))
        print(", ".join(f"{k} {v:.6g}" if isinstance(v, float) else f"{k} {v}" for k, v in rows[-1].items()))
    meta = provenance(None, "tdesign.robustness", tolerance={t.name: t.to_dict() for t in tolerances},
                      samples=args.samples, seed=spec.seed, sampler="scrambled Sobol", grid=args.grid,
                      keep=spec.keep, designs=[d.to_dict() for d in designs])
    write_csv(args.table, pd.DataFrame(rows), meta)
    fig = plot_comparison(frames, summaries, [d.name for d in designs], [t.name for t in tolerances])
    for ext in ("png", "pdf"):
        write_figure(args.out_dir / f"robustness.{ext}", fig, meta)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
