"""What the answer says: the active set, the sensitivities and the bounds a result sits on.

The active set and the pinned bounds read a history row of the optimum (searched fields,
geometry and metrics); :func:`sensitivity_analysis` evaluates the design at ``p (1 +- h)``
for a ladder of steps ``h`` (through a map-like callable, so a worker pool can do it) and
picks per parameter a step that stays on the same side of every limit of the modulation.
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
    "REGIME_KEYS",
    "SENSITIVITY_STEP",
    "SENSITIVITY_STEPS",
    "SMOOTH_RTOL",
    "active_set",
    "difference_scheme",
    "measure_point",
    "pinned_to_bounds",
    "sensitivities",
    "sensitivity_analysis",
]

#: A bound or constraint binds when its margin is within this share of the bound's range
#: (of ``|level|`` for a constraint).
BINDING_RTOL = 0.01
#: Relative steps of the sensitivities, ``p (1 +- h)``: the largest at which neither side
#: switches a limit of the modulation gives the central difference (see
#: :func:`difference_scheme`).
SENSITIVITY_STEPS: tuple[float, ...] = (1e-2, 1e-3, 1e-4)
#: The largest of them (the only step before the ladder).
SENSITIVITY_STEP = SENSITIVITY_STEPS[0]
#: Left and right derivatives agree (the metric is smooth at the point) within this share
#: of ``max(1, |d|)``.
SMOOTH_RTOL = 0.1
#: Keys of a metrics record whose change marks a switch of the modulation's active limit.
REGIME_KEYS: tuple[str, ...] = ("modulation_status", "f_max_limit", "f_lo_limit")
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


def active_set(
    problem: Problem, row: Mapping[str, Any], modulation_rtol: float = BINDING_RTOL
) -> dict[str, Any]:
    """Which bounds and constraints bind at ``row``, with their margins.

    The modulation's own limits (``cable_min`` on the shortest lateral cable of the
    elastic equilibria along the branch, the service conditions ``k_floor`` and ``load``)
    bind when they set an end of the branch or their margin is within ``modulation_rtol``
    of the level (the optimiser passes its polish step).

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
    limits = (row.get("f_max_limit"), row.get("f_lo_limit"))

    def modulation_row(name: str, key: str, value: float, level: float) -> None:
        margin = value - level
        details.append({"kind": "modulation", "name": name, "key": key, "side": "min", "value": value,
                        "limit": level, "margin": margin, "relative_margin": margin / level,
                        "binding": name in limits or margin <= modulation_rtol * level})

    if ok and problem.cable_min > 0.0:  # the shortest lateral cable of the elastic equilibria
        modulation_row("cable_length", "cable_min", float(row["cable_length_min"]), problem.cable_min)
    if ok and problem.k_floor > 0.0:  # k_perp is smallest at F_lo
        modulation_row("k_floor", "k_floor", float(row["k_perp_lo"]), problem.k_floor)
    if ok and problem.load > 0.0:
        capacity = min(float(row["capacity_lo"]), float(row["capacity_max"]))
        modulation_row("load", "load", capacity, problem.load)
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
Record = Mapping[str, Any]


def _regime(record: Record) -> tuple[str, ...]:
    return tuple(str(record.get(k, "")) for k in REGIME_KEYS)


def _slope(metrics: Sequence[str], a: Record, b: Record, ha: float, hb: float) -> dict[str, float | None]:
    """``(ln m(b) - ln m(a)) / (ln(1 + hb) - ln(1 + ha))`` per metric (``None`` where a
    value is not positive); ``ha``, ``hb`` signed relative offsets."""
    denom = math.log1p(hb) - math.log1p(ha)
    out: dict[str, float | None] = {}
    for m in metrics:
        va, vb = float(a.get(m, 0.0)), float(b.get(m, 0.0))
        out[m] = (math.log(vb) - math.log(va)) / denom if va > 0.0 and vb > 0.0 else None
    return out


def _agree(left: Mapping[str, float | None], right: Mapping[str, float | None]) -> bool:
    """Left and right derivatives within :data:`SMOOTH_RTOL` of each other, every metric."""
    for m, a in left.items():
        b = right[m]
        if a is None or b is None:
            return False
        if abs(a - b) > SMOOTH_RTOL * max(1.0, abs(a), abs(b)):
            return False
    return True


