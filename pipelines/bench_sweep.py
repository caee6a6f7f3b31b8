"""Benchmark of ``tdesign sweep``: designs per second of one fixed sweep, several ways.

The same sweep (fig5 with ``l0`` x ``h1``, workspace metrics at ``--grid``) runs with one
worker (in process), two local processes and a Dask ``LocalCluster`` of two single-
threaded worker processes; each case writes its CSV to a temporary folder and the
files are checked to be identical. Rows go to ``reports/bench_sweep.csv``
(case, designs, seconds, designs_per_second), replacing earlier rows of the same case.

    .venv/bin/python pipelines/bench_sweep.py [--designs 200] [--grid 300] [--large 1000]

``--large N`` adds a case ``workers2_N``: N designs with two processes (the target is
1000 designs at grid 300 in under 60 s).
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

import pandas as pd

from tdesign.design import BUILTIN_DESIGNS
from tdesign.io import provenance, read_table, write_csv
from tdesign.sweep import SweepPlan, apply_cli_params, plan, spec_from_mapping
from tdesign.sweep_run import run_sweep

REPORT = Path("reports/bench_sweep.csv")


def _plan(designs: int, grid: int) -> SweepPlan:
    # exactly ``designs``: the divisor pair closest to a square
    n_l0 = max(d for d in range(1, math.isqrt(designs) + 1) if designs % d == 0)
    n_h1 = designs // n_l0
    spec = spec_from_mapping({"base": "fig5", "grid": grid, "metrics": ["workspace"]})
    spec = apply_cli_params(spec, [f"l0=0.005:0.03:{n_l0}", f"h1=0.03:0.07:{n_h1}"])
    return plan(spec, BUILTIN_DESIGNS["fig5"])


def _time(case: str, p: SweepPlan, out: Path, **kw: object) -> dict[str, object]:
    start = time.perf_counter()
    run_sweep(p, out, **kw)  # type: ignore[arg-type]
    seconds = time.perf_counter() - start
    rate = p.n / seconds
    print(f"{case:>16s}: {p.n} designs in {seconds:7.2f} s = {rate:7.1f} designs/s")
    return {"case": case, "designs": p.n, "seconds": seconds, "designs_per_second": rate}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=200)
    parser.add_argument("--grid", type=int, default=300)
    parser.add_argument("--large", type=int, default=0, help="also N designs with 2 workers")
    parser.add_argument("--out", type=Path, default=REPORT)
    args = parser.parse_args()

    p = _plan(args.designs, args.grid)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        rows.append(_time("workers1", p, folder / "w1.csv", workers=1))
        rows.append(_time("workers2", p, folder / "w2.csv", workers=2))
        from distributed import LocalCluster

        with LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster:
            rows.append(_time("dask2", p, folder / "dask.csv", scheduler=cluster.scheduler_address))
        reference = (folder / "w1.csv").read_bytes()
        for name in ("w2.csv", "dask.csv"):
            assert (folder / name).read_bytes() == reference, f"{name} differs from w1.csv"
        if args.large:
            big = _plan(args.large, args.grid)
            rows.append(_time(f"workers2_{big.n}", big, folder / "big.csv", workers=2))

    new = pd.DataFrame(rows)
    new["case"] = [f"{c}@grid{args.grid}" for c in new["case"]]
    if args.out.exists():
        old, _ = read_table(args.out)
        new = pd.concat([old[~old["case"].isin(new["case"])], new], ignore_index=True)
    write_csv(args.out, new, provenance(None, None, benchmark="sweep"))
    print(f"-> {args.out}")


if __name__ == "__main__":
    main()
