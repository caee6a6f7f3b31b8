"""Benchmark of the compiled kernels against the numpy code they replaced, in one run.

Rows (appended to ``reports/bench.csv`` by ``pipelines/bench.py``): grid classification,
workspace summary, multi-start equilibria, the modulation analysis and one optimiser
evaluation, each new next to old; end-to-end CLI commands in subprocesses (the old ones
run from a ``git archive`` of the commit before the kernels, :data:`OLD_COMMIT`); the
first-run compile time (fresh ``NUMBA_CACHE_DIR``); peak memory of ``tdesign workspace``.

The old numpy kernels live in ``tests/legacy.py`` (the tests' reference), not in the package.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import legacy  # noqa: E402

from tdesign.design import BUILTIN_DESIGNS  # noqa: E402

#: The last commit of ``main`` before the compiled kernels (the "old" implementation).
OLD_COMMIT = "a65609e"

Row = dict[str, Any]


def best_time(fn: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    """Smallest wall time of ``repeat`` calls [s], and the last result."""
    best, out = np.inf, None
    for _ in range(repeat):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return best, out


def row(case: str, count: int, seconds: float, note: str, unit: str = "poses") -> Row:
    rate = count / seconds if seconds > 0 else 0.0
    print(f"{case:36s} {seconds * 1e3:10.2f} ms  {rate:14.4g} {unit}/s  {note}")
    return {"case": case, "poses": count, "seconds": seconds, "poses_per_second": rate,
            "agreement_with_lp": "", "note": note, "peak_rss_mb": ""}


def ratio(case: str, value: float, note: str) -> Row:
    print(f"{case:36s} {value:10.2f}x  {note}")
    return {"case": case, "poses": 0, "seconds": value, "poses_per_second": 0.0,
            "agreement_with_lp": "", "note": note, "peak_rss_mb": ""}


@contextmanager
def old_modulation() -> Iterator[None]:
    """``tdesign.modulation`` running on the old numpy Newton."""
    from scipy.optimize import brentq

    import tdesign.modulation as mod
    import tdesign.roots

    saved = (mod.equilibria, mod.refine_equilibrium, tdesign.roots.brentq)
    mod.equilibria, mod.refine_equilibrium = legacy.equilibria_numpy, legacy.refine_equilibrium_numpy
    tdesign.roots.brentq = brentq
    try:
        yield
    finally:
        mod.equilibria, mod.refine_equilibrium, tdesign.roots.brentq = saved


def old_summary(design: Any, n: int) -> Any:
    """The old ``summarize``: numpy grid kernel, scipy label image and full-grid region masks,
    per-component passes, numpy Cartesian map (its region lookups are the new ones)."""
    from tdesign.regions import indeterminate_poses
    from tdesign.workspace import GridClassification, grid_axis

    feasible = legacy.classify_grid_numpy(design, n)
    th = grid_axis(n)
    antag = np.asarray((design.h0 + design.l0 * np.sin(th)[None, :] + design.h1 * np.cos(th)[:, None])
                       > design.b1 / 2.0 * np.abs(np.sin(th))[:, None])
    grid = GridClassification(th, th.copy(), feasible, antag, 0, "auto", 0.0)
    reg = legacy.regions_numpy(feasible, th, indeterminate_poses(design))
    return legacy.components_numpy(grid, reg), legacy.cartesian_numpy(design, n, region_grid=reg)


def in_process_rows(grid: int) -> list[Row]:
    from tdesign.kinetostatics import equilibria
    from tdesign.modulation import modulation
    from tdesign.optimise import Bound, Problem
    from tdesign.optimise.problem import Space
    from tdesign.workspace import classify_grid, summarize

    fig1a, fig5 = BUILTIN_DESIGNS["fig1a"], BUILTIN_DESIGNS["fig5"]
    rows = []
    classify_grid(fig1a, 64)
    new, g = best_time(lambda: classify_grid(fig1a, grid), 7)
    old, ref = best_time(lambda: legacy.classify_grid_numpy(fig1a, grid), 3)
    same = "identical feasible set" if np.array_equal(g.feasible, ref) else "FEASIBLE SETS DIFFER"
    rows += [row(f"kernel_grid_{grid}", grid**2, new, f"compiled, prange over rows; {same}"),
             row(f"numpy_grid_{grid}", grid**2, old, "old numpy kernel (one thread; its pool gave 1.05x)"),
             ratio(f"ratio_grid_{grid}_kernel_over_numpy", old / new, "speed-up")]
    summarize(fig1a, 64)
    new, _ = best_time(lambda: summarize(fig1a, grid), 3)
    old, _ = best_time(lambda: old_summary(fig1a, grid), 2)
    rows += [row(f"summarize_fig1a_{grid}", grid**2, new, "grid, components x2, Cartesian map"),
             row(f"summarize_fig1a_{grid}_numpy", grid**2, old, "the same with the old numpy paths"),
             ratio(f"ratio_summarize_{grid}", old / new, "speed-up, warm")]
    new, _ = best_time(lambda: equilibria(fig5, 20.0, 10.0), 7)
    old, _ = best_time(lambda: legacy.equilibria_numpy(fig5, 20.0, 10.0), 3)
    rows += [row("equilibria_fig5", 256, new, "multi-start Newton, 16x16 starts", "starts"),
             row("equilibria_fig5_numpy", 256, old, "old batched numpy Newton", "starts"),
             ratio("ratio_equilibria", old / new, "speed-up")]
    modulation(fig5)
    new, r_new = best_time(lambda: modulation(fig5), 7)
    with old_modulation():
        old, r_old = best_time(lambda: modulation(fig5), 3)
    diff = max(abs(getattr(r_new, k) / getattr(r_old, k) - 1) for k in ("f_lo", "f_max", "modulation_range"))
    rows += [row("modulation_fig5", 1, new, f"warm compute; max rel. diff of F_lo, F_max, M to old {diff:.1e}",
                 "analyses"),
             row("modulation_fig5_numpy", 1, old, "the same analysis on the old numpy Newton", "analyses"),
             ratio("ratio_modulation_fig5", old / new, "speed-up, target >= 10")]
    space = Space(base=fig5, bounds=(Bound("l0", 0.005, 0.03), Bound("h1", 0.03, 0.09)))
    problem = Problem(space, grid=200)
    point = (fig5.l0, fig5.h1)
    problem.evaluate(point)
    new, _ = best_time(lambda: problem.evaluate(point), 7)
    rows.append(row("optimiser_eval_grid200", 1, new, "fig5, workspace + modulation; target <= 15 ms",
                    "evaluations"))
    return rows


def _wall(cmd: list[str], env: dict[str, str] | None = None, repeat: int = 1) -> tuple[float, int]:
    """Smallest wall time [s] and largest peak RSS [kB] of a command run in a subprocess."""
    probe = ("import resource, subprocess, sys, time; s = time.perf_counter(); "
             "subprocess.run(sys.argv[1:], check=True, stdout=subprocess.DEVNULL); "
             "print(time.perf_counter() - s, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")
    best, peak = np.inf, 0
    for _ in range(repeat):
        out = subprocess.run([sys.executable, "-c", probe, *cmd], check=True, capture_output=True,
                             text=True, env=env, cwd=tempfile.gettempdir()).stdout.split()
        best, peak = min(best, float(out[0])), max(peak, int(out[1]))
    return best, peak


def _old_tree(where: Path) -> dict[str, str] | None:
    """Environment running the code of :data:`OLD_COMMIT`, or None without git."""
    try:
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", OLD_COMMIT, "tdesign"],
                                 check=True, capture_output=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    subprocess.run(["tar", "-x", "-C", str(where)], input=archive, check=True)
    return {**os.environ, "PYTHONPATH": str(where)}


def subprocess_rows(memory_grids: list[int]) -> list[Row]:
    cli = [sys.executable, "-m", "tdesign.cli"]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        old_env = _old_tree(Path(tmp))
        env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
        cache = Path(tmp) / "numba-cache"
        first, _ = _wall([*cli, "modulation", "fig5"], {**env, "NUMBA_CACHE_DIR": str(cache)})
        warm, _ = _wall([*cli, "modulation", "fig5"], {**env, "NUMBA_CACHE_DIR": str(cache)}, 3)
        rows += [row("cli_modulation_fig5_first_run", 1, first, "fresh NUMBA_CACHE_DIR: compiles its kernels",
                     "runs"),
                 row("cli_modulation_fig5_warm", 1, warm, "one-shot, cached kernels; target < 0.6 s", "runs")]
        first, _ = _wall([*cli, "workspace", "fig1a", "--grid", "200"], {**env, "NUMBA_CACHE_DIR": str(cache)})
        rows.append(row("cli_workspace_first_run", 1, first, "fresh cache for the grid kernels, grid 200", "runs"))
        new, _ = _wall([*cli, "workspace", "fig1a", "--grid", "2000"], env, 3)
        rows.append(row("cli_workspace_fig1a_2000", 2000**2, new, "end to end, warm cache"))
        if old_env is not None:
            old_mod, _ = _wall([*cli, "modulation", "fig5"], old_env, 3)
            old, _ = _wall([*cli, "workspace", "fig1a", "--grid", "2000"], old_env, 3)
            rows += [row("cli_modulation_fig5_old", 1, old_mod, f"one-shot, code of {OLD_COMMIT}", "runs"),
                     row("cli_workspace_fig1a_2000_old", 2000**2, old, f"end to end, code of {OLD_COMMIT}"),
                     ratio("ratio_cli_workspace_2000", old / new, "speed-up end to end, target >= 2")]
        for n in memory_grids:
            sec, peak = _wall([*cli, "workspace", "fig1a", "--grid", str(n)], env)
            rows.append(row(f"peak_rss_workspace_fig1a_{n}", n * n, sec,
                            f"peak RSS {peak / 1024:.0f} MB (targets: 8000 < 1024, 20000 < 4096)"))
            rows[-1]["peak_rss_mb"] = peak / 1024
    return rows
