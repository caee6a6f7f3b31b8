"""Geometry that maximises the narrow-region stiffness modulation (or another figure).

An optimisation is a TOML table::

    base = "fig5"                  # built-in name or design file: every non-searched field
    grid = 200                     # workspace cells per axis of every evaluation
    ratio = 2.0                    # modulation force ratio t_left / t_right [1]
    delta = 1e-3                   # modulation drift allowance [m]
    objective = "modulation_range" # or narrow_area, joint_fraction, narrow_theta_span
    congruent = true               # b1 = b0 and h1 = h0 (then b1, h1 cannot be searched)
    min_narrow_theta_span = 1.5    # constraint: theta span of the narrow region [rad]
    seed = 1

    [params]                       # searched geometry and its bounds [m]
    b0 = {min = 0.04, max = 0.12}
    h0 = {min = 0.03, max = 0.09}
    l0 = {min = 0.005, max = 0.03}

    [search]                       # optional, these are the defaults
    popsize = 8                    # DE population = popsize * number of parameters
    maxiter = 12                   # DE generations after the initial population
    tol = 0.01                     # DE relative convergence tolerance
    polish = true                  # Nelder-Mead from the DE best
    polish_maxfev = 40

    [pareto]                       # optional: epsilon-constraint sweep
    objective = "narrow_theta_span"
    levels = [1.5, 2.0, 2.5, 3.0]  # one run per level: maximise objective s.t. second >= level

Every objective is maximised; each is a key of :func:`tdesign.metrics.evaluate`:

============================  =================================================
``modulation_range``          ``M = k2(F_max) / k2(F_lo)`` [1]
``narrow_area``               ``narrow_joint_area_rad2``: area of the narrow region on the
                              joint torus [rad^2]. The joint area is chosen over the
                              Cartesian one because it does not grow with the size of the
                              design, so it does not just push every length to its bound.
``joint_fraction``            share of the torus in the static workspace [1]
``narrow_theta_span``         theta span of the narrow region [rad]
``capacity_narrow_median``    median capacity margin over the narrow region [N]: the
                              largest force at P, any direction, a pose resists
``capacity_narrow_max``       its maximum over the narrow region [N]
``wrench_feasible_fraction``  share of the torus balancing every wrench of the spec's
                              ``wrench = "fx=A:B,..."`` or ``force_disc = RHO`` set [1]
============================  =================================================

``min_capacity_narrow_median = RHO`` [N] adds the constraint that the narrow region's
median capacity margin be at least ``RHO``.

Feasibility
-----------
A design is feasible when its narrow region spans at least ``min_narrow_theta_span``
(and exists at all), and :func:`tdesign.modulation.modulation` reports ``"ok"``: a
stable narrow equilibrium with every tension within ``[t_min, t_max]`` from ``F_lo`` to
``F_max``. A feasible design scores ``-value``; an infeasible one
``INFEASIBLE_OFFSET + violation`` with a continuous violation (see :func:`score`), so the
search is pulled towards feasibility instead of seeing a flat penalty. When the span
constraint fails, the (expensive) modulation is not computed; its fields are zero and
``modulation_status`` is ``"skipped"``.

Search
------
:func:`scipy.optimize.differential_evolution` (seeded, ``updating="deferred"``,
``polish=False``, the base design as one member of the initial population), then
Nelder-Mead with bounds from the DE best, in unit coordinates. Every evaluation goes
through one map-like callable in the parent which evaluates a batch on a process pool
(or here, ``workers=1``) and records it in order, so the history and the result are
identical for the same seed whatever the number of workers.

Nothing here reads or writes files or prints: progress goes to an optional callback.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from tdesign import __version__
from tdesign.design import DESIGN_FIELDS, Design, DesignError
from tdesign.errors import InputError, RunAborted
from tdesign.metrics import metric_names
from tdesign.regions import Regions
from tdesign.spec import boolean, check_keys, common_keys, integer, load_toml, number, positive
from tdesign.wrench.sets import WrenchSet

__all__ = [
    "EXTRA_KEYS",
    "GEOMETRY",
    "INFEASIBLE_OFFSET",
    "OBJECTIVES",
    "Bound",
    "Evaluation",
    "OptimiseResult",
    "OptimiseSpec",
    "Pareto",
    "Problem",
    "Search",
    "design_toml",
    "modulation_record",
    "optimise",
    "parse_spec",
    "score",
    "spec_from_mapping",
]

#: Design fields the optimiser may search.
GEOMETRY: tuple[str, ...] = ("b0", "b1", "h0", "h1", "l0")

#: Objective names and the metric each maximises.
OBJECTIVES: dict[str, str] = {
    "modulation_range": "modulation_range",
    "narrow_area": "narrow_joint_area_rad2",
    "joint_fraction": "joint_fraction",
    "narrow_theta_span": "narrow_theta_span",
    "capacity_narrow_median": "capacity_narrow_median",
    "capacity_narrow_max": "capacity_narrow_max",
    "wrench_feasible_fraction": "wrench_feasible_fraction",
}

#: Objectives of the ``capacity`` metric group (computed only when a spec uses them).
_CAPACITY_OBJECTIVES = ("capacity_narrow_median", "capacity_narrow_max", "wrench_feasible_fraction")

#: Score of an infeasible design is this plus its violation; feasible scores are <= 0.
INFEASIBLE_OFFSET = 100.0

#: Narrow joint area at which the "modulation failed" part of the violation halves [rad^2].
_AREA_REF = 0.1
#: Violation of a design whose evaluation raised.
_ERROR_VIOLATION = 10.0

_TOP_KEYS = (
    "base", "grid", "ratio", "delta", "method", "objective", "congruent",
    "min_narrow_theta_span", "cable_min", "f_min", "seed", "workers", "params", "search", "pareto",
    "wrench", "force_disc", "min_capacity_narrow_median",
)
_SEARCH_KEYS = ("popsize", "maxiter", "tol", "mutation", "recombination", "polish", "polish_maxfev")
_TIED = {"b1": "b0", "h1": "h0"}
_METRICS = ("workspace", "modulation")


# --------------------------------------------------------------------------------------
# specification


@dataclass(frozen=True)
class Bound:
    """Search interval ``[low, high]`` of one design field [m]."""

    name: str
    low: float
    high: float

    @property
    def width(self) -> float:
        """``high - low`` [m]."""
        return self.high - self.low


@dataclass(frozen=True)
class Search:
    """Budget and settings of the differential evolution and of the polish."""

    popsize: int = 8
    maxiter: int = 12
    tol: float = 0.01
    mutation: tuple[float, float] = (0.5, 1.0)
    recombination: float = 0.7
    polish: bool = True
    polish_maxfev: int = 40


@dataclass(frozen=True)
class Pareto:
    """Epsilon-constraint sweep: maximise the main objective with ``objective >= level``."""

    objective: str
    levels: tuple[float, ...]


@dataclass(frozen=True)
class OptimiseSpec:
    """A validated optimisation specification (see the module docstring)."""

    params: tuple[Bound, ...]
    base: str = "fig5"
    grid: int = 600
    ratio: float = 2.0
    delta: float = 1e-3
    method: str = "auto"
    objective: str = "modulation_range"
    congruent: bool = False
    min_narrow_theta_span: float = 0.0
    cable_min: float = 0.005
    f_min: float = 1.0
    seed: int = 0
    workers: int | None = None
    search: Search = field(default_factory=Search)
    pareto: Pareto | None = None
    wrench: WrenchSet | None = None
    min_capacity_narrow_median: float = 0.0

    def param_names(self) -> tuple[str, ...]:
        """Names of the searched fields, in spec order."""
        return tuple(b.name for b in self.params)

    @property
    def uses_capacity(self) -> bool:
        """True when an objective or a constraint needs the ``capacity`` metric group."""
        keys = (self.objective, self.pareto.objective if self.pareto else "")
        return self.min_capacity_narrow_median > 0.0 or any(k in _CAPACITY_OBJECTIVES for k in keys)

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python view (TOML-like), for provenance and hashing."""
        out: dict[str, Any] = {
            "base": self.base,
            "grid": self.grid,
            "ratio": self.ratio,
            "delta": self.delta,
            "method": self.method,
            "objective": self.objective,
            "congruent": self.congruent,
            "min_narrow_theta_span": self.min_narrow_theta_span,
            "cable_min": self.cable_min,
            "f_min": self.f_min,
            "seed": self.seed,
            "params": {b.name: {"min": b.low, "max": b.high} for b in self.params},
            "search": {
                "popsize": self.search.popsize,
                "maxiter": self.search.maxiter,
                "tol": self.search.tol,
                "mutation": list(self.search.mutation),
                "recombination": self.search.recombination,
                "polish": self.search.polish,
                "polish_maxfev": self.search.polish_maxfev,
            },
        }
        if self.pareto is not None:
            out["pareto"] = {"objective": self.pareto.objective, "levels": list(self.pareto.levels)}
        if self.wrench is not None:
            out["wrench"] = self.wrench.label()
        if self.min_capacity_narrow_median > 0.0:
            out["min_capacity_narrow_median"] = self.min_capacity_narrow_median
        return out

    def digest(self) -> str:
        """sha256 of :meth:`to_dict` and the package version (workers do not change results)."""
        text = json.dumps(
            {"tdesign_version": __version__, **self.to_dict()}, sort_keys=True,
            separators=(",", ":"),
        )
        return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _objective(key: str, value: Any) -> str:
    if not isinstance(value, str) or value not in OBJECTIVES:
        raise InputError(key, f"unknown objective {value!r} (known: {', '.join(OBJECTIVES)})")
    return value


