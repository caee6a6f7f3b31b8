"""A stack's figures of merit as a flat record: keys, N = 1 against the single module, groups."""

from __future__ import annotations

import math

import pytest

from tdesign.design import BUILTIN_DESIGNS
from tdesign.errors import InputError
from tdesign.metrics import evaluate
from tdesign.stack import BUILTIN_STACKS, Stack, joint_workspace
from tdesign.stack.metrics import STACK_MODULATION_KEYS, check_stack_metrics, stack_evaluation, stack_metric_names


def test_record_has_the_named_keys_in_order_and_finite_numbers() -> None:
    stack = BUILTIN_STACKS["s2"]
    ev = stack_evaluation(stack, 12, ("workspace", "modulation"), tip_cells=24, tip_grid=12)
    assert tuple(ev.record) == stack_metric_names(("modulation", "workspace"), 2)
    assert tuple(ev.record)[-len(STACK_MODULATION_KEYS):] == STACK_MODULATION_KEYS
    assert all(math.isfinite(v) for v in ev.record.values() if isinstance(v, float))
    assert ev.record["tip_modulation_status"] == "ok"
    assert ev.record["joint_fraction"] == joint_workspace(stack, 12).joint_fraction
    assert ev.record["joint_fraction"] < 1.0 - max(ev.record["module_1_limited_fraction"],
                                                   ev.record["module_2_limited_fraction"]) + 1e-12
    assert ev.record["height_m"] == pytest.approx(stack.height, rel=1e-15)
    assert ev.record["k_tip_min_lo"] == ev.modulation.k_tip_min_lo


@pytest.mark.parametrize("name", ["fig5", "fig1a"])
def test_one_module_stack_shares_the_single_modules_numbers_bit_for_bit(name: str) -> None:
    design = BUILTIN_DESIGNS[name]
    stack = stack_evaluation(Stack.of(design), 60).record
    single = evaluate(design, grid=60, metrics=("workspace",))
    shared = [k for k in single if k in stack]
    assert shared == ["joint_fraction", "lp_poses"]
    for key in shared:
        assert stack[key] == single[key], key


def test_a_three_module_stack_gives_its_sobol_interval() -> None:
    ev = stack_evaluation(BUILTIN_STACKS["fig5-3"], samples=1 << 10, scrambles=3, tip_cells=16).record
    assert ev["joint_method"] == "sobol"
    assert ev["joint_fraction_ci_low"] < ev["joint_fraction"] < ev["joint_fraction_ci_high"]
    assert {f"module_{k}_limited_fraction" for k in (1, 2, 3)} <= set(ev)


def test_a_modulation_without_a_range_gives_zeros_and_its_status() -> None:
    weak = BUILTIN_STACKS["s2"].replace_module(2, t_max=0.01)
    ev = stack_evaluation(weak, metrics=("modulation",)).record
    assert ev["tip_modulation_status"] != "ok"
    assert ev["tip_f_lo"] == ev["tip_range"] == 0.0
    assert ev["tip_f_lo_limit"] == ""


def test_capacity_is_refused_for_a_stack() -> None:
    with pytest.raises(InputError, match="capacity"):
        check_stack_metrics(["workspace", "capacity"])
    with pytest.raises(InputError, match="at least one"):
        check_stack_metrics([])
