"""``tdesign sweep`` and ``tdesign evaluate``."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated

import typer

from tdesign.cli._common import (
    AllowEmptyOpt,
    CableMinOpt,
    DesignArg,
    FMinOpt,
    ForceDiscOpt,
    JsonOpt,
    Kind,
    Outputs,
    PlotOpt,
    ResumeOpt,
    SchedulerOpt,
    SetOpt,
    WorkersOpt,
    WrenchOpt,
    check_modulation_options,
    cli_errors,
    command,
    empty_workspace_exit,
    read_spec,
    resolve_design,
)
from tdesign.cli._progress import QuietOpt, Reporter, spinner
from tdesign.cli.stack import SamplesOpt, ScramblesOpt, TipCellsOpt, TipGridOpt

__all__ = ["register"]

MetricsOpt = Annotated[
    str | None,
    typer.Option(
        "--metrics", help="Metric groups, comma separated: workspace, modulation, capacity (a stack: "
        "workspace, modulation, stiffness).",
        metavar="LIST"
    ),
]
StackForcesOpt = Annotated[str | None, typer.Option(
    "--forces", help="A stack's stiffness group: the lateral forces F1L,F1R,F2L,F2R,... [N], base first.",
    metavar="F1L,F1R,...")]


def _metrics(text: str | None) -> tuple[str, ...] | None:
    if text is None:
        return None
    return tuple(m.strip() for m in text.split(",") if m.strip())


def _silence_dask() -> None:
    """Keep Dask's own log lines (reconnect tracebacks) off the terminal: one line says it all."""
    import importlib
    import logging

    try:
        importlib.import_module("distributed")  # it sets up its loggers on import
    except ImportError:
        return  # the runner says the extra is missing
    for name in ("distributed", "tornado", "asyncio"):
        logging.getLogger(name).setLevel(logging.CRITICAL + 1)
    for name in list(logging.root.manager.loggerDict):
        if name.startswith(("distributed.", "tornado.")):
            logging.getLogger(name).setLevel(logging.CRITICAL + 1)


