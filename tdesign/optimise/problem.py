"""The problem: a point of the search space, its design, metrics and score (picklable).

:class:`Space` maps the searched values to a design at the designer's scale (the
envelope's height holds exactly by construction, congruent fields are tied);
:func:`score` turns a metrics record into one number for the search, with a continuous
violation for infeasible designs; :class:`Problem` evaluates a point in a worker process.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from tdesign.design import Design, DesignError
from tdesign.errors import InputError
from tdesign.metrics import CAPACITY_KEYS, MODULATION_KEYS, metric_names
from tdesign.optimise.spec import GEOMETRY, OBJECTIVES, Bound, Constraint, OptimiseSpec
from tdesign.regions import Regions
from tdesign.wrench.sets import WrenchSet

if TYPE_CHECKING:
    from tdesign.tolerance import RobustObjective

__all__ = [
    "EXTRA_KEYS",
    "INFEASIBLE_OFFSET",
    "Evaluation",
    "Problem",
    "Space",
    "modulation_record",
    "score",
]

#: Score of an infeasible design is this plus its violation; feasible scores are <= 0.
INFEASIBLE_OFFSET = 100.0

#: Columns the optimiser adds to each metrics record (from the same modulation run): the
#: shortest lateral cable along the branch [m], the capacity margin [N] and the eigenvalues
#: of the Cartesian stiffness at P [N/m] at both ends, all of the elastic equilibria.
EXTRA_KEYS: tuple[str, ...] = (
    "cable_length_min", "capacity_lo", "capacity_max", "kp_min_lo", "kp_max_lo", "kp_min_max",
    "kp_max_max",
)

#: Narrow joint area at which the "modulation failed" part of the violation halves [rad^2].
_AREA_REF = 0.1
#: Violation of a design whose evaluation raised.
_ERROR_VIOLATION = 10.0
#: Violation of a point outside the envelope or the derived bounds, plus its distance.
_OUTSIDE_VIOLATION = 5.0
_METRICS = ("workspace", "modulation")


@dataclass(frozen=True)
class Space:
    """The searched fields and how they make a design.

    Attributes
    ----------
    base : Design
        Every field not searched (payload, force limits, cable stiffnesses) comes from it.
    bounds : tuple of Bound
        The searched fields [m].
    congruent : bool
        ``b1 = b0`` and ``h1 = h0``.
    height : float or None
        ``h0 + l0 + h1`` [m]: ``h1 = height - h0 - l0`` (congruent: ``h0 = h1 =
        (height - l0) / 2``), so the equality holds exactly.
    width_max : float or None
        Upper bound of ``max(b0, b1)`` [m].
    derived : tuple of Bound
        Bounds of the computed heights, checked as constraints.
    """

    base: Design
    bounds: tuple[Bound, ...]
    congruent: bool = False
    height: float | None = None
    width_max: float | None = None
    derived: tuple[Bound, ...] = ()

    @classmethod
    def from_spec(cls, spec: OptimiseSpec, base: Design) -> Space:
        """The space of ``spec`` around ``base``; raises when no design fits the envelope."""
        space = cls(base, spec.params, spec.congruent, spec.envelope.height,
                    spec.envelope.width_max, spec.derived)
        space.check()
        return space

    @property
    def names(self) -> tuple[str, ...]:
        """Searched fields."""
        return tuple(b.name for b in self.bounds)

    def _range(self, name: str) -> tuple[float, float]:
        b = next((b for b in self.bounds if b.name == name), None)
        value = float(getattr(self.base, name))
        return (b.low, b.high) if b is not None else (value, value)

    def check(self) -> None:
        """Refuse an envelope no point of the bounds fits (:class:`InputError`)."""
        if self.width_max is not None:
            searched = set(self.names) | ({"b1"} if self.congruent else set())
            for name in ("b0", "b1"):
                if name not in searched and float(getattr(self.base, name)) > self.width_max:
                    raise InputError("envelope.width_max", f"no design fits: {name} = "
                                     f"{getattr(self.base, name):g} m of the base is not searched")
        if self.height is None:
            return
        l_lo, l_hi = self._range("l0")
        if self.congruent:
            name, lo, hi = "h0", (self.height - l_hi) / 2, (self.height - l_lo) / 2
        else:
            h_lo, h_hi = self._range("h0")
            name, lo, hi = "h1", self.height - h_hi - l_hi, self.height - h_lo - l_lo
        d = next((b for b in self.derived if b.name == name), None)
        lo_ok, hi_ok = (d.low, d.high) if d is not None else (0.0, math.inf)
        if max(lo, lo_ok) > min(hi, hi_ok) or hi <= 0.0:
            raise InputError("envelope.height", f"no design fits: {name} = height - ... ranges over "
                             f"[{lo:.4g}, {hi:.4g}] m, outside its bounds [{lo_ok:.4g}, {hi_ok:.4g}] m")

    def fields(self, x: Sequence[float]) -> dict[str, float]:
        """The geometry of ``x``: searched, tied and derived fields [m]."""
        out = {b.name: float(v) for b, v in zip(self.bounds, x, strict=True)}

        def get(name: str) -> float:
            return out.get(name, float(getattr(self.base, name)))

        if self.congruent:
            out["b1"] = get("b0")
        if self.height is not None:
            if self.congruent:
                out["h0"] = out["h1"] = (self.height - get("l0")) / 2
            else:
                out["h1"] = self.height - get("h0") - get("l0")
        elif self.congruent:
            out["h1"] = get("h0")
        return out

    def geometry(self, x: Sequence[float]) -> dict[str, float]:
        """All five geometry fields of ``x`` [m]."""
        out = {n: float(getattr(self.base, n)) for n in GEOMETRY}
        out.update(self.fields(x))
        return out

    def violation(self, x: Sequence[float]) -> float:
        """Relative distance of ``x``'s derived fields from their bounds and of its width
        from ``width_max`` (0 inside)."""
        g = self.geometry(x)
        total = 0.0
        for b in self.derived:
            v = g[b.name]
            total += (max(0.0, b.low - v) + max(0.0, v - b.high)) / b.width
        for name in ("h0", "h1"):
            if g[name] <= 0.0:
                total += 1.0 - g[name] / max(self.height or 1.0, 1e-12)
        if self.width_max is not None:
            total += max(0.0, max(g["b0"], g["b1"]) - self.width_max) / self.width_max
        return total

    def design(self, x: Sequence[float], name: str | None = None) -> Design:
        """The design at ``x`` (raises :class:`~tdesign.design.DesignError` when invalid)."""
        return self.base.replace(name=name or self.base.name, **self.fields(x))

    def point(self, design: Design) -> tuple[float, ...]:
        """The searched values of a design."""
        return tuple(float(getattr(design, n)) for n in self.names)

    def contains(self, x: Sequence[float]) -> bool:
        """Whether ``x`` is within the bounds and meets the envelope and derived bounds."""
        inside = all(b.low <= v <= b.high for b, v in zip(self.bounds, x, strict=True))
        return inside and self.violation(x) == 0.0


@dataclass(frozen=True)
class Evaluation:
    """One evaluated design: searched values, score, feasibility and the metrics record."""

    x: tuple[float, ...]
    objective: float
    feasible: bool
    violation: float
    metrics: dict[str, float | int | str]


def _shortfall(c: Constraint, value: float) -> float:
    """Relative violation of one constraint (0 when it holds)."""
    return max(0.0, -c.margin(value)) / max(abs(c.level), 1e-12)


def score(
    metrics: Mapping[str, Any],
    objective: str,
    constraints: Sequence[Constraint] = (),
    epsilon: tuple[str, float] | None = None,
) -> tuple[float, bool, float]:
    """``(objective, feasible, violation)`` of a metrics record (smaller objective is better).

    Feasible: ``-value`` of the objective. Infeasible: ``INFEASIBLE_OFFSET + violation``
    with ``violation`` the sum of

    - ``2`` when there is no narrow region;
    - ``2 * shortfall`` of every constraint on a workspace metric, with ``shortfall`` the
      distance from the level relative to ``|level|``;
    - when the modulation is not ``"ok"``: ``1 + A_ref / (A_ref + narrow_joint_area)``,
      with ``A_ref = 0.1 rad^2`` (a larger narrow region is closer to holding an
      admissible, stable narrow equilibrium); else the ``shortfall`` of every
      constraint on a modulation metric;
    - for an epsilon constraint ``(key, level)``: the shortfall of ``value >= level``;
    - ``metrics["geometry_violation"]`` when present (outside the envelope).
    """
    violation = float(metrics.get("geometry_violation", 0.0))
    area = float(metrics["narrow_joint_area_rad2"])
    if area <= 0.0:
        violation += 2.0
    ok = metrics["modulation_status"] == "ok"
    for c in constraints:
        if c.metric in MODULATION_KEYS:
            violation += _shortfall(c, float(metrics[c.metric])) if ok else 0.0
        elif c.metric in CAPACITY_KEYS:
            violation += _shortfall(c, float(metrics[c.metric]))
        else:
            violation += 2.0 * _shortfall(c, float(metrics[c.metric]))
    if not ok:
        violation += 1.0 + _AREA_REF / (_AREA_REF + max(area, 0.0))
    if epsilon is not None:
        key, level = epsilon
        violation += _shortfall(Constraint(OBJECTIVES[key], "min", level), float(metrics[OBJECTIVES[key]]))
    if violation > 0.0:
        return INFEASIBLE_OFFSET + violation, False, violation
    return -float(metrics[OBJECTIVES[objective]]), True, 0.0


def modulation_record(
    design: Design, ratio: float, delta: float, cable_min: float, f_min: float, region: Regions,
    k_floor: float = 0.0, load: float = 0.0,
) -> dict[str, float | int | str]:
    """The ``modulation`` group of :func:`tdesign.metrics.evaluate` plus :data:`EXTRA_KEYS`.

    One run of :func:`tdesign.modulation.modulation` gives both: the record follows the
    metrics conventions (every number ``0.0`` unless the status is ``"ok"``), and
    ``cable_length_min`` is the shortest lateral cable of the elastic equilibria along the
    branch from ``F_lo`` to ``F_max`` [m] (``0.0`` unless ``"ok"``), checked against
    ``cable_min`` by the modulation itself: near zero length a cable's stiffness diverges.
    """
    from tdesign.metrics import modulation_record as metrics_record
    from tdesign.modulation import modulation

    result = modulation(design, ratio=ratio, delta=delta, cable_min=cable_min, f_min=f_min,
                        k_floor=k_floor, load=load, region=region)
    out: dict[str, float | int | str] = dict(metrics_record(result))
    out.update(dict.fromkeys(EXTRA_KEYS, 0.0))
    if out["modulation_status"] != "ok":
        return out
    values = {key: float(getattr(result, key)) for key in EXTRA_KEYS}
    if all(math.isfinite(v) for v in values.values()):
        out.update(values)
    return out


def _blank_record(
    status: str, groups: tuple[str, ...] = _METRICS, robust: bool = False
) -> dict[str, float | int | str]:
    """A record of zeros whose modulation status says why nothing was computed (with the
    robust keys when the problem has a robust objective)."""
    out: dict[str, float | int | str] = {
        k: (0 if k.startswith(("n_", "lp_")) else 0.0) for k in metric_names(groups)
    }
    out.update({"modulation_status": status[:200], "f_lo_limit": "", "f_max_limit": ""})
    out.update(dict.fromkeys(EXTRA_KEYS, 0.0))
    if robust:
        out.update({"robust_value": 0.0, "robust_failed": 0})
    return out


@dataclass(frozen=True)
class Problem:
    """Design, metrics and score of a point ``x`` of the search space (picklable).

    Calling the problem returns the score alone (the DE-compatible objective).
    """

    space: Space
    objective: str = "modulation_range"
    constraints: tuple[Constraint, ...] = ()
    cable_min: float = 0.005
    f_min: float = 1.0
    grid: int = 600
    ratio: float = 2.0
    delta: float = 1e-3
    method: str = "auto"
    epsilon: tuple[str, float] | None = None
    wrench: WrenchSet | None = None
    capacity: bool = False
    robust: RobustObjective | None = None
    k_floor: float = 0.0
    load: float = 0.0

    @classmethod
    def from_spec(cls, spec: OptimiseSpec, base: Design) -> Problem:
        """The problem of ``spec`` with the payload applied to ``base``."""
        base = base.replace(**dict(spec.payload)) if spec.payload else base
        return cls(Space.from_spec(spec, base), spec.objective, spec.constraints, spec.cable_min,
                   spec.f_min, spec.grid, spec.ratio, spec.delta, spec.method,
                   wrench=spec.wrench, capacity=spec.uses_capacity, robust=spec.robust,
                   k_floor=spec.k_floor, load=spec.load)

    @property
    def groups(self) -> tuple[str, ...]:
        """Metric groups of the record: the capacity group when the specification uses it."""
        return (*_METRICS, "capacity") if self.capacity else _METRICS

    @property
    def base(self) -> Design:
        """The base design (payload applied)."""
        return self.space.base

    @property
    def bounds(self) -> tuple[Bound, ...]:
        """Bounds of the searched fields."""
        return self.space.bounds

    @property
    def names(self) -> tuple[str, ...]:
        """Searched fields."""
        return self.space.names

    def score(self, metrics: Mapping[str, Any]) -> tuple[float, bool, float]:
        """:func:`score` under this problem's constraints; with a robust objective a
        feasible design scores by the quantile ``robust_value`` instead of its nominal value."""
        objective, feasible, violation = score(metrics, self.objective, self.constraints, self.epsilon)
        if self.robust is not None and feasible:
            objective = -float(metrics.get("robust_value", 0.0))
        return objective, feasible, violation

    def _with_robust(self, design: Design, metrics: dict[str, float | int | str]) -> None:
        """Add ``robust_value`` (the quantile over the common samples; ``0.0`` unless the
        nominal design is feasible) and ``robust_failed`` to a record."""
        if self.robust is None:
            return
        metrics["robust_value"], metrics["robust_failed"] = 0.0, 0
        if score(metrics, self.objective, self.constraints, self.epsilon)[1]:
            rv = self.robust.evaluate(design, grid=self.grid, ratio=self.ratio, delta=self.delta,
                                      cable_min=self.cable_min, f_min=self.f_min,
                                      k_floor=self.k_floor, load=self.load)
            metrics["robust_value"], metrics["robust_failed"] = rv.value, rv.failed

    def measure(self, design: Design) -> dict[str, float | int | str]:
        """Metrics of ``design`` (keys of :func:`tdesign.metrics.evaluate` for :attr:`groups`
        and :data:`EXTRA_KEYS`); the modulation is skipped (status ``"skipped"``) when the
        design has no narrow region or misses a constraint on a workspace metric."""
        from tdesign.metrics import workspace_record
        from tdesign.workspace import resolving_regions, summarize

        summary = summarize(design, self.grid, self.method)
        metrics: dict[str, float | int | str] = dict(workspace_record(summary))
        region = resolving_regions(design, summary)
        short = any(
            c.margin(float(metrics[c.metric])) < 0.0
            for c in self.constraints if c.metric in metrics
        )
        if short or not region.narrow.any():
            skipped = _blank_record("skipped")
            metrics.update({k: skipped[k] for k in (*MODULATION_KEYS, *EXTRA_KEYS)})
        else:
            metrics.update(modulation_record(design, self.ratio, self.delta, self.cable_min,
                                             self.f_min, region, self.k_floor, self.load))
        if self.capacity:
            from tdesign.wrench.summary import capacity_record

            metrics.update(capacity_record(design, summary, self.method, self.wrench))
        return metrics

    def evaluate(self, x: Sequence[float]) -> Evaluation:
        """Metrics and score of ``x``; never raises for a point inside the bounds.

        A point outside the envelope or the derived bounds is not evaluated (status
        ``"outside_envelope"``) and scores by its distance.
        """
        point = tuple(float(v) for v in x)
        outside = self.space.violation(point)
        if outside > 0.0:
            metrics = _blank_record("outside_envelope", self.groups, self.robust is not None)
            violation = _OUTSIDE_VIOLATION + outside
            return Evaluation(point, INFEASIBLE_OFFSET + violation, False, violation, metrics)
        try:
            design = self.space.design(point)
            metrics = self.measure(design)
            self._with_robust(design, metrics)
        except (DesignError, ValueError, ArithmeticError, RuntimeError) as exc:
            metrics = _blank_record(f"error: {type(exc).__name__}: {exc}", self.groups,
                                    self.robust is not None)
            return Evaluation(point, INFEASIBLE_OFFSET + _ERROR_VIOLATION, False,
                              _ERROR_VIOLATION, metrics)
        objective, feasible, violation = self.score(metrics)
        return Evaluation(point, objective, feasible, violation, metrics)

    def evaluate_design(self, design: Design) -> Evaluation:
        """:meth:`evaluate` of a given design (e.g. the base) as it is: its own lengths,
        not those its point in the space recomputes (``height - h0 - l0`` may differ from
        its ``h1`` by a rounding); a design outside the envelope is measured but infeasible.
        """
        point = self.space.point(design)
        outside = self.space.violation(point)
        metrics = self.measure(design)
        self._with_robust(design, metrics)
        objective, feasible, violation = self.score(metrics)
        if outside > 0.0:
            violation += _OUTSIDE_VIOLATION + outside
            return Evaluation(point, INFEASIBLE_OFFSET + violation, False, violation, metrics)
        return Evaluation(point, objective, feasible, violation, metrics)

    def __call__(self, x: Sequence[float]) -> float:
        return self.evaluate(x).objective

