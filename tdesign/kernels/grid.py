"""Closed-form static feasibility of poses given by the cosines and sines of their angles.

Cramer's rule on unnormalised cable vectors ``v_i = fixed_i - moving_i``: with
``s_i = t_i / L_i`` the balance is ``[v_i; r_i x v_i] s = (0, m g, 0)``, solved with the
2x2 minors of the force-x and moment rows; ``t_i = L_i s_i`` (``L_0 = l0``). A pose is
*well conditioned* when ``|det| > scale l0 L_1 L_2`` (``scale`` from
:data:`tdesign.workspace.CONDITION_THRESHOLD`); elsewhere the LP decides.

Every kernel writes a state per pose, :data:`INFEASIBLE`, :data:`FEASIBLE` or
:data:`UNDECIDED` (for the LP), straight into a ``uint8`` array: no per-pose temporaries.
The operations are those of the numpy kernel they replace, in the same order, so the
feasible set is the same bit for bit.
"""

from __future__ import annotations

import numpy as np
from numba import prange

from tdesign.kernels._jit import kernel

INFEASIBLE, FEASIBLE, UNDECIDED = 0, 1, 2



@kernel(inline=True)
def pose_columns(p, ct, st, cp, sp):  # type: ignore[no-untyped-def]
    """Unnormalised columns ``(v_i, r_i x v_i)`` of ``W`` at one pose and their minors.

    Returns ``(v0y, v1y, v2y, v0x, v1x, v2x, m0, m1, m2, minor0, minor1, minor2, det, len1,
    len2)``: ``minor_i`` the 2x2 minors of the force-x and moment rows without column ``i``,
    ``det`` the determinant of the unnormalised matrix, ``len_i`` the lateral cable lengths.
    The one place of this arithmetic: :func:`pose_state` (the weight alone) and
    :func:`pose_tensions_wrench` (any load) share it.
    """
    b0h = p[0] / 2.0
    b1h = p[1] / 2.0
    h0, h1, l0 = p[2], p[3], p[4]
    v0x = -l0 * cp
    v0y = -l0 * sp
    vy_phi = -h0 - l0 * sp
    bc = b1h * ct
    bs = b1h * st
    v1x = (-b0h - l0 * cp) + (h1 * st + bc)
    v2x = (b0h - l0 * cp) + (h1 * st - bc)
    v1y = vy_phi + (bs - h1 * ct)
    v2y = vy_phi - (bs + h1 * ct)
    m1 = bs * v1x - bc * v1y
    m2 = bc * v2y - bs * v2x
    m0 = ((-h1 * l0) * ct) * cp + ((-h1 * l0) * st) * sp
    minor0 = v1x * m2 - v2x * m1
    minor1 = v0x * m2 - v2x * m0
    minor2 = v0x * m1 - v1x * m0
    det = (v1y * minor1 - v0y * minor0) - v2y * minor2
    len1 = np.sqrt(v1x * v1x + v1y * v1y)
    len2 = np.sqrt(v2x * v2x + v2y * v2y)
    return v0y, v1y, v2y, v0x, v1x, v2x, m0, m1, m2, minor0, minor1, minor2, det, len1, len2


@kernel(inline=True)
def pose_state(p, scale, ct, st, cp, sp, decide):  # type: ignore[no-untyped-def]
    """State of one pose; ``decide`` True: closed form everywhere (never UNDECIDED)."""
    l0, mg, lo, hi = p[4], p[5], p[6], p[7]
    cols = pose_columns(p, ct, st, cp, sp)
    minor0, minor1, minor2, det, len1, len2 = cols[9], cols[10], cols[11], cols[12], cols[13], cols[14]
    well = np.abs(det) > (len1 * len2) * (scale * l0)
    inv = mg / det
    t0 = (minor0 * inv) * (-l0)
    t1 = (minor1 * inv) * len1
    t2 = -((minor2 * inv) * len2)
    ok = (t0 >= lo) & (t0 <= hi) & (t1 >= lo) & (t1 <= hi) & (t2 >= lo) & (t2 <= hi)
    # branch-free, so that the loops over poses vectorise
    undec = np.uint8(not (well or decide))
    return np.uint8(ok) * (np.uint8(1) - undec) + np.uint8(UNDECIDED) * undec


@kernel(inline=True)
def pose_tensions_wrench(p, scale, ct, st, cp, sp, fx, fy, mz):  # type: ignore[no-untyped-def]
    """Tensions ``(t0, t1, t2)`` [N] balancing a load ``G = (fx, fy, mz)`` at P, and ``well``.

    ``W t + G = 0`` by Cramer's rule on :func:`pose_columns`. The weight's part is computed
    exactly as in :func:`pose_state` and the others are added to it, so the load
    ``(0, -m g, 0)`` gives the single module's tensions bit for bit.
    """
    l0 = p[4]
    (v0y, v1y, v2y, v0x, v1x, v2x, m0, m1, m2,
     minor0, minor1, minor2, det, len1, len2) = pose_columns(p, ct, st, cp, sp)
    well = np.abs(det) > (len1 * len2) * (scale * l0)
    inv = -fy / det
    inv_x = -fx / det
    inv_m = -mz / det
    # cofactors of the force-x row and of the moment row
    extra0 = (v1y * m2 - v2y * m1) * inv_x + (v1x * v2y - v2x * v1y) * inv_m
    extra1 = (v2y * m0 - v0y * m2) * inv_x + (v2x * v0y - v0x * v2y) * inv_m
    extra2 = (v0y * m1 - v1y * m0) * inv_x + (v0x * v1y - v1x * v0y) * inv_m
    t0 = (minor0 * inv - extra0) * (-l0)
    t1 = (minor1 * inv + extra1) * len1
    t2 = -((minor2 * inv - extra2) * len2)
    return t0, t1, t2, well


