"""Figures 2a, 2b: parallel (red) and serial (black) singularities of the fig1a design.

    python pipelines/fig2.py [--resolution 720] [--out-dir reports/figures]

Writes fig2a (theta, phi) and fig2b (x, y), each as PNG and PDF.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from tdesign.curves import trace_curves
from tdesign.design import BUILTIN_DESIGNS
from tdesign.io import provenance, write_figure
from tdesign.plots.paper import fig2


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolution", type=int, default=720, help="tracing nodes per angle")
    parser.add_argument("--out-dir", type=Path, default=Path("reports/figures"))
    args = parser.parse_args(argv)
    design = BUILTIN_DESIGNS["fig1a"]
    curves = trace_curves(design, args.resolution, kinds=("parallel", "serial"))
    meta = provenance(design, f"tdesign.curves.trace_curves(resolution={args.resolution})")
    for name, space in (("fig2a", "joint"), ("fig2b", "cartesian")):
        fig = fig2(curves, space)
        for ext in ("png", "pdf"):
            write_figure(args.out_dir / f"{name}.{ext}", fig, meta)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
