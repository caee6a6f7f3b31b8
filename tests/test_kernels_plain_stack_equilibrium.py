"""The stack's elastic kernels (tdesign/kernels/stack_equilibrium.py) on inputs small enough to
run uncompiled: the composition against the stack frames, the potential's gradient and Hessian
against central differences of the potential written here from the model (MODEL.md, "Stacks":
``U = sum_k m_k g (s y_k + (1 - s) yhat_k) + sum_k [k_c (L_c - l0)^2 / 2 + t_l L_l + t_r L_r]``),
the balance of forces and moments on every body, the one-module stack against the single
module's kernels, LAPACK, and the documented contract of the damped Newton and of ``K_tip``.

``make mutation`` mutates the kernel as plain Python (``NUMBA_DISABLE_JIT=1``) against this
file; tests/test_stack_elastic.py finds its equilibria through the modules' regions (grids of
hundreds of cells a side), minutes without numba. Every test here runs in well under a second.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tdesign.design import BUILTIN_DESIGNS, Design
from tdesign.kernels import design_params
from tdesign.kernels import equilibrium as ke
from tdesign.kernels import stack_equilibrium as ks
from tdesign.kinetostatics import equilibria
from tdesign.stack import Stack, scaled, stack_pose

FIG1A, FIG5 = BUILTIN_DESIGNS["fig1a"], BUILTIN_DESIGNS["fig5"]
#: Every length different, a soft central cable and its own mass (as in the single kernel's tests).
ODD = Design(name="odd", b0=0.071, b1=0.043, h0=0.052, h1=0.027, l0=0.019, mass=0.13,
             t_min=1.0, t_max=150.0, k_central=2.0e5, k_lateral=9.0e3)
#: Three different modules, base first.
MIX = Stack((ODD, FIG1A.replace(name="m2", mass=0.04), scaled(FIG5, 0.7, name="m3", mass=0.02, l0=0.009)),
            name="mix")
FORCES = np.array([[40.0, 25.0], [30.0, 18.0], [20.0, 12.0]])
#: A far start's offset from the modules' own equilibria [rad, rad, m].
FAR = np.array([[0.6, 0.5, 0.0], [-0.6, -0.5, 0.0], [0.5, -0.6, 0.0]])


def _params(stack: Stack) -> np.ndarray:
    return np.ascontiguousarray(np.stack([design_params(d) for d in stack.modules]))


def _compose(stack: Stack, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = stack.n_modules
    q, dqdz = np.full((n, 3), np.nan), np.full((3 * n, 3 * n), np.nan)
    ks.compose(_params(stack), np.asarray(z, dtype=float), q, dqdz, np.empty(3), np.empty((3, 3)))
    return q, dqdz


def _assemble(stack: Stack, q: np.ndarray, forces: np.ndarray, s: float, held: bool) -> tuple[np.ndarray, ...]:
    n = stack.n_modules
    grad, hess = np.full(3 * n, np.nan), np.full((3 * n, 3 * n), np.nan)
    tension, length = np.full((n, 3), np.nan), np.full((n, 3), np.nan)
    ks.assemble(_params(stack), np.asarray(q, dtype=float), forces, s, held, grad, hess, tension, length)
    return grad, hess, tension, length


def _ends(stack: Stack, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World fixed and moving ends of every cable ``(N, 3, 2)`` from the poses alone."""
    n = stack.n_modules
    fixed, moving = np.empty((n, 3, 2)), np.empty((n, 3, 2))
    for k, d in enumerate(stack.modules):
        base = np.zeros(3) if k == 0 else q[k - 1]
        f_local = np.array([[0.0, d.h0], [-d.b0 / 2, 0.0], [d.b0 / 2, 0.0]])
        m_local = np.array([[0.0, -d.h1], [-d.b1 / 2, 0.0], [d.b1 / 2, 0.0]])
        for pts, pose, out in ((f_local, base, fixed), (m_local, q[k], moving)):
            c, s = math.cos(pose[2]), math.sin(pose[2])
            out[k] = pose[:2] + pts @ np.array([[c, s], [-s, c]])
    return fixed, moving


def _lengths(stack: Stack, q: np.ndarray) -> np.ndarray:
    fixed, moving = _ends(stack, q.reshape(-1, 3))
    return np.asarray(np.hypot(*np.moveaxis(fixed - moving, -1, 0)))


def _potential(stack: Stack, q: np.ndarray, forces: np.ndarray, s: float) -> float:
    q = q.reshape(-1, 3)
    length = _lengths(stack, q)
    u = 0.0
    for k, d in enumerate(stack.modules):
        if k == 0:
            yhat = q[0, 1]
        else:
            a = q[k - 1, 2]
            yhat = -math.sin(a) * (q[k, 0] - q[k - 1, 0]) + math.cos(a) * (q[k, 1] - q[k - 1, 1])
        u += d.mass * d.g * (s * q[k, 1] + (1.0 - s) * yhat)
        u += 0.5 * d.k_central * (length[k, 0] - d.l0) ** 2 + forces[k] @ length[k, 1:]
    return u


