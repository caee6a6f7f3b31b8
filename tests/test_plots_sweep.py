"""Sweep figures: labels of the columns, a stack's parameters among them."""

from __future__ import annotations

from tdesign.plots.sweep import label


def test_a_stack_parameter_is_labelled_with_its_module_and_unit() -> None:
    assert label("l0") == "l0 [m]"
    assert label("module.2.l0") == "module 2 l0 [m]"
    assert label("module.1.mass") == "module 1 mass [kg]"
    assert label("tip_area_m2") == "tip area [m^2]"
    assert label("module_2_limited_fraction") == "module_2_limited_fraction"  # not a parameter
