"""Benchmark of the compiled kernels against the numpy code they replaced, in one run.

Rows (appended to ``reports/bench.csv`` by ``pipelines/bench.py``): grid classification,
workspace summary, multi-start equilibria, the modulation analysis and one optimiser
evaluation (the same point again, and a new design each call), each new next to old; the
new-design evaluation once more in its own process, taking turns with one on the code of
:data:`OLD_EVAL_COMMIT` (before the compiled continuation);
end-to-end CLI commands in subprocesses, taking turns with the old ones (run from a
``git archive`` of the commit before the kernels, :data:`OLD_COMMIT`) and with two floors
(``import numba``; numba with one cached one-line kernel), wall and CPU time; the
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
#: The last commit of ``main`` before the compiled continuation (the optimiser evaluation's "old").
OLD_EVAL_COMMIT = "83d1b90"

Row = dict[str, Any]


def best_time(fn: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    """Smallest wall time of ``repeat`` calls [s], and the last result."""
    best, out = np.inf, None
    for _ in range(repeat):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return best, out


def row(case: str, count: int, seconds: float, note: str, unit: str = "poses", cpu: float | None = None) -> Row:
    """A bench row; ``cpu``: CPU time of the same run [s] (user + system, every thread)."""
    rate = count / seconds if seconds > 0 else 0.0
    cpu_text = "" if cpu is None else f" (cpu {cpu * 1e3:.0f} ms)"
    print(f"{case:36s} {seconds * 1e3:10.2f} ms{cpu_text}  {rate:14.4g} {unit}/s  {note}")
    return {"case": case, "poses": count, "seconds": seconds, "poses_per_second": rate,
            "agreement_with_lp": "", "note": note, "peak_rss_mb": "",
            "cpu_seconds": "" if cpu is None else cpu}


def best_times(fn: Callable[[], Any], repeat: int) -> tuple[float, float]:
    """Smallest wall time and smallest CPU time (every thread) of ``repeat`` calls [s]."""
    wall, cpu = np.inf, np.inf
    for _ in range(repeat):
        start, start_cpu = time.perf_counter(), time.process_time()
        fn()
        wall, cpu = min(wall, time.perf_counter() - start), min(cpu, time.process_time() - start_cpu)
    return wall, cpu


def ratio(case: str, value: float, note: str) -> Row:
    print(f"{case:36s} {value:10.2f}x  {note}")
    return {"case": case, "poses": 0, "seconds": value, "poses_per_second": 0.0,
            "agreement_with_lp": "", "note": note, "peak_rss_mb": "", "cpu_seconds": ""}


class _NumpyBranch(legacy.PythonBranch):
    """The continuation in Python on the old numpy Newton."""

    newton = staticmethod(legacy.refine_equilibrium_numpy)


@contextmanager
def old_modulation() -> Iterator[None]:
    """``tdesign.modulation`` running on the old numpy Newton, its continuation in Python."""
    from scipy.optimize import brentq

    import tdesign.modulation as mod
    import tdesign.roots

    saved = (mod.equilibria, mod._Branch, tdesign.roots.brentq)
    mod.equilibria, mod._Branch, tdesign.roots.brentq = legacy.equilibria_numpy, _NumpyBranch, brentq
    try:
        yield
    finally:
        mod.equilibria, mod._Branch, tdesign.roots.brentq = saved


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


def in_process_rows(grid: int, eval_turns: int = 3) -> list[Row]:
    """The in-process rows; ``eval_turns`` turns of :func:`optimiser_side_by_side` (0: none)."""
    from tdesign.kinetostatics import equilibria
    from tdesign.modulation import modulation
    from tdesign.optimise import Bound, Problem
    from tdesign.optimise.problem import Space
    from tdesign.workspace import classify_grid, summarize

    fig1a, fig5 = BUILTIN_DESIGNS["fig1a"], BUILTIN_DESIGNS["fig5"]
    rows = []
    classify_grid(fig1a, 64)
    g = classify_grid(fig1a, grid)
    new, new_cpu = best_times(lambda: classify_grid(fig1a, grid), 9)
    old, ref = best_time(lambda: legacy.classify_grid_numpy(fig1a, grid), 3)
    same = "identical feasible set" if np.array_equal(g.feasible, ref) else "FEASIBLE SETS DIFFER"
    rows += [row(f"kernel_grid_{grid}", grid**2, new,
                 f"compiled, prange over rows, mirror rows written in the same pass, LP included; {same}; "
                 "target >= 5e8 poses/s", cpu=new_cpu),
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
    new, new_cpu = best_times(lambda: problem.evaluate(point), 9)
    rows.append(row("optimiser_eval_grid200", 1, new,
                    "fig5, workspace + modulation, the same point again (its 600-grid regions and Z cached); "
                    "target <= 15 ms", "evaluations", cpu=new_cpu))
    # what an optimiser meets: a new design every time (600-grid regions and Z computed)
    step = iter(range(1, 10_000))
    new, new_cpu = best_times(lambda: problem.evaluate((fig5.l0 * (1.0 + 1e-9 * next(step)), fig5.h1)), 9)
    rows.append(row("optimiser_eval_grid200_new_design", 1, new,
                    "fig5 moved by 1e-9 l0 each call: nothing cached; target <= 12 ms", "evaluations",
                    cpu=new_cpu))
    return rows + (optimiser_side_by_side(eval_turns) if eval_turns > 0 else [])


#: One process's best new-design optimiser evaluation of 40: wall and CPU time [s] (grid 200,
#: fig5 moved by 1e-9 l0 each call, so nothing is cached), after 5 to warm up.
_EVAL_PROBE = """
import time
from tdesign.design import BUILTIN_DESIGNS
from tdesign.optimise import Bound, Problem
from tdesign.optimise.problem import Space
fig5 = BUILTIN_DESIGNS["fig5"]
problem = Problem(Space(base=fig5, bounds=(Bound("l0", 0.005, 0.03), Bound("h1", 0.03, 0.09))), grid=200)
wall = cpu = float("inf")
for k in range(1, 46):
    point = (fig5.l0 * (1.0 + 1e-9 * k), fig5.h1)
    s, c = time.perf_counter(), time.process_time()
    problem.evaluate(point)
    if k > 5:
        wall, cpu = min(wall, time.perf_counter() - s), min(cpu, time.process_time() - c)
