"""The 4-torus and tip-map kernels of a two-module stack (tdesign.kernels.stack_grid) against
per-pose evaluation, on grids small enough to run uncompiled.

Every pose's verdict comes from :func:`tdesign.kernels.grid.pose_state_wrench` (checked
against a linear solve in tests/test_kernels_plain_grid.py) or a linear solve of ``W t + G = 0``
(tdesign.statics); module 2's inverse from :func:`tdesign.geometry.inverse_trig`; counts by
numpy. ``make mutation`` runs this file with ``NUMBA_DISABLE_JIT=1`` (a few seconds).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tdesign.design import BUILTIN_DESIGNS
from tdesign.geometry import forward, inverse_trig
from tdesign.kernels import design_params
from tdesign.kernels import grid as kg
from tdesign.kernels import stack_grid as ks
from tdesign.stack import BUILTIN_STACKS, Stack
from tdesign.stack.statics import _scale
from tdesign.stack.workspace import two_module_grid
from tdesign.statics import det_w, wrench_matrix
from tdesign.workspace import grid_axis

FIG5 = BUILTIN_DESIGNS["fig5"]
STACKS = [
    BUILTIN_STACKS["s2"],
    Stack((FIG5.replace(mass=0.01, t_max=120.0, t_min=0.5), BUILTIN_DESIGNS["fig1a"].replace(mass=0.08)), name="r2"),
]


def _upper(stack: Stack, n: int, scale: float, decide: bool) -> tuple[np.ndarray, ...]:
    d2 = stack.modules[1]
    axis = grid_axis(n)
    th1 = axis + 0.1  # module 1's angles apart from module 2's
    th2, ph2 = np.meshgrid(axis, axis, indexing="ij")
    p2l = forward(d2, th2, ph2)
    x2l, y2l = np.ascontiguousarray(p2l[..., 0]), np.ascontiguousarray(p2l[..., 1])
    w2 = d2.mass * d2.g
    out = []
    for kernel in (ks.upper_states, ks.upper_states_serial):
        state = np.full((n, n * n), 9, dtype=np.uint8)
        moment = np.full((n, n * n), np.nan)
        counts = np.full(n, -1, dtype=np.int64)
        kernel(design_params(d2), scale, np.cos(th1), np.sin(th1), np.cos(axis), np.sin(axis), np.cos(axis),
               np.sin(axis), x2l, y2l, w2, decide, state, moment, counts)
        out.append((state, moment, counts))
    (s0, m0, c0), (s1, m1, c1) = out
    assert np.array_equal(s0, s1)
    assert np.array_equal(m0, m1)
    assert np.array_equal(c0, c1)
    return th1, axis, x2l, y2l, w2, s0, m0, c0


@pytest.mark.parametrize("decide", [True, False])
@pytest.mark.parametrize("stack", STACKS, ids=lambda s: s.name)
def test_upper_states_are_module_2_under_its_rotated_weight(stack: Stack, decide: bool) -> None:
    n, d2 = 6, stack.modules[1]
    axis = grid_axis(n)
    th2, ph2 = np.meshgrid(axis, axis, indexing="ij")
    scale = float(np.median(np.abs(det_w(d2, th2, ph2))))  # coarse: about half the poses left to the LP
    th1, axis, _x2l, _y2l, w2, state, _moment, counts = _upper(stack, n, scale, decide)
    for i in range(n):
        for j in range(n):
            for k in range(n):
                want = kg.pose_state_wrench(design_params(d2), scale, math.cos(axis[j]), math.sin(axis[j]),
                                            math.cos(axis[k]), math.sin(axis[k]), -w2 * math.sin(th1[i]),
                                            -w2 * math.cos(th1[i]), 0.0, decide)
                assert state[i, j * n + k] == want
        assert counts[i] == int((state[i] == kg.UNDECIDED).sum())
    assert set(np.unique(state)) == ({0, 1} if decide else {0, 1, 2})


def test_the_moment_is_module_2s_weight_about_module_1s_output_point() -> None:
    # m_z = -m2 g (x2 - x1) in the world, with module 2's point rotated by theta_1 about P_1
    stack = STACKS[0]
    n = 5
    th1, _axis, x2l, y2l, w2, _, moment, _ = _upper(stack, n, 0.0, True)
    for i in range(n):
        rot = np.array([[math.cos(th1[i]), -math.sin(th1[i])], [math.sin(th1[i]), math.cos(th1[i])]])
        world = np.einsum("ab,jkb->jka", rot, np.stack([x2l, y2l], axis=-1))
        np.testing.assert_allclose(moment[i], (-w2 * world[..., 0]).ravel(), rtol=1e-13, atol=1e-16)


def _interval_reference(d1: object, th: float, ph: float, force: float) -> tuple[float, float]:
    """Moments with ``t_min <= t_w + m t_u <= t_max``, from a linear solve (statics' ``W``)."""
    w = wrench_matrix(d1, th, ph)  # type: ignore[arg-type]
    t_w = np.linalg.solve(w, -np.array([0.0, -force, 0.0]))
    t_u = np.linalg.solve(w, -np.array([0.0, 0.0, 1.0]))
    lo, hi = -np.inf, np.inf
    for a, b in zip(t_w, t_u, strict=True):
        ends = sorted(((d1.t_min - a) / b, (d1.t_max - a) / b))  # type: ignore[attr-defined]
        lo, hi = max(lo, ends[0]), min(hi, ends[1])
    return (lo, hi) if lo <= hi else (np.inf, -np.inf)


#: module 1 forty times fig5's size: a moment of 1 N m loads its cables by less than 1 N
BIG = Stack((FIG5.replace(b0=1.6, b1=1.6, h0=1.6, h1=0.8, l0=2.0, mass=0.5, t_max=30.0),
             BUILTIN_DESIGNS["fig1a"].replace(mass=0.2)), name="big")


@pytest.mark.parametrize("stack", [*STACKS, BIG], ids=lambda s: s.name)
def test_moment_intervals_are_those_of_the_linear_solve(stack: Stack) -> None:
    d1, d2 = stack.modules
    n = 12
    axis = grid_axis(n)
    force = (d1.mass + d2.mass) * d1.g
    scale = _scale(d1)
    low, high = np.full((n, n), np.nan), np.full((n, n), np.nan)
    well = np.zeros((n, n), dtype=np.bool_)
    ks.moment_intervals(design_params(d1), scale, np.cos(axis), np.sin(axis), np.cos(axis), np.sin(axis), force,
                        low, high, well)
    empty = 0
    for i in range(n):
        for j in range(n):
            lo, hi = _interval_reference(d1, axis[i], axis[j], force)
            if lo > hi:
                assert (low[i, j], high[i, j]) == (np.inf, -np.inf)
                empty += 1
                continue
            size = max(1.0, abs(lo), abs(hi))
            assert low[i, j] == pytest.approx(lo, abs=1e-9 * size)
            assert high[i, j] == pytest.approx(hi, abs=1e-9 * size)
            # and the closed form agrees at the ends and beyond them
            trig = (math.cos(axis[i]), math.sin(axis[i]), math.cos(axis[j]), math.sin(axis[j]))
            p1 = design_params(d1)
            mid = 0.5 * (low[i, j] + high[i, j])
            assert kg.pose_state_wrench(p1, scale, *trig, 0.0, -force, mid, True) == kg.FEASIBLE
            span = high[i, j] - low[i, j]
            for outside in (low[i, j] - 1e-6 * size - 1e-3 * span, high[i, j] + 1e-6 * size + 1e-3 * span):
                assert kg.pose_state_wrench(p1, scale, *trig, 0.0, -force, outside, True) == kg.INFEASIBLE
        assert np.array_equal(well[i], [abs(np.linalg.det(wrench_matrix(d1, axis[i], a))) > scale for a in axis])
    assert 0 < empty < n * n
    if stack is BIG:  # guard: moments that load a cable by less than 1 N per N m are met
        t_u = [abs(np.linalg.solve(wrench_matrix(d1, axis[i], axis[j]), [0.0, 0.0, 1.0])).min()
               for i in range(n) for j in range(n)]
        assert min(t_u) < 1.0


def test_an_interval_without_a_pose_is_empty() -> None:
    # NaN cosines (no pose): every tension NaN, the interval empty (inf, -inf)
    d1 = STACKS[0].modules[0]
    low, high = np.zeros((1, 2)), np.zeros((1, 2))
    well = np.ones((1, 2), dtype=np.bool_)
    ks.moment_intervals(design_params(d1), _scale(d1), np.array([np.nan]), np.array([0.0]), np.array([1.0, 0.0]),
                        np.array([0.0, 1.0]), 1.0, low, high, well)
    assert low.tolist() == [[np.inf, np.inf]]
    assert high.tolist() == [[-np.inf, -np.inf]]


def test_a_cable_the_moment_does_not_load_bounds_by_its_weight_share_alone() -> None:
    # b0 = b1 and theta = 0: the lateral cables are parallel (their vectors equal bit for bit on
    # these dyadic sizes), so a pure moment leaves the central tension exactly 0 (b == 0 in the
    # kernel): that cable's bounds hold for every moment or for none. The bounds are set on the
    # kernel's parameter vector ([-20, 20] N: the weight alone pulls the lateral cables negative here)
    p1 = design_params(FIG5.replace(b0=0.125, b1=0.125, l0=0.0625)).copy()
    p1[6], p1[7] = -20.0, 20.0
    trig = (1.0, 0.0, 0.5, math.sqrt(0.75))
    t_u = kg.pose_tensions_wrench(p1, 0.0, *trig, 0.0, 0.0, 1.0)[:3]
    t_w = kg.pose_tensions_wrench(p1, 0.0, *trig, 0.0, -1.0, 0.0)[:3]
    assert t_u[0] == 0.0
    assert t_u[1] != 0.0
    assert t_u[2] != 0.0
    assert t_w[0] > 0.0
    for force, holds in ((10.0 / t_w[0], True), (-10.0 / t_w[0], True), (30.0 / t_w[0], False),
                         (-30.0 / t_w[0], False)):
        low, high = np.empty((1, 1)), np.empty((1, 1))
        well = np.empty((1, 1), dtype=np.bool_)
        ks.moment_intervals(p1, 0.0, np.array([1.0]), np.array([0.0]), np.array([0.5]), np.array([trig[3]]), force,
                            low, high, well)
        if holds:
            lo, hi = -np.inf, np.inf
            for a, b in ((t_w[1] * force, t_u[1]), (t_w[2] * force, t_u[2])):
                ends = sorted(((p1[6] - a) / b, (p1[7] - a) / b))
                lo, hi = max(lo, ends[0]), min(hi, ends[1])
            assert lo < hi
            assert (low[0, 0], high[0, 0]) == pytest.approx((lo, hi), rel=1e-12)
        else:
            assert (low[0, 0], high[0, 0]) == (np.inf, -np.inf)
    # the central tension (-10 N, then 10 N) on a bound bit for bit: the bounds are closed
    for force, bound in ((-10.0 / t_w[0], "t_min"), (10.0 / t_w[0], "t_max")):
        a0 = kg.pose_tensions_wrench(p1, 0.0, *trig, 0.0, -force, 0.0)[0]
        p1[6], p1[7] = (a0, 20.0) if bound == "t_min" else (-20.0, a0)
        low, high = np.empty((1, 1)), np.empty((1, 1))
        well = np.empty((1, 1), dtype=np.bool_)
        ks.moment_intervals(p1, 0.0, np.array([1.0]), np.array([0.0]), np.array([0.5]), np.array([trig[3]]), force,
                            low, high, well)
        assert low[0, 0] < high[0, 0], bound
    # an interval of one moment (a ceiling found by search so that both lateral limits meet
    # at -0.3125 N m bit for bit) is kept, not taken for empty
    p1[6], p1[7] = -20.0, 14.74237822306802
    ks.moment_intervals(p1, 0.0, np.array([1.0]), np.array([0.0]), np.array([0.5]), np.array([trig[3]]), -20.0,
                        low, high, well)
    assert low[0, 0] == high[0, 0] == -0.3125


def test_count_joint_counts_the_moments_inside_each_closed_interval() -> None:
    rng = np.random.default_rng(4)
    rows, m, cols = 5, 40, 7
    moment = rng.integers(-6, 7, (rows, m)).astype(float) / 4.0  # ties and values on the ends
    feasible = rng.random((rows, m)) < 0.6
    every = np.sort(moment, axis=1)
    order = np.argsort(np.where(feasible, moment, np.inf), axis=1, kind="stable")
    upper_sorted = np.take_along_axis(moment, order, axis=1)
    upper_count = feasible.sum(axis=1)
    low = rng.integers(-8, 8, (rows, cols)).astype(float) / 4.0
    high = low + rng.integers(-2, 6, (rows, cols)).astype(float) / 4.0  # some empty (high < low)
    low[0, 0], high[0, 0] = np.inf, -np.inf
    low[1, 1] = high[1, 1] = every[1, 5]  # one point, on a moment
    out = []
    for kernel in (ks.count_joint, ks.count_joint_serial):
        in_all = np.full((rows, cols), -1, dtype=np.int64)
        in_feasible = np.full((rows, cols), -1, dtype=np.int64)
        kernel(every, upper_sorted, upper_count, low, high, in_all, in_feasible)
        out.append((in_all, in_feasible))
    assert np.array_equal(out[0][0], out[1][0])
    assert np.array_equal(out[0][1], out[1][1])
    in_all, in_feasible = out[0]
    inside = (moment[:, None, :] >= low[..., None]) & (moment[:, None, :] <= high[..., None])
    assert np.array_equal(in_all, inside.sum(axis=-1))
    assert np.array_equal(in_feasible, (inside & feasible[:, None, :]).sum(axis=-1))
    assert in_all[1, 1] >= 1
    assert in_all[0, 0] == 0


def _brute(stack: Stack, n: int, scale: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    d1, d2 = stack.modules
    axis = grid_axis(n)
    th2, ph2 = np.meshgrid(axis, axis, indexing="ij")
    p2l = forward(d2, th2, ph2)
    w2 = d2.mass * d2.g
    state = np.full((n, n, n, n), 9, dtype=np.uint8)
    s1, s2 = (_scale(d1), _scale(d2)) if scale is None else (scale, scale)
    ks.brute_force_states(design_params(d1), s1, design_params(d2), s2, axis, axis, axis, axis,
                          np.ascontiguousarray(p2l[..., 0]), np.ascontiguousarray(p2l[..., 1]),
                          d1.mass * d1.g + w2, w2, state)
    return axis, state


@pytest.mark.parametrize("stack", STACKS, ids=lambda s: s.name)
def test_brute_force_states_are_both_modules_pose_by_pose(stack: Stack) -> None:
    # a coarse threshold: the closed form decides the ill-conditioned poses too (never UNDECIDED)
    n, scale = 4, 0.02
    d1, d2 = stack.modules
    axis, state = _brute(stack, n, scale)
    w2 = d2.mass * d2.g
    force = d1.mass * d1.g + w2
    ill = 0
    for i, j, k, m in np.ndindex(state.shape):
        c1, s1 = math.cos(axis[i]), math.sin(axis[i])
        q = forward(d2, axis[k], axis[m])
        mz = -w2 * (c1 * q[0] - s1 * q[1])
        v1 = kg.pose_state_wrench(design_params(d1), scale, c1, s1, math.cos(axis[j]), math.sin(axis[j]),
                                  0.0, -force, mz, True)
        v2 = kg.pose_state_wrench(design_params(d2), scale, math.cos(axis[k]), math.sin(axis[k]),
                                  math.cos(axis[m]), math.sin(axis[m]), -w2 * s1, -w2 * c1, 0.0, True)
        assert state[i, j, k, m] == 2 * v1 + v2
        ill += kg.pose_state_wrench(design_params(d2), scale, math.cos(axis[k]), math.sin(axis[k]),
                                    math.cos(axis[m]), math.sin(axis[m]), -w2 * s1, -w2 * c1, 0.0, False) == 2
    assert ill > 0


@pytest.mark.parametrize("stack", STACKS, ids=lambda s: s.name)
def test_the_interval_count_is_every_pose_evaluated_on_its_own(stack: Stack) -> None:
    n = 6
    _, state = _brute(stack, n)
    g = two_module_grid(stack, n, "closed-form")
    ok1, ok2 = state >= 2, (state & 1) == 1
    assert np.array_equal(g.in_all, ok1.sum(axis=(2, 3)))
    assert np.array_equal(g.in_feasible, (ok1 & ok2).sum(axis=(2, 3)))
    assert 0 < g.feasible_count == int((ok1 & ok2).sum())


# ---- the tip map ---------------------------------------------------------------------------

BINS = 8  #: orientation bins of the tip tests (few, so that every one is met)


def _candidates(stack: Stack, n: int) -> dict[str, np.ndarray]:
    d1, d2 = stack.modules
    axis = grid_axis(n)
    force = d1.mass * d1.g + d2.mass * d2.g
    low, high = np.empty((n, n)), np.empty((n, n))
    well = np.empty((n, n), dtype=np.bool_)
    ks.moment_intervals(design_params(d1), _scale(d1), np.cos(axis), np.sin(axis), np.cos(axis), np.sin(axis), force,
                        low, high, well)
    i, j = np.nonzero(low <= high)
    p1 = forward(d1, axis[i], axis[j])
    rng = np.random.default_rng(8)
    return {"c1": np.cos(axis[i]), "s1": np.sin(axis[i]), "theta1": axis[i], "x1": np.ascontiguousarray(p1[:, 0]),
            "y1": np.ascontiguousarray(p1[:, 1]), "low": low[i, j], "high": high[i, j],
            "flag": rng.integers(0, 4, i.size).astype(np.uint8)}


def _tip_reference(stack: Stack, x: np.ndarray, y: np.ndarray, cand: dict[str, np.ndarray],
                   flag_grid: np.ndarray, scale: float) -> tuple[np.ndarray, np.ndarray, dict[str, int]]:
    """Mask and flags of each cell centre: module 2's inverse (geometry.inverse_trig) from
    every candidate whose moment interval admits the cell."""
    d2 = stack.modules[1]
    w2 = d2.mass * d2.g
    nf = flag_grid.shape[0]
    mask = np.zeros((x.size, y.size), dtype=np.uint64)
    flags = np.zeros((x.size, y.size), dtype=np.uint8)
    stats = {"near_edge": 0, "moment_excludes": 0, "ill_conditioned": 0, "shared": 0, "last_bin": 0}
    for a in range(x.size):
        for b in range(y.size):
            bits, fl, configurations = 0, 3, 0
            for c in range(cand["c1"].size):
                admitted = cand["low"][c] <= -w2 * (x[a] - cand["x1"][c]) <= cand["high"][c]
                dx, dy = x[a] - cand["x1"][c], y[b] - cand["y1"][c]
                c1, s1 = cand["c1"][c], cand["s1"][c]
                qx, qy = c1 * dx + s1 * dy, -s1 * dx + c1 * dy
                ct, st, cp, sp, valid = inverse_trig(d2, qx, qy)
                for br in range(2):
                    if not valid[br]:
                        continue
                    v = kg.pose_state_wrench(design_params(d2), scale, ct[br], st[br], cp[br], sp[br],
                                             -w2 * s1, -w2 * c1, 0.0, True)
                    if v != kg.FEASIBLE:
                        continue
                    if not admitted:
                        stats["moment_excludes"] += 1
                        continue
                    configurations += 1
                    stats["ill_conditioned"] += kg.pose_state_wrench(
                        design_params(d2), scale, ct[br], st[br], cp[br], sp[br], -w2 * s1, -w2 * c1, 0.0,
                        False) == kg.UNDECIDED
                    theta2, phi2 = math.atan2(st[br], ct[br]), math.atan2(sp[br], cp[br])
                    o = (cand["theta1"][c] + theta2) % (2 * math.pi) * BINS / (2 * math.pi)
                    stats["near_edge"] += abs(o - round(o)) < 1e-9
                    stats["last_bin"] += int(o) == BINS - 1
                    bits |= 1 << min(int(o), BINS - 1)
                    k = math.floor((theta2 + math.pi) * nf / (2 * math.pi)) % nf
                    m = math.floor((phi2 + math.pi) * nf / (2 * math.pi)) % nf
                    fl &= int(cand["flag"][c]) | int(flag_grid[k, m])
            mask[a, b] = bits
            flags[a, b] = fl if bits else 0
            stats["shared"] += configurations >= 2
    return mask, flags, stats


#: module 1 with a low tension ceiling under a heavy module 2: its moment intervals exclude
#: some of module 2's feasible configurations
TIGHT = Stack((FIG5.replace(mass=0.05, t_max=15.0), BUILTIN_DESIGNS["fig1a"].replace(mass=0.3)), name="tight")


@pytest.mark.parametrize("stack", [STACKS[0], TIGHT], ids=lambda s: s.name)
def test_the_tip_map_is_module_2s_inverse_from_each_candidate(stack: Stack) -> None:
    d2 = stack.modules[1]
    cand = _candidates(stack, 10)
    reach = stack.height
    x = np.linspace(-reach, reach, 12)
    y = np.linspace(-reach, reach, 12) + 0.013 * reach
    rng = np.random.default_rng(3)
    flag_grid = rng.choice(np.array([0, 0, 1, 2, 3], dtype=np.uint8), (16, 16))
    cand["flag"][::2] = 0  # half the candidates: module 2's flags alone decide
    scale = 0.02  # coarse: some feasible configurations are ill conditioned (decided all the same)
    mask = np.full((x.size, y.size), 7, dtype=np.uint64)
    flags = np.full((x.size, y.size), 9, dtype=np.uint8)
    ks.tip_map_two(design_params(d2), scale, x, y, cand["c1"], cand["s1"], cand["theta1"], cand["x1"],
                   cand["y1"], cand["low"], cand["high"], cand["flag"], d2.mass * d2.g, BINS, flag_grid, mask, flags)
    want_mask, want_flags, stats = _tip_reference(stack, x, y, cand, flag_grid, scale)
    assert stats["near_edge"] == 0  # no orientation on a bin's edge: the comparison is exact
    assert np.array_equal(mask, want_mask)
    assert np.array_equal(flags, want_flags)
    reached = mask != 0
    assert 0 < reached.sum() < mask.size
    assert (flags[~reached] == 0).all()
    assert flags[reached].any()
    # guard: the paths the comparison is to see are met
    assert min(stats["moment_excludes"], stats["ill_conditioned"], stats["shared"], stats["last_bin"]) > 0, stats


def _one_cell(p2: np.ndarray, x: float, y: float, low: float = -np.inf, high: float = np.inf) -> int:
    """Mask of one cell centre ``(x, y)`` from one candidate: module 1 upright (theta_1 = 0) with
    its output point at the origin, module 2 under a unit weight."""
    mask = np.zeros((1, 1), dtype=np.uint64)
    flags = np.zeros((1, 1), dtype=np.uint8)
    one = np.ones(1)
    zero = np.zeros(1)
    ks.tip_map_two(p2, 0.0, np.array([x]), np.array([y]), one, zero, zero, zero, zero, np.array([low]),
                   np.array([high]), np.zeros(1, dtype=np.uint8), 1.0, BINS, np.zeros((4, 4), dtype=np.uint8),
                   mask, flags)
    return int(mask[0, 0])


def test_the_tip_map_edges_of_the_annulus_and_of_the_moment_interval() -> None:
    # dyadic sizes, and tension bounds of +-1e6 N on the parameter vector: every configuration
    # that exists is feasible, so a cell is reached exactly where module 2 reaches it
    d2 = FIG5.replace(b0=0.5, b1=0.25, h0=0.25, h1=0.5, l0=0.75)
    p2 = design_params(d2).copy()
    p2[6], p2[7] = -1e6, 1e6
    h0, h1, l0 = d2.h0, d2.h1, d2.l0
    # C0 = (0, h0): the annulus |l0 - h1| <= |X - C0| <= l0 + h1, both edges included
    assert _one_cell(p2, l0 + h1, h0) != 0  # on the outer edge (stretched)
    assert _one_cell(p2, float(np.nextafter(l0 + h1, 2.0)), h0) == 0  # just outside
    assert _one_cell(p2, l0 - h1, h0) != 0  # on the inner edge (folded)
    assert _one_cell(p2, float(np.nextafter(l0 - h1, 0.0)), h0) == 0  # just inside the hole
    assert _one_cell(p2, 0.1, h0) == 0  # in the hole
    assert _one_cell(p2, 0.0, h0) == 0  # on C0 itself
    assert _one_cell(p2, 1.0, h0) != 0  # |X - C0| = 1 m exactly, inside the annulus
    assert _one_cell(p2, 0.6, h0 + 0.6) != 0
    # stretched upright (phi_2 = pi/2) with the platform a hair past upright: theta_2 is
    # -1e-17 h1 / (l0 + h1) rad, a whole turn less a hair, which rounds to a full turn: the last bin
    assert _one_cell(p2, 1e-17 * h1, h0 + l0 + h1) == 1 << (BINS - 1)
    assert _one_cell(p2, -1e-17 * h1, h0 + l0 + h1) == 1  # a hair before upright: the first bin
    # module 1's moment -w2 (x - x_1) = -0.6 N m: the interval is closed
    for low, high, reached in ((-0.6, 1.0, True), (-1.0, -0.6, True), (float(np.nextafter(-0.6, 0.0)), 1.0, False),
                               (-1.0, float(np.nextafter(-0.6, -1.0)), False)):
        assert (_one_cell(p2, 0.6, h0 + 0.6, low, high) != 0) == reached, (low, high)


# ---- orientation spans and binned tips ---------------------------------------------------------


def test_orientation_span_of_a_mask_is_the_smallest_covering_arc() -> None:
    rng = np.random.default_rng(14)
    bins = 64
    width = 2 * np.pi / bins
    draw = rng.integers(0, 2**63, size=(2, 20, 2), dtype=np.uint64)
    masks = draw[0] & draw[1]
    masks[0, 0] = np.uint64(0)
    masks[1, 0] = np.uint64(1) << np.uint64(5)
    masks[2, 0] = (np.uint64(1) << np.uint64(63)) | np.uint64(1)  # across the seam: two adjacent bins
    masks[3, 0] = np.uint64(2**64 - 1)  # every bin: the whole turn less one bin
    masks[4, 0] = np.uint64(0b1011) << np.uint64(30)
    masks[5, 0] = np.uint64(2**64 - 8)  # every bin but 0, 1, 2: the gap the first turn starts in
    out = np.full(masks.shape, -1.0)
    ks.orientation_spans(masks, bins, width, out)
    for r, c in np.ndindex(masks.shape):
        bits = [(int(masks[r, c]) >> b) & 1 for b in range(bins)]
        if not any(bits):
            assert np.isnan(out[r, c])
            continue
        # the smallest arc: the complement of the longest circular run of empty bins
        best = max(((g - s) % bins for s in range(bins) for g in range(s, s + bins + 1)
                    if not any(bits[(s + t) % bins] for t in range(g - s))), default=0)
        assert out[r, c] == (bins - min(best, bins - 1) - 1) * width
    assert out[1, 0] == 0.0
    assert out[2, 0] == width
    assert out[3, 0] == (bins - 1) * width
    assert out[4, 0] == 3 * width
    assert out[5, 0] == (bins - 4) * width


def test_binned_tips_set_the_orientation_bit_and_and_the_flags() -> None:
    m, bins = 4, 8
    x0, inv = -1.0, 2.0  # cells of 0.5 from -1
    x = np.array([-0.9, -0.8, 0.2, 0.99, -1.01, 1.0, 0.3, -0.4, 0.3, -0.1])
    y = np.array([-0.9, -0.7, 0.7, 0.99, 0.0, 0.0, -1.2, -0.6, 1.0, 0.1])
    two_pi = 2 * np.pi
    # -1e-17 rad: a turn less a hair, which rounds to a full turn (bin 8, held in the last one)
    orientation = np.array([0.1, 7.5, -0.1, two_pi - 1e-12, 1.0, 1.0, 1.0, 3.5, 1.0, -1e-17])
    flag = np.array([1, 3, 2, 2, 3, 3, 3, 2, 3, 1], dtype=np.uint8)
    mask = np.zeros((m, m), dtype=np.uint64)
    flags = np.full((m, m), 9, dtype=np.uint8)
    ks.bin_tips(x, y, orientation, flag, x0, x0, inv, bins, mask, flags)
    want_mask = np.zeros((m, m), dtype=np.uint64)
    want_flags = np.full((m, m), 9, dtype=np.uint8)
    for r in range(x.size):
        a, b = math.floor((x[r] - x0) * inv), math.floor((y[r] - x0) * inv)
        if not (0 <= a < m and 0 <= b < m):
            continue  # outside the map (x or y = 1.0 is the far edge: outside)
        o = orientation[r] % two_pi
        bit = min(int(o * bins / two_pi), bins - 1)
        want_flags[a, b] = flag[r] if want_mask[a, b] == 0 else want_flags[a, b] & flag[r]
        want_mask[a, b] |= np.uint64(1) << np.uint64(bit)
    assert np.array_equal(mask, want_mask)
    assert np.array_equal(flags, want_flags)
    assert mask[0, 0] == 0b11  # 7.5 rad is 1.217 after a turn: bin 1
    assert flags[0, 0] == 1  # 1 & 3: every tip's flags
    assert mask[1, 2] == 1 << (bins - 1)  # a full turn after rounding: the last bin
    assert mask[3, 3] == 1 << (bins - 1)  # just below a full turn: the last bin
    assert int(mask[2, 3]) == 1 << (bins - 1)  # -0.1 rad wraps to the last bin
    assert flags[0, 1] == 9  # no tip there: left as it was
