"""One Brent iteration (tdesign.kernels.brent) walks scipy's iterates.

Each case drives :func:`~tdesign.kernels.brent.advance` by hand and compares every point it
asks for, and the root, with the points :func:`scipy.optimize.brentq` evaluates (recorded by
the function itself). The cases reach each branch of the iteration: inverse quadratic
interpolation and the secant, a rejected short step, bisection, the minimum step
``delta`` near the root, an exact zero, a jump, and roots where ``rtol |x|`` dominates.
Plain Python under ``NUMBA_DISABLE_JIT`` in well under a second (``make mutation``).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from scipy.optimize import brentq as scipy_brentq

from tdesign.kernels import brent

CASES: dict[str, tuple[Callable[[float], float], float, float]] = {
    "cos": (lambda x: math.cos(x) - x, 0.0, 1.0),
    "cubic": (lambda x: x**3 - 2.0 * x - 5.0, 2.0, 3.0),
    "flat": (lambda x: (x - 0.3) ** 5, -1.0, 1.0),  # interpolation fails: bisection
    "jump": (lambda x: 1.0 if x < 0.3 else -1.0, 0.0, 1.0),
    "exact_line": (lambda x: 2.0 * x - 1.0, 0.0, 4.0),  # the secant lands on the root
    "exp": (lambda x: math.exp(x) - 1e3, 0.0, 20.0),
    "tanh": (lambda x: math.tanh(50 * (x - 0.7)), -5.0, 5.0),
    "reversed": (lambda x: 1.0 - x * x, 0.0, 3.0),  # f(a) > 0 > f(b)
    "large_x": (lambda x: math.log(x) - math.log(3e7), 1e7, 1e8),  # rtol |x| is the tolerance
    "negative": (lambda x: x**3 + 8.0, -5.0, 0.5),
    "swapped_bracket": (lambda x: x * x - 2.0, 2.0, 0.0),  # b < a
    "atan": (lambda x: math.atan(x - 0.25) + 1e-3 * x, -10.0, 30.0),
}
#: Cases on dyadic numbers where a comparison of the step with its bounds is decided by a hair
#: (a random search for inputs that tell each rule of brentq.c from a close variant found them).
EDGE_CASES: list[tuple[Callable[[float], float], float, float, float, float]] = [
    # half the bracket is exactly delta: not done yet (brentq.c: fabs(sbis) < delta)
    (lambda x: -8.0 * (x + 0.125), -0.25, 0.0, 0.25, 8.881784197001252e-16),
    # an extrapolated step between 3 |sbis| - delta and 3 |sbis| + delta is refused
    (lambda x: (x - 0.375) ** 3 - (x - 0.375), 1.75, -1.375, 0.5, 3.552713678800501e-15),
    # an extrapolated step between 3 |sbis| - delta and 4 |sbis| - delta is refused
    (lambda x: (x - 0.875) ** 3 - 0.75 * (x - 0.875), 4.0, -1.875, 0.0009765625, 2.2737367544323206e-13),
]
TOLERANCES = [(1e-12, 1e-15), (2e-12, 8.9e-16), (1e-3, 1e-10), (1e-9, 1e-6)]


def walk(f: Callable[[float], float], a: float, b: float, xtol: float, rtol: float,
         maxiter: int = 100) -> tuple[bool, float, list[float], np.ndarray]:
    """Drive the kernel: whether it converged, its root, the points it evaluated, the state."""
    state = np.empty(8)
    brent.start(a, b, f(a), f(b), state)  # type: ignore[attr-defined]
    points = [a, b]
    done, x = False, math.nan
    for _ in range(maxiter):
        done, x = brent.advance(state, xtol, rtol)  # type: ignore[attr-defined]
        if done:
            break
        points.append(x)
        state[4] = f(x)
    return done, x, points, state


def scipy_walk(f: Callable[[float], float], a: float, b: float, xtol: float, rtol: float
               ) -> tuple[float, list[float]]:
    """scipy's root (NaN when it gives up after 100 iterations) and the points it evaluated."""
    seen: list[float] = []

    def g(x: float) -> float:
        seen.append(x)
        return f(x)

    try:
        root, info = scipy_brentq(g, a, b, xtol=xtol, rtol=rtol, full_output=True)
    except RuntimeError:  # the flat quintic at the tightest tolerance
        return math.nan, seen
    assert info.function_calls == len(seen)
    return root, seen