@kernel(inline=True)
def pose_state_wrench(p, scale, ct, st, cp, sp, fx, fy, mz, decide):  # type: ignore[no-untyped-def]
    """:func:`pose_state` under a load ``(fx, fy, mz)`` [N, N, N m] instead of the weight."""
    lo, hi = p[6], p[7]
    t0, t1, t2, well = pose_tensions_wrench(p, scale, ct, st, cp, sp, fx, fy, mz)
    ok = (t0 >= lo) & (t0 <= hi) & (t1 >= lo) & (t1 <= hi) & (t2 >= lo) & (t2 <= hi)
    undec = np.uint8(not (well or decide))
    return np.uint8(ok) * (np.uint8(1) - undec) + np.uint8(UNDECIDED) * undec


@kernel(inline=True)
def _grid_row(p, scale, ct, st, cp, sp, decide, mirror, state, antagonistic, counts, i):  # type: ignore[no-untyped-def]
    """Row ``i`` of a grid: theta rows ``(ct, st)``, phi columns ``(cp, sp)``.

    ``counts[i]``: UNDECIDED poses in the row. With ``mirror`` (an even square grid on one
    axis) every value is also written to its mirror image, cell ``(n-1-i, n/2-1-j mod n)``
    (see :func:`tdesign.workspace.classify_grid`): the image of a row is that row stored
    backwards from two offsets, so it costs a write per cell and no second pass.
    """
    b1h = p[1] / 2.0
    h0, h1, l0 = p[2], p[3], p[4]
    c = ct[i]
    s = st[i]
    arm = b1h * np.abs(s)
    m = cp.size
    half = m // 2
    undecided = 0
    for j in range(m):
        v = pose_state(p, scale, c, s, cp[j], sp[j], decide)
        state[i, j] = v
        undecided += v >> np.uint8(1)
        antagonistic[i, j] = ((h0 + l0 * sp[j]) + h1 * c) > arm
    if mirror:  # while the row is in cache
        image = ct.size - 1 - i
        for j in range(half):
            state[image, half - 1 - j] = state[i, j]
            antagonistic[image, half - 1 - j] = antagonistic[i, j]
        for j in range(half, m):
            state[image, m + half - 1 - j] = state[i, j]
            antagonistic[image, m + half - 1 - j] = antagonistic[i, j]
    counts[i] = undecided
    if mirror:
        counts[ct.size - 1 - i] = undecided


# Each parallel kernel has a serial twin: a separate function (numba's cache tells
# functions apart by name and line, not by their ``parallel`` flag).


@kernel(parallel=True)
def grid_rows(p, scale, ct, st, cp, sp, first_row, decide, mirror, state, antagonistic, counts):  # type: ignore[no-untyped-def]
    """:func:`_grid_row` for the rows ``first_row..``, in parallel."""
    for i in prange(first_row, ct.size):
        _grid_row(p, scale, ct, st, cp, sp, decide, mirror, state, antagonistic, counts, i)


@kernel()
def grid_rows_serial(p, scale, ct, st, cp, sp, first_row, decide, mirror, state, antagonistic, counts):  # type: ignore[no-untyped-def]
    """:func:`_grid_row` for the rows ``first_row..``."""
    for i in range(first_row, ct.size):
        _grid_row(p, scale, ct, st, cp, sp, decide, mirror, state, antagonistic, counts, i)


@kernel()
def flat_states(p, scale, ct, st, cp, sp, decide, state):  # type: ignore[no-untyped-def]
    """State of arbitrary poses, flat arrays; NaN cosines (no pose) give INFEASIBLE."""
    for k in range(ct.size):
        if np.isfinite(ct[k]) and np.isfinite(cp[k]):
            state[k] = pose_state(p, scale, ct[k], st[k], cp[k], sp[k], decide)
        else:
            state[k] = INFEASIBLE


@kernel()
def flat_states_wrench(p, scale, ct, st, cp, sp, fx, fy, mz, decide, state):  # type: ignore[no-untyped-def]
    """:func:`flat_states` with a load ``(fx[k], fy[k], mz[k])`` per pose."""
    for k in range(ct.size):
        if np.isfinite(ct[k]) and np.isfinite(cp[k]):
            state[k] = pose_state_wrench(p, scale, ct[k], st[k], cp[k], sp[k], fx[k], fy[k], mz[k], decide)
        else:
            state[k] = INFEASIBLE


@kernel()
def flat_tensions_wrench(p, scale, ct, st, cp, sp, fx, fy, mz, tensions, well):  # type: ignore[no-untyped-def]
    """Tensions ``(n, 3)`` [N] and ``well`` of flat poses, a load per pose."""
    for k in range(ct.size):
        t0, t1, t2, w = pose_tensions_wrench(p, scale, ct[k], st[k], cp[k], sp[k], fx[k], fy[k], mz[k])
        tensions[k, 0] = t0
        tensions[k, 1] = t1
        tensions[k, 2] = t2
        well[k] = w


@kernel()
def undecided(state, counts):  # type: ignore[no-untyped-def]
    """Flat indices of the UNDECIDED entries of a state array of rows, ``counts`` per row."""
    out = np.empty(counts.sum(), dtype=np.int64)
    k = 0
    for i in range(state.shape[0]):
        if counts[i] == 0:
            continue
        for j in range(state.shape[1]):
            if state[i, j] == UNDECIDED:
                out[k] = i * state.shape[1] + j
                k += 1
    return out[:k]
