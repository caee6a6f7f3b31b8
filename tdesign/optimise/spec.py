"""The optimisation specification: a TOML table validated into :class:`OptimiseSpec`.

Every error is an :class:`~tdesign.errors.InputError` naming the key at fault, raised
before any work starts (see the package docstring of :mod:`tdesign.optimise` for the
keys).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from tdesign.errors import InputError
from tdesign.spec import boolean, check_keys, common_keys, integer, load_toml, number, positive, wrench_keys
from tdesign.version import __version__
from tdesign.wrench.sets import WrenchSet

if TYPE_CHECKING:
    from tdesign.tolerance import RobustObjective

__all__ = [
    "GEOMETRY",
    "OBJECTIVES",
    "Bound",
    "Constraint",
    "Envelope",
    "OptimiseSpec",
    "Pareto",
    "Search",
    "constraint_metrics",
    "parse_spec",
    "spec_from_mapping",
]

#: Design fields the optimiser may search.
GEOMETRY: tuple[str, ...] = ("b0", "b1", "h0", "h1", "l0")

#: Objective names and the metric of :func:`tdesign.metrics.evaluate` each maximises.
OBJECTIVES: dict[str, str] = {
    "modulation_range": "modulation_range",
    "k_perp_max": "k_perp_max",
    "narrow_theta_span": "narrow_theta_span",
    "narrow_cartesian_area": "narrow_cartesian_area_m2",
    "narrow_area": "narrow_joint_area_rad2",
    "joint_fraction": "joint_fraction",
    "capacity_narrow_median": "capacity_narrow_median",
    "capacity_narrow_max": "capacity_narrow_max",
    "wrench_feasible_fraction": "wrench_feasible_fraction",
}

#: Fields tied to another when ``congruent = true``.
TIED: dict[str, str] = {"b1": "b0", "h1": "h0"}

_TOP_KEYS = (
    "base", "grid", "ratio", "delta", "method", "objective", "congruent", "cable_min", "f_min",
    "k_floor", "load", "mass", "t_min", "t_max", "seed", "workers", "params", "envelope", "constraints", "search",
    "pareto", "wrench", "force_disc", "min_capacity_narrow_median", "robust", "tolerance",
)
_ROBUST_KEYS = ("quantile", "samples", "seed")
_SEARCH_KEYS = ("popsize", "maxiter", "tol", "mutation", "recombination", "polish", "polish_maxfev",
                "polish_step", "refine_rounds")
_PAYLOAD = ("mass", "t_min", "t_max")


def constraint_metrics() -> tuple[str, ...]:
    """Numeric metrics of :func:`tdesign.metrics.evaluate` a constraint may bound."""
    from tdesign.metrics import metric_names

    strings = {"f_lo_limit", "f_max_limit", "modulation_status"}
    return tuple(k for k in metric_names(("workspace", "modulation", "capacity")) if k not in strings)


@dataclass(frozen=True)
class Bound:
    """Interval ``[low, high]`` of one design field [m]; ``source`` names each end's key."""

    name: str
    low: float
    high: float
    low_key: str = ""
    high_key: str = ""

    @property
    def width(self) -> float:
        """``high - low`` [m]."""
        return self.high - self.low


@dataclass(frozen=True)
class Envelope:
    """What the design must fit: the overall height ``h0 + l0 + h1`` exactly [m] and the
    largest base ``max(b0, b1)`` [m]; ``None`` where not fixed."""

    height: float | None = None
    width_max: float | None = None


@dataclass(frozen=True)
class Constraint:
    """``metric >= level`` (``kind == "min"``) or ``metric <= level`` (``"max"``)."""

    metric: str
    kind: str
    level: float

    @property
    def key(self) -> str:
        """The spec key, e.g. ``k_perp_max_min``."""
        return f"{self.metric}_{self.kind}"

    def margin(self, value: float) -> float:
        """``value - level`` for a minimum, ``level - value`` for a maximum (>= 0 holds)."""
        return value - self.level if self.kind == "min" else self.level - value


