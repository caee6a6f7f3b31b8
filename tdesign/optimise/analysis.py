"""What the answer says: the active set, the sensitivities and the bounds a result sits on.

All three read a history row of the optimum (searched fields, geometry and metrics);
:func:`sensitivities` also evaluates the design at ``2 n`` nearby points (through a
map-like callable, so a worker pool can do it).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import replace
from typing import Any

from tdesign.design import DesignError
from tdesign.optimise.problem import Problem
from tdesign.optimise.spec import OBJECTIVES, Bound, Constraint

__all__ = [
    "BINDING_RTOL",
    "SENSITIVITY_STEP",
    "active_set",
    "measure_point",
    "pinned_to_bounds",
    "sensitivities",
]

#: A bound or constraint binds when its margin is within this share of the bound's range
#: (of ``|level|`` for a constraint).
BINDING_RTOL = 0.01
#: Relative step of the central differences: ``p (1 +- step)``.
SENSITIVITY_STEP = 0.01
#: Metrics quantised by the workspace grid: they bind within two cells [rad].
_GRID_METRICS = ("narrow_theta_span", "narrow_mean_width")


def _bound_rows(bounds: Iterable[Bound], row: Mapping[str, Any], kind: str) -> list[dict[str, Any]]:
    out = []
    for b in bounds:
        v = float(row[b.name])
        low, high = v - b.low, b.high - v
        side, key, limit, margin = (
            ("min", b.low_key, b.low, low) if low <= high else ("max", b.high_key, b.high, high)
        )
        out.append({
            "kind": kind, "name": b.name, "key": key, "side": side, "value": v, "limit": limit,
            "margin": margin, "relative_margin": margin / b.width,
            "binding": margin <= BINDING_RTOL * b.width,
        })
    return out


def _constraint_row(c: Constraint, value: float, grid: int, key: str | None = None) -> dict[str, Any]:
    margin = c.margin(value)
    scale = max(abs(c.level), 1e-12)
    tol = 2.0 * (2.0 * math.pi / grid) if c.metric in _GRID_METRICS else BINDING_RTOL * scale
    return {
        "kind": "constraint", "name": c.metric, "key": key or f"constraints.{c.key}",
        "side": c.kind, "value": value, "limit": c.level, "margin": margin,
        "relative_margin": margin / scale, "binding": abs(margin) <= tol,
    }


def active_set(problem: Problem, row: Mapping[str, Any]) -> dict[str, Any]:
    """Which bounds and constraints bind at ``row``, with their margins.

    Returns
    -------
    dict
        ``details``: one dict per bound and constraint (``kind`` in {"bound", "derived",
        "envelope", "constraint", "modulation"}, ``name``, ``key`` of the spec, ``side``,
        ``value``, ``limit``, ``margin`` (>= 0 where it holds) [unit of the value],
        ``relative_margin``, ``binding``); ``bounds``: ``{name: "min" | "max"}`` of the
        searched fields that bind; ``constraints``: keys of the binding constraints;
        ``margins``: ``{key: margin}`` of every constraint; ``f_max_limit`` and
        ``f_lo_limit``: the conditions that set the ends of the modulation.
    """
    space = problem.space
    details = _bound_rows(space.bounds, row, "bound") + _bound_rows(space.derived, row, "derived")
    if space.height is not None:
        total = sum(float(row[n]) for n in ("h0", "l0", "h1"))
        details.append({"kind": "envelope", "name": "h0 + l0 + h1", "key": "envelope.height",
                        "side": "equal", "value": total, "limit": space.height,
                        "margin": 0.0, "relative_margin": 0.0, "binding": True})
    if space.width_max is not None:
        width = max(float(row["b0"]), float(row["b1"]))
        margin = space.width_max - width
        details.append({"kind": "envelope", "name": "max(b0, b1)", "key": "envelope.width_max",
                        "side": "max", "value": width, "limit": space.width_max,
                        "margin": margin, "relative_margin": margin / space.width_max,
                        "binding": margin <= BINDING_RTOL * space.width_max})
    ok = row["modulation_status"] == "ok"
    for c in problem.constraints:
        details.append(_constraint_row(c, float(row[c.metric]), problem.grid))
    if problem.epsilon is not None:
        key, level = problem.epsilon
        c = Constraint(OBJECTIVES[key], "min", level)
        details.append(_constraint_row(c, float(row[c.metric]), problem.grid, f"pareto.{key}"))
    if problem.cable_min > 0.0 and ok:
        limits = (row.get("f_max_limit"), row.get("f_lo_limit"))
        margin = float(row["cable_length_min"]) - problem.cable_min
        details.append({"kind": "modulation", "name": "cable_length", "key": "cable_min",
                        "side": "min", "value": float(row["cable_length_min"]),
                        "limit": problem.cable_min, "margin": margin,
                        "relative_margin": margin / problem.cable_min,
                        "binding": "cable_length" in limits})
    searched = {"bound", "derived"}
    return {
        "details": details,
        "bounds": {d["name"]: d["side"] for d in details if d["kind"] in searched and d["binding"]},
        "constraints": [d["key"] for d in details if d["kind"] not in searched and d["binding"]],
        "margins": {d["key"]: d["margin"] for d in details if d["kind"] not in searched},
        "f_max_limit": str(row.get("f_max_limit", "")),
        "f_lo_limit": str(row.get("f_lo_limit", "")),
    }


def pinned_to_bounds(active: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The searched (or derived) fields that sit on a bound of the search box.

    Each entry: ``name``, ``side`` ("min" or "max"), ``key`` (the spec key of the bound:
    ``params.l0.max``, or ``envelope.width_max`` where the envelope caps a base) and
    ``value`` [m].
    """
    return [
        {k: d[k] for k in ("name", "side", "key", "value")}
        for d in active["details"] if d["kind"] in ("bound", "derived") and d["binding"]
    ]


