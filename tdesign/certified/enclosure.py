"""Interval enclosures of what decides static feasibility on boxes ``[theta] x [phi]``.

With the unnormalised cable vectors ``v_i`` (fixed minus moving end, length ``L_i``) the
balance reads ``V s = (0, m g, 0)`` with ``s_i = t_i / L_i`` and ``V`` the columns
``(v_i, r_i x v_i)``. Cramer gives ``t_i = L_i Nt_i / D`` with ``D = det V`` and
``Nt_i`` the numerators; ``D = L_0 L_1 L_2 det W`` and ``L_i Nt_i = L_0 L_1 L_2 N_i``
(:func:`tdesign.statics.cramer_numerators`), so the seven functions enclosed here,

    ``D``,  ``A_i = L_i Nt_i - t_min D``,  ``B_i = L_i Nt_i - t_max D``   (i = 0, 1, 2),

are ``det W``, ``N_i - t_min det W`` and ``N_i - t_max det W`` times the positive factor
``L_0 L_1 L_2``: the smooth form of the boundary (the zero sets of ``N_i - bound det W``),
never the tension. A regular pose is feasible
exactly when ``A_i sgn D >= 0`` and ``B_i sgn D <= 0`` for every cable. (With ``t_min = 0``
the row ``A_i`` is ``Nt_i``: the positive ``L_i`` is dropped.)

Each function ``f`` is enclosed on a box ``X`` (angles, and in the robust case the design
fields) by the mean-value form ``f(c) + grad f(X) . (X - c)`` intersected with the natural
interval extension ``f(X)``: ``f(c)`` in interval arithmetic at the float centre ``c``,
``grad f(X)`` by forward-mode interval differentiation (:class:`~tdesign.certified.interval.Dual`)
of the same formulas, so the derivatives are analytic and the width shrinks like the
square of the box size. Box edges are given in units of pi (exact floats, see
:mod:`~tdesign.certified.trig`), so a box is exactly the real set of angles it names: no
pose is lost to the rounding of its edges, and boxes that share an edge share it exactly.

The same data give an affine bound on the box: with ``m = mid(grad f(X))`` (floats),
``f(x) in f(c) + m . (x - c) + [-E, E]`` for every ``x`` in the box, where
``E = sum_k max|grad_k f(X) - m_k| r_k`` (plus ``max|grad_p f| r_p`` over the design
fields), ``r`` upper bounds of the half-widths [rad] and ``c`` the exact centre
``pi (f_lo + f_hi) / 2``; ``E`` is rounded up.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from tdesign.certified.interval import Dual, Interval, norm
from tdesign.certified.trig import cos_sin_pi, cos_sin_pi_box, times_pi
from tdesign.design import Design

__all__ = [
    "FUNCTION_NAMES",
    "STATIC_FIELDS",
    "Enclosure",
    "ParamBox",
    "enclose",
    "point_functions",
]

FloatArray = npt.NDArray[np.float64]

#: The design fields the static workspace depends on (``g`` is held fixed).
STATIC_FIELDS: tuple[str, ...] = ("b0", "b1", "h0", "h1", "l0", "mass", "t_min", "t_max")
#: Rows of an :class:`Enclosure`.
FUNCTION_NAMES: tuple[str, ...] = ("D", "A0", "A1", "A2", "B0", "B1", "B2")


@dataclass(frozen=True)
class ParamBox:
    """Design fields as closed intervals ``[lo, hi]`` (a point for a plain design).

    Attributes
    ----------
    lo, hi : dict of str to float
        Ends of each field of :data:`STATIC_FIELDS` [m, kg, N] (rounded outwards: every
        build of the tolerance lies within).
    g : float
        Gravitational acceleration [m/s^2].
    build_lo, build_hi : dict of str to float, optional
        Floats that are builds within the tolerance (rounded inwards), used as the worst
        builds of the robust outer bound; default ``lo`` and ``hi``.
    nominal : dict of str to float, optional
        A build within the tolerance (the nominal design).
    """

    lo: Mapping[str, float]
    hi: Mapping[str, float]
    g: float
    build_lo: Mapping[str, float] | None = None
    build_hi: Mapping[str, float] | None = None
    nominal: Mapping[str, float] | None = None

    def nominal_box(self) -> ParamBox:
        """The degenerate box of the nominal build (default: the range's float midpoints,
        which a range of more than one float always holds)."""
        values = dict(self.nominal) if self.nominal is not None else {f: self.mid(f) for f in STATIC_FIELDS}
        return ParamBox(values, dict(values), self.g)

    @staticmethod
    def from_design(design: Design) -> ParamBox:
        """The degenerate box of one design."""
        values = {f: float(getattr(design, f)) for f in STATIC_FIELDS}
        return ParamBox(values, dict(values), design.g)

    @property
    def varying(self) -> tuple[str, ...]:
        """Fields with a non-degenerate range, in :data:`STATIC_FIELDS` order."""
        return tuple(f for f in STATIC_FIELDS if self.hi[f] > self.lo[f])

    def mid(self, field: str) -> float:
        """Centre of a field's range."""
        return 0.5 * self.lo[field] + 0.5 * self.hi[field]


