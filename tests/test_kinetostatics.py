"""Elastic kinetostatics and stiffness: the paper's §5 table and the analytic derivatives."""

from __future__ import annotations

import numpy as np
import pytest

from tdesign.design import Design
from tdesign.geometry import is_antagonistic
from tdesign.kinetostatics import (
    Equilibrium,
    cable_kinematics,
    equilibria,
    equilibrium_residual,
    refine_equilibrium,
    stiffness_matrix,
    stiffness_modes,
)
from tdesign.statics import gravity_wrench, wrench_matrix

# Paper §5: forces (left, right) -> x [m], y [m], k1 [N/m], k2 [N/m], k3
PAPER = {
    (20.0, 10.0): (0.02263, 0.10486, 1.27567e6, 3323.0, 25.0),
    (100.0, 50.0): (0.02309, 0.10454, 1.27567e6, 16279.0, 21.0),
}


def _narrow_stable(design: Design, t_left: float, t_right: float) -> Equilibrium:
    found = [e for e in equilibria(design, t_left, t_right) if e.narrow and e.stable]
    assert len(found) == 1
    return found[0]


@pytest.mark.parametrize("forces", list(PAPER))
def test_fig5_reproduces_paper_table(fig5: Design, forces: tuple[float, float]) -> None:
    x, y, k1, k2, k3 = PAPER[forces]
    eq = _narrow_stable(fig5, *forces)
    np.testing.assert_allclose([eq.x, eq.y], [x, y], rtol=0, atol=3e-5)
    np.testing.assert_allclose(eq.k[:2], [k1, k2], rtol=5e-3)
    np.testing.assert_allclose(eq.k[2], k3, rtol=0, atol=1.0)
    assert eq.kind == ("along", "perpendicular", "rotational")
    assert eq.residual < 1e-9


def test_scaling_up_forces_stiffens_k2_about_fivefold(fig5: Design) -> None:
    low = _narrow_stable(fig5, 20.0, 10.0)
    high = _narrow_stable(fig5, 100.0, 50.0)
    assert high.k[1] / low.k[1] == pytest.approx(16279.0 / 3323.0, rel=5e-3)
    assert np.hypot(high.x - low.x, high.y - low.y) < 1e-3


@pytest.mark.parametrize("rigid", [False, True])
@pytest.mark.parametrize("design_name", ["fig5", "fig1a"])
def test_every_equilibrium_balances_the_platform(
    request: pytest.FixtureRequest, design_name: str, rigid: bool
) -> None:
    design: Design = request.getfixturevalue(design_name)
    eqs = equilibria(design, 30.0, 12.0, rigid=rigid)
    assert len(eqs) >= 2
    for eq in eqs:
        # independent check through the statics module, at the equilibrium's cable length
        geometry = design.replace(l0=eq.central_length)
        w = wrench_matrix(geometry, eq.theta, eq.phi)
        net = w @ np.array([eq.t_central, eq.t_left, eq.t_right]) + gravity_wrench(design)
        np.testing.assert_allclose(net, 0.0, rtol=0, atol=1e-9)
        assert eq.residual < 1e-9
        assert eq.narrow == bool(is_antagonistic(geometry, eq.theta, eq.phi))
        if rigid:
            assert eq.central_length == design.l0
        else:
            stretch = eq.central_length - design.l0
            assert eq.t_central == pytest.approx(design.k_central * stretch, rel=1e-12, abs=1e-9)


def test_equilibria_are_distinct_and_sorted(fig5: Design) -> None:
    eqs = equilibria(fig5, 20.0, 10.0)
    angles = np.array([[e.theta, e.phi] for e in eqs])
    gaps = np.abs(np.angle(np.exp(1j * (angles[:, None, :] - angles[None, :, :])))).max(axis=-1)
    assert (gaps + np.eye(len(eqs)) > 1e-6).all()
    assert eqs[0].narrow
    assert eqs[0].stable


