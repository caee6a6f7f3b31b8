"""Table: every claim of the paper we check, with the paper's value, ours, tolerance and pass.

    python pipelines/reproduction.py [--grid 1200] [--resolution 720]
        [--out reports/tables/reproduction.csv]

Exits with status 1 (after writing the table) when a claim is not reproduced.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd

from tdesign.design import BUILTIN_DESIGNS
from tdesign.io import provenance, write_csv
from tdesign.reproduction import reproduction_rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid", type=int, default=1200, help="workspace cells per axis")
    parser.add_argument("--resolution", type=int, default=720, help="curve tracing nodes")
    parser.add_argument("--out", type=Path, default=Path("reports/tables/reproduction.csv"))
    args = parser.parse_args(argv)
    rows = reproduction_rows(args.grid, args.resolution)
    designs = {name: BUILTIN_DESIGNS[name].to_dict() for name in ("fig1a", "fig5")}
    method = (f"tdesign.reproduction.reproduction_rows(grid={args.grid}, "
              f"resolution={args.resolution})")
    write_csv(args.out, pd.DataFrame(rows), provenance(designs, method))
    failed = [r for r in rows if not r["pass"]]
    for r in failed:
        print(f"FAIL §{r['section']} {r['quantity']}: paper {r['paper']!r}, ours {r['ours']!r}",
              file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