@dataclass(frozen=True)
class Enclosure:
    """Enclosures of :data:`FUNCTION_NAMES` on ``n`` boxes, rows in that order.

    Attributes
    ----------
    lo, hi : ndarray, shape (7, n)
        Ends of the enclosure of each function over the whole box (and design range).
    centre_lo, centre_hi : ndarray, shape (7, n)
        Enclosure of the value at the box centre (nominal design centre).
    slope : ndarray, shape (7, 2, n)
        Midpoint gradient ``m`` in ``(theta, phi)`` of the affine bound.
    error : ndarray, shape (7, n)
        ``E`` of the affine bound.
    design_error : ndarray, shape (7, n)
        The part of ``E`` due to the design range (0 for one design).
    robust_error, design_shift : ndarray, shape (7, n)
        For the robust outer bound: with ``m_p`` the midpoint design gradient and ``p_r``
        the build at the corner against it (``build_lo`` or ``build_hi`` of each field),
        ``f(x, p_r) <= f(c) + m . (x - c) + robust_error - design_shift`` on the box;
        ``robust_error`` is the pose part of ``E`` plus ``sum max|grad_p f - m_p| r_p``,
        ``design_shift`` a lower bound of ``sum |m_p| |p_r - p_c|`` (both 0 for one design).
    centre : ndarray, shape (2, n)
        The box centres ``(theta, phi)`` in units of pi (exact) [-].
    """

    lo: FloatArray
    hi: FloatArray
    centre_lo: FloatArray
    centre_hi: FloatArray
    slope: FloatArray
    error: FloatArray
    design_error: FloatArray
    centre: FloatArray
    robust_error: FloatArray
    design_shift: FloatArray


Num = Any  # Interval or Dual: the formulas below run on both


def cable_matrix(ct: Num, st: Num, cp: Num, sp: Num, p: Mapping[str, Num]) -> tuple[list[Num], list[Num], list[Num]]:
    """Columns ``(v_ix, v_iy, m_i)`` of ``V`` (unnormalised cable vectors and their moments
    about P) from cosines and sines, cables in the package's order (central, left, right)."""
    b0h, b1h = p["b0"] * 0.5, p["b1"] * 0.5
    h1, l0 = p["h1"], p["l0"]
    l0cp, l0sp = l0 * cp, l0 * sp
    h1st, h1ct = h1 * st, h1 * ct
    bc, bs = b1h * ct, b1h * st
    v0x, v0y = -l0cp, -l0sp
    vy = -p["h0"] - l0sp - h1ct
    v1x = h1st + bc - b0h - l0cp
    v2x = h1st - bc + b0h - l0cp
    v1y = vy + bs
    v2y = vy - bs
    m0 = -(h1 * l0) * (ct * cp + st * sp)
    m1 = bs * v1x - bc * v1y
    m2 = bc * v2y - bs * v2x
    return [v0x, v1x, v2x], [v0y, v1y, v2y], [m0, m1, m2]


