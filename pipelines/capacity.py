"""Figures and table (beyond the paper): capacity-margin maps of fig1a and fig5.

    python pipelines/capacity.py [--grid 1200] [--out-dir reports/figures]
        [--table reports/tables/capacity.csv]

The capacity margin of a pose is the largest force at P, in any direction, that bounded
tensions balance besides the weight (tdesign.wrench). Each design gets a figure
capacity_<design>.png/.pdf (joint space and plane, narrow region outlined) and a row of
the table: median and maximum over the static workspace and over the narrow region [N].
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from tdesign.design import BUILTIN_DESIGNS
from tdesign.io import provenance, write_csv, write_figure
from tdesign.plots.capacity import plot_capacity
from tdesign.wrench.maps import capacity_map, narrow_mask
from tdesign.wrench.summary import capacity_summary

DESIGNS = ("fig1a", "fig5")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid", type=int, default=1200, help="cells per axis (torus and plane)")
    parser.add_argument("--out-dir", type=Path, default=Path("reports/figures"))
    parser.add_argument("--table", type=Path, default=Path("reports/tables/capacity.csv"))
    args = parser.parse_args(argv)
    rows = []
    method = f"tdesign.wrench.maps.capacity_map({args.grid})"
    for name in DESIGNS:
        design = BUILTIN_DESIGNS[name]
        cmap = capacity_map(design, args.grid)
        narrow = narrow_mask(design, cmap.grid)
        summary = capacity_summary(cmap, narrow)
        fig = plot_capacity(design, cmap, narrow)
        for ext in ("png", "pdf"):
            write_figure(args.out_dir / f"capacity_{name}.{ext}", fig, provenance(design, method))
        keep = ("capacity_median", "capacity_max", "capacity_narrow_median", "capacity_narrow_max",
                "capacity_plane_median", "capacity_plane_max", "joint_fraction", "narrow_joint_fraction")
        rows.append({"design": name, "grid": args.grid, "weight_n": design.weight,
                     **{k: summary[k] for k in keep}})
    write_csv(args.table, pd.DataFrame(rows), provenance(None, method))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