@dataclass(frozen=True)
class Search:
    """Budget and settings of the differential evolution and of the polish.

    ``polish_step`` is the edge of the Nelder-Mead polish's initial simplex as a share of
    each searched parameter's range [1]: 0.05 explores around the DE's best, a small value
    (e.g. 0.005) refines a start whose neighbourhood matters at a fraction of a millimetre.
    ``refine_rounds`` bounds the local refinements after the first-order check (each a
    Nelder-Mead of ``polish_maxfev`` evaluations on the parameters that still improve,
    then the check again); ``0`` checks without refining.
    """

    popsize: int = 8
    maxiter: int = 12
    tol: float = 0.01
    mutation: tuple[float, float] = (0.5, 1.0)
    recombination: float = 0.7
    polish: bool = True
    polish_maxfev: int = 40
    polish_step: float = 0.05
    refine_rounds: int = 3


@dataclass(frozen=True)
class Pareto:
    """Epsilon-constraint sweep: maximise the main objective with ``objective >= level``.

    ``levels`` are given levels, one run each; with ``count > 0`` instead (``levels = N``
    in the spec) the search finds the two anchors of the front, then places ``N`` levels
    one by one, each in the widest gap of the front so far (see
    :mod:`tdesign.optimise.pareto`), and ``levels`` is empty.
    """

    objective: str
    levels: tuple[float, ...] = ()
    count: int = 0

    @property
    def runs(self) -> int:
        """Searches of the sweep: one per given level; with spread levels, the main
        objective's, the second objective's anchor and one per level."""
        return len(self.levels) if not self.count else self.count + 2


@dataclass(frozen=True)
class OptimiseSpec:
    """A validated optimisation specification (see :mod:`tdesign.optimise`).

    ``params`` are the searched fields with their bounds; ``derived`` the bounds of the
    fields the envelope or congruence computes (``h1 = height - h0 - l0``, or with
    congruent triangles ``h0 = h1 = (height - l0) / 2``), checked as constraints.
    """

    params: tuple[Bound, ...]
    base: str = "fig5"
    grid: int = 600
    ratio: float = 2.0
    delta: float = 1e-3
    method: str = "auto"
    objective: str = "modulation_range"
    congruent: bool = False
    cable_min: float = 0.005
    f_min: float = 1.0
    k_floor: float = 0.0
    load: float = 0.0
    payload: tuple[tuple[str, float], ...] = ()
    envelope: Envelope = field(default_factory=Envelope)
    derived: tuple[Bound, ...] = ()
    constraints: tuple[Constraint, ...] = ()
    seed: int = 0
    workers: int | None = None
    search: Search = field(default_factory=Search)
    pareto: Pareto | None = None
    wrench: WrenchSet | None = None
    robust: RobustObjective | None = None

    @property
    def uses_capacity(self) -> bool:
        """True when an objective or a constraint needs the ``capacity`` metric group."""
        from tdesign.metrics import CAPACITY_KEYS

        keys = [OBJECTIVES[self.objective], *(c.metric for c in self.constraints)]
        if self.pareto is not None:
            keys.append(OBJECTIVES[self.pareto.objective])
        return any(k in CAPACITY_KEYS for k in keys)

    def param_names(self) -> tuple[str, ...]:
        """Names of the searched fields, in spec order."""
        return tuple(b.name for b in self.params)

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
            "cable_min": self.cable_min,
            "f_min": self.f_min,
            **{k: v for k, v in (("k_floor", self.k_floor), ("load", self.load)) if v > 0.0},
            **dict(self.payload),
            "seed": self.seed,
            "params": {b.name: {"min": b.low, "max": b.high} for b in self.params},
            "derived": {b.name: {"min": b.low, "max": b.high} for b in self.derived},
            "envelope": {k: v for k, v in (("height", self.envelope.height),
                                           ("width_max", self.envelope.width_max)) if v is not None},
            "constraints": {c.key: c.level for c in self.constraints},
            "search": {
                "popsize": self.search.popsize,
                "maxiter": self.search.maxiter,
                "tol": self.search.tol,
                "mutation": list(self.search.mutation),
                "recombination": self.search.recombination,
                "polish": self.search.polish,
                "polish_maxfev": self.search.polish_maxfev,
                "polish_step": self.search.polish_step,
                **({} if self.search.refine_rounds == 3 else {"refine_rounds": self.search.refine_rounds}),
            },
        }
        if self.pareto is not None:
            p = self.pareto
            out["pareto"] = {"objective": p.objective, "levels": p.count or list(p.levels)}
        if self.wrench is not None:
            out["wrench"] = self.wrench.label()
        if self.robust is not None:
            r = self.robust
            out["robust"] = {"quantile": r.quantile, "samples": r.samples, "seed": r.seed}
            out["tolerance"] = {t.name: ({"sigma": t.sigma} if t.sigma else t.halfwidth)
                                for t in r.table}
        return out

    def digest(self) -> str:
        """sha256 of :meth:`to_dict` and the package version (workers do not change results)."""
        text = json.dumps(
            {"tdesign_version": __version__, **self.to_dict()}, sort_keys=True,
            separators=(",", ":"),
        )
        return hashlib.sha256(text.encode("utf-8")).hexdigest()