def _fd_gradient(stack: Stack, q: np.ndarray, forces: np.ndarray, s: float) -> np.ndarray:
    x = q.ravel()
    out = np.empty(x.size)
    for c in range(x.size):
        h = 1e-7
        xp, xm = x.copy(), x.copy()
        xp[c] += h
        xm[c] -= h
        out[c] = (_potential(stack, xp, forces, s) - _potential(stack, xm, forces, s)) / (2 * h)
    return out


def _fd_hessian(stack: Stack, q: np.ndarray, forces: np.ndarray, s: float, held: bool) -> np.ndarray:
    """Central differences of the kernel's gradient; ``held``: lateral tensions follow their
    springs, ``t + k_lateral (L(q0) - L(q))``... with the sign of a stretched spring."""
    x = q.ravel()
    l_ref = _lengths(stack, q)
    k_lat = np.array([d.k_lateral for d in stack.modules])

    def grad(y: np.ndarray) -> np.ndarray:
        f = forces + k_lat[:, None] * (_lengths(stack, y)[:, 1:] - l_ref[:, 1:]) if held else forces
        return _assemble(stack, y.reshape(-1, 3), np.ascontiguousarray(f), s, False)[0]

    out = np.empty((x.size, x.size))
    for c in range(x.size):
        h = 1e-7
        xp, xm = x.copy(), x.copy()
        xp[c] += h
        xm[c] -= h
        out[:, c] = (grad(xp) - grad(xm)) / (2 * h)
    return out


def _balance(stack: Stack, q: np.ndarray, forces: np.ndarray) -> np.ndarray:
    """Net force and moment about P_k on every body, ``(N, 3)``: weight, own cables, the cables above."""
    fixed, moving = _ends(stack, q)
    out = np.zeros((stack.n_modules, 3))
    for k, d in enumerate(stack.modules):
        out[k, 1] -= d.mass * d.g
        for i in range(3):
            span = fixed[k, i] - moving[k, i]
            length = math.hypot(*span)
            t = d.k_central * (length - d.l0) if i == 0 else forces[k, i - 1]
            force = t * span / length
            for body, point, sign in ((k, moving[k, i], 1.0), (k - 1, fixed[k, i], -1.0)):
                if body >= 0:
                    arm = point - q[body, :2]
                    out[body, :2] += sign * force
                    out[body, 2] += sign * (arm[0] * force[1] - arm[1] * force[0])
    return out


#: Each module's stable antagonistic equilibrium with the smallest |theta| under FORCES as a
#: single module (its own mass, a level base: the stack at coupling 0), from
#: tdesign.kinetostatics.equilibrium at grid 5 (test_the_seed_solves_the_modules_apart).
Z_START = np.array([[-0.36755495872371435, -1.7083750600407015, 0.019321967264506218],
                    [-0.5447373141214387, -1.7847014899980296, 0.025038088969312686],
                    [-0.32662646025202147, -1.733224395393589, 0.00901788533432924]])
#: MIX's equilibrium under FORCES, followed from Z_START in the coupling (0.1 steps); every
#: body's balance is checked from the cable end points alone (test_balance_of_every_body...).
Z_SOLVED = np.array([[-0.3380008073231951, -1.699857770801383, 0.019325084645639496],
                     [-0.5213572130342269, -1.7742404037107409, 0.025038208313803167],
                     [-0.32021854770486285, -1.7262561072914788, 0.009017835064101809]])


def _z_start() -> np.ndarray:
    return Z_START.copy()


def _solved() -> np.ndarray:
    return Z_SOLVED.copy()


def test_the_seed_solves_the_modules_apart_and_leads_to_the_stack() -> None:
    for k, d in enumerate(MIX.modules):
        e = min((e for e in equilibria(d, *FORCES[k], grid=5) if e.stable and e.antagonistic),
                key=lambda e: abs(e.theta))
        np.testing.assert_allclose(Z_START[k], [e.theta, e.phi, e.central_length], rtol=1e-12, atol=1e-12)
    z, res = Z_START.copy(), np.empty(9)
    assert ks.newton(_params(MIX), z.copy(), FORCES, 0.0, 60, res) <= 1e-10
    for s in np.linspace(0.1, 1.0, 10):
        assert ks.newton(_params(MIX), z, FORCES, float(s), 60, res) <= 1e-10
    np.testing.assert_allclose(z, Z_SOLVED, rtol=0, atol=1e-12)


