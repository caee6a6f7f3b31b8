"""``tdesign robustness``: a design's metrics under manufacturing tolerances."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from tdesign.cli._common import (
    DesignArg,
    JsonOpt,
    Kind,
    PlotOpt,
    ResumeOpt,
    SchedulerOpt,
    SetOpt,
    WorkersOpt,
    cli_errors,
    command,
    read_spec,
    resolve_design,
)
from tdesign.cli._progress import Reporter
from tdesign.cli.sweep import MetricsOpt, _metrics

if TYPE_CHECKING:
    from tdesign.design import Design
    from tdesign.tolerance import Tolerance

__all__ = ["check_tolerance_range", "register"]

#: Uniform tolerances checked corner by corner (2**N designs) up to this many fields.
MAX_CORNER_FIELDS = 14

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


def check_tolerance_range(nominal: Design, tolerances: Sequence[Tolerance]) -> None:
    """Refuse uniform tolerances whose box leaves the valid designs, as ``--certified --tol`` does.

    Every corner of the box ``nominal +- halfwidth`` (all uniform fields at once) must be a
    valid design, so that a sample fails only in its metrics, never because the tolerance
    itself asks for a length below 0 or ``t_min > t_max``. A normal tolerance has tails
    past any bound: its invalid samples are failed rows, counted as losses.
    """
    import itertools

    from tdesign.design import DesignError
    from tdesign.errors import InputError

    box = [t for t in tolerances if t.sigma is None and t.halfwidth > 0.0]
    if not box or len(box) > MAX_CORNER_FIELDS:
        return
    for signs in itertools.product((-1.0, 1.0), repeat=len(box)):
        changes = {t.name: float(getattr(nominal, t.name)) + s * t.halfwidth for t, s in zip(box, signs, strict=True)}
        try:
            nominal.replace(**changes)
        except DesignError as exc:
            tol = next((t for t in box if t.name == exc.field), box[0])
            raise InputError(
                f"--tol {tol.name}",
                f"the tolerance range +- {tol.halfwidth:g} about {getattr(nominal, tol.name):g} leaves the "
                f"valid designs ({exc}); narrow it",
            ) from None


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
        from tdesign.errors import InputError, Terminated
        from tdesign.limits import check_grid, check_samples, metrics_bytes_per_cell
        from tdesign.robustness import RobustnessSpec, apply_cli, parse_spec, robustness_plan
        from tdesign.sweep_run import journal_path, run_sweep

        if plot_path is not None and plot_path.suffix.lower() not in (".png", ".pdf"):
            raise InputError("--plot", f"must end in .png or .pdf, got {plot_path.name!r}")
        spec = (parse_spec(read_spec(spec_file), source=str(spec_file))
                if spec_file is not None else RobustnessSpec())
        spec = apply_cli(spec, tol or (), samples=samples, seed=seed, grid=grid,
                         metrics=_metrics(metrics), keep=keep)
        check_samples("--samples" if samples is not None else "samples", spec.samples)
        if workers is not None and workers < 1:
            raise InputError("--workers", f"must be at least 1, got {workers}")
        nominal = resolve_design(design, sets)
        check_tolerance_range(nominal, spec.tolerances)
        local = 1 if scheduler is not None else min(workers or os.cpu_count() or 1, spec.samples)
        check_grid("--grid" if grid is not None else "grid", spec.grid, copies=local,
                   per_cell=metrics_bytes_per_cell(spec.metrics))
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
        except KeyboardInterrupt as exc:
            word, code = ("terminated", 143) if isinstance(exc, Terminated) else ("interrupted", 130)
            if journal.exists():
                saved = (f"{done} of {the_plan.n} samples are saved in {journal}; "
                         "run the same command with --resume to continue")
            else:
                saved = "no sample had finished: nothing to resume"
            typer.echo(f"{word}: {saved}", err=True)
            raise typer.Exit(code) from None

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
    command(app, robustness, inputs=["design", "spec_file"],
            outputs={"out": Kind.JOURNALED, "json_path": Kind.FILE, "plot_path": Kind.FIGURE}, stdout=False)
