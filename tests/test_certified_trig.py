"""Proven trigonometry and proven polygon areas, checked against python-flint's arb balls
and exact rational arithmetic."""

from __future__ import annotations

import math
from fractions import Fraction

import flint
import numpy as np
import pytest

from tdesign.certified import trig
from tdesign.certified.polygon import (
    box_polygons,
    clip,
    complement_area_lower,
    proven_area_lower,
    region_area_lower,
)
from tdesign.certified.trig import PI_HI, PI_LO, cos_sin_pi, cos_sin_pi_box, times_pi

flint.ctx.prec = 2400  # cos of a 1e-300 angle differs from 1 by 1e-600


def _arb(x: float) -> flint.arb:
    return flint.arb(float(x))  # exact: a float is a dyadic rational


def _holds(lo: float, hi: float, exact: flint.arb) -> bool:
    """Whether ``lo <= exact <= hi`` is certain."""
    return bool(_arb(lo) <= exact) and bool(exact <= _arb(hi))


def _adversarial_points() -> np.ndarray:
    ulp = np.spacing
    base = np.array([0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.5, 1e6 + 0.5])
    near = [base, -base]
    for b in base:
        for k in (1, 2, 3, 50):
            near.append(np.array([b + k * ulp(max(b, 1e-300)), b - k * ulp(max(b, 1e-300))]))
    tiny = np.array([5e-324, 1e-300, 1e-20, -1e-20, 2.0**-60])
    return np.concatenate([*near, tiny])


def test_pi_lies_strictly_between_its_two_adjacent_floats() -> None:
    pi = flint.arb.pi()
    assert bool(_arb(PI_LO) < pi)
    assert bool(pi < _arb(PI_HI))
    assert math.nextafter(PI_LO, math.inf) == PI_HI


def test_times_pi_encloses_pi_times_floats_of_any_sign() -> None:
    rng = np.random.default_rng(0)
    f = np.concatenate([rng.uniform(-3, 3, 300), _adversarial_points()])
    enc = times_pi(f)
    for i, x in enumerate(f):
        assert _holds(enc.lo[i], enc.hi[i], _arb(x) * flint.arb.pi()), x


def test_cos_and_sin_enclose_arb_at_random_and_adversarial_angles() -> None:
    rng = np.random.default_rng(1)
    f = np.concatenate([rng.uniform(-1.5, 1.5, 1500), _adversarial_points(),
                        0.5 * rng.integers(-4, 5, 200) + rng.normal(0, 1e-14, 200)])
    c, s = cos_sin_pi(f)
    for i, x in enumerate(f):
        a = _arb(x)
        assert _holds(c.lo[i], c.hi[i], a.cos_pi()), ("cos", x)
        assert _holds(s.lo[i], s.hi[i], a.sin_pi()), ("sin", x)
    # and they are tight: a few ulps of 1, never the trivial [-1, 1]
    assert np.max(c.hi - c.lo) < 4e-15
    assert np.max(s.hi - s.lo) < 4e-15


def test_cos_and_sin_of_exact_quarter_turns_hold_the_exact_values() -> None:
    c, s = cos_sin_pi(np.array([0.0, 0.5, 1.0, -1.0, -0.5, 2.0]))
    exact_c = [1, 0, -1, -1, 0, 1]
    exact_s = [0, 1, 0, 0, -1, 0]
    for i in range(6):
        assert c.lo[i] <= exact_c[i] <= c.hi[i]
        assert s.lo[i] <= exact_s[i] <= s.hi[i]


def _box_cases() -> list[tuple[float, float]]:
    rng = np.random.default_rng(2)
    cases = []
    for _ in range(300):
        lo = rng.uniform(-1.2, 1.2)
        cases.append((lo, lo + 10.0 ** rng.uniform(-12, 0.3)))
    e = 2.0**-40
    for m in (-1.0, -0.5, 0.0, 0.5, 1.0):  # extrema at the ends, just inside, just outside, seams
        cases += [(m - e, m + e), (m, m + e), (m - e, m), (m + e, m + 2 * e), (m - 2 * e, m - e)]
    cases += [(-1.0, 1.0), (-1.0, -1.0 + 2.0**-10), (1.0 - 2.0**-10, 1.0)]
    return cases


