"""The grid, Cartesian, label and indeterminate-pose kernels against obvious versions, on inputs
small enough to run uncompiled.

``make mutation`` mutates the kernels as plain Python (``NUMBA_DISABLE_JIT=1``) against this
file: the kernels' own tests (tests/test_kernels_grid.py) use grids of 240-1100 cells a side
and 150 000 poses, hours without numba. Every test here runs in well under a second either way.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from legacy import (
    cartesian_numpy,
    classify_grid_numpy,
    classify_trig_numpy,
    components_numpy,
    label_torus_numpy,
    regions_numpy,
)

from tdesign.design import BUILTIN_DESIGNS, Design
from tdesign.kernels import cartesian as kc
from tdesign.kernels import design_params
from tdesign.kernels import grid as kg
from tdesign.kernels import labels as kl
from tdesign.regions import (
    NARROW,
    NONE,
    SUSPENDED,
    Regions,
    indeterminate_poses,
    label_torus,
    regions,
    torus_distance,
)
from tdesign.statics import gravity_wrench, wrench_matrix
from tdesign.workspace import (
    _condition_scale,
    cartesian_workspace,
    classify_grid,
    classify_poses,
    components,
    grid_axis,
)

FIG1A, FIG5 = BUILTIN_DESIGNS["fig1a"], BUILTIN_DESIGNS["fig5"]
#: A design with a tension floor, so that both tension bounds decide cells.
FLOOR = Design(name="floor", b0=0.06, b1=0.03, h0=0.05, h1=0.02, l0=0.06, mass=0.2, t_min=1.0, t_max=12.0)


@pytest.mark.parametrize("design", [FIG1A, FIG5, FLOOR], ids=lambda d: d.name)
@pytest.mark.parametrize("n", [24, 27])  # even (the mirror half) and odd, divisible by 3
def test_small_grids_are_those_of_the_numpy_kernel(design: Design, n: int) -> None:
    for method in ("auto", "closed-form"):
        grid = classify_grid(design, n, method)
        assert np.array_equal(grid.feasible, classify_grid_numpy(design, n, method))
        axis = grid_axis(n)
        th, ph = np.meshgrid(axis, axis, indexing="ij")
        lateral = design.h0 + design.l0 * np.sin(ph) + design.h1 * np.cos(th)
        assert np.array_equal(grid.antagonistic, lateral > design.b1 / 2 * np.abs(np.sin(th)))


def test_parallel_and_serial_grid_rows_are_twins() -> None:
    p, n = design_params(FIG1A), 16
    axis = grid_axis(n)
    c, s = np.cos(axis), np.sin(axis)
    out = []
    for rows in (kg.grid_rows, kg.grid_rows_serial):
        state = np.full((n, n), 7, dtype=np.uint8)
        antagonistic = np.zeros((n, n), dtype=bool)
        counts = np.full(n, -1, dtype=np.int64)
        rows(p, _condition_scale(FIG1A), c, s, c, s, n // 2, False, True, state, antagonistic, counts)
        out.append((state, antagonistic, counts))
    (s0, a0, c0), (s1, a1, c1) = out
    assert np.array_equal(s0, s1)
    assert np.array_equal(a0, a1)
    assert np.array_equal(c0, c1)
    assert (s0 != 7).all()
    assert (c0 >= 0).all()
    assert np.array_equal(s0.view(bool), classify_grid_numpy(FIG1A, n, "closed-form") & (s0 < 2))


def test_pose_states_count_undecided_poses_per_row() -> None:
    """A threshold above every pose's conditioning leaves every pose to the LP (UNDECIDED)."""
    p, n = design_params(FIG5), 8
    axis = grid_axis(n)
    c, s = np.cos(axis), np.sin(axis)
    state = np.empty((n, n), dtype=np.uint8)
    antagonistic = np.empty((n, n), dtype=bool)
    counts = np.zeros(n, dtype=np.int64)
    kg.grid_rows_serial(p, 1e30, c, s, c, s, 0, False, False, state, antagonistic, counts)
    assert (state == kg.UNDECIDED).all()
    assert (counts == n).all()
    kg.grid_rows_serial(p, 1e30, c, s, c, s, 0, True, False, state, antagonistic, counts)
    assert set(np.unique(state)) <= {kg.INFEASIBLE, kg.FEASIBLE}
    assert (counts == 0).all()


