"""Interval enclosures of one module's statics under a general load, on boxes of poses.

The single module carries its weight ``(0, -m g, 0)``; a module of a stack carries the
weight of the bodies above it as a wrench ``G = (g_x, g_y, g_m)`` about ``P`` in its base's
frame (the model guide, "Stacks"). With ``V`` the matrix of unnormalised cable vectors and
their moments (:func:`~tdesign.certified.enclosure.cable_matrix`, columns ``(v_i, m_i)``),
``V s + G = 0`` with ``s_i = t_i / L_i``, so by Cramer

    ``t_i D = -L_i sum_r C_ri g_r``,

``D = det V`` and ``C_ri`` the cofactors of ``V`` (row ``r`` = x, y, moment). This module
encloses, on boxes ``pi [theta_lo, theta_hi] x pi [phi_lo, phi_hi]`` (edges in units of pi,
exact floats), the smooth functions a stack's certification needs:

- :func:`upper_rows`: the module on top of another one (load ``w (-sin a, -cos a, 0)``, its
  weight turned by the base's orientation ``a``): ``D``, ``P_i = w L_i C_0i`` and
  ``Q_i = w L_i C_1i``, so that ``L_i t_i D / L_i ... = sin(a) P_i + cos(a) Q_i``, and its
  output point ``(x, y)`` in its base's frame [m];
- :func:`lower_rows`: the module carrying a fixed force ``(0, -F, 0)`` and a moment ``M``:
  ``D`` and per cable ``a_i = F L_i C_1i - t_min D``, ``b_i = t_max D - F L_i C_1i`` and
  ``J_i = L_i C_2i``, so that ``t_min <= t_i <= t_max`` reads ``sgn(D) (a_i - M J_i) >= 0``
  and ``sgn(D) (b_i + M J_i) >= 0``.

Each function is enclosed by the mean-value form (interval gradient from
:class:`~tdesign.certified.interval.Dual`, value at the exact box centre) intersected with the
natural interval extension, every operation rounded outwards
(:mod:`~tdesign.certified.interval`) and every sine and cosine proven
(:mod:`~tdesign.certified.trig`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

from tdesign.certified.enclosure import cable_matrix
from tdesign.certified.interval import Dual, Interval, _down, _up, norm, square
from tdesign.certified.trig import cos_sin_pi, cos_sin_pi_box, times_pi
from tdesign.design import Design

__all__ = ["cofactors", "enclose_functions", "enclose_slopes", "lower_ratios", "lower_rows", "quotient", "upper_rows",
           "weights"]

FloatArray = npt.NDArray[np.float64]
Num = Any  # Interval or Dual


def cofactors(ct: Num, st: Num, cp: Num, sp: Num, p: dict[str, Num]) -> tuple[Num, list[list[Num]], list[Num]]:
    """``D = det V``, the cofactors ``C[r][i]`` of ``V`` (row ``r`` = x, y, moment; column
    ``i`` = cable) and the cable lengths ``L_i`` [m], from cosines and sines."""
    (v0x, v1x, v2x), (v0y, v1y, v2y), (m0, m1, m2) = cable_matrix(ct, st, cp, sp, p)
    c_x = [v1y * m2 - v2y * m1, -(v0y * m2 - v2y * m0), v0y * m1 - v1y * m0]
    c_y = [-(v1x * m2 - v2x * m1), v0x * m2 - v2x * m0, -(v0x * m1 - v1x * m0)]
    c_m = [v1x * v2y - v2x * v1y, -(v0x * v2y - v2x * v0y), v0x * v1y - v1x * v0y]
    det = v0y * c_y[0] + v1y * c_y[1] + v2y * c_y[2]
    lengths = [p["l0"], norm(v1x, v1y), norm(v2x, v2y)]
    return det, [c_x, c_y, c_m], lengths


def _params(design: Design) -> dict[str, Num]:
    return {f: Interval.exact(float(getattr(design, f))) for f in ("b0", "b1", "h0", "h1", "l0")}


def weights(masses: tuple[float, ...], g: float) -> Interval:
    """Enclosure of ``g`` times the sum of the masses [N] (every sum and product rounded
    outwards: the loads are the exact reals of the float inputs)."""
    total = Interval.exact(0.0)
    for m in masses:
        total = total + Interval.exact(m) * g
    return total


def upper_rows(ct: Num, st: Num, cp: Num, sp: Num, design: Design, weight: Interval) -> list[Num]:
    """``D``, ``P_0..2``, ``Q_0..2``, ``x``, ``y`` [m] of a module whose load is
    ``weight (-sin a, -cos a, 0)`` (``weight`` an enclosure [N]; see the module docstring)."""
    p = _params(design)
    det, c, lengths = cofactors(ct, st, cp, sp, p)
    w = weight
    rows_p = [(lengths[i] * c[0][i]) * w for i in range(3)]
    rows_q = [(lengths[i] * c[1][i]) * w for i in range(3)]
    x = p["l0"] * cp - p["h1"] * st
    y = p["h0"] + p["l0"] * sp + p["h1"] * ct
    return [det, *rows_p, *rows_q, x, y]


def lower_rows(ct: Num, st: Num, cp: Num, sp: Num, design: Design, force: Interval) -> list[Num]:
    """``D``, ``a_0..2``, ``b_0..2``, ``J_0..2`` of a module carrying ``(0, -force, M)``
    (``force`` an enclosure [N]; see the module docstring)."""
    p = _params(design)
    det, c, lengths = cofactors(ct, st, cp, sp, p)
    k = [(lengths[i] * c[1][i]) * force for i in range(3)]
    a_rows = [k[i] - det * float(design.t_min) for i in range(3)]
    b_rows = [det * float(design.t_max) - k[i] for i in range(3)]
    j_rows = [lengths[i] * c[2][i] for i in range(3)]
    return [det, *a_rows, *b_rows, *j_rows]


def _reciprocal(x: Interval) -> Interval:
    """``1 / x`` where ``x`` has one strict sign (IEEE division is correctly rounded, one
    ulp outward holds it); NaN elsewhere, which every later operation keeps (the callers
    use a quotient only where it is finite)."""
    strict = (x.lo > 0.0) | (x.hi < 0.0)
    lo = np.where(strict, x.hi, np.nan)
    hi = np.where(strict, x.lo, np.nan)
    return Interval(_down(1.0 / lo), _up(1.0 / hi))


def quotient(e: Num, c: Num) -> Num:
    """``e / c`` on intervals or duals, valid where ``c``'s value has one strict sign.

    The derivative of ``1 / c`` is ``-c' / c^2``, enclosed as ``-c' (1 / c)^2``.
    """
    if isinstance(c, Dual):
        inv = _reciprocal(c.val)
        inv2 = square(inv)
        r = Dual(inv, [None if g is None else -(g * inv2) for g in c.grad])
        return e * r if isinstance(e, Dual) else r * e
    return e * _reciprocal(c)


def lower_ratios(ct: Num, st: Num, cp: Num, sp: Num, design: Design, force: Interval) -> list[Num]:
    """:func:`lower_rows`, the moments ``a_i / J_i`` and ``-b_i / J_i`` where each
    constraint of cable ``i`` is tight [N m], and the natural extensions of ``J_i`` (19
    functions; the ratios are valid on a box where that natural extension has one strict
    sign: their values and derivatives are computed from it)."""
    rows = lower_rows(ct, st, cp, sp, design, force)
    a, b, j = rows[1:4], rows[4:7], rows[7:10]
    natural = [x.val if isinstance(x, Dual) else x for x in j]  # where the quotients are valid
    return [*rows, *(quotient(a[i], j[i]) for i in range(3)), *(quotient(-b[i], j[i]) for i in range(3)),
            *natural]


def enclose_functions(rows: Callable[[Num, Num, Num, Num], list[Num]], theta_lo: FloatArray, theta_hi: FloatArray,
                      phi_lo: FloatArray, phi_hi: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The enclosures ``lo, hi`` of :func:`enclose_slopes` alone."""
    lo, hi, *_ = enclose_slopes(rows, theta_lo, theta_hi, phi_lo, phi_hi)
    return lo, hi