def test_box_ranges_hold_every_value_and_the_extrema_inside() -> None:
    cases = _box_cases()
    lo = np.array([a for a, _ in cases])
    hi = np.array([b for _, b in cases])
    c, s = cos_sin_pi_box(lo, hi)
    rng = np.random.default_rng(3)
    for i, (a, b) in enumerate(cases):
        points = [a, b, *(a + (b - a) * rng.uniform(size=6))]
        # the extrema of cos (integers) and sin (half-integers) inside the box
        points += [k / 2 for k in range(math.ceil(2 * a), math.floor(2 * b) + 1)]
        for x in points:
            assert _holds(c.lo[i], c.hi[i], _arb(x).cos_pi()), ("cos", a, b, x)
            assert _holds(s.lo[i], s.hi[i], _arb(x).sin_pi()), ("sin", a, b, x)
        # tight: no wider than the true range plus a few ulps (the range from fine samples)
        xs = np.linspace(a, b, 2001)
        assert c.hi[i] - c.lo[i] <= np.ptp(np.cos(np.pi * xs)) + 1e-3 * (b - a) + 1e-14


def test_taylor_partial_sums_keep_the_sign_of_their_coefficient_on_the_widest_argument() -> None:
    # _horner's product rule relies on it; checked in exact rationals over s in [0, 0.64]
    for coeffs in (trig._COS, trig._SIN):
        exact = [Fraction(lo) + (Fraction(hi) - Fraction(lo)) / 2 for lo, hi in coeffs]
        lo_q, hi_q = exact[-1], exact[-1]
        for c in reversed(exact[:-1]):
            products = [s * q for s in (Fraction(0), Fraction(16, 25)) for q in (lo_q, hi_q)]
            lo_q, hi_q = c + min(products), c + max(products)
            assert (lo_q > 0) == (c > 0)
            assert (hi_q > 0) == (c > 0)
            assert lo_q * hi_q > 0


def test_the_lagrange_remainders_bound_the_truncated_series() -> None:
    rng = np.random.default_rng(4)
    for r in np.concatenate([rng.uniform(-0.8, 0.8, 50), [0.8, -0.8, math.pi / 4]]):
        x = _arb(r)
        cos_poly = sum(((-1) ** j) * x ** (2 * j) / math.factorial(2 * j) for j in range(trig._TERMS))
        sin_poly = sum(((-1) ** j) * x ** (2 * j + 1) / math.factorial(2 * j + 1) for j in range(trig._TERMS))
        assert bool(abs(x.cos() - cos_poly) <= _arb(trig._REM_COS))
        assert bool(abs(x.sin() - sin_poly) <= _arb(trig._REM_SIN))
    assert trig._REM_COS < 3e-18
    assert trig._REM_SIN < 3e-18


# --- proven polygon areas against exact rational clipping ---------------------------------

def _exact_area(lines: list[tuple[float, float, float]], half: float) -> Fraction:
    """Area of [-half, half]^2 where every a u + b v + k >= 0, in exact rationals."""
    h = Fraction(half)
    poly = [(-h, -h), (h, -h), (h, h), (-h, h)]
    for a, b, k in lines:
        fa, fb, fk = Fraction(a), Fraction(b), Fraction(k)
        out = []
        for i, p in enumerate(poly):
            q = poly[(i + 1) % len(poly)]
            sp, sq = fa * p[0] + fb * p[1] + fk, fa * q[0] + fb * q[1] + fk
            if sp >= 0:
                out.append(p)
            if (sp >= 0) != (sq >= 0):
                t = sp / (sp - sq)
                out.append((p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])))
        poly = out
        if not poly:
            return Fraction(0)
    area = sum(poly[i][0] * poly[(i + 1) % len(poly)][1] - poly[(i + 1) % len(poly)][0] * poly[i][1]
               for i in range(len(poly)))
    return abs(area) / 2


