"""``tdesign capacity``: the capacity margin over the static workspace."""

from __future__ import annotations

import time
from typing import Annotated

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


def capacity(
    design: DesignArg,
    grid: Annotated[int, typer.Option("--grid", help="Cells per axis (torus grid and plane box) [1].", min=2)] = 400,
    method: Annotated[str, typer.Option("--method", help="auto | closed-form | lp")] = "auto",
    sets: SetOpt = None,
    json_path: JsonOpt = None,
    csv_path: CsvOpt = None,
    plot_path: PlotOpt = None,
    quiet: QuietOpt = False,
) -> None:
    """Capacity margin (largest force at P, any direction, the pose resists) over the static workspace."""
    with cli_errors():
        start = time.perf_counter()
        from tdesign.io import provenance, write_json
        from tdesign.limits import CSV_FILE_BYTES_PER_CELL, bytes_per_cell, check_disk, check_grid
        from tdesign.workspace import _check_method
        from tdesign.wrench.maps import capacity_map, narrow_mask
        from tdesign.wrench.summary import capacity_summary

        out = Outputs([("--json", json_path), ("--csv", csv_path), ("--plot", plot_path)], [design])
        d = resolve_design(design, sets)
        _check_method(method)
        check_grid("--grid", grid, per_cell=bytes_per_cell(capacity=True, csv=csv_path is not None))
        if csv_path is not None:
            check_disk("--csv", csv_path, float(grid) ** 2 * CSV_FILE_BYTES_PER_CELL)
        with spinner(f"capacity {d.name}: {grid} x {grid} grid ({method})", quiet):
            cmap = capacity_map(d, grid, method)
        narrow = narrow_mask(d, cmap.grid)
        data = capacity_summary(cmap, narrow)
        meta = provenance(d, method, grid=grid)
        if csv_path is not None:
            import numpy as np
            import pandas as pd

            from tdesign.geometry import forward
            from tdesign.io import write_csv

            g = cmap.grid
            th, ph = np.meshgrid(g.theta, g.phi, indexing="ij")
            p = forward(d, th, ph)
            frame = pd.DataFrame({
                "theta": th.ravel(), "phi": ph.ravel(), "x": p[..., 0].ravel(), "y": p[..., 1].ravel(),
                "feasible": g.feasible.ravel(), "narrow": narrow.ravel(), "capacity": cmap.joint.ravel(),
            })
            write_csv(csv_path, frame, meta)
        if plot_path is not None:
            from tdesign.io import write_figure
            from tdesign.plots.capacity import plot_capacity

            write_figure(plot_path, plot_capacity(d, cmap, narrow), meta)
        data["seconds"] = time.perf_counter() - start
        if json_path is not None:
            write_json(json_path, {**provenance(d, method), **data})
        out.echo(
            f"{d.name}: grid {grid}x{grid} ({method}), capacity margin over the static workspace: "
            f"median {data['capacity_median']:.4g} N, max {data['capacity_max']:.4g} N; "
            f"narrow region: median {data['capacity_narrow_median']:.4g} N, "
            f"max {data['capacity_narrow_max']:.4g} N (weight {d.weight:.4g} N), "
            f"{data['lp_poses']} poses by Clarabel, {cmap.seconds:.3f} s"
        )


def register(app: typer.Typer) -> None:
    """Add ``capacity`` to ``app``."""
    command(app, capacity, inputs=["design"],
            outputs={"json_path": Kind.FILE, "csv_path": Kind.CSV, "plot_path": Kind.FIGURE})
