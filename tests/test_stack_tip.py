"""The tip's static workspace: N = 1 is the single module's Cartesian workspace; the
two-module map cell by cell against an obvious search."""

from __future__ import annotations

import numpy as np
import pytest

from tdesign.design import BUILTIN_DESIGNS
from tdesign.errors import InputError
from tdesign.geometry import forward, inverse
from tdesign.stack import BUILTIN_STACKS, Stack
from tdesign.stack.statics import classify_stack_poses
from tdesign.stack.tip import PARALLEL, SERIAL, module_singular_flags, tip_workspace
from tdesign.statics import det_w
from tdesign.workspace import cartesian_workspace, grid_axis


@pytest.mark.parametrize("name", ["fig5", "fig1a"])
def test_one_module_tip_area_is_the_single_module_cartesian_area(name: str) -> None:
    design = BUILTIN_DESIGNS[name]
    tip = tip_workspace(Stack.of(design), cells=120)
    assert tip.area == pytest.approx(cartesian_workspace(design, 120).area, rel=1e-12)
    assert tip.method == "cartesian"
    assert 0 < tip.area_error < tip.area


def test_every_path_maps_a_one_module_tip_on_its_joint_grid() -> None:
    """The API, ``evaluate`` and ``tdesign workspace`` take a one-module stack's tip map on
    the joint grid (the design's Cartesian grid), unless tip_cells says otherwise."""
    import tdesign
    from tdesign.stack.metrics import stack_evaluation
    from tdesign.stack.tip import tip_cells_for

    design = BUILTIN_DESIGNS["fig5"]
    one = Stack.of(design)
    assert tip_cells_for(one, 90, None) == 90
    assert tip_cells_for(one, 90, 40) == 40
    assert tip_cells_for(BUILTIN_STACKS["s2"], 90, None) is None
    area = cartesian_workspace(design, 90).area
    assert tdesign.stack_workspace(one, grid=90).tip.area == pytest.approx(area, rel=1e-12)
    record = stack_evaluation(one, 90, ("workspace",)).record
    assert record["tip_area_m2"] == pytest.approx(area, rel=1e-12)


def _reached_slowly(stack: Stack, n: int, x: float, y: float) -> bool:
    """Any (theta_1, phi_1) node of module 1's grid with a module-2 branch to (x, y), all feasible."""
    d1, d2 = stack.modules
    axis = grid_axis(n)
    th1, ph1 = (a.ravel() for a in np.meshgrid(axis, axis, indexing="ij"))
    p1 = forward(d1, th1, ph1)
    c, s = np.cos(th1), np.sin(th1)
    dx, dy = x - p1[:, 0], y - p1[:, 1]
    th2, ph2, valid = inverse(d2, c * dx + s * dy, -s * dx + c * dy)
    for b in range(2):
        ok = valid[:, b]
        theta = np.stack([th1[ok], th2[ok, b]], -1)
        phi = np.stack([ph1[ok], ph2[ok, b]], -1)
        if theta.size and classify_stack_poses(stack, theta, phi, "closed-form").any():
            return True
    return False


def test_two_module_map_agrees_cell_by_cell_with_an_obvious_search() -> None:
    stack = BUILTIN_STACKS["s2"]
    n = 24
    tip = tip_workspace(stack, cells=40, grid=n)
    assert tip.method == "grid"
    assert tip.reached.any()
    rng = np.random.default_rng(20)
    reached = np.argwhere(tip.reached)
    # unreached cells next to reached ones: where a wrong decision would show
    near = np.argwhere(~tip.reached & (np.roll(tip.reached, 1, 0) | np.roll(tip.reached, -1, 0)))
    for cells in (reached, near):
        for a, b in cells[rng.choice(len(cells), size=min(25, len(cells)), replace=False)]:
            assert _reached_slowly(stack, n, tip.x[a], tip.y[b]) == bool(tip.reached[a, b]), (a, b)
    assert tip.area == pytest.approx(tip.reached.sum() * tip.cell_area)
    assert tip.area_error >= tip.boundary_area > 0
    spans = tip.orientation_range[tip.reached]
    assert np.isfinite(spans).all()
    assert (spans >= 0).all()
    assert (spans < 2 * np.pi).all()
    assert np.isnan(tip.orientation_range[~tip.reached]).all()


def test_three_module_map_from_sobol_points() -> None:
    tip = tip_workspace(BUILTIN_STACKS["fig5-3"], cells=24, samples=1 << 14)
    assert tip.method == "sobol"
    assert tip.configurations > 0
    assert tip.area > 0
    d = tip.to_dict()
    assert d["tip_area_m2"] == tip.area
    assert np.isfinite(d["median_orientation_range_rad"])


def test_module_flags_mark_sign_changes_of_det_w_and_the_serial_alignments() -> None:
    design = BUILTIN_DESIGNS["fig5"]
    n = 64
    flags = module_singular_flags(design, n)
    axis = grid_axis(n)
    th, ph = np.meshgrid(axis, axis, indexing="ij")
    sign = np.sign(det_w(design, th, ph))
    parallel = (flags & PARALLEL) > 0
    # every cell whose right neighbour has the other sign is flagged, and no cell far from a change
    change = sign != np.roll(sign, -1, axis=1)
    assert parallel[change].all()
    same = np.ones_like(change)
    for ax in (0, 1):
        for step in (1, -1):
            same &= sign == np.roll(sign, step, axis=ax)
    assert not parallel[same].any()
    serial = (flags & SERIAL) > 0
    gap = np.abs(np.angle(np.exp(1j * (ph - th - np.pi / 2))))
    assert serial[gap < 0.5 * 2 * np.pi / n].all()


def test_bad_map_size_is_refused() -> None:
    with pytest.raises(InputError, match="tip-cells"):
        tip_workspace(BUILTIN_STACKS["s2"], cells=2)