def test_undecided_lists_the_flat_indices_row_by_row() -> None:
    state = np.array([[0, 2, 1, 2], [1, 1, 0, 0], [2, 0, 0, 2]], dtype=np.uint8)
    counts = np.array([2, 0, 2])
    assert kg.undecided(state, counts).tolist() == [1, 3, 8, 11]
    # a row counted 0 is skipped, as the kernel is told
    assert kg.undecided(state, np.array([2, 0, 0])).tolist() == [1, 3]


@pytest.mark.parametrize("design", [FIG1A, FLOOR], ids=lambda d: d.name)
def test_poses_are_those_of_the_numpy_kernel(design: Design) -> None:
    rng = np.random.default_rng(5)
    th, ph = rng.uniform(-np.pi, np.pi, (2, 400))
    th[:3] = np.nan
    for method in ("auto", "closed-form", "lp"):
        new = classify_poses(design, th, ph, method)
        old = classify_trig_numpy(design, np.cos(th), np.sin(th), np.cos(ph), np.sin(ph),
                                  "auto" if method == "lp" else method)
        assert np.array_equal(new, old)
        assert not new[:3].any()


def test_pose_state_is_the_lp_free_verdict_of_cramers_rule() -> None:
    """One pose at a time against a linear solve of W t = -w_p and the two tension bounds."""
    rng = np.random.default_rng(3)
    for design in (FIG1A, FLOOR):
        p = design_params(design)
        for th, ph in rng.uniform(-np.pi, np.pi, (60, 2)):
            t = np.linalg.solve(wrench_matrix(design, th, ph), -gravity_wrench(design))
            inside = bool(np.all(t >= design.t_min) and np.all(t <= design.t_max))
            state = kg.pose_state(p, 0.0, math.cos(th), math.sin(th), math.cos(ph), math.sin(ph), True)
            margin = min(np.min(t - design.t_min), np.min(design.t_max - t))
            if abs(margin) > 1e-9 * design.t_max:
                assert state == int(inside)


def _half_narrow_regions(design: Design) -> Regions:
    """Regions of a 40-grid where every feasible cell with theta > 0 is called narrow (the
    real narrow bands are too thin to reach a coarse Cartesian grid: this tests the lookup)."""
    grid = classify_grid(design, 40)
    narrow = grid.feasible & (grid.theta[:, None] > 0)
    labels = np.where(narrow, NARROW, np.where(grid.feasible, SUSPENDED, NONE)).astype(np.int8)
    comps, count = label_torus(grid.feasible)
    return Regions(theta=grid.theta, phi=grid.phi, labels=labels, components=comps, n_components=count,
                   narrow_components=(), poses=(), eps=0.0)


@pytest.mark.parametrize("design", [FIG1A, FIG5], ids=lambda d: d.name)
def test_small_cartesian_maps_are_those_of_the_numpy_path(design: Design) -> None:
    reg = _half_narrow_regions(design)
    for n, method in ((20, "auto"), (21, "closed-form"), (16, "lp")):
        new = cartesian_workspace(design, n, method, region_grid=reg)
        old = cartesian_numpy(design, n, "auto" if method == "lp" else method, region_grid=reg)
        for key in ("feasible", "narrow", "reachable"):
            assert np.array_equal(getattr(new, key), old[key]), key
        assert new.narrow.any()
        assert (new.feasible & ~new.narrow).any()


def test_an_off_centre_window_is_classified_whole() -> None:
    """No mirror on a window not symmetric about x = 0: the codes of the inverse branches."""
    reg = _half_narrow_regions(FIG5)
    r = FIG5.l0 + FIG5.h1
    window = ((-0.3 * r, r), (FIG5.h0 - r, FIG5.h0 + r))
    m = cartesian_workspace(FIG5, 14, "closed-form", window=window, region_grid=reg)
    x = m.x[:, None] + 0 * m.y[None, :]
    y = m.y[None, :] + 0 * m.x[:, None]
    d = np.hypot(x, y - FIG5.h0)
    ring = (d >= abs(FIG5.l0 - FIG5.h1)) & (d <= FIG5.l0 + FIG5.h1)
    assert np.array_equal(m.reachable, ring)
    p = design_params(FIG5)
    feasible = np.zeros_like(ring)
    for i in range(x.shape[0]):
        for j in range(x.shape[1]):
            for b in (0, 1):
                ok, ct, st, cp, sp = kc.branch_trig(p, x[i, j], y[i, j], b)
                feasible[i, j] |= ok and kg.pose_state(p, 0.0, ct, st, cp, sp, True) == kg.FEASIBLE
    assert np.array_equal(m.feasible, feasible)


