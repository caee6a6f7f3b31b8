"""Wrench sets and capacity margin: closed form, Clarabel LP/SOCP and the cvxpy reference agree."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from tdesign.design import BUILTIN_DESIGNS, Design
from tdesign.errors import InputError
from tdesign.statics import det_w, tensions, wrench_matrix
from tdesign.workspace import cartesian_workspace, classify_grid, grid_axis
from tdesign.wrench import closed_form, conic
from tdesign.wrench.maps import (
    capacity_cartesian,
    capacity_grid,
    capacity_map,
    capacity_poses,
    wrench_cartesian,
    wrench_feasible_poses,
    wrench_grid,
)
from tdesign.wrench.reference import capacity_reference, feasible_reference
from tdesign.wrench.sets import ForceDisc, WrenchBox, parse_box, parse_disc

BOX = WrenchBox(fx=(-0.2, 0.2), fy=(-0.15, 0.25))
DISC = ForceDisc(0.2)


def singular_poses(design: Design) -> tuple[np.ndarray, np.ndarray]:
    """Indeterminate poses shared by every design and points on det W = 0 (to 1e-15 rad)."""
    thetas, phis = [0.0, 0.0, np.pi, np.pi], [-np.pi / 2, np.pi / 2, np.pi / 2, -np.pi / 2]
    grid = np.linspace(-np.pi, np.pi, 181)
    for theta in np.linspace(-2.9, 2.9, 9):
        d = det_w(design, theta, grid)
        for k in np.nonzero(np.sign(d[:-1]) != np.sign(d[1:]))[0]:
            thetas.append(theta)
            phis.append(brentq(lambda p, th=theta: float(det_w(design, th, p)), grid[k], grid[k + 1], xtol=1e-15))
    return np.array(thetas), np.array(phis)


# ---- sets -------------------------------------------------------------------------------


def test_box_parses_and_leaves_out_components_at_zero() -> None:
    box = parse_box("fx=-1:1, fy=-0.5:2")
    assert box == WrenchBox(fx=(-1.0, 1.0), fy=(-0.5, 2.0), mz=(0.0, 0.0))
    assert box.vertices().shape == (4, 3)
    assert parse_box("mz=-0.01:0.01").vertices().shape == (2, 3)
    assert WrenchBox().is_zero
    assert WrenchBox().vertices().shape == (1, 3)


@pytest.mark.parametrize(
    ("text", "field"),
    [("fx=1:-1", "fx"), ("fz=0:1", "fz"), ("fx=0:1,fx=0:2", "fx"), ("fy=a:1", "fy"), ("fy=1", "fy"),
     ("mz=0:inf", "mz"), ("fx", "wrench")],
)
def test_bad_boxes_are_refused_naming_the_component(text: str, field: str) -> None:
    with pytest.raises(InputError) as info:
        parse_box(text)
    assert info.value.field == field


@pytest.mark.parametrize("value", [-0.1, "x", float("nan")])
def test_bad_disc_radius_is_refused(value: float | str) -> None:
    with pytest.raises(InputError, match="force-disc"):
        parse_disc(value)


# ---- closed form ------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["fig1a", "fig5"])
def test_sensitivity_is_the_inverse_of_w_and_t0_the_static_tensions(name: str) -> None:
    design = BUILTIN_DESIGNS[name]
    th, ph = np.random.default_rng(3).uniform(-np.pi, np.pi, (2, 500))
    sens = closed_form.sensitivity(design, th, ph)
    w = wrench_matrix(design, th, ph)
    ok = sens.well
    np.testing.assert_allclose((sens.inverse @ w)[ok], np.broadcast_to(np.eye(3), (ok.sum(), 3, 3)),
                               rtol=0, atol=1e-8)
    np.testing.assert_allclose(sens.tensions[ok], tensions(design, th, ph)[ok], rtol=1e-9, atol=1e-9)


def test_tension_ranges_are_those_of_the_vertices_and_of_the_disc_boundary(fig1a: Design) -> None:
    th, ph = np.random.default_rng(4).uniform(-np.pi, np.pi, (2, 200))
    sens = closed_form.sensitivity(fig1a, th, ph)
    box = WrenchBox(fx=(-0.3, 0.1), fy=(0.0, 0.2), mz=(-0.002, 0.004))
    low, high = closed_form.tension_range(sens, box)
    at_vertices = sens.tensions[..., None, :] - np.einsum("kij,vj->kvi", sens.inverse, box.vertices())
    np.testing.assert_allclose(low, at_vertices.min(axis=1), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(high, at_vertices.max(axis=1), rtol=1e-12, atol=1e-12)
    angle = np.linspace(0.0, 2.0 * np.pi, 20001)
    f = DISC.rho * np.stack([np.cos(angle), np.sin(angle), 0.0 * angle], axis=-1)
    on_circle = sens.tensions[..., None, :] - np.einsum("kij,vj->kvi", sens.inverse, f)
    low, high = closed_form.tension_range(sens, DISC)
    scale = np.abs(high - low) + 1.0
    assert np.all(low <= on_circle.min(axis=1) + 1e-12 * scale)
    assert np.all(np.abs(low - on_circle.min(axis=1)) <= 1e-6 * scale)
    assert np.all(np.abs(high - on_circle.max(axis=1)) <= 1e-6 * scale)


def test_capacity_is_the_largest_disc_the_pose_resists(fig5: Design) -> None:
    th, ph = np.random.default_rng(5).uniform(-np.pi, np.pi, (2, 4000))
    sens = closed_form.sensitivity(fig5, th, ph)
    cap = closed_form.capacity(sens, fig5.t_min, fig5.t_max)
    inside = cap > 0
    assert inside.sum() > 100
    for k in np.flatnonzero(inside)[:50]:
        one = closed_form.Sensitivity(sens.tensions[k], sens.inverse[k], sens.well[k])
        assert closed_form.feasible(one, ForceDisc(cap[k] * (1 - 1e-9)), fig5.t_min, fig5.t_max)
        assert not closed_form.feasible(one, ForceDisc(cap[k] * (1 + 1e-9)), fig5.t_min, fig5.t_max)
    static = closed_form.feasible(sens, WrenchBox(), fig5.t_min, fig5.t_max)
    assert not np.any(cap[~static])
    signed, _ = closed_form.capacity_trig(fig5, np.cos(th), np.sin(th), np.cos(ph), np.sin(ph))
    np.testing.assert_allclose(np.maximum(signed, 0.0), cap, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(signed >= 0.0, static)


# ---- zero sets reproduce the static workspace -------------------------------------------


@pytest.mark.parametrize("name", ["fig1a", "fig5"])
@pytest.mark.parametrize("zero", [WrenchBox(), ForceDisc(0.0)])
def test_a_zero_wrench_set_reproduces_the_static_workspace_exactly(name: str, zero: WrenchBox | ForceDisc) -> None:
    design = BUILTIN_DESIGNS[name]
    for method in ("auto", "closed-form"):
        np.testing.assert_array_equal(wrench_grid(design, 400, zero, method).values,
                                      classify_grid(design, 400, method).feasible)
    np.testing.assert_array_equal(wrench_cartesian(design, 300, zero)[2], cartesian_workspace(design, 300).feasible)
    th, ph = singular_poses(design)
    w = wrench_matrix(design, th, ph)
    from tdesign.lp import feasibility

    np.testing.assert_array_equal(conic.set_feasibility(design, w, zero).feasible, feasibility(design, th, ph).feasible)


# ---- closed form against Clarabel on a whole grid ----------------------------------------


@pytest.mark.parametrize("name", ["fig1a", "fig5"])
def test_closed_form_and_clarabel_agree_on_every_pose_of_a_400_grid(name: str) -> None:
    # Clarabel decides every pose: the static LP first (both sets hold the zero wrench, so
    # a pose it rejects balances neither), then the box LP and the disc SOCP where it accepts.
    from tdesign.lp import feasibility

    design = BUILTIN_DESIGNS[name]
    th, ph = np.meshgrid(grid_axis(400), grid_axis(400), indexing="ij")
    static = feasibility(design, th, ph).feasible
    np.testing.assert_array_equal(static, classify_grid(design, 400).feasible)
    w = wrench_matrix(design, th[static], ph[static])
    for wrench_set in (BOX, DISC):
        exact = np.zeros_like(static)
        exact[static] = conic.set_feasibility(design, w, wrench_set).feasible
        assert 0.3 * static.sum() < exact.sum() < static.sum()
        for method in ("closed-form", "auto"):
            np.testing.assert_array_equal(wrench_grid(design, 400, wrench_set, method).values, exact)


@pytest.mark.parametrize("wrench_set", [BOX, DISC], ids=["box", "disc"])
def test_the_lp_method_decides_every_grid_pose_with_clarabel(fig5: Design, wrench_set: WrenchBox | ForceDisc) -> None:
    exact = wrench_grid(fig5, 90, wrench_set, "lp")
    assert exact.lp_poses == 90 * 90
    np.testing.assert_array_equal(exact.values, wrench_grid(fig5, 90, wrench_set, "closed-form").values)


# ---- the cvxpy reference -------------------------------------------------------------------


def reference_poses(design: Design, count: int = 300) -> tuple[np.ndarray, np.ndarray]:
    """Random poses, two thirds of them in the static workspace, then the singular poses."""
    rng = np.random.default_rng(6)
    grid = classify_grid(design, 200)
    cells = np.argwhere(grid.feasible)
    pick = cells[rng.choice(len(cells), 2 * count // 3, replace=False)]
    step = 2 * np.pi / 200
    th = np.concatenate([grid.theta[pick[:, 0]] + rng.uniform(-step, step, len(pick)) / 2,
                         rng.uniform(-np.pi, np.pi, count - len(pick))])
    ph = np.concatenate([grid.phi[pick[:, 1]] + rng.uniform(-step, step, len(pick)) / 2,
                         rng.uniform(-np.pi, np.pi, count - len(pick))])
    sth, sph = singular_poses(design)
    return np.concatenate([th, sth]), np.concatenate([ph, sph])


@pytest.mark.parametrize("name", ["fig1a", "fig5"])
def test_fast_paths_agree_with_the_cvxpy_reference_on_random_and_singular_poses(name: str) -> None:
    design = BUILTIN_DESIGNS[name]
    th, ph = reference_poses(design)
    singular = ~closed_form.sensitivity(design, th, ph).well
    assert singular.sum() >= 20
    w = wrench_matrix(design, th, ph)
    for wrench_set in (BOX, DISC, WrenchBox(fx=(-0.05, 0.05), mz=(-1e-3, 1e-3))):
        reference = feasible_reference(design, th, ph, wrench_set)
        assert 20 < reference.sum() < len(th) - 20
        np.testing.assert_array_equal(wrench_feasible_poses(design, th, ph, wrench_set), reference)
        np.testing.assert_array_equal(conic.set_feasibility(design, w, wrench_set).feasible, reference)
    reference = capacity_reference(design, th, ph)
    # the conic programs relax balance and bounds by the LP's slack tolerance (1e-8 N here)
    np.testing.assert_allclose(capacity_poses(design, th, ph), reference, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(conic.capacity_margin(design, w).value, reference, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(capacity_poses(design, th, ph)[singular], 0.0, rtol=0, atol=1e-6)


def test_vertical_loads_are_resisted_at_the_indeterminate_pose_where_cables_are_vertical(fig5: Design) -> None:
    # At Q* every cable of the congruent design is vertical: a vertical force range is
    # balanced by the line of tensions, any horizontal force or moment is not.
    th, ph = np.array([0.0]), np.array([-np.pi / 2])
    assert wrench_feasible_poses(fig5, th, ph, WrenchBox(fy=(-0.3, 0.3)))[0]
    assert not wrench_feasible_poses(fig5, th, ph, WrenchBox(fx=(0.0, 1e-3)))[0]
    assert not wrench_feasible_poses(fig5, th, ph, ForceDisc(1e-3))[0]
    assert capacity_poses(fig5, th, ph)[0] == pytest.approx(0.0, abs=1e-9)


# ---- capacity maps -------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["fig1a", "fig5"])
def test_capacity_closed_form_and_clarabel_agree_on_grid_poses(name: str) -> None:
    design = BUILTIN_DESIGNS[name]
    th, ph = np.meshgrid(grid_axis(400), grid_axis(400), indexing="ij")
    pick = np.random.default_rng(7).choice(th.size, 3000, replace=False)
    closed = capacity_poses(design, th.ravel()[pick], ph.ravel()[pick], "closed-form")
    exact = capacity_poses(design, th.ravel()[pick], ph.ravel()[pick], "lp")
    assert (closed > 0).sum() > 200
    np.testing.assert_allclose(closed, exact, rtol=1e-6, atol=1e-6)
    full = capacity_grid(design, 400, "auto").values
    np.testing.assert_allclose(full.ravel()[pick], closed, rtol=1e-12, atol=1e-15)


def test_capacity_map_lives_on_the_static_workspace_and_is_mirror_symmetric(fig1a: Design) -> None:
    cmap = capacity_map(fig1a, 240)
    assert not np.any((cmap.joint > 0) & ~cmap.grid.feasible)
    np.testing.assert_array_equal(cmap.plane_feasible, cartesian_workspace(fig1a, 240).feasible)
    assert not np.any((cmap.plane > 0) & ~cmap.plane_feasible)
    np.testing.assert_allclose(cmap.plane, cmap.plane[::-1], rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(capacity_cartesian(fig1a, 240)[2], cmap.plane)
    # both maps sample the same poses: their largest margins agree to the grid's resolution
    assert cmap.joint.max() == pytest.approx(cmap.plane.max(), rel=0.05)


def test_capacity_from_any_wrench_matrix_matches_the_angle_form_and_elastic_equilibria(fig5: Design) -> None:
    from tdesign.kinetostatics import cable_kinematics, equilibria
    from tdesign.wrench.maps import capacity_from_wrench

    th, ph = reference_poses(fig5, 150)
    np.testing.assert_allclose(capacity_from_wrench(fig5, wrench_matrix(fig5, th, ph)),
                               capacity_poses(fig5, th, ph), rtol=1e-9, atol=1e-12)
    # at an elastic equilibrium (central cable stretched) W = -grad L^T balances the weight
    # with the equilibrium's own tensions
    eq = next(e for e in equilibria(fig5, 20.0, 10.0) if e.antagonistic and e.stable)
    _, grad, _, _ = cable_kinematics(fig5, eq.q)
    w = -np.swapaxes(grad, -1, -2)
    sens = closed_form.sensitivity_from_wrench(fig5, w)
    np.testing.assert_allclose(sens.tensions, [eq.t_central, eq.t_left, eq.t_right], rtol=1e-7)
    margin = capacity_from_wrench(fig5, w[None])[0]
    assert 0.0 < margin < fig5.weight
    assert margin == pytest.approx(capacity_from_wrench(fig5, w[None], "lp")[0], rel=1e-6, abs=1e-6)


def test_capacity_along_the_modulation_branch_vanishes_where_a_tension_reaches_its_bound(fig5: Design) -> None:
    from tdesign.wrench.branch import capacity_along_branch

    branch = capacity_along_branch(fig5, levels=10)
    assert branch is not None
    assert np.all(np.diff(branch.force) > 0)
    assert np.all(np.diff(branch.k_perp) > 0)
    assert np.all(branch.capacity >= 0)
    assert 0.05 < branch.capacity.max() < fig5.weight
    # F_max is set by the central tension reaching t_max: nothing is left for a load there
    assert branch.t_central[-1] == pytest.approx(fig5.t_max, rel=1e-6)
    assert branch.capacity[-1] == pytest.approx(0.0, abs=1e-6)
    np.testing.assert_allclose(branch.to_dict()["t_right"], branch.force / 2.0, rtol=1e-15)
