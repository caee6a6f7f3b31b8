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
the true count of possible pairs (exact on the binned ends). All boxes of a level have one
size, so the counts are integers and exact.

Interval arithmetic here follows :mod:`~tdesign.certified.interval`: every product and sum
is computed in round-to-nearest and moved one ulp outward (``|x| 2^-52 + 2^-1074``).
"""

from __future__ import annotations

import numpy as np
from numba import prange

from tdesign.kernels._jit import kernel

__all__ = ["CENTRE", "ROWS", "count_row", "count_rows", "pair_parts"]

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
def _floor_edge(edges, first, inv_step, x):  # type: ignore[no-untyped-def]
    """Largest ``j`` with ``edges[j] <= x`` (``edges[0] = -inf``): a guess from the uniform
    spacing, then moved until the comparisons with the edges themselves hold."""
    k = edges.size
    g = (x - first) * inv_step
    j = 1 + int(g) if 0.0 <= g < k else (0 if g < 0.0 else k - 1)
    j = min(max(j, 0), k - 1)
    while edges[j] > x:
        j -= 1
    while j + 1 < k and edges[j + 1] <= x:
        j += 1
    return j


@kernel(inline=True)
def _ceil_edge(edges, first, inv_step, x):  # type: ignore[no-untyped-def]
    """Smallest ``j`` with ``edges[j] >= x`` (``edges[-1] = inf``)."""
    k = edges.size
    g = (x - first) * inv_step
    j = 1 + int(g) if 0.0 <= g < k else (0 if g < 0.0 else k - 1)
    j = min(max(j, 0), k - 1)
    while edges[j] < x:
        j += 1
    while j > 0 and edges[j - 1] >= x:
        j -= 1
    return j


@kernel(inline=True)
def _natural(s_lo, s_hi, c_lo, c_hi, upper, b, i, t, d_lo, d_hi):  # type: ignore[no-untyped-def]
    """Natural extension of ``sin(theta_1) P_i + cos(theta_1) Q_i - t D`` on ``T x B``
    (``D`` enclosed by ``[d_lo, d_hi]``), outward rounded."""
    p_lo, p_hi = _mul(s_lo, s_hi, upper[0, 1 + i, b], upper[1, 1 + i, b])
    q_lo, q_hi = _mul(c_lo, c_hi, upper[0, 4 + i, b], upper[1, 4 + i, b])
    m_lo, m_hi = _scale(t, d_lo, d_hi)
    return _dn(_dn(p_lo + q_lo) - m_hi), _upr(_upr(p_hi + q_hi) - m_lo)


@kernel(inline=True)
def _cable_signs(a_lo, a_hi, b_lo, b_hi, d_pos, d_neg):  # type: ignore[no-untyped-def]
    """What one cable's constraints at ``t_min`` (``a``) and ``t_max`` (``b``) prove:
    ``(keeps, no_pos, no_neg)``: its tension in the bounds everywhere (for the sign of
    ``D`` that holds), no pose with ``D > 0`` feasible, no pose with ``D < 0`` feasible."""
    keeps = not ((d_pos and not (a_lo >= 0.0 and b_hi <= 0.0)) or (d_neg and not (a_hi <= 0.0 and b_lo >= 0.0)))
    return keeps, a_hi < 0.0 or b_lo > 0.0, a_lo > 0.0 or b_hi < 0.0


@kernel(inline=True)
def _code(inside, no_pos, no_neg, d_pos, d_neg):  # type: ignore[no-untyped-def]
    """1 proven feasible, 0 proven infeasible, 2 undecided."""
    if (no_pos or d_neg) and (no_neg or d_pos):
        return 0
    return 1 if inside else 2


@kernel(inline=True)
def _status(s_lo, s_hi, c_lo, c_hi, upper, b, t_min, t_max):  # type: ignore[no-untyped-def]
    """Module 2 on ``T x B``: 1 proven feasible, 0 proven infeasible, 2 undecided.

    ``upper[:, :, b]`` are the ends of :func:`~tdesign.certified.loads.upper_rows` on ``B``
    and ``(s, c)`` the enclosures of ``sin`` and ``cos`` of ``theta_1`` over ``T``.
    """
    d_lo = upper[0, 0, b]
    d_hi = upper[1, 0, b]
    d_pos = d_lo > 0.0
    d_neg = d_hi < 0.0
    inside = d_pos or d_neg
    no_pos = False
    no_neg = False
    for i in range(3):
        a_lo, a_hi = _natural(s_lo, s_hi, c_lo, c_hi, upper, b, i, t_min, d_lo, d_hi)
        b_lo, b_hi = _natural(s_lo, s_hi, c_lo, c_hi, upper, b, i, t_max, d_lo, d_hi)
        keeps, none_pos, none_neg = _cable_signs(a_lo, a_hi, b_lo, b_hi, d_pos, d_neg)
        inside = inside and keeps
        no_pos = no_pos or none_pos
        no_neg = no_neg or none_neg
    return _code(inside, no_pos, no_neg, d_pos, d_neg)


#: Rows of ``upper`` (:func:`count_row`): the box enclosures of ``D, P_0..2, Q_0..2, x, y``,
#: then the centre enclosures of ``D, P_0..2, Q_0..2`` and their slopes (``CENTRE + 7 + 2 r + j``:
#: row ``r``'s derivative along ``theta_2`` (``j = 0``) or ``phi_2`` (``j = 1``)).
CENTRE = 9
ROWS = CENTRE + 7 + 14


@kernel(inline=True)
def _affine(c_lo, c_hi, g0_lo, g0_hi, g1_lo, g1_hi, o0_lo, o0_hi, o1_lo, o1_hi):  # type: ignore[no-untyped-def]
    """``c + g0 o0 + g1 o1`` on intervals."""
    p_lo, p_hi = _mul(g0_lo, g0_hi, o0_lo, o0_hi)
    q_lo, q_hi = _mul(g1_lo, g1_hi, o1_lo, o1_hi)
    return _dn(_dn(c_lo + p_lo) + q_lo), _upr(_upr(c_hi + p_hi) + q_hi)


@kernel(inline=True)
def _sub_weights(s_lo, s_hi, c_lo, c_hi, upper, b, t_min, t_max, offsets, depth, coef, nat, todo, parts):  # type: ignore[no-untyped-def]
    """Module 2 on the parts of an undecided pair ``T x B``: their proven and possible weight.

    Each constraint ``g = sin(theta_1) P_i + cos(theta_1) Q_i - t D`` (``t`` a tension bound) is
    enclosed on a part ``T x b`` by its centred form about ``B``'s centre,
    ``[s] P_c + [c] Q_c - t D_c + sum_j ([s] P'_j + [c] Q'_j - t D'_j) [d_j]`` (the slopes
    enclosed over ``B``, so valid on every part of it; the dependence of ``P``, ``Q`` and ``D``
    on ``(theta_2, phi_2)`` is kept to first order), intersected with the natural extension on
    ``T x B``. The parts are bisected in both axes while undecided, ``depth`` times at most.

    Parameters
    ----------
    offsets : ndarray, shape (depth + 1, 2^depth, 2)
        ``offsets[L, i]``: enclosure of part ``i`` of ``2^L`` of ``B``'s side, as an offset
        from its centre [rad].
    coef, nat, todo : ndarray
        Scratch, shapes (6, 3, 2), (7, 2) and (4 depth + 4, 3).
    parts : ndarray of uint8, shape (2^depth, 2^depth) or (0, 0)
        Out, unless empty: module 2 on each finest part ``T x b`` (``parts[i, j]``: part
        ``i`` of ``theta_2``'s side, ``j`` of ``phi_2``'s), 1, 0 or 2 as :func:`_status`.

    Returns
    -------
    w_in, w_no : int
        The parts (of ``4^depth``) proven feasible and not proven infeasible.
    """
    # per constraint m = (cable i, bound): value, slope along theta_2, slope along phi_2
    for i in range(3):
        p = 1 + i
        q = 4 + i
        for j in range(3):
            cp = CENTRE + p if j == 0 else CENTRE + 7 + 2 * p + (j - 1)
            cq = CENTRE + q if j == 0 else CENTRE + 7 + 2 * q + (j - 1)
            cd = CENTRE if j == 0 else CENTRE + 7 + (j - 1)
            u_lo, u_hi = _mul(s_lo, s_hi, upper[0, cp, b], upper[1, cp, b])
            v_lo, v_hi = _mul(c_lo, c_hi, upper[0, cq, b], upper[1, cq, b])
            uv_lo = _dn(u_lo + v_lo)
            uv_hi = _upr(u_hi + v_hi)
            for k in range(2):
                tb = t_min if k == 0 else t_max
                m_lo, m_hi = _scale(tb, upper[0, cd, b], upper[1, cd, b])
                coef[2 * i + k, j, 0] = _dn(uv_lo - m_hi)
                coef[2 * i + k, j, 1] = _upr(uv_hi - m_lo)
    # the natural extensions on T x B, valid on every part
    nat[6, 0] = upper[0, 0, b]
    nat[6, 1] = upper[1, 0, b]
    for i in range(3):
        for k in range(2):
            nat[2 * i + k, 0], nat[2 * i + k, 1] = _natural(s_lo, s_hi, c_lo, c_hi, upper, b, i,
                                                            t_min if k == 0 else t_max, nat[6, 0], nat[6, 1])
    w_in = 0
    w_no = 0
    n = 1
    todo[0, 0] = 0
    todo[0, 1] = 0
    todo[0, 2] = 0
    while n > 0:
        n -= 1
        lev = todo[n, 0]
        ix = todo[n, 1]
        iy = todo[n, 2]
        o0_lo = offsets[lev, ix, 0]
        o0_hi = offsets[lev, ix, 1]
        o1_lo = offsets[lev, iy, 0]
        o1_hi = offsets[lev, iy, 1]
        d_lo, d_hi = _affine(upper[0, CENTRE, b], upper[1, CENTRE, b], upper[0, CENTRE + 7, b], upper[1, CENTRE + 7, b],
                             upper[0, CENTRE + 8, b], upper[1, CENTRE + 8, b], o0_lo, o0_hi, o1_lo, o1_hi)
        d_lo = max(d_lo, nat[6, 0])
        d_hi = min(d_hi, nat[6, 1])
        d_pos = d_lo > 0.0
        d_neg = d_hi < 0.0
        inside = d_pos or d_neg
        no_pos = False
        no_neg = False
        for i in range(3):
            a_lo, a_hi = _affine(coef[2 * i, 0, 0], coef[2 * i, 0, 1], coef[2 * i, 1, 0], coef[2 * i, 1, 1],
                                 coef[2 * i, 2, 0], coef[2 * i, 2, 1], o0_lo, o0_hi, o1_lo, o1_hi)
            b_lo, b_hi = _affine(coef[2 * i + 1, 0, 0], coef[2 * i + 1, 0, 1], coef[2 * i + 1, 1, 0],
                                 coef[2 * i + 1, 1, 1], coef[2 * i + 1, 2, 0], coef[2 * i + 1, 2, 1],
                                 o0_lo, o0_hi, o1_lo, o1_hi)
            a_lo = max(a_lo, nat[2 * i, 0])
            a_hi = min(a_hi, nat[2 * i, 1])
            b_lo = max(b_lo, nat[2 * i + 1, 0])
            b_hi = min(b_hi, nat[2 * i + 1, 1])
            keeps, none_pos, none_neg = _cable_signs(a_lo, a_hi, b_lo, b_hi, d_pos, d_neg)
            inside = inside and keeps
            no_pos = no_pos or none_pos
            no_neg = no_neg or none_neg
        code = _code(inside, no_pos, no_neg, d_pos, d_neg)
        if parts.shape[0] > 0 and (code != 2 or lev == depth):
            span = 1 << (depth - lev)
            parts[ix * span:(ix + 1) * span, iy * span:(iy + 1) * span] = code
        if code == 0:
            continue
        w = 1 << (2 * (depth - lev))
        if inside:
            w_in += w
            w_no += w
        elif lev == depth:
            w_no += 1
        else:
            for dx in range(2):
                for dy in range(2):
                    todo[n, 0] = lev + 1
                    todo[n, 1] = 2 * ix + dx
                    todo[n, 2] = 2 * iy + dy
                    n += 1
    return w_in, w_no


@kernel()
def pair_parts(s_lo, s_hi, c_lo, c_hi, upper, b, t_min, t_max, offsets, depth, parts):  # type: ignore[no-untyped-def]
    """Module 2 on every finest part of one pair ``T x B`` (:func:`_sub_weights`, into
    ``parts`` of shape ``(2^depth, 2^depth)``); returns its weights ``(w_in, w_no)``."""
    coef = np.empty((6, 3, 2))
    nat = np.empty((7, 2))
    todo = np.empty((4 * depth + 4, 3), dtype=np.int64)
    return _sub_weights(s_lo, s_hi, c_lo, c_hi, upper, b, t_min, t_max, offsets, depth, coef, nat, todo, parts)


@kernel(inline=True)
def count_row(s_lo, s_hi, c_lo, c_hi, upper, pairs, status, offsets, depth, t_min, t_max,  # type: ignore[no-untyped-def]
              w2_lo, w2_hi, edges, in_lo, in_hi, out_lo, out_hi):
    """Proven and possible weight of ``T x F x B`` over every ``F`` and ``B`` for one ``T``.

    Parameters
    ----------
    s_lo, s_hi, c_lo, c_hi : float
        Enclosures of ``sin`` and ``cos`` of ``theta_1`` over ``T``.
    upper : ndarray, shape (2, ROWS, nB)
        Ends (``lo``, ``hi``) of :func:`~tdesign.certified.loads.upper_rows` on each ``B``
        and of its centred form's parts (:data:`CENTRE`).
    pairs : ndarray of int32, shape (k,)
        The boxes ``B`` (indices into ``upper``) to decide with ``T``; every other is
        already proven infeasible for module 2 on ``T x B``. Every box ``B``, ``F`` and ``T``
        has the volume of one cell of the level.
    status : ndarray of uint8, shape (k,)
        Out: module 2 on ``T x B`` per pair (:func:`_status`, then 0 (1) for an undecided
        pair whose parts are all proven infeasible (feasible)).
    offsets, depth :
        The parts of ``B`` an undecided pair is weighed by (:func:`_sub_weights`): a box
        ``T x F x B`` weighs ``4^depth`` units.
    t_min, t_max : float
        Module 2's tension bounds [N].
    w2_lo, w2_hi : float
        Enclosure of module 2's weight [N].
    edges : ndarray, shape (K,)
        Increasing bin edges of ``M`` [N m] (``-inf`` first, ``inf`` last).
    in_lo, in_hi, out_lo, out_hi : ndarray, shape (nF,)
        Module 1's inner and outer moment intervals on ``T x F`` (empty when ``lo > hi``).

    Returns
    -------
    inner, outer : int
        The proven and possible weight of the boxes ``F x B`` (units: ``4^-depth`` of a box).

    Notes
    -----
    An undecided pair weighs, for the proven count, its parts ``T x b`` proven feasible for
    module 2, and for the possible count those not proven infeasible: every pose of a proven
    part has its moment in ``[M]`` of the whole box ``T x B``, so where that lies in ``F``'s
    inner interval the whole ``T x F x b`` is feasible.
    """
    nb = pairs.size
    rr = 1 << (2 * depth)
    coef = np.empty((6, 3, 2))
    nat = np.empty((7, 2))
    parts = np.empty((0, 0), dtype=np.uint8)
    todo = np.empty((4 * depth + 4, 3), dtype=np.int64)
    k = edges.size
    first = edges[1]
    inv_step = (k - 3) / (edges[k - 2] - edges[1])
    lo_in = np.zeros(k + 1, dtype=np.int64)
    hi_in = np.zeros(k + 1, dtype=np.int64)
    lo_no = np.zeros(k + 1, dtype=np.int64)
    hi_no = np.zeros(k + 1, dtype=np.int64)
    total_in = 0
    total_no = 0
    for k_b in range(nb):
        b = pairs[k_b]
        st = _status(s_lo, s_hi, c_lo, c_hi, upper, b, t_min, t_max)
        status[k_b] = st
        if st == 0:
            continue
        w_in = rr
        w_no = rr
        if st == 2:
            w_in, w_no = _sub_weights(s_lo, s_hi, c_lo, c_hi, upper, b, t_min, t_max, offsets, depth, coef, nat,
                                      todo, parts)
            if w_no == 0:
                status[k_b] = 0  # every part proven infeasible: so is the pair
                continue
            if w_in == rr:
                status[k_b] = 1  # every part proven feasible
        # M = -w2 (cos x - sin y)
        u_lo, u_hi = _mul(c_lo, c_hi, upper[0, 7, b], upper[1, 7, b])
        v_lo, v_hi = _mul(s_lo, s_hi, upper[0, 8, b], upper[1, 8, b])
        e_lo = _dn(u_lo - v_hi)
        e_hi = _upr(u_hi - v_lo)
        mm_lo, mm_hi = _mul(-w2_hi, -w2_lo, e_lo, e_hi)
        j_lo = _floor_edge(edges, first, inv_step, mm_lo)  # edges[j_lo] <= M_lo
        j_hi = _ceil_edge(edges, first, inv_step, mm_hi)  # edges[j_hi] >= M_hi
        lo_no[j_lo + 1] += w_no
        hi_no[j_hi + 1] += w_no
        total_no += w_no
        if w_in > 0:
            lo_in[j_lo + 1] += w_in
            hi_in[j_hi + 1] += w_in
            total_in += w_in
    for j in range(k):  # prefix sums: cum[j] = weight with binned end below edges[j]
        lo_in[j + 1] += lo_in[j]
        hi_in[j + 1] += hi_in[j]
        lo_no[j + 1] += lo_no[j]
        hi_no[j + 1] += hi_no[j]
    inner = 0
    outer = 0
    for f in range(in_lo.size):
        a = in_lo[f]
        c = in_hi[f]
        if a <= c and total_in > 0:
            below = lo_in[np.searchsorted(edges, a, side="left")]  # binned M_lo < a
            above = total_in - hi_in[np.searchsorted(edges, c, side="right")]  # binned M_hi > c
            inner += max(total_in - below - above, 0)
        a = out_lo[f]
        c = out_hi[f]
        if a <= c and total_no > 0:
            below = hi_no[np.searchsorted(edges, a, side="left")]  # binned M_hi < a
            above = total_no - lo_no[np.searchsorted(edges, c, side="right")]  # binned M_lo > c
            outer += total_no - below - above
    return inner, outer


@kernel(parallel=True)
def count_rows(s_lo, s_hi, c_lo, c_hi, upper, row_ptr, pairs, status, offsets, depth,  # type: ignore[no-untyped-def]
               t_min, t_max, w2_lo, w2_hi, edges, f_ptr, in_lo, in_hi, out_lo, out_hi, inner, outer):
    """:func:`count_row` for every ``T``: row ``t``'s pairs are ``pairs[row_ptr[t]:row_ptr[t + 1]]``
    (their status the same slice of ``status``), its module 1 intervals (one per box ``F``, or
    per part of a box ``T x F``: a part of ``T`` has the moments of ``T`` and fewer poses)
    ``in_lo[f_ptr[t]:f_ptr[t + 1]]`` etc."""
    for t in prange(s_lo.size):
        a = row_ptr[t]
        b = row_ptr[t + 1]
        f0 = f_ptr[t]
        f1 = f_ptr[t + 1]
        inner[t], outer[t] = count_row(s_lo[t], s_hi[t], c_lo[t], c_hi[t], upper, pairs[a:b], status[a:b],
                                       offsets, depth, t_min, t_max, w2_lo, w2_hi, edges,
                                       in_lo[f0:f1], in_hi[f0:f1], out_lo[f0:f1], out_hi[f0:f1])


@kernel()
def expand_pairs(row_ptr, pairs, status, rank, r1, rr, new_ptr, new_pairs):  # type: ignore[no-untyped-def]
    """The next level's pairs: for each row ``t`` and each of its ``r1`` child rows, the
    ``rr`` children ``rank[b] rr + c`` of every pair ``b`` of row ``t`` not proven infeasible.

    ``new_ptr`` (``n1 r1 + 1``) is filled; ``new_pairs`` must have room for them all.
    """
    n1 = row_ptr.size - 1
    k = 0
    new_ptr[0] = 0
    for t in range(n1):
        for a in range(r1):
            for q in range(row_ptr[t], row_ptr[t + 1]):
                if status[q] != 0:
                    base = rank[pairs[q]] * rr
                    for c in range(rr):
                        new_pairs[k] = base + c
                        k += 1
            new_ptr[t * r1 + a + 1] = k