# ---- composition, potential ----


def test_compose_is_the_stack_frames_and_its_derivative() -> None:
    rng = np.random.default_rng(3)
    theta, phi = rng.uniform(-math.pi, math.pi, (2, 3))
    rho = np.array([0.021, 0.018, 0.011])
    q, dqdz = _compose(MIX, np.stack([theta, phi, rho], axis=-1))
    lengths = Stack(tuple(d.replace(l0=r) for d, r in zip(MIX.modules, rho, strict=True)), name="r")
    ref = stack_pose(lengths, theta, phi)
    np.testing.assert_allclose(q[:, :2], ref.position, rtol=0, atol=1e-15)
    np.testing.assert_allclose(q[:, 2], ref.orientation, rtol=0, atol=1e-15)
    z = np.stack([theta, phi, rho], axis=-1).ravel()
    h = 1e-7
    for c in range(9):
        zp, zm = z.copy(), z.copy()
        zp[c] += h
        zm[c] -= h
        fd = (_compose(MIX, zp.reshape(3, 3))[0] - _compose(MIX, zm.reshape(3, 3))[0]).ravel() / (2 * h)
        np.testing.assert_allclose(dqdz[:, c], fd, rtol=0, atol=1e-8)
    # body k does not move with the coordinates of the modules above it
    for k in range(3):
        assert (dqdz[3 * k:3 * k + 3, 3 * k + 3:] == 0.0).all()


@pytest.mark.parametrize("s", [1.0, 0.0, 0.35])
def test_gradient_is_that_of_the_potential_with_tensions_and_lengths(s: float) -> None:
    rng = np.random.default_rng(4)
    for _ in range(3):
        z = np.stack([rng.uniform(-1, 1, 3), rng.uniform(-2.5, -0.6, 3), [0.0193, 0.0251, 0.0091]], axis=-1)
        q, _ = _compose(MIX, z)
        grad, hess, tension, length = _assemble(MIX, q, FORCES, s, False)
        fd = _fd_gradient(MIX, q, FORCES, s)
        np.testing.assert_allclose(grad, fd, rtol=0, atol=1e-5 * np.abs(grad).max())
        np.testing.assert_allclose(length, _lengths(MIX, q), rtol=1e-14)
        kc = np.array([d.k_central for d in MIX.modules])
        l0 = np.array([d.l0 for d in MIX.modules])
        np.testing.assert_allclose(tension[:, 0], kc * (length[:, 0] - l0), rtol=1e-12)
        np.testing.assert_array_equal(tension[:, 1:], FORCES)
        assert np.array_equal(hess, hess.T)
        # held or not, the gradient, tensions and lengths are the same
        g2, _, t2, l2 = _assemble(MIX, q, FORCES, s, True)
        assert np.array_equal(g2, grad)
        assert np.array_equal(t2, tension)
        assert np.array_equal(l2, length)


@pytest.mark.parametrize("s", [1.0, 0.0, 0.35])
@pytest.mark.parametrize("held", [False, True])
def test_hessian_is_the_derivative_of_the_gradient(s: float, held: bool) -> None:
    rng = np.random.default_rng(5)
    z = np.stack([rng.uniform(-1, 1, 3), rng.uniform(-2.5, -0.6, 3), [0.0193, 0.0251, 0.0091]], axis=-1)
    q, _ = _compose(MIX, z)
    _, hess, _, _ = _assemble(MIX, q, FORCES, s, held)
    fd = _fd_hessian(MIX, q, FORCES, s, held)
    scale = np.sqrt(np.outer(np.abs(np.diag(hess)), np.abs(np.diag(hess))))
    assert (np.abs(fd - hess) <= 1e-6 * scale + 1e-9).all()
    # held adds k_lateral g g^T of the lateral cables, a positive semidefinite term
    if held:
        _, free, _, _ = _assemble(MIX, q, FORCES, s, False)
        w = np.linalg.eigvalsh(hess - free)
        assert w.min() >= -1e-9 * np.abs(w).max()
        assert np.abs(hess - free).max() > 1.0


def test_balance_of_every_body_at_the_stack_equilibrium() -> None:
    z = _solved()
    q, _ = _compose(MIX, z)
    grad, _, _, _ = _assemble(MIX, q, FORCES, 1.0, False)
    assert np.abs(grad).max() <= 1e-10
    assert np.abs(_balance(MIX, q, FORCES)).max() <= 1e-9
    # the gradient is minus the net wrench on every body (a pose off the equilibrium)
    q2 = q + np.array([[1e-4, -2e-4, 3e-3], [0.0, 1e-4, -2e-3], [2e-4, 0.0, 1e-3]])
    grad2, _, _, _ = _assemble(MIX, q2, FORCES, 1.0, False)
    np.testing.assert_allclose(grad2, -_balance(MIX, q2, FORCES).ravel(), rtol=1e-9, atol=1e-9)
    assert np.abs(grad2).max() > 1.0


