"""Table and figures (beyond the paper): the stiffness at the tip of stacked joints along
the modulation, and the arms drawn.

    python pipelines/stack_stiffness.py [--ratio 2] [--delta 1e-3]
        [--out reports/tables/stack_stiffness.csv] [--out-dir reports/figures]

One row per stack: fig5 as a stack of one, fig5-2 and fig5-3 (fig5's height and mass
split over 2 and 3 similar modules) and s2 (fig5 on fig5). Every module on its narrow
branch at t_left = F, t_right = F / ratio (tdesign.stack.modulation), the tip within
delta of its place at F_max; cable_min of every module is 5 mm scaled with its size
against fig5's (the similarity of the split: 5/N mm for fig5-N, 5 mm for s2's full-size
modules). The load: the largest extra tip mass the arm carries at F_lo with every
condition holding (tdesign.stack.modulation.tip_payload). Figures: k_tip_min and
k_tip_max along F for s2 and fig5-3 (stack_tip_stiffness), and every arm at F_lo and
F_max with its tip compliance ellipses (stack_arms).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from tdesign.design import BUILTIN_DESIGNS
from tdesign.io import provenance, write_csv, write_figure
from tdesign.plots.stack import draw_arm, draw_tip_ellipse, tip_stiffness_curves
from tdesign.plots.style import new_figure
from tdesign.stack import BUILTIN_STACKS, Stack
from tdesign.stack.modulation import StackModulationResult, similar_cable_min, stack_modulation, tip_payload

FIG5 = BUILTIN_DESIGNS["fig5"]
#: The reference size of the cable_min similarity: fig5's height [m].
REFERENCE_HEIGHT = FIG5.h0 + FIG5.l0 + FIG5.h1
CABLE_MIN = 5e-3


def stacks() -> dict[str, Stack]:
    return {"fig5": Stack.of(FIG5), "fig5-2": BUILTIN_STACKS["fig5-2"], "fig5-3": BUILTIN_STACKS["fig5-3"],
            "s2": BUILTIN_STACKS["s2"]}


def row(name: str, stack: Stack, r: StackModulationResult, ratio: float) -> dict[str, Any]:
    out: dict[str, Any] = {
        "stack": name, "n_modules": stack.n_modules, "height_m": stack.height,
        "total_mass_kg": stack.total_mass, "cable_min_m": r.cable_min[0], "status": r.status,
    }
    if not r.ok:
        return out
    peak = int(np.argmax(r.curve_k_tip_min))
    payload = tip_payload(stack, r.f_lo, ratio, cable_min=r.cable_min, f_min=r.f_min)
    assert r.top is not None
    out.update({
        "f_lo": r.f_lo, "f_max": r.f_max, "f_lo_limit": r.f_lo_limit, "f_max_limit": r.f_max_limit,
        "limiting_module": r.f_max_module, "drift_m": r.drift,
        "k_tip_min_lo": r.k_tip_min_lo, "k_tip_min_max": r.k_tip_min_max, "tip_range": r.tip_range,
        "k_tip_max_lo": r.k_tip_max_lo, "k_tip_max_at_f_max": r.k_tip_max_max,
        "tip_x_at_f_max": r.tip_max[0], "tip_y_at_f_max": r.tip_max[1],
        "tip_theta_at_f_max": r.top.tip_theta,
        "k_tip_min_peak": float(r.curve_k_tip_min[peak]), "f_at_k_tip_min_peak": float(r.curve_f[peak]),
        "payload_at_f_lo_kg": payload.payload if payload is not None else 0.0,
        "payload_limit": payload.limit if payload is not None else "no_admissible_level",
        "payload_module": payload.module if payload is not None else 0,
    })
    return out


#: The force of the compliance ellipses [N] and their magnification.
ELLIPSE_FORCE = 5.0
ELLIPSE_MAGNIFY = 4.0


def arms_figure(items: dict[str, tuple[Stack, StackModulationResult]]) -> Any:
    fig, axes = new_figure(len(items), width=3.4, height=4.6)
    for ax, (name, (stack, r)) in zip(axes, items.items(), strict=True):
        if not r.ok or r.lo is None or r.top is None:
            ax.set_title(f"{name}: {r.status}")
            continue
        draw_arm(stack, r.top, ax)
        draw_tip_ellipse(r.lo, ax, ELLIPSE_FORCE, ELLIPSE_MAGNIFY, ls="--")
        draw_tip_ellipse(r.top, ax, ELLIPSE_FORCE, ELLIPSE_MAGNIFY)
        ax.set_title(f"{name} at F_max = {r.f_max:.3g} N", fontsize=9)
        ax.set_xlim(-0.07, 0.17)
        ax.set_ylim(-0.02, 0.24)
    axes[0].text(0.02, 0.98, f"red: tip moved by {ELLIPSE_FORCE:g} N in any direction,\n"
                 f"x{ELLIPSE_MAGNIFY:g}; dashed F_lo, solid F_max", transform=axes[0].transAxes, fontsize=7,
                 va="top")
    return fig


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ratio", type=float, default=2.0)
    parser.add_argument("--delta", type=float, default=1e-3, help="tip drift allowance [m]")
    parser.add_argument("--out", type=Path, default=Path("reports/tables/stack_stiffness.csv"))
    parser.add_argument("--out-dir", type=Path, default=Path("reports/figures"))
    args = parser.parse_args(argv)
    items: dict[str, tuple[Stack, StackModulationResult]] = {}
    for name, stack in stacks().items():
        cmin = similar_cable_min(stack, REFERENCE_HEIGHT, CABLE_MIN)
        items[name] = (stack, stack_modulation(stack, args.ratio, args.delta, cable_min=cmin))
    table = pd.DataFrame([row(name, s, r, args.ratio) for name, (s, r) in items.items()])
    meta = provenance(method=f"tdesign.stack.modulation.stack_modulation(ratio={args.ratio:g}, "
                      f"delta={args.delta:g}, cable_min=5 mm x module height / fig5's); tip_payload at F_lo",
                      stacks={n: s.to_dict() for n, (s, _) in items.items()})
    write_csv(args.out, table, meta)
    curves = tip_stiffness_curves({n: items[n][1] for n in ("s2", "fig5-3")})
    arms = arms_figure(items)
    for ext in ("png", "pdf"):
        write_figure(args.out_dir / f"stack_tip_stiffness.{ext}", curves, meta)
        write_figure(args.out_dir / f"stack_arms.{ext}", arms, meta)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
