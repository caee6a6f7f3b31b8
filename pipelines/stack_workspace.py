"""Table and figures: the static workspace of stacks (reach and dexterity of N = 1, 2, 3).

One row per stack: fig5 as a one-module stack, fig5-2 and fig5-3 (fig5's height and mass
split over 2 and 3 modules) and s2 (fig5 on fig5): the feasible share of the 2N-torus
(grid count for N <= 2, Sobol estimate with its 95 % interval for N = 3), per module the
share it limits, the tip workspace's area with its error estimate and the median span of
tip orientations; the tip maps of s2 and fig5-3.

    python pipelines/stack_workspace.py [--table reports/tables/stack_workspace.csv]
        [--reference reports/tables/stack_reference.csv] [--out-dir reports/figures]

``stack_reference.csv``: s2's share at the reference grids beside the model guide's value.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import pandas as pd

from tdesign.design import BUILTIN_DESIGNS
from tdesign.io import check_outputs, provenance, write_csv, write_figure
from tdesign.plots.stack import plot_tip_workspace
from tdesign.stack import BUILTIN_STACKS, Stack
from tdesign.stack.tip import DEFAULT_TIP_GRID, tip_cells_for, tip_samples, tip_workspace
from tdesign.stack.workspace import DEFAULT_SAMPLES, DEFAULT_SCRAMBLES, SOBOL_SEED, joint_workspace

#: Stacks of the table, in order: (name, stack).
STACKS: tuple[tuple[str, Stack], ...] = (
    ("fig5", Stack.of(BUILTIN_DESIGNS["fig5"])),
    ("fig5-2", BUILTIN_STACKS["fig5-2"]),
    ("fig5-3", BUILTIN_STACKS["fig5-3"]),
    ("s2", BUILTIN_STACKS["s2"]),
)
#: Tip maps drawn.
FIGURES = ("s2", "fig5-3")
#: The model guide's reference for s2: the feasible share of the 4-torus at grids 32^4 and 40^4.
S2_REFERENCE = 0.01982
REFERENCE_GRIDS = (32, 40)


def reference_rows() -> list[dict[str, Any]]:
    """s2's share at the reference grids beside the reference, with the rounding band."""
    rows = []
    for n in REFERENCE_GRIDS:
        w = joint_workspace(BUILTIN_STACKS["s2"], n)
        band = w.rounding_band or (w.joint_fraction, w.joint_fraction)
        rows.append({"stack": "s2", "grid": n, "reference": S2_REFERENCE, "computed": w.joint_fraction,
                     "relative_difference": w.joint_fraction / S2_REFERENCE - 1.0,
                     "rounding_band_low": band[0], "rounding_band_high": band[1],
                     "reference_in_band": bool(band[0] <= S2_REFERENCE <= band[1])})
    return rows


def stack_row(name: str, stack: Stack, grid_one: int, grid_two: int, tip_grid: int = DEFAULT_TIP_GRID,
              samples: int = DEFAULT_SAMPLES) -> tuple[dict[str, Any], Any]:
    """The table row of one stack and its tip workspace."""
    n = stack.n_modules
    grid = grid_one if n == 1 else grid_two
    joint = joint_workspace(stack, grid, samples=samples)
    tip = tip_workspace(stack, tip_cells_for(stack, grid, None), grid=tip_grid,
                        samples=tip_samples(samples, DEFAULT_SCRAMBLES))
    band = joint.rounding_band
    row: dict[str, Any] = {
        "stack": name,
        "n_modules": n,
        "height_m": stack.height,
        "total_mass_kg": stack.total_mass,
        "joint_fraction": joint.joint_fraction,
        "joint_fraction_ci_low": joint.ci_low,
        "joint_fraction_ci_high": joint.ci_high,
        "method": (f"grid {grid}^{2 * n} cell centres" if joint.method == "grid"
                   else f"sobol {joint.scrambles} x {joint.resolution} (seed {SOBOL_SEED}), 95% t interval"),
        "rounding_band_low": band[0] if band else joint.joint_fraction,
        "rounding_band_high": band[1] if band else joint.joint_fraction,
        "tip_area_m2": tip.area,
        "tip_area_error_m2": tip.area_error,
        "tip_method": f"{tip.method} {tip.resolution}, {tip.x.size} cells of {tip.x[1] - tip.x[0]:.4g} m",
        "median_orientation_range_rad": tip.median_orientation_range,
        "max_orientation_range_rad": float(tip.to_dict()["max_orientation_range_rad"] or 0.0),
        "limited_by_module_1": joint.module_limits[0],
        "limited_by_module_2": joint.module_limits[1] if n >= 2 else 0.0,
        "limited_by_module_3": joint.module_limits[2] if n >= 3 else 0.0,
    }
    return row, tip


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--table", type=Path, default=Path("reports/tables/stack_workspace.csv"))
    parser.add_argument("--reference", type=Path, default=Path("reports/tables/stack_reference.csv"))
    parser.add_argument("--out-dir", type=Path, default=Path("reports/figures"))
    parser.add_argument("--grid-one", type=int, default=1200, help="grid (and tip cells) of the one-module stack")
    parser.add_argument("--grid-two", type=int, default=128, help="4-torus grid of the two-module stacks")
    parser.add_argument("--tip-grid", type=int, default=DEFAULT_TIP_GRID, help="module 1 grid, two-module tip map")
    parser.add_argument("--samples", type=int, default=DEFAULT_SAMPLES, help="Sobol points per scramble (N = 3)")
    args = parser.parse_args(argv)
    figures = [args.out_dir / f"stack_tip_{name}.{ext}" for name in FIGURES for ext in ("png", "pdf")]
    check_outputs([("--table", args.table), ("--reference", args.reference), *[("--out-dir", f) for f in figures]])
    rows = []
    for name, stack in STACKS:
        row, tip = stack_row(name, stack, args.grid_one, args.grid_two, args.tip_grid, args.samples)
        rows.append(row)
        print(f"{name}: joint {row['joint_fraction']:.5f}, tip area {row['tip_area_m2']:.4e} "
              f"+- {row['tip_area_error_m2']:.1e} m^2, median orientation span "
              f"{row['median_orientation_range_rad']:.3f} rad")
        if name in FIGURES:
            fig = plot_tip_workspace(tip)
            meta = provenance(stack, f"tdesign.stack.tip.tip_workspace ({row['tip_method']})")
            for ext in ("png", "pdf"):
                write_figure(args.out_dir / f"stack_tip_{name}.{ext}", fig, meta)
    method = ("tdesign.stack.workspace.joint_workspace (grid count for N <= 2, Sobol for N = 3) and "
              "tdesign.stack.tip.tip_workspace (area: counted cells; error: half the boundary cells "
              "plus the change from the half sample)")
    stacks = {name: stack.to_dict() for name, stack in STACKS}
    write_csv(args.reference, pd.DataFrame(reference_rows()),
              provenance(BUILTIN_STACKS["s2"], "tdesign.stack.workspace.joint_workspace (grid count, cell "
                         "centres); band: every bound tightened / loosened by 1e-9 t_max (ties decided by rounding)"))
    write_csv(args.table, pd.DataFrame(rows), provenance(stacks, method, grid_one=args.grid_one,
                                                         grid_two=args.grid_two, tip_grid=args.tip_grid,
                                                         samples=args.samples))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