def test_branch_trig_is_the_inverse_of_the_forward_map() -> None:
    from tdesign.geometry import forward

    p = design_params(FIG5)
    rng = np.random.default_rng(8)
    for th, ph in rng.uniform(-np.pi, np.pi, (30, 2)):
        x, y = forward(FIG5, th, ph)
        found = []
        for b in (0, 1):
            ok, ct, st, cp, sp = kc.branch_trig(p, float(x), float(y), b)
            assert ok
            assert ct * ct + st * st == pytest.approx(1.0)
            assert cp * cp + sp * sp == pytest.approx(1.0)
            found.append((math.atan2(st, ct), math.atan2(sp, cp)))
        assert min(float(torus_distance(t, f, th, ph)) for t, f in found) < 1e-7
    assert not kc.branch_trig(p, 0.0, FIG5.h0, 0)[0]  # the centre: d = 0
    assert not kc.branch_trig(p, 0.0, FIG5.h0 + 1.1 * (FIG5.l0 + FIG5.h1), 1)[0]  # beyond the annulus
    assert np.isnan(kc.branch_trig(p, 0.0, FIG5.h0, 1)[1:]).all()


def test_cartesian_twins_and_branch_lists() -> None:
    p, n = design_params(FIG1A), 10
    r = FIG1A.l0 + FIG1A.h1
    x = -r + (np.arange(n) + 0.5) * (2 * r / n)
    y = FIG1A.h0 - r + (np.arange(n) + 0.5) * (2 * r / n)
    out = []
    for codes in (kc.codes, kc.codes_serial):
        code = np.zeros((n, n), dtype=np.uint8)
        codes(p, _condition_scale(FIG1A), x, y, 3, False, code)
        out.append(code)
    assert np.array_equal(out[0], out[1])
    assert (out[0][:3] == 0).all()
    assert out[0][3:].any()
    code = out[0]
    for bit in (kc.FEAS, kc.UNDEC, kc.REACHABLE):
        want = [(i, j, b) for i in range(4, 9) for j in range(n) for b in (0, 1) if code[i, j] & (bit << b)]
        assert [tuple(w) for w in kc.branches(code, 4, 9, bit).tolist()] == want
    code[:, ::3] |= kc.NARROW | (kc.NARROW << 1)
    finished = []
    for finish in (kc.finish, kc.finish_serial):
        c = code.copy()
        narrow, reachable = np.zeros((n, n), dtype=bool), np.zeros((n, n), dtype=bool)
        finish(c, 4, narrow, reachable)
        finished.append((c, narrow, reachable))
    (c0, n0, r0), (c1, n1, r1) = finished
    assert np.array_equal(c0, c1)
    assert np.array_equal(n0, n1)
    assert np.array_equal(r0, r1)
    feas = (code & (kc.FEAS | kc.FEAS << 1)) != 0
    for i in range(4, n):
        assert np.array_equal(c0[i], feas[i].astype(np.uint8))
        assert np.array_equal(r0[i], (code[i] & kc.REACHABLE) != 0)
        want = ((code[i] & kc.FEAS) != 0) & ((code[i] & kc.NARROW) != 0) | (
            ((code[i] & (kc.FEAS << 1)) != 0) & ((code[i] & (kc.NARROW << 1)) != 0))
        assert np.array_equal(n0[i], want)
    for i in range(4):  # the rows below first_row are mirror images
        assert np.array_equal(c0[i], c0[n - 1 - i])
        assert np.array_equal(n0[i], n0[n - 1 - i])
        assert np.array_equal(r0[i], r0[n - 1 - i])
    where = kc.branches(code, 0, n, kc.REACHABLE)
    trig = np.full((4, len(where)), -9.0)
    kc.branch_cos_sin(p, x, y, where, trig)
    for k, (i, j, b) in enumerate(where):
        assert np.allclose(trig[:, k], kc.branch_trig(p, x[i], y[j], b)[1:], equal_nan=True)