def test_the_iterates_and_the_root_are_scipys() -> None:
    def f(x: float) -> float:
        return math.cos(x) - x

    root, seen = scipy_walk(f, 0.0, 1.0, 1e-12, 1e-15)
    done, x, points, _ = walk(f, 0.0, 1.0, 1e-12, 1e-15)
    assert done
    assert x == root
    assert points == seen


@pytest.mark.parametrize(("xtol", "rtol"), TOLERANCES)
@pytest.mark.parametrize("case", sorted(CASES))
def test_every_iterate_is_scipys(case: str, xtol: float, rtol: float) -> None:
    f, a, b = CASES[case]
    root, seen = scipy_walk(f, a, b, xtol, rtol)
    done, x, points, _ = walk(f, a, b, xtol, rtol)
    assert points == seen  # bit for bit, point by point
    assert done == (not math.isnan(root))
    if done:
        assert x == root


@pytest.mark.parametrize("edge", range(len(EDGE_CASES)))
def test_every_iterate_is_scipys_where_a_step_bound_is_met_by_a_hair(edge: int) -> None:
    f, a, b, xtol, rtol = EDGE_CASES[edge]
    root, seen = scipy_walk(f, a, b, xtol, rtol)
    done, x, points, _ = walk(f, a, b, xtol, rtol)
    assert done
    assert (points, x) == (seen, root)


def _one_step(state: list[float], xtol: float, rtol: float = 0.0) -> tuple[bool, float]:
    out = brent.advance(np.array(state, dtype=float), xtol, rtol)  # type: ignore[attr-defined]
    return bool(out[0]), float(out[1])


def test_the_step_rules_of_brentq_c_are_strict_at_their_bounds() -> None:
    # States (xpre, xcur, xblk, fpre, fcur, fblk, spre, scur) built so that one quantity meets
    # its bound exactly; the expected next point follows brentq.c's strict comparisons by hand.
    # previous step |spre| == delta (0.125): `fabs(spre) > delta` fails, so bisection:
    # xcur + sbis = 0.5 + (-1 - 0.5) / 2 (interpolation would step by delta to 0.375)
    assert _one_step([1.0, 0.5, -1.0, 2.0, 0.01, -4.0, 0.125, -0.5], 0.25) == (False, -0.25)
    # secant step stry = 0.5 with 2 |stry| == min(|spre|, 3 |sbis| - delta) = 1: refused,
    # bisection to 1 - 0.5 (the secant would go to 1.5)
    assert _one_step([0.0, 1.0, 0.0, 3.0, 1.0, -5.0, 1.0, 0.0], 2.0**-10) == (False, 0.5)
    # accepted secant step |stry| = 0.25 == delta: not longer than delta, so the step is
    # delta towards the bracket (sbis < 0): 1 - 0.25 (stry itself would go to 1.25)
    assert _one_step([0.0, 1.0, 0.0, 5.0, 1.0, -5.0, 2.0, 0.0], 0.5) == (False, 0.75)


def test_every_case_but_one_converges() -> None:
    # guard: the comparison above is of converged walks but for the flat quintic's tightest one
    failed = [(c, t) for c in CASES for t in TOLERANCES if math.isnan(scipy_walk(*CASES[c], *t)[0])]
    assert failed == [("flat", TOLERANCES[0])]


def test_start_is_the_documented_state() -> None:
    state = np.full(8, np.nan)
    brent.start(-1.5, 2.5, -3.0, 4.0, state)  # type: ignore[attr-defined]
    assert dict(zip(brent.STATE, state.tolist(), strict=True)) == {
        "xpre": -1.5, "xcur": 2.5, "xblk": 0.0, "fpre": -3.0, "fcur": 4.0, "fblk": 0.0, "spre": 0.0, "scur": 0.0}


def test_a_zero_value_is_the_root_at_once() -> None:
    # f(x) = 0 at the point just evaluated: advance stops there
    state = np.empty(8)
    brent.start(0.0, 4.0, -1.0, 7.0, state)  # type: ignore[attr-defined]
    done, x = brent.advance(state, 1e-12, 1e-15)  # type: ignore[attr-defined]
    assert not done
    state[4] = 0.0
    assert brent.advance(state, 1e-12, 1e-15) == (True, x)  # type: ignore[attr-defined]


def test_a_bracket_within_the_tolerance_is_done() -> None:
    state = np.empty(8)
    brent.start(1.0, 1.0 + 1e-13, -1.0, 1.0, state)  # type: ignore[attr-defined]
    done, x = brent.advance(state, 1e-12, 1e-15)  # type: ignore[attr-defined]
    assert done
    assert x in (1.0, 1.0 + 1e-13)

