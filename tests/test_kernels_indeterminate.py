"""The Gauss-Newton of tdesign/kernels/indeterminate.py: its convergence and its stops.

Small enough to run uncompiled (``make mutation`` mutates the kernel with
``NUMBA_DISABLE_JIT=1`` against this file, tests/test_kernels_plain.py and the residual
checks of tests/test_regions.py).
"""

from __future__ import annotations

import numpy as np
import pytest

from tdesign.design import BUILTIN_DESIGNS
from tdesign.kernels import design_params
from tdesign.kernels.indeterminate import gauss_newton

Q_STAR = (0.0, -np.pi / 2)


def test_newton_converges_quadratically_to_q_star() -> None:
    """From 0.05 rad away, three iterations reach Q* to rounding (residuals 2.5e-5, 2.6e-12,
    then below 1e-16): the Jacobian is the residual's, so the convergence is quadratic."""
    p = design_params(BUILTIN_DESIGNS["fig1a"])
    z, r = np.empty((1, 2)), np.empty((1, 4))
    gauss_newton(p, np.array([[0.05, -1.5]]), 3, z, r)
    assert np.abs(r).max() < 1e-15
    np.testing.assert_allclose(z[0], Q_STAR, rtol=0.0, atol=1e-14)
    gauss_newton(p, np.array([[0.05, -1.5]]), 2, z, r)
    assert 1e-14 < np.abs(r).max() < 1e-10  # one iteration fewer: not yet (so the count is used)


def test_a_start_that_cannot_move_stops_and_the_next_start_goes_on() -> None:
    fig1a = design_params(BUILTIN_DESIGNS["fig1a"])
    # a NaN start: its Jacobian is not finite, so it stops at once; the start after it converges
    z, r = np.full((2, 2), 7.0), np.full((2, 4), 7.0)
    gauss_newton(fig1a, np.array([[np.nan, np.nan], [0.05, -1.5]]), 40, z, r)
    assert np.isnan(z[0]).all()
    assert np.isnan(r[0]).all()
    np.testing.assert_allclose(z[1], Q_STAR, rtol=0.0, atol=1e-12)


def test_a_long_step_is_scaled_to_0_2_rad_along_the_gauss_newton_direction() -> None:
    from tdesign.kernels.indeterminate import z_residual

    p = design_params(BUILTIN_DESIGNS["fig1a"])
    for start in ((0.9, 0.4), (-2.0, 1.0), (2.5, -2.8)):
        r, hi, lo = np.empty(4), np.empty(4), np.empty(4)
        z_residual(p, *start, r)
        jac = np.empty((4, 2))
        for c, (dt, df) in enumerate(((1e-7, 0.0), (0.0, 1e-7))):
            z_residual(p, start[0] + dt, start[1] + df, hi)
            z_residual(p, start[0] - dt, start[1] - df, lo)
            jac[:, c] = (hi - lo) / 2e-7
        d = np.linalg.lstsq(jac, r, rcond=None)[0]  # the uncapped step
        assert np.abs(d).max() > 0.2, start
        z, res = np.empty((1, 2)), np.empty((1, 4))
        gauss_newton(p, np.array([start]), 1, z, res)
        step = np.array(start) - z[0]
        np.testing.assert_allclose(step, d * (0.2 / np.abs(d).max()), rtol=1e-6, atol=1e-12)
        assert np.abs(step).max() == pytest.approx(0.2, rel=1e-12)
