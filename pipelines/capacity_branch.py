"""Figure and table (beyond the paper): capacity margin against k_perp along fig5's modulation branch.

    python pipelines/capacity_branch.py [--ratio 2] [--delta 1e-3] [--levels 80]
        [--out-dir reports/figures] [--table reports/tables/capacity_branch_fig5.csv]

At each force level F from F_lo to F_max (tdesign.modulation) the narrow equilibrium's
stiffness felt at P and its capacity margin: the largest external force at P, in any
direction, the platform at that equilibrium resists with tensions within bounds
(tdesign.wrench.branch).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from tdesign.design import BUILTIN_DESIGNS
from tdesign.io import provenance, write_csv, write_figure
from tdesign.plots.capacity import plot_branch_capacity
from tdesign.wrench.branch import capacity_along_branch


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ratio", type=float, default=2.0)
    parser.add_argument("--delta", type=float, default=1e-3, help="drift allowance [m]")
    parser.add_argument("--levels", type=int, default=80, help="force levels from F_lo to F_max")
    parser.add_argument("--out-dir", type=Path, default=Path("reports/figures"))
    parser.add_argument("--table", type=Path, default=Path("reports/tables/capacity_branch_fig5.csv"))
    args = parser.parse_args(argv)
    design = BUILTIN_DESIGNS["fig5"]
    branch = capacity_along_branch(design, args.ratio, args.delta, args.levels)
    if branch is None:
        raise SystemExit("fig5 has no modulation branch at these settings")
    meta = provenance(design, f"tdesign.wrench.branch.capacity_along_branch(ratio={args.ratio:g}, "
                      f"delta={args.delta:g}, levels={args.levels})")
    fig = plot_branch_capacity(design, branch)
    for ext in ("png", "pdf"):
        write_figure(args.out_dir / f"capacity_branch.{ext}", fig, meta)
    write_csv(args.table, pd.DataFrame(branch.to_dict()), meta)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
