"""Figure 4: the fig1a static workspace by scanning theta and phi, beside its boundary curves.

    python pipelines/fig4.py [--scan 300] [--resolution 720] [--out-dir reports/figures]

The paper's double check: every pose of a scan x scan grid of the torus is classified
(closed form, LP where ill-conditioned) and the feasible ones are drawn as points in
(x, y); beside them, the traced curves that bound the static workspace.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from tdesign.curves import trace_curves
from tdesign.design import BUILTIN_DESIGNS
from tdesign.geometry import forward
from tdesign.io import provenance, write_figure
from tdesign.plots.paper import fig4
from tdesign.workspace import classify_grid


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scan", type=int, default=300, help="poses per angle of the scan")
    parser.add_argument("--resolution", type=int, default=720, help="tracing nodes per angle")
    parser.add_argument("--out-dir", type=Path, default=Path("reports/figures"))
    args = parser.parse_args(argv)
    design = BUILTIN_DESIGNS["fig1a"]
    grid = classify_grid(design, args.scan)
    i, j = np.nonzero(grid.feasible)
    xy = forward(design, grid.theta[i], grid.phi[j])
    curves = trace_curves(design, args.resolution)
    fig = fig4(design, xy, curves, args.scan)
    meta = provenance(design, f"scan: tdesign.workspace.classify_grid({args.scan}, auto); "
                      f"curves: tdesign.curves.trace_curves(resolution={args.resolution})")
    for ext in ("png", "pdf"):
        write_figure(args.out_dir / f"fig4.{ext}", fig, meta)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
