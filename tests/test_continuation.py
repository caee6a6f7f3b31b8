"""The generic continuation (tdesign.continuation) on a branch known in closed form.

The toy branch ``x(F) = sqrt(C - F)`` folds at ``F = C``; a "Newton step" reaches a level
only within ``REACH`` of the last one, so long steps must be subdivided.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tdesign.continuation import FOLD_RTOL, Branch, boundary, walk_down

C = 10.0
REACH = 1.0

Point = tuple[float, float]  # (level, x)


class Toy(Branch[Point]):
    def __init__(self) -> None:
        self.calls = 0

    def refine(self, e: Point, level: float) -> Point | None:
        self.calls += 1
        if level >= C or abs(level - e[0]) > REACH:
            return None
        return level, math.sqrt(C - level)

    def level_of(self, e: Point) -> float:
        return e[0]


def margins(e: Point) -> dict[str, float]:
    return {"a": 7.5 - e[0], "b": e[1] - 1.5}  # a fails above 7.5, b above C - 2.25 = 7.75


def test_a_long_step_is_subdivided_and_a_failed_one_is_none() -> None:
    toy = Toy()
    assert toy.step((1.0, 3.0), 4.5) == (4.5, math.sqrt(5.5))  # 3.5 away: split into steps <= 1
    assert toy.step((1.0, 3.0), 40.0) is None  # beyond the fold
    assert toy.step((1.0, 3.0), 1000.0) is None  # too far for four splits


def test_the_track_stops_at_the_fold() -> None:
    levels = np.linspace(5.0, 12.0, 15)
    track = Toy().track((5.0, math.sqrt(5.0)), 0, levels)
    reached = [e is not None for e in track]
    assert reached == [bool(f < C) for f in levels]


def test_the_end_is_the_fold_and_the_first_failing_margin_sets_the_boundary() -> None:
    toy = Toy()
    f_end, e_end = toy.end((9.5, math.sqrt(0.5)), 10.5)
    assert C - 2 * FOLD_RTOL * C <= f_end < C
    assert e_end[0] == f_end
    # from 7 N towards 9 N: a (7.5 N) fails before b (7.75 N)
    f, e, name = boundary(toy, (7.0, math.sqrt(3.0)), 9.0, margins)
    assert name == "a"
    assert f == pytest.approx(7.5, abs=1e-11)
    assert e[0] == f
    # without a, b binds (at 7.75 N, before the fold)
    f, _, name = boundary(toy, (7.0, math.sqrt(3.0)), 9.0, lambda p: {"b": p[1] - 1.5})
    assert (name, f) == ("b", pytest.approx(7.75, abs=1e-11))
    # nothing fails up to the fold: the branch's end
    f, _, name = boundary(toy, (9.0, 1.0), 11.0, lambda p: {"c": 1.0})
    assert name == "branch_end"
    assert f == pytest.approx(C, rel=1e-8)


def test_walking_down_stops_at_the_first_failing_margin_or_names_the_lowest_level() -> None:
    toy = Toy()
    levels = np.linspace(1.0, 9.0, 9)
    e_max = (9.0, 1.0)
    track = toy.track(e_max, 8, levels)
    low = {"c": lambda e: {"c": e[0] - 3.25}}  # fails below 3.25 N
    f, e, name = walk_down(toy, track, levels, 8, e_max, low["c"], lambda m: ["c"])
    assert (name, e[0]) == ("c", f)
    assert f == pytest.approx(3.25, abs=1e-9)
    # every tracked level holds: the lowest is the end, named by the smallest of `lower`
    both = lambda e: {"p": e[0], "q": 2.0 * e[0]}  # noqa: E731
    assert walk_down(toy, track, levels, 8, e_max, both, lambda m: ["q", "p"]) == (1.0, (1.0, math.sqrt(9.0)), "p")
    # a level the track did not reach is where the walk stops and the boundary is sought
    gap = [*track[:4], None, *track[5:]]
    f, _, name = walk_down(toy, gap, levels, 8, e_max, both, lambda m: ["p"])
    assert (f, name) == (6.0, "branch_end")