def _functions(ct: Num, st: Num, cp: Num, sp: Num, p: Mapping[str, Num], g: float,
               t_min_zero: bool) -> list[Num]:
    """``D``, ``A_i``, ``B_i`` from cosines and sines (the module's formulas)."""
    (v0x, v1x, v2x), (v0y, v1y, v2y), (m0, m1, m2) = cable_matrix(ct, st, cp, sp, p)
    l0 = p["l0"]
    minor0 = v1x * m2 - v2x * m1
    minor1 = v0x * m2 - v2x * m0
    minor2 = v0x * m1 - v1x * m0
    det = v1y * minor1 - v0y * minor0 - v2y * minor2
    weight = p["mass"] * g
    numer = [-(weight * minor0), weight * minor1, -(weight * minor2)]
    scaled = [l0 * numer[0], norm(v1x, v1y) * numer[1], norm(v2x, v2y) * numer[2]]
    a_rows = numer if t_min_zero else [s - p["t_min"] * det for s in scaled]
    b_rows = [s - p["t_max"] * det for s in scaled]
    return [det, *a_rows, *b_rows]


def point_functions(design: Design, theta: npt.ArrayLike, phi: npt.ArrayLike) -> FloatArray:
    """Float values of :data:`FUNCTION_NAMES` at poses ``pi (theta, phi)``, shape ``(7, ...)``
    (angles in units of pi; midpoints of the enclosures, for checks)."""
    th, ph = np.broadcast_arrays(np.asarray(theta, dtype=float), np.asarray(phi, dtype=float))
    box = ParamBox.from_design(design)
    ct, st = cos_sin_pi(th)
    cp, sp = cos_sin_pi(ph)
    params = {f: Interval.exact(box.lo[f]) for f in STATIC_FIELDS}
    rows = _functions(ct, st, cp, sp, params, box.g, design.t_min == 0.0)
    return np.stack([np.broadcast_to(r.mid, th.shape) for r in rows])


def _up(x: FloatArray) -> FloatArray:
    return np.asarray(np.nextafter(x, np.inf))


def _down_arr(x: FloatArray) -> FloatArray:
    return np.asarray(np.nextafter(x, -np.inf))


def _down_scalar(x: float) -> float:
    return max(math.nextafter(x, -math.inf), 0.0)


