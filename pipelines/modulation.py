"""Figure (beyond the paper): stiffness k_perp(F) at P, drift and end point P(F) of fig5 along F.

    python pipelines/modulation.py [--ratio 2] [--delta 1e-3] [--grid 400]
        [--out-dir reports/figures] [--table reports/tables/modulation_fig5.csv]

Along t_left = F, t_right = F / ratio (the paper's two force sets have ratio 2), the narrow
equilibrium is followed by continuation (tdesign.modulation); the stretch [F_lo, F_max]
where the end point stays within delta of P(F_max) is highlighted.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from tdesign.design import BUILTIN_DESIGNS
from tdesign.io import provenance, write_csv, write_figure
from tdesign.modulation import modulation
from tdesign.plots.paper import modulation_overview
from tdesign.reproduction import PAPER_SECTION5
from tdesign.workspace import cartesian_workspace


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ratio", type=float, default=2.0)
    parser.add_argument("--delta", type=float, default=1e-3, help="drift allowance [m]")
    parser.add_argument("--grid", type=int, default=400, help="cells per axis of the window")
    parser.add_argument("--out-dir", type=Path, default=Path("reports/figures"))
    parser.add_argument("--table", type=Path, default=Path("reports/tables/modulation_fig5.csv"))
    args = parser.parse_args(argv)
    design = BUILTIN_DESIGNS["fig5"]
    result = modulation(design, args.ratio, args.delta)
    paper = [(f[0], v["k2"], v["x"], v["y"]) for f, v in PAPER_SECTION5.items()
             if f[0] / f[1] == args.ratio]
    sel = (result.curve_f >= result.f_lo) & (result.curve_f <= result.f_max)
    cx = float(result.curve_x[sel].mean())
    cy = float(result.curve_y[sel].mean())
    half = 2.5e-3
    window = cartesian_workspace(
        design, args.grid, window=((cx - half, cx + half), (cy - half, cy + half))
    )
    fig = modulation_overview(result, window, paper, k_central=design.k_central)
    meta = provenance(design, f"tdesign.modulation.modulation(ratio={args.ratio:g}, "
                      f"delta={args.delta:g})")
    for ext in ("png", "pdf"):
        write_figure(args.out_dir / f"modulation.{ext}", fig, meta)
    record = {k: v for k, v in result.to_dict().items() if k != "reason"}
    write_csv(args.table, pd.DataFrame([{"design": design.name, **record}]), meta)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