def difference_scheme(
    base: Record,
    ladder: Sequence[tuple[float, Record, Record]],
    metrics: Sequence[str],
) -> dict[str, Any]:
    """The sensitivity of one parameter from its records at ``p (1 +- h)`` (pure).

    The *regime* of a record is its modulation status and the conditions that set
    ``F_max`` and ``F_lo`` (:data:`REGIME_KEYS`); where it changes, an active limit of the
    modulation switches and the metrics have a kink (``F_max`` passes from one condition
    to another). The scheme is the central difference at the largest step whose both
    sides stay in the base's regime; when a side leaves it at every step (the base sits on
    the limit), the one-sided difference on the other side; ``"none"`` when neither side
    stays.

    Parameters
    ----------
    base : mapping
        Metrics record at ``p``.
    ladder : sequence of (h, up, down)
        Relative steps ``h`` (any order) with the records at ``p (1 + h)`` and ``p (1 - h)``.
    metrics : sequence of str

    Returns
    -------
    dict
        ``scheme`` ("central", "forward", "backward" or "none"), ``step`` (relative, 0.0
        for "none"), ``value`` (``{metric: d ln m / d ln p or None}``), ``left`` and
        ``right`` (the backward and forward differences at ``check_step``, the smallest
        step both sides stay in the regime; ``None`` where a side is not used),
        ``smooth`` (central, and left and right agree within :data:`SMOOTH_RTOL`: a kink
        that switches no limit shows here) and ``switches``: per side (``"up"``, ``"down"``) that leaves
        the regime, the smallest such ``step``, the ``limit`` key that changes with its
        ``from`` and ``to`` values, and ``slope``: the difference between the two smallest
        steps beyond the switch when both share the new regime (the derivative on that
        side of the kink), else ``None``.
    """
    regime = _regime(base)
    steps = sorted(ladder, key=lambda t: t[0])
    # signed offsets and records of each side, smallest step first
    sides: dict[str, list[tuple[float, Record]]] = {
        "up": [(h, up) for h, up, _ in steps], "down": [(-h, down) for h, _, down in steps]}
    none = {m: None for m in metrics}

    def stays(r: Record) -> bool:
        return _regime(r) == regime and all(float(r.get(m, 0.0)) > 0.0 for m in metrics)

    def one_sided(h: float, r: Record) -> dict[str, float | None]:
        return _slope(metrics, base, r, 0.0, h) if h > 0 else _slope(metrics, r, base, h, 0.0)

    ok = regime[0] == "ok" and all(float(base.get(m, 0.0)) > 0.0 for m in metrics)
    both = [t for t in steps if ok and stays(t[1]) and stays(t[2])]
    out: dict[str, Any] = {"scheme": "none", "step": 0.0, "check_step": 0.0, "value": dict(none),
                           "left": dict(none), "right": dict(none), "smooth": False, "switches": []}
    if both:
        h, up, down = both[-1]
        hc, up_c, down_c = both[0]  # one-sided at the smallest step: truncation error O(hc)
        left, right = one_sided(-hc, down_c), one_sided(hc, up_c)
        out.update(scheme="central", step=h, check_step=hc, value=_slope(metrics, down, up, -h, h),
                   left=left, right=right, smooth=_agree(left, right))
    elif ok:
        kept = {side: [t for t in pts if stays(t[1])] for side, pts in sides.items()}
        side = max(("up", "down"), key=lambda k: (abs(kept[k][-1][0]) if kept[k] else 0.0, k == "up"))
        if kept[side]:
            h, r = kept[side][-1]
            d = one_sided(h, r)
            out.update(scheme="forward" if h > 0 else "backward", step=abs(h), check_step=abs(h),
                       value=d, **{"right" if h > 0 else "left": d})
    for side, pts in sides.items():
        beyond = [t for t in pts if _regime(t[1]) != regime]
        if not ok or not beyond:
            continue
        (h, rec), slope = beyond[0], None
        if len(beyond) > 1 and _regime(beyond[1][1]) == _regime(rec) and _regime(rec)[0] == "ok":
            h2, rec2 = beyond[1]
            slope = _slope(metrics, rec, rec2, h, h2) if h > 0 else _slope(metrics, rec2, rec, h2, h)
        for key, was, now in zip(REGIME_KEYS, regime, _regime(rec), strict=True):
            if was != now:
                out["switches"].append({"side": side, "step": abs(h), "limit": key, "from": was,
                                        "to": now, "slope": slope})
    return out


def sensitivity_analysis(
    problem: Problem,
    x: Sequence[float],
    metrics: Sequence[str],
    mapper: MapLike = map,
    steps: Sequence[float] = SENSITIVITY_STEPS,
) -> dict[str, dict[str, Any]]:
    """``d ln m / d ln p`` of each metric ``m`` for each searched field ``p`` at ``x``, with
    its scheme, step and the limits that switch nearby (:func:`difference_scheme`).

    Each field is moved to ``p (1 +- h)`` for every ``h`` of ``steps``, every other
    searched field held (the derived fields follow: at a fixed height, ``h1`` takes up a
    change of ``h0`` or ``l0``); the spec's constraints do not enter (the physics, not
    the spec's limits). ``1 + 2 n len(steps)`` evaluations.

    Parameters
    ----------
    problem : Problem
    x : sequence of float
        The searched values [m].
    metrics : sequence of str
        Metric keys of the record.
    mapper : callable
        ``map``-like ``mapper(func, problems, points)``, e.g. an executor's ``map``.
    steps : sequence of float
        Relative steps, each in (0, 0.5).

    Returns
    -------
    dict
        ``{param: difference_scheme(...)}``.
    """
    if not steps or not all(0.0 < h < 0.5 for h in steps):
        raise ValueError(f"every relative step must be within (0, 0.5), got {list(steps)}")
    base = [float(v) for v in x]
    points = [tuple(base)]
    for i in range(len(base)):
        for h in steps:
            for sign in (1.0, -1.0):
                p = list(base)
                p[i] *= 1.0 + sign * h
                points.append(tuple(p))
    free = replace(problem, constraints=(), epsilon=None)
    records = list(mapper(measure_point, [free] * len(points), points))
    out: dict[str, dict[str, Any]] = {}
    k = 1
    for name in problem.names:
        ladder = []
        for h in steps:
            ladder.append((float(h), records[k], records[k + 1]))
            k += 2
        out[name] = difference_scheme(records[0], ladder, metrics)
    return out


def sensitivities(
    problem: Problem,
    x: Sequence[float],
    metrics: Sequence[str],
    mapper: MapLike = map,
    step: float | None = None,
) -> dict[str, dict[str, float | None]]:
    """``{param: {metric: d ln m / d ln p or None}}``: the values of
    :func:`sensitivity_analysis` (with ``step``: that single relative step)."""
    steps = SENSITIVITY_STEPS if step is None else (step,)
    detail = sensitivity_analysis(problem, x, metrics, mapper, steps)
    return {name: dict(d["value"]) for name, d in detail.items()}