def _table(key: str, value: Any) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise InputError(key, f"must be a table, got {value!r}")
    return value


def _bound(name: str, value: Any) -> Bound:
    key = f"params.{name}"
    if name not in GEOMETRY:
        raise InputError(key, f"unknown parameter (searchable: {', '.join(GEOMETRY)})")
    table = _table(key, value)
    unknown = sorted(set(table) - {"min", "max"})
    if unknown:
        raise InputError(f"{key}.{unknown[0]}", "unknown bound key (use min, max)")
    for need in ("min", "max"):
        if need not in table:
            raise InputError(key, f"a bound needs {need}")
    low, high = positive(f"{key}.min", table["min"]), positive(f"{key}.max", table["max"])
    if not low < high:
        raise InputError(key, f"empty bound: min = {low!r} is not below max = {high!r}")
    return Bound(name, low, high)


def _search(value: Any) -> Search:
    table = _table("search", value)
    unknown = [k for k in table if k not in _SEARCH_KEYS]
    if unknown:
        raise InputError(f"search.{unknown[0]}", f"unknown key (known: {', '.join(_SEARCH_KEYS)})")
    kw: dict[str, Any] = {}
    if "popsize" in table:
        kw["popsize"] = integer("search.popsize", table["popsize"], 2)
    if "maxiter" in table:
        kw["maxiter"] = integer("search.maxiter", table["maxiter"], 0)
    if "tol" in table:
        kw["tol"] = number("search.tol", table["tol"])
        if kw["tol"] < 0:
            raise InputError("search.tol", f"must be non-negative, got {kw['tol']!r}")
    if "mutation" in table:
        m = table["mutation"]
        pair = m if isinstance(m, list) else [m, m]
        if len(pair) != 2:
            raise InputError("search.mutation", f"a number or [min, max], got {m!r}")
        lo, hi = (number("search.mutation", v) for v in pair)
        if not 0.0 <= lo <= hi < 2.0:
            raise InputError("search.mutation", f"needs 0 <= min <= max < 2, got {m!r}")
        kw["mutation"] = (lo, hi)
    if "recombination" in table:
        kw["recombination"] = number("search.recombination", table["recombination"])
        if not 0.0 <= kw["recombination"] <= 1.0:
            raise InputError("search.recombination", "must be within [0, 1]")
    if "polish" in table:
        kw["polish"] = boolean("search.polish", table["polish"])
    if "polish_maxfev" in table:
        kw["polish_maxfev"] = integer("search.polish_maxfev", table["polish_maxfev"], 1)
    return Search(**kw)


