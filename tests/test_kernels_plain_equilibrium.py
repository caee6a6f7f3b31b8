"""The single-module elastic kernels (tdesign/kernels/equilibrium.py) on inputs small enough to
run uncompiled: every kernel against the numpy implementation it replaced (tests/legacy.py),
finite differences of the model's cable lengths and potential (MODEL.md: the residual is the
gradient of ``U = m g y + sum_i t_i L_i``, the central tension ``k_c (rho - l0)``), LAPACK and
scipy on the same equations, and each function's documented contract (failure flags, wrapped
angles, buffers filled in full).

``make mutation`` mutates the kernel as plain Python (``NUMBA_DISABLE_JIT=1``) against this
file; tests/test_kernels_equilibrium.py runs 16 x 16 multi-start grids on eight designs,
minutes without numba. Every test here runs in well under a second either way.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from legacy import (
    _finish,
    _modes,
    _newton,
    _pose_from_angles,
    _rigid_tc_guess,
    _stiffness,
    cable_kinematics_numpy,
    equilibria_numpy,
    refine_equilibrium_numpy,
    stiffness_at_p_numpy,
)
from scipy.optimize import root

from tdesign.design import BUILTIN_DESIGNS, Design
from tdesign.geometry import fixed_points, wrap_angle
from tdesign.kernels import design_params
from tdesign.kernels import equilibrium as ke
from tdesign.kinetostatics import MODE_KINDS, body_points, equilibria, refine_equilibrium

FIG1A, FIG5 = BUILTIN_DESIGNS["fig1a"], BUILTIN_DESIGNS["fig5"]
#: Every length different (b0 != b1, h0 != h1, l0 apart), a soft central cable (k_c / k_l = 20)
#: and a tension floor: a swapped parameter or cable changes every number.
ODD = Design(name="odd", b0=0.071, b1=0.043, h0=0.052, h1=0.027, l0=0.019, mass=0.13,
             t_min=1.0, t_max=150.0, k_central=2.0e5, k_lateral=9.0e3)
DESIGNS = [FIG1A, ODD]


def _poses(seed: int, n: int = 6) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-0.04, 0.04, n), rng.uniform(0.01, 0.09, n),
                            rng.uniform(-math.pi, math.pi, n)])


def _lengths(design: Design, q: np.ndarray) -> np.ndarray:
    """Cable lengths at the pose ``q`` straight from the geometry: |F_i - (P + R m_i)|."""
    c, s = math.cos(q[2]), math.sin(q[2])
    body = body_points(design)
    moving = np.column_stack([q[0] + c * body[:, 0] - s * body[:, 1], q[1] + s * body[:, 0] + c * body[:, 1]])
    return np.asarray(np.hypot(*(fixed_points(design) - moving).T))


def _potential(design: Design, q: np.ndarray, t: np.ndarray) -> float:
    """``m g y + sum_i t_i L_i`` (tensions held fixed): its gradient is the equilibrium residual."""
    return float(design.weight * q[1] + t @ _lengths(design, q))


def _residual_fd(design: Design, q: np.ndarray, t: np.ndarray, h: float = 1e-6) -> np.ndarray:
    out = np.empty(3)
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        out[j] = (_potential(design, q + e, t) - _potential(design, q - e, t)) / (2 * h)
    return out


def _tensions(design: Design, z: np.ndarray, t_left: float, t_right: float, rigid: bool) -> np.ndarray:
    tc = z[2] if rigid else design.k_central * (z[2] - design.l0)
    return np.array([tc, t_left, t_right])


def _pose(design: Design, z: np.ndarray, rigid: bool) -> np.ndarray:
    rho = design.l0 if rigid else z[2]
    q, _ = _pose_from_angles(design, np.array([z[0], z[1], rho]))
    return np.asarray(q)


def _cables(design: Design, q: np.ndarray) -> tuple[np.ndarray, ...]:
    length, grad, hess, unit = (np.full(3, np.nan), np.full((3, 3), np.nan), np.full((3, 3, 3), np.nan),
                                np.full((3, 2), np.nan))
    ke.cables(design_params(design), q, length, grad, hess, unit)
    return length, grad, hess, unit


# ---- cable kinematics, stiffness ----


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: d.name)
def test_cables_are_the_geometry_and_its_derivatives(design: Design) -> None:
    q = _poses(1)
    n = len(q)
    out = [np.full((n, *shape), np.nan) for shape in ((3,), (3, 3), (3, 3, 3), (3, 2))]
    ke.cables_batch(design_params(design), q, *out)
    for new, old in zip(out, cable_kinematics_numpy(design, q), strict=True):
        np.testing.assert_allclose(new, old, rtol=1e-13, atol=1e-15)
    h = 1e-6
    for k in range(n):
        length, grad, hess, unit = (a[k] for a in out)
        np.testing.assert_allclose(length, _lengths(design, q[k]), rtol=1e-14)
        for j in range(3):
            e = np.zeros(3)
            e[j] = h
            fd = (_lengths(design, q[k] + e) - _lengths(design, q[k] - e)) / (2 * h)
            np.testing.assert_allclose(grad[:, j], fd, rtol=0, atol=1e-8)
            _, gp, _, _ = _cables(design, q[k] + e)
            _, gm, _, _ = _cables(design, q[k] - e)
            np.testing.assert_allclose(hess[:, :, j], (gp - gm) / (2 * h), rtol=0, atol=1e-6 * np.abs(hess).max())
        # unit vectors from the moving to the fixed end, of length one
        np.testing.assert_allclose(np.hypot(unit[:, 0], unit[:, 1]), 1.0, rtol=1e-15)
        np.testing.assert_allclose(unit, -grad[:, :2], rtol=0, atol=0)


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: d.name)
def test_stiffness_is_the_hessian_of_the_potential_with_springs(design: Design) -> None:
    q = _poses(2)
    t = np.random.default_rng(3).uniform(1.0, 60.0, (len(q), 3))
    out = np.full((len(q), 3, 3), np.nan)
    ke.stiffness_batch(design_params(design), q, t, out)
    _, grad, hess, _ = cable_kinematics_numpy(design, q)
    np.testing.assert_allclose(out, _stiffness(design, grad, hess, t), rtol=1e-12, atol=1e-9)
    assert np.array_equal(out, np.swapaxes(out, -1, -2))  # symmetrised bit for bit
    # k_c for the central cable, k_l for both lateral ones: the spring part alone
    single = np.full((3, 3), np.nan)
    ke.stiffness(design_params(design), grad[0], hess[0], np.zeros(3), single)
    k = np.array([design.k_central, design.k_lateral, design.k_lateral])
    np.testing.assert_allclose(single, np.einsum("i,ij,ik->jk", k, grad[0], grad[0]), rtol=1e-13, atol=1e-9)


# ---- pose, residual, Jacobian ----


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: d.name)
def test_pose_and_its_derivative_in_the_newton_unknowns(design: Design) -> None:
    p = design_params(design)
    h = 1e-7
    for z in ([0.3, 1.1, 0.021], [-2.5, -0.4, 0.017], [3.0, 2.9, 0.03]):
        q, dq = np.full(3, np.nan), np.full((3, 3), np.nan)
        ct, st = ke.pose(p, z[0], z[1], z[2], q, dq)
        assert (ct, st) == (math.cos(z[0]), math.sin(z[0]))
        q0, _ = _pose_from_angles(design, np.array(z))
        np.testing.assert_allclose(q, q0, rtol=1e-15, atol=1e-17)
        for c in range(3):
            zp, zm = np.array(z), np.array(z)
            zp[c] += h
            zm[c] -= h
            fd = (_pose_from_angles(design, zp)[0] - _pose_from_angles(design, zm)[0]) / (2 * h)
            np.testing.assert_allclose(dq[:, c], fd, rtol=0, atol=1e-8)


def _evaluate(design: Design, z: np.ndarray, t_left: float, t_right: float, rigid: bool) -> tuple[float, ...]:
    res, jac, t = np.full(3, np.nan), np.full((3, 3), np.nan), np.full(3, np.nan)
    norm = ke.evaluate(design_params(design), np.asarray(z, dtype=float), t_left, t_right, rigid, res, jac, t,
                       ke.work_buffers())
    return norm, res, jac, t


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: d.name)
@pytest.mark.parametrize("rigid", [False, True])
def test_residual_is_the_gradient_of_the_potential_and_jacobian_its_derivative(design: Design, rigid: bool) -> None:
    forces = (17.0, 6.5)
    h = 1e-7
    starts = ([0.3, 1.1, 0.021], [-2.5, -0.4, 12.0], [1.9, 2.9, -4.0]) if rigid else (
        [0.3, 1.1, 0.021], [-2.5, -0.4, 0.017], [1.9, 2.9, 0.03])
    for z in map(np.array, starts):
        norm, res, jac, t = _evaluate(design, z, *forces, rigid)
        np.testing.assert_array_equal(t, _tensions(design, z, *forces, rigid))
        q = _pose(design, z, rigid)
        np.testing.assert_allclose(res, _residual_fd(design, q, t), rtol=0, atol=1e-6 * max(1.0, np.abs(t).max()))
        assert norm == np.abs(res).max()
        for c in range(3):
            zp, zm = z.copy(), z.copy()
            zp[c] += h * max(1.0, abs(z[c]))
            zm[c] -= h * max(1.0, abs(z[c]))
            fd = (_evaluate(design, zp, *forces, rigid)[1] - _evaluate(design, zm, *forces, rigid)[1]) / (zp[c] - zm[c])
            np.testing.assert_allclose(jac[:, c], fd, rtol=1e-5, atol=1e-5 * np.abs(jac).max())


def test_residual_norm_is_nan_when_a_component_is_nan() -> None:
    # an infinite left force at a pose where its cable has no x component: inf * 0 is NaN in
    # the x row only (the y and moment rows are infinite)
    with np.errstate(invalid="ignore"):  # plain Python warns where the compiled kernel does not
        norm, res, _, _ = _evaluate(FIG5, np.array([0.0, math.pi / 2, FIG5.l0]), math.inf, 0.0, False)
        assert math.isnan(res[0])
        assert np.isinf(res[1:]).all()
        assert math.isnan(norm)
        norm, res, _, _ = _evaluate(FIG5, np.array([0.0, 1.0, FIG5.l0]), math.nan, 0.0, False)
        assert math.isnan(norm)


# ---- small linear algebra ----


def test_solve3_is_lapack_with_pivoting_and_flags_singular_matrices() -> None:
    rng = np.random.default_rng(5)
    mats = [rng.normal(size=(3, 3)) for _ in range(6)]
    mats += [np.array([[0.0, 2.0, 1.0], [1.0, 1.0, 0.0], [3.0, 0.0, 1.0]]),  # zero pivot first
             np.array([[1e-12, 1.0, 0.0], [1.0, 1.0, 1.0], [0.0, 1.0, 2.0]]),  # tiny pivot
             np.array([[1.0, 2.0, 3.0], [0.0, 0.0, 1.0], [0.0, 5.0, 1.0]]),  # zero pivot second
             np.array([[2.0, 1.0, 0.0], [4.0, 3.0, 1.0], [1.0, 7.0, 5.0]])]
    for a in mats:
        b = rng.normal(size=3)
        x = np.full(3, np.nan)
        a0, b0 = a.copy(), b.copy()
        assert ke.solve3(a, b, x)
        np.testing.assert_allclose(x, np.linalg.solve(a, b), rtol=1e-12, atol=1e-12)
        assert np.array_equal(a, a0)
        assert np.array_equal(b, b0)
    for a in (np.array([[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 1.0, 1.0]]),
              np.zeros((3, 3)), np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]])):
        assert not ke.solve3(a, np.ones(3), np.empty(3))


def test_least_squares_is_the_pseudo_inverse_at_every_rank() -> None:
    rng = np.random.default_rng(6)
    cases = [rng.normal(size=(3, r)) @ rng.normal(size=(r, 3)) for r in (3, 2, 1, 2)]
    cases += [np.zeros((3, 3)), np.diag([2.0, 0.0, 0.5]), np.diag([0.0, 0.0, 3.0])]
    for a in cases:
        b = rng.normal(size=3)
        x = np.full(3, np.nan)
        ke.lstsq3(a, b, x)
        np.testing.assert_allclose(x, np.linalg.pinv(a) @ b, rtol=1e-7, atol=1e-9)
    # singular values at or below 1e-6 of the largest are dropped, at every scale of a
    for scale in (1e-3, 1.0, 1e3):
        for a in [scale * (rng.normal(size=(3, 2)) @ rng.normal(size=(2, 3))) for _ in range(3)] + [
                scale * np.diag([1.0, 1.0, 3e-4]), scale * np.diag([1.0, 2e-6, 0.0])]:
            b = rng.normal(size=3)
            x = np.full(3, np.nan)
            ke.lstsq3(a, b, x)
            ref = np.linalg.pinv(a, rcond=1e-6) @ b
            np.testing.assert_allclose(x, ref, rtol=1e-6, atol=1e-9 * np.abs(ref).max())
    # exactly at the cut (a^T a = diag(1, 1e-12, 0), bit for bit): dropped
    x = np.full(3, np.nan)
    ke.lstsq3(np.diag([1.0, 1e-6, 0.0]), np.array([2.0, 3.0, 4.0]), x)
    assert x.tolist() == [2.0, 0.0, 0.0]


def _eigh3(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    w, v = np.full(3, np.nan), np.full((3, 3), np.nan)
    a0 = a.copy()
    ke.eigh3(a, w, v)
    assert np.array_equal(a, a0)  # works on a copy
    return w, v


def test_jacobi_eigen_decomposition_sorted_and_orthonormal() -> None:
    rng = np.random.default_rng(7)
    cases = []
    for _ in range(6):
        basis, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        cases.append(basis @ np.diag(rng.uniform(-5, 5, 3)) @ basis.T)
    cases += [np.diag([3.0, -1.0, 2.0]),  # already diagonal, unsorted: columns follow
              np.diag([1.0, 2.0, 3.0]),
              np.array([[2.0, 0.0, 1.0], [0.0, 5.0, 0.0], [1.0, 0.0, 2.0]]),  # a zero off-diagonal pair
              np.array([[4.0, 1.0, 0.0], [1.0, 3.0, 0.0], [0.0, 0.0, -2.0]]),
              np.array([[1.0, 0.0, 0.0], [0.0, 2.0, 1.5], [0.0, 1.5, 2.0]]),
              np.array([[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]])]  # theta = 0: a 45 degree turn
    for a in cases:
        w, v = _eigh3(a)
        np.testing.assert_allclose(w, np.linalg.eigvalsh(a), rtol=0, atol=1e-14 * np.abs(a).max())
        np.testing.assert_allclose(a @ v, v * w, rtol=0, atol=1e-14 * np.abs(a).max())
        np.testing.assert_allclose(v.T @ v, np.eye(3), rtol=0, atol=1e-15)
    w, v = _eigh3(np.diag([3.0, -1.0, 2.0]))
    assert np.array_equal(w, [-1.0, 2.0, 3.0])
    assert np.array_equal(np.abs(v), np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]))


def test_jacobi_reaches_rounding_on_stiffness_like_spreads() -> None:
    rng = np.random.default_rng(8)
    for spread in (1e3, 1e6, 1e9):
        for _ in range(4):
            basis, _ = np.linalg.qr(rng.normal(size=(3, 3)))
            a = basis @ np.diag(rng.uniform(-1, 1, 3) * np.array([spread, 1.0, 1e-2])) @ basis.T
            w, v = _eigh3(a)
            np.testing.assert_allclose(w, np.linalg.eigvalsh(a), rtol=0, atol=1e-13 * np.abs(a).max())
            np.testing.assert_allclose(v.T @ v, np.eye(3), rtol=0, atol=1e-14)
            # the small eigenvalues to their own precision too (not only to |a|)
            np.testing.assert_allclose(a @ v, v * w, rtol=0, atol=1e-13 * np.abs(a).max())


def test_jacobi_leaves_a_matrix_diagonal_to_rounding_as_it_is() -> None:
    # off-diagonal part 1e-15 against a diagonal up to 1e6: below rounding of |a|, so no
    # rotation is made, whichever diagonal entry is the large one
    for big in range(3):
        diag = np.array([1e-3, 2e-3, 3e-3])
        diag[big] = 1e6
        a = np.diag(diag) + 1e-15 * (np.ones((3, 3)) - np.eye(3))
        w, v = _eigh3(a)
        assert np.array_equal(w, np.sort(diag))
        assert np.array_equal(v, np.eye(3)[:, np.argsort(diag)])


# ---- modes, stiffness at P ----


def _equilibria(design: Design, forces: tuple[float, float] = (20.0, 10.0), grid: int = 6) -> list:
    return list(equilibria(design, *forces, grid=grid))


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: d.name)
def test_modes_are_those_of_the_numpy_eigh(design: Design) -> None:
    eqs = _equilibria(design)
    assert len(eqs) >= 4
    q = np.stack([e.q for e in eqs])
    t = np.array([[e.t_central, e.t_left, e.t_right] for e in eqs])
    n = len(eqs)
    kmat, values, vectors = np.full((n, 3, 3), np.nan), np.full((n, 3), np.nan), np.full((n, 3, 3), np.nan)
    kind = np.full((n, 3), -1, dtype=np.int64)
    ke.modes_batch(design_params(design), q, t, kmat, values, vectors, kind)
    _, grad, hess, unit = cable_kinematics_numpy(design, q)
    k_old = _stiffness(design, grad, hess, t)
    np.testing.assert_allclose(kmat, k_old, rtol=1e-12, atol=1e-9)
    old = _modes(k_old, unit[:, 0, :])
    scale = np.abs(k_old).max(axis=(1, 2))[:, None]
    np.testing.assert_allclose(values / scale, old.values / scale, rtol=0, atol=1e-12)
    np.testing.assert_allclose(vectors, old.vectors, rtol=0, atol=1e-8)
    assert np.array_equal(kind, old.kind)


def test_modes_of_any_pose_and_tensions_are_those_of_the_numpy_eigh() -> None:
    # off the equilibria too: the central cable then points anywhere, away from the lateral ones
    for design in DESIGNS:
        q = _poses(11, 8)
        t = np.random.default_rng(12).uniform(-20.0, 80.0, (len(q), 3))
        n = len(q)
        kmat, values, vectors = np.full((n, 3, 3), np.nan), np.full((n, 3), np.nan), np.full((n, 3, 3), np.nan)
        kind = np.full((n, 3), -1, dtype=np.int64)
        ke.modes_batch(design_params(design), q, t, kmat, values, vectors, kind)
        _, grad, hess, unit = cable_kinematics_numpy(design, q)
        old = _modes(_stiffness(design, grad, hess, t), unit[:, 0, :])
        np.testing.assert_allclose(vectors, old.vectors, rtol=0, atol=1e-8)
        assert np.array_equal(kind, old.kind)
        # the central cable far from the lateral ones in some of these poses
        assert (np.abs(np.einsum("nj,nj->n", unit[:, 0], unit[:, 1])) < 0.5).any()


def test_modes_assign_each_direction_once_by_the_largest_squares() -> None:
    # K diagonal: the eigenvectors are the axes x, y, theta; the central cable along y (x is
    # then 'perpendicular') or along x; every order of the three stiffnesses
    seen = set()
    for u, axis_kind in (((0.0, 1.0), (1, 0, 2)), ((1.0, 0.0), (0, 1, 2)), ((0.0, -1.0), (1, 0, 2))):
        for diag in ([1.0, 9.0, 4.0], [9.0, 1.0, 4.0], [1.0, 4.0, 9.0], [4.0, 1.0, 9.0], [4.0, 9.0, 1.0],
                     [9.0, 4.0, 1.0]):
            k = np.diag(diag)
            values, vectors, kind = np.full(3, np.nan), np.full((3, 3), np.nan), np.full(3, -1, dtype=np.int64)
            ke.modes(k, np.array(u), values, vectors, kind)
            order = np.argsort(diag)[::-1]
            assert np.array_equal(values, np.array(diag)[order])
            assert tuple(kind) == tuple(axis_kind[i] for i in order)
            assert np.array_equal(vectors, np.eye(3)[:, order])  # largest component positive
            seen.add(tuple(kind))
    assert len(seen) == 6
    k = np.diag([-3.0, -1.0, -2.0])  # negative values: the signs of the vectors as well
    values, vectors, kind = np.full(3, np.nan), np.full((3, 3), np.nan), np.full(3, -1, dtype=np.int64)
    ke.modes(-np.eye(3) @ k @ -np.eye(3), np.array([0.0, 1.0]), values, vectors, kind)
    assert np.array_equal(values, [-1.0, -2.0, -3.0])
    assert np.array_equal(vectors, np.eye(3)[:, [1, 2, 0]])
    # mixed directions: the assignment maximising the summed squares, against the numpy one
    rng = np.random.default_rng(9)
    for _ in range(30):
        basis, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        k = basis @ np.diag([7.0, 3.0, 1.0]) @ basis.T
        ang = rng.uniform(-math.pi, math.pi)
        u = np.array([math.cos(ang), math.sin(ang)])
        values, vectors, kind = np.full(3, np.nan), np.full((3, 3), np.nan), np.full(3, -1, dtype=np.int64)
        ke.modes(k, u, values, vectors, kind)
        old = _modes(k[None], u[None])
        np.testing.assert_allclose(values, old.values[0], rtol=1e-13)
        np.testing.assert_allclose(vectors, old.vectors[0], atol=1e-12)
        assert np.array_equal(kind, old.kind[0])


def test_modes_break_ties_as_numpy_argmax_the_first() -> None:
    # an eigenvector with two components of one magnitude (the 45 degree Jacobi turn: c = s
    # bit for bit): the first of them is made positive
    k = np.array([[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 5.0]])
    values, vectors, kind = np.full(3, np.nan), np.full((3, 3), np.nan), np.full(3, -1, dtype=np.int64)
    ke.modes(k, np.array([0.0, 1.0]), values, vectors, kind)
    np.testing.assert_allclose(values, [5.0, 3.0, -1.0], rtol=1e-15)
    for j in (1, 2):
        assert abs(vectors[0, j]) == abs(vectors[1, j])
        assert vectors[0, j] > 0.0
    # two assignments scoring the same (the central cable at 45 degrees between the x and y
    # modes): the first permutation of the list, as numpy's argmax
    u = np.array([np.sqrt(0.5), np.sqrt(0.5)])
    for diag in ([9.0, 4.0, 1.0], [4.0, 9.0, 1.0], [1.0, 9.0, 4.0]):
        ke.modes(np.diag(diag), u, values, vectors, kind)
        old = _modes(np.diag(diag)[None], u[None])
        assert np.array_equal(kind, old.kind[0])
    # NaN in: NaN modes, no error, and the first assignment (none scores)
    ke.modes(np.full((3, 3), np.nan), np.array([0.0, 1.0]), values, vectors, kind)
    assert np.isnan(values).all()
    assert np.isnan(vectors).all()
    assert kind.tolist() == [0, 1, 2]


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: d.name)
def test_stiffness_at_p_is_the_schur_complement(design: Design) -> None:
    eqs = _equilibria(design)
    k = np.stack([e.stiffness for e in eqs])
    u = np.stack([cable_kinematics_numpy(design, e.q)[3][0] for e in eqs])
    out = np.full((len(eqs), 7), np.nan)
    ke.point_stiffness_batch(k, u, out)
    old = stiffness_at_p_numpy(k, u)
    np.testing.assert_allclose(out[:, :4], np.column_stack([old.kp_max, old.kp_min, old.k_perp, old.k_theta]),
                               rtol=1e-9)
    np.testing.assert_allclose(out[:, 4:], old.cartesian.reshape(-1, 4)[:, [0, 1, 3]], rtol=1e-12)
    for i in range(len(eqs)):  # the definitions: K_P^-1 = (K^-1)_tt, 1 / k_theta = (K^-1)_rr
        c = np.linalg.inv(k[i])
        kp = np.linalg.inv(c[:2, :2])
        np.testing.assert_allclose(out[i, [4, 5, 6]], kp.ravel()[[0, 1, 3]], rtol=1e-6)
        np.testing.assert_allclose(out[i, :2], np.linalg.eigvalsh(kp)[::-1], rtol=1e-6)
        n = np.array([-u[i, 1], u[i, 0]])
        np.testing.assert_allclose(out[i, 2], 1.0 / (n @ c[:2, :2] @ n), rtol=1e-6)
        np.testing.assert_allclose(out[i, 3], 1.0 / c[2, 2], rtol=1e-6)


# ---- Newton ----


def _newton_kernel(design: Design, z0: np.ndarray, forces: tuple[float, float], rigid: bool,
                   max_iter: int) -> tuple[np.ndarray, ...]:
    z = np.array(z0, dtype=float)
    res, t = np.full(3, np.nan), np.full(3, np.nan)
    norm = ke.newton(design_params(design), z, *forces, rigid, max_iter, res, t)
    return z, res, t, norm


def _starts(design: Design, rigid: bool, forces: tuple[float, float]) -> np.ndarray:
    angles = np.array([[0.3, 1.2], [-0.5, -1.7], [2.0, 1.3], [-2.2, 0.4], [1.0, -2.8], [-3.0, 3.0]])
    rho = np.array([1.0, 0.6, 1.3, 1.6, 0.3, 1.0]) * design.l0
    third = _rigid_tc_guess(design, angles, *forces) if rigid else rho
    return np.column_stack([angles, third])


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: d.name)
@pytest.mark.parametrize("rigid", [False, True])
@pytest.mark.parametrize("max_iter", [1, 3, 60])
def test_newton_takes_the_steps_of_the_numpy_newton(design: Design, rigid: bool, max_iter: int) -> None:
    forces = (20.0, 10.0)
    z0 = _starts(design, rigid, forces)
    n = len(z0)
    z_old, res_old, t_old = _newton(design, z0, np.full(n, forces[0]), np.full(n, forces[1]), rigid, max_iter)
    for k in range(n):
        z, res, t, norm = _newton_kernel(design, z0[k], forces, rigid, max_iter)
        scale = max(1.0, abs(z_old[k, 2]))
        np.testing.assert_allclose(z, z_old[k], rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(t, t_old[k], rtol=1e-9, atol=1e-9)
        assert norm == np.abs(res).max()
        np.testing.assert_allclose(norm, np.abs(res_old[k]).max(), rtol=1e-3, atol=1e-12)
        # res and t are those at the returned z
        _, res_z, _, t_z = _evaluate(design, z, *forces, rigid)
        assert np.array_equal(res, res_z)
        assert np.array_equal(t, t_z)


#: Starts (index into a 16-point grid of [-3.1, 3.1] for theta and phi) whose Newton ends by
#: the stall rule at iteration 10, by it later (13-17), or converges after more than 10
#: iterations: fig1a, elastic and rigid, under (20, 10) N.
_GRID16 = np.linspace(-3.1, 3.1, 16)
_LONG_STARTS = {False: [(0, 4), (14, 11), (3, 9), (10, 0)], True: [(0, 3), (13, 13), (4, 14), (6, 6)]}


@pytest.mark.parametrize("rigid", [False, True])
def test_newton_stall_rule_and_long_runs_are_those_of_the_numpy_newton(rigid: bool) -> None:
    forces = (20.0, 10.0)
    p = design_params(FIG1A)
    starts = []
    for i, j in _LONG_STARTS[rigid]:
        th, ph = _GRID16[i], _GRID16[j]
        starts.append([th, ph, ke.rigid_tension_guess(p, th, ph, *forces) if rigid else FIG1A.l0])
    z0 = np.array(starts)
    n = len(z0)
    z_old, res_old, _ = _newton(FIG1A, z0, np.full(n, forces[0]), np.full(n, forces[1]), rigid, 60)
    stalled = 0
    for k in range(n):
        z, _, _, norm = _newton_kernel(FIG1A, z0[k], forces, rigid, 60)
        np.testing.assert_allclose(z, z_old[k], rtol=0, atol=1e-9 * max(1.0, abs(z_old[k, 2])))
        np.testing.assert_allclose(norm, np.abs(res_old[k]).max(), rtol=1e-3, atol=1e-12)
        # it took more than 10 iterations: 10 give another z
        z10 = _newton_kernel(FIG1A, z0[k], forces, rigid, 10)[0]
        assert np.abs(z10 - z).max() > 1e-9 or norm > 1e-3
        stalled += norm > 1e-3
    assert stalled == 3


def test_newton_falls_back_to_least_squares_on_a_singular_jacobian() -> None:
    # rigid, no lateral force and no central tension: every t_i H_i is zero, so the angle
    # columns of the Jacobian vanish; the step is the least-squares one in t_central alone
    z0 = np.array([0.3, 1.2, 0.0])
    n0, r0, jac0, _ = _evaluate(FIG1A, z0, 0.0, 0.0, True)
    assert not ke.solve3(jac0, r0, np.empty(3))
    z, _, _, norm = _newton_kernel(FIG1A, z0, (0.0, 0.0), True, 1)
    step = -np.linalg.pinv(jac0) @ r0
    assert step[0] == step[1] == 0.0
    np.testing.assert_allclose(z, z0 + step, rtol=1e-12, atol=1e-15)
    assert norm < n0
    z_old, _, _ = _newton(FIG1A, z0[None], np.zeros(1), np.zeros(1), True, 3)
    np.testing.assert_allclose(_newton_kernel(FIG1A, z0, (0.0, 0.0), True, 3)[0], z_old[0], rtol=1e-12, atol=1e-12)


def test_newton_drops_the_overflowing_components_of_a_step() -> None:
    # subnormal tensions: the angle columns of the Jacobian are subnormal but not zero, so
    # elimination overflows in the angles; those components are dropped, the step in the
    # central tension taken
    tiny = 1e-310
    z0 = np.array([0.3, 1.2, tiny])
    with np.errstate(all="ignore"):  # plain Python warns where the compiled kernel does not
        n0, r0, jac0, _ = _evaluate(FIG1A, z0, tiny, tiny, True)
        step = np.empty(3)
        assert ke.solve3(jac0, r0, step)
        assert not np.isfinite(step[:2]).all()
        assert np.isfinite(step[2])
        z, _, _, norm = _newton_kernel(FIG1A, z0, (tiny, tiny), True, 1)
    assert np.array_equal(z[:2], z0[:2])
    assert z[2] != z0[2]
    assert norm < n0


def test_newton_from_an_equilibrium_stops_at_once_and_one_step_is_capped() -> None:
    forces = (20.0, 10.0)
    e = _equilibria(FIG1A)[0]
    z0 = np.array([e.theta, e.phi, e.central_length])
    z, _, _, norm = _newton_kernel(FIG1A, z0, forces, False, 60)
    assert norm <= ke.RES_TOL or np.array_equal(z, z0) or np.abs(z - z0).max() < 1e-12
    # a start far off: the first step moves an angle by MAX_ANGLE_STEP at most, rho by 0.25 max(l0, h1, b1)
    for rigid in (False, True):
        start = np.array([2.5, -2.0, FIG1A.l0 if not rigid else 5.0])
        z, _, _, _ = _newton_kernel(FIG1A, start, forces, rigid, 1)
        assert np.abs(z[:2] - start[:2]).max() <= ke.MAX_ANGLE_STEP * (1 + 1e-12)
        if not rigid:
            assert abs(z[2] - start[2]) <= 0.25 * max(FIG1A.l0, FIG1A.h1, FIG1A.b1) * (1 + 1e-12)
        assert not np.array_equal(z, start)


def test_newton_caps_the_central_length_step_by_the_largest_of_l0_h1_b1() -> None:
    # h1 the largest of the three: a start with the central cable far too long moves rho by
    # exactly 0.25 h1 in its first step (the angles move little)
    tall = Design(name="tall", b0=0.05, b1=0.03, h0=0.04, h1=0.06, l0=0.01, mass=0.05, t_min=0.0, t_max=100.0)
    for rho in (0.03, 0.05):
        z0 = np.array([0.1, 1.4, rho])
        z, _, _, _ = _newton_kernel(tall, z0, (20.0, 10.0), False, 1)
        assert z[2] - z0[2] == pytest.approx(-0.25 * tall.h1, rel=1e-13)
        assert np.abs(z[:2] - z0[:2]).max() < 1e-3


@pytest.mark.parametrize("rigid", [False, True])
def test_converged_newton_roots_solve_the_model_equations(rigid: bool) -> None:
    # scipy's root finder on the same equations, written from the model: the potential's gradient
    design, forces = ODD, (14.0, 9.0)

    def equations(z: np.ndarray) -> np.ndarray:
        t = _tensions(design, z, *forces, rigid)
        return _residual_fd(design, _pose(design, z, rigid), t, h=1e-7)

    found = 0
    for z0 in _starts(design, rigid, forces):
        z, _, t, norm = _newton_kernel(design, z0, forces, rigid, 60)
        if not norm <= 1e-9:
            continue
        found += 1
        assert norm <= ke.RES_TOL * 100
        sol = root(equations, z, method="hybr", options={"xtol": 1e-13})
        assert sol.success
        np.testing.assert_allclose(sol.x[:2], z[:2], rtol=0, atol=1e-7)
        np.testing.assert_allclose(sol.x[2], z[2], rtol=1e-6)
        np.testing.assert_allclose(equations(z), 0.0, atol=1e-5 * max(1.0, abs(t[0])))
    assert found >= 2


def test_newton_stalls_where_no_step_lowers_the_residual() -> None:
    # max_iter = 0: the start is returned as it is, with its residual
    z0 = np.array([0.3, 1.2, FIG1A.l0])
    z, res, t, norm = _newton_kernel(FIG1A, z0, (20.0, 10.0), False, 0)
    assert np.array_equal(z, z0)
    n0, r0, _, t0 = _evaluate(FIG1A, z0, 20.0, 10.0, False)
    assert norm == n0
    assert np.array_equal(res, r0)
    assert np.array_equal(t, t0)
    # a NaN start: nothing improves on NaN, z is kept
    z, _, _, norm = _newton_kernel(FIG1A, np.array([np.nan, 1.0, FIG1A.l0]), (20.0, 10.0), False, 60)
    assert math.isnan(norm)
    assert math.isnan(z[0])


def test_newton_batch_is_newton_on_each_row() -> None:
    forces = (12.0, 30.0)
    for rigid in (False, True):
        z0 = _starts(ODD, rigid, forces)
        n = len(z0)
        z = z0.copy()
        res, t, norm = np.full((n, 3), np.nan), np.full((n, 3), np.nan), np.full(n, np.nan)
        tl = np.array([12.0, 12.0, 5.0, 12.0, 40.0, 12.0])
        tr = np.array([30.0, 30.0, 30.0, 2.0, 30.0, 30.0])
        ke.newton_batch(design_params(ODD), z, tl, tr, rigid, 20, res, t, norm)
        for k in range(n):
            zk, rk, tk, nk = _newton_kernel(ODD, z0[k], (tl[k], tr[k]), rigid, 20)
            assert np.array_equal(z[k], zk)
            assert np.array_equal(res[k], rk)
            assert np.array_equal(t[k], tk)
            assert norm[k] == nk


def test_rigid_tension_guess_is_the_least_squares_central_tension() -> None:
    angles = np.array([[0.3, 1.2], [-0.5, -1.7], [2.0, 1.3], [-2.2, 0.4]])
    for design in DESIGNS:
        p = design_params(design)
        out = ke.rigid_tension_guesses(p, angles, 20.0, 7.0)
        np.testing.assert_allclose(out, _rigid_tc_guess(design, angles, 20.0, 7.0), rtol=1e-12)
        for k, (th, ph) in enumerate(angles):
            assert ke.rigid_tension_guess(p, th, ph, 20.0, 7.0) == out[k]


# ---- description, refinement, de-duplication ----


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: d.name)
@pytest.mark.parametrize("rigid", [False, True])
def test_describe_fills_every_field_as_the_numpy_finish(design: Design, rigid: bool) -> None:
    forces = (20.0, 10.0)
    z0 = _starts(design, rigid, forces)
    n = len(z0)
    z, res, t = _newton(design, z0, np.full(n, forces[0]), np.full(n, forces[1]), rigid, 60)
    rows = np.full((n, ke.N_FIELDS), np.nan)
    ke.describe(design_params(design), z, t, res, rigid, rows)
    assert not np.isnan(rows).any()
    for row, e in zip(rows, _finish(design, z, res, t, rigid), strict=True):
        f = dict(zip(ke.FIELDS, row, strict=True))
        np.testing.assert_allclose([f["x"], f["y"]], [e.x, e.y], rtol=0, atol=1e-15)
        np.testing.assert_allclose(wrap_angle([f["theta"], f["phi"]]), [e.theta, e.phi], rtol=0, atol=1e-15)
        np.testing.assert_allclose([f["t_central"], f["t_left"], f["t_right"], f["central_length"]],
                                   [e.t_central, e.t_left, e.t_right, e.central_length], rtol=1e-15)
        np.testing.assert_allclose([f["length_left"], f["length_right"]], e.lateral_lengths, rtol=1e-14)
        assert f["residual"] == e.residual
        assert (f["antagonistic"], f["stable"], f["stable_force_control"]) == (
            float(e.antagonistic), float(e.stable), float(e.stable_force_control))
        kscale = np.abs(e.stiffness).max()
        np.testing.assert_allclose(row[11:20], e.stiffness.ravel(), rtol=0, atol=1e-12 * kscale)
        np.testing.assert_allclose(row[20:23], e.k, rtol=0, atol=1e-11 * kscale)
        np.testing.assert_allclose(row[23:32], e.vectors.ravel(), rtol=0, atol=1e-8)
        assert tuple(MODE_KINDS[int(j)] for j in row[32:35]) == e.kind
        np.testing.assert_allclose(row[38:42], [e.kp_max, e.kp_min, e.k_perp, e.k_theta], rtol=1e-8)


def test_finish_is_describe_without_the_flags() -> None:
    forces = (20.0, 10.0)
    for rigid in (False, True):
        z0 = _starts(ODD, rigid, forces)
        n = len(z0)
        z, res, t = _newton(ODD, z0, np.full(n, forces[0]), np.full(n, forces[1]), rigid, 60)
        rows = np.full((n, ke.N_FIELDS), np.nan)
        ke.describe(design_params(ODD), z, t, res, rigid, rows)
        q, kmat, values, vectors = (np.full((n, 3), np.nan), np.full((n, 3, 3), np.nan), np.full((n, 3), np.nan),
                                    np.full((n, 3, 3), np.nan))
        kind, unit = np.full((n, 3), -1, dtype=np.int64), np.full((n, 2), np.nan)
        ke.finish(design_params(ODD), z, t, rigid, q, kmat, values, vectors, kind, unit)
        np.testing.assert_array_equal(q, rows[:, [0, 1, 2]])
        np.testing.assert_array_equal(kmat.reshape(n, 9), rows[:, 11:20])
        np.testing.assert_array_equal(values, rows[:, 20:23])
        np.testing.assert_array_equal(vectors.reshape(n, 9), rows[:, 23:32])
        np.testing.assert_array_equal(kind, rows[:, 32:35])
        np.testing.assert_allclose(unit, cable_kinematics_numpy(ODD, q)[3][:, 0], rtol=1e-14, atol=1e-16)


def test_force_control_flag_drops_only_the_lateral_springs() -> None:
    # lateral springs almost without stiffness: stable with them held is then stable under
    # force control too, and the central spring's k_c is what holds it; the flag as numpy's
    design = ODD.replace(name="soft_lateral", k_lateral=1e-3)
    forces = (20.0, 10.0)
    z0 = _starts(design, False, forces)
    n = len(z0)
    z, res, t = _newton(design, z0, np.full(n, forces[0]), np.full(n, forces[1]), False, 60)
    rows = np.full((n, ke.N_FIELDS), np.nan)
    ke.describe(design_params(design), z, t, res, False, rows)
    old = _finish(design, z, res, t, False)
    assert rows[:, 37].tolist() == [float(e.stable_force_control) for e in old]
    assert rows[:, 9].tolist() == [float(e.stable) for e in old]
    assert 1.0 in rows[:, 37]


def test_stability_flags_need_a_positive_definite_stiffness() -> None:
    # no springs and no tensions: K = 0, stable neither way (positive definite, not semidefinite)
    p = design_params(FIG5).copy()
    p[[8, 9]] = 0.0
    out = np.full(ke.N_FIELDS, np.nan)
    with np.errstate(invalid="ignore", divide="ignore"):  # the stiffness at P of K = 0 is NaN
        ke.describe(p, np.array([[0.3, 1.2, 0.02]]), np.zeros((1, 3)), np.zeros((1, 3)), False, out[None])
    assert out[11:20].tolist() == [0.0] * 9
    assert out[20:23].tolist() == [0.0] * 3
    assert (out[9], out[37]) == (0.0, 0.0)


def _level_attachment(sign: float) -> np.ndarray:
    """``z = (theta, -pi/2, rho)``, ``theta`` of the given sign, with the lower lateral attachment
    at y = 0 bit for bit (a scan over a few ulps of rho around the root of
    ``h0 - rho + h1 cos(theta) - b1/2 |sin(theta)|``, at a few theta)."""
    p = design_params(FIG5)
    half = FIG5.b1 / 2.0
    out = np.full(ke.N_FIELDS, np.nan)
    for theta in sign * np.linspace(0.3, 0.6, 16):
        st = np.sin(theta)
        rho = FIG5.h0 + FIG5.h1 * np.cos(theta) - half * abs(st)
        for k in range(-16, 17):
            z = np.array([theta, -np.pi / 2, rho + k * np.spacing(rho)])
            ke.describe(p, z[None], np.array([[10.0, 5.0, 5.0]]), np.zeros((1, 3)), False, out[None])
            if out[1] - half * abs(st) == 0.0:
                return z
    raise AssertionError("no pose with an attachment at y = 0 found")


def test_an_attachment_on_the_base_line_is_not_antagonistic() -> None:
    p = design_params(FIG5)
    half = FIG5.b1 / 2.0
    out = np.full(ke.N_FIELDS, np.nan)
    for sign in (1.0, -1.0):
        z = _level_attachment(sign)
        theta = z[0]
        ke.describe(p, z[None], np.array([[10.0, 5.0, 5.0]]), np.zeros((1, 3)), False, out[None])
        low, high = sorted([out[1] - half * np.sin(theta), out[1] + half * np.sin(theta)])
        assert (low, high > 0.0) == (0.0, True)
        assert out[8] == 0.0


def test_antagonistic_flag_is_both_lateral_attachments_above_the_base() -> None:
    # y -/+ b1/2 sin(theta) against 0, around the flag's edge (rho long enough to go below)
    p = design_params(FIG5)
    half = FIG5.b1 / 2.0
    out = np.full(ke.N_FIELDS, np.nan)
    seen = []
    for theta, phi, rho in ((0.2, 1.2, 0.1), (0.2, -1.2, 0.1), (1.4, -0.9, 0.1), (-1.4, -0.9, 0.1),
                            (1.4, -0.55, 0.1), (-1.4, -0.55, 0.1), (0.0, 0.0, 0.1), (2.5, 0.5, 0.05), (0.3, -1.5, 0.2)):
        z = np.array([theta, phi, rho])
        ke.describe(p, z[None], np.array([[10.0, 5.0, 5.0]]), np.zeros((1, 3)), False, out[None])
        y = FIG5.h0 + rho * math.sin(phi) + FIG5.h1 * math.cos(theta)
        low, high = y - half * math.sin(theta), y + half * math.sin(theta)
        assert out[1] == pytest.approx(y, abs=1e-15)
        assert out[8] == float(low > 0 and high > 0)
        seen.append((low > 0, high > 0))
    assert set(seen) == {(True, True), (True, False), (False, True), (False, False)}


@pytest.mark.parametrize("rigid", [False, True])
def test_refine_follows_the_numpy_refinement(rigid: bool) -> None:
    start = next(e for e in equilibria(FIG5, 20.0, 10.0, rigid=rigid, grid=6) if e.antagonistic and e.stable)
    for level in (20.5, 24.0, 35.0):
        new = refine_equilibrium(FIG5, level, level / 2.0, start, rigid=rigid)
        old = refine_equilibrium_numpy(FIG5, level, level / 2.0, start, rigid=rigid)
        assert new is not None
        assert old is not None
        np.testing.assert_allclose([new.x, new.y, new.theta, new.phi], [old.x, old.y, old.theta, old.phi],
                                   rtol=0, atol=1e-12)
        np.testing.assert_allclose(new.stiffness, old.stiffness, rtol=1e-10, atol=1e-6)
        assert new.residual <= 1e-9


def _refine(design: Design, z0: np.ndarray, forces: tuple[float, float], rigid: bool = False,
            max_iter: int = 15, tol: float = 1e-9, max_jump: float = 0.5) -> tuple[bool, np.ndarray]:
    out = np.full(ke.N_FIELDS, np.nan)
    z = np.array(z0, dtype=float)
    ok = ke.refine(design_params(design), z, *forces, rigid, max_iter, tol, max_jump, out)
    assert np.array_equal(z, z0)  # the start is not touched
    return bool(ok), out


def test_refine_fails_on_residual_length_and_jump() -> None:
    forces = (20.0, 10.0)
    e = _equilibria(FIG1A)[0]
    z_eq = np.array([e.theta, e.phi, e.central_length])
    ok, out = _refine(FIG1A, z_eq, forces)
    assert ok
    assert out[10] <= 1e-9
    assert np.isfinite(out).all()
    # the same branch a full turn away: not a jump
    for turn in (2 * math.pi, -2 * math.pi):
        ok, out2 = _refine(FIG1A, z_eq + np.array([turn, -turn, 0.0]), forces)
        assert ok
        np.testing.assert_allclose(out2[[0, 1, 4]], out[[0, 1, 4]], rtol=1e-9)
    # too few iterations from a far start: residual above tol
    far = z_eq + np.array([0.4, -0.4, 0.0])
    assert not _refine(FIG1A, far, forces, max_iter=1)[0]
    assert _refine(FIG1A, far, forces, max_iter=60, max_jump=4.0)[0]
    # it converges, but an angle moved by more than max_jump
    ok, out3 = _refine(FIG1A, far, forces, max_iter=60, max_jump=4.0)
    moved = np.abs(wrap_angle(out3[[2, 3]] - far[:2])).max()
    assert not _refine(FIG1A, far, forces, max_iter=60, max_jump=0.999 * moved)[0]
    assert _refine(FIG1A, far, forces, max_iter=60, max_jump=1.001 * moved)[0]
    # the tolerance is an upper bound on the final residual
    assert not _refine(FIG1A, far, forces, max_iter=60, max_jump=4.0, tol=0.5 * out3[10])[0]
    assert _refine(FIG1A, far, forces, max_iter=60, max_jump=4.0, tol=out3[10])[0]
    # a central length that is not positive fails (elastic), whatever the tolerance; the third
    # unknown of the rigid model is the central tension, of either sign
    huge = 1e12
    for rho in (-0.01, 0.0, -0.0):
        assert not _refine(FIG1A, np.array([0.3, 1.2, rho]), forces, max_iter=0, tol=huge)[0]
    assert _refine(FIG1A, np.array([0.3, 1.2, 5e-324]), forces, max_iter=0, tol=huge)[0]
    for tc in (-30.0, 0.0, 30.0):
        assert _refine(FIG1A, np.array([0.3, 1.2, tc]), forces, rigid=True, max_iter=0, tol=huge)[0]


def test_refine_measures_the_jump_on_the_torus() -> None:
    # fig5's rigid Newton from (0.3, 0.7) travels more than pi in an angle: the jump is the
    # distance on the torus, 2 pi less
    p = design_params(FIG5)
    z0 = np.array([0.3, 0.7, ke.rigid_tension_guess(p, 0.3, 0.7, 20.0, 10.0)])
    ok, out = _refine(FIG5, z0, (20.0, 10.0), rigid=True, max_iter=60, max_jump=10.0)
    assert ok
    d = out[[2, 3]] - z0[:2]
    assert np.abs(d).max() > math.pi + 0.01
    moved = float(np.abs(d - 2 * np.pi * np.round(d / (2 * np.pi))).max())
    assert moved < math.pi - 0.01
    assert _refine(FIG5, z0, (20.0, 10.0), rigid=True, max_iter=60, max_jump=moved)[0]  # at most max_jump
    assert not _refine(FIG5, z0, (20.0, 10.0), rigid=True, max_iter=60, max_jump=np.nextafter(moved, 0.0))[0]
    assert _refine(FIG5, z0, (20.0, 10.0), rigid=True, max_iter=60, max_jump=0.5 * (moved + math.pi))[0]


def test_distinct_keeps_the_first_of_every_group_on_the_torus() -> None:
    tol = 1e-3
    theta = np.array([0.1, 0.1 + 0.5e-3, 0.1 + 2e-3, math.pi - 1e-4, -math.pi + 1e-4, 0.1, 0.1, 2.0])
    phi = np.array([0.2, 0.2, 0.2, 1.0, 1.0, 0.2 + 2e-3, 0.2 - 0.9e-3, -math.pi + 1e-4])
    theta = np.append(theta, 2.0 - 2 * math.pi)
    phi = np.append(phi, math.pi - 1e-4)
    keep = ke.distinct(theta, phi, tol)
    assert keep.dtype == np.int64
    assert keep.tolist() == [0, 2, 3, 5, 7]
    # a gap of exactly tol is distinct, below tol is not
    assert ke.distinct(np.array([0.0, 0.25]), np.array([0.0, 0.0]), 0.25).tolist() == [0, 1]
    assert ke.distinct(np.array([0.0, 0.0]), np.array([0.0, 0.25]), 0.25).tolist() == [0, 1]
    assert ke.distinct(np.array([0.0, 0.24]), np.array([0.0, 0.24]), 0.25).tolist() == [0]
    assert ke.distinct(np.array([]), np.array([]), 0.25).tolist() == []


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: d.name)
@pytest.mark.parametrize("rigid", [False, True])
def test_small_grid_equilibria_are_those_of_the_numpy_path(design: Design, rigid: bool) -> None:
    new = equilibria(design, 20.0, 10.0, rigid=rigid, grid=5)
    old = equilibria_numpy(design, 20.0, 10.0, rigid=rigid, grid=5)
    assert len(new) == len(old) >= 3
    for a, b in zip(new, old, strict=True):
        np.testing.assert_allclose([a.x, a.y, a.theta, a.phi], [b.x, b.y, b.theta, b.phi], rtol=0, atol=1e-10)
        assert (a.kind, a.stable, a.antagonistic, a.stable_force_control) == (
            b.kind, b.stable, b.antagonistic, b.stable_force_control)
        assert a.residual <= 1e-9
