"""Proven enclosures of ``cos`` and ``sin``, with angles given in units of pi.

Every angle of the certification is a float multiple of pi: ``angle = pi f`` with ``f`` a
float (box edges on the torus ``[-pi, pi)`` are ``f = -1 + 2 j / n`` with ``n`` a power of
two, so they and their midpoints are exact floats). Working in ``f`` keeps the real angle
exact; only ``pi`` itself needs an enclosure, and the seam ``f = +-1`` is exact.

Method
------
``pi`` lies in ``[PI_LO, PI_HI]``: ``PI_LO`` is numpy's ``pi`` (the float below pi) and
``PI_HI`` the next float (both facts are checked against an independent multi-precision
value by the tests). For a float ``f`` let ``k = round(2 f)`` and ``rho = f - k / 2``; the
subtraction is exact (Sterbenz: ``k / 2`` is within a factor 2 of ``f`` when ``k != 0``),
``|rho| <= 1/4`` and ``f = rho + k / 2``, so with ``r = pi rho`` (``|r| <= pi / 4``)

    ``cos(pi f), sin(pi f)`` is ``(cos r, sin r)`` rotated by ``k`` quarter turns.

``r`` is enclosed as ``rho [PI_LO, PI_HI]``; ``cos r`` and ``sin r`` by their Taylor
polynomials to degree 16 and 17 in ``s = r^2`` (Horner in interval arithmetic with every
coefficient ``1 / j!`` enclosed by the two floats around it, every operation rounded
outwards), plus the Lagrange remainder ``|r|^18 / 18!`` and ``|r|^19 / 19!`` with
``|r| <= 0.8``, both below ``3e-18``. The C library's ``cos`` and ``sin`` are never used.

Rounding is outwards by one ulp after every operation (as in
:mod:`~tdesign.certified.interval`): the exact real result lies in every computed interval.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import numpy.typing as npt

from tdesign.certified.interval import Interval, _down, _up

__all__ = ["PI", "PI_HI", "PI_LO", "cos_sin_pi", "cos_sin_pi_box", "times_pi"]

FloatArray = npt.NDArray[np.float64]

#: Floats around pi: ``PI_LO < pi < PI_HI`` (adjacent floats).
PI_LO = math.pi
PI_HI = math.nextafter(math.pi, math.inf)
#: The enclosure of pi.
PI = Interval(PI_LO, PI_HI)

_BOUND_R = Fraction(4, 5)  # |r| <= pi/4 (1 + 2^-50) < 0.8
_TERMS = 9  # cos to s^8 (degree 16), sin to r s^8 (degree 17)


def _enclose(x: Fraction) -> tuple[float, float]:
    """Adjacent floats around a rational (``float()`` rounds to nearest)."""
    f = float(x)
    return math.nextafter(f, -math.inf), math.nextafter(f, math.inf)


def _coefficients(first: int) -> list[tuple[float, float]]:
    """Enclosures of ``(-1)^j / (2 j + first)!``, ``j = 0 .. _TERMS - 1``."""
    out = []
    for j in range(_TERMS):
        lo, hi = _enclose(Fraction((-1) ** j, math.factorial(2 * j + first)))
        out.append((lo, hi))
    return out


_COS = _coefficients(0)
_SIN = _coefficients(1)
#: Lagrange remainders of the truncated series for ``|r| <= 0.8``.
_REM_COS = _enclose(_BOUND_R ** (2 * _TERMS) / math.factorial(2 * _TERMS))[1]
_REM_SIN = _enclose(_BOUND_R ** (2 * _TERMS + 1) / math.factorial(2 * _TERMS + 1))[1]


def times_pi(lo: npt.ArrayLike | Interval, hi: npt.ArrayLike | Interval | None = None) -> Interval:
    """Enclosure of ``pi [lo, hi]`` (floats or intervals, any sign; ``hi`` defaults to ``lo``)."""
    a = lo.lo if isinstance(lo, Interval) else np.asarray(lo, dtype=float)
    top = lo if hi is None else hi
    b = top.hi if isinstance(top, Interval) else np.asarray(top, dtype=float)
    ends = (a * PI_LO, a * PI_HI, b * PI_LO, b * PI_HI)
    return Interval(_down(np.minimum(np.minimum(ends[0], ends[1]), np.minimum(ends[2], ends[3]))),
                    _up(np.maximum(np.maximum(ends[0], ends[1]), np.maximum(ends[2], ends[3]))))


def _horner(s: Interval, coeffs: list[tuple[float, float]]) -> Interval:
    """``sum_j c_j s^j`` for ``0 <= s <= 0.64`` with interval coefficients, outward rounded.

    The partial sums ``q_j = c_j + s q_(j+1)`` have the sign of ``c_j`` (the coefficients
    alternate and ``|c_(j+1) / c_j| <= 1/2``, so ``|s q_(j+1)| < |c_j|``; the tests check it
    on the widest ``s``). With ``s >= 0``, ``s q`` is then ``[s.lo q.lo, s.hi q.hi]`` for
    ``q >= 0`` and ``[s.hi q.lo, s.lo q.hi]`` for ``q <= 0``.
    """
    lo = np.full(s.lo.shape, coeffs[-1][0])
    hi = np.full(s.lo.shape, coeffs[-1][1])
    positive = coeffs[-1][0] > 0.0
    for c_lo, c_hi in reversed(coeffs[:-1]):
        if positive:
            p_lo, p_hi = s.lo * lo, s.hi * hi
        else:
            p_lo, p_hi = s.hi * lo, s.lo * hi
        lo = _down(_down(p_lo) + c_lo)
        hi = _up(_up(p_hi) + c_hi)
        positive = not positive
    return Interval(lo, hi)


def _cos_sin_reduced(rho: FloatArray) -> tuple[Interval, Interval]:
    """``cos`` and ``sin`` of ``pi rho`` for exact floats ``|rho| <= 1/4``."""
    r = times_pi(rho)
    rmax = np.maximum(np.abs(r.lo), np.abs(r.hi))
    if not bool((rmax < float(_BOUND_R)).all()):  # pragma: no cover - guaranteed by the reduction
        raise AssertionError("argument reduction left |r| >= 0.8")
    a, b = r.lo * r.lo, r.hi * r.hi
    s_lo = np.where((r.lo <= 0.0) & (r.hi >= 0.0), 0.0, np.maximum(_down(np.minimum(a, b)), 0.0))
    s = Interval(s_lo, _up(np.maximum(a, b)))
    cos_r = _horner(s, _COS)
    poly = _horner(s, _SIN)
    # sin r = r * poly: the four end products.
    p = (r.lo * poly.lo, r.lo * poly.hi, r.hi * poly.lo, r.hi * poly.hi)
    sin_r = Interval(_down(np.minimum(np.minimum(p[0], p[1]), np.minimum(p[2], p[3]))),
                     _up(np.maximum(np.maximum(p[0], p[1]), np.maximum(p[2], p[3]))))
    cos_r = Interval(np.maximum(_down(cos_r.lo - _REM_COS), -1.0), np.minimum(_up(cos_r.hi + _REM_COS), 1.0))
    sin_r = Interval(np.maximum(_down(sin_r.lo - _REM_SIN), -1.0), np.minimum(_up(sin_r.hi + _REM_SIN), 1.0))
    return cos_r, sin_r


def cos_sin_pi(f: npt.ArrayLike) -> tuple[Interval, Interval]:
    """Enclosures of ``cos(pi f)`` and ``sin(pi f)`` at float ``f`` (angle / pi).

    Parameters
    ----------
    f : array_like
        Angles in units of pi [-]; finite, ``|f| < 2^50``.

    Returns
    -------
    cos, sin : Interval
    """
    x = np.asarray(f, dtype=float)
    k = np.rint(2.0 * x)
    rho = x - 0.5 * k  # exact (module docstring)
    c, s = _cos_sin_reduced(rho)
    q = np.mod(k, 4.0)
    # cos(r + q pi/2), sin(r + q pi/2) for q = 0, 1, 2, 3
    cos_lo = np.select([q == 0, q == 1, q == 2], [c.lo, -s.hi, -c.hi], s.lo)
    cos_hi = np.select([q == 0, q == 1, q == 2], [c.hi, -s.lo, -c.lo], s.hi)
    sin_lo = np.select([q == 0, q == 1, q == 2], [s.lo, c.lo, -s.hi], -c.hi)
    sin_hi = np.select([q == 0, q == 1, q == 2], [s.hi, c.hi, -s.lo], -c.lo)
    return Interval(cos_lo, cos_hi), Interval(sin_lo, sin_hi)


def _contains(lo: FloatArray, hi: FloatArray, at: float) -> npt.NDArray[np.bool_]:
    """Whether ``[lo, hi]`` (units of pi) holds ``at + 2 j`` for an integer ``j``.

    ``ceil((lo - at) / 2)`` in floats: rounding can only move the quotient onto an integer
    it is next to, never across one, so the answer is exact or errs towards ``True``.
    """
    j = np.ceil((lo - at) * 0.5)
    return np.asarray(at + 2.0 * j <= hi)


def cos_sin_pi_box(f_lo: npt.ArrayLike, f_hi: npt.ArrayLike) -> tuple[Interval, Interval]:
    """Enclosures of ``cos`` and ``sin`` over the angles ``pi [f_lo, f_hi]``.

    The range is spanned by the values at both ends and the extrema ``+-1`` the interval
    holds (``cos``: 1 at even ``f``, -1 at odd ``f``; ``sin``: 1 at ``1/2 + 2 j``, -1 at
    ``-1/2 + 2 j``).
    """
    lo, hi = np.asarray(f_lo, dtype=float), np.asarray(f_hi, dtype=float)
    (c_a, s_a), (c_b, s_b) = cos_sin_pi(lo), cos_sin_pi(hi)
    out = []
    for a, b, top, bottom in ((c_a, c_b, 0.0, 1.0), (s_a, s_b, 0.5, -0.5)):
        low = np.where(_contains(lo, hi, bottom), -1.0, np.minimum(a.lo, b.lo))
        high = np.where(_contains(lo, hi, top), 1.0, np.maximum(a.hi, b.hi))
        out.append(Interval(low, high))
    return out[0], out[1]