def _pareto(value: Any, main: str) -> Pareto:
    table = _table("pareto", value)
    unknown = sorted(set(table) - {"objective", "levels"})
    if unknown:
        raise InputError(f"pareto.{unknown[0]}", "unknown key (known: objective, levels)")
    if "objective" not in table:
        raise InputError("pareto.objective", "missing: the second objective")
    second = _objective("pareto.objective", table["objective"])
    if second == main:
        raise InputError("pareto.objective", f"must differ from objective = {main!r}")
    levels = table.get("levels")
    if not isinstance(levels, list) or not levels:
        raise InputError("pareto.levels", f"must be a non-empty list of numbers, got {levels!r}")
    values = tuple(number(f"pareto.levels[{i}]", v) for i, v in enumerate(levels))
    return Pareto(second, values)


def spec_from_mapping(data: Mapping[str, Any]) -> OptimiseSpec:
    """Validate a parsed specification table (see :func:`parse_spec`)."""
    check_keys(data, _TOP_KEYS)
    kw = common_keys(data)
    from tdesign.workspace import MIN_REGION_GRID

    if kw.get("grid", MIN_REGION_GRID) < MIN_REGION_GRID:
        raise InputError("grid", f"must be at least {MIN_REGION_GRID}: coarser grids do not "
                         f"resolve the narrow region, got {kw['grid']}")
    if "method" in data:
        from tdesign.workspace import METHODS

        if data["method"] not in METHODS:
            raise InputError("method", f"unknown method {data['method']!r} ({', '.join(METHODS)})")
        kw["method"] = data["method"]
    if "objective" in data:
        kw["objective"] = _objective("objective", data["objective"])
    if "min_narrow_theta_span" in data:
        span = number("min_narrow_theta_span", data["min_narrow_theta_span"])
        if not 0.0 <= span <= 2.0 * math.pi:
            raise InputError("min_narrow_theta_span", f"must be within [0, 2 pi] rad, got {span!r}")
        kw["min_narrow_theta_span"] = span
    if "min_capacity_narrow_median" in data:
        rho = number("min_capacity_narrow_median", data["min_capacity_narrow_median"])
        if rho < 0.0:
            raise InputError("min_capacity_narrow_median", f"must be non-negative, got {rho!r}")
        kw["min_capacity_narrow_median"] = rho
    if "workers" in data:
        kw["workers"] = integer("workers", data["workers"], 1)
    if "search" in data:
        kw["search"] = _search(data["search"])
    params = _table("params", data.get("params", {}))
    bounds = tuple(_bound(str(k), v) for k, v in params.items())
    if not bounds:
        raise InputError("params", "no parameter to search")
    if kw.get("congruent", False):
        tied = [b.name for b in bounds if b.name in _TIED]
        if tied:
            raise InputError(
                f"params.{tied[0]}", f"congruent = true ties it to {_TIED[tied[0]]}; search that"
            )
    if "pareto" in data:
        kw["pareto"] = _pareto(data["pareto"], kw.get("objective", "modulation_range"))
    return OptimiseSpec(params=bounds, **kw)


