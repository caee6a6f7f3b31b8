"""Continuation along a force level and the ends of a branch, for any kind of equilibrium.

A branch is followed from level to level by a Newton step from the neighbouring level
(:meth:`Branch.refine`); a step that fails is split at the geometric mean of its levels
(their mean unless both are positive), up to :data:`STEP_DEPTH` times. Where the branch
meets a condition, :func:`boundary` finds the level: the fold of the branch by bisection
(:meth:`Branch.end`), the zero of a named margin by Brent's method
(:func:`tdesign.roots.brentq`, :meth:`Branch.root`).

:class:`Branch` does this in Python on any equilibrium type (a stack's,
:mod:`tdesign.stack.modulation`); the single module's branch is compiled
(:mod:`tdesign.kernels.continuation`) and meets the same :class:`Continuation` protocol.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any, Generic, Protocol, TypeVar

import numpy as np

from tdesign.kernels.continuation import STEP_DEPTH

__all__ = ["FOLD_RTOL", "STEP_DEPTH", "XTOL", "Branch", "Continuation", "boundary", "python_root", "walk_down"]

#: Brent's absolute tolerance on the level, relative to ``max(1, F)``.
XTOL = 1e-12
#: Bisection tolerance of the end (fold) of a branch, relative to ``max(1, F)``.
FOLD_RTOL = 1e-9

E = TypeVar("E")
Margins = Callable[[E], dict[str, float]]


class Continuation(Protocol[E]):
    """What :func:`boundary` needs of a branch."""

    def level_of(self, e: E) -> float:
        """The level ``F`` of an equilibrium of the branch [N]."""

    def step(self, e: E, level: float) -> E | None:
        """Equilibrium at ``level`` from ``e`` (at a nearby level), or None."""

    def end(self, e_ok: E, f_bad: float) -> tuple[float, E]:
        """Last level of the branch between ``e_ok`` and ``f_bad``, and its equilibrium."""

    def root(self, e_ok: E, f_bad: float, name: str, margins: Margins[E]) -> tuple[float, E] | None:
        """Where margin ``name`` crosses zero between ``e_ok`` and ``f_bad``, or None."""


class Branch(Generic[E]):
    """Continuation in Python: :meth:`refine` (to be given) per step."""

    def refine(self, e: E, level: float) -> E | None:
        """One Newton step from ``e`` to ``level``; None when it fails."""
        raise NotImplementedError

    def level_of(self, e: E) -> float:
        """The level ``F`` of ``e`` [N]."""
        raise NotImplementedError

    def step(self, e: E, level: float, depth: int = STEP_DEPTH) -> E | None:
        """Equilibrium at ``level`` from ``e`` (at a nearby level), subdividing if needed."""
        new = self.refine(e, level)
        if new is not None or depth == 0:
            return new
        f0 = self.level_of(e)
        mid = math.sqrt(level * f0) if level > 0 and f0 > 0 else 0.5 * (level + f0)
        half = self.step(e, mid, depth - 1)
        return None if half is None else self.step(half, level, depth - 1)

    def track(self, seed: E, seed_index: int, levels: np.ndarray[Any, np.dtype[np.float64]]) -> list[E | None]:
        """Equilibria at every level, continued outward from ``levels[seed_index]``."""
        out: list[E | None] = [None] * len(levels)
        out[seed_index] = seed
        for direction in (1, -1):
            e: E | None = seed
            i = seed_index + direction
            while e is not None and 0 <= i < len(levels):
                e = self.step(e, float(levels[i]))
                out[i] = e
                i += direction
        return out

    def follow(self, e: E, levels: np.ndarray[Any, np.dtype[np.float64]]) -> list[E]:
        """Equilibria at ``levels`` in turn from ``e``, up to the first one not reached."""
        out = []
        e_c: E | None = e
        for f in levels:
            e_c = self.step(e_c, float(f)) if e_c is not None else None
            if e_c is None:
                break
            out.append(e_c)
        return out

    def end(self, e_ok: E, f_bad: float) -> tuple[float, E]:
        """Last level of the branch between ``e_ok`` and ``f_bad`` (bisection to
        :data:`FOLD_RTOL`, each trial a step of depth 2 from the last one reached)."""
        f_ok = self.level_of(e_ok)
        for _ in range(60):
            if abs(f_bad - f_ok) <= FOLD_RTOL * max(1.0, abs(f_ok)):
                break
            mid = 0.5 * (f_ok + f_bad)
            e = self.step(e_ok, mid, depth=2)
            if e is None:
                f_bad = mid
            else:
                f_ok, e_ok = mid, e
        return f_ok, e_ok

    def root(self, e_ok: E, f_bad: float, name: str, margins: Margins[E]) -> tuple[float, E] | None:
        """:func:`python_root`."""
        return python_root(self, e_ok, f_bad, name, margins)


def python_root(
    branch: Continuation[E], e_ok: E, f_bad: float, name: str, margins: Margins[E]
) -> tuple[float, E] | None:
    """Where margin ``name`` crosses zero between ``e_ok`` (it holds) and ``f_bad`` (it
    fails), with its equilibrium: :func:`tdesign.roots.brentq` on ``g(F)``, the margin at
    ``F`` reached from ``e_ok`` (``-1`` where no step reaches it), to :data:`XTOL`. None
    when ``g`` does not change sign (the condition fails only off the branch)."""
    from tdesign.roots import brentq

    def g(level: float) -> float:
        e = branch.step(e_ok, level)
        return -1.0 if e is None else margins(e)[name]

    f_ok = branch.level_of(e_ok)
    if not (g(f_ok) >= 0.0 > g(f_bad)):
        return None
    root = float(brentq(g, f_ok, f_bad, xtol=XTOL * max(1.0, abs(f_ok)), rtol=1e-15))
    e_root = branch.step(e_ok, root)
    assert e_root is not None  # brentq only evaluated levels where the branch exists
    return root, e_root


def boundary(branch: Continuation[E], e_ok: E, f_bad: float, margins: Margins[E]) -> tuple[float, E, str]:
    """Level between ``e_ok`` (every condition holds) and ``f_bad`` where the first one fails.

    The fold when the branch ends before ``f_bad`` with every condition holding there
    (``"branch_end"``); else the root nearest ``e_ok`` among the margins that fail at
    ``f_bad`` (or at the fold), named; ``e_ok`` itself with ``"branch_end"`` when none
    changes sign on the branch.
    """
    e_bad = branch.step(e_ok, f_bad)
    limit_if_none = ""
    if e_bad is None:
        f_end, e_end = branch.end(e_ok, f_bad)
        if min(margins(e_end).values()) >= 0.0:
            return f_end, e_end, "branch_end"
        f_bad, e_bad, limit_if_none = f_end, e_end, "branch_end"
    failing = [k for k, v in margins(e_bad).items() if v < 0.0]
    f_ok = branch.level_of(e_ok)
    best: tuple[float, E, str] | None = None
    for name in failing:
        found = branch.root(e_ok, f_bad, name, margins)
        if found is not None and (best is None or abs(found[0] - f_ok) < abs(best[0] - f_ok)):
            best = (found[0], found[1], name)
    if best is None:
        return f_ok, e_ok, limit_if_none or "branch_end"
    # the root is the last level where the condition holds up to brentq's tolerance
    return best


def walk_down(
    branch: Continuation[E], track: Sequence[E | None], levels: np.ndarray[Any, np.dtype[np.float64]],
    i_max: int, e_max: E, margins: Margins[E], lower: Callable[[dict[str, float]], Sequence[str]],
) -> tuple[float, E, str]:
    """The low end of a branch: from ``e_max`` down the tracked ``levels[:i_max + 1]``
    while every margin holds, then :func:`boundary` to the level where one fails.

    ``track[i]`` is the branch's equilibrium at ``levels[i]`` (None where it was not
    reached); levels at or above ``e_max``'s are skipped. When every tracked level holds,
    the lowest is the end, named by the smallest of the margins ``lower(margins)`` (the
    conditions that bound a branch from below: ``f_min``, the lateral ``t_min``).
    """
    e_ok = e_max
    for i in range(i_max, -1, -1):
        f = float(levels[i])
        if f >= branch.level_of(e_ok):
            continue
        e = track[i]
        if e is None or min(margins(e).values()) < 0.0:
            return boundary(branch, e_ok, f, margins)
        e_ok = e
    m = margins(e_ok)
    return branch.level_of(e_ok), e_ok, min(lower(m), key=lambda k: m[k])
