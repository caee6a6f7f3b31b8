"""Static workspace in the plane of P: inverse of Eq 1 and the closed form, per grid point.

For each point of an ``x`` by ``y`` grid both assembly branches are found as cosines and
sines (the operations of :func:`tdesign.geometry.inverse_trig`, in the same order) and
classified by :func:`tdesign.kernels.grid.pose_state`. One ``uint8`` code per point holds
the bits :data:`REACHABLE`, and per branch ``b`` the bits ``FEAS << b``, ``UNDEC << b``
(for the LP) and ``NARROW << b`` (set by the caller from the joint regions), so the grid
costs one byte a point while it is built.
"""

from __future__ import annotations

import numpy as np
from numba import prange

from tdesign.kernels._jit import kernel
from tdesign.kernels.grid import FEASIBLE, UNDECIDED, pose_state

REACHABLE, FEAS, UNDEC, NARROW = 1, 2, 8, 32



@kernel(inline=True)
def branch_trig(p, px, py, branch):  # type: ignore[no-untyped-def]
    """``(ok, cos theta, sin theta, cos phi, sin phi)`` of one branch at P = (px, py)."""
    h0, h1, l0 = p[2], p[3], p[4]
    sign = 1.0 if branch == 0 else -1.0
    dx = px
    dy = py - h0
    d2 = dx * dx + dy * dy
    d = np.sqrt(d2)
    ok = (d >= abs(l0 - h1) * (1 - 1e-12)) and (d <= (l0 + h1) * (1 + 1e-12)) and (d > 0)
    if not ok:
        return False, np.nan, np.nan, np.nan, np.nan
    a = (l0 * l0 - h1 * h1 + d2) / (2.0 * d)
    hgt = np.sqrt(max(l0 * l0 - a * a, 0.0))
    ex = dx / d
    ey = dy / d
    c1x = a * ex - (sign * hgt) * ey
    c1y = a * ey + (sign * hgt) * ex
    return True, (dy - c1y) / h1, -(dx - c1x) / h1, c1x / l0, c1y / l0


@kernel(inline=True)
def _code_row(p, scale, x, y, decide, code, i):  # type: ignore[no-untyped-def]
    """Codes of row ``i`` of the ``(x, y)`` grid.

    Two passes over the row: the inverse kinematics of both branches into a scratch row
    (branchy), then the closed form on all of them in one loop without branches (it
    vectorises); a branch outside the annulus gets state INFEASIBLE and no REACHABLE bit.
    """
    m = y.size
    ok = np.empty(2 * m, dtype=np.bool_)
    ct = np.empty(2 * m)
    st = np.empty(2 * m)
    cp = np.empty(2 * m)
    sp = np.empty(2 * m)
    for j in range(m):
        for b in range(2):
            k = 2 * j + b
            ok[k], ct[k], st[k], cp[k], sp[k] = branch_trig(p, x[i], y[j], b)
    state = np.empty(2 * m, dtype=np.uint8)
    for k in range(2 * m):
        state[k] = pose_state(p, scale, ct[k], st[k], cp[k], sp[k], decide)
    for j in range(m):
        c = 0
        for b in range(2):
            k = 2 * j + b
            if not ok[k]:
                continue
            c |= REACHABLE
            s = state[k]
            if s == FEASIBLE:
                c |= FEAS << b
            elif s == UNDECIDED:
                c |= UNDEC << b
        code[i, j] = c


@kernel(parallel=True)
def codes(p, scale, x, y, first_row, decide, code):  # type: ignore[no-untyped-def]
    """Codes of the rows ``first_row..``, in parallel (a separate twin for the cache)."""
    for i in prange(first_row, x.size):
        _code_row(p, scale, x, y, decide, code, i)


@kernel()
def codes_serial(p, scale, x, y, first_row, decide, code):  # type: ignore[no-untyped-def]
    """Codes of the rows ``first_row..``."""
    for i in range(first_row, x.size):
        _code_row(p, scale, x, y, decide, code, i)


@kernel()
def branches(code, first_row, last_row, bit):  # type: ignore[no-untyped-def]
    """``(i, j, branch)`` of every branch of the rows ``first_row..last_row-1`` whose code has
    ``bit << branch``, shape ``(k, 3)``."""
    count = 0
    for i in range(first_row, last_row):
        for j in range(code.shape[1]):
            for b in range(2):
                if code[i, j] & (bit << b):
                    count += 1
    out = np.empty((count, 3), dtype=np.int64)
    count = 0
    for i in range(first_row, last_row):
        for j in range(code.shape[1]):
            for b in range(2):
                if code[i, j] & (bit << b):
                    out[count, 0] = i
                    out[count, 1] = j
                    out[count, 2] = b
                    count += 1
    return out


@kernel()
def branch_cos_sin(p, x, y, where, out):  # type: ignore[no-untyped-def]
    """``cos theta, sin theta, cos phi, sin phi`` of the branches ``where[k] = (i, j, b)`` at
    P = (x[i], y[j]), into the rows of ``out`` ``(4, k)`` (NaN outside the annulus)."""
    for k in range(where.shape[0]):
        _, out[0, k], out[1, k], out[2, k], out[3, k] = branch_trig(p, x[where[k, 0]], y[where[k, 1]], where[k, 2])


@kernel(inline=True)
def _finish_row(code, narrow, reachable, i):  # type: ignore[no-untyped-def]
    for j in range(code.shape[1]):
        c = code[i, j]
        f0 = (c & FEAS) != 0
        f1 = (c & (FEAS << 1)) != 0
        narrow[i, j] = (f0 and (c & NARROW) != 0) or (f1 and (c & (NARROW << 1)) != 0)
        reachable[i, j] = (c & REACHABLE) != 0
        code[i, j] = 1 if (f0 or f1) else 0


@kernel(inline=True)
def _mirror_row(code, narrow, reachable, i):  # type: ignore[no-untyped-def]
    src = code.shape[0] - 1 - i
    for j in range(code.shape[1]):
        code[i, j] = code[src, j]
        narrow[i, j] = narrow[src, j]
        reachable[i, j] = reachable[src, j]


@kernel(parallel=True)
def finish(code, first_row, narrow, reachable):  # type: ignore[no-untyped-def]
    """Split the codes: ``narrow``, ``reachable``, and ``code`` itself becomes 0/1 feasible.

    Rows below ``first_row`` are the mirror images ``n-1-i`` of the computed ones.
    """
    for i in prange(first_row, code.shape[0]):
        _finish_row(code, narrow, reachable, i)
    for i in prange(first_row):
        _mirror_row(code, narrow, reachable, i)


@kernel()
def finish_serial(code, first_row, narrow, reachable):  # type: ignore[no-untyped-def]
    """:func:`finish` on one thread."""
    for i in range(first_row, code.shape[0]):
        _finish_row(code, narrow, reachable, i)
    for i in range(first_row):
        _mirror_row(code, narrow, reachable, i)
