"""The compiled step of module 1's side of a stack's certification: moment intervals on parts.

Module 1 of a two-module stack is feasible at a pose ``(theta_1, phi_1)`` exactly for the
moments ``M`` of an interval; :func:`tdesign.certified.stack.moment_bounds` turns enclosures
of ``D``, ``a_i``, ``b_i``, ``J_i`` and the tight moments on a box into an inner interval (every
``M`` in it feasible at every pose of the box) and an outer one (no ``M`` outside it feasible
anywhere there). :func:`part_moment_bounds` does the same on the ``k_t x k_f`` equal parts of
each box at once, from the box's mean-value data (:func:`~tdesign.certified.loads.enclose_slopes`):
on a part, every function lies in ``centre + slope_theta [d_theta] + slope_phi [d_phi]``
(slopes enclosed over the whole box, ``[d]`` the part's offsets from the box centre),
intersected with its enclosure on the whole box. That costs a few products a function, where
enclosing the parts afresh would cost their sines, cosines and interval derivatives: the
parts' intervals are as tight to first order, and differ from fresh ones only by the slopes'
width times the offsets.

Rounding as in :mod:`~tdesign.certified.interval`: every product and sum is computed in
round-to-nearest and moved one ulp outward; each quotient's end is moved one float towards
the side that keeps the result valid (``np.nextafter``), as :func:`~tdesign.certified.stack.moment_bounds` does.
"""

from __future__ import annotations

import numpy as np

from tdesign.certified.stack_kernel import _dn, _mul, _upr
from tdesign.kernels._jit import kernel

__all__ = ["part_moment_bounds"]

_INF = np.inf


@kernel(inline=True)
def _half_line(e0, gamma, inner):  # type: ignore[no-untyped-def]
    """``{M : e0 + M gamma >= 0}`` as ``(lo, hi)`` (``lo > hi`` empty), the ends rounded
    inwards (``inner``) or outwards (:func:`tdesign.certified.stack._half_line`)."""
    if gamma == 0.0:
        if e0 < 0.0:
            return _INF, -_INF
        return -_INF, _INF
    r = -e0 / gamma
    if gamma > 0.0:
        return np.nextafter(r, _INF if inner else -_INF), _INF
    return -_INF, np.nextafter(r, -_INF if inner else _INF)


@kernel(inline=True)
def _side(lo, hi, s):  # type: ignore[no-untyped-def]
    """Inner and outer intervals of ``M`` for one sign ``s`` of ``D`` from the 19 rows
    ``lo, hi`` (:func:`tdesign.certified.stack.moment_bounds`, one box)."""
    i_lo = -_INF
    i_hi = _INF
    o_lo = -_INF
    o_hi = _INF
    for i in range(3):
        if s > 0.0:
            a0, a1 = lo[1 + i], hi[1 + i]
            b0, b1 = lo[4 + i], hi[4 + i]
            j0, j1 = lo[7 + i], hi[7 + i]
        else:
            a0, a1 = -hi[1 + i], -lo[1 + i]
            b0, b1 = -hi[4 + i], -lo[4 + i]
            j0, j1 = -hi[7 + i], -lo[7 + i]
        valid = (lo[16 + i] > 0.0 or hi[16 + i] < 0.0) and np.isfinite(lo[10 + i]) and np.isfinite(hi[10 + i]) \
            and np.isfinite(lo[13 + i]) and np.isfinite(hi[13 + i])
        for which in range(2):
            if which == 0:  # a_i - M J_i >= 0 (times s)
                e0, e1, c0, c1, row = a0, a1, -j1, -j0, 10 + i
            else:  # b_i + M J_i >= 0
                e0, e1, c0, c1, row = b0, b1, j0, j1, 13 + i
            h_lo, h_hi = _half_line(e0, c0, True)
            g_lo, g_hi = _half_line(e0, c1, True)
            c_lo = max(h_lo, g_lo)
            c_hi = min(h_hi, g_hi)
            if c0 > 0.0 or c1 < 0.0:
                l1, u1 = _half_line(e1, c0, False)
                l2, u2 = _half_line(e1, c1, False)
                o_lo = max(o_lo, min(l1, l2))
                o_hi = min(o_hi, max(u1, u2))
            if valid and c0 > 0.0:
                c_lo = min(c_lo, hi[row])
                o_lo = max(o_lo, lo[row])
            if valid and c1 < 0.0:
                c_hi = max(c_hi, lo[row])
                o_hi = min(o_hi, hi[row])
            i_lo = max(i_lo, c_lo)
            i_hi = min(i_hi, c_hi)
    return i_lo, i_hi, o_lo, o_hi


