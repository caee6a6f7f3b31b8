"""Table: the paper's §5 stiffness table beside ours, and the stiffness felt at P (fig5 design).

    python pipelines/section5.py [--out reports/tables/section5_stiffness.csv]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from tdesign.design import BUILTIN_DESIGNS
from tdesign.io import provenance, write_csv
from tdesign.reproduction import section5_rows

METHOD = (
    "tdesign.kinetostatics.equilibria (multi-start Newton, elastic central cable), stable "
    "equilibrium in the narrow region; analytic stiffness matrix K, its eigenvalues "
    "k1 >= k2 >= k3 (the paper's) and the stiffness felt at P with the rotation free "
    "(K_P eigenvalues, k_perp, k_theta; stiffness_at_p)"
)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("reports/tables/section5_stiffness.csv"))
    args = parser.parse_args(argv)
    design = BUILTIN_DESIGNS["fig5"]
    rows = section5_rows(design)
    write_csv(args.out, pd.DataFrame(rows), provenance(design, METHOD))
    failed = [r for r in rows if not r["pass"]]
    for r in failed:
        print(f"FAIL {r['quantity']} under ({r['t_left']:g}, {r['t_right']:g}) N: "
              f"{r['source']} {r['reference']:g}, ours {r['computed']:g}")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
