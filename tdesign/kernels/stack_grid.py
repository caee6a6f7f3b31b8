"""Compiled kernels of the static workspace of a two-module stack (the 4-torus).

For ``N = 2`` the load of module 2 depends on ``theta_1`` only (its body's weight rotated
into body 1's frame) and module 1 carries a fixed force, the weight of both bodies, and a
moment ``m_z(theta_1, theta_2, phi_2) = -m_2 g (x_2 - x_1)``. At fixed ``(theta_1, phi_1)``
module 1's tensions are affine in that moment, ``t = t_w + m_z t_u``, so its feasibility is
an interval of moments. The 4-torus is then counted in ``O(n^3)`` pose evaluations and a
sort per ``theta_1``: module 2's states and moments over ``(theta_1, theta_2, phi_2)``
(:func:`upper_states`), module 1's moment intervals over ``(theta_1, phi_1)``
(:func:`moment_intervals`), and per ``(theta_1, phi_1)`` the number of moments inside the
interval (:func:`count_joint`). Every pose evaluation is
:func:`tdesign.kernels.grid.pose_state_wrench`, the single module's closed form.
"""

from __future__ import annotations

import numpy as np
from numba import prange

from tdesign.kernels._jit import kernel
from tdesign.kernels.grid import pose_state_wrench, pose_tensions_wrench


@kernel(inline=True)
def _upper_row(p2, scale2, c1, s1, ct2, st2, cp2, sp2, x2l, y2l, w2, decide, state, moment, counts, i):  # type: ignore[no-untyped-def]
    fx = -w2 * s1[i]
    fy = -w2 * c1[i]
    n2p = cp2.size
    undecided = 0
    for j in range(ct2.size):
        for k in range(n2p):
            v = pose_state_wrench(p2, scale2, ct2[j], st2[j], cp2[k], sp2[k], fx, fy, 0.0, decide)
            q = j * n2p + k
            state[i, q] = v
            undecided += v >> np.uint8(1)
            moment[i, q] = -w2 * (c1[i] * x2l[j, k] - s1[i] * y2l[j, k])
    counts[i] = undecided


@kernel(parallel=True)
def upper_states(p2, scale2, c1, s1, ct2, st2, cp2, sp2, x2l, y2l, w2, decide, state, moment, counts):  # type: ignore[no-untyped-def]
    """Module 2's state and module 1's moment at every ``(theta_1[i], theta_2[j], phi_2[k])``.

    ``state[i, j * n + k]`` (``uint8``, as :func:`tdesign.kernels.grid.pose_state`),
    ``moment[i, j * n + k] = -w2 (cos theta_1 x_2l - sin theta_1 y_2l)`` [N m] with
    ``(x_2l, y_2l)`` module 2's output point in body 1's frame, ``counts[i]`` the UNDECIDED
    poses of row ``i``.
    """
    for i in prange(c1.size):
        _upper_row(p2, scale2, c1, s1, ct2, st2, cp2, sp2, x2l, y2l, w2, decide, state, moment, counts, i)


@kernel()
def upper_states_serial(p2, scale2, c1, s1, ct2, st2, cp2, sp2, x2l, y2l, w2, decide, state, moment, counts):  # type: ignore[no-untyped-def]
    """:func:`upper_states` on one thread."""
    for i in range(c1.size):
        _upper_row(p2, scale2, c1, s1, ct2, st2, cp2, sp2, x2l, y2l, w2, decide, state, moment, counts, i)


@kernel()
def moment_intervals(p1, scale1, ct1, st1, cp1, sp1, force, low, high, well):  # type: ignore[no-untyped-def]
    """Moments ``m_z`` [N m] for which module 1 is feasible at ``(theta_1[i], phi_1[j])``.

    Module 1 carries ``(0, -force, m_z)``; its tensions ``t_w + m_z t_u`` lie in
    ``[t_min, t_max]`` exactly for ``low[i, j] <= m_z <= high[i, j]`` (empty when
    ``low > high``). ``well[i, j]``: ``W_1`` is well conditioned (else the LP decides).
    """
    lo, hi = p1[6], p1[7]
    for i in range(ct1.size):
        for j in range(cp1.size):
            a0, a1, a2, w = pose_tensions_wrench(p1, scale1, ct1[i], st1[i], cp1[j], sp1[j], 0.0, -force, 0.0)
            b0, b1, b2, _ = pose_tensions_wrench(p1, scale1, ct1[i], st1[i], cp1[j], sp1[j], 0.0, 0.0, 1.0)
            m_lo = -np.inf
            m_hi = np.inf
            for c in range(3):
                a = a0 if c == 0 else (a1 if c == 1 else a2)
                b = b0 if c == 0 else (b1 if c == 1 else b2)
                if b > 0.0:
                    m_lo = max(m_lo, (lo - a) / b)
                    m_hi = min(m_hi, (hi - a) / b)
                elif b < 0.0:
                    m_lo = max(m_lo, (hi - a) / b)
                    m_hi = min(m_hi, (lo - a) / b)
                elif not (lo <= a <= hi):
                    m_lo = np.inf
                    m_hi = -np.inf
            if not (m_lo <= m_hi):  # also NaN
                m_lo = np.inf
                m_hi = -np.inf
            low[i, j] = m_lo
            high[i, j] = m_hi
            well[i, j] = w


