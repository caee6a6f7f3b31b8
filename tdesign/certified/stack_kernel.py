"""The compiled step of a two-module stack's certification: count proven 4-D boxes.

For one box ``T`` of ``theta_1`` and every box ``B`` of ``(theta_2, phi_2)`` the kernel
decides module 2 on ``T x B`` from the enclosures of :func:`~tdesign.certified.loads.upper_rows`
(its tensions times ``D`` are ``sin(theta_1) P_i + cos(theta_1) Q_i``) and encloses the moment
``M = -w_2 (cos(theta_1) x - sin(theta_1) y)`` module 1 carries. For every box ``F`` of
``phi_1`` module 1 is feasible on ``T x F`` for every ``M`` of a proven inner interval and for
none outside a proven outer interval (:func:`tdesign.certified.stack.moment_bounds`). A 4-D
box ``T x F x B`` is then

- proven feasible when module 2 is proven feasible on ``T x B`` and ``[M]`` lies in ``F``'s
  inner interval;
- possibly feasible when module 2 is not proven infeasible and ``[M]`` meets the outer one.

Per ``T`` the boxes ``B`` are binned by the ends of ``[M]`` on a fixed grid of edges (each
lower end moved down, each upper end up, to an edge), so every ``F`` is counted from prefix
sums in ``O(1)``: the inner count is at most the true count of proven pairs
(``#{M_lo >= a, M_hi <= b} >= total - #{M_lo < a} - #{M_hi > b}``) and the outer count at least
the true count of possible pairs (exact on the binned ends). Weights are integers (box
volumes in finest cells), so the sums are exact.

Interval arithmetic here follows :mod:`~tdesign.certified.interval`: every product and sum
is computed in round-to-nearest and moved one ulp outward (``|x| 2^-52 + 2^-1074``).
"""

from __future__ import annotations

import numpy as np
from numba import prange

from tdesign.kernels._jit import kernel

__all__ = ["count_row", "count_rows"]

_EPS = 2.0**-52
_TINY = 5e-324


@kernel(inline=True)
def _dn(x):  # type: ignore[no-untyped-def]
    return x - (abs(x) * _EPS + _TINY)


@kernel(inline=True)
def _upr(x):  # type: ignore[no-untyped-def]
    return x + (abs(x) * _EPS + _TINY)


@kernel(inline=True)
def _mul(alo, ahi, blo, bhi):  # type: ignore[no-untyped-def]
    p1 = alo * blo
    p2 = alo * bhi
    p3 = ahi * blo
    p4 = ahi * bhi
    return _dn(min(min(p1, p2), min(p3, p4))), _upr(max(max(p1, p2), max(p3, p4)))


@kernel(inline=True)
def _scale(c, lo, hi):  # type: ignore[no-untyped-def]
    if c >= 0.0:
        return _dn(c * lo), _upr(c * hi)
    return _dn(c * hi), _upr(c * lo)


