"""Table and figure: certified bounds of the static workspace beside grid estimates.

    python pipelines/certified.py [--out reports/tables/certified.csv]
        [--z-out reports/tables/certified_indeterminate.csv] [--out-dir reports/figures]
        [--precision 1e-4] [--tol 1e-4]

For fig1a and fig5: the certified inner and outer joint and narrow areas (interval analysis,
``tdesign.certified``; the narrow region cut at the certified indeterminate poses, whose
count is proven), the grid estimates at 1200 and 2000 with their discretisation error
(boundary cells times the cell area) and whether each lies within the certified bounds
widened by it; then, with every length at +- ``--tol`` [m], the robust workspace and robust
narrow region: their own inner and outer bounds (poses feasible for every build) and the
outer bound of the union (poses feasible for some build). The figure shows the boxes of
both designs with the grid-2000 outline.

For the stack s2 (``--stack-out``): the certified inner and outer shares of its 4-torus
(``tdesign.certified.stack``, its default work budget), beside the model
guide's reference share and the grid shares at 32^4 and 40^4 with their discretisation
error (boundary cells' share), each checked against the bounds widened by it.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from tdesign.certified import certified_workspace, grid_discretisation_error
from tdesign.certified.robust import LENGTH_FIELDS
from tdesign.certified.stack import certified_stack, grid_share_error
from tdesign.design import BUILTIN_DESIGNS
from tdesign.io import provenance, write_csv, write_figure
from tdesign.plots.certified import draw_certified
from tdesign.plots.style import new_figure
from tdesign.regions import NARROW, indeterminate_poses, regions
from tdesign.stack import BUILTIN_STACKS
from tdesign.workspace import classify_grid

DESIGNS = ("fig1a", "fig5")
GRIDS = (1200, 2000)
#: The two-module stack, its reference share of the 4-torus (grids 32^4 and 40^4, cell
#: centres, an independent implementation) and the grids compared.
STACK = "s2"
STACK_REFERENCE = 0.01982
STACK_GRIDS = (32, 40)


def stack_rows(precision: float) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Rows of the stack table: reference, grid shares, certified bounds (shares [1])."""
    stack = BUILTIN_STACKS[STACK]
    cert = certified_stack(stack, precision)
    lo, hi = cert.inner_fraction, cert.outer_fraction
    base = {"stack": STACK, "inner_fraction": lo, "outer_fraction": hi,
            "relative_gap": cert.relative_gap if lo > 0 else ""}
    rows: list[dict[str, Any]] = []
    for n in STACK_GRIDS:
        share, err = grid_share_error(stack, n)
        rows.append({**base, "case": "grid", "grid": n, "share": share, "error": err,
                     "within_widened_bounds": lo - err <= share <= hi + err, "work": 0, "resolution": ""})
    # the reference is a count of the 32^4 grid: its error is that grid's
    ref_err = float(rows[0]["error"])
    rows.insert(0, {**base, "case": "reference", "grid": STACK_GRIDS[0], "share": STACK_REFERENCE, "error": ref_err,
                    "within_widened_bounds": lo - ref_err <= STACK_REFERENCE <= hi + ref_err, "work": 0,
                    "resolution": ""})
    rows.append({**base, "case": "certified", "grid": 0, "share": 0.5 * (lo + hi), "error": 0.5 * (hi - lo),
                 "within_widened_bounds": True, "work": sum(h["work"] for h in cert.history),
                 "resolution": "x".join(str(r) for r in cert.resolution)})
    for h in cert.history:
        r = h["resolution"]
        gap = (h["outer_fraction"] - h["inner_fraction"]) / h["inner_fraction"] if h["inner_fraction"] > 0 else ""
        rows.append({"stack": STACK, "case": "level", "grid": 0,
                     "share": 0.5 * (h["inner_fraction"] + h["outer_fraction"]),
                     "error": 0.5 * (h["outer_fraction"] - h["inner_fraction"]), "inner_fraction": h["inner_fraction"],
                     "outer_fraction": h["outer_fraction"], "relative_gap": gap, "within_widened_bounds": True,
                     "work": h["work"], "resolution": "x".join(str(v) for v in r)})
    return rows, stack.to_dict()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("reports/tables/certified.csv"))
    parser.add_argument("--z-out", type=Path, default=Path("reports/tables/certified_indeterminate.csv"))
    parser.add_argument("--out-dir", type=Path, default=Path("reports/figures"))
    parser.add_argument("--precision", type=float, default=1e-4, help="target relative gap")
    parser.add_argument("--robust-precision", type=float, default=1e-3)
    parser.add_argument("--tol", type=float, default=1e-4, help="half-width on every length [m]")
    parser.add_argument("--stack-out", type=Path, default=Path("reports/tables/certified_stack.csv"))
    parser.add_argument("--stack-precision", type=float, default=5e-2)
    args = parser.parse_args(argv)

    s_rows, s_meta = stack_rows(args.stack_precision)
    write_csv(args.stack_out, pd.DataFrame(s_rows), provenance(
        s_meta, f"tdesign.certified.stack.certified_stack(s2, {args.stack_precision}) (its default work "
        "budget); grid rows: tdesign.stack.workspace.two_module_grid(s2, n), error = share of boundary "
        "cells; reference: the model guide's share (grids 32^4 and 40^4; error: the 32^4 grid's); work 0: "
        "not a certification; level rows: the bounds of each refinement level (resolution theta_1 x phi_1 x "
        "(theta_2, phi_2) per axis x bisections of module 2's undecided pairs x module 1's parts per box "
        "along theta_1 x along phi_1) and its work (boxes enclosed x 20 + pairs counted + parts x 8 per "
        "bisection for module 2, x 2 for module 1)",
        precision=args.stack_precision))

    rows: list[dict[str, Any]] = []
    z_rows: list[dict[str, Any]] = []
    fig, axes = new_figure(2, width=6.0, height=5.4)
    for ax, name in zip(axes, DESIGNS, strict=True):
        design = BUILTIN_DESIGNS[name]
        cert = certified_workspace(design, args.precision)
        work, narrow = cert.workspace, cert.narrow
        for region, lo, hi in (("joint", work.inner_rad2, work.outer_rad2),
                               ("narrow", narrow.inner_rad2, narrow.outer_rad2)):
            rows.append({"design": name, "case": "certified", "grid": 0, "tolerance_m": 0.0, "region": region,
                         "inner_rad2": lo, "outer_rad2": hi, "relative_gap": (hi - lo) / lo,
                         "estimate_rad2": 0.5 * (lo + hi), "error_rad2": 0.5 * (hi - lo),
                         "within_widened_bounds": True})
        poses = indeterminate_poses(design)
        grid = None
        for n in GRIDS:
            grid = classify_grid(design, n)
            narrow_mask = regions(grid.feasible, grid.theta, poses).labels == NARROW
            for region, mask, (lo, hi) in (("joint", grid.feasible, (work.inner_rad2, work.outer_rad2)),
                                           ("narrow", narrow_mask, (narrow.inner_rad2, narrow.outer_rad2))):
                est = float(mask.sum() * grid.cell_area)
                err = grid_discretisation_error(mask, grid.cell_area)
                rows.append({"design": name, "case": "grid", "grid": n, "tolerance_m": 0.0, "region": region,
                             "inner_rad2": lo, "outer_rad2": hi, "relative_gap": (hi - lo) / lo,
                             "estimate_rad2": est, "error_rad2": err,
                             "within_widened_bounds": bool(lo - err <= est <= hi + err)})
        draw_certified(ax, f"{name}: certified static workspace", work.boxes, grid)
        z = cert.indeterminate
        z_rows.append({"design": name, "count": z.count, "count_proven": z.proven,
                       "floating_point_count": len(poses), "max_box_width_rad": float(z.widths_rad.max(initial=0.0)),
                       "unresolved_boxes": z.unresolved})
        robust = certified_workspace(design, args.robust_precision, dict.fromkeys(LENGTH_FIELDS, args.tol))
        rw, rn = robust.workspace, robust.narrow_robust
        assert rn is not None
        for region, lo, hi, union in (("joint", rw.inner_rad2, rw.robust_outer_rad2, rw.outer_rad2),
                                      ("narrow", rn.inner_rad2, rn.outer_rad2, robust.narrow.outer_rad2)):
            rows.append({"design": name, "case": "robust", "grid": 0, "tolerance_m": args.tol, "region": region,
                         "inner_rad2": lo, "outer_rad2": hi, "relative_gap": (hi - lo) / lo,
                         "estimate_rad2": 0.5 * (lo + hi), "error_rad2": 0.5 * (hi - lo),
                         "within_widened_bounds": True})
            rows[-1]["union_outer_rad2"] = union
    fig.tight_layout()
    frame = pd.DataFrame(rows)
    # for one design the union over its builds is the design itself
    frame["union_outer_rad2"] = frame["union_outer_rad2"].fillna(frame["outer_rad2"])
    frame["torus_share_gap"] = (frame["outer_rad2"] - frame["inner_rad2"]) / (4.0 * np.pi**2)
    method = (f"tdesign.certified.certified_workspace(design, {args.precision}) (robust: every length "
              f"+- {args.tol} m, precision {args.robust_precision}); grid rows: classify_grid(design, n, 'auto') "
              "and tdesign.regions; error_rad2 of a grid row = boundary cells x cell area; of a certified "
              "row = half the gap, estimate = mid-point; robust rows: inner = feasible for every build, "
              "outer = not proven infeasible for some build, union_outer = not proven infeasible for "
              "every build (the union over the builds)")
    designs = {name: BUILTIN_DESIGNS[name].to_dict() for name in DESIGNS}
    meta = provenance(designs, method, precision=args.precision, tolerance_m=args.tol)
    write_csv(args.out, frame, meta)
    z_meta = provenance(designs, "tdesign.certified.indeterminate.certify_indeterminate (Krawczyk boxes, "
                        "the rest of the torus proven free of Z) from tdesign.regions.indeterminate_poses")
    write_csv(args.z_out, pd.DataFrame(z_rows), z_meta)
    args.out_dir.mkdir(parents=True, exist_ok=True)
    for ext in ("png", "pdf"):
        write_figure(args.out_dir / f"certified.{ext}", fig, meta)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
