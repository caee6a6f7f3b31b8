"""Figures of a stack (tdesign.plots.stack)."""

from __future__ import annotations

import numpy as np
import pytest

from tdesign.plots.stack import arm_points, draw_arm, draw_tip_ellipse, tip_stiffness_curves
from tdesign.stack import BUILTIN_STACKS
from tdesign.stack import elastic as se
from tdesign.stack.modulation import stack_modulation


@pytest.fixture(scope="module")
def s2_equilibrium():
    e = se.narrow_equilibrium(BUILTIN_STACKS["s2"], [30.0, 15.0, 30.0, 15.0])
    assert e is not None
    return e


def test_arm_points_put_each_cable_at_its_length(s2_equilibrium):
    stack = BUILTIN_STACKS["s2"]
    pts = arm_points(stack, s2_equilibrium.q)
    for k, part in enumerate(pts):
        lengths = np.hypot(*(part["fixed"] - part["moving"]).T)
        # order (A, B, C) here; cables (central, left, right) in the equilibrium
        np.testing.assert_allclose(lengths[[2, 0, 1]], s2_equilibrium.length[k], rtol=1e-12)
    # module 2's fixed triangle rides on body 1: its base midpoint is P_1
    np.testing.assert_allclose(pts[1]["fixed"][:2].mean(axis=0), s2_equilibrium.q[0, :2], atol=1e-15)


def test_draw_arm_draws_every_cable(s2_equilibrium):
    ax = draw_arm(BUILTIN_STACKS["s2"], s2_equilibrium)
    cables = [ln for ln in ax.lines if len(ln.get_xdata()) == 2]
    assert len(cables) == 2 * 3 + 1  # three cables a module, and the ground line
    tip = [ln for ln in ax.lines if ln.get_marker() == "*"]
    assert len(tip) == 1
    np.testing.assert_allclose([tip[0].get_xdata()[0], tip[0].get_ydata()[0]], s2_equilibrium.tip)


def test_tip_ellipse_has_the_compliances_as_semi_axes(s2_equilibrium):
    ax = draw_arm(BUILTIN_STACKS["s2"], s2_equilibrium)
    draw_tip_ellipse(s2_equilibrium, ax, force=2.0, magnify=3.0)
    line = ax.lines[-1]
    r = np.hypot(line.get_xdata() - s2_equilibrium.tip[0], line.get_ydata() - s2_equilibrium.tip[1])
    assert r.max() == pytest.approx(6.0 / s2_equilibrium.k_tip_min, rel=1e-12)
    assert r.min() == pytest.approx(6.0 / s2_equilibrium.k_tip_max, rel=1e-3)


def test_tip_stiffness_curves_draw_each_stack():
    r = stack_modulation(BUILTIN_STACKS["s2"])
    fig = tip_stiffness_curves({"s2": r})
    ax = fig.axes[0]
    np.testing.assert_allclose(ax.lines[0].get_ydata(), r.curve_k_tip_min)
    assert ax.get_legend().get_texts()[0].get_text() == "s2: k_tip_min"


def test_draw_arm_at_a_rigid_pose_puts_the_tip_at_the_frames_tip():
    from tdesign.stack import stack_pose

    stack = BUILTIN_STACKS["fig5-3"]
    theta, phi = np.array([0.2, -0.3, 0.4]), np.array([-1.4, -1.7, -1.9])
    pose = stack_pose(stack, theta, phi)
    q = np.concatenate([pose.position, pose.orientation[:, None]], axis=-1)
    ax = draw_arm(stack, q)
    tip = next(ln for ln in ax.lines if ln.get_marker() == "*")
    np.testing.assert_allclose([tip.get_xdata()[0], tip.get_ydata()[0]], pose.tip, atol=1e-15)
    cables = [ln for ln in ax.lines if len(ln.get_xdata()) == 2]
    assert len(cables) == 3 * 3 + 1