@kernel(inline=True)
def _count_row(every, upper_sorted, upper_count, low, high, in_all, in_feasible, i):  # type: ignore[no-untyped-def]
    ok = upper_sorted[i, : upper_count[i]]
    row = every[i]
    for j in range(low.shape[1]):
        a = low[i, j]
        b = high[i, j]
        if a <= b:
            in_all[i, j] = np.searchsorted(row, b, side="right") - np.searchsorted(row, a, side="left")
            in_feasible[i, j] = np.searchsorted(ok, b, side="right") - np.searchsorted(ok, a, side="left")
        else:
            in_all[i, j] = 0
            in_feasible[i, j] = 0


@kernel(parallel=True)
def count_joint(every, upper_sorted, upper_count, low, high, in_all, in_feasible):  # type: ignore[no-untyped-def]
    """Per ``(theta_1[i], phi_1[j])``: moments of row ``i`` inside module 1's interval.

    ``every[i]``: row ``i``'s moments sorted; ``upper_sorted[i, :upper_count[i]]`` those
    where module 2 is feasible, sorted (numpy sorts the rows: numba's sort is far slower).
    ``in_all`` counts among every ``(theta_2, phi_2)``, ``in_feasible`` among the
    module-2-feasible ones, so ``sum(in_feasible)`` is the feasible poses of the 4-torus.
    """
    for i in prange(every.shape[0]):
        _count_row(every, upper_sorted, upper_count, low, high, in_all, in_feasible, i)


@kernel()
def count_joint_serial(every, upper_sorted, upper_count, low, high, in_all, in_feasible):  # type: ignore[no-untyped-def]
    """:func:`count_joint` on one thread."""
    for i in range(every.shape[0]):
        _count_row(every, upper_sorted, upper_count, low, high, in_all, in_feasible, i)


@kernel()
def brute_force_states(p1, scale1, p2, scale2, theta1, phi1, theta2, phi2, x2l, y2l, force, w2, state):  # type: ignore[no-untyped-def]
    """Every pose of the 4-torus evaluated on its own (tests): ``state[i, j, k, l]`` of
    module 1 at ``(theta1[i], phi1[j])`` times 2 plus module 2's at ``(theta2[k], phi2[l])``."""
    for i in range(theta1.size):
        c1 = np.cos(theta1[i])
        s1 = np.sin(theta1[i])
        for j in range(phi1.size):
            cp1 = np.cos(phi1[j])
            sp1 = np.sin(phi1[j])
            for k in range(theta2.size):
                for m in range(phi2.size):
                    mz = -w2 * (c1 * x2l[k, m] - s1 * y2l[k, m])
                    v1 = pose_state_wrench(p1, scale1, c1, s1, cp1, sp1, 0.0, -force, mz, True)
                    v2 = pose_state_wrench(p2, scale2, np.cos(theta2[k]), np.sin(theta2[k]),
                                           np.cos(phi2[m]), np.sin(phi2[m]), -w2 * s1, -w2 * c1, 0.0, True)
                    state[i, j, k, m] = v1 * 2 + v2


