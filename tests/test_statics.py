"""Geometry and statics: balance, Eq 2 sign, inverse map, singular pose."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tdesign.design import BUILTIN_DESIGNS, Design
from tdesign.geometry import attachment_points, forward, inverse, wrap_angle
from tdesign.statics import det_w, eq2, gravity_wrench, hadamard_ratio, tensions, wrench_matrix

angles = st.floats(-np.pi, np.pi, allow_nan=False)
designs = st.builds(
    Design,
    b0=st.floats(0.02, 0.12), b1=st.floats(0.02, 0.12), h0=st.floats(0.01, 0.1),
    h1=st.floats(0.01, 0.1), l0=st.floats(0.005, 0.05),
)


def test_eq1_and_body_frame(fig1a: Design) -> None:
    theta, phi = 0.3, -1.1
    p = forward(fig1a, theta, phi)
    expected = [fig1a.l0 * np.cos(phi) - fig1a.h1 * np.sin(theta),
                fig1a.h0 + fig1a.l0 * np.sin(phi) + fig1a.h1 * np.cos(theta)]
    np.testing.assert_allclose(p, expected, rtol=0, atol=1e-15)
    pts = attachment_points(fig1a, theta, phi)
    np.testing.assert_allclose(np.linalg.norm(pts[0] - p), fig1a.h1, rtol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(pts[2] - pts[1]), fig1a.b1, rtol=1e-14)
    np.testing.assert_allclose((pts[1] + pts[2]) / 2, p, rtol=0, atol=1e-15)


def test_batch_shapes(fig5: Design) -> None:
    th = np.zeros((4, 5))
    ph = np.zeros((4, 5))
    assert wrench_matrix(fig5, th, ph).shape == (4, 5, 3, 3)
    assert tensions(fig5, th, ph).shape == (4, 5, 3)
    assert det_w(fig5, th, ph).shape == (4, 5)
    assert attachment_points(fig5, th[0], 0.1).shape == (5, 3, 2)


@given(designs, angles, angles)
def test_tensions_balance_the_wrench(design: Design, theta: float, phi: float) -> None:
    if hadamard_ratio(design, theta, phi) < 1e-6:
        return
    w = wrench_matrix(design, theta, phi)
    t = tensions(design, theta, phi)
    residual = w @ t + gravity_wrench(design)
    assert np.max(np.abs(residual)) <= 1e-9 * max(1.0, float(np.max(np.abs(t))))


@given(angles, angles)
def test_det_w_has_the_sign_of_eq2_as_printed(theta: float, phi: float) -> None:
    for design in BUILTIN_DESIGNS.values():
        d, e = float(det_w(design, theta, phi)), float(eq2(design, theta, phi))
        if abs(e) > 1e-12 and abs(d) > 1e-12:
            assert np.sign(d) == np.sign(e)


def test_det_w_sign_of_eq2_on_a_dense_grid(fig1a: Design) -> None:
    th, ph = np.meshgrid(np.linspace(-np.pi, np.pi, 301), np.linspace(-np.pi, np.pi, 301))
    d, e = det_w(fig1a, th, ph), eq2(fig1a, th, ph)
    away = (np.abs(d) > 1e-9) & (np.abs(e) > 1e-12)
    assert np.all(np.sign(d[away]) == np.sign(e[away]))


@given(designs, angles, angles)
def test_inverse_map_inverts_eq1_on_both_branches(design: Design, theta: float, phi: float) -> None:
    x, y = forward(design, theta, phi)
    th_b, ph_b, valid = inverse(design, x, y)
    assert valid.all()
    for k in range(2):
        np.testing.assert_allclose(forward(design, th_b[k], ph_b[k]), [x, y], rtol=0, atol=1e-12)
    err = np.hypot(wrap_angle(th_b - theta), wrap_angle(ph_b - phi)).min()
    # The original pose is one of the two branches (except where both coincide, the serial circle).
    assert err < 1e-6 or abs(abs(wrap_angle(phi - theta)) - np.pi / 2) < 1e-3


def test_inverse_map_outside_annulus_is_invalid(fig1a: Design) -> None:
    th_b, ph_b, valid = inverse(fig1a, [0.0, 0.0], [fig1a.h0 + 0.06, fig1a.h0 + 0.001])
    assert not valid.any()
    assert np.isnan(th_b).all()
    assert np.isnan(ph_b).all()


def test_singular_pose_of_congruent_design(fig5: Design) -> None:
    # theta = 0, phi = -pi/2: all cables vertical, det W = 0 (MODEL.md).
    assert abs(float(det_w(fig5, 0.0, -np.pi / 2))) < 1e-15
    w = wrench_matrix(fig5, 0.0, -np.pi / 2)
    for t_central in (10.0, 60.0, 150.0):
        t_side = (t_central - fig5.weight) / 2
        residual = w @ np.array([t_central, t_side, t_side]) + gravity_wrench(fig5)
        np.testing.assert_allclose(residual, 0.0, rtol=0, atol=1e-12)


def test_wrap_angle_lands_in_half_open_interval() -> None:
    out = wrap_angle([np.pi, -np.pi, 3 * np.pi, 0.5])
    np.testing.assert_allclose(out, [-np.pi, -np.pi, -np.pi, 0.5], rtol=0, atol=1e-12)
    assert np.all((out >= -np.pi) & (out < np.pi))


@pytest.mark.parametrize("name", ["fig1a", "fig5"])
def test_eq2_vanishes_with_det_w(name: str) -> None:
    design = BUILTIN_DESIGNS[name]
    # Bisect det W along a phi line and check Eq 2 is zero there too.
    from scipy.optimize import brentq

    theta = 0.4
    phis = np.linspace(-np.pi, np.pi, 721)
    d = det_w(design, theta, phis)
    k = int(np.nonzero(np.sign(d[:-1]) != np.sign(d[1:]))[0][0])
    root = brentq(lambda p: float(det_w(design, theta, p)), phis[k], phis[k + 1], xtol=1e-14)
    assert abs(float(eq2(design, theta, root))) < 1e-12


def test_tensions_at_an_exact_singularity_are_infinite_without_a_warning() -> None:
    """At a pose where det W is exactly 0.0 in floating point (a dyadic design at theta = pi/2,
    phi = 3 pi/4) with non-zero numerators, the tensions are infinite, as documented, and the
    division does not warn (pytest turns a warning into an error)."""
    from tdesign.statics import cramer_numerators

    d = Design(name="dyadic", b0=0.25, b1=0.25, h0=0.25, h1=0.25, l0=0.25, mass=0.1, t_min=0.0, t_max=100.0)
    num, det = cramer_numerators(d, np.pi / 2, 3 * np.pi / 4)
    assert det == 0.0
    assert np.all(num != 0.0)
    assert np.isinf(tensions(d, np.pi / 2, 3 * np.pi / 4)).all()
    # and where the numerators vanish too (0 / 0), NaN without a warning
    d = Design(name="dyadic2", b0=2.0, b1=1.0, h0=1.0, h1=0.5, l0=1.0, mass=0.1, t_min=0.0, t_max=100.0)
    num, det = cramer_numerators(d, np.pi, np.pi / 2)
    assert det == 0.0
    assert np.all(num == 0.0)
    assert np.isnan(tensions(d, np.pi, np.pi / 2)).all()
