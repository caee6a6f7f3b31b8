"""The compiled continuation gives the numbers of the Python loop it replaced.

The oracle is :class:`legacy.PythonBranch`: one :func:`~tdesign.kinetostatics.refine_equilibrium`
call per step, the same subdivision, bisection and Brent root finding, in Python.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from legacy import PythonBranch
from test_kernels_modulation import perturbed
from test_modulation_ends import CASES, OPTIMUM

import tdesign.modulation as mod
from tdesign.design import BUILTIN_DESIGNS, Design
from tdesign.kernels import continuation as kc
from tdesign.kernels import design_params
from tdesign.kernels import equilibrium as ke
from tdesign.kinetostatics import equilibria
from tdesign.workspace import resolving_regions

FIG5 = BUILTIN_DESIGNS["fig5"]
# reports/optimum.toml (the default search's optimum) when this was written
REPORTED_OPTIMUM = FIG5.replace(name="reported-optimum", b0=0.04175269500627838, b1=0.05773840511742844,
                                h0=0.06721000797489537, h1=0.010185142498120456, l0=0.052604849526984174)

SCALARS = ("f_lo", "f_max", "modulation_range", "modulation_range_eig", "k_perp_lo", "k_perp_max",
           "drift", "cable_length_min", "capacity_lo", "capacity_max", "theta_max", "phi_max")
CURVES = ("curve_f", "curve_x", "curve_y", "curve_k_perp", "curve_k2", "curve_drift", "curve_t_central",
          "curve_capacity", "curve_cable_length")
DESIGNS = [("fig5", FIG5, {}), ("fig1a", BUILTIN_DESIGNS["fig1a"], {}), ("optimum", OPTIMUM, {}),
           ("reported_optimum", REPORTED_OPTIMUM, {}),
           *((d.name, d, {}) for d in perturbed(FIG5, 4, 11)),
           *((f"end_{c[0]}", c[1], c[2]) for c in CASES)]


def python_loop(design: Design, options: dict[str, float], monkeypatch: pytest.MonkeyPatch) -> mod.ModulationResult:
    with monkeypatch.context() as m:
        m.setattr(mod, "_Branch", PythonBranch)
        return mod.modulation(design, **options)


@pytest.mark.parametrize(("design", "options"), [d[1:] for d in DESIGNS], ids=[d[0] for d in DESIGNS])
def test_the_modulation_is_that_of_the_python_loop(
    design: Design, options: dict[str, float], monkeypatch: pytest.MonkeyPatch
) -> None:
    new = mod.modulation(design, **options)
    old = python_loop(design, options, monkeypatch)
    assert (new.status, new.f_lo_limit, new.f_max_limit, new.n_branches) == (
        old.status, old.f_lo_limit, old.f_max_limit, old.n_branches)
    for name in SCALARS:
        a, b = getattr(new, name), getattr(old, name)
        assert (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, rel=1e-12, abs=0.0), name
    for name in CURVES:
        np.testing.assert_allclose(getattr(new, name), getattr(old, name), rtol=1e-12, atol=0.0, err_msg=name)
    np.testing.assert_array_equal(new.curve_stable, old.curve_stable)


def test_every_end_kind_is_covered() -> None:
    # guard: the comparison above meets each limit that can end the range
    limits = {mod.modulation(d, **o).f_max_limit for _, d, o in DESIGNS} | {
        mod.modulation(d, **o).f_lo_limit for _, d, o in DESIGNS}
    assert {"drift", "t_central", "k_floor", "load", "cable_length", "branch_end", "region", "t_left",
            "stability"} <= limits


def _seed(design: Design, level: float) -> tuple[object, ...]:
    return tuple(e for e in equilibria(design, level, level / 2.0) if e.stable and e.antagonistic)


def test_a_subdivided_step_is_that_of_the_python_recursion() -> None:
    e = _seed(FIG5, 20.0)[0]
    python = PythonBranch(FIG5, 2.0)
    compiled = mod._Branch(FIG5, 2.0)
    reached = []
    for level in (20.5, 60.0, 130.0, 1e4, -40.0):  # the far levels need the step split
        a, b = compiled.step(e, level), python.step(e, level)  # type: ignore[arg-type]
        reached.append(a is not None)
        assert (a is None) == (b is None)
        if a is not None and b is not None:
            assert (a.theta, a.phi, a.central_length, a.k_perp) == (b.theta, b.phi, b.central_length, b.k_perp)
    assert reached[:3] == [True] * 3  # failing steps: the fold bisection below


def test_the_branch_end_is_the_python_bisection() -> None:
    design = {c[0]: c[1] for c in CASES}["fold"]
    r = mod.modulation(design)
    below = [e for e in equilibria(design, 0.9 * r.f_max, 0.45 * r.f_max) if e.stable]
    start = min(below, key=lambda e: abs(e.theta - r.theta_max) + abs(e.phi - r.phi_max))
    f_a, e_a = mod._Branch(design, 2.0).end(start, 1.01 * r.f_max)
    f_b, e_b = PythonBranch(design, 2.0).end(start, 1.01 * r.f_max)
    assert f_a == f_b == pytest.approx(r.f_max, rel=1e-8)
    assert (e_a.theta, e_a.phi) == (e_b.theta, e_b.phi)


def test_each_compiled_margin_is_the_python_one() -> None:
    regions = resolving_regions(FIG5)
    conditions = mod._Conditions(FIG5, regions, 5e-3, 1.0, 300.0, 0.0)
    margins = conditions.with_drift(np.array([0.001, 0.09]), 1e-3)
    options = margins.options()
    p = design_params(FIG5)
    for level in (5.0, 40.0, 150.0):
        e = _seed(FIG5, level)[0]
        row = np.empty(ke.N_FIELDS)
        assert kc.step(p, np.array([e.theta, e.phi, e.central_length]), level, level, 2.0, 0, row)  # type: ignore[attr-defined]
        from tdesign.kinetostatics import _from_row

        expected = margins(_from_row(row, False))
        assert set(expected) == set(kc.CONDITIONS) - {"load"}
        for name, value in expected.items():
            assert kc.margin(kc.CONDITIONS.index(name), row, options, regions.labels, conditions.reach()) == value, name
    assert math.isnan(kc.margin(kc.CONDITIONS.index("load"), row, options, regions.labels, 1))


def test_a_root_without_a_sign_change_is_reported_as_such() -> None:
    regions = resolving_regions(FIG5)
    conditions = mod._Conditions(FIG5, regions, 5e-3, 1.0)
    e = _seed(FIG5, 20.0)[0]
    branch = mod._Branch(FIG5, 2.0)
    # the central tension holds at both levels: no root between them
    assert branch.root(e, 30.0, "t_central", mod._Margins(conditions)) is None  # type: ignore[arg-type]
    # f_min = 25 N fails at 20 N and holds at 30 N: from 30 N down it has its root at 25 N
    high = branch.step(e, 30.0)  # type: ignore[arg-type]
    assert high is not None
    strict = mod._Margins(mod._Conditions(FIG5, regions, 5e-3, 25.0))
    found = branch.root(high, 20.0, "f_min", strict)
    assert found is not None
    assert found[0] == pytest.approx(25.0, rel=1e-12)
    assert found[1].t_left == found[0]