def parse_spec(text: str, source: str = "spec") -> OptimiseSpec:
    """Parse and validate the TOML text of an optimisation specification.

    Raises
    ------
    InputError
        Bad TOML, an unknown key, objective or parameter, ``min >= max``, a bad value
        type; the message names the key.
    """
    return spec_from_mapping(load_toml(text, source))


# --------------------------------------------------------------------------------------
# the problem: picklable, evaluated in worker processes


@dataclass(frozen=True)
class Evaluation:
    """One evaluated design: searched values, score, feasibility and the metrics record."""

    x: tuple[float, ...]
    objective: float
    feasible: bool
    violation: float
    metrics: dict[str, float | int | str]


#: Columns the optimiser adds to each metrics record (from the same modulation run).
EXTRA_KEYS: tuple[str, ...] = ("cable_length_min",)


def score(
    metrics: Mapping[str, Any],
    objective: str,
    min_span: float,
    epsilon: tuple[str, float] | None = None,
    min_capacity: float = 0.0,
) -> tuple[float, bool, float]:
    """``(objective, feasible, violation)`` of a metrics record (smaller objective is better).

    Feasible: ``-value`` of the objective. Infeasible: ``INFEASIBLE_OFFSET + violation``
    with ``violation`` the sum of

    - ``2 * (min_span - narrow_theta_span) / min_span`` when the span falls short
      (``2`` when there is no narrow region and ``min_span == 0``);
    - when the modulation is not ``"ok"``: ``1 + A_ref / (A_ref + narrow_joint_area)``,
      with ``A_ref = 0.1 rad^2`` (a larger narrow region is closer to holding an
      admissible, stable narrow equilibrium);
    - for an epsilon constraint ``(key, level)``: ``(level - value) / |level|`` when short;
    - ``(min_capacity - capacity_narrow_median) / min_capacity`` when short.
    """
    violation = 0.0
    span = float(metrics["narrow_theta_span"])
    area = float(metrics["narrow_joint_area_rad2"])
    if min_span > 0.0:
        violation += 2.0 * max(0.0, min_span - span) / min_span
    elif area <= 0.0:
        violation += 2.0
    if metrics["modulation_status"] != "ok":
        violation += 1.0 + _AREA_REF / (_AREA_REF + max(area, 0.0))
    if min_capacity > 0.0:
        violation += max(0.0, min_capacity - float(metrics["capacity_narrow_median"])) / min_capacity
    if epsilon is not None:
        key, level = epsilon
        value = float(metrics[OBJECTIVES[key]])
        if value < level:
            violation += (level - value) / max(abs(level), 1e-12)
    if violation > 0.0:
        return INFEASIBLE_OFFSET + violation, False, violation
    return -float(metrics[OBJECTIVES[objective]]), True, 0.0


def modulation_record(
    design: Design, ratio: float, delta: float, cable_min: float, f_min: float, region: Regions
) -> dict[str, float | int | str]:
    """The ``modulation`` group of :func:`tdesign.metrics.evaluate` plus :data:`EXTRA_KEYS`.

    One run of :func:`tdesign.modulation.modulation` gives both: the record follows the
    metrics conventions (every number ``0.0`` unless the status is ``"ok"``), and
    ``cable_length_min`` is the shortest lateral cable at the ``F_max`` equilibrium [m]
    (``0.0`` unless ``"ok"``). ``cable_min`` is checked along the whole branch by the
    modulation itself: near zero length a cable's stiffness diverges.
    """
    from tdesign.geometry import cable_vectors
    from tdesign.metrics import modulation_record as metrics_record
    from tdesign.modulation import modulation

    result = modulation(design, ratio=ratio, delta=delta, cable_min=cable_min, f_min=f_min,
                        region=region)
    out: dict[str, float | int | str] = dict(metrics_record(result))
    out["cable_length_min"] = 0.0
    if out["modulation_status"] != "ok":
        return out
    vectors, _ = cable_vectors(design, result.theta_max, result.phi_max)
    lateral = np.linalg.norm(vectors[1:], axis=-1)
    out["cable_length_min"] = float(lateral.min())
    return out