def enclose(
    theta_lo: FloatArray,
    theta_hi: FloatArray,
    phi_lo: FloatArray,
    phi_hi: FloatArray,
    params: ParamBox,
) -> Enclosure:
    """Enclose :data:`FUNCTION_NAMES` on the boxes ``pi [theta_lo, theta_hi] x pi [phi_lo, phi_hi]``.

    Parameters
    ----------
    theta_lo, theta_hi, phi_lo, phi_hi : ndarray, shape (n,)
        Box edges in units of pi [-] (the box is exactly these real angles).
    params : ParamBox
        The design, or a range of designs (every pose of a box for every design of it).

    Returns
    -------
    Enclosure
    """
    a_th, b_th = np.asarray(theta_lo, dtype=float), np.asarray(theta_hi, dtype=float)
    a_ph, b_ph = np.asarray(phi_lo, dtype=float), np.asarray(phi_hi, dtype=float)
    c_th, c_ph = 0.5 * a_th + 0.5 * b_th, 0.5 * a_ph + 0.5 * b_ph
    varying = params.varying
    t_min_zero = params.lo["t_min"] == 0.0 and params.hi["t_min"] == 0.0
    k = 2 + len(varying)

    # Value at the centre (design at its centre).
    ct, st = cos_sin_pi(c_th)
    cp, sp = cos_sin_pi(c_ph)
    p_centre = {f: Interval.exact(params.mid(f) if f in varying else params.lo[f]) for f in STATIC_FIELDS}
    centre = _functions(ct, st, cp, sp, p_centre, params.g, t_min_zero)

    # Value and gradient over the box (and the design range).
    cb_th, sb_th = cos_sin_pi_box(a_th, b_th)
    cb_ph, sb_ph = cos_sin_pi_box(a_ph, b_ph)
    none: list[Interval | None] = [None] * k

    def seeded(val: Interval, j: int, der: Interval) -> Dual:
        grad = list(none)
        grad[j] = der
        return Dual(val, grad)

    dct, dst = seeded(cb_th, 0, -sb_th), seeded(sb_th, 0, cb_th)
    dcp, dsp = seeded(cb_ph, 1, -sb_ph), seeded(sb_ph, 1, cb_ph)
    p_box: dict[str, Any] = {}
    for f in STATIC_FIELDS:
        if f in varying:
            p_box[f] = seeded(Interval(params.lo[f], params.hi[f]), 2 + varying.index(f), Interval.exact(1.0))
        else:
            p_box[f] = Interval.exact(params.lo[f])
    boxed = _functions(dct, dst, dcp, dsp, p_box, params.g, t_min_zero)

    # x - c [rad] over the box: pi times the offsets in units of pi (the centre is exact).
    offsets = [times_pi(Interval(a_th) - Interval(c_th), Interval(b_th) - Interval(c_th)),
               times_pi(Interval(a_ph) - Interval(c_ph), Interval(b_ph) - Interval(c_ph))]
    for f in varying:
        offsets.append(Interval(params.lo[f], params.hi[f]) - Interval.exact(params.mid(f)))
    radius = [np.maximum(-o.lo, o.hi) for o in offsets]
    # |p_r - p_c| is at least the smaller distance from the centre to a build end
    b_lo = params.build_lo or params.lo
    b_hi = params.build_hi or params.hi
    reach = [float(min(_down_scalar(params.mid(f) - b_lo[f]), _down_scalar(b_hi[f] - params.mid(f))))
             for f in varying]
    n = np.broadcast(a_th, a_ph).shape
    lo, hi = np.empty((7, *n)), np.empty((7, *n))
    c_lo, c_hi = np.empty((7, *n)), np.empty((7, *n))
    slope, error, design_error = np.zeros((7, 2, *n)), np.zeros((7, *n)), np.zeros((7, *n))
    robust_error, design_shift = np.zeros((7, *n)), np.zeros((7, *n))
    for row, (fc, fb) in enumerate(zip(centre, boxed, strict=True)):
        value = fb if isinstance(fb, Interval) else fb.val
        mean_value = fc
        err, err_p, cross, shift = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
        if isinstance(fb, Dual):
            for j, grad in enumerate(fb.grad):
                if grad is None:
                    continue
                mean_value = mean_value + grad * offsets[j]
                if j < 2:
                    m = grad.mid
                    slope[row, j] = np.where(np.isfinite(m), m, 0.0)
                    dev = np.maximum(np.abs(grad.lo - slope[row, j]), np.abs(grad.hi - slope[row, j]))
                    err = _up(err + _up(_up(dev) * radius[j]))
                else:
                    dev = np.maximum(np.abs(grad.lo), np.abs(grad.hi))
                    err_p = _up(err_p + _up(dev * radius[j]))
                    m = grad.mid
                    m = np.where(np.isfinite(m), m, 0.0)
                    spread = _up(np.maximum(np.abs(grad.lo - m), np.abs(grad.hi - m)))
                    cross = _up(cross + _up(spread * radius[j]))
                    shift = _down_arr(shift + _down_arr(np.abs(m) * reach[j - 2]))
        enc = value.intersect(mean_value)
        lo[row], hi[row] = np.broadcast_to(enc.lo, n), np.broadcast_to(enc.hi, n)
        c_lo[row], c_hi[row] = np.broadcast_to(fc.lo, n), np.broadcast_to(fc.hi, n)
        error[row] = _up(err + err_p)
        design_error[row] = err_p
        robust_error[row] = _up(err + cross)
        design_shift[row] = np.maximum(shift, 0.0)
    return Enclosure(lo, hi, c_lo, c_hi, slope, error, design_error, np.stack([c_th, c_ph]),
                     robust_error, design_shift)
