"""The general-load closed form and the 4-torus kernels against slow, obvious versions."""

from __future__ import annotations

import numpy as np
import pytest
from test_kernels_grid import random_designs

from tdesign.design import BUILTIN_DESIGNS
from tdesign.geometry import forward
from tdesign.kernels import design_params
from tdesign.kernels import grid as kg
from tdesign.kernels import stack_grid as ks
from tdesign.stack import BUILTIN_STACKS, Stack
from tdesign.stack.statics import _scale
from tdesign.stack.workspace import two_module_grid
from tdesign.statics import tensions, wrench_matrix
from tdesign.workspace import grid_axis

FIG5 = BUILTIN_DESIGNS["fig5"]


def test_weight_as_a_general_load_gives_the_single_module_states_bit_for_bit() -> None:
    rng = np.random.default_rng(10)
    th, ph = rng.uniform(-np.pi, np.pi, (2, 50_000))
    ct, st, cp, sp = np.cos(th), np.sin(th), np.cos(ph), np.sin(ph)
    for design in [FIG5, BUILTIN_DESIGNS["fig1a"], *random_designs(4, 11)]:
        p, scale = design_params(design), _scale(design)
        for decide in (False, True):
            single = np.empty(th.size, dtype=np.uint8)
            general = np.empty(th.size, dtype=np.uint8)
            kg.flat_states(p, scale, ct, st, cp, sp, decide, single)
            zero = np.zeros(th.size)
            kg.flat_states_wrench(p, scale, ct, st, cp, sp, zero, zero - design.weight, zero, decide, general)
            np.testing.assert_array_equal(general, single)


def test_general_load_tensions_solve_the_balance() -> None:
    rng = np.random.default_rng(12)
    design = FIG5
    th, ph = rng.uniform(-np.pi, np.pi, (2, 3000))
    load = rng.normal(size=(3000, 3)) * np.array([1.0, 1.0, 0.05])
    t = np.empty((3000, 3))
    well = np.empty(3000, dtype=np.bool_)
    kg.flat_tensions_wrench(design_params(design), _scale(design), np.cos(th), np.sin(th), np.cos(ph), np.sin(ph),
                            load[:, 0].copy(), load[:, 1].copy(), load[:, 2].copy(), t, well)
    w = wrench_matrix(design, th, ph)
    solved = np.linalg.solve(w, -load[..., None])[..., 0]
    good = np.abs(np.linalg.det(w)) > 1e-2
    np.testing.assert_allclose(t[good], solved[good], rtol=1e-9, atol=1e-9)
    # the weight alone: the single module's tensions
    zero = np.zeros(3000)
    kg.flat_tensions_wrench(design_params(design), _scale(design), np.cos(th), np.sin(th), np.cos(ph), np.sin(ph),
                            zero, zero - design.weight, zero, t, well)
    np.testing.assert_allclose(t[good], tensions(design, th[good], ph[good]), rtol=1e-12)


def _stacks() -> list[Stack]:
    d = random_designs(4, 13)
    return [
        BUILTIN_STACKS["s2"],
        BUILTIN_STACKS["fig5-2"],
        Stack((d[0].replace(mass=0.03), d[1].replace(mass=0.05)), name="r1"),
        Stack((FIG5.replace(mass=0.01, t_max=120.0), d[2].replace(mass=0.08)), name="r2"),
    ]


@pytest.mark.parametrize("n", [10, 14])
def test_interval_count_equals_every_pose_evaluated_on_its_own(n: int) -> None:
    axis = grid_axis(n)
    for stack in _stacks():
        d1, d2 = stack.modules
        th2, ph2 = np.meshgrid(axis, axis, indexing="ij")
        p2l = forward(d2, th2, ph2)
        state = np.empty((n, n, n, n), dtype=np.uint8)
        w2 = d2.mass * d2.g
        ks.brute_force_states(design_params(d1), _scale(d1), design_params(d2), _scale(d2), axis, axis, axis, axis,
                              np.ascontiguousarray(p2l[..., 0]), np.ascontiguousarray(p2l[..., 1]),
                              d1.mass * d1.g + w2, w2, state)
        g = two_module_grid(stack, n, "closed-form")
        ok1 = state >= 2
        ok2 = (state & 1) == 1
        np.testing.assert_array_equal(g.in_all, ok1.sum(axis=(2, 3)))
        np.testing.assert_array_equal(g.in_feasible, (ok1 & ok2).sum(axis=(2, 3)))
        assert g.feasible_count == int((ok1 & ok2).sum())


def test_orientation_span_of_a_mask_is_the_smallest_covering_arc() -> None:
    rng = np.random.default_rng(14)
    bins = 64
    width = 2 * np.pi / bins
    draw = rng.integers(0, 2**63, size=(2, 30, 1), dtype=np.uint64)
    masks = draw[0] & draw[1]
    masks[0, 0] = np.uint64(0)
    masks[1, 0] = np.uint64(1) << np.uint64(5)
    masks[2, 0] = (np.uint64(1) << np.uint64(63)) | np.uint64(1)  # across the seam: two adjacent bins
    out = np.empty(masks.shape)
    ks.orientation_spans(masks, bins, width, out)
    for r in range(30):
        bits = [(int(masks[r, 0]) >> b) & 1 for b in range(bins)]
        if not any(bits):
            assert np.isnan(out[r, 0])
            continue
        gap = best = 0
        for b in bits + bits:
            gap = gap + 1 if b == 0 else 0
            best = max(best, gap)
        assert out[r, 0] == pytest.approx((bins - min(best, bins - 1) - 1) * width)
    assert out[1, 0] == 0.0
    assert out[2, 0] == pytest.approx(width)
