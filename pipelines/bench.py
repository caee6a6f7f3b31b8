"""Benchmark of the feasibility paths, measured side by side in one run.

Writes ``reports/bench.csv``: poses per second of a naive per-pose cvxpy loop, a
parametrised cvxpy problem, a direct Clarabel loop, the batched LP, the closed form
and ``auto`` on the same random poses; ``auto`` on a 2000 x 2000 grid; the capacity-margin
map (joint and plane, :mod:`tdesign.wrench`) at 1200 beside the static maps; the agreement
of each path with the batched LP; the closed form's time over the sin/cos floor; and the
wall time of a 512-sample tolerance study of fig5 (``--robustness-samples``); wall time of
the default optimisation spec (``examples/optimise.toml``, its Pareto sweep included) on 2
workers.

Then the rows of :mod:`bench_kernels` (compiled kernels next to the numpy code they
replaced, CLI wall times, first-run compile time, peak memory).

Usage: ``python pipelines/bench.py [--out reports/bench.csv] [--poses N] [--kernels-only]
[--no-optimise] [--cli-repeat N]``
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from bench_kernels import best_time, in_process_rows, subprocess_rows
from bench_stack import stack_rows
from bench_stack_elastic import stack_elastic_rows

from tdesign.design import BUILTIN_DESIGNS, Design
from tdesign.io import provenance, write_csv
from tdesign.lp import feasibility
from tdesign.statics import gravity_wrench, wrench_matrix
from tdesign.workspace import cartesian_workspace, classify_grid, classify_poses
from tdesign.wrench.maps import capacity_map


def cvxpy_naive(design: Design, theta: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """What a cvxpy user writes: a new problem for every pose."""
    import cvxpy as cp

    w_all = wrench_matrix(design, theta, phi)
    out = np.zeros(theta.size, dtype=bool)
    for k in range(theta.size):
        t = cp.Variable(3)
        cons = [w_all[k] @ t + gravity_wrench(design) == 0, t >= design.t_min, t <= design.t_max]
        prob = cp.Problem(cp.Minimize(0), cons)
        prob.solve(solver=cp.CLARABEL)
        out[k] = prob.status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE)
    return out


def cvxpy_parametrised(design: Design, theta: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """One parametrised cvxpy problem, re-solved per pose."""
    import cvxpy as cp

    w_all = wrench_matrix(design, theta, phi)
    w = cp.Parameter((3, 3))
    t = cp.Variable(3)
    cons = [w @ t + gravity_wrench(design) == 0, t >= design.t_min, t <= design.t_max]
    prob = cp.Problem(cp.Minimize(0), cons)
    out = np.zeros(theta.size, dtype=bool)
    for k in range(theta.size):
        w.value = w_all[k]
        prob.solve(solver=cp.CLARABEL)
        out[k] = prob.status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE)
    return out


def robustness_seconds(samples: int, grid: int, workers: int) -> float:
    """Wall time of a tolerance study of fig5 (every length +-0.1 mm, payload +-5 g; workspace and
    modulation metrics) run as a sweep [s]."""
    import tempfile
    import time

    from tdesign.robustness import RobustnessSpec, robustness_plan
    from tdesign.sweep_run import run_sweep
    from tdesign.tolerance import Tolerance

    table = (*(Tolerance(n, 1e-4) for n in ("b0", "b1", "h0", "h1", "l0")), Tolerance("mass", 5e-3))
    plan = robustness_plan(RobustnessSpec(tolerances=table, samples=samples, grid=grid),
                           BUILTIN_DESIGNS["fig5"])
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        run_sweep(plan, Path(tmp) / "robustness.csv", workers=workers)
        return time.perf_counter() - start


def _table(rows: list[dict[str, object]]) -> pd.DataFrame:
    """The rows as one table; a figure a row does not measure is an empty cell, not NaN."""
    keys = list(dict.fromkeys(k for r in rows for k in r))
    return pd.DataFrame([{k: r.get(k, "") for k in keys} for r in rows], columns=keys)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("reports/bench.csv"))
    parser.add_argument("--poses", type=int, default=2000, help="random poses for the LP paths")
    parser.add_argument("--fast-poses", type=int, default=4_000_000, help="poses for closed form")
    parser.add_argument("--grid", type=int, default=2000)
    parser.add_argument("--capacity-grid", type=int, default=1200, help="grid of the capacity-map row")
    parser.add_argument("--robustness-samples", type=int, default=512,
                        help="samples of the fig5 tolerance study at grid 300 on 2 workers (0: skip)")
    parser.add_argument("--memory-grids", default="2000,8000,20000",
                        help="grids of the peak-memory rows (comma separated; empty for none)")
    parser.add_argument("--cli-repeat", type=int, default=3, help="runs of each warm CLI command (best taken)")
    parser.add_argument("--eval-turns", type=int, default=3,
                        help="turns of the new-design optimiser evaluation against the old code (0: none)")
    parser.add_argument("--kernels-only", action="store_true", help="only the compiled-kernel rows")
    parser.add_argument("--no-optimise", action="store_true", help="skip the optimisation row")
    parser.add_argument("--stack-work", type=float, default=None,
                        help="work budget of the certified s2 row (default: the certifier's own)")
    args = parser.parse_args()
    kernel_rows = in_process_rows(args.grid, args.eval_turns)
    kernel_rows += stack_rows(args.grid)
    kernel_rows += stack_elastic_rows()
    kernel_rows += subprocess_rows([int(g) for g in args.memory_grids.split(",") if g], args.cli_repeat)
    if args.kernels_only:
        write_csv(args.out, _table(kernel_rows), provenance(BUILTIN_DESIGNS["fig1a"], "bench"))
        return

    design = BUILTIN_DESIGNS["fig1a"]
    rng = np.random.default_rng(20261211)
    theta, phi = rng.uniform(-np.pi, np.pi, (2, args.fast_poses))
    n_lp = args.poses
    th_lp, ph_lp = theta[:n_lp], phi[:n_lp]
    n_cvx = max(50, n_lp // 10)

    reference = feasibility(design, th_lp, ph_lp).feasible
    rows: list[dict[str, Any]] = []

    def record(case: str, poses: int, seconds: float, agree: float | None, note: str) -> None:
        rows.append({
            "case": case, "poses": poses, "seconds": seconds,
            "poses_per_second": poses / seconds,
            "agreement_with_lp": "" if agree is None else f"{agree:.6f}", "note": note,
        })
        print(f"{case:28s} {poses / seconds:14.0f} poses/s  ({seconds:.4f} s)")

    sec, out = best_time(lambda: cvxpy_naive(design, th_lp[:n_cvx], ph_lp[:n_cvx]), 1)
    agree = float(np.mean(out == reference[:n_cvx]))
    record("cvxpy_naive_loop", n_cvx, sec, agree, "new cvxpy problem per pose")
    sec, out = best_time(lambda: cvxpy_parametrised(design, th_lp[:n_cvx], ph_lp[:n_cvx]), 1)
    agree = float(np.mean(out == reference[:n_cvx]))
    record("cvxpy_parametrised_loop", n_cvx, sec, agree, "cp.Parameter re-solved per pose")
    sec, res = best_time(lambda: feasibility(design, th_lp, ph_lp, batch=1), 1)
    record("clarabel_loop", n_lp, sec, float(np.mean(res.feasible == reference)), "one Clarabel problem per pose")
    loop_rate = n_lp / sec
    sec, res = best_time(lambda: feasibility(design, th_lp, ph_lp), 3)
    record("lp_batched", n_lp, sec, 1.0, "block-diagonal Clarabel problems (tdesign.lp.feasibility)")
    batched_rate = n_lp / sec

    n_fast = theta.size
    sec_floor, _ = best_time(lambda: (np.sin(theta), np.cos(theta), np.sin(phi), np.cos(phi)), 5)
    record("sincos_floor", n_fast, sec_floor, None, "np.sin and np.cos of both angles only")
    sec_cf, out = best_time(lambda: classify_poses(design, theta, phi, "closed-form"), 5)
    record("closed_form", n_fast, sec_cf, float(np.mean(out[:n_lp] == reference)), "random poses")
    sec, out = best_time(lambda: classify_poses(design, theta, phi, "auto"), 5)
    record("auto", n_fast, sec, float(np.mean(out[:n_lp] == reference)), "random poses")
    sec, grid = best_time(lambda: classify_grid(design, args.grid, "auto"), 5)
    record(f"auto_grid_{args.grid}", args.grid**2, grid.seconds, None, "classify_seconds of a grid")

    # Capacity margin map (joint grid + plane of P) against the static maps of the same size.
    n_cap = args.capacity_grid
    sec_cap, cmap = best_time(lambda: capacity_map(design, n_cap), 3)
    record(f"capacity_map_{n_cap}", 2 * n_cap**2, sec_cap, None,
           f"tdesign.wrench.maps.capacity_map, joint and plane, {cmap.lp_poses} poses by Clarabel; target < 2 s")
    sec_static, _ = best_time(lambda: (classify_grid(design, n_cap), cartesian_workspace(design, n_cap)), 3)
    record(f"static_maps_{n_cap}", 2 * n_cap**2, sec_static, None, "classify_grid + cartesian_workspace")
    rows.append({"case": "ratio_capacity_map_over_static_maps", "poses": 2 * n_cap**2,
                 "seconds": sec_cap / sec_static, "poses_per_second": 0.0, "agreement_with_lp": "",
                 "note": "same grids, one run"})

    from tdesign.certified.branch import certify
    from tdesign.certified.enclosure import ParamBox

    for precision in (1e-3, 1e-4):
        sec, work = best_time(lambda p=precision: certify(ParamBox.from_design(design), p), 1)
        rows.append({"case": f"certified_{precision:.0e}", "poses": int(work.boxes.x0.size), "seconds": sec,
                     "poses_per_second": work.boxes.x0.size / sec, "agreement_with_lp": "",
                     "note": f"boxes; (outer - inner) / inner = {work.relative_gap:.3e}, proven trigonometry "
                             "and polygons; target <= 1e-4 in < 5 s"})
        print(f"certified {precision:.0e}: {sec:.2f} s, gap {work.relative_gap:.3e}, {work.boxes.x0.size} boxes")

    from tdesign.certified.indeterminate import certify_indeterminate
    from tdesign.certified.robust import LENGTH_FIELDS, param_box
    from tdesign.regions import indeterminate_poses

    poses = [(z.theta, z.phi) for z in indeterminate_poses(design)]
    sec, zeros = best_time(lambda: certify_indeterminate(ParamBox.from_design(design), poses), 1)
    rows.append({"case": "certified_indeterminate", "poses": zeros.count, "seconds": sec,
                 "poses_per_second": zeros.count / sec, "agreement_with_lp": "",
                 "note": f"Krawczyk boxes and the torus proven free elsewhere; count proven {zeros.proven}, "
                         f"widest box {zeros.widths_rad.max():.1e} rad"})
    robust_box = param_box(design, dict.fromkeys(LENGTH_FIELDS, 1e-4))
    sec, rob = best_time(lambda: certify(robust_box, 1e-3, max_level=8), 1)
    rows.append({"case": "certified_robust_0.1mm", "poses": int(rob.boxes.x0.size), "seconds": sec,
                 "poses_per_second": rob.boxes.x0.size / sec, "agreement_with_lp": "",
                 "note": f"boxes; robust set in [{rob.inner_rad2:.5f}, {rob.robust_outer_rad2:.5f}] rad^2, "
                         f"gap {(rob.robust_outer_rad2 - rob.inner_rad2) / rob.inner_rad2:.2e}, target <= 5e-3"})

    from tdesign.certified.stack import certified_stack
    from tdesign.stack import BUILTIN_STACKS

    cert_s2 = certified_stack(BUILTIN_STACKS["s2"], 5e-2, work=args.stack_work)
    cells = int(np.prod(cert_s2.resolution[:2])) * cert_s2.resolution[2] ** 2  # boxes T x F x B
    curve = "; ".join(f"{'x'.join(map(str, h['resolution']))}: gap "
                      f"{(h['outer_fraction'] - h['inner_fraction']) / h['inner_fraction']:.3g} in {h['seconds']:.2f} s"
                      for h in cert_s2.history if h["inner_fraction"] > 0)
    rows.append({"case": "certified_s2_4torus", "poses": cells, "seconds": cert_s2.seconds,
                 "poses_per_second": cells / cert_s2.seconds, "agreement_with_lp": "",
                 "note": f"4-D boxes of the last level; share in [{cert_s2.inner_fraction:.5f}, "
                         f"{cert_s2.outer_fraction:.5f}], gap {cert_s2.relative_gap:.3g} "
                         f"(target <= 5e-2 in < 60 s; work budget {args.stack_work or 'default'}; resolution "
                         f"{'x'.join(map(str, cert_s2.resolution))}: module 2's undecided pairs bisected "
                         f"{cert_s2.resolution[3]} times, module 1 on {cert_s2.resolution[4]} x "
                         f"{cert_s2.resolution[5]} parts of each box); "
                         f"per level {curve}"})
    print(f"certified s2: {cert_s2.seconds:.2f} s, gap {cert_s2.relative_gap:.3g}")

    rows.append({"case": "ratio_closed_form_over_floor", "poses": n_fast, "seconds": sec_cf / sec_floor,
                 "poses_per_second": 0.0, "agreement_with_lp": "", "note": "target <= 2.5"})
    rows.append({"case": "ratio_lp_batched_over_clarabel_loop", "poses": n_lp,
                 "seconds": batched_rate / loop_rate, "poses_per_second": 0.0,
                 "agreement_with_lp": "", "note": "speed-up, target >= 3"})
    if args.robustness_samples > 0:
        sec = robustness_seconds(args.robustness_samples, 300, 2)
        rows.append({"case": f"robustness_fig5_{args.robustness_samples}_grid300_workers2",
                     "poses": args.robustness_samples, "seconds": sec,
                     "poses_per_second": args.robustness_samples / sec, "agreement_with_lp": "",
                     "note": "samples (designs, not poses) of a tolerance study, workspace + modulation; "
                             "target < 30 s"})
        print(f"robustness: {args.robustness_samples} samples in {sec:.1f} s")
    if not args.no_optimise:
        from tdesign.optimise import SENSITIVITY_STEPS, optimise, parse_spec

        spec_path = Path(__file__).resolve().parents[1] / "examples" / "optimise.toml"
        spec = parse_spec(spec_path.read_text(encoding="utf-8"), source=str(spec_path))
        result = optimise(spec, BUILTIN_DESIGNS[spec.base], workers=2)
        n_sens = 1 + 2 * len(SENSITIVITY_STEPS) * len(result.sensitivity) if result.sensitivity else 0
        n_eval = len(result.history) + n_sens
        rows.append({"case": "optimise_default_spec", "poses": n_eval, "seconds": result.seconds,
                     "poses_per_second": n_eval / result.seconds, "agreement_with_lp": "",
                     "note": f"examples/optimise.toml with its Pareto sweep, 2 workers; "
                             f"poses = design evaluations; front {len(result.front)}; target < 180 s"})
        print(f"optimise default spec: {result.seconds:.1f} s for {n_eval} evaluations")
        spec_path = spec_path.with_name("optimise_service.toml")
        spec = parse_spec(spec_path.read_text(encoding="utf-8"), source=str(spec_path))
        result = optimise(spec, BUILTIN_DESIGNS[spec.base], workers=2)
        n_eval = len(result.history)
        rows.append({"case": "optimise_service_spec", "poses": n_eval, "seconds": result.seconds,
                     "poses_per_second": n_eval / result.seconds, "agreement_with_lp": "",
                     "note": f"examples/optimise_service.toml (k_floor, load) with its front, 2 workers; "
                             f"poses = search evaluations (sensitivities and refinement included in "
                             f"seconds); front {len(result.front)}; converged {result.converged}; "
                             f"target < 180 s"})
        print(f"optimise service spec: {result.seconds:.1f} s for {n_eval} evaluations")
    frame = _table(rows + kernel_rows)
    write_csv(args.out, frame, provenance(design, "bench", machine_cores=2))
    print(f"closed form / floor = {sec_cf / sec_floor:.2f}; "
          f"batched LP / Clarabel loop = {batched_rate / loop_rate:.1f}x")


if __name__ == "__main__":
    main()