# --------------------------------------------------------------------------------------
# validation of the parts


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
    return Bound(name, low, high, f"{key}.min", f"{key}.max")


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
    if "polish_step" in table:
        kw["polish_step"] = number("search.polish_step", table["polish_step"])
        if not 0.0 < kw["polish_step"] <= 0.5:
            raise InputError("search.polish_step", f"must be within (0, 0.5], got {kw['polish_step']!r}")
    if "refine_rounds" in table:
        kw["refine_rounds"] = integer("search.refine_rounds", table["refine_rounds"], 0)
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
    if isinstance(levels, int) and not isinstance(levels, bool):
        return Pareto(second, (), integer("pareto.levels", levels, 1))
    if not isinstance(levels, list) or not levels:
        raise InputError("pareto.levels", "must be a count of levels to spread (an integer >= 1) "
                         f"or a non-empty list of numbers, got {levels!r}")
    values = tuple(number(f"pareto.levels[{i}]", v) for i, v in enumerate(levels))
    return Pareto(second, values)


def _constraints(value: Any) -> tuple[tuple[Constraint, ...], float | None]:
    """The ``[constraints]`` table: metric bounds, and ``cable_min`` if given there."""
    table = _table("constraints", value)
    known = constraint_metrics()
    out: list[Constraint] = []
    cable_min: float | None = None
    for raw, level in table.items():
        key = f"constraints.{raw}"
        if raw == "cable_min":
            cable_min = number(key, level)
            if cable_min < 0.0:
                raise InputError(key, f"must be non-negative, got {cable_min!r}")
            continue
        metric, _, kind = str(raw).rpartition("_")
        if kind not in ("min", "max") or not metric:
            raise InputError(key, "a constraint is METRIC_min or METRIC_max (or cable_min)")
        metric = OBJECTIVES.get(metric, metric)
        if metric not in known:
            raise InputError(key, f"unknown metric {metric!r} (known: {', '.join(known)})")
        out.append(Constraint(metric, kind, number(key, level)))
    for c in out:
        other = next((o for o in out if o.metric == c.metric and o.kind != c.kind), None)
        if other is not None and c.kind == "min" and other.level < c.level:
            raise InputError(f"constraints.{c.key}",
                             f"exceeds constraints.{other.key} = {other.level!r}: no value meets both")
    return tuple(out), cable_min


def _envelope(value: Any) -> Envelope:
    table = _table("envelope", value)
    unknown = sorted(set(table) - {"height", "width_max"})
    if unknown:
        raise InputError(f"envelope.{unknown[0]}", "unknown key (known: height, width_max)")
    height = positive("envelope.height", table["height"]) if "height" in table else None
    width = positive("envelope.width_max", table["width_max"]) if "width_max" in table else None
    return Envelope(height, width)