@kernel(inline=True)
def count_row(s_lo, s_hi, c_lo, c_hi, upper, weight, t_min, t_max, w2, edges,  # type: ignore[no-untyped-def]
              in_lo, in_hi, out_lo, out_hi, phi_weight, skip, status):
    """Proven and possible weight of ``T x F x B`` over every ``F`` and ``B`` for one ``T``.

    Parameters
    ----------
    s_lo, s_hi, c_lo, c_hi : float
        Enclosures of ``sin`` and ``cos`` of ``theta_1`` over ``T``.
    upper : ndarray, shape (2, 9, nB)
        Ends (``lo``, ``hi``) of :func:`~tdesign.certified.loads.upper_rows` on each ``B``.
    weight : ndarray of int64, shape (nB,)
        Volume of each ``B`` in finest cells.
    t_min, t_max, w2 : float
        Module 2's tension bounds [N] and weight [N].
    edges : ndarray, shape (K,)
        Increasing bin edges of ``M`` [N m] (``-inf`` first, ``inf`` last).
    in_lo, in_hi, out_lo, out_hi : ndarray, shape (nF,)
        Module 1's inner and outer moment intervals on ``T x F`` (empty when ``lo > hi``).
    phi_weight : ndarray of int64, shape (nF,)
        Width of each ``F`` in finest cells.
    skip : ndarray of uint8, shape (nB,)
        Nonzero where module 2 is already proven infeasible on ``T x B`` (on a box holding it).
    status : ndarray of uint8, shape (nB,)
        Out: module 2 on ``T x B``: 1 proven feasible, 0 proven infeasible, 2 undecided.

    Returns
    -------
    inner, outer : int
        Sums of ``weight(B) phi_weight(F)`` over the proven and possible pairs.
    """
    nb = weight.size
    k = edges.size
    lo_in = np.zeros(k + 1, dtype=np.int64)
    hi_in = np.zeros(k + 1, dtype=np.int64)
    lo_no = np.zeros(k + 1, dtype=np.int64)
    hi_no = np.zeros(k + 1, dtype=np.int64)
    total_in = 0
    total_no = 0
    for b in range(nb):
        if skip[b]:
            status[b] = 0
            continue
        d_lo = upper[0, 0, b]
        d_hi = upper[1, 0, b]
        d_pos = d_lo > 0.0
        d_neg = d_hi < 0.0
        inside = d_pos or d_neg
        no_pos = False
        no_neg = False
        for i in range(3):
            p_lo, p_hi = _mul(s_lo, s_hi, upper[0, 1 + i, b], upper[1, 1 + i, b])
            q_lo, q_hi = _mul(c_lo, c_hi, upper[0, 4 + i, b], upper[1, 4 + i, b])
            td_lo = _dn(p_lo + q_lo)
            td_hi = _upr(p_hi + q_hi)
            m_lo, m_hi = _scale(t_min, d_lo, d_hi)
            x_lo, x_hi = _scale(t_max, d_lo, d_hi)
            a_lo = _dn(td_lo - m_hi)
            a_hi = _upr(td_hi - m_lo)
            b_lo = _dn(td_lo - x_hi)
            b_hi = _upr(td_hi - x_lo)
            if d_pos and not (a_lo >= 0.0 and b_hi <= 0.0):
                inside = False
            if d_neg and not (a_hi <= 0.0 and b_lo >= 0.0):
                inside = False
            if a_hi < 0.0 or b_lo > 0.0:
                no_pos = True
            if a_lo > 0.0 or b_hi < 0.0:
                no_neg = True
        outside = (no_pos or d_neg) and (no_neg or d_pos)
        if outside:
            status[b] = 0
            continue
        status[b] = 1 if inside else 2
        # M = -w2 (cos x - sin y)
        u_lo, u_hi = _mul(c_lo, c_hi, upper[0, 7, b], upper[1, 7, b])
        v_lo, v_hi = _mul(s_lo, s_hi, upper[0, 8, b], upper[1, 8, b])
        e_lo = _dn(u_lo - v_hi)
        e_hi = _upr(u_hi - v_lo)
        mm_lo, mm_hi = _scale(-w2, e_lo, e_hi)
        j_lo = np.searchsorted(edges, mm_lo, side="right") - 1  # edges[j_lo] <= M_lo
        j_hi = np.searchsorted(edges, mm_hi, side="left")  # edges[j_hi] >= M_hi
        w = weight[b]
        lo_no[j_lo + 1] += w
        hi_no[j_hi + 1] += w
        total_no += w
        if inside:
            lo_in[j_lo + 1] += w
            hi_in[j_hi + 1] += w
            total_in += w
    for j in range(k):  # prefix sums: cum[j] = weight with binned end below edges[j]
        lo_in[j + 1] += lo_in[j]
        hi_in[j + 1] += hi_in[j]
        lo_no[j + 1] += lo_no[j]
        hi_no[j + 1] += hi_no[j]
    inner = 0
    outer = 0
    for f in range(phi_weight.size):
        a = in_lo[f]
        c = in_hi[f]
        if a <= c and total_in > 0:
            below = lo_in[np.searchsorted(edges, a, side="left")]  # binned M_lo < a
            above = total_in - hi_in[np.searchsorted(edges, c, side="right")]  # binned M_hi > c
            inner += max(total_in - below - above, 0) * phi_weight[f]
        a = out_lo[f]
        c = out_hi[f]
        if a <= c and total_no > 0:
            below = hi_no[np.searchsorted(edges, a, side="left")]  # binned M_hi < a
            above = total_no - lo_no[np.searchsorted(edges, c, side="right")]  # binned M_lo > c
            outer += (total_no - below - above) * phi_weight[f]
    return inner, outer


@kernel(parallel=True)
def count_rows(s_lo, s_hi, c_lo, c_hi, upper, weight, t_min, t_max, w2, edges,  # type: ignore[no-untyped-def]
               in_lo, in_hi, out_lo, out_hi, phi_weight, skip, inner, outer, status):
    """:func:`count_row` for every ``T`` (row ``t`` of ``in_lo``, ``skip`` etc. and of ``status``)."""
    for t in prange(s_lo.size):
        inner[t], outer[t] = count_row(s_lo[t], s_hi[t], c_lo[t], c_hi[t], upper, weight, t_min, t_max, w2, edges,
                                       in_lo[t], in_hi[t], out_lo[t], out_hi[t], phi_weight, skip[t], status[t])
