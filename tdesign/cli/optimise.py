"""``tdesign optimise``: geometry that maximises the stiffness modulation range."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from tdesign.cli._common import JsonOpt, Outputs, PlotOpt, cli_errors, read_spec, spec_base
from tdesign.cli._progress import QuietOpt, Reporter

if TYPE_CHECKING:
    from tdesign.optimise import OptimiseResult, OptimiseSpec

__all__ = ["register"]

#: Rows of the comparison printed after a run (metric keys of tdesign.metrics.evaluate).
SUMMARY_KEYS: tuple[str, ...] = (
    "modulation_range",
    "modulation_range_eig",
    "f_lo",
    "f_max",
    "k_perp_lo",
    "k_perp_max",
    "drift",
    "narrow_theta_span",
    "narrow_joint_area_rad2",
    "narrow_cartesian_area_m2",
    "joint_fraction",
    "modulation_status",
)


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def _budget(spec: OptimiseSpec) -> int:
    """Evaluations the search may take at most (DE generations, then the polish), all runs."""
    search = spec.search
    per_run = search.popsize * len(spec.param_names()) * (search.maxiter + 1)
    per_run += search.polish_maxfev if search.polish else 0
    return per_run * (len(spec.pareto.levels) if spec.pareto else 1)


def _progress(bar: Reporter, spec: OptimiseSpec) -> Callable[[dict[str, Any]], None]:
    """An optimiser progress callback that draws the evaluations and the best value so far."""
    from tdesign.optimise import INFEASIBLE_OFFSET, OBJECTIVES

    total = _budget(spec)

    def update(event: dict[str, Any]) -> None:
        best = event["best"]
        if best["objective"] < INFEASIBLE_OFFSET:
            text = f"{event['stage']}: best {OBJECTIVES[event['objective']]} {-best['objective']:.4g}"
        else:
            text = f"{event['stage']}: best infeasible"
        bar.update(event["evaluations"], max(total, event["evaluations"]), text)

    return update


def _report(result: OptimiseResult) -> None:
    from tdesign.optimise import OBJECTIVES

    spec = result.spec
    base, best = result.base_design, result.best_design
    typer.echo(f"{'':28s} {base.name:>14s} {'optimum':>14s}")
    for name in ("b0", "b1", "h0", "h1", "l0"):
        typer.echo(f"{name:28s} {getattr(base, name):14.6g} {getattr(best, name):14.6g}")
    for key in SUMMARY_KEYS:
        typer.echo(
            f"{key:28s} {_fmt(result.base_metrics[key]):>14s} {_fmt(result.best_metrics[key]):>14s}"
        )
    typer.echo(
        f"{'feasible':28s} {result.base_feasible!s:>14s} {result.best_feasible!s:>14s}"
    )
    act = result.active
    bounds = ", ".join(f"{k} at {v}" for k, v in act["bounds"].items()) or "none"
    cons = ", ".join(act["constraints"]) or "none"
    typer.echo(f"active bounds: {bounds}; active constraints: {cons}")
    typer.echo(f"F_max set by {act['f_max_limit'] or '-'}, F_lo set by {act['f_lo_limit'] or '-'}")
    typer.echo(
        f"{OBJECTIVES[spec.objective]}: {result.base_value:.6g} ({base.name}) -> "
        f"{result.value:.6g} in {len(result.history)} evaluations, {result.seconds:.1f} s "
        f"on {result.workers} worker(s), seed {result.seed}"
    )


def optimise(
    spec_file: Annotated[Path, typer.Argument(help="An optimisation specification (TOML).")],
    out: Annotated[
        Path, typer.Option("--out", help="Write the best design here (a flat design TOML file).")
    ] = Path("best.toml"),
    history: Annotated[
        Path | None, typer.Option("--history", help="Write every evaluation here (CSV).")
    ] = None,
    plot_path: PlotOpt = None,
    json_path: JsonOpt = None,
    seed: Annotated[int | None, typer.Option("--seed", help="Seed (overrides the spec's).")] = None,
    workers: Annotated[
        int | None,
        typer.Option("--workers", help="Processes per generation (default: the spec's, else 2)."),
    ] = None,
    quiet: QuietOpt = False,
) -> None:
    """Search the geometry for the largest stiffness modulation range (or another objective)."""
    with cli_errors():
        import pandas as pd

        from tdesign.errors import InputError
        from tdesign.io import atomic_open, output_lock, provenance, write_csv, write_figure, write_json
        from tdesign.optimise import design_toml, parse_spec

        files = [("--out", out), ("--history", history), ("--json", json_path), ("--plot", plot_path)]
        Outputs(files, [spec_file], stdout=False)
        spec = parse_spec(read_spec(spec_file), source=str(spec_file))
        Outputs(files, [spec_file, spec.base], stdout=False)
        if seed is not None and seed < 0:
            raise InputError("--seed", f"must be non-negative, got {seed}")
        if workers is not None and workers < 1:
            raise InputError("--workers", f"must be at least 1, got {workers}")
        n_workers = workers or spec.workers or max(1, min(2, os.cpu_count() or 1))
        base = spec_base(spec.base, spec_file)

        from tdesign.optimise import optimise as run_optimise

        with output_lock(out):
            with Reporter("optimise", "evaluations", quiet=quiet) as bar:
                result = run_optimise(
                    spec, base, workers=n_workers, seed=seed, progress=_progress(bar, spec)
                )
            meta = provenance(
                result.best_design, spec.method, spec=spec.to_dict(), spec_sha256=spec.digest(),
                seed=result.seed,
            )
            comment = (
                f"tdesign optimise {spec_file.name}: {spec.objective} = {result.value:.6g} "
                f"(base {base.name}: {result.base_value:.6g})",
                f"spec_sha256 {spec.digest()}, seed {result.seed}, tdesign {meta['tdesign_version']}",
            )
            with atomic_open(out) as fh:
                fh.write(design_toml(result.best_design, comment))
            if history is not None:
                write_csv(history, pd.DataFrame(result.history), meta)
            if json_path is not None:
                write_json(json_path, {**meta, **result.to_dict()})
            if plot_path is not None:
                from tdesign.plots.optimise import plot_optimise

                write_figure(plot_path, plot_optimise(result), meta)
        _report(result)
        for path in (out, history, json_path, plot_path):
            if path is not None:
                typer.echo(f"wrote {path}")


def register(app: typer.Typer) -> None:
    """Add ``optimise`` to ``app``."""
    app.command()(optimise)
