"""``tdesign workspace``."""

from __future__ import annotations

import time
from typing import Annotated, Any

import typer

from tdesign.cli._common import (
    AllowEmptyOpt,
    CsvOpt,
    DesignArg,
    ForceDiscOpt,
    JsonOpt,
    Kind,
    Outputs,
    PlotOpt,
    SetOpt,
    WrenchOpt,
    cli_errors,
    command,
    empty_workspace_exit,
    fail,
    resolve_design,
)
from tdesign.cli._progress import QuietOpt, spinner
from tdesign.cli.stack import SamplesOpt, ScramblesOpt, TipCellsOpt, TipGridOpt

__all__ = ["register"]


def workspace(
    design: DesignArg,
    grid: Annotated[
        int | None, typer.Option("--grid", help="Cells per axis of the torus grid [1] (default 400; 64 for a stack).",
                                 min=2)
    ] = None,
    method: Annotated[
        str,
        typer.Option(
            "--method",
            help="auto (closed form, LP at singular poses) | closed-form | lp (an LP per pose, slow).",
        ),
    ] = "auto",
    sets: SetOpt = None,
    json_path: JsonOpt = None,
    csv_path: CsvOpt = None,
    plot_path: PlotOpt = None,
    wrench: WrenchOpt = None,
    force_disc: ForceDiscOpt = None,
    certified: Annotated[bool, typer.Option(
        "--certified", help="Also prove inner and outer bounds of the joint and narrow areas (interval analysis); "
        "for a stack of one or two modules, of the feasible share of its torus."
    )] = False,
    precision: Annotated[float, typer.Option(
        "--precision", help="Target (outer - inner) / inner of the certified joint area (share).", metavar="REL"
    )] = 1e-3,
    tols: Annotated[list[str] | None, typer.Option(
        "--tol", help="Certify for every design with this field within +- HW (repeatable).", metavar="NAME=HW"
    )] = None,
    allow_empty: AllowEmptyOpt = False,
    quiet: QuietOpt = False,
    samples: SamplesOpt = None,
    scrambles: ScramblesOpt = None,
    tip_cells: TipCellsOpt = None,
    tip_grid: TipGridOpt = None,
) -> None:
    """Static workspace on an N x N grid of the torus and in (x, y): areas, components, regions.

    With --wrench or --force-disc the poses that also balance every wrench of the set are
    found (wrench-feasible workspace): the JSON gains wrench_feasible_fraction, the CSV a
    wrench_feasible column, and the plot shows them over the static workspace.

    A stack (a built-in stack or a file of [[module]] tables): the feasible share of the
    2N-torus (a grid count for 1-2 modules, a Sobol estimate with its 95% interval for
    more), the share each module limits, and the tip's workspace in the plane (area, map,
    orientation span per cell, singular cells).
    """
    with cli_errors():
        start = time.perf_counter()
        from tdesign.cli.stack import is_stack_arg, only_for_stacks

        if is_stack_arg(design):
            from tdesign.cli.stack import workspace_stack
            from tdesign.stack import load_stack

            workspace_stack(load_stack(design, sets or ()), design, 64 if grid is None else grid, method, json_path,
                            plot_path,
                            samples, scrambles, tip_cells, tip_grid, quiet, {"--csv": csv_path, "--wrench": wrench,
                            "--force-disc": force_disc, "--tol": tols},
                            precision if certified else None)
            return
        only_for_stacks({"--samples": samples, "--scrambles": scrambles, "--tip-cells": tip_cells,
                         "--tip-grid": tip_grid})
        grid = 400 if grid is None else grid
        from tdesign.io import provenance, write_json
        from tdesign.limits import CSV_FILE_BYTES_PER_CELL, bytes_per_cell, check_disk, check_grid
        from tdesign.workspace import summarize

        out = Outputs([("--json", json_path), ("--csv", csv_path), ("--plot", plot_path)], [design])
        wrench_set = None
        if wrench is not None or force_disc is not None:  # the wrench modules load the conic solver
            from tdesign.wrench.summary import wrench_set_option

            wrench_set = wrench_set_option(wrench, force_disc)
        check_grid("--grid", grid, per_cell=bytes_per_cell(wrench=wrench_set is not None, csv=csv_path is not None))
        if csv_path is not None:
            check_disk("--csv", csv_path, float(grid) ** 2 * CSV_FILE_BYTES_PER_CELL)
        d = resolve_design(design, sets)
        tolerances: dict[str, float] = {}
        if certified:
            from tdesign.certified import check_precision
            from tdesign.certified.robust import param_box, parse_tolerances
            from tdesign.limits import check_precision as precision_limit

            precision_limit("--precision", precision)
            check_precision(precision)
            tolerances = parse_tolerances(tols or ())
            param_box(d, tolerances)
        elif tols:
            raise fail("--tol: needs --certified")
        with spinner(f"workspace {d.name}: {grid} x {grid} grid ({method})", quiet):
            summary = summarize(d, grid, method)
        data = summary.to_dict()
        if data["joint_fraction"] == 0.0 and not allow_empty:
            raise empty_workspace_exit(d, grid)
        loaded = None
        if wrench_set is not None:
            from tdesign.wrench.summary import wrench_workspace

            loaded = wrench_workspace(d, summary, wrench_set, method)
            data.update(loaded.to_dict())
        cert = None
        if certified:
            from tdesign.certified import certified_workspace

            with spinner(f"workspace {d.name}: certifying to {precision:g}", quiet):
                cert = certified_workspace(d, precision, tolerances)
            cdata = cert.to_dict()
            data.update({k: v for k, v in cdata.items() if k != "seconds"})
            data["certified_seconds"] = cdata["seconds"]
        if csv_path is not None:
            import numpy as np
            import pandas as pd

            from tdesign.geometry import forward
            from tdesign.io import write_csv
            from tdesign.workspace import grid_tensions, region_labels

            g = summary.grid
            th, ph = np.meshgrid(g.theta, g.phi, indexing="ij")
            p = forward(d, th, ph)
            t = grid_tensions(d, g)
            frame = pd.DataFrame({
                "theta": th.ravel(), "phi": ph.ravel(), "x": p[..., 0].ravel(),
                "y": p[..., 1].ravel(), "t_central": t[..., 0].ravel(),
                "t_left": t[..., 1].ravel(), "t_right": t[..., 2].ravel(),
                "feasible": g.feasible.ravel(),
                "region": region_labels(summary.regions).ravel(),
                "antagonistic": g.antagonistic.ravel(),
            })
            if loaded is not None:
                frame["wrench_feasible"] = loaded.joint.ravel()
            # the region column: each feasible cell's region on the grid that resolves the bands
            write_csv(csv_path, frame, provenance(d, method, grid=grid, region_grid=data["region_grid"]))
        if plot_path is not None:
            from tdesign.io import write_figure
            from tdesign.plots.workspace import plot_workspace

            if cert is not None:
                from tdesign.plots.certified import plot_certified

                fig = plot_certified(f"{d.name}: certified static workspace", cert.workspace.boxes, summary.grid)
            elif loaded is None:  # the joint panel on the grid that resolves the narrow bands
                fig = plot_workspace(d, summary.region_classification, summary.cartesian, summary.resolved)
            else:
                from tdesign.plots.capacity import plot_wrench_workspace

                fig = plot_wrench_workspace(d, summary.grid, summary.cartesian, loaded.joint, loaded.plane,
                                            loaded.label)
            write_figure(plot_path, fig, provenance(d, method, grid=grid))
        data["seconds"] = time.perf_counter() - start
        if json_path is not None:
            write_json(json_path, {**provenance(d, method), **data})
        region_note = (
            f"regions on the {grid} x {grid} grid itself" if data["region_source"] == "grid"
            else f"regions on a {data['region_grid']} x {data['region_grid']} grid (auto), finer than --grid "
            "to resolve the narrow bands"
        )
        out.echo(
            f"{d.name}: grid {grid}x{grid} ({method}), joint fraction {data['joint_fraction']:.5f} "
            f"(narrow {data['narrow_joint_fraction']:.5f}), {data['n_components']} components "
            f"after the cut at {len(data['indeterminate_poses'])} indeterminate poses, "
            f"Cartesian area {data['cartesian_area_m2']:.4e} m^2 "
            f"(narrow {data['narrow_cartesian_area_m2']:.4e} m^2), "
            f"classified in {data['classify_seconds']:.3f} s"
        )
        out.echo(f"  {region_note}")
        if loaded is not None:
            out.echo(
                f"  wrench-feasible ({loaded.label}): joint fraction {data['wrench_feasible_fraction']:.5f} "
                f"(narrow {data['wrench_narrow_fraction']:.5f}), Cartesian area "
                f"{data['wrench_cartesian_area_m2']:.4e} m^2"
            )
        shown = data["components"][:_SHOWN_COMPONENTS]
        for comp in shown:
            out.echo(_component_line(comp))
        rest = data["components"][len(shown):]
        if rest:
            regions = sorted({c["region"] for c in rest})
            out.echo(
                f"  ... and {len(rest)} smaller components ({', '.join(regions)}), each at most "
                f"{rest[0]['area_rad2']:.4f} rad^2, {sum(c['area_rad2'] for c in rest):.4f} rad^2 together "
                "(all in --json)"
            )
        if cert is not None and "robust_inner_rad2" in data:
            out.echo(
                f"  certified robust (feasible for every build): joint area in "
                f"[{data['robust_inner_rad2']:.6f}, {data['robust_outer_rad2']:.6f}] rad^2 "
                f"(gap {data['robust_relative_gap']:.2e}); some build reaches at most "
                f"{data['union_outer_rad2']:.6f} rad^2; narrow in "
                f"[{data['narrow_robust_inner_rad2']:.6f}, {data['narrow_robust_outer_rad2']:.6f}] rad^2; "
                f"{data['indeterminate']['count']} indeterminate poses"
                f"{' (count proven)' if data['indeterminate']['count_proven'] else ''}; "
                f"{data['boxes']['total']} boxes in {data['certified_seconds']:.2f} s"
            )
        elif cert is not None:
            out.echo(
                f"  certified: joint area in "
                f"[{data['certified_inner_rad2']:.6f}, {data['certified_outer_rad2']:.6f}] rad^2 "
                f"(gap {data['certified_relative_gap']:.2e}), narrow in "
                f"[{data['narrow_certified_inner_rad2']:.6f}, {data['narrow_certified_outer_rad2']:.6f}] rad^2, "
                f"{data['indeterminate']['count']} indeterminate poses"
                f"{' (count proven)' if data['indeterminate']['count_proven'] else ''}, "
                f"{data['boxes']['total']} boxes in {data['certified_seconds']:.2f} s"
            )
            if not data["certified_relative_gap"] <= precision:
                typer.echo(
                    f"certified: stopped short of --precision {precision:g} at a gap of "
                    f"{data['certified_relative_gap']:.3g} (the certifier's subdivision limit); "
                    "the bounds above hold, the target was not met", err=True,
                )
                raise typer.Exit(3)


_SHOWN_COMPONENTS = 8


def _component_line(comp: dict[str, Any]) -> str:
    """One component: area and its theta and phi arcs, on [-pi, pi), a seam crossing said."""
    import math

    def arc(lo: float, hi: float) -> str:
        if hi - lo >= 2.0 * math.pi - 1e-12:
            return "[-pi, pi) all round"
        if hi > math.pi:  # the arc runs across the seam at pi
            return f"[{lo:+.3f}, pi) + [-pi, {hi - 2.0 * math.pi:+.3f}]"
        return f"[{lo:+.3f}, {hi:+.3f}]"

    return (
        f"  component {comp['region']:9s} area {comp['area_rad2']:.4f} rad^2  "
        f"theta {arc(*comp['theta_range'])}  phi {arc(*comp['phi_range'])}"
    )


def register(app: typer.Typer) -> None:
    """Add ``workspace`` to ``app``."""
    command(app, workspace, inputs=["design"],
            outputs={"json_path": Kind.FILE, "csv_path": Kind.CSV, "plot_path": Kind.FIGURE})
