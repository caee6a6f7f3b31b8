"""Certified share of a stack's 4-torus: enclosures hold, boxes agree with the grid, bounds hold."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from tdesign.certified import certified_workspace
from tdesign.certified.loads import enclose_functions, lower_ratios, lower_rows, upper_rows, weights
from tdesign.certified.stack import (
    _edges,
    _level,
    _part_offsets,
    certified_stack,
    grid_share_error,
    moment_bounds,
)
from tdesign.certified.stack_kernel import count_rows, pair_parts
from tdesign.certified.trig import cos_sin_pi_box
from tdesign.cli import app
from tdesign.design import BUILTIN_DESIGNS
from tdesign.kernels import design_params
from tdesign.kernels import stack_grid as ks
from tdesign.stack import BUILTIN_STACKS, Stack
from tdesign.stack.statics import _scale, module_feasibility, module_tensions

S2 = BUILTIN_STACKS["s2"]
FAST = ((32, 32, 32), (64, 64, 64), (128, 128, 128))
runner = CliRunner()


def _float_interval(design, theta1: np.ndarray, phi1: np.ndarray, force: float) -> tuple[np.ndarray, np.ndarray]:
    """Module 1's feasible moments at poses, by the grid kernel (floats)."""
    low = np.empty((theta1.size, 1))
    high = np.empty((theta1.size, 1))
    well = np.empty((theta1.size, 1), dtype=np.bool_)
    out_lo, out_hi = np.empty(theta1.size), np.empty(theta1.size)
    for k in range(theta1.size):
        ks.moment_intervals(design_params(design), _scale(design), np.cos(theta1[k:k + 1]), np.sin(theta1[k:k + 1]),
                            np.cos(phi1[k:k + 1]), np.sin(phi1[k:k + 1]), force, low[k:k + 1], high[k:k + 1],
                            well[k:k + 1])
        out_lo[k], out_hi[k] = low[k, 0], high[k, 0]
    return out_lo, out_hi