def measure_point(problem: Problem, x: Sequence[float]) -> dict[str, float | int | str]:
    """Metrics of the design at ``x`` whether or not ``x`` is inside the search box
    (an invalid design gives ``modulation_status = "error: ..."``)."""
    try:
        return problem.measure(problem.space.design(x))
    except (DesignError, ValueError, ArithmeticError, RuntimeError) as exc:
        return {"modulation_status": f"error: {type(exc).__name__}: {exc}"[:200]}


MapLike = Callable[[Callable[..., Any], Iterable[Any], Iterable[Any]], Iterable[Any]]


def sensitivities(
    problem: Problem,
    x: Sequence[float],
    metrics: Sequence[str],
    mapper: MapLike = map,
    step: float = SENSITIVITY_STEP,
) -> dict[str, dict[str, float | None]]:
    """``d ln m / d ln p`` of each metric ``m`` for each searched field ``p`` at ``x``.

    Central differences in ``ln p``: ``(ln m(p (1 + step)) - ln m(p (1 - step))) /
    (ln(1 + step) - ln(1 - step))``, every other searched field held (the derived fields
    follow: at a fixed height, ``h1`` takes up a change of ``h0`` or ``l0``). ``None``
    where the modulation fails at either point or a value is not positive.

    Parameters
    ----------
    problem : Problem
    x : sequence of float
        The searched values [m].
    metrics : sequence of str
        Metric keys of the record.
    mapper : callable
        ``map``-like ``mapper(func, problems, points)``, e.g. an executor's ``map``.
    step : float
        Relative step, in (0, 0.5).

    Returns
    -------
    dict
        ``{param: {metric: value or None}}``.
    """
    base = [float(v) for v in x]
    points = []
    for i in range(len(base)):
        for sign in (1.0, -1.0):
            p = list(base)
            p[i] *= 1.0 + sign * step
            points.append(tuple(p))
    free = replace(problem, constraints=(), epsilon=None)  # the physics, not the spec's limits
    records = list(mapper(measure_point, [free] * len(points), points))
    denom = math.log1p(step) - math.log1p(-step)
    out: dict[str, dict[str, float | None]] = {}
    for i, name in enumerate(problem.names):
        up, down = records[2 * i], records[2 * i + 1]
        values: dict[str, float | None] = {}
        for m in metrics:
            fine = all(r.get("modulation_status") == "ok" for r in (up, down))
            a, b = (float(r.get(m, 0.0)) if fine else 0.0 for r in (up, down))
            values[m] = (math.log(a) - math.log(b)) / denom if fine and a > 0 and b > 0 else None
        out[name] = values
    return out