@dataclass(frozen=True)
class Problem:
    """Design, metrics and score of a point ``x`` of the search space (picklable).

    Calling the problem returns the score alone (the DE-compatible objective).
    """

    base: Design
    bounds: tuple[Bound, ...]
    objective: str = "modulation_range"
    congruent: bool = False
    min_span: float = 0.0
    cable_min: float = 0.005
    f_min: float = 1.0
    grid: int = 600
    ratio: float = 2.0
    delta: float = 1e-3
    method: str = "auto"
    epsilon: tuple[str, float] | None = None
    wrench: WrenchSet | None = None
    min_capacity: float = 0.0
    capacity: bool = False

    @property
    def groups(self) -> tuple[str, ...]:
        """Metric groups of the record: the capacity group when the specification uses it."""
        return (*_METRICS, "capacity") if self.capacity else _METRICS

    @property
    def names(self) -> tuple[str, ...]:
        """Searched fields."""
        return tuple(b.name for b in self.bounds)

    def fields(self, x: Sequence[float]) -> dict[str, float]:
        """The geometry of ``x``: the searched fields and, if congruent, the tied ones."""
        out = {b.name: float(v) for b, v in zip(self.bounds, x, strict=True)}
        if self.congruent:
            for tied, source in _TIED.items():
                out[tied] = out.get(source, float(getattr(self.base, source)))
        return out

    def design(self, x: Sequence[float], name: str | None = None) -> Design:
        """The design at ``x`` (raises :class:`~tdesign.design.DesignError` when invalid)."""
        return self.base.replace(name=name or self.base.name, **self.fields(x))

    def point(self, design: Design) -> tuple[float, ...]:
        """The searched values of a design."""
        return tuple(float(getattr(design, n)) for n in self.names)

    def score(self, metrics: Mapping[str, Any]) -> tuple[float, bool, float]:
        """:func:`score` under this problem's constraints."""
        return score(metrics, self.objective, self.min_span, self.epsilon, self.min_capacity)

    def evaluate(self, x: Sequence[float]) -> Evaluation:
        """Metrics and score of ``x``; never raises for a point inside the bounds.

        The record holds the keys of :func:`tdesign.metrics.evaluate` (the groups of
        :attr:`groups`) and :data:`EXTRA_KEYS`.
        """
        from tdesign.metrics import workspace_record
        from tdesign.workspace import resolving_regions, summarize

        point = tuple(float(v) for v in x)
        try:
            design = self.design(point)
            summary = summarize(design, self.grid, self.method)
            metrics: dict[str, float | int | str] = dict(workspace_record(summary))
            region = resolving_regions(design, summary)
            short = self.min_span > 0.0 and float(metrics["narrow_theta_span"]) < self.min_span
            if short or not region.narrow.any():
                skipped: dict[str, float | int | str] = dict.fromkeys(
                    metric_names(("modulation",)), 0.0
                )
                skipped.update({"modulation_status": "skipped", "f_lo_limit": "",
                                "f_max_limit": "", "cable_length_min": 0.0})
                metrics.update(skipped)
            else:
                metrics.update(modulation_record(design, self.ratio, self.delta, self.cable_min,
                                                 self.f_min, region))
            if "capacity" in self.groups:
                from tdesign.wrench.summary import capacity_record

                metrics.update(capacity_record(design, summary, self.method, self.wrench))
        except (DesignError, ValueError, ArithmeticError, RuntimeError) as exc:
            metrics = _error_record(exc, self.groups)
            return Evaluation(point, INFEASIBLE_OFFSET + _ERROR_VIOLATION, False,
                              _ERROR_VIOLATION, metrics)
        objective, feasible, violation = self.score(metrics)
        return Evaluation(point, objective, feasible, violation, metrics)

    def __call__(self, x: Sequence[float]) -> float:
        return self.evaluate(x).objective


def _error_record(exc: BaseException, groups: tuple[str, ...] = _METRICS) -> dict[str, float | int | str]:
    names = metric_names(groups)
    out: dict[str, float | int | str] = {
        k: (0 if k.startswith(("n_", "lp_")) else 0.0) for k in names
    }
    out["modulation_status"] = f"error: {type(exc).__name__}: {exc}"[:200]
    out.update({"f_lo_limit": "", "f_max_limit": "", "cable_length_min": 0.0})
    return out


def _evaluate_point(problem: Problem, x: Sequence[float]) -> Evaluation:
    return problem.evaluate(x)


# --------------------------------------------------------------------------------------
# recording map-like callable


Progress = Callable[[dict[str, Any]], None]