def sweep(
    spec_file: Annotated[
        Path | None, typer.Argument(help="A sweep specification (TOML); optional with --base.")
    ] = None,
    out: Annotated[Path, typer.Option("--out", help="The CSV to write (one row per design).")] = Path(
        "sweep.csv"
    ),
    base: Annotated[
        str | None, typer.Option("--base", help="Base design or stack (name or file); overrides the spec's.")
    ] = None,
    params: Annotated[
        list[str] | None,
        typer.Option(
            "--param",
            help="Swept parameter NAME=MIN:MAX:NUM or NAME=V1,V2,... (repeatable; adds to or "
            "replaces the spec's); for a stack module.K.FIELD (one module) or FIELD (every module).",
            metavar="NAME=VALUES",
        ),
    ] = None,
    grid: Annotated[int | None, typer.Option(
        "--grid", help="Workspace cells per axis [1] (default 300; 64 for a stack).")] = None,
    metrics: MetricsOpt = None,
    samples: Annotated[
        int | None, typer.Option("--samples", help="Latin hypercube of N designs instead of a grid.")
    ] = None,
    seed: Annotated[int | None, typer.Option("--seed", help="Seed of the Latin hypercube.")] = None,
    cable_min: Annotated[
        float | None,
        typer.Option("--cable-min", help="Shortest lateral cable along the modulation branch [m]."),
    ] = None,
    f_min: Annotated[
        float | None,
        typer.Option("--f-min", help="Smallest lateral force F = t_left the actuators control [N]."),
    ] = None,
    k_floor: Annotated[
        float | None,
        typer.Option("--k-floor", help="Service condition: smallest k_perp kept along the "
                     "modulation branch [N/m]; 0 = off (the spec's k_floor otherwise)."),
    ] = None,
    load: Annotated[
        float | None,
        typer.Option("--load", help="Service condition: capacity margin kept along the "
                     "modulation branch [N]; 0 = off (the spec's load otherwise)."),
    ] = None,
    forces: StackForcesOpt = None,
    workers: WorkersOpt = None,
    scheduler: SchedulerOpt = None,
    resume: ResumeOpt = False,
    plot_path: PlotOpt = None,
    quiet: QuietOpt = False,
) -> None:
    """Evaluate a family of designs or stacks (a grid or a Latin hypercube); journaled and resumable.

    A stack as the base (a built-in stack or a file with [[module]] tables) sweeps stacks:
    the columns are those of `tdesign evaluate STACK` (workspace, modulation, stiffness).

    Exit codes: 0 done, 2 bad input (before any work), 3 done but some designs failed
    (their error column says why), 1 stopped by a lost worker or scheduler, 130/143
    interrupted by Ctrl-C / SIGTERM (the journal keeps what finished: --resume).
    """
    from tdesign.sweep_run import journal_path

    journal = journal_path(out)
    resume_hint = "run the same command with --resume to continue"
    with cli_errors():
        from tdesign.errors import InputError, RunAborted, Terminated
        from tdesign.limits import check_grid, metrics_bytes_per_cell
        from tdesign.spec import spec_system
        from tdesign.sweep import SweepSpec, apply_cli_params, parse_spec, plan
        from tdesign.sweep_run import run_sweep, scheduler_address

        Outputs([("--out", out), ("--plot", plot_path)], [spec_file, base], stdout=False)
        if spec_file is not None:
            spec = parse_spec(read_spec(spec_file), source=str(spec_file))
        elif base is None:
            raise InputError("SPEC", "give a sweep specification file or --base with --param")
        else:
            spec = SweepSpec()
        spec = apply_cli_params(
            spec, params or (), base=base, grid=grid, samples=samples, seed=seed,
            metrics=_metrics(metrics), cable_min=cable_min, f_min=f_min, k_floor=k_floor,
            load=load, forces=forces,
        )
        if workers is not None and workers < 1:
            raise InputError("--workers", f"must be at least 1, got {workers}")
        the_plan = plan(spec, spec_system(spec.base, spec_file))  # a stack's sizes are checked here
        if scheduler is not None:
            scheduler_address(scheduler)
            _silence_dask()
        elif not the_plan.is_stack:
            local = min(workers or os.cpu_count() or 1, the_plan.n)
            check_grid("--grid" if grid is not None else "grid", spec.grid, copies=local,
                       per_cell=metrics_bytes_per_cell(spec.metrics, spec.wrench))

        def stopped() -> str:
            if not journal.exists():
                return "no design had finished: nothing to resume"
            from tdesign.sweep_run import read_journal

            saved = len(read_journal(journal).rows)  # the file, not the progress: exact
            return f"{saved} of {the_plan.n} designs are saved in {journal}; {resume_hint}"

        try:
            with Reporter("sweep", "designs", quiet=quiet) as bar:
                outcome = run_sweep(
                    the_plan, out, workers=workers, scheduler=scheduler, resume=resume,
                    progress=bar.update,
                )
        except KeyboardInterrupt as exc:
            word, code = ("terminated", 143) if isinstance(exc, Terminated) else ("interrupted", 130)
            typer.echo(f"{word}: {stopped()}", err=True)
            raise typer.Exit(code) from None
        except RunAborted as exc:
            typer.echo(f"error: {exc}; {stopped()}", err=True)
            raise typer.Exit(1) from None
        if outcome.finished:
            typer.echo(
                f"sweep: {out} is complete and has no journal: nothing to resume "
                "(remove it to run the sweep again)"
            )
            return
        if plot_path is not None:
            import pandas as pd

            from tdesign.io import provenance, write_figure
            from tdesign.plots.sweep import plot_sweep

            frame = pd.read_csv(out)
            fig = plot_sweep(frame, the_plan.columns[: len(spec.params)])
            write_figure(plot_path, fig, provenance(the_plan.base, spec_sha256=the_plan.digest()))
        for warning in outcome.warnings:
            typer.echo(f"warning: {warning}", err=True)
        rate = outcome.computed / outcome.seconds if outcome.seconds > 0 else 0.0
        typer.echo(
            f"sweep: {outcome.designs} designs ({outcome.resumed} from the journal, "
            f"{outcome.errors} failed) in {outcome.seconds:.2f} s, {rate:.1f} designs/s -> {out}"
        )
        if outcome.errors:
            raise typer.Exit(3)


