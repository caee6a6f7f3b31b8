"""tdesign.roots.brentq returns scipy's brentq roots exactly."""

from __future__ import annotations

import math

import pytest
from scipy.optimize import brentq as scipy_brentq

from tdesign.roots import brentq

CASES = [
    (lambda x: x * x - 2.0, 0.0, 2.0),
    (lambda x: math.cos(x) - x, 0.0, 1.0),
    (lambda x: (x - 1.0) ** 3, -3.0, 4.0),
    (lambda x: math.exp(x) - 1e3, 0.0, 20.0),
    (lambda x: 1.0 if x < 0.3 else -1.0, 0.0, 1.0),  # a jump: bisection to the edge
    (lambda x: math.tanh(50 * (x - 0.7)), -5.0, 5.0),
]


@pytest.mark.parametrize(("f", "a", "b"), CASES)
@pytest.mark.parametrize(("xtol", "rtol"), [(2e-12, 8.9e-16), (1e-12, 1e-15), (1e-4, 1e-6)])
def test_same_root_as_scipy(f, a, b, xtol: float, rtol: float) -> None:  # type: ignore[no-untyped-def]
    def outcome(solver):  # type: ignore[no-untyped-def]
        try:
            return solver(f, a, b, xtol=xtol, rtol=rtol)
        except RuntimeError:  # both give up on the flat triple root at the tightest tolerances
            return "no convergence"

    assert outcome(brentq) == outcome(scipy_brentq)


def test_endpoint_root_and_errors() -> None:
    assert brentq(lambda x: x, 0.0, 1.0) == 0.0
    with pytest.raises(ValueError, match="different signs"):
        brentq(lambda x: x * x + 1.0, -1.0, 1.0)
    with pytest.raises(ValueError, match="NaN"):
        brentq(lambda x: math.nan if x > 0.5 else -1.0, 0.0, 1.0)
    with pytest.raises(RuntimeError, match="converge"):
        brentq(lambda x: x**3 - 0.1, 0.0, 1.0, xtol=1e-300, rtol=1e-15, maxiter=2)