@pytest.mark.parametrize("density", [0.3, 0.55, 0.8])
def test_torus_labels_of_small_random_masks_are_those_of_scipy(density: float) -> None:
    rng = np.random.default_rng(int(density * 100))
    for shape in ((9, 11), (12, 7), (1, 8), (8, 1)):
        mask = rng.random(shape) < density
        labels, count = label_torus(mask)
        old, old_count = label_torus_numpy(mask)
        assert count == old_count
        assert np.array_equal(labels, old)
        counts = np.zeros(shape[0], dtype=np.int64)
        twin = np.zeros(shape[0], dtype=np.int64)
        kl.row_runs(mask, counts)
        kl.row_runs_serial(mask, twin)
        starts = mask & ~np.roll(mask, 1, axis=1)
        starts[:, 0] = mask[:, 0]
        assert np.array_equal(counts, twin)
        assert np.array_equal(counts, starts.sum(axis=1))
        offsets = np.concatenate([[0], np.cumsum(counts)])
        runs = [np.empty(offsets[-1], dtype=np.int64) for _ in range(4)]
        kl.fill_runs(mask, offsets, runs[0], runs[1])
        kl.fill_runs_serial(mask, offsets, runs[2], runs[3])
        assert np.array_equal(runs[0], runs[2])
        assert np.array_equal(runs[1], runs[3])
        painted = np.full(shape, -1, dtype=np.int64)
        kl.paint(offsets, runs[0], runs[1], np.zeros(offsets[-1], dtype=np.int64), painted)
        assert np.array_equal(painted, mask.astype(np.int64))
        o, s, e, c = kl.label_runs(labels)
        assert o.dtype == s.dtype == e.dtype == c.dtype == np.int64
        back = np.full(shape, -1, dtype=np.int64)
        kl.paint(o, s, e, c, back)
        assert np.array_equal(back, labels)


def test_run_stats_count_cells_weights_and_first_cells() -> None:
    mask = np.zeros((5, 6), dtype=bool)
    mask[0, 4:] = mask[0, 0] = True  # one component across the phi seam
    mask[2, 1:3] = mask[3, 2] = True
    weight = np.zeros((5, 6), dtype=bool)
    weight[0, 5] = weight[3, 2] = weight[2, 1] = True
    offsets, start, stop, comp, count = kl.torus_runs(mask)
    cells, weighted, first = kl.run_stats(offsets, start, stop, comp, count, weight, 6)
    assert count == 2
    assert cells.tolist() == [3, 3]
    assert weighted.tolist() == [1, 2]
    assert first.tolist() == [0, 13]
    for a in (offsets, start, stop, comp, cells, weighted, first):
        assert a.dtype == np.int64


def test_circular_arcs_are_the_shortest_covers() -> None:
    # component 0 covers cells 1-2 and 6-7 of 10 (longest gap 3..5, then 8..0: the first wins);
    # component 1 covers 9 and 0 (across the seam), component 2 the whole circle
    comp = np.array([0, 0, 1, 1, 2, 2])
    lo = np.array([1, 6, 0, 9, 0, 4])
    hi = np.array([3, 8, 1, 10, 5, 10])
    first, gap = kl.circular_arcs(comp, lo, hi, 3, 10)
    assert first.dtype == gap.dtype == np.int64  # cell indices and counts
    assert first.tolist() == [6, 9, 0]
    assert gap.tolist() == [3, 8, 0]
    first, gap = kl.circular_arcs(np.array([0, 0]), np.array([0, 5]), np.array([2, 6]), 1, 10)
    assert first.tolist() == [0]
    assert gap.tolist() == [4]
    # two pieces that meet (no gap between them) cover the whole circle from the lowest cell
    first, gap = kl.circular_arcs(np.array([0, 0]), np.array([0, 5]), np.array([5, 10]), 1, 10)
    assert first.tolist() == [0]
    assert gap.tolist() == [0]
    # two interior gaps of 2 and a wrap gap of 2 on a circle of 9: the first gap wins
    first, gap = kl.circular_arcs(np.zeros(3, dtype=np.int64), np.array([0, 3, 6]), np.array([1, 4, 7]), 1, 9)
    assert first.tolist() == [3]
    assert gap.tolist() == [2]


