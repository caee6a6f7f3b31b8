"""``tdesign sweep`` and ``tdesign evaluate``."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Annotated, TextIO

import typer

from tdesign.cli._common import (
    CableMinOpt,
    DesignArg,
    FMinOpt,
    ForceDiscOpt,
    JsonOpt,
    PlotOpt,
    SetOpt,
    WrenchOpt,
    check_modulation_options,
    cli_errors,
    read_spec,
    resolve_design,
    spec_base,
)

__all__ = ["Progress", "register"]

MetricsOpt = Annotated[
    str | None,
    typer.Option(
        "--metrics", help="Metric groups, comma separated: workspace, modulation, capacity.",
        metavar="LIST"
    ),
]


def _metrics(text: str | None) -> tuple[str, ...] | None:
    if text is None:
        return None
    return tuple(m.strip() for m in text.split(",") if m.strip())


class Progress:
    """A one-line progress bar with rate and ETA on a stream (stderr).

    On a terminal the line is redrawn with ``\\r`` at most ten times a second; on
    anything else only the final line is written. The rate counts designs computed in
    this run, so resumed rows do not inflate it.
    """

    def __init__(self, stream: TextIO | None = None, quiet: bool = False, width: int = 28) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.quiet = quiet
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.width = width
        self._start = time.perf_counter()
        self._first: int | None = None
        self._last_draw = 0.0
        self._line = ""

    def __call__(self, done: int, total: int) -> None:
        if self._first is None:
            self._first = done
            self._start = time.perf_counter()
        now = time.perf_counter()
        if self.quiet or not self.tty:
            return
        if done < total and now - self._last_draw < 0.1:
            return
        self._last_draw = now
        self._line = self._render(done, total, now)
        self.stream.write("\r" + self._line)
        self.stream.flush()

    def _render(self, done: int, total: int, now: float) -> str:
        elapsed = max(now - self._start, 1e-9)
        new = done - (self._first or 0)
        rate = new / elapsed
        frac = done / total if total else 1.0
        filled = round(frac * self.width)
        eta = (total - done) / rate if rate > 0 else float("inf")
        eta_text = "--:--" if eta == float("inf") else _clock(eta)
        bar = "#" * filled + "." * (self.width - filled)
        return (
            f"[{bar}] {done}/{total} {100 * frac:3.0f}%  {rate:7.1f} designs/s  "
            f"elapsed {_clock(elapsed)}  ETA {eta_text}"
        )

    def finish(self, done: int, total: int) -> None:
        """End the bar with a newline (terminal) or write the one final line (otherwise)."""
        if self.quiet:
            return
        line = self._render(done, total, time.perf_counter())
        if self.tty:
            self.stream.write("\r" + line + "\n")
        else:
            self.stream.write(line + "\n")
        self.stream.flush()


def _clock(seconds: float) -> str:
    s = round(seconds)
    h, rest = divmod(s, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m:02d}:{s:02d}"


def sweep(
    spec_file: Annotated[
        Path | None, typer.Argument(help="A sweep specification (TOML); optional with --base.")
    ] = None,
    out: Annotated[Path, typer.Option("--out", help="The CSV to write (one row per design).")] = Path(
        "sweep.csv"
    ),
    base: Annotated[
        str | None, typer.Option("--base", help="Base design (name or file); overrides the spec's.")
    ] = None,
    params: Annotated[
        list[str] | None,
        typer.Option(
            "--param",
            help="Swept parameter NAME=MIN:MAX:NUM or NAME=V1,V2,... (repeatable; adds to or "
            "replaces the spec's).",
            metavar="NAME=VALUES",
        ),
    ] = None,
    grid: Annotated[int | None, typer.Option("--grid", help="Workspace cells per axis.")] = None,
    metrics: MetricsOpt = None,
    samples: Annotated[
        int | None, typer.Option("--samples", help="Latin hypercube of N designs instead of a grid.")
    ] = None,
    seed: Annotated[int | None, typer.Option("--seed", help="Seed of the Latin hypercube.")] = None,
    cable_min: Annotated[
        float | None,
        typer.Option("--cable-min", help="Shortest lateral cable along the modulation branch (m)."),
    ] = None,
    f_min: Annotated[
        float | None,
        typer.Option("--f-min", help="Smallest lateral force F = t_left the actuators control (N)."),
    ] = None,
    workers: Annotated[
        int | None, typer.Option("--workers", help="Local processes (default all cores; 1 = here).")
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option("--scheduler", help="Run on a Dask distributed scheduler at this address."),
    ] = None,
    resume: Annotated[
        bool, typer.Option("--resume", help="Continue the unfinished sweep in OUT.journal.")
    ] = False,
    plot_path: PlotOpt = None,
    quiet: Annotated[bool, typer.Option("--quiet", help="No progress bar.")] = False,
) -> None:
    """Evaluate a family of designs (a grid or a Latin hypercube); journaled and resumable."""
    from tdesign.sweep_run import journal_path

    journal = journal_path(out)
    with cli_errors():
        from tdesign.sweep import SweepSpec, apply_cli_params, parse_spec, plan
        from tdesign.sweep_run import run_sweep

        if spec_file is not None:
            spec = parse_spec(read_spec(spec_file), source=str(spec_file))
        elif base is None:
            from tdesign.errors import InputError

            raise InputError("SPEC", "give a sweep specification file or --base with --param")
        else:
            spec = SweepSpec()
        spec = apply_cli_params(
            spec, params or (), base=base, grid=grid, samples=samples, seed=seed,
            metrics=_metrics(metrics), cable_min=cable_min, f_min=f_min,
        )
        the_plan = plan(spec, spec_base(spec.base, spec_file))
        bar = Progress(quiet=quiet)
        done = 0

        def progress(n_done: int, total: int) -> None:
            nonlocal done
            done = n_done
            bar(n_done, total)

        try:
            outcome = run_sweep(
                the_plan, out, workers=workers, scheduler=scheduler, resume=resume,
                progress=progress,
            )
        except KeyboardInterrupt:
            if bar.tty and not quiet:
                sys.stderr.write("\n")
            typer.echo(
                f"interrupted: {done} of {the_plan.n} designs are saved in {journal}; "
                "run the same command with --resume to continue",
                err=True,
            )
            raise typer.Exit(130) from None
        bar.finish(the_plan.n, the_plan.n)
        rate = outcome.computed / outcome.seconds if outcome.seconds > 0 else 0.0
        typer.echo(
            f"sweep: {outcome.designs} designs ({outcome.resumed} from the journal, "
            f"{outcome.errors} failed) in {outcome.seconds:.2f} s, {rate:.1f} designs/s -> {out}"
        )
        if plot_path is not None:
            import pandas as pd

            from tdesign.io import provenance, write_figure
            from tdesign.plots.sweep import plot_sweep

            frame = pd.read_csv(out, comment="#")
            fig = plot_sweep(frame, the_plan.columns[: len(spec.params)])
            write_figure(plot_path, fig, provenance(the_plan.base, spec_sha256=the_plan.digest()))


def evaluate(
    design: DesignArg,
    grid: Annotated[int, typer.Option("--grid", help="Workspace cells per axis.", min=2)] = 300,
    metrics: MetricsOpt = None,
    ratio: Annotated[float, typer.Option("--ratio", help="Modulation force ratio t_left/t_right.")] = 2.0,
    delta: Annotated[float, typer.Option("--delta", help="Modulation drift allowance [m].")] = 1e-3,
    cable_min: CableMinOpt = 5e-3,
    f_min: FMinOpt = 1.0,
    sets: SetOpt = None,
    json_path: JsonOpt = None,
    wrench: WrenchOpt = None,
    force_disc: ForceDiscOpt = None,
) -> None:
    """Figures of merit of one design: workspace, stiffness modulation and loads (the sweep's row).

    --wrench or --force-disc sets the wrench set of wrench_feasible_fraction (capacity group).
    """
    with cli_errors():
        from tdesign.io import provenance, write_json
        from tdesign.metrics import METRIC_GROUPS, check_metrics
        from tdesign.metrics import evaluate as evaluate_design
        from tdesign.wrench.summary import wrench_set_option

        groups = check_metrics(_metrics(metrics) or tuple(METRIC_GROUPS))
        check_modulation_options(ratio, delta, cable_min, f_min)
        wrench_set = wrench_set_option(wrench, force_disc)
        d = resolve_design(design, sets)
        record = evaluate_design(d, grid=grid, metrics=groups, ratio=ratio, delta=delta,
                                 cable_min=cable_min, f_min=f_min, wrench=wrench_set)
        for key, value in record.items():
            typer.echo(f"{key:28s} {value:.10g}" if isinstance(value, float) else f"{key:28s} {value}")
        if json_path is not None:
            meta = provenance(d, "auto", grid=grid, metrics=list(groups), ratio=ratio, delta=delta,
                              cable_min=cable_min, f_min=f_min,
                              wrench_set=None if wrench_set is None else wrench_set.label())
            write_json(json_path, {**meta, **record})


def register(app: typer.Typer) -> None:
    """Add ``sweep`` and ``evaluate`` to ``app``."""
    app.command()(sweep)
    app.command()(evaluate)
