"""Benchmark rows of the stack workspace (appended to ``reports/bench.csv`` by ``pipelines/bench.py``).

Side by side in one run: the single-module grid kernel (fig5, closed form and LP as
``tdesign workspace`` runs it) and the 4-torus count of s2 (fig5 on fig5) at 64^4, both as
poses per second with the 4-torus counted as ``n^4`` poses (target: the ratio at least 0.5);
the tip map of s2 at its default resolution (target under 10 s on 2 cores); the Sobol
estimate of fig5-3 at its defaults.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from bench_kernels import best_times, ratio, row

Row = dict[str, Any]


#: The single-module grid at which the tip-map and Sobol rows run at the package defaults.
FULL_GRID = 2000


def stack_rows(single_grid: int = FULL_GRID, stack_grid: int = 64) -> list[Row]:
    """The stack rows, measured now.

    The side-by-side rows always run at their sizes (a few tenths of a second). The tip-map
    and Sobol rows run at the package defaults when ``single_grid`` (``--grid`` of the bench)
    is :data:`FULL_GRID` (``make bench``); a smaller one (a quick check of the bench itself)
    scales their sizes down by the same factor, and the row names say the sizes.
    """
    from tdesign.design import BUILTIN_DESIGNS
    from tdesign.stack import BUILTIN_STACKS
    from tdesign.stack.tip import DEFAULT_TIP_CELLS, DEFAULT_TIP_GRID, tip_workspace
    from tdesign.stack.workspace import DEFAULT_SAMPLES, DEFAULT_SCRAMBLES, joint_workspace, two_module_grid
    from tdesign.workspace import classify_grid

    fig5, s2 = BUILTIN_DESIGNS["fig5"], BUILTIN_STACKS["s2"]
    classify_grid(fig5, 64)
    two_module_grid(s2, 16)
    rows: list[Row] = []
    single, single_cpu = best_times(lambda: classify_grid(fig5, FULL_GRID), 7)
    four, four_cpu = best_times(lambda: two_module_grid(s2, stack_grid), 7)
    rate_single = FULL_GRID**2 / single
    rate_four = stack_grid**4 / four
    rows += [
        row(f"stack_single_module_grid_fig5_{FULL_GRID}", FULL_GRID**2, single,
            "single-module kernel, the side-by-side reference of the 4-torus row", cpu=single_cpu),
        row(f"stack_4torus_grid_s2_{stack_grid}", stack_grid**4, four,
            "s2's 4-torus at n^4 cell centres, counted in O(n^3) (module 1's moment interval)", cpu=four_cpu),
        ratio(f"ratio_stack_4torus_{stack_grid}_over_single_module_poses_per_second", rate_four / rate_single,
              "target >= 0.5"),
    ]
    full, full_cpu = best_times(lambda: joint_workspace(s2, stack_grid), 3)
    rows.append(row(f"stack_joint_workspace_s2_{stack_grid}", stack_grid**4, full,
                    "joint_workspace: the count, per-module shares and the rounding band (three counts)",
                    cpu=full_cpu))
    scale = min(1.0, single_grid / FULL_GRID)
    cells = max(20, round(DEFAULT_TIP_CELLS * scale))
    tip_grid = max(16, round(DEFAULT_TIP_GRID * scale))
    samples = max(1 << 10, 1 << int(np.log2(DEFAULT_SAMPLES * scale)))
    scrambles = DEFAULT_SCRAMBLES if scale == 1.0 else 2
    tip_workspace(s2, 20, grid=16)
    tip, tip_cpu = best_times(lambda: tip_workspace(s2, cells, grid=tip_grid), 2)
    target = "; target < 10 s on 2 cores" if scale == 1.0 else " (scaled down: not the target's size)"
    rows.append(row(f"stack_tip_map_s2_{cells}_grid{tip_grid}", cells**2, tip,
                    f"tip map of s2 (and its half-grid check){target}", "cells", cpu=tip_cpu))
    fig5_3 = BUILTIN_STACKS["fig5-3"]
    joint_workspace(fig5_3, samples=1 << 10, scrambles=2)
    sob, sob_cpu = best_times(lambda: joint_workspace(fig5_3, samples=samples, scrambles=scrambles), 1)
    rows.append(row(f"stack_sobol_fig5-3_{scrambles}x{samples}", samples * scrambles, sob,
                    "three modules: Sobol estimate with its 95% interval", cpu=sob_cpu))
    return rows


if __name__ == "__main__":
    stack_rows()
