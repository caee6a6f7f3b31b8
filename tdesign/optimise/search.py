"""The search: seeded differential evolution, a Nelder-Mead polish, and the orchestration.

Every evaluation goes through one map-like callable in the parent (:class:`_Recorder`)
which evaluates a batch on a process pool (or, with one worker, here) and records it in
order, so the history and the result are identical for the same seed whatever the
number of workers.
"""

from __future__ import annotations

import functools
import itertools
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import replace
from typing import Any

import numpy as np

from tdesign.design import Design
from tdesign.errors import InputError, RunAborted
from tdesign.metrics import metric_names
from tdesign.optimise.analysis import (
    BINDING_RTOL,
    SENSITIVITY_STEP,
    active_set,
    pinned_to_bounds,
    sensitivity_analysis,
)
from tdesign.optimise.convergence import FirstOrder, first_order
from tdesign.optimise.journal import EvaluationJournal
from tdesign.optimise.pareto import anchor_problem, epsilon_problems, front, widest_gap
from tdesign.optimise.problem import EXTRA_KEYS, INFEASIBLE_OFFSET, Evaluation, Problem
from tdesign.optimise.result import OptimiseResult
from tdesign.optimise.spec import GEOMETRY, OBJECTIVES, OptimiseSpec, Pareto

__all__ = ["Progress", "optimise"]

Progress = Callable[[dict[str, Any]], None]

#: Stages whose evaluations are candidates (the sensitivity points are not).
_SEARCH_STAGES = ("de", "polish", "refine")


def _evaluate_point(problem: Problem, x: Sequence[float]) -> Evaluation:
    return problem.evaluate(x)


class _Recorder:
    """Map-like callable for DE: evaluates a batch on the pool and records it, in order.

    DE hands over its wrapped objective; the recorder evaluates the same problem
    through :meth:`Problem.evaluate` instead, to keep the metrics of every point.
    """

    def __init__(
        self, pool: Executor | None, history: list[dict[str, Any]], progress: Progress | None,
        journal: EvaluationJournal | None = None,
    ) -> None:
        self.journal = journal
        self.pool = pool
        self.history = history
        self.progress = progress
        self.problem: Problem | None = None
        self.run = 0
        self.stage = "de"
        self.batch = 0
        self.best: dict[str, Any] | None = None

    def start(self, problem: Problem, run: int, stage: str) -> None:
        self.problem, self.run, self.stage, self.batch = problem, run, stage, 0
        self.best = None

    def map(self, func: Callable[..., Any], *iterables: Iterable[Any]) -> list[Any]:
        """``map`` on the pool (in order), or here with one worker."""
        args = [list(it) for it in iterables]
        if self.pool is None or len(args[0]) < 2:
            return list(map(func, *args))
        try:
            return list(self.pool.map(func, *args))
        except BrokenProcessPool:
            raise RunAborted(
                "a worker process died (killed or out of memory); no result was written"
            ) from None

    def evaluate(self, points: Sequence[Sequence[float]]) -> list[Evaluation]:
        problem = self.problem
        assert problem is not None
        pts = [tuple(float(v) for v in p) for p in points]
        first = len(self.history)
        known: list[Evaluation | None] = [None] * len(pts)
        if self.journal is not None:
            known = [self.journal.lookup(first + i, p) for i, p in enumerate(pts)]
        todo = [p for p, k in zip(pts, known, strict=True) if k is None]
        fresh = iter(self.map(_evaluate_point, [problem] * len(todo), todo) if todo else [])
        results: list[Evaluation] = [k if k is not None else next(fresh) for k in known]
        if self.journal is not None:
            for i, (r, k) in enumerate(zip(results, known, strict=True)):
                if k is None:
                    self.journal.record(first + i, r)
        for r in results:
            row = _history_row(problem, r, self.run, self.stage, self.batch, len(self.history))
            self.history.append(row)
            if self.best is None or r.objective < self.best["score"]:
                self.best = row
        if self.progress is not None and self.best is not None:
            self.progress({
                "run": self.run,
                "stage": self.stage,
                "generation": self.batch,
                "evaluations": len(self.history),
                "best": dict(self.best),
                "objective": problem.objective,
            })
        self.batch += 1
        return results

    def __call__(self, func: Any, iterable: Iterable[Any]) -> list[float]:
        return [r.objective for r in self.evaluate(list(iterable))]


