"""Table: exact Cartesian polynomials of the singularity and tension-boundary curves, factored.

    python pipelines/polynomials.py [--out reports/tables/polynomials.csv]

Timings are left out so that the table is byte-for-byte reproducible (see reports/bench.csv).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from tdesign.design import BUILTIN_DESIGNS
from tdesign.io import provenance, write_csv
from tdesign.reproduction import polynomial_rows

DESIGNS = ("fig1a", "fig5")
METHOD = (
    "tdesign.algebra.implicit_polynomial: half-angle substitution u = tan(theta/2), "
    "resultant in u (sympy, exact rationals), factored over QQ"
)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("reports/tables/polynomials.csv"))
    args = parser.parse_args(argv)
    designs = {name: BUILTIN_DESIGNS[name].to_dict() for name in DESIGNS}
    write_csv(args.out, pd.DataFrame(polynomial_rows(DESIGNS)), provenance(designs, METHOD))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