class _Recorder:
    """Map-like callable for DE: evaluates a batch on the pool and records it, in order.

    DE hands over its wrapped objective; the recorder evaluates the same problem
    through :meth:`Problem.evaluate` instead, to keep the metrics of every point.
    """

    def __init__(
        self, pool: Executor | None, history: list[dict[str, Any]], progress: Progress | None
    ) -> None:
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

    def evaluate(self, points: Sequence[Sequence[float]]) -> list[Evaluation]:
        problem = self.problem
        assert problem is not None
        pts = [tuple(float(v) for v in p) for p in points]
        if self.pool is None or len(pts) < 2:
            results = [problem.evaluate(p) for p in pts]
        else:
            try:
                results = list(self.pool.map(_evaluate_point, [problem] * len(pts), pts))
            except BrokenProcessPool:
                raise RunAborted(
                    "a worker process died (killed or out of memory); no result was written"
                ) from None
        for r in results:
            row = _history_row(problem, r, self.run, self.stage, self.batch, len(self.history))
            self.history.append(row)
            if self.best is None or r.objective < self.best["objective"]:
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
    geometry = {n: float(getattr(problem.base, n)) for n in GEOMETRY}
    geometry.update(problem.fields(r.x))
    level = problem.epsilon[1] if problem.epsilon is not None else 0.0
    return {
        "evaluation": index,
        "run": run,
        "epsilon": level,
        "stage": stage,
        "generation": batch,
        **geometry,
        "objective": r.objective,
        "feasible": r.feasible,
        "violation": r.violation,
        **r.metrics,
    }


# --------------------------------------------------------------------------------------
# result


@dataclass(frozen=True)
class OptimiseResult:
    """Outcome of :func:`optimise`.

    Attributes
    ----------
    spec : OptimiseSpec
    best_design, base_design : Design
    best_metrics, base_metrics : dict
        :func:`tdesign.metrics.evaluate` records under the spec's grid, ratio and delta.
    best_feasible, base_feasible : bool
        Whether each satisfies the spec's constraints.
    best_objective, base_objective : float
        Their scores (``-value`` when feasible).
    history : list of dict
        Every evaluation in order: ``evaluation, run, epsilon, stage, generation``, the
        five geometry fields, ``objective, feasible, violation`` and the metrics record.
    active : dict
        ``bounds``: ``{name: "min" | "max"}`` for parameters within 1 % of their range of
        a bound; ``constraints``: names of the constraints within tolerance (the span
        constraint within two grid cells, the cable length or an epsilon level within
        1 %); ``margins``: value minus limit of each constraint; ``f_max_limit`` and
        ``f_lo_limit``: what sets each end of the modulation of the best design (a
        tension bound, ``drift``, ``stability``, ``branch_end``...).
    runs : list of dict
        Pareto mode: best of each epsilon level (``epsilon``, fields, metrics, feasible).
    front : list of dict
        Pareto mode: the non-dominated feasible evaluations in (objective, second).
    seconds : float
    workers, seed : int
    """

    spec: OptimiseSpec
    best_design: Design
    base_design: Design
    best_metrics: dict[str, Any]
    base_metrics: dict[str, Any]
    best_feasible: bool
    base_feasible: bool
    best_objective: float
    base_objective: float
    history: list[dict[str, Any]]
    active: dict[str, Any]
    seconds: float
    workers: int
    seed: int
    runs: list[dict[str, Any]] = field(default_factory=list)
    front: list[dict[str, Any]] = field(default_factory=list)

    @property
    def value(self) -> float:
        """The best design's objective metric (maximised)."""
        return float(self.best_metrics[OBJECTIVES[self.spec.objective]])

    @property
    def base_value(self) -> float:
        """The base design's objective metric."""
        return float(self.base_metrics[OBJECTIVES[self.spec.objective]])

    def to_dict(self, history: bool = False) -> dict[str, Any]:
        """Plain-Python view for JSON; the history only when asked."""
        names = self.spec.param_names()
        out: dict[str, Any] = {
            "objective": self.spec.objective,
            "metric": OBJECTIVES[self.spec.objective],
            "value": self.value,
            "base_value": self.base_value,
            "best_design": self.best_design.to_dict(),
            "base_design": self.base_design.to_dict(),
            "best_params": {n: float(getattr(self.best_design, n)) for n in names},
            "best_metrics": dict(self.best_metrics),
            "base_metrics": dict(self.base_metrics),
            "best_feasible": self.best_feasible,
            "base_feasible": self.base_feasible,
            "best_objective": self.best_objective,
            "base_objective": self.base_objective,
            "active": self.active,
            "evaluations": len(self.history),
            "seconds": self.seconds,
            "workers": self.workers,
            "seed": self.seed,
            "spec": self.spec.to_dict(),
            "spec_sha256": self.spec.digest(),
            "runs": self.runs,
            "front": self.front,
        }
        if history:
            out["history"] = self.history
        return out


