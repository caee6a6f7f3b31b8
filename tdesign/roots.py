"""Brent's root finder in plain Python (the algorithm of :func:`scipy.optimize.brentq`).

A one-shot command that needs a few scalar roots should not import ``scipy.optimize``
(0.1 s to 1 s of start-up). :func:`brentq` follows scipy's C implementation step by step
(:func:`tdesign.kernels.brent.advance`, compiled, which the modulation's kernels share), so
it returns the same root for the same function (tested).
"""

from __future__ import annotations

import math
from collections.abc import Callable

__all__ = ["brentq"]

_EPS = 2.220446049250313e-16


def brentq(
    f: Callable[[float], float],
    a: float,
    b: float,
    xtol: float = 2e-12,
    rtol: float = 4 * _EPS,
    maxiter: int = 100,
) -> float:
    """A root of ``f`` in ``[a, b]``, where ``f(a)`` and ``f(b)`` differ in sign.

    Parameters
    ----------
    f : callable
        Scalar function; NaN is an error.
    a, b : float
        Bracket.
    xtol, rtol : float
        The root is within ``xtol + rtol |x|`` of a sign change.
    maxiter : int

    Raises
    ------
    ValueError
        Bad tolerances, no sign change or a NaN value.
    RuntimeError
        No convergence in ``maxiter`` iterations.
    """
    if not xtol > 0:
        raise ValueError(f"xtol too small ({xtol:g} <= 0)")
    if rtol < 4 * _EPS:
        raise ValueError(f"rtol too small ({rtol:g} < {4 * _EPS:g})")

    def call(x: float) -> float:
        value = float(f(x))
        if math.isnan(value):
            raise ValueError(f"The function value at x={x:f} is NaN; solver cannot continue.")
        return value

    import numpy as np

    from tdesign.kernels.brent import advance

    xpre, xcur = float(a), float(b)
    fpre, fcur = call(xpre), call(xcur)
    if fpre == 0:
        return xpre
    if fcur == 0:
        return xcur
    if math.copysign(1.0, fpre) == math.copysign(1.0, fcur):
        raise ValueError("f(a) and f(b) must have different signs")
    state = np.array([xpre, xcur, 0.0, fpre, fcur, 0.0, 0.0, 0.0])
    for _ in range(maxiter):
        done, x = advance(state, xtol, rtol)
        if done:
            return float(x)
        state[4] = call(float(x))
    raise RuntimeError(f"brentq failed to converge after {maxiter} iterations")
