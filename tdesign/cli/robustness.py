"""``tdesign robustness``: a design's metrics under manufacturing tolerances."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from tdesign.cli._common import (
    DesignArg,
    JsonOpt,
    PlotOpt,
    ResumeOpt,
    SchedulerOpt,
    SetOpt,
    WorkersOpt,
    cli_errors,
    read_spec,
    resolve_design,
)
from tdesign.cli._progress import Reporter
from tdesign.cli.sweep import MetricsOpt, _metrics

__all__ = ["register"]

TolOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--tol",
        help="Tolerance of a design field: NAME=HALFWIDTH (uniform in nominal +- HALFWIDTH) or "
        "NAME=sigma:SIGMA (normal), in the field's unit (repeatable; adds to or replaces the "
        "spec's).",
        metavar="NAME=WIDTH",
    ),
]


def _summary_lines(summary: dict[str, Any]) -> list[str]:
    lines = [f"samples {summary['samples']} ({summary['failed']} failed)"]
    probs = summary["probabilities"]
    labels = {"narrow_region": "P(narrow region exists)", "modulation_ok": "P(modulation ok)",
              "keep": f"P(M > {summary['keep']:g} x nominal)"}
    for key, label in labels.items():
        if probs[key] is not None:
            lines.append(f"{label:28s} {probs[key]:.4f}")
    for key in ("narrow_joint_fraction", "modulation_range"):
        s = summary["statistics"].get(key)
        if s is None or s["p50"] is None:
            continue
        lines.append(
            f"{key:28s} nominal {s['nominal']:.6g}  p5 {s['p5']:.6g}  p50 {s['p50']:.6g}  "
            f"p95 {s['p95']:.6g}  most influential: {s['most_influential'] or '-'}"
        )
    return lines


def robustness(
    design: DesignArg,
    tol: TolOpt = None,
    spec_file: Annotated[
        Path | None, typer.Option("--spec", help="A study specification (TOML) with a [tolerance] table.")
    ] = None,
    samples: Annotated[int | None, typer.Option("--samples", help="Sobol samples (default 128).")] = None,
    seed: Annotated[int | None, typer.Option("--seed", help="Seed of the scrambled Sobol sequence.")] = None,
    grid: Annotated[int | None, typer.Option("--grid", help="Workspace cells per axis (default 300).")] = None,
    metrics: MetricsOpt = None,
    keep: Annotated[
        float | None,
        typer.Option("--keep", help="A sample keeps M when M > KEEP x nominal M (default 0.5)."),
    ] = None,
    workers: WorkersOpt = None,
    scheduler: SchedulerOpt = None,
    resume: ResumeOpt = False,
    out: Annotated[Path, typer.Option("--out", help="The CSV to write (one row per sample).")] = Path(
        "robustness.csv"
    ),
    json_path: JsonOpt = None,
    plot_path: PlotOpt = None,
    sets: SetOpt = None,
    quiet: Annotated[bool, typer.Option("--quiet", help="No progress bar.")] = False,
) -> None:
    """Propagate manufacturing tolerances through the metrics of a design (a Sobol sample,
    run as a journaled, resumable sweep): distributions, survival probabilities, sensitivities."""
    with cli_errors():
        from tdesign.errors import InputError
        from tdesign.robustness import RobustnessSpec, apply_cli, parse_spec, robustness_plan
        from tdesign.sweep_run import journal_path, run_sweep

        if plot_path is not None and plot_path.suffix.lower() not in (".png", ".pdf"):
            raise InputError("--plot", f"must end in .png or .pdf, got {plot_path.name!r}")
        spec = (parse_spec(read_spec(spec_file), source=str(spec_file))
                if spec_file is not None else RobustnessSpec())
        spec = apply_cli(spec, tol or (), samples=samples, seed=seed, grid=grid,
                         metrics=_metrics(metrics), keep=keep)
        nominal = resolve_design(design, sets)
        the_plan = robustness_plan(spec, nominal)
        journal = journal_path(out)
        done = 0

        try:
            with Reporter("robustness", "samples", quiet=quiet) as bar:

                def progress(n_done: int, total: int) -> None:
                    nonlocal done
                    done = n_done
                    bar.update(n_done, total)

                outcome = run_sweep(the_plan, out, workers=workers, scheduler=scheduler,
                                    resume=resume, progress=progress)
        except KeyboardInterrupt:
            typer.echo(f"interrupted: {done} of {the_plan.n} samples are saved in {journal}; "
                       "run the same command with --resume to continue", err=True)
            raise typer.Exit(130) from None

        import pandas as pd

        from tdesign.io import provenance, write_figure, write_json
        from tdesign.metrics import evaluate
        from tdesign.robustness import summarize_study

        record = evaluate(nominal, grid=spec.grid, metrics=spec.metrics, ratio=spec.ratio,
                          delta=spec.delta, cable_min=spec.cable_min, f_min=spec.f_min,
                          k_floor=spec.k_floor, load=spec.load)
        frame = pd.read_csv(out, keep_default_na=False)
        summary = summarize_study(spec, record, {c: frame[c].tolist() for c in frame.columns})
        meta = provenance(
            nominal, "auto", tolerance={t.name: t.to_dict() for t in spec.tolerances},
            samples=spec.samples, seed=spec.seed, sampler="scrambled Sobol", grid=spec.grid,
            metrics=list(spec.metrics), ratio=spec.ratio, delta=spec.delta,
            cable_min=spec.cable_min, f_min=spec.f_min, spec_sha256=the_plan.digest(),
        )
        if json_path is not None:
            write_json(json_path, {**meta, "nominal_record": record, **summary})
        if plot_path is not None:
            from tdesign.plots.robustness import plot_robustness

            fig = plot_robustness(frame, summary, the_plan.columns)
            write_figure(plot_path, fig, meta)
        for line in _summary_lines(summary):
            typer.echo(line)
        typer.echo(
            f"robustness: {outcome.designs} samples ({outcome.resumed} from the journal, "
            f"{outcome.errors} failed) in {outcome.seconds:.2f} s -> {out}"
        )


def register(app: typer.Typer) -> None:
    """Add ``robustness`` to ``app``."""
    app.command()(robustness)
