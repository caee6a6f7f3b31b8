"""Pareto mode: the epsilon-constraint runs and the non-dominated front of two objectives."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

from tdesign.optimise.problem import Problem
from tdesign.optimise.spec import Pareto

__all__ = ["epsilon_problems", "front"]


def epsilon_problems(problem: Problem, pareto: Pareto | None) -> list[Problem]:
    """One problem per level (``second >= level`` added), or ``[problem]`` without Pareto."""
    if pareto is None:
        return [problem]
    return [replace(problem, epsilon=(pareto.objective, level)) for level in pareto.levels]


def front(rows: Sequence[Mapping[str, Any]], first: str, second: str) -> list[dict[str, Any]]:
    """Non-dominated feasible rows, maximising both metrics; sorted by ``second``, ascending.

    A row dominates another when it is at least as good in both metrics and better in one;
    of rows with equal values only the first is kept.
    """
    pts = sorted(
        ((float(r[first]), float(r[second]), int(r["evaluation"]), r) for r in rows if r["feasible"]),
        key=lambda p: (-p[1], -p[0], p[2]),
    )
    out: list[dict[str, Any]] = []
    best_first = -math.inf
    for a, _b, _i, r in pts:
        if a > best_first:
            out.append(dict(r))
            best_first = a
    return out[::-1]
