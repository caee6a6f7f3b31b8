"""The compiled kinetostatics kernels against the numpy implementation they replaced."""

from __future__ import annotations

import numpy as np
import pytest
from legacy import cable_kinematics_numpy, equilibria_numpy, refine_equilibrium_numpy
from test_kernels_grid import random_designs

from tdesign.design import BUILTIN_DESIGNS, Design
from tdesign.kinetostatics import (
    cable_kinematics,
    equilibria,
    refine_equilibrium,
    stiffness_matrix,
    stiffness_modes,
)

DESIGNS = [BUILTIN_DESIGNS["fig1a"], BUILTIN_DESIGNS["fig5"], *random_designs(4, 7)]


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: d.name)
def test_cable_kinematics_match_the_numpy_formulas(design: Design) -> None:
    rng = np.random.default_rng(1)
    q = np.column_stack([rng.uniform(-0.05, 0.05, (40, 2)), rng.uniform(-np.pi, np.pi, 40)])
    q = q.reshape(5, 8, 3)
    for new, old in zip(cable_kinematics(design, q), cable_kinematics_numpy(design, q), strict=True):
        assert new.shape == old.shape
        np.testing.assert_allclose(new, old, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: d.name)
@pytest.mark.parametrize("rigid", [False, True])
def test_equilibria_are_those_of_the_numpy_newton(design: Design, rigid: bool) -> None:
    for forces in ((20.0, 10.0), (100.0, 50.0), (3.0, 7.0)):
        new = equilibria(design, *forces, rigid=rigid)
        old = equilibria_numpy(design, *forces, rigid=rigid)
        assert len(new) == len(old)
        for a, b in zip(new, old, strict=True):
            np.testing.assert_allclose([a.x, a.y, a.theta, a.phi], [b.x, b.y, b.theta, b.phi],
                                       rtol=0, atol=1e-10)
            np.testing.assert_allclose(a.k, b.k, rtol=1e-8, atol=1e-8 * np.abs(b.k).max())
            flags = ("kind", "stable", "antagonistic", "stable_force_control")
            assert [getattr(a, f) for f in flags] == [getattr(b, f) for f in flags]
            np.testing.assert_allclose(a.stiffness, stiffness_matrix(design, a.q, [a.t_central, a.t_left, a.t_right]))
            np.testing.assert_allclose([a.kp_max, a.kp_min, a.k_perp, a.k_theta, *a.lateral_lengths],
                                       [b.kp_max, b.kp_min, b.k_perp, b.k_theta, *b.lateral_lengths],
                                       rtol=1e-7, atol=1e-9 * max(abs(b.kp_max), 1.0))


def test_refine_follows_the_numpy_refinement(fig5: Design) -> None:
    start = next(e for e in equilibria(fig5, 20.0, 10.0) if e.antagonistic and e.stable)
    for level in (20.5, 24.0, 35.0):
        new = refine_equilibrium(fig5, level, level / 2.0, start)
        old = refine_equilibrium_numpy(fig5, level, level / 2.0, start)
        assert new is not None
        assert old is not None
        np.testing.assert_allclose([new.x, new.y, new.theta], [old.x, old.y, old.theta], rtol=0, atol=1e-12)


def test_modes_of_a_batch_are_the_modes_of_each_pose(fig5: Design) -> None:
    eqs = equilibria(fig5, 20.0, 10.0)
    q = np.stack([e.q for e in eqs])
    t = np.array([[e.t_central, e.t_left, e.t_right] for e in eqs])
    modes = stiffness_modes(fig5, q, t)
    for i, e in enumerate(eqs):
        np.testing.assert_allclose(modes.values[i], e.k)
        w = np.linalg.eigvalsh(stiffness_matrix(fig5, e.q, t[i]))[::-1]
        np.testing.assert_allclose(modes.values[i], w, rtol=1e-10, atol=1e-9 * np.abs(w).max())


def test_jacobi_eigh_matches_lapack_on_stiffness_like_matrices() -> None:
    from tdesign.kernels.equilibrium import eigh3

    rng = np.random.default_rng(2)
    for spread in (1.0, 1e3, 1e6, 1e9):
        for _ in range(50):
            basis, _ = np.linalg.qr(rng.normal(size=(3, 3)))
            a = basis @ np.diag(rng.uniform(-1, 1, 3) * np.array([spread, 1.0, 1e-2])) @ basis.T
            w, v = np.empty(3), np.empty((3, 3))
            eigh3(a, w, v)
            np.testing.assert_allclose(w, np.linalg.eigvalsh(a), rtol=0, atol=1e-13 * np.abs(a).max())
            np.testing.assert_allclose(a @ v, v * w, rtol=0, atol=1e-13 * np.abs(a).max())
            np.testing.assert_allclose(v.T @ v, np.eye(3), atol=1e-14)


def test_least_squares_fallback_is_the_pseudo_inverse() -> None:
    from tdesign.kernels.equilibrium import lstsq3

    rng = np.random.default_rng(4)
    for _ in range(20):
        a = rng.normal(size=(3, 2)) @ rng.normal(size=(2, 3))  # rank 2
        b = rng.normal(size=3)
        x = np.empty(3)
        lstsq3(a, b, x)
        np.testing.assert_allclose(x, np.linalg.pinv(a) @ b, rtol=1e-6, atol=1e-9)


def test_stiffness_at_p_matches_the_numpy_formula(fig5: Design) -> None:
    from legacy import stiffness_at_p_numpy

    from tdesign.kinetostatics import stiffness_at_p

    eqs = equilibria(fig5, 20.0, 10.0)
    k = np.stack([e.stiffness for e in eqs]).reshape(2, -1, 3, 3)
    u = np.stack([cable_kinematics(fig5, e.q)[3][0] for e in eqs]).reshape(2, -1, 2)
    new, old = stiffness_at_p(k, u), stiffness_at_p_numpy(k, u)
    for name in ("cartesian", "kp_max", "kp_min", "k_perp", "k_theta"):
        # the same formulas in another operation order: k_theta = K_rr - quad cancels digits
        np.testing.assert_allclose(getattr(new, name), getattr(old, name), rtol=1e-10)