print(wall, cpu, problem.evaluate((fig5.l0 * 1.5e-9 + fig5.l0, fig5.h1)).metrics["modulation_range"])
"""


def optimiser_side_by_side(turns: int = 3) -> list[Row]:
    """The new-design evaluation on this tree and on :data:`OLD_EVAL_COMMIT` (a ``git
    archive`` of ``tdesign``), each in its own process, the two taking turns; best of each."""
    with tempfile.TemporaryDirectory() as tmp:
        try:
            archive = subprocess.run(["git", "-C", str(ROOT), "archive", OLD_EVAL_COMMIT, "tdesign"],
                                     check=True, capture_output=True).stdout
        except (OSError, subprocess.CalledProcessError):
            return []
        subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True)
        envs = {"new": {**os.environ, "PYTHONPATH": str(ROOT)}, "old": {**os.environ, "PYTHONPATH": tmp}}
        best = {name: (np.inf, np.inf, 0.0) for name in envs}
        for turn in range(turns + 1):  # the first turn compiles the old tree's kernels
            for name, env in envs.items():
                out = subprocess.run([sys.executable, "-c", _EVAL_PROBE], check=True, capture_output=True,
                                     text=True, env=env, cwd=tmp).stdout.split()
                wall, cpu, m = float(out[0]), float(out[1]), float(out[2])
                if turn:
                    best[name] = (min(best[name][0], wall), min(best[name][1], cpu), m)
    (new, new_cpu, m_new), (old, old_cpu, m_old) = best["new"], best["old"]
    same = f"M {m_new:.10g} (old {m_old:.10g})"
    return [row("optimiser_eval_new_design_turns", 1, new,
                f"as optimiser_eval_grid200_new_design, own process, taking turns with the old; {same}",
                "evaluations", cpu=new_cpu),
            row("optimiser_eval_new_design_old", 1, old, f"the same on the code of {OLD_EVAL_COMMIT}",
                "evaluations", cpu=old_cpu),
            ratio("ratio_optimiser_eval_new_design", old / new, "speed-up (wall), target: new <= 12 ms"),
            ratio("ratio_optimiser_eval_new_design_cpu", old_cpu / new_cpu, "speed-up (CPU time)")]


def _run(cmd: list[str], env: dict[str, str] | None = None) -> tuple[float, float, int]:
    """Wall time [s], CPU time (user + system) [s] and peak RSS [kB] of a command in a subprocess."""
    probe = ("import resource, subprocess, sys, time; s = time.perf_counter(); "
             "subprocess.run(sys.argv[1:], check=True, stdout=subprocess.DEVNULL); "
             "w = time.perf_counter() - s; r = resource.getrusage(resource.RUSAGE_CHILDREN); "
             "print(w, r.ru_utime + r.ru_stime, r.ru_maxrss)")
    out = subprocess.run([sys.executable, "-c", probe, *cmd], check=True, capture_output=True,
                         text=True, env=env, cwd=tempfile.gettempdir()).stdout.split()
    return float(out[0]), float(out[1]), int(out[2])


def _wall(cmd: list[str], env: dict[str, str] | None = None, repeat: int = 1) -> tuple[float, int]:
    """Smallest wall time [s] and largest peak RSS [kB] of a command run in a subprocess."""
    runs = [_run(cmd, env) for _ in range(repeat)]
    return min(r[0] for r in runs), max(r[2] for r in runs)


def _side_by_side(
    cmds: dict[str, tuple[list[str], dict[str, str] | None]], repeat: int
) -> dict[str, tuple[float, float]]:
    """Smallest wall and CPU time [s] of each command, the commands taking turns (a noisy
    machine then slows all of them alike)."""
    best = {name: (np.inf, np.inf) for name in cmds}
    for _ in range(repeat):
        for name, (cmd, env) in cmds.items():
            wall, cpu, _ = _run(cmd, env)
            best[name] = (min(best[name][0], wall), min(best[name][1], cpu))
    return best


#: A cached kernel of one line, run once: numba's import, its start-up and one kernel load.
_ONE_KERNEL = ("import numpy as np; from tdesign.kernels.grid import undecided; "
               "undecided(np.zeros((1, 1), dtype=np.uint8), np.zeros(1, dtype=np.int64))")


def _old_tree(where: Path) -> dict[str, str] | None:
    """Environment running the code of :data:`OLD_COMMIT`, or None without git."""
    try:
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", OLD_COMMIT, "tdesign"],
                                 check=True, capture_output=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    subprocess.run(["tar", "-x", "-C", str(where)], input=archive, check=True)
    return {**os.environ, "PYTHONPATH": str(where)}


def subprocess_rows(memory_grids: list[int], repeat: int = 3) -> list[Row]:
    """CLI rows; the warm commands run ``repeat`` times each, taking turns (best of them)."""
    cli = [sys.executable, "-m", "tdesign.cli"]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        old_env = _old_tree(Path(tmp))
        env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
        cache = Path(tmp) / "numba-cache"
        cached = {**env, "NUMBA_CACHE_DIR": str(cache)}
        first, _ = _wall([*cli, "modulation", "fig5"], cached)
        rows.append(row("cli_modulation_fig5_first_run", 1, first, "fresh NUMBA_CACHE_DIR: compiles its kernels",
                        "runs"))
        first, _ = _wall([*cli, "workspace", "fig1a", "--grid", "200"], cached)
        rows.append(row("cli_workspace_first_run", 1, first, "fresh cache for the grid kernels, grid 200", "runs"))
        # warm runs in the package's own cache, the commands taking turns
        turns: dict[str, tuple[list[str], dict[str, str] | None]] = {
            "modulation": ([*cli, "modulation", "fig5"], env),
            "workspace": ([*cli, "workspace", "fig1a", "--grid", "2000"], env),
            "numba_import": ([sys.executable, "-c", "import numba"], env),
            "one_kernel": ([sys.executable, "-c", _ONE_KERNEL], env),
            "designs": ([*cli, "designs"], env),
        }
        if old_env is not None:
            turns["modulation_old"] = ([*cli, "modulation", "fig5"], old_env)
            turns["workspace_old"] = ([*cli, "workspace", "fig1a", "--grid", "2000"], old_env)
        _side_by_side(turns, 1)  # compiles what the package cache does not hold yet
        t = _side_by_side(turns, repeat)
        rows += [
            row("cli_modulation_fig5_warm", 1, t["modulation"][0], "one-shot, cached kernels; target < 0.6 s",
                "runs", cpu=t["modulation"][1]),
            row("cli_workspace_fig1a_2000", 2000**2, t["workspace"][0], "end to end, warm cache",
                cpu=t["workspace"][1]),
            row("floor_python_import_numba", 1, t["numba_import"][0], "python -c 'import numba'", "runs",
                cpu=t["numba_import"][1]),
            row("floor_numba_one_kernel", 1, t["one_kernel"][0],
                "import numba, its start-up and one cached one-line kernel: the floor of any command "
                "that runs a kernel", "runs", cpu=t["one_kernel"][1]),
            row("floor_cli_designs", 1, t["designs"][0], "tdesign designs: Python, typer and the CLI, no numba",
                "runs", cpu=t["designs"][1]),
        ]
        if old_env is not None:
            rows += [row("cli_modulation_fig5_old", 1, t["modulation_old"][0], f"one-shot, code of {OLD_COMMIT}",
                         "runs", cpu=t["modulation_old"][1]),
                     row("cli_workspace_fig1a_2000_old", 2000**2, t["workspace_old"][0],
                         f"end to end, code of {OLD_COMMIT}", cpu=t["workspace_old"][1]),
                     ratio("ratio_cli_workspace_2000", t["workspace_old"][0] / t["workspace"][0],
                           "speed-up end to end (wall), target >= 2"),
                     ratio("ratio_cli_workspace_2000_cpu", t["workspace_old"][1] / t["workspace"][1],
                           "speed-up end to end (CPU time)")]
        for n in memory_grids:
            sec, peak = _wall([*cli, "workspace", "fig1a", "--grid", str(n)], env)
            rows.append(row(f"peak_rss_workspace_fig1a_{n}", n * n, sec,
                            f"peak RSS {peak / 1024:.0f} MB (targets: 8000 < 1024, 20000 < 4096)"))
            rows[-1]["peak_rss_mb"] = peak / 1024
    return rows