def evaluate(
    design: DesignArg,
    grid: Annotated[int | None, typer.Option(
        "--grid", help="Workspace cells per axis [1] (default 300; 64 for a stack).", min=2)] = None,
    metrics: MetricsOpt = None,
    ratio: Annotated[
        float, typer.Option("--ratio", help="Modulation force ratio t_left / t_right [1].")
    ] = 2.0,
    delta: Annotated[float, typer.Option("--delta", help="Modulation drift allowance [m].")] = 1e-3,
    cable_min: CableMinOpt = 5e-3,
    f_min: FMinOpt = 1.0,
    sets: SetOpt = None,
    json_path: JsonOpt = None,
    wrench: WrenchOpt = None,
    force_disc: ForceDiscOpt = None,
    allow_empty: AllowEmptyOpt = False,
    quiet: QuietOpt = False,
    samples: SamplesOpt = None,
    scrambles: ScramblesOpt = None,
    tip_cells: TipCellsOpt = None,
    tip_grid: TipGridOpt = None,
    forces: StackForcesOpt = None,
) -> None:
    """Figures of merit of one design: workspace, stiffness modulation and loads (the sweep's row).

    --wrench or --force-disc sets the wrench set of wrench_feasible_fraction (capacity group).
    Region figures are taken on a grid that resolves the narrow bands (region_grid), whatever
    --grid is. An empty static workspace is an error (exit code 3) unless --allow-empty is given.
    A stack: the share of its 2N-torus, per module what it limits, its tip workspace
    (workspace group), its modulation at the tip (modulation group) and the tip's stiffness at
    the narrow equilibrium under --forces (stiffness group); a stack sweep's row.
    """
    with cli_errors():
        from tdesign.cli.stack import is_stack_arg, only_for_stacks

        if is_stack_arg(design):
            from tdesign.cli.stack import evaluate_stack
            from tdesign.stack import load_stack

            check_modulation_options(ratio, delta, cable_min, f_min)
            evaluate_stack(load_stack(design, sets or ()), design, 64 if grid is None else grid, json_path, samples,
                           scrambles, quiet, {"--wrench": wrench, "--force-disc": force_disc},
                           metrics=_metrics(metrics), tip_cells=tip_cells, tip_grid=tip_grid,
                           modulation={"ratio": ratio, "delta": delta, "cable_min": cable_min, "f_min": f_min},
                           forces=forces)
            return
        only_for_stacks({"--samples": samples, "--scrambles": scrambles, "--tip-cells": tip_cells,
                         "--tip-grid": tip_grid, "--forces": forces})
        grid = 300 if grid is None else grid
        from tdesign.io import provenance, write_json
        from tdesign.limits import check_grid, metrics_bytes_per_cell
        from tdesign.metrics import METRIC_GROUPS, check_metrics
        from tdesign.metrics import evaluate as evaluate_design
        from tdesign.wrench.summary import wrench_set_option

        out = Outputs([("--json", json_path)], [design])
        groups = check_metrics(_metrics(metrics) or tuple(METRIC_GROUPS))
        check_modulation_options(ratio, delta, cable_min, f_min)
        wrench_set = wrench_set_option(wrench, force_disc)
        check_grid("--grid", grid, per_cell=metrics_bytes_per_cell(groups, wrench_set))
        d = resolve_design(design, sets)
        with spinner(f"evaluate {d.name} (grid {grid})", quiet):
            record = evaluate_design(d, grid=grid, metrics=groups, ratio=ratio, delta=delta,
                                     cable_min=cable_min, f_min=f_min, wrench=wrench_set)
        if record.get("joint_fraction") == 0.0 and not allow_empty:
            raise empty_workspace_exit(d, grid)
        if json_path is not None:
            meta = provenance(d, "auto", grid=grid, metrics=list(groups), ratio=ratio, delta=delta,
                              cable_min=cable_min, f_min=f_min,
                              wrench_set=None if wrench_set is None else wrench_set.label())
            write_json(json_path, {**meta, **record})
        for key, value in record.items():
            out.echo(f"{key:28s} {value:.10g}" if isinstance(value, float) else f"{key:28s} {value}")


def register(app: typer.Typer) -> None:
    """Add ``sweep`` and ``evaluate`` to ``app``."""
    command(app, sweep, inputs=["spec_file", "base"],
            outputs={"out": Kind.JOURNALED, "plot_path": Kind.FIGURE}, stdout=False)
    command(app, evaluate, inputs=["design"], outputs={"json_path": Kind.FILE})
