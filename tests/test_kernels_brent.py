"""One Brent iteration (tdesign.kernels.brent) walks scipy's iterates."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq as scipy_brentq

from tdesign.kernels import brent


def test_the_iterates_and_the_root_are_scipys() -> None:
    seen: list[float] = []

    def f(x: float) -> float:
        seen.append(x)
        return math.cos(x) - x

    root, info = scipy_brentq(f, 0.0, 1.0, xtol=1e-12, rtol=1e-15, full_output=True)
    state = np.empty(8)
    brent.start(0.0, 1.0, f(0.0), f(1.0), state)  # type: ignore[attr-defined]
    scipy_points, seen[:] = list(seen[:-2]), []
    points = [0.0, 1.0]
    for _ in range(100):
        done, x = brent.advance(state, 1e-12, 1e-15)  # type: ignore[attr-defined]
        if done:
            break
        points.append(x)
        state[4] = f(x)
    assert done
    assert x == root
    assert points == scipy_points
    assert len(points) == info.function_calls