def _active(spec: OptimiseSpec, problem: Problem, row: Mapping[str, Any]) -> dict[str, Any]:
    bounds: dict[str, str] = {}
    for b in spec.params:
        v = float(row[b.name])
        if v - b.low <= 0.01 * b.width:
            bounds[b.name] = "min"
        elif b.high - v <= 0.01 * b.width:
            bounds[b.name] = "max"
    constraints: list[str] = []
    cell = 2.0 * math.pi / spec.grid
    margins: dict[str, float] = {}
    if spec.min_narrow_theta_span > 0.0:
        margin = float(row["narrow_theta_span"]) - spec.min_narrow_theta_span
        margins["min_narrow_theta_span"] = margin
        if abs(margin) <= 2.0 * cell:
            constraints.append("min_narrow_theta_span")
    if spec.cable_min > 0.0 and row["modulation_status"] == "ok":
        margin = float(row["cable_length_min"]) - spec.cable_min
        margins["cable_min"] = margin
        if row.get("f_max_limit") == "cable_length" or row.get("f_lo_limit") == "cable_length":
            constraints.append("cable_min")
    if problem.epsilon is not None:
        key, level = problem.epsilon
        margin = float(row[OBJECTIVES[key]]) - level
        margins[f"pareto.{key}"] = margin
        if abs(margin) <= 0.01 * max(abs(level), 1e-12):
            constraints.append(f"pareto.{key}")
    return {
        "bounds": bounds,
        "constraints": constraints,
        "margins": margins,
        "f_max_limit": str(row.get("f_max_limit", "")),
        "f_lo_limit": str(row.get("f_lo_limit", "")),
    }


def _front(rows: Sequence[Mapping[str, Any]], first: str, second: str) -> list[dict[str, Any]]:
    """Non-dominated feasible rows, maximising both metrics; sorted by the second."""
    pts = sorted(
        ((float(r[first]), float(r[second]), r) for r in rows if r["feasible"]),
        key=lambda p: (-p[1], -p[0]),
    )
    front: list[dict[str, Any]] = []
    best_first = -math.inf
    for a, _b, r in pts:
        if a > best_first:
            front.append(dict(r))
            best_first = a
    return front[::-1]


# --------------------------------------------------------------------------------------
# search


def _unit(problem: Problem, x: Sequence[float]) -> np.ndarray[Any, np.dtype[np.float64]]:
    lo = np.array([b.low for b in problem.bounds])
    width = np.array([b.width for b in problem.bounds])
    return np.asarray((np.asarray(x, dtype=float) - lo) / width, dtype=float)


def _scaled(problem: Problem, u: Iterable[float]) -> tuple[float, ...]:
    return tuple(
        float(min(b.high, max(b.low, b.low + float(v) * b.width)))
        for b, v in zip(problem.bounds, u, strict=True)
    )


def _run(
    problem: Problem, spec: OptimiseSpec, recorder: _Recorder, run: int, x0: Sequence[float] | None
) -> None:
    """One DE + polish run; every evaluation lands in the recorder's history."""
    from scipy.optimize import differential_evolution, minimize

    s = spec.search
    recorder.start(problem, run, "de")
    bounds = [(b.low, b.high) for b in problem.bounds]
    de = differential_evolution(
        problem,
        bounds,
        strategy="best1bin",
        maxiter=s.maxiter,
        popsize=s.popsize,
        tol=s.tol,
        mutation=s.mutation if s.mutation[0] < s.mutation[1] else s.mutation[0],
        recombination=s.recombination,
        rng=np.random.default_rng(spec.seed + run),
        polish=False,
        init="latinhypercube",
        updating="deferred",
        workers=recorder,
        x0=None if x0 is None else np.asarray(x0, dtype=float),
    )
    if not s.polish:
        return
    recorder.start(problem, run, "polish")
    rows = [r for r in recorder.history if r["run"] == run]
    best = min(rows, key=lambda r: r["objective"])
    start = tuple(float(best[n]) for n in problem.names) if rows else tuple(de.x)
    if best["objective"] >= INFEASIBLE_OFFSET:
        return  # nothing feasible to polish

    def unit_objective(u: np.ndarray[Any, np.dtype[np.float64]]) -> float:
        return recorder.evaluate([_scaled(problem, u)])[0].objective

    u0 = np.clip(_unit(problem, start), 0.0, 1.0)
    n = len(u0)
    simplex = np.repeat(u0[None, :], n + 1, axis=0)
    for i in range(n):
        step = 0.05 if u0[i] + 0.05 <= 1.0 else -0.05
        simplex[i + 1, i] += step
    minimize(
        unit_objective,
        u0,
        method="Nelder-Mead",
        bounds=[(0.0, 1.0)] * n,
        options={
            "maxfev": s.polish_maxfev, "initial_simplex": simplex, "xatol": 1e-4, "fatol": 1e-6,
        },
    )


def _within(problem: Problem, x: Sequence[float]) -> bool:
    return all(b.low <= v <= b.high for b, v in zip(problem.bounds, x, strict=True))


