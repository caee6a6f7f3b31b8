"""Table: static workspace figures of the fig1a and fig5 designs (fractions, areas, regions).

    python pipelines/workspace_metrics.py [--grid 1200] [--out reports/tables/workspace_metrics.csv]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from tdesign.design import BUILTIN_DESIGNS
from tdesign.io import provenance, write_csv
from tdesign.reproduction import workspace_metric_rows

DESIGNS = ("fig1a", "fig5")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid", type=int, default=1200, help="cells per axis")
    parser.add_argument("--out", type=Path, default=Path("reports/tables/workspace_metrics.csv"))
    args = parser.parse_args(argv)
    rows = workspace_metric_rows(DESIGNS, args.grid)
    method = (f"tdesign.workspace.summarize(design, {args.grid}, 'auto'): closed form, LP "
              "where W is ill-conditioned; regions cut at the indeterminate poses, components "
              "joined across both seams (tdesign.regions)")
    designs = {name: BUILTIN_DESIGNS[name].to_dict() for name in DESIGNS}
    write_csv(args.out, pd.DataFrame(rows), provenance(designs, method, grid=args.grid))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
