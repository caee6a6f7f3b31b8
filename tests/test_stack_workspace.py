"""The joint-space static workspace of a stack: N = 1 is the single module, s2's reference."""

from __future__ import annotations

import numpy as np
import pytest

from tdesign.design import BUILTIN_DESIGNS
from tdesign.errors import InputError
from tdesign.stack import BUILTIN_STACKS, Stack
from tdesign.stack.statics import module_feasibility
from tdesign.stack.workspace import ROUNDING_TOLERANCE, check_stack_grid, joint_workspace, sobol_angles
from tdesign.workspace import classify_grid, grid_axis

#: MODEL.md, "Stacks": the feasible share of s2's 4-torus (grids 32^4 and 40^4, cell centres).
S2_REFERENCE = 0.01982


@pytest.mark.parametrize("name", ["fig5", "fig1a"])
def test_one_module_stack_share_is_the_single_module_share(name: str) -> None:
    design = BUILTIN_DESIGNS[name]
    w = joint_workspace(Stack.of(design), 150)
    g = classify_grid(design, 150)
    assert w.joint_fraction == pytest.approx(g.feasible.mean(), rel=1e-12)
    assert w.module_limits[0] == pytest.approx(1.0 - g.feasible.mean(), rel=1e-12)


def test_s2_share_at_32_agrees_with_the_reference() -> None:
    w = joint_workspace(BUILTIN_STACKS["s2"], 32)
    assert w.method == "grid"
    assert abs(w.joint_fraction - S2_REFERENCE) <= 1e-3 * S2_REFERENCE


def test_s2_share_at_40_differs_from_the_reference_only_by_rounded_ties() -> None:
    """At 40^4 the grid hits poses where module 2 is aligned with its load (both lateral
    tensions 0 to 1e-15 N): the count there is decided by rounding. The reference lies in
    the band between every such pose out and every such pose in, and the count is within
    1e-3 of it once the band is taken into account."""
    w = joint_workspace(BUILTIN_STACKS["s2"], 40)
    assert w.rounding_band is not None
    low, high = w.rounding_band
    assert low <= w.joint_fraction <= high
    assert low <= S2_REFERENCE <= high
    assert high - low < 0.01 * S2_REFERENCE
    assert abs(w.joint_fraction - S2_REFERENCE) <= 1e-3 * S2_REFERENCE + (high - low)


def test_module_shares_of_the_grid_count_equal_a_pose_by_pose_count() -> None:
    """On a grid without rounded ties (n not a multiple of 4: no serial alignment on it)."""
    stack = BUILTIN_STACKS["fig5-2"]
    n = 14
    w = joint_workspace(stack, n)
    a = grid_axis(n)
    t1, p1, t2, p2 = (x.ravel() for x in np.meshgrid(a, a, a, a, indexing="ij"))
    feas = module_feasibility(stack, np.stack([t1, t2], -1), np.stack([p1, p2], -1))
    assert w.joint_fraction == pytest.approx(feas.all(axis=1).mean(), rel=1e-12)
    bad = ~feas
    np.testing.assert_allclose(w.module_limits, bad.mean(axis=0), rtol=1e-12)
    alone = bad & (bad.sum(axis=1) == 1)[:, None]
    np.testing.assert_allclose(w.module_alone, alone.mean(axis=0), rtol=1e-12)


def test_sobol_estimate_of_two_modules_agrees_with_the_grid_count() -> None:
    """The grid count is itself off by up to about 0.5 % (it moves that much between grids
    64..256 and with the grid's offset), hence the 1 % beside the interval's half width."""
    stack = BUILTIN_STACKS["fig5-2"]
    grid = joint_workspace(stack, 96).joint_fraction
    est = joint_workspace(stack, samples=1 << 14, scrambles=8, sobol=True)
    assert est.method == "sobol"
    assert est.ci_low < est.joint_fraction < est.ci_high
    assert abs(est.joint_fraction - grid) <= 0.5 * (est.ci_high - est.ci_low) + 0.01 * grid
    assert est.ci_high - est.ci_low < 0.1 * est.joint_fraction