@kernel(inline=True)
def _bounds(lo, hi):  # type: ignore[no-untyped-def]
    """:func:`tdesign.certified.stack.moment_bounds` on one box (19 rows)."""
    pi_lo, pi_hi, po_lo, po_hi = _side(lo, hi, 1.0)
    ni_lo, ni_hi, no_lo, no_hi = _side(lo, hi, -1.0)
    if lo[0] > 0.0:
        return pi_lo, pi_hi, po_lo, po_hi
    if hi[0] < 0.0:
        return ni_lo, ni_hi, no_lo, no_hi
    p_ok = po_lo <= po_hi
    n_ok = no_lo <= no_hi
    if p_ok and n_ok:
        return _INF, -_INF, min(po_lo, no_lo), max(po_hi, no_hi)
    if p_ok:
        return _INF, -_INF, po_lo, po_hi
    return _INF, -_INF, no_lo, no_hi


@kernel()
def part_moment_bounds(box_lo, box_hi, c_lo, c_hi, g_lo, g_hi, off_t, off_f, in_lo, in_hi, out_lo, out_hi):  # type: ignore[no-untyped-def]
    """Module 1's inner and outer moment intervals on the parts of boxes ``T x F``.

    Parameters
    ----------
    box_lo, box_hi : ndarray, shape (19, n)
        Enclosures on each box of :func:`~tdesign.certified.loads.lower_ratios`.
    c_lo, c_hi : ndarray, shape (19, n)
        Their enclosures at the box centre.
    g_lo, g_hi : ndarray, shape (19, 2, n)
        Enclosures of their derivatives along ``theta_1`` and ``phi_1`` over the box [per rad]
        (of the first 16; the last three, natural extensions of ``J_i`` that say where the
        tight moments are valid, are the box's on every part).
    off_t, off_f : ndarray, shape (k_t, 2) and (k_f, 2)
        Enclosures of each part's offsets from the box centre along each axis [rad].
    in_lo, in_hi, out_lo, out_hi : ndarray, shape (n, k_t k_f)
        Out: the intervals [N m] on part ``a k_f + b`` of each box (``a`` along ``theta_1``),
        as :func:`tdesign.certified.stack.moment_bounds` (``lo > hi``: empty).
    """
    n = box_lo.shape[1]
    kt = off_t.shape[0]
    kf = off_f.shape[0]
    for p in range(n):  # serial: the caller runs chunks on threads (no GIL held)
        lo = np.empty(19)
        hi = np.empty(19)
        for r in range(16, 19):
            lo[r] = box_lo[r, p]
            hi[r] = box_hi[r, p]
        valid = np.empty(3, dtype=np.bool_)
        for i in range(3):
            valid[i] = (box_lo[16 + i, p] > 0.0 or box_hi[16 + i, p] < 0.0) and np.isfinite(c_lo[10 + i, p]) \
                and np.isfinite(c_hi[10 + i, p]) and np.isfinite(c_lo[13 + i, p]) and np.isfinite(c_hi[13 + i, p]) \
                and np.isfinite(g_lo[10 + i, 0, p]) and np.isfinite(g_hi[10 + i, 0, p]) \
                and np.isfinite(g_lo[10 + i, 1, p]) and np.isfinite(g_hi[10 + i, 1, p]) \
                and np.isfinite(g_lo[13 + i, 0, p]) and np.isfinite(g_hi[13 + i, 0, p]) \
                and np.isfinite(g_lo[13 + i, 1, p]) and np.isfinite(g_hi[13 + i, 1, p])
        for a in range(kt):
            for b in range(kf):
                for r in range(16):
                    if r >= 10 and not valid[(r - 10) % 3]:
                        lo[r] = np.nan  # unused: the tight moments are invalid on this box
                        hi[r] = np.nan
                        continue
                    p_lo, p_hi = _mul(g_lo[r, 0, p], g_hi[r, 0, p], off_t[a, 0], off_t[a, 1])
                    q_lo, q_hi = _mul(g_lo[r, 1, p], g_hi[r, 1, p], off_f[b, 0], off_f[b, 1])
                    v_lo = _dn(_dn(c_lo[r, p] + p_lo) + q_lo)
                    v_hi = _upr(_upr(c_hi[r, p] + p_hi) + q_hi)
                    lo[r] = max(v_lo, box_lo[r, p])
                    hi[r] = min(v_hi, box_hi[r, p])
                k = a * kf + b
                in_lo[p, k], in_hi[p, k], out_lo[p, k], out_hi[p, k] = _bounds(lo, hi)