@kernel(inline=True)
def _tip_row(p2, scale2, x, y, cand_c1, cand_s1, cand_theta1, cand_x1, cand_y1, cand_low, cand_high, cand_flag,  # type: ignore[no-untyped-def]
             w2, bins, flag_grid, mask, flags, a):
    """Row ``a`` of the tip map of a two-module stack: every cell centre ``(x[a], y[b])``."""
    h0, h1, l0 = p2[2], p2[3], p2[4]
    two_pi = 2.0 * np.pi
    nf = flag_grid.shape[0]
    # module 1's moment -w2 (x - x_1) is the same along the row: keep the candidates it admits
    keep = np.empty(cand_c1.size, dtype=np.int64)
    kept = 0
    for c in range(cand_c1.size):
        mz = -w2 * (x[a] - cand_x1[c])
        if cand_low[c] <= mz <= cand_high[c]:
            keep[kept] = c
            kept += 1
    for b in range(y.size):
        bits = np.uint64(0)
        fl = np.uint8(3)
        for e in range(kept):
            c = keep[e]
            # the tip in body 1's frame, relative to module 2's C0
            dx = x[a] - cand_x1[c]
            dy = y[b] - cand_y1[c]
            qx = cand_c1[c] * dx + cand_s1[c] * dy
            qy = -cand_s1[c] * dx + cand_c1[c] * dy
            ex = qx
            ey = qy - h0
            r2 = ex * ex + ey * ey
            r = np.sqrt(r2)
            if r > l0 + h1 or r < abs(l0 - h1) or r == 0.0:
                continue
            along = (l0 * l0 - h1 * h1 + r2) / (2.0 * r)
            across = np.sqrt(max(l0 * l0 - along * along, 0.0))
            ux = ex / r
            uy = ey / r
            for sign in (1.0, -1.0):
                c1x = along * ux - sign * across * uy  # C1 - C0
                c1y = along * uy + sign * across * ux
                cp = c1x / l0
                sp = c1y / l0
                st = -(qx - c1x) / h1
                ct = (qy - h0 - c1y) / h1
                v = pose_state_wrench(p2, scale2, ct, st, cp, sp, -w2 * cand_s1[c], -w2 * cand_c1[c], 0.0, True)
                if v == 1:
                    theta2 = np.arctan2(st, ct)
                    phi2 = np.arctan2(sp, cp)
                    o = (cand_theta1[c] + theta2) % two_pi
                    bit = min(int(o * (bins / two_pi)), bins - 1)
                    bits |= np.uint64(1) << np.uint64(bit)
                    k = int(np.floor((theta2 + np.pi) * (nf / two_pi))) % nf
                    m = int(np.floor((phi2 + np.pi) * (nf / two_pi))) % nf
                    fl &= cand_flag[c] | flag_grid[k, m]
        mask[a, b] = bits
        flags[a, b] = fl if bits != 0 else np.uint8(0)


@kernel(parallel=True)
def tip_map_two(p2, scale2, x, y, cand_c1, cand_s1, cand_theta1, cand_x1, cand_y1, cand_low, cand_high,  # type: ignore[no-untyped-def]
                cand_flag, w2, bins, flag_grid, mask, flags):
    """Tip map of a two-module stack, decided at every cell centre ``X``.

    For each candidate ``(theta_1, phi_1)`` of module 1 (a non-empty moment interval,
    :func:`moment_intervals`), module 2 must put its output point at ``X``: both branches
    of its inverse (the circles of radii ``l0`` about ``C0`` and ``h1`` about the target),
    then module 2 feasible under its load (closed form) and module 1's moment
    ``-w2 (X_x - P_1x)`` in its interval. ``mask[a, b]``: orientation bits of the feasible
    configurations, ``flags[a, b]``: their singularity flags (module 1's per candidate,
    module 2's from ``flag_grid`` at its angles).
    """
    for a in prange(x.size):
        _tip_row(p2, scale2, x, y, cand_c1, cand_s1, cand_theta1, cand_x1, cand_y1, cand_low, cand_high,
                 cand_flag, w2, bins, flag_grid, mask, flags, a)


@kernel()
def orientation_spans(mask, bins, width, out):  # type: ignore[no-untyped-def]
    """Span of the orientations of each cell from its bit mask of ``bins`` bins [rad].

    The smallest arc holding every occupied bin: ``(bins - gap - 1) width`` with ``gap``
    the longest circular run of empty bins (the midpoint of the true span's range, which
    is known to within one bin ``width``); NaN for a cell without a bit.
    """
    for a in range(mask.shape[0]):
        for b in range(mask.shape[1]):
            v = mask[a, b]
            if v == 0:
                out[a, b] = np.nan
                continue
            best = 0
            run = 0
            # two turns of the circle find the longest circular run
            for r in range(2 * bins):
                bit = (v >> np.uint64(r % bins)) & np.uint64(1)
                if bit == 0:
                    run += 1
                    if run > best:
                        best = run
                else:
                    run = 0
            best = min(best, bins - 1)
            out[a, b] = (bins - best - 1) * width


@kernel()
def bin_tips(x, y, orientation, flag, x0, y0, inv_cell, bins, mask, flags):  # type: ignore[no-untyped-def]
    """Bin flat tips ``(x, y)`` with their orientations into the cells of a map; a cell's flags
    are those every tip binned there has (AND)."""
    m = mask.shape[0]
    two_pi = 2.0 * np.pi
    for r in range(x.size):
        ca = int(np.floor((x[r] - x0) * inv_cell))
        cb = int(np.floor((y[r] - y0) * inv_cell))
        if ca < 0 or cb < 0 or ca >= m or cb >= m:
            continue
        o = orientation[r] % two_pi
        bit = min(int(o * (bins / two_pi)), bins - 1)
        flags[ca, cb] = flag[r] if mask[ca, cb] == 0 else flags[ca, cb] & flag[r]
        mask[ca, cb] |= np.uint64(1) << np.uint64(bit)
