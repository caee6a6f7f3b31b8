"""Module 1's moment intervals on parts of boxes: equal to the box's on one part, nested and
holding the pointwise intervals on many."""

from __future__ import annotations

import numpy as np
import pytest

from tdesign.certified.loads import enclose_slopes, lower_ratios, weights
from tdesign.certified.moment_kernel import part_moment_bounds
from tdesign.certified.stack import _edges, _part_offsets, moment_bounds
from tdesign.kernels import design_params
from tdesign.kernels import stack_grid as ks
from tdesign.stack import BUILTIN_STACKS
from tdesign.stack.statics import _scale

S2 = BUILTIN_STACKS["s2"]


def _rows(n: int, count: int, seed: int) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
    d1, d2 = S2.modules
    force = weights((d1.mass, d2.mass), d1.g)
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, n, (2, count))
    lo_e, hi_e = _edges(n)
    rows = enclose_slopes(lambda ct, st, cp, sp: lower_ratios(ct, st, cp, sp, d1, force),
                          lo_e[idx[0]], hi_e[idx[0]], lo_e[idx[1]], hi_e[idx[1]])
    return idx, rows


def _parts(rows: tuple[np.ndarray, ...], n: int, kt: int, kf: int) -> tuple[np.ndarray, ...]:
    out = tuple(np.empty((rows[0].shape[1], kt * kf)) for _ in range(4))
    part_moment_bounds(*rows, _part_offsets(n, kt.bit_length() - 1)[-1, :kt],
                       _part_offsets(n, kf.bit_length() - 1)[-1, :kf], *out)
    return out


@pytest.mark.parametrize("n", [64, 512])
def test_one_part_is_the_box(n: int) -> None:
    """With one part per box the compiled intervals are the vectorised ones, to a few ulps and
    never wider (the part's offsets are exact where the box's were rounded)."""
    _, rows = _rows(n, 400, n)
    got = [g[:, 0] for g in _parts(rows, n, 1, 1)]
    want = moment_bounds(rows[0], rows[1])
    inner, held = want[0] <= want[1], want[2] <= want[3]
    assert ((got[0] <= got[1]) == inner).all()
    assert ((got[2] <= got[3]) == held).all()
    for g, w, m in zip(got, want, (inner, inner, held, held), strict=True):
        np.testing.assert_allclose(g[m], w[m], rtol=1e-12, atol=0.0)
    assert (got[0][inner] <= want[0][inner]).all()
    assert (got[1][inner] >= want[1][inner]).all()
    assert (got[2][held] >= want[2][held]).all()
    assert (got[3][held] <= want[3][held]).all()
    assert inner.sum() > 20
    assert (~held).sum() > 20


def test_parts_nest_in_the_box_and_hold_the_pointwise_intervals() -> None:
    """Each part's inner interval contains the box's, its outer one lies in the box's, and at
    sampled poses of a part the feasible moments (grid kernel, floats) contain its inner
    interval and lie in its outer one."""
    n, kt, kf = 128, 2, 4
    d1, d2 = S2.modules
    idx, rows = _rows(n, 300, 7)
    box = moment_bounds(rows[0], rows[1])
    in_lo, in_hi, out_lo, out_hi = _parts(rows, n, kt, kf)
    inner = box[0] <= box[1]
    assert (in_lo[inner] <= box[0][inner, None]).all()
    assert (in_hi[inner] >= box[1][inner, None]).all()
    held = out_lo <= out_hi
    assert (out_lo[held] >= np.broadcast_to(box[2][:, None], held.shape)[held]).all()
    assert (out_hi[held] <= np.broadcast_to(box[3][:, None], held.shape)[held]).all()
    assert ((in_lo <= in_hi).sum(axis=1) > inner * kt * kf).any()  # parts prove more than the box
    lo_e = _edges(n)[0]
    rng = np.random.default_rng(3)
    force = (d1.mass + d2.mass) * d1.g
    p, s = design_params(d1), _scale(d1)
    for a in range(kt):
        for b in range(kf):
            k = a * kf + b
            u = rng.uniform(0.0, 1.0, (2, idx.shape[1]))
            th = np.pi * (lo_e[idx[0]] + (a + u[0]) * 2.0 / (n * kt))
            ph = np.pi * (lo_e[idx[1]] + (b + u[1]) * 2.0 / (n * kf))
            low, high = np.empty((th.size, 1)), np.empty((th.size, 1))
            well = np.empty((th.size, 1), dtype=np.bool_)
            for q in range(th.size):
                ks.moment_intervals(p, s, np.cos(th[q:q + 1]), np.sin(th[q:q + 1]), np.cos(ph[q:q + 1]),
                                    np.sin(ph[q:q + 1]), force, low[q:q + 1], high[q:q + 1], well[q:q + 1])
            p_lo, p_hi = low[:, 0], high[:, 0]
            ok = in_lo[:, k] <= in_hi[:, k]
            assert (p_lo[ok] <= in_lo[ok, k] + 1e-12).all()
            assert (p_hi[ok] >= in_hi[ok, k] - 1e-12).all()
            feasible = p_lo <= p_hi
            assert (out_lo[feasible, k] <= p_lo[feasible] + 1e-12).all()
            assert (out_hi[feasible, k] >= p_hi[feasible] - 1e-12).all()