def _nearest_brute(labels: np.ndarray, i: int, j: int, reach: int, none: int, fallback: int) -> int:
    if labels[i, j] != none:
        return int(labels[i, j])
    n, m = labels.shape
    best, found = reach * reach + 1, fallback
    for di in range(-reach, reach + 1):
        for dj in range(-reach, reach + 1):
            v = labels[(i + di) % n, (j + dj) % m]
            if di * di + dj * dj < best and v != none:
                best, found = di * di + dj * dj, int(v)
    return found


def test_nearest_labels_and_distances_on_the_torus() -> None:
    rng = np.random.default_rng(11)
    labels = np.where(rng.random((9, 10)) < 0.12, rng.integers(1, 3, (9, 10)), 0).astype(np.int8)
    rows, cols = (a.ravel().astype(np.int64) for a in np.indices(labels.shape))
    for reach in (1, 2, 4):
        out = np.full(rows.size, -5, dtype=np.int8)
        kl.nearest_labels(labels, rows, cols, reach, 0, 7, out)
        want = [_nearest_brute(labels, i, j, reach, 0, 7) for i, j in zip(rows, cols, strict=True)]
        assert out.tolist() == want
        dist = np.full(rows.size, -1.0)
        kl.distances_to(labels, rows, cols, 2, reach, dist)
        ii, jj = np.nonzero(labels == 2)
        for k, (i, j) in enumerate(zip(rows, cols, strict=True)):
            di = np.minimum(np.abs(ii - i), 9 - np.abs(ii - i))
            dj = np.minimum(np.abs(jj - j), 10 - np.abs(jj - j))
            d2 = (di * di + dj * dj).min()
            inside = np.abs(ii - i) % 9 <= reach
            assert dist[k] == (math.sqrt(d2) if d2 <= reach * reach and inside.any() else np.inf) or (
                d2 <= reach * reach and dist[k] == math.sqrt(d2))


def test_disc_codes_mark_the_poses_within_each_disc() -> None:
    rng = np.random.default_rng(4)
    th = np.concatenate([rng.uniform(-4, 4, 300), [np.pi - 1e-3, 2 * np.pi, np.nan]])
    ph = np.concatenate([rng.uniform(-4, 4, 300), [-np.pi + 1e-3, 0.0, 0.0]])
    ok = rng.random(th.size) < 0.8
    ok[-3:] = True
    centres = np.array([[0.0, 0.0], [0.5, -0.5], [np.pi, -np.pi]])
    codes = np.array([1, 2, 3], dtype=np.int8)
    out = np.zeros(th.size, dtype=np.int8)
    kl.disc_codes(th, ph, ok, centres, codes, 0.6, out)
    want = np.zeros(th.size, dtype=np.int8)
    for c in range(3):  # a later centre wins
        d = torus_distance(th, ph, centres[c, 0], centres[c, 1])
        want[ok & (d <= 0.6)] = codes[c]
    assert np.array_equal(out, want)
    assert out[-3] == 3
    assert out[-2] == 1
    assert out[-1] == 0
    assert len(set(out[:-3].tolist())) == 4


@pytest.mark.parametrize("design", [FIG1A, FIG5], ids=lambda d: d.name)
def test_small_regions_and_components_are_those_of_the_label_image_path(design: Design) -> None:
    grid = classify_grid(design, 60)
    poses = indeterminate_poses(design, 48)
    new, old = regions(grid.feasible, grid.theta, poses), regions_numpy(grid.feasible, grid.theta, poses)
    assert np.array_equal(new.labels, old.labels)
    assert np.array_equal(new.components, old.components)
    assert new.narrow_components == old.narrow_components
    assert components(grid, new) == components_numpy(grid, old)


