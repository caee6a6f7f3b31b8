"""Figure 5: static workspace of the congruent fig5 design in (x, y), the §5 poses marked.

    python pipelines/fig5.py [--grid 1200] [--resolution 720] [--out-dir reports/figures]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from tdesign.curves import trace_curves
from tdesign.design import BUILTIN_DESIGNS
from tdesign.geometry import forward
from tdesign.io import provenance, write_figure
from tdesign.plots.paper import fig5
from tdesign.reproduction import section5_equilibria
from tdesign.workspace import cartesian_workspace, design_regions


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid", type=int, default=1200, help="workspace cells per axis")
    parser.add_argument("--resolution", type=int, default=720, help="tracing nodes per angle")
    parser.add_argument("--out-dir", type=Path, default=Path("reports/figures"))
    args = parser.parse_args(argv)
    design = BUILTIN_DESIGNS["fig5"]
    _grid, regions = design_regions(design, args.grid)
    cart = cartesian_workspace(design, args.grid, region_grid=regions)
    curves = trace_curves(design, args.resolution,
                          kinds=("parallel", "serial", "t_central_min", "t_left_min",
                                 "t_right_min"))
    eqs = section5_equilibria(design)
    poses = [(f"({f[0]:g} N, {f[1]:g} N): x = {e.x:.5f}, y = {e.y:.5f} m", e.x, e.y)
             for f, e in eqs.items()]
    rigid = [tuple(forward(design, e.theta, e.phi)) for e in eqs.values()]
    cx = sum(p[1] for p in poses) / len(poses)
    cy = sum(p[2] for p in poses) / len(poses)
    half = 1.2e-3
    zoom = cartesian_workspace(design, 400, window=((cx - half, cx + half), (cy - half, cy + half)),
                               region_grid=regions)
    fig = fig5(design, cart, curves, poses, zoom, rigid, regions.poses)
    meta = provenance(design, f"tdesign.workspace.cartesian_workspace({args.grid}); "
                      "poses: tdesign.kinetostatics.equilibria (elastic)")
    for ext in ("png", "pdf"):
        write_figure(args.out_dir / f"fig5.{ext}", fig, meta)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