def test_cable_gradient_and_hessian_match_finite_differences(fig1a: Design) -> None:
    rng = np.random.default_rng(7)
    q = np.column_stack(
        [rng.uniform(-0.03, 0.03, 5), rng.uniform(0.02, 0.09, 5), rng.uniform(-np.pi, np.pi, 5)]
    )
    _, grad, hess, _ = cable_kinematics(fig1a, q)
    h = 1e-6
    for j in range(3):
        dq = np.zeros(3)
        dq[j] = h
        lp, gp, _, _ = cable_kinematics(fig1a, q + dq)
        lm, gm, _, _ = cable_kinematics(fig1a, q - dq)
        np.testing.assert_allclose(grad[..., j], (lp - lm) / (2 * h), rtol=1e-6, atol=1e-8)
        np.testing.assert_allclose(hess[..., j, :], (gp - gm) / (2 * h), rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("design_name", ["fig5", "fig1a"])
def test_stiffness_matches_finite_differences_of_the_energy_gradient(
    request: pytest.FixtureRequest, design_name: str
) -> None:
    design: Design = request.getfixturevalue(design_name)
    eq = equilibria(design, 40.0, 25.0)[0]
    q0 = eq.q
    length0, _, _, _ = cable_kinematics(design, q0)
    k = np.array([design.k_central, design.k_lateral, design.k_lateral])
    free = length0 - np.array([eq.t_central, eq.t_left, eq.t_right]) / k

    def energy_gradient(q: np.ndarray) -> np.ndarray:
        length, _, _, _ = cable_kinematics(design, q)
        return equilibrium_residual(design, q, k * (length - free))

    np.testing.assert_allclose(energy_gradient(q0), 0.0, rtol=0, atol=1e-9)
    kmat = stiffness_matrix(design, q0, [eq.t_central, eq.t_left, eq.t_right])
    fd = np.empty((3, 3))
    for j, h in enumerate((1e-8, 1e-8, 1e-7)):
        dq = np.zeros(3)
        dq[j] = h
        fd[:, j] = (energy_gradient(q0 + dq) - energy_gradient(q0 - dq)) / (2 * h)
    np.testing.assert_allclose(kmat, kmat.T, rtol=0, atol=1e-9)
    np.testing.assert_allclose(kmat, fd, rtol=1e-5, atol=1e-8 * np.abs(kmat).max())
    np.testing.assert_allclose(eq.stiffness, kmat, rtol=1e-12, atol=1e-9)


def test_modes_are_descending_eigenpairs(fig5: Design) -> None:
    eq = _narrow_stable(fig5, 20.0, 10.0)
    modes = stiffness_modes(fig5, eq.q, [eq.t_central, eq.t_left, eq.t_right])
    assert (np.diff(modes.values) <= 0).all()
    np.testing.assert_allclose(
        eq.stiffness @ modes.vectors, modes.vectors * modes.values, rtol=0, atol=1e-6
    )
    np.testing.assert_allclose(modes.vectors.T @ modes.vectors, np.eye(3), rtol=0, atol=1e-12)
    assert modes.by_kind("perpendicular") == pytest.approx(eq.k[1], rel=1e-12)


def test_scaling_forces_without_mass_keeps_the_rigid_pose(fig1a: Design) -> None:
    massless = fig1a.replace(mass=0.0)
    base = equilibria(massless, 12.0, 7.0, rigid=True)
    scaled = equilibria(massless, 12.0 * 6.5, 7.0 * 6.5, rigid=True)
    assert len(base) == len(scaled)
    for a, b in zip(base, scaled, strict=True):
        np.testing.assert_allclose([b.theta, b.phi], [a.theta, a.phi], rtol=0, atol=1e-9)
        assert b.t_central == pytest.approx(6.5 * a.t_central, rel=1e-9)


def test_singular_pose_balances_any_equal_split(fig5: Design) -> None:
    w = wrench_matrix(fig5, 0.0, -np.pi / 2)
    q = np.array([0.0, fig5.h0 - fig5.l0 + fig5.h1, 0.0])
    for t_central in (fig5.weight, 10.0, 150.0):
        lateral = (t_central - fig5.weight) / 2.0
        t = np.array([t_central, lateral, lateral])
        np.testing.assert_allclose(w @ t + gravity_wrench(fig5), 0.0, rtol=0, atol=1e-12)
        np.testing.assert_allclose(equilibrium_residual(fig5, q, t), 0.0, rtol=0, atol=1e-12)


def test_refine_follows_the_branch(fig5: Design) -> None:
    start = _narrow_stable(fig5, 20.0, 10.0)
    moved = refine_equilibrium(fig5, 22.0, 11.0, start)
    assert moved is not None
    direct = _narrow_stable(fig5, 22.0, 11.0)
    np.testing.assert_allclose(moved.q, direct.q, rtol=0, atol=1e-10)


def test_non_finite_forces_are_refused(fig5: Design) -> None:
    with pytest.raises(ValueError, match="finite"):
        equilibria(fig5, float("nan"), 1.0)
