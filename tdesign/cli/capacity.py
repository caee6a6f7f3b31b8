"""``tdesign capacity``: the capacity margin over the static workspace."""

from __future__ import annotations

import time
from typing import Annotated

import typer

from tdesign.cli._common import CsvOpt, DesignArg, JsonOpt, PlotOpt, SetOpt, cli_errors, resolve_design

__all__ = ["register"]


def capacity(
    design: DesignArg,
    grid: Annotated[int, typer.Option("--grid", help="Cells per axis (torus grid and plane box).", min=2,
                                      max=20000)] = 400,
    method: Annotated[str, typer.Option("--method", help="auto | closed-form | lp")] = "auto",
    sets: SetOpt = None,
    json_path: JsonOpt = None,
    csv_path: CsvOpt = None,
    plot_path: PlotOpt = None,
) -> None:
    """Capacity margin (largest force at P, any direction, the pose resists) over the static workspace."""
    with cli_errors():
        start = time.perf_counter()
        from tdesign.io import provenance, write_json
        from tdesign.workspace import _check_method
        from tdesign.wrench.maps import capacity_map, narrow_mask
        from tdesign.wrench.summary import capacity_summary

        d = resolve_design(design, sets)
        _check_method(method)
        cmap = capacity_map(d, grid, method)
        narrow = narrow_mask(d, cmap.grid)
        data = capacity_summary(cmap, narrow)
        data["seconds"] = time.perf_counter() - start
        typer.echo(
            f"{d.name}: grid {grid}x{grid} ({method}), capacity margin over the static workspace: "
            f"median {data['capacity_median']:.4g} N, max {data['capacity_max']:.4g} N; "
            f"narrow region: median {data['capacity_narrow_median']:.4g} N, "
            f"max {data['capacity_narrow_max']:.4g} N (weight {d.weight:.4g} N), "
            f"{data['lp_poses']} poses by Clarabel, {cmap.seconds:.3f} s"
        )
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
        if json_path is not None:
            data["seconds"] = time.perf_counter() - start
            write_json(json_path, {**provenance(d, method), **data})


def register(app: typer.Typer) -> None:
    """Add ``capacity`` to ``app``."""
    app.command()(capacity)