def test_sobol_estimate_is_reproducible_and_three_modules_run() -> None:
    stack = BUILTIN_STACKS["fig5-3"]
    a = joint_workspace(stack, samples=1 << 12, scrambles=4)
    b = joint_workspace(stack, samples=1 << 12, scrambles=4)
    assert a.to_dict()["joint_fraction"] == b.to_dict()["joint_fraction"]
    assert a.ci_low < a.joint_fraction < a.ci_high
    assert len(a.module_limits) == 3
    th, _ph = sobol_angles(3, 8, 1)
    assert th.shape == (8, 3)
    assert (np.abs(th) <= np.pi).all()


def test_sizes_are_refused_before_work() -> None:
    with pytest.raises(InputError, match="grid"):
        check_stack_grid("--grid", BUILTIN_STACKS["s2"], 5000)
    with pytest.raises(InputError, match="power of two"):
        check_stack_grid("--grid", BUILTIN_STACKS["fig5-3"], 64, samples=1000)
    with pytest.raises(InputError, match="at least 2"):
        check_stack_grid("--grid", BUILTIN_STACKS["fig5-3"], 64, scrambles=1)
    check_stack_grid("--grid", BUILTIN_STACKS["s2"], 64)


def test_four_modules_run_and_each_limits_a_share() -> None:
    fig5 = BUILTIN_DESIGNS["fig5"]
    stack = Stack(tuple(fig5.replace(name=f"m{k}", mass=0.01 * k, l0=0.01 + 0.002 * k) for k in range(1, 5)),
                  name="four")
    w = joint_workspace(stack, samples=1 << 11, scrambles=3)
    assert w.method == "sobol"
    assert len(w.module_limits) == 4
    assert all(0.0 < share < 1.0 for share in w.module_limits)
    assert 0.0 <= w.ci_low <= w.joint_fraction <= w.ci_high
    th, ph = sobol_angles(4, 1 << 11, 5)
    feas = module_feasibility(stack, th, ph)
    assert feas.shape == (1 << 11, 4)


def test_s2_rounding_band_at_40_is_made_of_exact_ties_of_module_2_hanging_aligned() -> None:
    """The poses of the band are module 2 in serial alignment with its weight: body 2 level or
    upside down (theta_1 + theta_2 = 0 or pi) and its central cable vertical (phi_2 + theta_1 =
    +-pi/2), where both lateral tensions are 0 in exact arithmetic; in floating point they come
    out within 1e-13 N of 0 with either sign, while every other pose's lateral tensions are far
    from 0. So the band does not depend on its tolerance, and no convention that decides these
    ties all one way (all in: closed bounds in exact arithmetic; all out) gives the reference
    within 1e-3."""
    from tdesign.stack.statics import module_tensions
    from tdesign.stack.workspace import two_module_grid

    s2 = BUILTIN_STACKS["s2"]
    n = 40
    a = grid_axis(n)
    t1, t2, p2 = (x.ravel() for x in np.meshgrid(a, a, a, indexing="ij"))
    tensions, _ = module_tensions(s2, np.stack([t1, t2], -1), np.stack([np.zeros_like(t1), p2], -1))
    lateral = np.abs(tensions[:, 1, 1:])
    tie = (lateral < 1e-13).all(axis=1)

    def on(angle: np.ndarray, period: float) -> np.ndarray:
        return np.abs(np.remainder(angle + period / 2, period) - period / 2) < 1e-9

    aligned = on(t1 + t2, np.pi) & on(p2 + t1 - np.pi / 2, np.pi)
    assert aligned.sum() == 4 * n  # per theta_1: two theta_2 and two phi_2
    np.testing.assert_array_equal(tie, aligned)
    assert lateral[~aligned].min(axis=1).min() > 1e-6  # no other pose is anywhere near a tie

    tol = ROUNDING_TOLERANCE * 200.0
    for shift in (1e-13, -1e-13):
        assert (two_module_grid(s2, n, bound_shift=shift).feasible_count
                == two_module_grid(s2, n, bound_shift=shift / 1e-13 * tol).feasible_count)
    low, high = joint_workspace(s2, n).rounding_band or (0.0, 0.0)
    assert low < S2_REFERENCE * (1 - 1e-3)
    assert high > S2_REFERENCE * (1 + 1e-3)
