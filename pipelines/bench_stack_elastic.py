"""Bench rows of a stack's elastic kinetostatics (``make bench``, side by side in one run).

One stack equilibrium with its K_tip, as a continuation step takes it (Newton from the
equilibrium at a neighbouring level, then K, both stability flags and K_tip), for s2 and
fig5-3 beside the single module's step (fig5); the narrow equilibrium from scratch (every
module's multi-start, the regions cached); a whole stack modulation.
"""

from __future__ import annotations

import numpy as np
from bench_kernels import Row, best_time, ratio, row

from tdesign.design import BUILTIN_DESIGNS
from tdesign.kinetostatics import refine_equilibrium
from tdesign.stack import BUILTIN_STACKS
from tdesign.stack.elastic import module_regions, narrow_equilibrium, refine_stack_equilibrium
from tdesign.stack.modulation import stack_modulation


def stack_elastic_rows(repeat: int = 200) -> list[Row]:
    rows = []
    fig5 = BUILTIN_DESIGNS["fig5"]
    from tdesign.kinetostatics import equilibria

    e1 = next(e for e in equilibria(fig5, 50.0, 25.0) if e.stable and e.antagonistic)
    t_single, _ = best_time(lambda: refine_equilibrium(fig5, 50.5, 25.25, e1), repeat)
    rows.append(row("single_refine_fig5", 1, t_single, "Newton from F = 50 N to 50.5 N, K, K_P (one module)",
                    "equilibria"))
    times = {}
    for name in ("s2", "fig5-3"):
        stack = BUILTIN_STACKS[name]
        n = stack.n_modules
        regs = module_regions(stack)
        start = narrow_equilibrium(stack, np.tile([50.0, 25.0], n), regs)
        assert start is not None
        forces = np.tile([50.5, 25.25], n)
        t, e = best_time(lambda stack=stack, start=start, forces=forces: refine_stack_equilibrium(stack, forces, start),
                         repeat)
        assert e is not None
        times[name] = t
        rows.append(row(f"stack_refine_{name}", 1, t, f"N = {n}: Newton from F = 50 N to 50.5 N, K ({3 * n}x{3 * n}), "
                        "both stability flags, K_tip; target < 1 ms for N = 2", "equilibria"))
        at50 = np.tile([50.0, 25.0], n)
        cold, _ = best_time(lambda stack=stack, regs=regs, at50=at50: narrow_equilibrium(stack, at50, regs), 5)
        rows.append(row(f"stack_narrow_{name}", 1, cold, "narrow branch from scratch: every module's 16x16 "
                        "multi-start, the seeds composed, the stack's Newton (regions cached)", "equilibria"))
    rows.append(ratio("ratio_stack_refine_s2_over_single", times["s2"] / t_single, "N = 2 step over N = 1 step"))
    stack = BUILTIN_STACKS["s2"]
    stack_modulation(stack)
    t, r = best_time(lambda: stack_modulation(stack), 3)
    rows.append(row("stack_modulation_s2", 1, t, f"warm regions; status {r.status}, tip range {r.tip_range:.4g}",
                    "analyses"))
    return rows


if __name__ == "__main__":
    stack_elastic_rows()
