"""Statics of a stack: each module's tensions under its own load, checked body by body."""

from __future__ import annotations

import numpy as np
import pytest

from tdesign.design import BUILTIN_DESIGNS
from tdesign.geometry import attachment_points, fixed_points
from tdesign.stack import BUILTIN_STACKS, Stack
from tdesign.stack.statics import (
    classify_stack_poses,
    module_feasibility,
    module_tensions,
    moment_interval_lp,
    pose_report,
    stack_statics,
)
from tdesign.statics import hadamard_ratio, tensions
from tdesign.workspace import classify_poses

FIG5 = BUILTIN_DESIGNS["fig5"]
FIG1A = BUILTIN_DESIGNS["fig1a"]


def three_different() -> Stack:
    """Three modules that differ in every size, bound and mass."""
    return Stack((
        FIG1A.replace(mass=0.03, t_max=150.0),
        FIG5.replace(l0=0.02, b1=0.07, h0=0.05, mass=0.02),
        FIG1A.replace(h1=0.025, b0=0.06, mass=0.04, t_min=0.5),
    ), name="three")


def _rot(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)


def test_one_module_stack_tensions_are_the_single_module_tensions() -> None:
    rng = np.random.default_rng(1)
    for design in (FIG5, FIG1A):
        th, ph = rng.uniform(-np.pi, np.pi, (2, 2000))
        keep = hadamard_ratio(design, th, ph) > 1e-3
        t, well = module_tensions(Stack.of(design), th[keep, None], ph[keep, None])
        assert well.all()
        single = tensions(design, th[keep], ph[keep])
        np.testing.assert_allclose(t[:, 0], single, rtol=1e-12, atol=1e-12 * design.weight)


def test_one_module_stack_feasibility_is_the_single_module_feasibility() -> None:
    rng = np.random.default_rng(2)
    th, ph = rng.uniform(-np.pi, np.pi, (2, 20000))
    for design in (FIG5, FIG1A):
        mine = classify_stack_poses(Stack.of(design), th[:, None], ph[:, None])
        np.testing.assert_array_equal(mine, classify_poses(design, th, ph))


def test_free_body_balance_of_every_body_from_the_cable_end_points() -> None:
    """Each body: its own module's cables, the cables of the module above, its weight.

    Built in the world frame from the end points alone (frames composed here with
    rotation matrices), independent of the cut formula of the loads.
    """
    stack = three_different()
    rng = np.random.default_rng(3)
    n = 10_000
    th, ph = rng.uniform(-np.pi, np.pi, (2, n, stack.n_modules))
    well_conditioned = np.ones(n, dtype=bool)
    for k, d in enumerate(stack.modules):
        well_conditioned &= hadamard_ratio(d, th[:, k], ph[:, k]) > 1e-2
    th, ph = th[well_conditioned], ph[well_conditioned]
    assert th.shape[0] > 1000
    t, well = module_tensions(stack, th, ph)
    assert well.all()
    # world frames of the bodies: origin and rotation of body k-1 for module k
    origin = np.zeros((th.shape[0], 2))
    angle = np.zeros(th.shape[0])
    fixed_w, moving_w, tips = [], [], []
    for k, d in enumerate(stack.modules):
        rot = _rot(angle)
        fixed_w.append(origin[:, None, :] + np.einsum("nij,cj->nci", rot, fixed_points(d)))
        moving_w.append(origin[:, None, :] + np.einsum("nij,ncj->nci", rot, attachment_points(d, th[:, k], ph[:, k])))
        p_local = attachment_points(d, th[:, k], ph[:, k])[:, 1:].mean(axis=1)  # P: midpoint of A1 B1
        origin = origin + np.einsum("nij,nj->ni", rot, p_local)
        angle = angle + th[:, k]
        tips.append(origin.copy())
    g = stack.g
    for k, d in enumerate(stack.modules):
        force = np.zeros((th.shape[0], 2))
        moment = np.zeros(th.shape[0])
        centre = tips[k]

        def pull(at: np.ndarray, towards: np.ndarray, tension: np.ndarray, centre: np.ndarray = centre) -> None:
            nonlocal force, moment
            u = towards - at
            f = tension[:, None] * u / np.linalg.norm(u, axis=-1, keepdims=True)
            force = force + f
            r = at - centre
            moment = moment + r[:, 0] * f[:, 1] - r[:, 1] * f[:, 0]

        for c in range(3):  # own cables pull the moving ends towards the base
            pull(moving_w[k][:, c], fixed_w[k][:, c], t[:, k, c])
        if k + 1 < stack.n_modules:  # the module above pulls the fixed ends up towards its moving ends
            for c in range(3):
                pull(fixed_w[k + 1][:, c], moving_w[k + 1][:, c], t[:, k + 1, c])
        force[:, 1] -= d.mass * g
        assert np.abs(force).max() < 1e-12, (k, np.abs(force).max())
        assert np.abs(moment).max() < 1e-12, (k, np.abs(moment).max())