def test_indeterminate_kernels_find_the_poses_of_a_brute_search() -> None:
    from tdesign.kernels.indeterminate import gauss_newton, residual_grid, z_residual

    p = design_params(FIG1A)
    axis = grid_axis(12)
    f = np.empty((12, 12))
    residual_grid(p, axis, f)
    r = np.empty(4)
    for i in (0, 5, 11):
        for j in (0, 7, 11):
            z_residual(p, axis[i], axis[j], r)
            assert f[i, j] == pytest.approx(np.abs(r).sum(), rel=1e-15)
    z, res = np.empty((2, 2)), np.empty((2, 4))
    gauss_newton(p, np.array([[0.05, -1.5], [0.3, -1.2]]), 40, z, res)
    assert np.abs(res[0]).max() < 1e-12  # Q* = (0, -pi/2) from a start 0.08 rad away
    np.testing.assert_allclose(z[0], [0.0, -np.pi / 2], atol=1e-9)
    z_residual(p, z[1, 0], z[1, 1], r)
    assert np.array_equal(r, res[1])
    one = np.empty((1, 2))
    gauss_newton(p, np.array([[0.05, -1.5]]), 1, one, np.empty((1, 4)))  # one capped step
    assert 0.0 < float(torus_distance(one[0, 0], one[0, 1], 0.05, -1.5)) <= 0.2 * math.sqrt(2) + 1e-12
    assert len(indeterminate_poses(FIG1A, 48)) == 8


def test_design_params_are_the_fields_in_order_and_cached() -> None:
    from tdesign.kernels import PARAMS

    p = design_params(FLOOR)
    assert p.tolist() == [float(getattr(FLOOR, name)) for name in PARAMS]
    assert p.dtype == np.float64
    assert not p.flags.writeable
    assert design_params(FLOOR) is p
    twin = Design(name="floor", b0=0.06, b1=0.03, h0=0.05, h1=0.02, l0=0.06, mass=0.2, t_min=1.0, t_max=12.0)
    assert design_params(twin) is not p
    assert np.array_equal(design_params(twin), p)


def test_torus_gap_is_the_wrap_formula_bit_for_bit() -> None:
    rng = np.random.default_rng(21)
    a = np.concatenate([rng.uniform(-10.0, 10.0, 3000), [np.pi, -np.pi, 0.0, 2 * np.pi, np.nan, 1.0]])
    b = np.concatenate([rng.uniform(-4.0, 4.0, 3000), [-np.pi, np.pi, 0.0, 0.0, 0.0, 1.0 + 2 * np.pi]])
    want = np.abs(np.mod(a - b + np.pi, 2.0 * np.pi) - np.pi)
    got = np.array([kl._torus_gap(float(x), float(y)) for x, y in zip(a, b, strict=True)])
    assert np.array_equal(got, want, equal_nan=True)


def test_disc_codes_include_the_rim_of_the_disc() -> None:
    # radius equal to the pose's distance, bit for bit: on the rim, the pose is inside
    for theta, phi in ((0.5, 0.0), (0.0, -0.5), (0.3, 0.4)):
        radius = float(torus_distance(theta, phi, 0.0, 0.0))
        out = np.zeros(1, dtype=np.int8)
        kl.disc_codes(np.array([theta]), np.array([phi]), np.array([True]), np.zeros((1, 2)),
                      np.array([5], dtype=np.int8), radius, out)
        assert out[0] == 5, (theta, phi)
        kl.disc_codes(np.array([theta]), np.array([phi]), np.array([True]), np.zeros((1, 2)),
                      np.array([6], dtype=np.int8), np.nextafter(radius, 0.0), out)
        assert out[0] == 5, (theta, phi)  # just outside: left as it was


def test_nearest_labels_break_ties_in_row_major_order_of_the_window() -> None:
    labels = np.zeros((7, 7), dtype=np.int8)
    labels[3, 2], labels[3, 4] = 1, 2  # left and right of (3, 3), one cell each
    labels[1, 3], labels[5, 3] = 3, 4  # above and below, two cells
    out = np.zeros(2, dtype=np.int8)
    kl.nearest_labels(labels, np.array([3, 3]), np.array([3, 5]), 2, 0, 9, out)
    assert out.tolist() == [1, 2]
    labels[3, 2] = labels[3, 4] = 0
    kl.nearest_labels(labels, np.array([3, 0]), np.array([3, 0]), 2, 0, 9, out)
    assert out.tolist() == [3, 9]  # the upper one first; (0, 0) has nothing within 2 cells
