"""Pareto mode: the epsilon-constraint runs and the non-dominated front of two objectives.

Two ways to place the levels of ``second >= level``: given in the spec (one run each), or
spread (``levels = N``). The main objective's optimum is one anchor of the front (its
``second`` is where the trade-off starts: every design with a lower ``second`` is
dominated by it), a search maximising ``second`` under the spec's constraints is the
other, and each of the ``N`` runs then splits the widest gap of the front found so far
(:func:`widest_gap`), so no run is spent where the front does not exist and the points
spread along it; a gap a run could not fill is not searched again.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Mapping, Sequence
from dataclasses import replace
from typing import Any

from tdesign.optimise.problem import Problem
from tdesign.optimise.spec import Pareto

__all__ = ["SAME_RTOL", "anchor_problem", "epsilon_problems", "front", "widest_gap"]

#: Relative difference below which two values of a metric are the same on the front.
SAME_RTOL = 1e-9


def epsilon_problems(problem: Problem, pareto: Pareto | None) -> list[Problem]:
    """One problem per given level (``second >= level`` added), or ``[problem]`` without
    Pareto or with spread levels (their problems follow from the anchors)."""
    if pareto is None or pareto.count:
        return [problem]
    return [replace(problem, epsilon=(pareto.objective, level)) for level in pareto.levels]


def anchor_problem(problem: Problem, pareto: Pareto) -> Problem:
    """The second anchor: maximise ``pareto.objective`` under the spec's constraints."""
    return replace(problem, objective=pareto.objective, epsilon=None)


def widest_gap(
    points: Sequence[Mapping[str, Any]], first: str, second: str,
    closed: Collection[tuple[int, int]] = (),
) -> tuple[tuple[int, int], float] | None:
    """The widest gap between neighbours of a front and the level that splits it.

    Parameters
    ----------
    points : sequence of mapping
        A :func:`front` (sorted by ``second``, ascending; each with an ``evaluation``).
    first, second : str
        The two metrics.
    closed : collection of (int, int)
        Gaps (``evaluation`` numbers of their two ends) already searched in vain.

    Returns
    -------
    ((int, int), float) or None
        The gap's ends and the middle of its ``second`` values; ``None`` when every gap
        is closed or the front has fewer than two points. Widths are distances in both
        metrics, each relative to its span over the front.
    """
    if len(points) < 2:
        return None
    a = [float(p[first]) for p in points]
    b = [float(p[second]) for p in points]
    span_a, span_b = (max(v) - min(v) or 1.0 for v in (a, b))
    best: tuple[float, tuple[int, int], float] | None = None
    for i in range(len(points) - 1):
        pair = (int(points[i]["evaluation"]), int(points[i + 1]["evaluation"]))
        if pair in closed or not b[i + 1] > b[i]:
            continue
        width = math.hypot((a[i] - a[i + 1]) / span_a, (b[i + 1] - b[i]) / span_b)
        if best is None or width > best[0]:
            best = (width, pair, (b[i] + b[i + 1]) / 2)
    return None if best is None else (best[1], best[2])


def front(rows: Sequence[Mapping[str, Any]], first: str, second: str) -> list[dict[str, Any]]:
    """Non-dominated feasible rows, maximising both metrics; sorted by ``second``, ascending.

    A row dominates another when it is at least as good in both metrics and better in one;
    values within :data:`SAME_RTOL` of each other count as equal, so of the rows of one
    design evaluated twice (a run's seed is an earlier run's point, up to the rounding
    of the search's unit scaling) only one is kept.
    """
    pts = sorted(
        ((float(r[first]), float(r[second]), int(r["evaluation"]), r) for r in rows if r["feasible"]),
        key=lambda p: (-p[1], -p[0], p[2]),
    )
    out: list[dict[str, Any]] = []
    best_first = -math.inf
    for a, _b, _i, r in pts:
        if not out or a > best_first + SAME_RTOL * abs(best_first):
            out.append(dict(r))
            best_first = a
    return out[::-1]