def _history_row(
    problem: Problem, r: Evaluation, run: int, stage: str, batch: int, index: int
) -> dict[str, Any]:
    level = problem.epsilon[1] if problem.epsilon is not None else 0.0
    key = "robust_value" if problem.robust is not None else OBJECTIVES[problem.objective]
    return {
        "evaluation": index,
        "run": run,
        "epsilon": level,
        "maximise": OBJECTIVES[problem.objective],
        "stage": stage,
        "generation": batch,
        **problem.space.geometry(r.x),
        "objective": float(r.metrics.get(key, 0.0)),
        "score": r.objective,
        "feasible": r.feasible,
        "violation": r.violation,
        **r.metrics,
    }


def _unit(problem: Problem, x: Sequence[float]) -> np.ndarray[Any, np.dtype[np.float64]]:
    lo = np.array([b.low for b in problem.bounds])
    width = np.array([b.width for b in problem.bounds])
    return np.asarray((np.asarray(x, dtype=float) - lo) / width, dtype=float)


def _scaled(problem: Problem, u: Iterable[float]) -> tuple[float, ...]:
    return tuple(
        float(min(b.high, max(b.low, b.low + float(v) * b.width)))
        for b, v in zip(problem.bounds, u, strict=True)
    )


def _population(
    problem: Problem, size: int, rng: np.random.Generator, seeds: Sequence[Sequence[float]]
) -> np.ndarray[Any, np.dtype[np.float64]]:
    """DE's first generation: a Latin hypercube of ``size`` points whose first rows are
    replaced by ``seeds`` (at most half of it) [m]."""
    from scipy.stats import qmc

    unit = qmc.LatinHypercube(d=len(problem.bounds), rng=rng).random(size)
    for i, x in enumerate(seeds[: size // 2]):
        unit[i] = np.clip(_unit(problem, x), 0.0, 1.0)
    lo = np.array([b.low for b in problem.bounds])
    width = np.array([b.width for b in problem.bounds])
    return np.asarray(lo + unit * width, dtype=float)


def _seeds(problem: Problem, history: Sequence[dict[str, Any]]) -> list[tuple[float, ...]]:
    """Distinct earlier search points, best first under ``problem``'s score (feasible ones
    by their objective, then the least violating)."""
    ranked = sorted((_rescore(problem, r)[0], r["evaluation"]) for r in history
                    if r["stage"] in _SEARCH_STAGES)
    out: dict[tuple[float, ...], None] = {}
    for _obj, i in ranked:
        out.setdefault(tuple(float(history[i][n]) for n in problem.names), None)
    return list(out)


def _run(
    problem: Problem, spec: OptimiseSpec, recorder: _Recorder, run: int,
    x0: Sequence[float] | None = None, seeds: Sequence[Sequence[float]] = (),
) -> None:
    """One DE + polish run from DE's Latin hypercube holding ``x0`` or, with ``seeds``,
    from one whose first half are those; every evaluation lands in the history."""
    from scipy.optimize import differential_evolution, minimize

    s = spec.search
    recorder.start(problem, run, "de")
    bounds = [(b.low, b.high) for b in problem.bounds]
    rng = np.random.default_rng(spec.seed + run)
    size = max(5, s.popsize * len(bounds))  # as scipy sizes it
    init: Any = _population(problem, size, rng, seeds) if seeds else "latinhypercube"
    differential_evolution(
        problem,
        bounds,
        strategy="best1bin",
        maxiter=s.maxiter,
        popsize=s.popsize,
        tol=s.tol,
        mutation=s.mutation if s.mutation[0] < s.mutation[1] else s.mutation[0],
        recombination=s.recombination,
        rng=rng,
        polish=False,
        init=init,
        updating="deferred",
        workers=recorder,
        x0=None if x0 is None or seeds else np.asarray(x0, dtype=float),
    )
    if not s.polish:
        return
    recorder.start(problem, run, "polish")
    rows = [r for r in recorder.history if r["run"] == run]
    best = min(rows, key=lambda r: r["score"])
    start = tuple(float(best[n]) for n in problem.names)
    if best["score"] >= INFEASIBLE_OFFSET:
        return  # nothing feasible to polish

    def unit_objective(u: np.ndarray[Any, np.dtype[np.float64]]) -> float:
        return recorder.evaluate([_scaled(problem, u)])[0].objective

    u0 = np.clip(_unit(problem, start), 0.0, 1.0)
    n = len(u0)
    simplex = np.repeat(u0[None, :], n + 1, axis=0)
    h = s.polish_step
    for i in range(n):
        simplex[i + 1, i] += h if u0[i] + h <= 1.0 else -h
    minimize(
        unit_objective,
        u0,
        method="Nelder-Mead",
        bounds=[(0.0, 1.0)] * n,
        options={
            "maxfev": s.polish_maxfev, "initial_simplex": simplex, "xatol": 1e-4, "fatol": 1e-6,
        },
    )


def _space_limits(problem: Problem, x: Sequence[float], step: float) -> list[tuple[str, Any]]:
    """The limits of the search space a move of ``step`` (relative) in the parameters can
    cross from ``x``, each with its outward normal in ``ln p`` (``normal . v > 0`` crosses):
    a parameter's bounds, the derived fields' bounds, the envelope's width."""
    space = problem.space
    # (key, field, bound, sign): margin = sign * (field value - bound), the field searched,
    # derived or the width max(b0, b1)
    items: list[tuple[str, str, float, float]] = []
    for b in (*problem.bounds, *space.derived):
        items.append((b.low_key or f"params.{b.name}.min", b.name, b.low, 1.0))
        items.append((b.high_key or f"params.{b.name}.max", b.name, b.high, -1.0))
    if space.width_max is not None:
        items.append(("envelope.width_max", "width", space.width_max, -1.0))

    def field_value(p: Sequence[float], name: str) -> float:
        g = space.geometry(p)
        return max(g["b0"], g["b1"]) if name == "width" else g[name]

    def margin(p: Sequence[float], item: tuple[str, str, float, float]) -> float:
        return item[3] * (field_value(p, item[1]) - item[2])

    margins = {item[0]: functools.partial(margin, item=item) for item in items}
    eps = 1e-7
    out = []
    for name, g in margins.items():
        at = g(x)
        grad = np.empty(len(x))
        for i in range(len(x)):
            p = list(x)
            p[i] *= 1.0 + eps
            grad[i] = (g(p) - at) / eps
        if at <= step * float(np.abs(grad).sum()):
            out.append((name, -grad / max(float(np.abs(grad).max()), 1e-300)))
    return out


def _blocked_at(problem: Problem, x: Sequence[float], name: str, side: str, step: float) -> str:
    """The limit the move ``p (1 +- step)`` of one parameter crosses: a bound of the search
    box, a derived bound, the envelope's width (by their keys), a constraint of the spec or
    the modulation's status (named with the move); ``""`` when the moved design is feasible."""
    i = problem.names.index(name)
    p = [float(v) for v in x]
    p[i] *= 1.0 + step if side == "up" else 1.0 - step
    b = problem.bounds[i]
    if p[i] > b.high:
        return b.high_key or f"params.{name}.max"
    if p[i] < b.low:
        return b.low_key or f"params.{name}.min"
    space = problem.space
    g = space.geometry(p)
    for d in space.derived:
        if g[d.name] < d.low:
            return d.low_key or f"{d.name}.min"
        if g[d.name] > d.high:
            return d.high_key or f"{d.name}.max"
    if space.width_max is not None and max(g["b0"], g["b1"]) > space.width_max:
        return "envelope.width_max"
    ev = problem.evaluate(p)
    if ev.feasible:
        return ""
    status = str(ev.metrics.get("modulation_status", ""))
    move = f" ({name} {side})"
    if status != "ok":
        return f"modulation_status: {status}{move}"
    for c in problem.constraints:
        if c.margin(float(ev.metrics[c.metric])) < 0.0:
            return f"constraints.{c.key}{move}"
    if problem.epsilon is not None:
        return f"pareto.{problem.epsilon[0]}{move}"
    return f"infeasible{move}"


def _refine(
    problem: Problem, spec: OptimiseSpec, recorder: _Recorder, run: int, x: Sequence[float],
    free: Sequence[int],
) -> None:
    """A bounded Nelder-Mead on the parameters ``free`` (the others held), from ``x``, with
    ``polish_maxfev`` evaluations and a simplex a fifth of the polish's."""
    from scipy.optimize import minimize

    recorder.start(problem, run, "refine")
    u_all = np.clip(_unit(problem, x), 0.0, 1.0)

    def point(u: np.ndarray[Any, np.dtype[np.float64]]) -> tuple[float, ...]:
        full = u_all.copy()
        full[list(free)] = u
        return _scaled(problem, full)

    def unit_objective(u: np.ndarray[Any, np.dtype[np.float64]]) -> float:
        return recorder.evaluate([point(u)])[0].objective

    u0 = u_all[list(free)]
    n = len(u0)
    h = spec.search.polish_step / 5.0
    simplex = np.repeat(u0[None, :], n + 1, axis=0)
    for i in range(n):
        simplex[i + 1, i] += h if u0[i] + h <= 1.0 else -h
    minimize(unit_objective, u0, method="Nelder-Mead", bounds=[(0.0, 1.0)] * n,
             options={"maxfev": spec.search.polish_maxfev, "initial_simplex": simplex,
                      "xatol": 1e-5, "fatol": 1e-7})


def _rescore(problem: Problem, row: dict[str, Any]) -> tuple[float, bool, float]:
    """Score of a history row under ``problem`` (a point never evaluated keeps its own)."""
    status = str(row["modulation_status"])
    if status == "outside_envelope" or status.startswith("error"):
        return float(row["score"]), False, float(row["violation"])
    return problem.score(row)


def _spread(
    problem: Problem, pareto: Pareto, history: list[dict[str, Any]],
    search: Callable[[Problem], None],
) -> None:
    """Spread levels: search the second anchor, then ``pareto.count`` runs, each splitting
    the widest gap of the front so far (none when nothing is feasible)."""
    first, second = OBJECTIVES[problem.objective], OBJECTIVES[pareto.objective]

    def current() -> list[dict[str, Any]]:
        rows = [{**r, "feasible": _rescore(problem, r)[1]} for r in history
                if r["stage"] in _SEARCH_STAGES]
        return front(rows, first, second)

    if not current():
        return
    search(anchor_problem(problem, pareto))
    closed: set[tuple[int, int]] = set()
    for _ in range(pareto.count):
        gap = widest_gap(current(), first, second, closed)
        if gap is None:
            return
        search(replace(problem, epsilon=(pareto.objective, gap[1])))
        ends = [int(r["evaluation"]) for r in current()]
        pairs = set(itertools.pairwise(ends))
        if gap[0] in pairs:  # the run found nothing inside the gap
            closed.add(gap[0])


def _sensitivity_metrics(spec: OptimiseSpec) -> tuple[str, ...]:
    keys = [OBJECTIVES[spec.objective], "modulation_range", "k_perp_max", "k_perp_lo"]
    if spec.pareto is not None:
        keys.insert(1, OBJECTIVES[spec.pareto.objective])
    return tuple(dict.fromkeys(keys))


def optimise(
    spec: OptimiseSpec,
    base: Design,
    workers: int | None = None,
    seed: int | None = None,
    progress: Progress | None = None,
    sensitivity: bool = True,
    journal: EvaluationJournal | None = None,
) -> OptimiseResult:
    """Search the geometry of ``spec`` for the best feasible design.

    Parameters
    ----------
    spec : OptimiseSpec
    base : Design
        The resolved ``spec.base``: every field not searched comes from it (the spec's
        ``mass``, ``t_min``, ``t_max`` replace its own).
    workers : int, optional
        Processes evaluating each DE generation (default ``spec.workers``, else 1); the
        result does not depend on it.
    seed : int, optional
        Overrides ``spec.seed``.
    progress : callable, optional
        Called after every batch (DE generation or polish step) with a dict: ``run``,
        ``stage``, ``generation``, ``evaluations``, ``best`` (history row), ``objective``.
    sensitivity : bool
        Also compute the sensitivities at the optimum (``1 + 6 n`` more evaluations:
        :func:`~tdesign.optimise.analysis.sensitivity_analysis`), then the first-order
        check and, while it fails, local refinements (``search.refine_rounds``).
    journal : EvaluationJournal, optional
        Record every search evaluation, and take those it already holds (resume).

    Returns
    -------
    OptimiseResult
        With ``best_feasible = False`` and the least-violating design when no evaluated
        design meets the spec.

    Raises
    ------
    InputError
        When no design of the bounds fits the envelope, or ``workers < 1``.
    """
    start = time.perf_counter()
    if seed is not None:
        spec = replace(spec, seed=int(seed))
    n_workers = int(workers if workers is not None else spec.workers or 1)
    if n_workers < 1:
        raise InputError("workers", f"must be at least 1, got {n_workers}")
    base_problem = Problem.from_spec(spec, base)
    base = base_problem.base
    history: list[dict[str, Any]] = []
    pool: ProcessPoolExecutor | None = None
    if n_workers > 1:
        from tdesign.workers import process_pool

        pool = process_pool(n_workers)  # workers die with this process, one kernel thread each
    recorder = _Recorder(pool, history, progress, journal)
    runs: list[dict[str, Any]] = []
    record_keys = (*metric_names(base_problem.groups), *EXTRA_KEYS,
                   *(("robust_value", "robust_failed") if base_problem.robust is not None else ()))
    try:
        base_x = base_problem.space.point(base)
        base_eval = base_problem.evaluate_design(base)
        x0 = base_x if base_problem.space.contains(base_x) and all(
            b.low <= v <= b.high for b, v in zip(base_problem.bounds, base_x, strict=True)) else None

        def search(problem: Problem) -> None:
            run = len(runs)
            # run 0 starts from the base design; later runs from the best earlier points
            _run(problem, spec, recorder, run, x0, _seeds(problem, history) if run else ())
            best_row = min((r for r in history if r["run"] == run), key=lambda r: r["score"])
            runs.append({"epsilon": problem.epsilon[1] if problem.epsilon else 0.0,
                         "maximise": OBJECTIVES[problem.objective],
                         **{k: best_row[k] for k in ("evaluation", *GEOMETRY, "objective",
                                                     "feasible", *record_keys)}})

        for problem in epsilon_problems(base_problem, spec.pareto):
            search(problem)
        if spec.pareto is not None and spec.pareto.count:
            _spread(base_problem, spec.pareto, history, search)
        # the best under the spec's own constraints (in Pareto mode: over all runs)
        candidates = [r for r in history if r["stage"] in _SEARCH_STAGES]
        best_obj, best_index = min((_rescore(base_problem, r)[0], r["evaluation"]) for r in candidates)
        best_row = history[best_index]
        best_x = tuple(float(best_row[n]) for n in base_problem.names)
        feasible = best_obj < INFEASIBLE_OFFSET
        detail: dict[str, dict[str, Any]] = {}
        check: FirstOrder | None = None
        if sensitivity and feasible:
            metric = OBJECTIVES[spec.objective]
            for rounds in itertools.count():
                detail = sensitivity_analysis(base_problem, best_x, _sensitivity_metrics(spec),
                                              recorder.map)
                if base_problem.robust is not None:
                    break  # the sensitivities are of the nominal metric, not of its quantile
                check = first_order(metric, base_problem.names, detail,
                                    _space_limits(base_problem, best_x, SENSITIVITY_STEP),
                                    functools.partial(_blocked_at, base_problem, best_x))
                if check.converged or rounds >= spec.search.refine_rounds:
                    break
                free = [i for i, n in enumerate(base_problem.names) if check.direction.get(n, 0.0) != 0.0]
                _refine(base_problem, spec, recorder, int(best_row["run"]), best_x,
                        free or list(range(len(best_x))))
                candidates = [r for r in history if r["stage"] in _SEARCH_STAGES]
                obj, index = min((_rescore(base_problem, r)[0], r["evaluation"]) for r in candidates)
                if obj >= best_obj:
                    break  # the refinement found nothing better: the check stands
                best_obj, best_row = obj, history[index]
                best_x = tuple(float(best_row[n]) for n in base_problem.names)
    except BaseException:
        if pool is not None:
            from tdesign.workers import stop_pool

            stop_pool(pool)  # interrupted or failed: do not wait for the running evaluations
            pool = None
        raise
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
    best_design = base_problem.space.design(best_x, name=f"{base.name}-optimum")
    active = active_set(base_problem, best_row, max(spec.search.polish_step, BINDING_RTOL))
    pareto_front: list[dict[str, Any]] = []
    if spec.pareto is not None:
        rescored = [{**r, "feasible": _rescore(base_problem, r)[1]} for r in candidates]
        pareto_front = front(rescored, OBJECTIVES[spec.objective], OBJECTIVES[spec.pareto.objective])
    return OptimiseResult(
        spec=spec,
        best_design=best_design,
        base_design=base,
        best_metrics={k: best_row[k] for k in record_keys},
        base_metrics=dict(base_eval.metrics),
        best_feasible=feasible,
        base_feasible=base_eval.feasible,
        best_objective=best_obj,
        base_objective=base_eval.objective,
        best_violation=_rescore(base_problem, best_row)[2],
        history=history,
        active=active,
        pinned_to_bounds=pinned_to_bounds(active),
        sensitivity={name: dict(d["value"]) for name, d in detail.items()},
        sensitivity_step=SENSITIVITY_STEP if detail else 0.0,
        sensitivity_detail=detail,
        seconds=time.perf_counter() - start,
        workers=n_workers,
        seed=spec.seed,
        runs=runs,
        front=pareto_front,
        first_order=check,
    )