def enclose_slopes(rows: Callable[[Num, Num, Num, Num], list[Num]], theta_lo: FloatArray, theta_hi: FloatArray,
                   phi_lo: FloatArray, phi_hi: FloatArray) -> tuple[FloatArray, ...]:
    """Enclose functions of ``(cos theta, sin theta, cos phi, sin phi)`` on boxes.

    Parameters
    ----------
    rows : callable
        ``rows(ct, st, cp, sp)`` gives the functions (on intervals and on duals).
    theta_lo, theta_hi, phi_lo, phi_hi : ndarray, shape (n,)
        Box edges in units of pi [-].

    Returns
    -------
    lo, hi : ndarray, shape (k, n)
        Ends of each function's enclosure over each box (mean-value form intersected with
        the natural extension).

    :func:`enclose_slopes` also returns what the mean-value form is made of, for the
    enclosures on parts of a box: ``centre_lo, centre_hi`` (shape (k, n)), the enclosures
    of each function at the box centre, and ``grad_lo, grad_hi`` (shape (k, 2, n)), of its
    derivatives along ``theta`` and ``phi`` [per rad] over the whole box: on any part of the
    box, ``f`` lies in ``centre + grad_theta [d_theta] + grad_phi [d_phi]`` with ``[d]`` the
    part's offsets from the centre [rad].
    """
    a_th, b_th = np.asarray(theta_lo, dtype=float), np.asarray(theta_hi, dtype=float)
    a_ph, b_ph = np.asarray(phi_lo, dtype=float), np.asarray(phi_hi, dtype=float)
    c_th, c_ph = 0.5 * a_th + 0.5 * b_th, 0.5 * a_ph + 0.5 * b_ph  # exact (dyadic edges)
    ct, st = cos_sin_pi(c_th)
    cp, sp = cos_sin_pi(c_ph)
    centre = rows(ct, st, cp, sp)
    cb_th, sb_th = cos_sin_pi_box(a_th, b_th)
    cb_ph, sb_ph = cos_sin_pi_box(a_ph, b_ph)
    boxed = rows(Dual(cb_th, [-sb_th, None]), Dual(sb_th, [cb_th, None]),
                 Dual(cb_ph, [None, -sb_ph]), Dual(sb_ph, [None, cb_ph]))
    offsets = [times_pi(Interval(a_th) - Interval(c_th), Interval(b_th) - Interval(c_th)),
               times_pi(Interval(a_ph) - Interval(c_ph), Interval(b_ph) - Interval(c_ph))]
    n = np.broadcast(a_th, a_ph).shape
    k = len(centre)
    lo, hi = np.empty((k, *n)), np.empty((k, *n))
    c_lo, c_hi = np.empty((k, *n)), np.empty((k, *n))
    g_lo, g_hi = np.zeros((k, 2, *n)), np.zeros((k, 2, *n))
    for r, (fc, fb) in enumerate(zip(centre, boxed, strict=True)):
        if isinstance(fb, Dual):
            value, mean = fb.val, fc
            for j, grad in enumerate(fb.grad):
                if grad is not None:
                    mean = mean + grad * offsets[j]
                    g_lo[r, j], g_hi[r, j] = np.broadcast_to(grad.lo, n), np.broadcast_to(grad.hi, n)
            enc = value.intersect(mean)
        else:
            enc = fb
        lo[r], hi[r] = np.broadcast_to(enc.lo, n), np.broadcast_to(enc.hi, n)
        c_lo[r], c_hi[r] = np.broadcast_to(fc.lo, n), np.broadcast_to(fc.hi, n)
    return lo, hi, c_lo, c_hi, g_lo, g_hi
