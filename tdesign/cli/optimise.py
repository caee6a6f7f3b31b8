"""``tdesign optimise``: the shape that maximises the stiffness modulation range in an envelope."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from tdesign.cli._common import (
    JsonOpt,
    Kind,
    Outputs,
    PlotOpt,
    ResumeOpt,
    cli_errors,
    command,
    read_spec,
    spec_base,
)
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
    if spec.pareto is None:
        return per_run
    return per_run * spec.pareto.runs


def _progress(bar: Reporter, spec: OptimiseSpec) -> Callable[[dict[str, Any]], None]:
    """An optimiser progress callback that draws the evaluations and the best value so far."""
    from tdesign.optimise import INFEASIBLE_OFFSET, OBJECTIVES

    total = _budget(spec)

    def update(event: dict[str, Any]) -> None:
        best = event["best"]
        if best["score"] < INFEASIBLE_OFFSET:
            text = f"{event['stage']}: best {OBJECTIVES[event['objective']]} {best['objective']:.4g}"
        else:
            text = f"{event['stage']}: best infeasible"
        bar.update(event["evaluations"], max(total, event["evaluations"]), text)

    return update


def _slopes(values: dict[str, float | None]) -> str:
    return ", ".join(f"{m} {v:+.3g}" for m, v in values.items() if v is not None)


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
    typer.echo("active set (margin >= 0 holds; * binds):")
    for d in act["details"]:
        mark = "*" if d["binding"] else " "
        typer.echo(f"  {mark} {d['key']:32s} {d['name']:14s} {d['side']:5s} value {d['value']:.6g} "
                   f"limit {d['limit']:.6g} margin {d['margin']:.3g}")
    typer.echo(f"F_max set by {act['f_max_limit'] or '-'}, F_lo set by {act['f_lo_limit'] or '-'}")
    if result.sensitivity_detail:
        typer.echo("sensitivity d ln m / d ln p (per parameter: scheme and relative step that "
                   "switch no limit of the modulation; limits switching within the steps):")
        for name, d in result.sensitivity_detail.items():
            text = "  ".join(f"{m} {'n/a' if v is None else f'{v:+.3g}'}" for m, v in d["value"].items())
            smooth = "" if d["smooth"] else "  not smooth: left and right differ"
            typer.echo(f"  {name:4s} {d['scheme']:8s} {d['step']:<6g} {text}{smooth}")
            for sw in d["switches"]:
                typer.echo(f"       {sw['side']} {100 * sw['step']:g} %: {sw['limit']} {sw['from']} -> "
                           f"{sw['to'] or '-'}" + ("" if sw["slope"] is None else
                                                   f" (beyond: {_slopes(sw['slope'])})"))
    fragile = sorted({f"{name} {sw['side']}: {sw['limit']} {sw['from']} -> {sw['to'] or '-'}"
                      for name, d in result.sensitivity_detail.items() for sw in d["switches"]
                      if sw["step"] <= 1e-4})
    if fragile:
        typer.echo("fragile: a limit of the modulation switches within 1e-4 (relative) of the optimum: "
                   + "; ".join(fragile))
    fo = result.first_order
    if fo is not None:
        held = ", ".join(fo.holding) or "nothing (interior)"
        if fo.converged:
            typer.echo(f"converged: true (first-order residual {fo.residual:.3g} <= 0.05; held by {held})")
        else:
            way = ", ".join(f"{n} {v:+.3g}" for n, v in fo.direction.items() if v != 0.0)
            typer.echo(f"converged: false (first-order residual {fo.residual:.3g} > 0.05: d ln m / d ln p "
                       f"still rises along {way}); this is the best design found, not a maximum")
    elif result.spec.robust is not None and result.sensitivity_detail:
        typer.echo("converged: not checked (the sensitivities measure the nominal metric, not its quantile)")
    if result.pinned_to_bounds:
        pins = ", ".join(f"{p['name']} at {p['key']} = {p['value']:.6g} m" for p in result.pinned_to_bounds)
        typer.echo(f"pinned to bounds: {pins}: the search box, not the physics, stops the optimum there")
    if result.front:
        typer.echo(f"Pareto front: {len(result.front)} non-dominated designs")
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
    front: Annotated[
        Path | None,
        typer.Option("--front", help="Write the Pareto front here (CSV; needs a [pareto] table)."),
    ] = None,
    plot_path: PlotOpt = None,
    json_path: JsonOpt = None,
    seed: Annotated[int | None, typer.Option("--seed", help="Seed (overrides the spec's).")] = None,
    workers: Annotated[
        int | None,
        typer.Option("--workers", help="Processes per generation (default: the spec's, else 2)."),
    ] = None,
    resume: ResumeOpt = False,
    quiet: QuietOpt = False,
) -> None:
    """Search the shape for the largest stiffness modulation range (or another objective).

    Writes the best design, and on request every evaluation, the Pareto front, a figure
    and a JSON summary with the active set, the sensitivities, ``pinned_to_bounds`` and
    ``converged`` (the first-order check). Every evaluation is journalled in OUT.journal
    until the outputs are written: after Ctrl-C, the same command with --resume continues.
    Exit code 3: no design meets the spec; the least-violating one is written.
    """
    with cli_errors():
        import pandas as pd

        from tdesign.errors import InputError
        from tdesign.io import atomic_open, output_lock, provenance, write_csv, write_figure, write_json
        from tdesign.optimise import design_toml, parse_spec

        files = [("--out", out), ("--history", history), ("--front", front), ("--json", json_path),
                 ("--plot", plot_path)]
        Outputs(files, [spec_file], stdout=False)
        spec = parse_spec(read_spec(spec_file), source=str(spec_file))
        Outputs(files, [spec_file, spec.base], stdout=False)
        if seed is not None and seed < 0:
            raise InputError("--seed", f"must be non-negative, got {seed}")
        if workers is not None and workers < 1:
            raise InputError("--workers", f"must be at least 1, got {workers}")
        from tdesign.limits import check_evaluations

        check_evaluations("search.popsize", _budget(spec), "popsize x parameters x (maxiter + 1)")
        if front is not None and spec.pareto is None:
            raise InputError("--front", "the spec has no [pareto] table")
        n_workers = workers or spec.workers or max(1, min(2, os.cpu_count() or 1))
        from tdesign.limits import bytes_per_cell, check_grid

        check_grid("grid", spec.grid, copies=n_workers, per_cell=bytes_per_cell(capacity=spec.wrench is not None))
        base = spec_base(spec.base, spec_file)

        from tdesign.optimise import Problem
        from tdesign.optimise import optimise as run_optimise
        from tdesign.optimise.journal import EvaluationJournal, run_digest
        from tdesign.sweep_run import journal_path

        Problem.from_spec(spec, base)  # an envelope no design fits: refused before any file
        with output_lock(out):
            journal = EvaluationJournal(
                journal_path(out), run_digest(spec.digest(), spec.seed if seed is None else seed,
                                              base.to_dict()), resume)
            try:
                with Reporter("optimise", "evaluations", quiet=quiet) as bar:
                    result = run_optimise(spec, base, workers=n_workers, seed=seed,
                                          progress=_progress(bar, spec), journal=journal)
            except BaseException:
                if not journal.rows:
                    journal.remove()  # nothing evaluated: nothing to resume
                    raise
                journal.close()
                typer.echo(f"{journal.path} keeps {len(journal.rows)} evaluations: run the same "
                           "command with --resume to continue", err=True)
                raise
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
            if front is not None:
                write_csv(front, pd.DataFrame(result.front, columns=list(result.history[0])), meta)
            if json_path is not None:
                write_json(json_path, {**meta, **result.to_dict()})
            if plot_path is not None:
                from tdesign.plots.optimise import plot_optimise

                write_figure(plot_path, plot_optimise(result), meta)
            journal.remove()
        _report(result)
        if journal.reused:
            typer.echo(f"resumed: {journal.reused} evaluations taken from the journal")
        for path in (out, history, front, json_path, plot_path):
            if path is not None:
                typer.echo(f"wrote {path}")
        if not result.best_feasible:
            typer.echo(f"no feasible design found: {out} holds the least-violating design "
                       f"(violation {result.best_violation:.3g}; see the negative margins)", err=True)
            raise typer.Exit(3)


def register(app: typer.Typer) -> None:
    """Add ``optimise`` to ``app``."""
    command(app, optimise, inputs=["spec_file"], stdout=False,
            outputs={"out": Kind.LOCKED, "history": Kind.CSV, "front": Kind.CSV, "json_path": Kind.FILE,
                     "plot_path": Kind.FIGURE})
