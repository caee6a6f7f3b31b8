"""Figures 3a, 3b: static workspace of the fig1a design with its singularity and t_i = 0 curves.

    python pipelines/fig3.py [--grid 1200] [--resolution 720] [--out-dir reports/figures]

Green: the static workspace (closed form, LP at ill-conditioned poses); red: parallel
singularity; dotted blue / cyan / solid blue: zero tension of the central / left / right
cable; the narrow region highlighted and the indeterminate poses (where the regions touch)
marked. Writes fig3a (theta, phi) and fig3b (x, y), each as PNG and PDF.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from tdesign.curves import trace_curves
from tdesign.design import BUILTIN_DESIGNS
from tdesign.io import provenance, write_figure
from tdesign.plots.paper import fig3
from tdesign.workspace import cartesian_workspace, classify_grid, grid_regions


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid", type=int, default=1200, help="workspace cells per axis")
    parser.add_argument("--resolution", type=int, default=720, help="tracing nodes per angle")
    parser.add_argument("--out-dir", type=Path, default=Path("reports/figures"))
    args = parser.parse_args(argv)
    design = BUILTIN_DESIGNS["fig1a"]
    kinds = ("parallel", "t_central_min", "t_left_min", "t_right_min")
    curves = trace_curves(design, args.resolution, kinds=kinds)
    meta = provenance(design, f"tdesign.workspace (grid {args.grid}, auto); "
                      f"tdesign.curves.trace_curves(resolution={args.resolution})")
    grid = classify_grid(design, args.grid)
    regions = grid_regions(design, grid)
    for name, space, ws in (("fig3a", "joint", grid),
                            ("fig3b", "cartesian",
                             cartesian_workspace(design, args.grid, region_grid=regions))):
        fig = fig3(curves, ws, space, regions)
        for ext in ("png", "pdf"):
            write_figure(args.out_dir / f"{name}.{ext}", fig, meta)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