def test_feasibility_per_module_matches_tensions_within_bounds() -> None:
    stack = three_different()
    rng = np.random.default_rng(4)
    th, ph = rng.uniform(-np.pi, np.pi, (2, 5000, 3))
    t, well = module_tensions(stack, th, ph)
    feas = module_feasibility(stack, th, ph)
    lo = np.array([d.t_min for d in stack.modules])[:, None]
    hi = np.array([d.t_max for d in stack.modules])[:, None]
    within = ((t >= lo) & (t <= hi)).all(axis=-1)
    np.testing.assert_array_equal(feas[well], within[well])


def test_singular_module_pose_is_decided_by_its_lp() -> None:
    """s2 hanging straight down at Q* in both modules: every cable vertical, det W = 0,
    and the LP finds the line of balancing tensions."""
    s2 = BUILTIN_STACKS["s2"]
    s = stack_statics(s2, [0.0, 0.0], [-np.pi / 2, -np.pi / 2])
    assert s.source == ("lp", "lp")
    assert s.feasible
    np.testing.assert_allclose(s.load[:, 2], 0.0, atol=1e-15)
    # the witness balances: t_left = t_right = (t_central - load) / 2 on each module
    weights = [sum(s2.masses) * s2.g, s2.masses[1] * s2.g]
    for k in range(2):
        tc, tl, tr = s.tensions[k]
        assert tl + tr == pytest.approx(tc - weights[k], abs=1e-6)


def test_limiting_module_and_cable_of_an_infeasible_pose() -> None:
    stack = three_different()
    rng = np.random.default_rng(5)
    th, ph = rng.uniform(-np.pi, np.pi, (2, 40, 3))
    seen_bad = seen_ok = False
    for a, b in zip(th, ph, strict=True):
        s = stack_statics(stack, a, b)
        module, cable = s.limiting
        if s.feasible:
            seen_ok = True
            assert s.margin.min() >= -1e-9
        else:
            seen_bad = True
            assert not s.module_feasible[module - 1]
            assert s.slack[module - 1] > 0
        assert cable in ("central", "left", "right")
    assert seen_bad
    report = pose_report(stack, th[0], ph[0])
    assert report["n_modules"] == 3
    assert len(report["modules"]) == 3
    del seen_ok


def test_moment_interval_by_lp_agrees_with_the_closed_form_interval() -> None:
    from tdesign.kernels import design_params
    from tdesign.kernels import stack_grid as ks
    from tdesign.stack.statics import _scale

    s2 = BUILTIN_STACKS["s2"]
    d1 = s2.modules[0]
    force = sum(s2.masses) * s2.g
    from tdesign.workspace import grid_axis

    axis = grid_axis(24)
    low = np.empty((24, 24))
    high = np.empty((24, 24))
    well = np.empty((24, 24), dtype=np.bool_)
    c, s = np.cos(axis), np.sin(axis)
    ks.moment_intervals(design_params(d1), _scale(d1), c, s, c, s, force, low, high, well)
    full = np.argwhere(low <= high)
    empty = np.argwhere(~(low <= high))
    assert len(full) >= 4
    for i, j in full[:: max(1, len(full) // 6)]:
        lo, hi = moment_interval_lp(d1, float(axis[i]), float(axis[j]), force)
        assert lo == pytest.approx(low[i, j], abs=1e-7 * max(1.0, abs(low[i, j])))
        assert hi == pytest.approx(high[i, j], abs=1e-7 * max(1.0, abs(high[i, j])))
    for i, j in empty[:: max(1, len(empty) // 4)]:
        lo, hi = moment_interval_lp(d1, float(axis[i]), float(axis[j]), force)
        assert not lo <= hi - 1e-9