def test_one_module_stack_is_the_single_module() -> None:
    stack = Stack.of(ODD)
    p = design_params(ODD)
    forces = np.array([[17.0, 6.5]])
    for z in ([0.3, 1.1, 0.021], [-2.5, -0.4, 0.017], [1.9, 2.9, 0.03]):
        q, dqdz = _compose(stack, np.array([z]))
        q1, dq1 = np.empty(3), np.empty((3, 3))
        ke.pose(p, *z, q1, dq1)
        np.testing.assert_array_equal(q[0], q1)
        np.testing.assert_array_equal(dqdz, dq1)
        length, grad, hess, unit = np.empty(3), np.empty((3, 3)), np.empty((3, 3, 3)), np.empty((3, 2))
        ke.cables(p, q1, length, grad, hess, unit)
        t = np.array([ODD.k_central * (length[0] - ODD.l0), *forces[0]])
        g, h, tension, lengths = _assemble(stack, q, forces, 1.0, True)
        np.testing.assert_allclose(g, np.array([0.0, ODD.weight, 0.0]) + t @ grad, rtol=1e-12, atol=1e-12)
        k1 = np.empty((3, 3))
        ke.stiffness(p, grad, hess, t, k1)
        np.testing.assert_allclose(h, k1, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(lengths[0], length, rtol=1e-15)
        np.testing.assert_allclose(tension[0], t, rtol=1e-12)
        # the coupling moves nothing in one module: yhat_1 = y_1
        for s in (0.0, 0.5):
            gs, hs, _, _ = _assemble(stack, q, forces, s, True)
            np.testing.assert_allclose(gs, g, rtol=1e-15, atol=1e-15)
            np.testing.assert_array_equal(hs, h)


# ---- linear algebra ----


def test_solve_is_lapack_with_pivoting_and_flags_singular_or_nan() -> None:
    rng = np.random.default_rng(6)
    mats = [rng.normal(size=(n, n)) for n in (1, 3, 6, 9)]
    perm = np.eye(6)[[3, 0, 5, 1, 4, 2]]  # zero pivots until rows are swapped
    mats += [perm @ np.diag(rng.uniform(1, 2, 6)), perm @ (np.eye(6) + 0.1 * rng.normal(size=(6, 6)))]
    small = np.eye(4)
    small[0, 0] = 1e-13
    small[3, 0] = 1.0
    mats.append(small)
    for a in mats:
        b = rng.normal(size=len(a))
        x = np.full(len(a), np.nan)
        a0, b0 = a.copy(), b.copy()
        assert ks.solve(a, b, x)
        np.testing.assert_allclose(x, np.linalg.solve(a, b), rtol=1e-9, atol=1e-11)
        assert np.array_equal(a, a0)
        assert np.array_equal(b, b0)
    bad = [np.zeros((3, 3)), np.array([[1.0, 2.0], [2.0, 4.0]]), np.diag([1.0, 1.0, 0.0]),
           np.array([[1.0, 0.0], [0.0, np.nan]]), np.array([[np.nan, 1.0], [1.0, 1.0]])]
    for a in bad:
        assert not ks.solve(a, np.ones(len(a)), np.empty(len(a)))


def test_positive_definite_is_cholesky() -> None:
    rng = np.random.default_rng(7)
    for n in (1, 3, 6):
        for shift in (-1.0, -1e-3, 0.0, 1e-3, 1.0):
            basis, _ = np.linalg.qr(rng.normal(size=(n, n)))
            w = np.concatenate([[shift], rng.uniform(0.5, 2.0, n - 1)])
            a = basis @ np.diag(w) @ basis.T
            a = 0.5 * (a + a.T)
            if shift == 0.0:
                assert not ks.positive_definite(np.diag(w))  # an exact zero pivot
                continue
            assert ks.positive_definite(a) == (shift > 0.0)
    assert not ks.positive_definite(np.array([[1.0, 2.0], [2.0, 1.0]]))
    assert ks.positive_definite(np.array([[4.0, 2.0, 0.0], [2.0, 5.0, 1.0], [0.0, 1.0, 3.0]]))
    assert not ks.positive_definite(np.array([[4.0, 2.0, 0.0], [2.0, 1.0, 1.0], [0.0, 1.0, 3.0]]))
    assert not ks.positive_definite(np.array([[1.0, 0.0], [0.0, np.nan]]))
    # the later pivots use the earlier columns of the factor: positive diagonal, not definite
    assert not ks.positive_definite(np.array([[1.0, 0.9, 0.9], [0.9, 1.0, -0.9], [0.9, -0.9, 1.0]]))


def test_tip_stiffness_is_the_inverse_of_the_tip_compliance() -> None:
    rng = np.random.default_rng(8)
    for n in (1, 2, 3):
        m = 3 * n
        basis, _ = np.linalg.qr(rng.normal(size=(m, m)))
        k = basis @ np.diag(rng.uniform(0.5, 50.0, m)) @ basis.T
        k = 0.5 * (k + k.T)
        out = np.full(5, np.nan)
        assert ks.tip_stiffness(k, out)
        c = np.linalg.inv(k)[m - 3:m - 1, m - 3:m - 1]
        k_tip = np.linalg.inv(0.5 * (c + c.T))
        np.testing.assert_allclose(out[2:], [k_tip[0, 0], k_tip[0, 1], k_tip[1, 1]], rtol=1e-10)
        np.testing.assert_allclose(out[:2], np.linalg.eigvalsh(k_tip)[::-1], rtol=1e-10)
    assert not ks.tip_stiffness(np.zeros((6, 6)), np.full(5, np.nan))
    sing = np.eye(6)
    sing[4, 4] = 0.0  # y_N of the tip free: K singular
    assert not ks.tip_stiffness(sing, np.full(5, np.nan))


# ---- Newton ----


def _evaluate(stack: Stack, z: np.ndarray, forces: np.ndarray, s: float) -> tuple[float, np.ndarray, np.ndarray]:
    n = stack.n_modules
    res, jac = np.full(3 * n, np.nan), np.full((3 * n, 3 * n), np.nan)
    norm = ks.evaluate(_params(stack), np.asarray(z, dtype=float), forces, s, res, jac, ks.work_buffers(n))
    return norm, res, jac


@pytest.mark.parametrize("s", [1.0, 0.4])
def test_residual_is_the_gradient_and_jacobian_its_chain_rule(s: float) -> None:
    z = _solved() + np.array([[0.05, -0.1, 1e-4], [-0.2, 0.1, -2e-4], [0.1, 0.05, 1e-4]])
    norm, res, jac = _evaluate(MIX, z, FORCES, s)
    q, dqdz = _compose(MIX, z)
    grad, hess, _, _ = _assemble(MIX, q, FORCES, s, False)
    assert np.array_equal(res, grad)
    assert norm == np.abs(res).max()
    np.testing.assert_allclose(jac, hess @ dqdz, rtol=1e-12, atol=1e-12 * np.abs(jac).max())
    h = 1e-7
    for c in range(9):
        zp, zm = z.ravel().copy(), z.ravel().copy()
        zp[c] += h
        zm[c] -= h
        fd = (_evaluate(MIX, zp.reshape(3, 3), FORCES, s)[1] - _evaluate(MIX, zm.reshape(3, 3), FORCES, s)[1]) / (2 * h)
        np.testing.assert_allclose(jac[:, c], fd, rtol=0, atol=1e-5 * np.abs(jac).max())
    with np.errstate(invalid="ignore"):
        z_nan = z.copy()
        z_nan[2, 0] = np.nan  # the tip's theta: NaN in the last rows only
        norm, res, _ = _evaluate(MIX, z_nan, FORCES, s)
        assert np.isfinite(res[:3]).all()
        assert math.isnan(norm)


def _reference_newton(stack: Stack, z0: np.ndarray, forces: np.ndarray, s: float,
                      max_iter: int) -> tuple[np.ndarray, float, int]:
    """The damped Newton as documented, in numpy (LAPACK's solve): z, final norm, iterations."""
    z = z0.copy()
    caps = np.array([0.25 * max(d.l0, d.h1, d.b1) for d in stack.modules])
    norm, res, jac = _evaluate(stack, z, forces, s)
    history = [norm]
    it = 0
    for it in range(max_iter):
        if not norm > ks.RES_TOL or (it >= 10 and not norm < 0.5 * history[it - 5]):
            break
        step = np.linalg.solve(jac, res).reshape(-1, 3)
        step[~np.isfinite(step)] = 0.0
        ang = np.maximum(np.abs(step[:, 0]), np.abs(step[:, 1]))
        lam = min(1.0, (ks.MAX_ANGLE_STEP / np.maximum(ang, 1e-300)).min(),
                  (caps / np.maximum(np.abs(step[:, 2]), 1e-300)).min())
        for _ in range(ks.BACKTRACKS):
            trial = z - lam * step
            n_t, r_t, j_t = _evaluate(stack, trial, forces, s)
            if n_t < norm:
                z, norm, res, jac = trial, n_t, r_t, j_t
                break
            lam *= 0.5
        else:
            break
        history.append(norm)
    if not (z[:, 2] > 0.0).all():
        norm = math.nan
    return z, norm, it


def _newton(stack: Stack, z0: np.ndarray, forces: np.ndarray, s: float, max_iter: int) -> tuple[np.ndarray, ...]:
    z = np.array(z0, dtype=float)
    res = np.full(3 * stack.n_modules, np.nan)
    norm = ks.newton(_params(stack), z, forces, s, max_iter, res)
    return z, res, norm


@pytest.mark.parametrize("max_iter", [1, 3, 60])
@pytest.mark.parametrize("s", [1.0, 0.5])
def test_newton_takes_the_documented_steps(max_iter: int, s: float) -> None:
    base = _z_start()
    starts = [base, base + np.array([[0.2, -0.3, 0.002], [-0.1, 0.2, -0.003], [0.3, 0.1, 0.001]]),
              base + FAR, _solved()]
    for z0 in starts:
        z, res, norm = _newton(MIX, z0, FORCES, s, max_iter)
        z_ref, n_ref, _ = _reference_newton(MIX, z0, FORCES, s, max_iter)
        np.testing.assert_allclose(z, z_ref, rtol=0, atol=1e-9)
        n_z, res_z, _ = _evaluate(MIX, z, FORCES, s)
        assert np.array_equal(res, res_z)  # the residual at the returned z
        assert norm == n_z
        # the residual agrees down to its rounding floor, k_c eps L ~ 1e-11 (another solve)
        np.testing.assert_allclose(norm, n_ref, rtol=1e-3, atol=1e-10)


def test_newton_caps_the_first_step_and_stops_on_convergence_or_stall() -> None:
    z0 = _z_start() + FAR
    z, _, _ = _newton(MIX, z0, FORCES, 1.0, 1)
    assert np.abs(z[:, :2] - z0[:, :2]).max() <= ks.MAX_ANGLE_STEP * (1 + 1e-12)
    caps = np.array([0.25 * max(d.l0, d.h1, d.b1) for d in MIX.modules])
    assert (np.abs(z[:, 2] - z0[:, 2]) <= caps * (1 + 1e-12)).all()
    assert not np.array_equal(z, z0)
    # converged: at most a few more iterations change nothing further
    z_eq = _solved()
    _, _, n1 = _newton(MIX, z_eq, FORCES, 1.0, 60)
    _, _, iters = _reference_newton(MIX, z_eq, FORCES, 1.0, 60)
    assert n1 <= 1e-9
    assert iters < 60  # stopped by the rule, not by max_iter
    # max_iter = 0: the start as it is
    z2, _, n2 = _newton(MIX, z0, FORCES, 1.0, 0)
    assert np.array_equal(z2, z0)
    assert n2 == _evaluate(MIX, z0, FORCES, 1.0)[0]


def test_newton_gives_nan_when_a_central_length_is_not_positive() -> None:
    # module 2 in the mirrored coordinates (phi + pi, -rho): the same poses, refused
    z = _solved()
    mirror = z.copy()
    mirror[1, 1] += math.pi
    mirror[1, 2] = -mirror[1, 2]
    q, _ = _compose(MIX, z)
    qm, _ = _compose(MIX, mirror)
    np.testing.assert_allclose(qm, q, rtol=0, atol=1e-14)
    zm, res, norm = _newton(MIX, mirror, FORCES, 1.0, 60)
    assert math.isnan(norm)
    assert np.abs(res).max() <= 1e-9
    assert zm[1, 2] < 0.0
    # a singular Jacobian stops Newton at once: every cable of zero stiffness and force, no mass
    z0 = np.array([[0.2, 1.0, 0.01]])
    z1, res1 = z0.copy(), np.full(3, np.nan)
    n1 = ks.newton(_flat(), z1, np.zeros((1, 2)), 1.0, 60, res1)
    assert np.array_equal(z1, z0)
    assert n1 == 0.0
    # with its mass on: a residual (the weight) and a zero Jacobian, no step to take
    z1, res1 = z0.copy(), np.full(3, np.nan)
    weighted = _flat()
    weighted[:, 5] = FIG5.weight
    n1 = ks.newton(weighted, z1, np.zeros((1, 2)), 1.0, 60, res1)
    assert np.array_equal(z1, z0)
    assert n1 == FIG5.weight
    assert np.array_equal(res1, [0.0, FIG5.weight, 0.0])


def _flat() -> np.ndarray:
    """FIG5's parameters with no mass and cables of zero stiffness (no design allows it)."""
    p = _params(Stack.of(FIG5))
    p[:, [5, 8, 9]] = 0.0
    return p


def test_one_module_newton_stalls_and_runs_long_as_the_single_module_newton() -> None:
    # fig1a from starts (on a 16-point grid of [-3.1, 3.1]) whose Newton ends by the stall rule
    # at iteration 10, by it at 15-17, or converges after more than 10 iterations: the stack's
    # Newton of one module takes the single module's steps (tdesign.kernels.equilibrium)
    grid = np.linspace(-3.1, 3.1, 16)
    p = design_params(FIG1A)
    stalled = 0
    for i, j in ((0, 4), (14, 11), (3, 9), (10, 0)):
        z0 = np.array([grid[i], grid[j], FIG1A.l0])
        z1, res1, t1 = z0.copy(), np.empty(3), np.empty(3)
        n1 = ke.newton(p, z1, 20.0, 10.0, False, 60, res1, t1)
        z, _, norm = _newton(Stack.of(FIG1A), z0[None], np.array([[20.0, 10.0]]), 1.0, 60)
        np.testing.assert_allclose(z[0], z1, rtol=0, atol=1e-9)
        np.testing.assert_allclose(norm, n1, rtol=1e-6, atol=1e-10)
        z10, _, _ = _newton(Stack.of(FIG1A), z0[None], np.array([[20.0, 10.0]]), 1.0, 10)
        assert np.abs(z10 - z).max() > 1e-9 or norm > 1e-3  # more than 10 iterations
        stalled += norm > 1e-3
    assert stalled == 3


@pytest.mark.parametrize("largest", ["h1", "l0", "b1"])
def test_newton_caps_a_central_length_step_by_the_largest_of_l0_h1_b1(largest: str) -> None:
    # one module whose central cable starts far too long: the first step shortens it by
    # exactly 0.25 max(l0, h1, b1), whichever of the three is the largest
    sizes = {"h1": dict(h1=0.06, l0=0.01, b1=0.03), "l0": dict(h1=0.02, l0=0.08, b1=0.03),
             "b1": dict(h1=0.02, l0=0.01, b1=0.08)}[largest]
    design = Design(name=largest, b0=0.09, h0=0.04, mass=0.05, t_min=0.0, t_max=100.0, **sizes)
    cap = 0.25 * max(sizes.values())
    for rho in (design.l0 + 3 * cap, design.l0 + 5 * cap):
        z0 = np.array([[0.1, 1.4, rho]])
        z, _, _ = _newton(Stack.of(design), z0, np.array([[20.0, 10.0]]), 1.0, 1)
        assert z[0, 2] - rho == pytest.approx(-cap, rel=1e-13)
        assert np.abs(z[0, :2] - z0[0, :2]).max() < 1e-3


def test_newton_refuses_a_central_length_that_is_not_positive_at_any_iteration_count() -> None:
    for rho, ok in ((0.0, False), (-0.0, False), (-1e-3, False), (5e-324, True)):
        z0 = _solved()
        z0[2, 2] = rho
        _, _, norm = _newton(MIX, z0, FORCES, 1.0, 0)
        assert math.isfinite(norm) == ok


# ---- description ----


def _describe(stack: Stack, z: np.ndarray, forces: np.ndarray) -> tuple[np.ndarray, ...]:
    n, m = stack.n_modules, 3 * stack.n_modules
    q, tension, length = np.full((n, 3), np.nan), np.full((n, 3), np.nan), np.full((n, 3), np.nan)
    kmat, kforce, tip = np.full((m, m), np.nan), np.full((m, m), np.nan), np.full(8, np.nan)
    ks.describe(_params(stack), z, forces, q, tension, length, kmat, kforce, tip)
    return q, tension, length, kmat, kforce, tip


def test_describe_is_poses_stiffness_flags_and_tip() -> None:
    z = _solved()
    q, tension, length, kmat, kforce, tip = _describe(MIX, z, FORCES)
    q0, _ = _compose(MIX, z)
    np.testing.assert_array_equal(q, q0)
    g, k_held, t0, l0 = _assemble(MIX, q0, FORCES, 1.0, True)
    _, k_free, _, _ = _assemble(MIX, q0, FORCES, 1.0, False)
    np.testing.assert_array_equal(kmat, k_held)
    np.testing.assert_array_equal(kforce, k_free)
    np.testing.assert_array_equal(tension, t0)
    np.testing.assert_array_equal(length, l0)
    assert tip[0] == np.abs(g).max()
    assert tip[1] == float(np.linalg.eigvalsh(k_held).min() > 0.0)
    assert tip[2] == float(np.linalg.eigvalsh(k_free).min() > 0.0)
    c = np.linalg.inv(k_held)[6:8, 6:8]
    k_tip = np.linalg.inv(c)
    np.testing.assert_allclose(tip[5:], [k_tip[0, 0], k_tip[0, 1], k_tip[1, 1]], rtol=1e-8)
    np.testing.assert_allclose(tip[3:5], np.linalg.eigvalsh(k_tip)[::-1], rtol=1e-8)
    assert tip[1] != tip[2] or tip[1] == 1.0
    # off the equilibrium the residual is the largest gradient component
    z2 = z + np.array([[0.0, 0.01, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    _, _, _, _, _, tip2 = _describe(MIX, z2, FORCES)
    g2, _, _, _ = _assemble(MIX, _compose(MIX, z2)[0], FORCES, 1.0, False)
    assert tip2[0] == np.abs(g2).max() > 0.1


def test_describe_flags_an_unstable_equilibrium_and_a_singular_stiffness() -> None:
    # the single module's equilibria with a negative stiffness eigenvalue, as one-module stacks
    stack = Stack.of(ODD)
    forces = np.array([[17.0, 6.5]])
    flags = set()
    for e in equilibria(ODD, 17.0, 6.5, grid=5):
        *_, tip = _describe(stack, np.array([[e.theta, e.phi, e.central_length]]), forces)
        assert tip[1] == float(e.stable)
        assert tip[2] == float(e.stable_force_control)
        np.testing.assert_allclose(tip[3:5], [e.kp_max, e.kp_min], rtol=1e-7)
        flags.add((tip[1], tip[2]))
    assert (0.0, 0.0) in flags
    assert (1.0, 1.0) in flags or (1.0, 0.0) in flags
    q, tension, length = np.empty((1, 3)), np.empty((1, 3)), np.empty((1, 3))
    tip = np.full(8, np.nan)
    ks.describe(_flat(), np.array([[0.2, 1.0, 0.01]]), np.zeros((1, 2)), q, tension, length, np.empty((3, 3)),
                np.empty((3, 3)), tip)
    assert tip[:3].tolist() == [0.0, 0.0, 0.0]
    assert np.isnan(tip[3:]).all()


def test_solve_and_describe_describes_only_a_converged_stack() -> None:
    n, m = 3, 9
    p = _params(MIX)

    def run(z0: np.ndarray, s: float, max_iter: int, tol: float) -> tuple[float, np.ndarray, np.ndarray]:
        z = z0.copy()
        q, tension, length = np.full((n, 3), np.nan), np.full((n, 3), np.nan), np.full((n, 3), np.nan)
        kmat, kforce, tip = np.full((m, m), np.nan), np.full((m, m), np.nan), np.full(8, np.nan)
        norm = ks.solve_and_describe(p, z, FORCES, s, max_iter, tol, q, tension, length, kmat, kforce, tip)
        return norm, z, tip

    z0 = _solved() + np.array([[0.01, -0.01, 0.0], [0.0, 0.01, 0.0], [0.01, 0.0, 0.0]])
    norm, z, tip = run(z0, 1.0, 15, 1e-9)
    z_ref, _, _ = _reference_newton(MIX, z0, FORCES, 1.0, 15)
    np.testing.assert_allclose(z, z_ref, rtol=0, atol=1e-12)
    assert norm <= 1e-9
    np.testing.assert_array_equal(tip, _describe(MIX, z, FORCES)[5])
    norm, _, tip = run(z0, 1.0, 1, 1e-9)  # not converged
    assert norm > 1e-9
    assert np.isnan(tip).all()
    final, _, _ = run(z0, 1.0, 15, 1e-9)
    norm, _, tip = run(z0, 1.0, 15, 0.5 * final)  # converged, but above a tighter tol
    assert norm == final
    assert np.isnan(tip).all()
    norm, _, tip = run(z0, 1.0, 15, final)  # the tolerance is an upper bound, reached
    assert not np.isnan(tip).any()
    norm, _, tip = run(_z_start(), 0.5, 60, 1e-9)  # converged at a coupling below one
    assert norm <= 1e-9
    assert np.isnan(tip).all()
    # one module: the single module's equilibrium and its stiffness at P
    e = next(e for e in equilibria(ODD, 17.0, 6.5, grid=5) if e.stable)
    z1 = np.array([[e.theta, e.phi, e.central_length]])
    q, tension, length = np.full((1, 3), np.nan), np.full((1, 3), np.nan), np.full((1, 3), np.nan)
    kmat, kforce, tip = np.full((3, 3), np.nan), np.full((3, 3), np.nan), np.full(8, np.nan)
    norm = ks.solve_and_describe(_params(Stack.of(ODD)), z1, np.array([[17.0, 6.5]]), 1.0, 15, 1e-9, q, tension,
                                 length, kmat, kforce, tip)
    assert norm <= 1e-9
    np.testing.assert_allclose(q[0], [e.x, e.y, e.theta], rtol=0, atol=1e-12)
    np.testing.assert_allclose(kmat, e.stiffness, rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(tip[3:5], [e.kp_max, e.kp_min], rtol=1e-7)
