"""Exact Cartesian equations: factor structure, the paper's Eq 3 and Eq 4, numeric agreement."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from tdesign.algebra import X, Y, distance_estimate, implicit_polynomial
from tdesign.curves import trace_curves
from tdesign.design import Design
from tdesign.errors import InputError

x, y = X, Y


def _eq3(h: sp.Rational, l0: sp.Rational) -> sp.Expr:
    return y**4 - 4 * y**3 * h + (4 * h**2 - l0**2 + 2 * x**2) * y**2 - 4 * x**2 * y * h + x**4 - x**2 * l0**2


def _eq4(h: sp.Rational, b: sp.Rational, l0: sp.Rational) -> sp.Expr:
    """Eq 4 as printed, with MODEL.md's erratum for the h^3 term."""
    c = -(l0**2) + x**2 + y**2
    return (
        (-256 * l0**2 + 256 * y**2) * h**8
        - 256 * y * (-3 * l0**2 + x**2 + 3 * y**2) * h**7
        + (
            960 * y**4
            + (128 * b**2 - 1088 * l0**2 + 512 * x**2) * y**2
            - 128 * b**2 * l0**2
            + 64 * x**4
            + 64 * x**2 * l0**2
            + 128 * l0**4
        )
        * h**6
        - 64
        * (
            9 * y**4
            + (5 * b**2 - 12 * l0**2 + 10 * x**2) * y**2
            + (-5 * l0**2 + x**2) * b**2
            + x**4
            - 4 * x**2 * l0**2
            + 3 * l0**4
        )
        * y
        * h**5
        + (
            144 * y**6
            + (320 * b**2 - 240 * l0**2 + 304 * x**2) * y**4
            + (16 * b**4 + (-384 * l0**2 + 160 * x**2) * b**2 + 176 * x**4 - 224 * x**2 * l0**2 + 112 * l0**4) * y**2
            + 16 * (x - l0) * (x + l0) * (b**4 + (-4 * l0**2 - 2 * x**2) * b**2 + (l0**2 + x**2) ** 2)
        )
        * h**4
        - 32 * (b**2 + x**2 / 2 + 9 * y**2 / 2 - 5 * l0**2 / 2) * b**2 * y * (x**2 + y**2 - l0**2) * h**3
        + 8
        * b**2
        * c
        * (3 * y**4 + (3 * b**2 - 4 * l0**2 + 2 * x**2) * y**2 + (-(l0**2) + x**2) * b**2 - x**4 + l0**4)
        * h**2
        - 8 * b**4 * y * c**2 * h
        + b**4 * c**3
    )


def _assert_proportional(factor: sp.Poly, expected: sp.Expr) -> None:
    """Same monomials, one common ratio (exact rationals, so the tolerance is zero)."""
    ref = sp.Poly(sp.expand(expected), x, y)
    assert set(factor.monoms()) == set(ref.monoms())
    ratios = {c / ref.coeff_monomial(m) for m, c in factor.terms()}
    assert len(ratios) == 1


CONGRUENT = Design(name="congruent", b0=0.05, b1=0.05, h0=0.03, h1=0.03, l0=0.02)


def test_fig1a_parallel_is_one_irreducible_degree_10_factor(fig1a: Design) -> None:
    result = implicit_polynomial(fig1a, "parallel")
    assert [(f.degree, f.multiplicity) for f in result.factors] == [(10, 1)]
    assert not result.squared
    assert result.seconds < 10.0


@pytest.mark.parametrize("design_name", ["fig5", "congruent"])
def test_congruent_parallel_factors_are_eq3_and_eq4(design_name: str, fig5: Design) -> None:
    design = fig5 if design_name == "fig5" else CONGRUENT
    result = implicit_polynomial(design, "parallel")
    assert [(f.degree, f.multiplicity) for f in result.factors] == [(4, 1), (6, 1)]
    h, b, l0 = (sp.Rational(str(v)) for v in (design.h0, design.b0, design.l0))
    _assert_proportional(result.factors[0].poly, _eq3(h, l0))
    _assert_proportional(result.factors[1].poly, _eq4(h, b, l0))


def test_factor_expressions_parse_back_in_x_and_y(fig5: Design) -> None:
    for f in implicit_polynomial(fig5, "parallel").factors:
        parsed = sp.Poly(sp.sympify(f.expr, locals={"x": x, "y": y}), x, y)
        assert parsed == f.poly


@pytest.mark.parametrize(
    ("curve", "squared", "digits", "stride"),
    [
        ("parallel", False, None, 1),
        ("t_central_max", False, None, 1),
        ("t_left_min", False, None, 1),
        # Degree 26: float64 cancels catastrophically, so evaluate at 60 digits (subsampled).
        ("t_right_max", True, 60, 40),
    ],
)
def test_numeric_cartesian_curve_points_satisfy_the_polynomial(
    fig1a: Design, curve: str, squared: bool, digits: int | None, stride: int
) -> None:
    result = implicit_polynomial(fig1a, curve)
    assert result.squared is squared
    curves = trace_curves(fig1a, 360, kinds=(curve,))
    xs = np.concatenate([p.x for p in curves.polylines])[::stride]
    ys = np.concatenate([p.y for p in curves.polylines])[::stride]
    # Distance |p| / |grad p| [m]: the traced points are within 1e-9 m of the exact curve
    # (the workspace is ~0.1 m across); a 0.3 mm shift puts most of them >1e-5 m off it.
    on = distance_estimate(result.product, xs, ys, digits=digits)
    np.testing.assert_array_less(on, 1e-9)
    off = distance_estimate(result.product, xs + 3e-4, ys, digits=digits)
    assert np.median(off) > 1e-5


def test_lateral_tmin_zero_needs_no_squaring(fig1a: Design) -> None:
    result = implicit_polynomial(fig1a, "t_left_min")
    assert not result.squared
    assert result.notes == ()
    assert [f.degree for f in result.factors] == [10]


def test_unknown_curve_is_refused(fig1a: Design) -> None:
    with pytest.raises(InputError, match="unknown curve"):
        implicit_polynomial(fig1a, "nonsense")
