"""The Clarabel feasibility LP: agrees with the closed form, exact at singular poses."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from tdesign.design import Design
from tdesign.lp import feasibility
from tdesign.statics import gravity_wrench, hadamard_ratio, tensions, wrench_matrix


def test_singular_pose_is_feasible_with_a_model_witness(fig5: Design) -> None:
    result = feasibility(fig5, np.array([0.0]), np.array([-np.pi / 2]))
    assert result.feasible[0]
    assert result.status[0] == "feasible"
    t = result.witness[0]
    np.testing.assert_allclose(t[1], t[2], rtol=0, atol=1e-7)
    np.testing.assert_allclose(t[1], (t[0] - fig5.weight) / 2, rtol=0, atol=1e-7)
    assert np.all(t >= fig5.t_min - 1e-7)
    assert np.all(t <= fig5.t_max + 1e-7)
    residual = wrench_matrix(fig5, 0.0, -np.pi / 2) @ t + gravity_wrench(fig5)
    np.testing.assert_allclose(residual, 0.0, rtol=0, atol=1e-7)


def test_singular_pose_is_infeasible_when_bounds_forbid_the_witness(fig5: Design) -> None:
    # t_left = t_right = (t_central - m g)/2 needs t_central >= m g; forbid it.
    tight = fig5.replace(t_max=0.4)
    assert not feasibility(tight, np.array([0.0]), np.array([-np.pi / 2])).feasible[0]


@given(st.integers(0, 2**31 - 1))
def test_lp_agrees_with_closed_form_away_from_singularities(seed: int) -> None:
    design = Design()
    rng = np.random.default_rng(seed)
    th, ph = rng.uniform(-np.pi, np.pi, (2, 64))
    t = tensions(design, th, ph)
    closed = np.all((t >= design.t_min) & (t <= design.t_max), axis=-1)
    margin = np.min(np.minimum(np.abs(t - design.t_min), np.abs(t - design.t_max)), axis=-1)
    keep = (hadamard_ratio(design, th, ph) > 1e-6) & (margin > 1e-6)
    result = feasibility(design, th, ph)
    np.testing.assert_array_equal(result.feasible[keep], closed[keep])
    feas = result.feasible & keep
    np.testing.assert_allclose(result.witness[feas], t[feas], rtol=1e-6, atol=1e-6)


def test_batched_and_per_pose_solves_agree(fig5: Design) -> None:
    rng = np.random.default_rng(3)
    th, ph = rng.uniform(-np.pi, np.pi, (2, 150))
    a = feasibility(fig5, th, ph, batch=1)
    b = feasibility(fig5, th, ph)
    np.testing.assert_array_equal(a.feasible, b.feasible)
    np.testing.assert_allclose(a.slack, b.slack, rtol=1e-5, atol=1e-7)


def test_solver_settings_are_the_documented_ones() -> None:
    """Quiet, gap and feasibility tolerances 1e-11, presolve off: the settings
    :func:`tdesign.lp.solver_settings` documents for every program of tdesign (no test pose
    shows presolve's effect on the answer, so the settings themselves are checked)."""
    from tdesign.lp import solver_settings

    s = solver_settings()
    assert s.verbose is False
    assert s.presolve_enable is False
    assert (s.tol_gap_abs, s.tol_gap_rel, s.tol_feas) == (1e-11, 1e-11, 1e-11)


def test_a_load_per_pose_is_the_same_program_as_that_load_for_every_pose(fig5: Design) -> None:
    """``w_p`` of shape ``(n, 3)`` (a module of a stack): each pose is decided as with its own
    load given for every pose, in blocks and alone."""
    from tdesign.lp import feasibility_from_wrench, slack_tolerance

    fig5 = fig5.replace(t_min=0.1)  # both bounds in play
    rng = np.random.default_rng(8)
    n = 40
    th, ph = rng.uniform(-np.pi, np.pi, (2, n))
    w = wrench_matrix(fig5, th, ph)
    loads = gravity_wrench(fig5) * rng.uniform(0.5, 1.5, (n, 1)) + rng.uniform(-0.05, 0.05, (n, 3))
    tol = slack_tolerance(fig5)
    for batch in (1, 5):
        both = feasibility_from_wrench(w, loads, fig5.t_min, fig5.t_max, tol, batch)
        for k in range(n):
            one = feasibility_from_wrench(w[k:k + 1], loads[k], fig5.t_min, fig5.t_max, tol, 1)
            assert both.feasible[k] == one.feasible[0], (batch, k)
            np.testing.assert_allclose(both.slack[k], one.slack[0], rtol=1e-5, atol=1e-7)
            if one.feasible[0]:
                residual = w[k] @ both.witness[k] + loads[k]
                np.testing.assert_allclose(residual, 0.0, atol=1e-6)
        assert both.feasible.any()
        assert (~both.feasible).any()


def test_a_load_per_pose_broadcasts_over_a_grid_of_poses(fig5: Design) -> None:
    """Wrenches of shape (2, 5, 3, 3) with loads of shape (5, 3): each row of poses takes the
    same five loads, as the loads broadcast to (2, 5, 3) would give."""
    from tdesign.lp import feasibility_from_wrench, slack_tolerance

    rng = np.random.default_rng(4)
    th, ph = rng.uniform(-np.pi, np.pi, (2, 2, 5))
    w = wrench_matrix(fig5, th, ph)
    loads = gravity_wrench(fig5) * rng.uniform(0.5, 1.5, (5, 1))
    tol = slack_tolerance(fig5)
    got = feasibility_from_wrench(w, loads, fig5.t_min, fig5.t_max, tol)
    want = feasibility_from_wrench(w, np.broadcast_to(loads, (2, 5, 3)).copy(), fig5.t_min, fig5.t_max, tol)
    assert got.feasible.shape == (2, 5)
    np.testing.assert_array_equal(got.feasible, want.feasible)
    np.testing.assert_allclose(got.slack, want.slack, rtol=1e-6, atol=1e-9)