def optimise(
    spec: OptimiseSpec,
    base: Design,
    workers: int | None = None,
    seed: int | None = None,
    progress: Progress | None = None,
) -> OptimiseResult:
    """Search the geometry of ``spec`` for the best feasible design.

    Parameters
    ----------
    spec : OptimiseSpec
    base : Design
        The resolved ``spec.base``: every field not searched comes from it.
    workers : int, optional
        Processes evaluating each DE generation (default ``spec.workers``, else 1); the
        result does not depend on it.
    seed : int, optional
        Overrides ``spec.seed``.
    progress : callable, optional
        Called after every batch (DE generation or polish step) with a dict: ``run``,
        ``stage``, ``generation``, ``evaluations``, ``best`` (history row), ``objective``.

    Returns
    -------
    OptimiseResult
    """
    start = time.perf_counter()
    if seed is not None:
        spec = replace(spec, seed=int(seed))
    n_workers = int(workers if workers is not None else spec.workers or 1)
    if n_workers < 1:
        raise InputError("workers", f"must be at least 1, got {n_workers}")
    base_problem = Problem(
        base=base,
        bounds=spec.params,
        objective=spec.objective,
        congruent=spec.congruent,
        min_span=spec.min_narrow_theta_span,
        cable_min=spec.cable_min,
        f_min=spec.f_min,
        grid=spec.grid,
        ratio=spec.ratio,
        delta=spec.delta,
        method=spec.method,
        wrench=spec.wrench,
        min_capacity=spec.min_capacity_narrow_median,
        capacity=spec.uses_capacity,
    )
    history: list[dict[str, Any]] = []
    pool: ProcessPoolExecutor | None = None
    if n_workers > 1:
        from tdesign.workers import process_pool

        pool = process_pool(n_workers)  # workers die with this process
    recorder = _Recorder(pool, history, progress)
    runs: list[dict[str, Any]] = []
    try:
        base_x = base_problem.point(base)
        base_eval = base_problem.evaluate(base_x)
        x0 = base_x if _within(base_problem, base_x) else None
        if spec.pareto is None:
            problems = [base_problem]
        else:
            problems = [
                replace(base_problem, epsilon=(spec.pareto.objective, level))
                for level in spec.pareto.levels
            ]
        for run, problem in enumerate(problems):
            seed_x = x0
            if run > 0:
                # warm start: the best earlier point that meets this run's constraints
                scored = [
                    (problem.score(r)[0], i)
                    for i, r in enumerate(history)
                ]
                obj, i = min(scored)
                if obj < INFEASIBLE_OFFSET:
                    seed_x = tuple(float(history[i][n]) for n in problem.names)
            _run(problem, spec, recorder, run, seed_x)
            rows = [r for r in history if r["run"] == run]
            best_row = min(rows, key=lambda r: r["objective"])
            runs.append({"epsilon": problem.epsilon[1] if problem.epsilon else 0.0,
                         **{k: best_row[k] for k in ("evaluation", *GEOMETRY, "objective",
                                                     "feasible", *metric_names(problem.groups),
                                                     *EXTRA_KEYS)}})
    except BaseException:
        if pool is not None:
            from tdesign.workers import stop_pool

            stop_pool(pool)  # interrupted or failed: do not wait for the running evaluations
            pool = None
        raise
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
    # the best under the base constraints (in Pareto mode: over all runs)
    rescored = [
        (base_problem.score(r)[0], r["evaluation"]) for r in history
    ]
    best_obj, best_index = min(rescored)
    best_row = history[best_index]
    best_x = tuple(float(best_row[n]) for n in base_problem.names)
    best_design = base_problem.design(best_x, name=f"{base.name}-optimum")
    metric_keys = (*metric_names(base_problem.groups), *EXTRA_KEYS)
    best_metrics = {k: best_row[k] for k in metric_keys}
    active = _active(spec, base_problem, best_row)
    front: list[dict[str, Any]] = []
    if spec.pareto is not None:
        front = _front(history, OBJECTIVES[spec.objective], OBJECTIVES[spec.pareto.objective])
    return OptimiseResult(
        spec=spec,
        best_design=best_design,
        base_design=base,
        best_metrics=best_metrics,
        base_metrics=dict(base_eval.metrics),
        best_feasible=best_obj < INFEASIBLE_OFFSET,
        base_feasible=base_eval.feasible,
        best_objective=best_obj,
        base_objective=base_eval.objective,
        history=history,
        active=active,
        seconds=time.perf_counter() - start,
        workers=n_workers,
        seed=spec.seed,
        runs=runs,
        front=front,
    )


# --------------------------------------------------------------------------------------
# output text


def design_toml(design: Design, comment: Iterable[str] = ()) -> str:
    """A flat design file (keys exactly :data:`~tdesign.design.DESIGN_FIELDS`), exact floats.

    Written with ``tomli_w``, so every TOML reader parses it whatever the name holds;
    each line of ``comment`` becomes a ``#`` line at the top.
    """
    import tomli_w

    fields = design.to_dict()
    if set(fields) != set(DESIGN_FIELDS):  # pragma: no cover - to_dict is exhaustive
        raise ValueError("design fields changed")
    head = "".join(f"# {line}\n" for text in comment for line in str(text).splitlines())
    return head + tomli_w.dumps(fields)
