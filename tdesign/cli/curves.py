"""``tdesign curves`` and ``tdesign polynomial``: singularity and tension-boundary curves."""

from __future__ import annotations

from typing import Annotated, Any

import typer

from tdesign.cli._common import (
    CsvOpt,
    DesignArg,
    JsonOpt,
    Kind,
    Outputs,
    PlotOpt,
    SetOpt,
    cli_errors,
    command,
    resolve_design,
)
from tdesign.cli._progress import QuietOpt, spinner

__all__ = ["register"]

_SPACES = ("joint", "cartesian")


def curves(
    design: DesignArg,
    space: Annotated[
        str, typer.Option("--space", help="Plot axes: joint (theta, phi) or cartesian (x, y).")
    ] = "joint",
    resolution: Annotated[
        int, typer.Option("--resolution", help="Grid nodes per angle for the tracing [1].", min=16)
    ] = 720,
    sets: SetOpt = None,
    csv_path: CsvOpt = None,
    plot_path: PlotOpt = None,
    quiet: QuietOpt = False,
) -> None:
    """Trace the parallel and serial singularities and the six tension boundaries.

    The CSV has one row per point: kind, curve (polyline id), bounds_workspace, point,
    theta, phi [rad], x, y [m].
    """
    with cli_errors():
        from tdesign.errors import InputError
        from tdesign.limits import check_resolution

        out = Outputs([("--csv", csv_path), ("--plot", plot_path)], [design])
        if space not in _SPACES:
            raise InputError("--space", f"must be one of {', '.join(_SPACES)}, got {space!r}")
        check_resolution("--resolution", resolution)
        from tdesign.curves import KINDS, trace_curves

        d = resolve_design(design, sets)
        with spinner(f"curves {d.name}: tracing on {resolution} x {resolution}", quiet):
            result = trace_curves(d, resolution)
        wrote: list[str] = []
        if csv_path is not None or plot_path is not None:
            from tdesign.io import provenance

            meta = provenance(d, "contourpy marching squares + Newton", resolution=resolution)
            if csv_path is not None:
                from tdesign.io import write_csv

                write_csv(csv_path, result.to_frame(), meta)
                wrote.append(f"wrote {csv_path}")
            if plot_path is not None:
                from tdesign.io import write_figure
                from tdesign.plots.curves import plot_curves
                from tdesign.workspace import cartesian_workspace, classify_grid

                n_fill = 360
                if space == "joint":
                    grid = classify_grid(d, n_fill, "auto")
                    fill = (grid.theta, grid.phi, grid.feasible)
                else:
                    cart = cartesian_workspace(d, n_fill, "auto")
                    fill = (cart.x, cart.y, cart.feasible)
                how = "auto: closed form, LP at singular poses"
                fig = plot_curves(result, space, fill, workspace_label="static workspace")
                write_figure(plot_path, fig, {**meta, "space": space, "workspace_fill": how})
                wrote.append(f"wrote {plot_path}")
        out.echo(
            f"design {d.name}: {len(result.polylines)} polylines traced in "
            f"{result.seconds:.2f} s (grid {resolution} x {resolution})"
        )
        for kind in KINDS:
            pieces = result.by_kind(kind)
            bounding = sum(p.bounds_workspace for p in pieces)
            points = sum(len(p) for p in pieces)
            out.echo(
                f"  {kind:<14} {len(pieces):3d} pieces, {points:6d} points, {bounding:3d} bounding"
            )
        for line in wrote:
            out.echo(line)


def polynomial(
    design: DesignArg,
    curve: Annotated[
        str,
        typer.Option(
            "--curve",
            help="parallel, or t_<central|left|right>_<min|max> (tension at a bound).",
        ),
    ] = "parallel",
    sets: SetOpt = None,
    json_path: JsonOpt = None,
    quiet: QuietOpt = False,
) -> None:
    """Exact implicit polynomial in (x, y) of a curve, by half-angle elimination, factored."""
    with cli_errors():
        from tdesign.algebra import CURVE_KINDS, implicit_polynomial
        from tdesign.errors import InputError

        out = Outputs([("--json", json_path)], [design])
        if curve not in CURVE_KINDS:
            raise InputError("--curve", f"must be one of {', '.join(CURVE_KINDS)}, got {curve!r}")
        d = resolve_design(design, sets)
        with spinner(f"polynomial {d.name}: eliminating the angles ({curve})", quiet):
            result = implicit_polynomial(d, curve)
        if json_path is not None:
            from tdesign.io import provenance, write_json

            data: dict[str, Any] = {
                **result.to_dict(),
                **provenance(d, "half-angle resultant (sympy), exact rationals"),
            }
            write_json(json_path, data)
        out.echo(
            f"design {d.name}, curve {curve}: {len(result.factors)} factor(s), total degree "
            f"{result.degree}, elimination {result.seconds:.2f} s"
            + (" (a cable length was squared away)" if result.squared else "")
        )
        for f in result.factors:
            out.echo(
                f"  degree {f.degree}, multiplicity {f.multiplicity}, {len(f.poly.terms())} terms"
            )
        if json_path is not None:
            out.echo(f"wrote {json_path}")


def register(app: typer.Typer) -> None:
    """Add the commands of this module to ``app``."""
    command(app, curves, inputs=["design"], outputs={"csv_path": Kind.CSV, "plot_path": Kind.FIGURE})
    command(app, polynomial, inputs=["design"], outputs={"json_path": Kind.FILE})