def _line_cases(n: int, half: float) -> list[list[tuple[float, float, float]]]:
    rng = np.random.default_rng(5)
    cases = []
    for _ in range(n):
        m = int(rng.integers(1, 7))
        cases.append([(float(rng.normal()), float(rng.normal()), float(rng.normal() * 0.6 * half))
                      for _ in range(m)])
    # adversarial: through corners, parallel to the sides, twice the same line, nearly parallel pairs
    cases += [[(1.0, 1.0, 0.0)], [(1.0, 0.0, half)], [(1.0, 0.0, -half)], [(0.0, 1.0, 0.3 * half)],
              [(1.0, -1.0, 0.0), (1.0, -1.0, 0.0)], [(1.0, 1e-9, 0.1 * half), (-1.0, 1e-9, 0.1 * half)],
              [(1.0, 2.0, 3 * half)], [(1.0, 0.0, -2 * half)], [(1.0, 0.5, 5 * half)]]
    return cases


@pytest.mark.parametrize("half", [1.0, 3.0e-4])
def test_proven_region_and_complement_areas_bracket_the_exact_area(half: float) -> None:
    cases = _line_cases(120, half)
    width = max(len(c) for c in cases)
    lines = []
    for j in range(width):  # pad with lines that keep everything
        lines.append((np.array([c[j][0] if j < len(c) else 0.0 for c in cases]),
                      np.array([c[j][1] if j < len(c) else 0.0 for c in cases]),
                      np.array([c[j][2] if j < len(c) else 1.0 for c in cases])))
    lower, sides = region_area_lower(lines, half, half * (1 + 2.0**-40))
    complement = complement_area_lower(lines, half)
    box = Fraction(2 * half) ** 2
    rejected = 0
    for i, case in enumerate(cases):
        exact = _exact_area(case, half)
        assert Fraction(lower[i]) <= exact, i
        assert box - Fraction(complement[i]) >= exact, i
        rejected += int(exact > box / 1000 and lower[i] == 0.0)
        # tight where accepted: the bounds lose no more than a 1e-9 share of the box
        assert float(exact) - lower[i] <= 1e-9 * float(box) or lower[i] == 0.0
        assert float(box - Fraction(complement[i]) - exact) <= 1e-9 * float(box) or complement[i] == 0.0
    assert rejected <= 2  # a rejected candidate only costs area, but it must stay rare
    # a side is claimed only where a point of it (on the slightly larger box) meets every line
    big = half * (1 + 2.0**-40)
    t = np.linspace(-half, half, 2001)
    for i, case in enumerate(cases):
        for bit, (su, sv) in zip((1, 2, 4, 8), ((-1, None), (1, None), (None, -1), (None, 1)), strict=True):
            if not sides[i] & bit:
                continue
            pu = np.full_like(t, su * big) if su is not None else t
            pv = np.full_like(t, sv * big) if sv is not None else t
            ok = np.ones_like(t, dtype=bool)
            for a, b, k in case:
                ok &= a * pu + b * pv + k >= -1e-12 * half
            assert ok.any(), (i, bit)
    full = [i for i, case in enumerate(cases) if _exact_area(case, 1.5 * half) == Fraction(3 * half) ** 2]
    assert full
    assert all(sides[i] == 15 for i in full)  # a region that is the whole box reaches every side


def test_a_candidate_outside_the_region_or_not_convex_is_rejected() -> None:
    half = np.array([1.0, 1.0])
    u, v, count = box_polygons(half, half, 6)
    keep_all = [(np.zeros(2), np.zeros(2), np.ones(2))]
    whole = proven_area_lower(u, v, count, keep_all, half)
    assert np.all((whole <= 4.0) & (whole > 4.0 - 1e-14))
    # the whole box is not inside the half-plane u >= 0
    assert np.all(proven_area_lower(u, v, count, [(np.ones(2), np.zeros(2), np.zeros(2))], half) == 0.0)
    # a clipped candidate passes, the same vertices in clockwise order do not
    cu, cv, cc = clip(u, v, count, np.ones(2), np.zeros(2), np.zeros(2))
    assert np.allclose(proven_area_lower(cu, cv, cc, keep_all, half), 2.0)
    rev_u = np.concatenate([cu[:, 3::-1], cu[:, 4:]], axis=1)
    rev_v = np.concatenate([cv[:, 3::-1], cv[:, 4:]], axis=1)
    assert np.all(proven_area_lower(rev_u, rev_v, cc, keep_all, half) == 0.0)
