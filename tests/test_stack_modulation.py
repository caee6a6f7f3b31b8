"""Stiffness modulation of a stack (tdesign.stack.modulation)."""

from __future__ import annotations

import numpy as np
import pytest

from tdesign.design import BUILTIN_DESIGNS
from tdesign.errors import InputError
from tdesign.modulation import modulation
from tdesign.stack import BUILTIN_STACKS, Stack
from tdesign.stack import elastic as se
from tdesign.stack.modulation import _Branch, _Conditions, similar_cable_min, stack_modulation

FIG5 = BUILTIN_DESIGNS["fig5"]


@pytest.fixture(scope="module")
def fig5_pair():
    return modulation(FIG5), stack_modulation(Stack.of(FIG5))


@pytest.fixture(scope="module")
def s2():
    return stack_modulation(BUILTIN_STACKS["s2"])


@pytest.mark.parametrize("quantity", ["f_lo", "f_max"])
def test_one_module_stack_reproduces_the_single_modulation(fig5_pair, quantity):
    single, stack = fig5_pair
    assert stack.ok
    assert getattr(stack, quantity) == pytest.approx(getattr(single, quantity), rel=1e-9)


def test_one_module_stack_names_the_same_limits(fig5_pair):
    single, stack = fig5_pair
    assert (stack.f_lo_limit, stack.f_max_limit) == (single.f_lo_limit, single.f_max_limit)
    assert stack.f_max_module == 1
    assert stack.f_lo_module == 0  # the drift is a condition of the stack


def test_one_module_stack_matches_the_model_reference(fig5_pair):
    # MODEL.md: fig5 F_lo 12.3578 N (drift), F_max 133.014 N (t_central)
    _, stack = fig5_pair
    assert stack.f_lo == pytest.approx(12.3578, abs=1e-4)
    assert stack.f_max == pytest.approx(133.014, abs=1e-3)


def test_one_module_tip_stiffness_is_the_stiffness_at_p_at_both_ends(fig5_pair):
    single, stack = fig5_pair
    from tdesign.kinetostatics import equilibria

    for level, k_min in ((stack.f_lo, stack.k_tip_min_lo), (stack.f_max, stack.k_tip_min_max)):
        near = [e for e in equilibria(FIG5, level, level / 2) if e.stable and e.antagonistic]
        assert any(abs(e.kp_min - k_min) <= 1e-6 * k_min for e in near)
    # the softest direction is near, not exactly, the perpendicular one
    assert stack.k_tip_min_lo <= single.k_perp_lo


def _margins(stack: Stack, result, e: se.StackEquilibrium) -> dict[str, float]:
    cond = _Conditions(stack, se.module_regions(stack), result.cable_min, result.f_min)
    return cond.margins(e)


def test_every_condition_holds_in_every_module_at_both_ends(s2):
    stack = BUILTIN_STACKS["s2"]
    assert s2.ok
    assert s2.lo is not None
    assert s2.top is not None
    for e in (s2.lo, s2.top):
        m = _margins(stack, s2, e)
        assert len(m) == 2 + 5 * stack.n_modules
        assert min(m.values()) >= -1e-9
    assert s2.drift <= s2.delta * (1 + 1e-9)
    assert s2.f_lo < s2.f_max


def test_the_named_limit_fails_just_above_f_max(s2):
    stack = BUILTIN_STACKS["s2"]
    branch = _Branch(stack, s2.ratios)
    assert s2.top is not None
    beyond = branch.step(s2.top, s2.f_max * (1 + 1e-6))
    assert beyond is not None
    key = f"{s2.f_max_limit}.{s2.f_max_module}" if s2.f_max_module else s2.f_max_limit
    assert _margins(stack, s2, beyond)[key] < 0.0


def test_the_tip_drift_sets_f_lo_of_s2(s2):
    assert s2.f_lo_limit == "drift"
    assert s2.drift == pytest.approx(s2.delta, rel=1e-9)


def test_curve_is_sampled_on_the_branch(s2):
    assert s2.curve_f.size > 10
    assert np.all(np.diff(s2.curve_f) > 0)
    assert s2.curve_f[-1] == pytest.approx(s2.f_max)
    assert s2.curve_drift[-1] == pytest.approx(0.0, abs=1e-15)
    assert np.all(s2.curve_k_tip_max >= s2.curve_k_tip_min)


def test_a_weak_upper_module_limits_the_stack():
    stack = BUILTIN_STACKS["s2"].replace_module(2, t_max=60.0)
    r = stack_modulation(stack)
    assert r.ok
    assert r.f_max_module == 2
    assert r.f_max <= 60.0


def test_similar_cable_min_scales_with_the_module():
    cmin = similar_cable_min(BUILTIN_STACKS["fig5-3"], FIG5.h0 + FIG5.l0 + FIG5.h1)
    assert cmin == pytest.approx((5e-3 / 3,) * 3, rel=1e-12)
    with pytest.raises(ValueError, match="reference_height"):
        similar_cable_min(BUILTIN_STACKS["fig5-3"], 0.0)


def test_per_module_options_need_one_value_per_module():
    with pytest.raises(InputError, match="one per module"):
        stack_modulation(BUILTIN_STACKS["s2"], ratio=(2.0, 2.0, 2.0))
    with pytest.raises(InputError, match="cable_min"):
        stack_modulation(BUILTIN_STACKS["s2"], cable_min=(5e-3,))
    with pytest.raises(InputError, match="delta"):
        stack_modulation(BUILTIN_STACKS["s2"], delta=-1.0)


def test_no_admissible_level_is_a_status():
    stack = BUILTIN_STACKS["s2"].replace_module(1, t_min=50.0, t_max=60.0).replace_module(2, t_max=40.0)
    r = stack_modulation(stack)
    assert r.status == "no_admissible_level"
    assert np.isnan(r.f_max)


def test_tip_payload_ends_where_its_limit_binds():
    from tdesign.stack.modulation import tip_payload

    stack = BUILTIN_STACKS["s2"]
    p = tip_payload(stack, 60.0)
    assert p is not None
    assert p.limit == "t_central"
    assert p.module == 1
    # at the payload found, module 1's central cable is at its bound (the bisection's tolerance)
    assert p.equilibrium.tension[0, 0] == pytest.approx(stack.modules[0].t_max, abs=1e-5)
    assert p.payload * stack.g + stack.total_mass * stack.g < stack.modules[0].t_max


def test_tip_payload_of_a_stack_without_an_admissible_level_is_none():
    from tdesign.stack.modulation import tip_payload

    # at 150 N every central cable is above 200 N already
    assert tip_payload(BUILTIN_STACKS["s2"], 150.0) is None