def _space(
    bounds: dict[str, Bound], envelope: Envelope, congruent: bool
) -> tuple[tuple[Bound, ...], tuple[Bound, ...]]:
    """Searched and derived bounds once the envelope and congruence are applied.

    The width cap lowers each searched base's upper bound to ``width_max``; the height
    turns ``h1`` (congruent: ``h0`` and ``h1``) into a derived field whose bounds, if
    given, are constraints. Raises when no design of the bounds fits the envelope.
    """
    if congruent:
        tied = [n for n in bounds if n in TIED]
        if tied:
            raise InputError(f"params.{tied[0]}", f"congruent = true ties it to {TIED[tied[0]]}; search that")
    derived: list[Bound] = []
    if envelope.height is not None:
        gone = ("h0",) if congruent else ("h1",)
        derived = [bounds.pop(n) for n in gone if n in bounds]
    if envelope.width_max is not None:
        w = envelope.width_max
        for name in ("b0", "b1"):
            b = bounds.get(name)
            if b is None:
                continue
            if b.low >= w:
                raise InputError("envelope.width_max",
                                 f"no design fits: params.{name}.min = {b.low!r} is not below {w!r} m")
            if b.high > w:
                bounds[name] = Bound(name, b.low, w, b.low_key, "envelope.width_max")
    return tuple(bounds.values()), tuple(derived)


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
    payload = []
    for key in _PAYLOAD:
        if key in data:
            value = positive(key, data[key]) if key != "t_min" else number(key, data[key])
            payload.append((key, value))
    if "t_min" in dict(payload) and dict(payload)["t_min"] < 0.0:
        raise InputError("t_min", f"must be non-negative, got {dict(payload)['t_min']!r}")
    kw["payload"] = tuple(payload)
    if "workers" in data:
        kw["workers"] = integer("workers", data["workers"], 1)
    if "search" in data:
        kw["search"] = _search(data["search"])
    if "constraints" in data:
        kw["constraints"], cable_min = _constraints(data["constraints"])
        if cable_min is not None:
            if "cable_min" in data and float(data["cable_min"]) != cable_min:
                raise InputError("constraints.cable_min", "also given at the top level: give it once")
            kw["cable_min"] = cable_min
    kw.update(wrench_keys(data))
    if "min_capacity_narrow_median" in data:  # the same as constraints.capacity_narrow_median_min
        rho = number("min_capacity_narrow_median", data["min_capacity_narrow_median"])
        if rho < 0.0:
            raise InputError("min_capacity_narrow_median", f"must be non-negative, got {rho!r}")
        kw["constraints"] = (*kw.get("constraints", ()), Constraint("capacity_narrow_median", "min", rho))
    envelope = _envelope(data["envelope"]) if "envelope" in data else Envelope()
    kw["envelope"] = envelope
    params = _table("params", data.get("params", {}))
    bounds = {str(k): _bound(str(k), v) for k, v in params.items()}
    kw["params"], kw["derived"] = _space(bounds, envelope, bool(kw.get("congruent", False)))
    if not kw["params"]:
        raise InputError("params", "no parameter to search")
    if "pareto" in data:
        kw["pareto"] = _pareto(data["pareto"], kw.get("objective", "modulation_range"))
    if "robust" in data or "tolerance" in data:
        kw["robust"] = _robust(data, kw.get("objective", "modulation_range"))
        if kw.get("pareto") is not None and kw["pareto"].count:
            raise InputError("pareto.levels", "a robust objective needs explicit levels (a list): "
                             "the spread levels' anchor maximises the second objective nominally")
    return OptimiseSpec(**kw)


def _robust(data: Mapping[str, Any], objective: str) -> RobustObjective:
    """``[robust]`` (quantile, samples, seed) and ``[tolerance]``: maximise a quantile of the
    objective over the builds within tolerance (common random numbers)."""
    from tdesign.tolerance import RobustObjective, parse_tolerance_table

    if "tolerance" not in data:
        raise InputError("tolerance", "a [robust] objective needs a [tolerance] table")
    table = _table("robust", data.get("robust", {}))
    check_keys({f"robust.{k}": v for k, v in table.items()}, [f"robust.{k}" for k in _ROBUST_KEYS])
    quantile = number("robust.quantile", table.get("quantile", 0.1))
    samples = integer("robust.samples", table.get("samples", 32), 1)
    seed = integer("robust.seed", table.get("seed", 0), 0)
    tolerances = parse_tolerance_table(data["tolerance"])
    return RobustObjective(tolerances, metric=OBJECTIVES[objective], quantile=quantile,
                           samples=samples, seed=seed)


def parse_spec(text: str, source: str = "spec") -> OptimiseSpec:
    """Parse and validate the TOML text of an optimisation specification.

    Raises
    ------
    InputError
        Bad TOML, an unknown key, objective, parameter or constraint metric, ``min >=
        max``, an envelope no bound fits, a bad value type; the message names the key.
    """
    return spec_from_mapping(load_toml(text, source))
