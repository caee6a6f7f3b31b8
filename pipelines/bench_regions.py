"""Benchmark of region figures at any grid: what taking the regions on a resolving grid costs.

Before, ``summarize(design, n)`` cut the regions on the user's grid ``n`` (wrong below about
300: the narrow bands vanish); now it takes them on the design's region grid (600 or finer,
:func:`tdesign.workspace.region_grid`) when ``n`` is coarser. Both ways run side by side in
one run on the same fresh designs (fig5 with ``l0`` varied, so no cache is warm), per
design: the workspace alone, and the workspace with the modulation (which already took its
region check on a 600 grid before). Rows go to ``reports/bench_regions.csv`` (case, designs,
seconds per design, ratio new / old), replacing earlier rows of the same case.

    .venv/bin/python pipelines/bench_regions.py [--designs 12] [--grids 100,300]
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from pathlib import Path

import pandas as pd

from tdesign.design import BUILTIN_DESIGNS, Design
from tdesign.io import provenance, read_table, write_csv
from tdesign.modulation import modulation
from tdesign.workspace import (
    cartesian_workspace,
    classify_grid,
    components,
    design_regions,
    grid_regions,
    resolving_regions,
    summarize,
)

REPORT = Path("reports/bench_regions.csv")


def own_grid_summary(design: Design, n: int) -> None:
    """The old summary: regions cut on the user's grid."""
    grid = classify_grid(design, n)
    reg = grid_regions(design, grid)
    components(grid, reg)
    cartesian_workspace(design, n, region_grid=reg)


def _per_design(work: Callable[[Design], None], designs: list[Design]) -> float:
    start = time.perf_counter()
    for d in designs:
        work(d)
    return (time.perf_counter() - start) / len(designs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=12)
    parser.add_argument("--grids", default="100,300")
    parser.add_argument("--out", type=Path, default=REPORT)
    args = parser.parse_args()
    fig5 = BUILTIN_DESIGNS["fig5"]
    summarize(fig5, 64)  # compile and load the kernels outside the timings
    modulation(fig5)
    rows = []
    for k, n in enumerate(int(g) for g in args.grids.split(",")):
        def fresh(tag: int, n: int = n, k: int = k) -> list[Design]:
            # distinct designs for every case: nothing is cached between the cases
            return [fig5.replace(l0=0.010 + 1e-5 * (i + 1) + 1e-7 * (4 * k + tag))
                    for i in range(args.designs)]

        old = _per_design(lambda d, n=n: own_grid_summary(d, n), fresh(0))
        new = _per_design(lambda d, n=n: summarize(d, n), fresh(1))

        def old_mod(d: Design, n: int = n) -> None:
            own_grid_summary(d, n)
            modulation(d, region=design_regions(d, 600)[1])  # as evaluate did below 600

        def new_mod(d: Design, n: int = n) -> None:
            s = summarize(d, n)
            modulation(d, region=resolving_regions(d, s))

        old_m = _per_design(old_mod, fresh(2))
        new_m = _per_design(new_mod, fresh(3))
        for case, a, b in ((f"workspace_grid{n}", old, new), (f"workspace_modulation_grid{n}", old_m, new_m)):
            rows.append({"case": case, "designs": args.designs, "seconds_own_grid": a,
                         "seconds_region_grid": b, "ratio": b / a})
            print(f"{case:>28s}: own grid {a:.4f} s/design, region grid {b:.4f} s/design, ratio {b / a:.2f}")
    frame = pd.DataFrame(rows)
    if args.out.exists():
        old_rows, _ = read_table(args.out)
        frame = pd.concat([old_rows[~old_rows["case"].isin(frame["case"])], frame], ignore_index=True)
    write_csv(args.out, frame, provenance(fig5, "bench_regions", machine_cores=2))


if __name__ == "__main__":
    main()
