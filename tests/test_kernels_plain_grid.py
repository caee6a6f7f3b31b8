"""The single module's closed form under any load (tdesign.kernels.grid, the ``*_wrench`` kernels)
against a linear solve of ``W t + G = 0`` (tdesign.statics), on a few hundred poses.

tests/test_kernels_plain.py checks the weight-only kernels (grids, flat poses) against the
numpy kernel they replaced; here the load is any ``G = (f_x, f_y, m_z)``. Small enough to run
uncompiled (``make mutation`` runs it with ``NUMBA_DISABLE_JIT=1``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tdesign.design import BUILTIN_DESIGNS, Design
from tdesign.kernels import design_params
from tdesign.kernels import grid as kg
from tdesign.statics import det_w, wrench_matrix
from tdesign.workspace import _condition_scale

FIG1A, FIG5 = BUILTIN_DESIGNS["fig1a"], BUILTIN_DESIGNS["fig5"]
FLOOR = Design(name="floor", b0=0.06, b1=0.03, h0=0.05, h1=0.02, l0=0.06, mass=0.2, t_min=1.0, t_max=12.0)
#: b1 / 2 < h1 and b1 / 2 > h1: the two arms of the condition scale
WIDE = FIG5.replace(name="wide", b1=0.09, h1=0.01, t_min=0.5, t_max=40.0)


def poses_and_loads(n: int, seed: int, weight: float) -> tuple[np.ndarray, ...]:
    """Random poses and loads: each load component alone, then all three together."""
    rng = np.random.default_rng(seed)
    th, ph = rng.uniform(-np.pi, np.pi, (2, n))
    load = rng.uniform(-3.0, 3.0, (n, 3)) * np.array([weight, weight, 0.05 * weight])
    quarter = n // 4
    for k in range(3):  # f_x alone, f_y alone, m_z alone
        keep = np.zeros(3, dtype=bool)
        keep[k] = True
        load[k * quarter:(k + 1) * quarter, ~keep] = 0.0
    return th, ph, load[:, 0].copy(), load[:, 1].copy(), load[:, 2].copy()


def solved(design: Design, th: np.ndarray, ph: np.ndarray, fx: np.ndarray, fy: np.ndarray,
           mz: np.ndarray) -> np.ndarray:
    """``t`` with ``W t + G = 0`` by a linear solve (tdesign.statics' unit-column ``W``)."""
    g = np.stack([fx, fy, mz], axis=-1)
    return np.linalg.solve(wrench_matrix(design, th, ph), -g[..., None])[..., 0]


@pytest.mark.parametrize("design", [FIG1A, FIG5, FLOOR, WIDE], ids=lambda d: d.name)
def test_tensions_under_any_load_are_the_linear_solve(design: Design) -> None:
    th, ph, fx, fy, mz = poses_and_loads(240, 7, design.weight)
    p, scale = design_params(design), _condition_scale(design)
    tensions = np.full((th.size, 3), np.nan)
    well = np.zeros(th.size, dtype=np.bool_)
    kg.flat_tensions_wrench(p, scale, np.cos(th), np.sin(th), np.cos(ph), np.sin(ph), fx, fy, mz, tensions, well)
    want = solved(design, th, ph, fx, fy, mz)
    det = np.abs(det_w(design, th, ph))
    clear = np.abs(det - scale) > 1e-6 * scale  # not at the threshold itself
    assert np.array_equal(well[clear], det[clear] > scale)
    ok = det > 1e-3  # away from singularities the two agree closely
    size = np.abs(want[ok]).max(axis=-1, keepdims=True) + design.weight
    np.testing.assert_allclose(tensions[ok] / size, want[ok] / size, rtol=0.0, atol=1e-9)
    assert ok.sum() > 150


def test_the_weight_as_a_load_gives_the_weight_only_kernels_bit_for_bit() -> None:
    rng = np.random.default_rng(11)
    for design in (FIG1A, FLOOR, WIDE):
        p, scale = design_params(design), _condition_scale(design)
        th, ph = rng.uniform(-np.pi, np.pi, (2, 300))
        ct, st, cp, sp = np.cos(th), np.sin(th), np.cos(ph), np.sin(ph)
        zero = np.zeros(th.size)
        for s in (scale, 1e-2, 0.0):
            for decide in (False, True):
                plain = np.full(th.size, 9, dtype=np.uint8)
                loaded = np.full(th.size, 9, dtype=np.uint8)
                kg.flat_states(p, s, ct, st, cp, sp, decide, plain)
                kg.flat_states_wrench(p, s, ct, st, cp, sp, zero, zero - design.weight, zero, decide, loaded)
                assert np.array_equal(plain, loaded)
                assert set(np.unique(plain)) <= ({0, 1} if decide else {0, 1, 2})
        # and the tensions are those of pose_state's closed form (feasible exactly where inside)
        tensions = np.empty((th.size, 3))
        well = np.empty(th.size, dtype=np.bool_)
        kg.flat_tensions_wrench(p, scale, ct, st, cp, sp, zero, zero - design.weight, zero, tensions, well)
        states = np.empty(th.size, dtype=np.uint8)
        kg.flat_states(p, scale, ct, st, cp, sp, True, states)
        inside = ((tensions >= design.t_min) & (tensions <= design.t_max)).all(axis=1)
        assert np.array_equal(states.astype(bool), inside)


@pytest.mark.parametrize("design", [FIG1A, FLOOR, WIDE], ids=lambda d: d.name)
def test_states_under_any_load_are_the_bounds_on_the_solved_tensions(design: Design) -> None:
    th, ph, fx, fy, mz = poses_and_loads(240, 3, design.weight)
    th[:2] = np.nan  # no pose: infeasible
    ph[2:4] = np.nan
    p, scale = design_params(design), _condition_scale(design)
    ct, st, cp, sp = np.cos(th), np.sin(th), np.cos(ph), np.sin(ph)
    want = np.nan_to_num(solved(design, np.nan_to_num(th), np.nan_to_num(ph), fx, fy, mz), nan=-1.0)
    margin = np.minimum(want - design.t_min, design.t_max - want).min(axis=1)
    inside = margin >= 0.0
    det = np.abs(det_w(design, np.nan_to_num(th), np.nan_to_num(ph)))
    clear = (np.abs(margin) > 1e-7 * design.t_max) & (np.abs(det - scale) > 1e-6 * scale)
    for decide in (True, False):
        states = np.full(th.size, 9, dtype=np.uint8)
        kg.flat_states_wrench(p, scale, ct, st, cp, sp, fx, fy, mz, decide, states)
        assert (states[:4] == kg.INFEASIBLE).all()
        expected = np.where(inside, kg.FEASIBLE, kg.INFEASIBLE)
        if not decide:
            expected = np.where(det > scale, expected, kg.UNDECIDED)
        assert np.array_equal(states[4:][clear[4:]], expected[4:][clear[4:]])
    assert 0 < inside[4:].sum() < th.size - 4  # both verdicts are met


def test_a_threshold_above_every_pose_leaves_each_loaded_pose_undecided() -> None:
    th, ph, fx, fy, mz = poses_and_loads(40, 9, FIG5.weight)
    p = design_params(FIG5)
    states = np.empty(th.size, dtype=np.uint8)
    kg.flat_states_wrench(p, 1e30, np.cos(th), np.sin(th), np.cos(ph), np.sin(ph), fx, fy, mz, False, states)
    assert (states == kg.UNDECIDED).all()
    tensions = np.empty((th.size, 3))
    well = np.ones(th.size, dtype=np.bool_)
    kg.flat_tensions_wrench(p, 1e30, np.cos(th), np.sin(th), np.cos(ph), np.sin(ph), fx, fy, mz, tensions, well)
    assert not well.any()
    kg.flat_tensions_wrench(p, 0.0, np.cos(th), np.sin(th), np.cos(ph), np.sin(ph), fx, fy, mz, tensions, well)
    assert well.all()


def test_each_tension_bound_is_closed() -> None:
    # the bounds are t_min <= t <= t_max, as in the LP: a design whose bounds are a pose's
    # smallest and largest computed tensions bit for bit keeps the pose, the next float
    # beyond either drops it; poses picked so that each cable is the smallest and the largest
    base = FIG5.replace(t_min=0.0, t_max=1e4)
    p0 = design_params(base)
    covered: set[tuple[bool, int, int]] = set()
    for th in np.linspace(-3.0, 3.0, 13):
        for ph in np.linspace(-3.0, 3.0, 13):
            trig = (math.cos(th), math.sin(th), math.cos(ph), math.sin(ph))
            for load in ((0.0, -base.weight, 0.0), (0.3, -2.0, 0.004)):
                weight_only = load[0] == 0.0
                t = kg.pose_tensions_wrench(p0, 0.0, *trig, *load)[:3]
                key = (weight_only, int(np.argmin(t)), int(np.argmax(t)))
                if key in covered or not min(t) > 0.05 or not max(t) < 1e3:
                    continue
                covered.add(key)
                lo, hi = min(t), max(t)
                for t_min, t_max, want in ((lo, hi, kg.FEASIBLE), (np.nextafter(lo, np.inf), hi, kg.INFEASIBLE),
                                           (lo, np.nextafter(hi, 0.0), kg.INFEASIBLE)):
                    p = design_params(base.replace(t_min=float(t_min), t_max=float(t_max)))
                    if weight_only:
                        got = kg.pose_state(p, 0.0, *trig, True)
                    else:
                        got = kg.pose_state_wrench(p, 0.0, *trig, *load, True)
                    assert got == want, (th, ph, load, t_min, t_max)
    for weight_only in (True, False):  # each cable met each bound, under each load
        assert {a for w, a, _ in covered if w == weight_only} == {b for w, _, b in covered if w == weight_only} == {
            0, 1, 2}


@pytest.mark.parametrize("kernel", [kg.grid_rows, kg.grid_rows_serial], ids=["parallel", "serial"])
def test_grid_rows_fill_only_the_rows_asked_for(kernel: object) -> None:
    p, n, first = design_params(FIG5), 8, 3
    axis = np.linspace(-3.0, 3.0, n)
    c, s = np.cos(axis), np.sin(axis)
    for decide, scale in ((True, 1e30), (False, 1e30), (True, 0.0)):
        state = np.full((n, n), 7, dtype=np.uint8)
        antagonistic = np.zeros((n, n), dtype=bool)
        counts = np.full(n, -1, dtype=np.int64)
        kernel(p, scale, c, s, c, s, first, decide, False, state, antagonistic, counts)  # type: ignore[operator]
        assert (state[:first] == 7).all()
        assert (counts[:first] == -1).all()
        if decide:  # closed form everywhere, even where it is ill conditioned
            assert set(np.unique(state[first:])) == {kg.INFEASIBLE, kg.FEASIBLE}
            assert (counts[first:] == 0).all()
        else:
            assert (state[first:] == kg.UNDECIDED).all()
            assert (counts[first:] == n).all()


def test_an_attachment_on_the_base_line_is_not_antagonistic() -> None:
    # theta = pi/2 given by its exact cosine and sine, dyadic sizes: the lower lateral
    # attachment lies on the base line (y = 0 bit for bit), which is not above it (y > 0,
    # tdesign.geometry.is_antagonistic); a hair higher it is
    design = FIG5.replace(h0=0.0625, l0=0.125, b1=0.25, h1=0.03125)
    p = design_params(design)
    for sp, want in ((0.5, False), (0.5 + 1e-15, True)):
        cp = math.sqrt(1.0 - sp * sp)
        state = np.empty((1, 1), dtype=np.uint8)
        antagonistic = np.full((1, 1), not want)
        counts = np.empty(1, dtype=np.int64)
        kg.grid_rows_serial(p, 0.0, np.array([0.0]), np.array([1.0]), np.array([cp]), np.array([sp]), 0, True, False,
                            state, antagonistic, counts)
        assert antagonistic[0, 0] == want


def test_a_singular_pose_is_never_well_conditioned() -> None:
    # theta = 0, phi = pi/2 (exact cosines): all three cables vertical, det W = 0 bit for bit;
    # even a zero threshold leaves it to the LP (|det| > 0 fails)
    p = design_params(FIG5)
    trig = (1.0, 0.0, 0.0, 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):  # 0 / 0 in plain Python (NUMBA_DISABLE_JIT)
        assert kg.pose_columns(p, *trig)[12] == 0.0
        assert kg.pose_state(p, 0.0, *trig, False) == kg.UNDECIDED
        assert not kg.pose_tensions_wrench(p, 0.0, *trig, 0.1, -1.0, 0.01)[3]
        assert kg.pose_state_wrench(p, 0.0, *trig, 0.1, -1.0, 0.01, False) == kg.UNDECIDED