def test_upper_and_lower_rows_give_the_stack_tensions() -> None:
    """At degenerate boxes the rows reproduce every module's closed-form tensions."""
    d1, d2 = S2.modules
    w2 = d2.mass * d2.g
    weight, force = weights((d2.mass,), d2.g), weights((d1.mass, d2.mass), d1.g)
    rng = np.random.default_rng(3)
    f = rng.uniform(-1.0, 1.0, (4, 40))
    t = module_tensions(S2, np.pi * f[[0, 2]].T, np.pi * f[[1, 3]].T)[0]
    lo, hi = enclose_functions(lambda ct, st, cp, sp: upper_rows(ct, st, cp, sp, d2, weight), f[2], f[2], f[3], f[3])
    m = 0.5 * (lo + hi)
    s1, c1 = np.sin(np.pi * f[0]), np.cos(np.pi * f[0])
    np.testing.assert_allclose(((s1 * m[1:4] + c1 * m[4:7]) / m[0]).T, t[:, 1], rtol=1e-9, atol=1e-9)
    moment = -w2 * (c1 * m[7] - s1 * m[8])
    lo, hi = enclose_functions(lambda ct, st, cp, sp: lower_rows(ct, st, cp, sp, d1, force), f[0], f[0], f[1], f[1])
    m = 0.5 * (lo + hi)
    np.testing.assert_allclose(((m[1:4] - moment * m[7:10]) / m[0]).T + d1.t_min, t[:, 0], rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("n", [64, 256])
def test_moment_bounds_nest_the_pointwise_intervals(n: int) -> None:
    """Inner interval inside module 1's feasible moments at every sampled pose of the box,
    every feasible moment inside the outer interval."""
    d1, d2 = S2.modules
    force = (d1.mass + d2.mass) * d1.g
    load = weights((d1.mass, d2.mass), d1.g)
    rng = np.random.default_rng(n)
    idx = rng.integers(0, n, (2, 300))
    lo_e, hi_e = _edges(n)
    lo, hi = enclose_functions(lambda ct, st, cp, sp: lower_ratios(ct, st, cp, sp, d1, load),
                               lo_e[idx[0]], hi_e[idx[0]], lo_e[idx[1]], hi_e[idx[1]])
    in_lo, in_hi, out_lo, out_hi = moment_bounds(lo, hi)
    plain = moment_bounds(lo[:10], hi[:10])  # without the tight moments: nested in the above
    inner = plain[0] <= plain[1]
    assert (in_lo[inner] <= plain[0][inner]).all()
    assert (in_hi[inner] >= plain[1][inner]).all()
    assert (out_lo >= plain[2]).all()
    assert (out_hi <= plain[3]).all()
    assert (in_lo <= in_hi).sum() > 20  # some boxes prove an interval
    assert (out_lo > out_hi).sum() > 20  # some boxes are proven infeasible for every moment
    for _ in range(4):
        u = rng.uniform(0.0, 1.0, (2, idx.shape[1]))
        th = np.pi * (lo_e[idx[0]] + u[0] * (2.0 / n))
        ph = np.pi * (lo_e[idx[1]] + u[1] * (2.0 / n))
        p_lo, p_hi = _float_interval(d1, th, ph, force)
        inner = in_lo <= in_hi
        assert (p_lo[inner] <= in_lo[inner] + 1e-12).all()
        assert (p_hi[inner] >= in_hi[inner] - 1e-12).all()
        held = p_lo <= p_hi
        assert (out_lo[held] <= p_lo[held] + 1e-12).all()
        assert (out_hi[held] >= p_hi[held] - 1e-12).all()


def _upper_level(n1: int, n2: int, depth: int = 0) -> tuple:
    """Module 2 on every pair of ``n1`` rows and ``n2^2`` boxes, module 1 holding every moment."""
    from tdesign.certified.stack import _enclose_upper

    d2 = S2.modules[1]
    w2 = weights((d2.mass,), d2.g)
    t_lo, t_hi = _edges(n1)
    b_lo, b_hi = _edges(n2)
    g0, g1 = (a.ravel() for a in np.meshgrid(b_lo, b_lo, indexing="ij"))
    h0, h1 = (a.ravel() for a in np.meshgrid(b_hi, b_hi, indexing="ij"))
    upper = _enclose_upper(d2, w2, g0, h0, g1, h1)
    c, s = cos_sin_pi_box(t_lo, t_hi)
    m = n2 * n2
    row_ptr = np.arange(n1 + 1, dtype=np.int64) * m
    pairs = np.tile(np.arange(m, dtype=np.int32), n1)
    status = np.zeros(n1 * m, dtype=np.uint8)
    wide = np.full(n1, -np.inf), np.full(n1, np.inf)
    edges = np.concatenate([[-np.inf], np.linspace(-1.0, 1.0, 65), [np.inf]])
    inner, outer = np.zeros(n1, dtype=np.int64), np.zeros(n1, dtype=np.int64)
    count_rows(s.lo, s.hi, c.lo, c.hi, upper, row_ptr, pairs, status, _part_offsets(n2, depth), depth, d2.t_min,
               d2.t_max, float(w2.lo), float(w2.hi), edges, np.arange(n1 + 1, dtype=np.int64), wide[0], wide[1],
               wide[0].copy(), wide[1].copy(), inner, outer)
    return upper, c, s, status, (t_lo, g0, g1), (inner, outer)


def test_kernel_status_agrees_with_pointwise_feasibility() -> None:
    """Module 2 proven feasible (infeasible) on T x B: feasible (infeasible) at sampled poses;
    the centred form decides every pair the natural extension decides, the same way, and more."""
    from tdesign.certified.stack_kernel import _status

    d2 = S2.modules[1]
    n1, n2 = 16, 32
    upper, c, s, status, (t_lo, g0, g1), (inner, outer) = _upper_level(n1, n2)
    m = n2 * n2
    rng = np.random.default_rng(4)
    sample = rng.choice(status.size, size=3000, replace=False)
    plain = np.array([_status(s.lo[k // m], s.hi[k // m], c.lo[k // m], c.hi[k // m], upper, k % m, d2.t_min,
                              d2.t_max) for k in sample])
    assert ((status[sample] == plain) | (plain == 2)).all()
    assert (status[sample] != plain).any()
    status = status.reshape(n1, m)
    assert (status == 1).any()
    assert (status == 0).any()
    assert (status == 2).any()
    # with module 1 holding every moment the counts are module 2's proven and possible boxes
    np.testing.assert_array_equal(inner, (status == 1).sum(axis=1))
    np.testing.assert_array_equal(outer, (status != 0).sum(axis=1))
    i, q = np.nonzero(status != 2)
    u = rng.uniform(0.0, 1.0, (3, i.size))
    th1 = np.pi * (t_lo[i] + u[0] * 2.0 / n1)
    th2 = np.pi * (g0[q] + u[1] * 2.0 / n2)
    ph2 = np.pi * (g1[q] + u[2] * 2.0 / n2)
    feas = module_feasibility(S2, np.stack([th1, th2], -1), np.stack([np.zeros_like(th1), ph2], -1))[:, 1]
    np.testing.assert_array_equal(feas, status[i, q] == 1)


@pytest.mark.parametrize("depth", [1, 3])
def test_parts_of_undecided_pairs_agree_with_pointwise_feasibility(depth: int) -> None:
    """Parts of undecided pairs proven feasible (infeasible) by the centred forms: feasible
    (infeasible) at sampled poses; their weights are those the count kernel adds."""
    d2 = S2.modules[1]
    n1, n2 = 16, 32
    upper, c, s, status, (t_lo, g0, g1), _ = _upper_level(n1, n2)
    parted = _upper_level(n1, n2, depth)
    offsets = _part_offsets(n2, depth)
    r = 1 << depth
    rng = np.random.default_rng(depth)
    undecided = np.flatnonzero(status == 2)
    decided = {0: 0, 1: 0, 2: 0}
    for k in rng.choice(undecided, size=150, replace=False):
        t, q = divmod(int(k), n2 * n2)
        parts = np.full((r, r), 9, dtype=np.uint8)
        w_in, w_no = pair_parts(s.lo[t], s.hi[t], c.lo[t], c.hi[t], upper, q, d2.t_min, d2.t_max, offsets, depth,
                                parts)
        assert (parts <= 2).all()  # every finest part written
        assert w_in == (parts == 1).sum()
        assert w_no == (parts != 0).sum()
        for code in (0, 1, 2):
            decided[code] += int((parts == code).sum())
        ix, iy = np.nonzero(parts != 2)
        u = rng.uniform(0.0, 1.0, (3, ix.size))
        th1 = np.pi * (t_lo[t] + u[0] * 2.0 / n1)
        th2 = np.pi * (g0[q] + (ix + u[1]) * 2.0 / (n2 * r))
        ph2 = np.pi * (g1[q] + (iy + u[2]) * 2.0 / (n2 * r))
        feas = module_feasibility(S2, np.stack([th1, th2], -1), np.stack([np.zeros_like(th1), ph2], -1))[:, 1]
        np.testing.assert_array_equal(feas, parts[ix, iy] == 1)
    assert min(decided.values()) > 0
    # the count kernel adds exactly these weights (module 1 holding every moment)
    rr = r * r
    want_in = (status == 1).reshape(n1, -1).sum(axis=1) * rr
    want_no = want_in.copy()
    scratch = np.empty((0, 0), dtype=np.uint8)
    for k in undecided:
        t, q = divmod(int(k), n2 * n2)
        w_in, w_no = pair_parts(s.lo[t], s.hi[t], c.lo[t], c.hi[t], upper, q, d2.t_min, d2.t_max, offsets, depth,
                                scratch)
        want_in[t] += w_in
        want_no[t] += w_no
    np.testing.assert_array_equal(parted[-1][0], want_in)
    np.testing.assert_array_equal(parted[-1][1], want_no)
    assert (parted[-1][0] > (status == 1).reshape(n1, -1).sum(axis=1) * rr).any()


def test_pruned_levels_equal_fresh_levels() -> None:
    """A level built on the last one's proofs gives the counts of the same level from scratch."""
    prev = _level(S2, 32, 32, 32)[3]
    for lv in ((64, 64, 64), (128, 128, 64)):
        fresh = _level(S2, *lv)
        nxt = _level(S2, *lv, prev)
        assert fresh[:3] == nxt[:3]
        assert nxt[3].pairs.size < fresh[3].pairs.size
        prev = nxt[3]


def test_bin_edges_are_found_exactly() -> None:
    from tdesign.certified.stack_kernel import _ceil_edge, _floor_edge

    edges = np.concatenate([[-np.inf], np.linspace(-0.07, 0.07, 1025), [np.inf]])
    first, inv = edges[1], 1024 / (edges[-2] - edges[1])
    rng = np.random.default_rng(2)
    xs = np.concatenate([rng.uniform(-0.1, 0.1, 2000), edges[1:-1], np.nextafter(edges[1:-1], np.inf),
                         np.nextafter(edges[1:-1], -np.inf)])
    for x in xs:
        assert _floor_edge(edges, first, inv, x) == np.searchsorted(edges, x, side="right") - 1
        assert _ceil_edge(edges, first, inv, x) == np.searchsorted(edges, x, side="left")


def test_s2_bounds_contain_the_grid_shares_widened() -> None:
    """The model guide's reference and the 32^4 and 40^4 grid shares lie within the bounds,
    each grid's widened by its discretisation error; the bounds close as the boxes shrink."""
    cert = certified_stack(S2, 0.01, work=1e12, levels=FAST)
    assert 0.0 < cert.inner_fraction <= 0.01982 <= cert.outer_fraction
    for n in (32, 40):
        share, err = grid_share_error(S2, n)
        assert cert.inner_fraction - err <= share <= cert.outer_fraction + err
    assert abs(grid_share_error(S2, 32)[0] - 0.0198212) < 1e-7
    gaps = [h["outer_fraction"] - h["inner_fraction"] for h in cert.history]
    assert gaps[-1] < 0.5 * gaps[-2]
    assert cert.relative_gap < 2.5
    assert cert.inner_rad <= cert.inner_fraction * (2 * math.pi) ** 4 <= cert.outer_rad * (1 + 1e-15)


def test_module_limited_stack() -> None:
    """Module 2 with weak cables limits the arm: the bounds hold its grid shares too, below s2's."""
    weak = S2.replace_module(2, t_max=2.0)
    cert = certified_stack(weak, 0.01, work=1e12, levels=FAST[:2])
    base = certified_stack(S2, 0.01, work=1e12, levels=FAST[:2])
    assert cert.outer_fraction < base.outer_fraction
    for n in (32, 40):
        share, err = grid_share_error(weak, n)
        assert cert.inner_fraction - err <= share <= cert.outer_fraction + err
    assert grid_share_error(weak, 32)[0] < grid_share_error(S2, 32)[0]


def test_one_module_stack_is_the_single_module() -> None:
    d = BUILTIN_DESIGNS["fig5"]
    one = certified_stack(Stack.of(d), 1e-2)
    work = certified_workspace(d, 1e-2).workspace
    area = 4.0 * math.pi**2
    assert one.inner_fraction <= work.inner_rad2 / area <= one.inner_fraction * (1 + 1e-14)
    assert one.outer_fraction * (1 - 1e-14) <= work.outer_rad2 / area <= one.outer_fraction
    assert one.relative_gap == pytest.approx(work.relative_gap, rel=1e-12)


def test_cli_certified_stack(tmp_path, monkeypatch) -> None:
    import tdesign.certified.stack as cs

    out = tmp_path / "s2.json"
    monkeypatch.setattr(cs, "DEFAULT_WORK", 0.0)  # one level only
    result = runner.invoke(app, ["workspace", "s2", "--grid", "8", "--tip-cells", "8", "--tip-grid", "8",
                                 "--certified", "--precision", "0.5", "--json", str(out)])
    assert result.exit_code == 3, result.output
    assert "stopped short of --precision 0.5" in result.output
    data = json.loads(out.read_text())
    assert data["certified_inner_fraction"] <= data["certified_outer_fraction"]
    assert data["certified_resolution"] == [32, 32, 32, 0, 1, 1]
    assert "certified: share of the 4-torus in [" in result.output


@pytest.mark.parametrize(("args", "text"), [
    (["s2", "--certified", "--precision", "0"], "--precision"),
    (["s2", "--certified", "--precision", "1.5"], "--precision"),
    (["fig5-3", "--certified"], "one or two modules"),
    (["s2", "--certified", "--tol", "l0=0.001"], "--tol"),
])
def test_cli_certified_stack_bad_input(args: list[str], text: str) -> None:
    result = runner.invoke(app, ["workspace", *args, "--grid", "8", "--tip-cells", "8"])
    assert result.exit_code == 2, result.output
    lines = [ln for ln in result.output.splitlines() if ln.strip()]
    assert len(lines) == 1
    assert text in lines[0]
    assert "Traceback" not in result.output


def test_counts_bound_the_boxes_decided_one_by_one() -> None:
    """The kernel's binned counts against every 4-D box decided on its own: the proven count is
    at most the boxes proven one by one, the possible count at least those not excluded; sampled
    poses of proven boxes are feasible, of excluded boxes infeasible (floating point)."""
    from tdesign.certified.interval import Interval

    n1, nf, n2 = 64, 64, 32
    d1, d2 = S2.modules
    inner, outer, cells, state = _level(S2, n1, nf, n2)
    status = state.status.reshape(n1, n2 * n2)
    t_lo, t_hi = _edges(n1)
    b_lo, b_hi = _edges(n2)
    tt, ff = (a.ravel() for a in np.meshgrid(np.arange(n1), np.arange(nf), indexing="ij"))
    lo, hi = enclose_functions(lambda ct, st, cp, sp: lower_ratios(ct, st, cp, sp, d1, weights((d1.mass, d2.mass),
                                                                                                d1.g)),
                               t_lo[tt], t_hi[tt], t_lo[ff], t_hi[ff])
    in_lo, in_hi, out_lo, out_hi = (v.reshape(n1, nf) for v in moment_bounds(lo, hi))
    g0, g1 = (a.ravel() for a in np.meshgrid(b_lo, b_lo, indexing="ij"))
    h0, h1 = (a.ravel() for a in np.meshgrid(b_hi, b_hi, indexing="ij"))
    up_lo, up_hi = enclose_functions(lambda ct, st, cp, sp: upper_rows(ct, st, cp, sp, d2, weights((d2.mass,), d2.g)),
                                     g0, h0, g1, h1)
    c, s = cos_sin_pi_box(t_lo, t_hi)
    cos_t = Interval(c.lo[:, None], c.hi[:, None])
    sin_t = Interval(s.lo[:, None], s.hi[:, None])
    moment = (cos_t * Interval(up_lo[7], up_hi[7]) - sin_t * Interval(up_lo[8], up_hi[8])) * \
        (-weights((d2.mass,), d2.g))  # (n1, n2^2)
    m_lo, m_hi = moment.lo[:, None, :], moment.hi[:, None, :]
    proven = (status[:, None, :] == 1) & (m_lo >= in_lo[:, :, None]) & (m_hi <= in_hi[:, :, None])
    possible = (status[:, None, :] != 0) & (m_hi >= out_lo[:, :, None]) & (m_lo <= out_hi[:, :, None]) \
        & (out_lo <= out_hi)[:, :, None]
    assert 0 < inner <= proven.sum()
    assert outer >= possible.sum()
    assert proven.sum() < possible.sum() < cells
    rng = np.random.default_rng(11)
    for mask, expect in ((proven, True), (~possible, False)):
        i, j, q = np.nonzero(mask)
        pick = rng.choice(i.size, size=min(i.size, 2000), replace=False)
        i, j, q = i[pick], j[pick], q[pick]
        u = rng.uniform(0.02, 0.98, (4, i.size))
        th1 = np.pi * (t_lo[i] + u[0] * 2.0 / n1)
        ph1 = np.pi * (t_lo[j] + u[1] * 2.0 / nf)
        th2 = np.pi * (g0[q] + u[2] * 2.0 / n2)
        ph2 = np.pi * (g1[q] + u[3] * 2.0 / n2)
        feas = module_feasibility(S2, np.stack([th1, th2], -1), np.stack([ph1, ph2], -1)).all(axis=1)
        assert (feas == expect).all()


def test_parts_tighten_the_bounds_of_a_level() -> None:
    """Module 2's bisected parts and module 1's parts only add proven and remove possible weight:
    the bounds of a level nest inside the plain ones at the same boxes, hold the grid shares
    widened by their error, and close the gap by more than a third."""
    plain = _level(S2, 128, 128, 128)
    parted = _level(S2, 128, 128, 128, None, 2, (2, 4))
    lo0, hi0 = plain[0] / plain[2], plain[1] / plain[2]
    lo1, hi1 = parted[0] / parted[2], parted[1] / parted[2]
    assert parted[2] == plain[2] * 16 * 8
    assert lo0 < lo1 <= hi1 < hi0
    assert (hi1 - lo1) < (2.0 / 3.0) * (hi0 - lo0)
    for n in (32, 40):
        share, err = grid_share_error(S2, n)
        assert lo1 - err <= share <= hi1 + err
