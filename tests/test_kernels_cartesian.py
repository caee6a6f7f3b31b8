"""The Cartesian kernels (tdesign/kernels/cartesian.py) at the edges of their contracts.

Small enough to run uncompiled: ``make mutation`` mutates the kernel as plain Python
(``NUMBA_DISABLE_JIT=1``) against this file and tests/test_kernels_plain.py.
"""

from __future__ import annotations

import numpy as np

from tdesign.design import BUILTIN_DESIGNS
from tdesign.geometry import inverse_trig
from tdesign.kernels import cartesian as kc
from tdesign.kernels import design_params

FIG5 = BUILTIN_DESIGNS["fig5"]


def test_branch_trig_is_inverse_trig_branch_by_branch_bit_for_bit() -> None:
    p = design_params(FIG5)
    rng = np.random.default_rng(3)
    r = FIG5.l0 + FIG5.h1
    x = rng.uniform(-1.1 * r, 1.1 * r, 200)
    y = FIG5.h0 + rng.uniform(-1.1 * r, 1.1 * r, 200)
    ct, st, cp, sp, valid = inverse_trig(FIG5, x, y)
    assert valid.any()
    assert (~valid).any()
    for k in range(x.size):
        for b in (0, 1):
            ok, *trig = kc.branch_trig(p, x[k], y[k], b)
            assert ok == valid[k, b]
            want = [ct[k, b], st[k, b], cp[k, b], sp[k, b]]
            assert np.array_equal(trig, want, equal_nan=True), (k, b)


def test_the_annulus_includes_its_rims_to_a_relative_1e_12() -> None:
    """Points on the vertical through the base pivot (h0 = 0 here, so that the distance is
    the coordinate itself, bit for bit) at the rims of the annulus, with its relative slack."""
    p = np.array(design_params(FIG5))
    p[2] = 0.0  # h0
    l0, h1 = p[4], p[3]
    inner, outer = abs(l0 - h1) * (1 - 1e-12), (l0 + h1) * (1 + 1e-12)
    for d, inside in ((inner, True), (np.nextafter(inner, 0.0), False), (outer, True),
                      (np.nextafter(outer, np.inf), False), (0.5 * (inner + outer), True)):
        for b in (0, 1):
            assert kc.branch_trig(p, 0.0, d, b)[0] == inside, (d, b)
    p[3] = p[4]  # h1 = l0: the inner rim is the pivot itself, where no direction is defined
    assert not kc.branch_trig(p, 0.0, 0.0, 0)[0]
    assert kc.branch_trig(p, 0.0, 1e-3 * l0, 0)[0]


def test_codes_mark_undecided_branches_unless_told_to_decide() -> None:
    """With a conditioning threshold no pose meets, every reachable branch is UNDECIDED, or
    decided by the closed form when ``decide`` is set (the same bits as with a threshold every
    pose meets)."""
    p = design_params(FIG5)
    n = 12
    r = FIG5.l0 + FIG5.h1
    x = np.linspace(-r, r, n)
    y = FIG5.h0 + np.linspace(-r, r, n)
    for kernel in (kc.codes, kc.codes_serial):
        closed = np.zeros((n, n), dtype=np.uint8)
        kernel(p, 0.0, x, y, 0, False, closed)
        assert (closed & kc.REACHABLE).any()
        assert (closed & (kc.FEAS | kc.FEAS << 1)).any()
        assert not (closed & (kc.UNDEC | kc.UNDEC << 1)).any()
        undecided = np.zeros((n, n), dtype=np.uint8)
        kernel(p, 1e12, x, y, 0, False, undecided)
        decided = np.zeros((n, n), dtype=np.uint8)
        kernel(p, 1e12, x, y, 0, True, decided)
        assert np.array_equal(decided, closed)
        for b in (0, 1):
            ok = np.array([[kc.branch_trig(p, xi, yj, b)[0] for yj in y] for xi in x])
            assert np.array_equal((undecided & (kc.UNDEC << b)) != 0, ok)
        assert not (undecided & (kc.FEAS | kc.FEAS << 1)).any()
        assert np.array_equal(undecided & kc.REACHABLE, closed & kc.REACHABLE)
        # rows from first_row on only
        part = np.full((n, n), 255, dtype=np.uint8)
        kernel(p, 0.0, x, y, 5, False, part)
        assert np.array_equal(part[5:], closed[5:])
        assert (part[:5] == 255).all()
