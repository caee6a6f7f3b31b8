"""Elastic kinetostatics of a stack on plain floats: composition, potential, Newton, K_tip.

The formulas are those documented in :mod:`tdesign.stack.elastic` (its wrappers check the
inputs and shape the outputs). ``params`` is ``(N, 10)``, one row of
:func:`tdesign.kernels.design_params` per module (base first); ``forces`` ``(N, 2)`` the
lateral forces (left, right) of every module [N]. World poses ``q`` ``(N, 3)``, body ``k``'s
``(x_k, y_k, Theta_k)``; Newton unknowns ``z`` ``(N, 3)``, each module's
``(theta_k, phi_k, rho_k)`` in its base's frame (``rho_k = |C0 C1|``), the single module's
coordinates (:mod:`tdesign.kernels.equilibrium`).

Module ``k``'s cable ``i`` runs from its moving end ``M = P_k + R(Theta_k) m_i`` on body ``k``
to its fixed end ``F = P_(k-1) + R(Theta_(k-1)) f_i`` on body ``k-1`` (the ground for
``k = 1``). With ``u = (F - M) / L``, ``n = (-u_y, u_x)``, ``r_m = R(Theta_k) m_i``,
``r_f = R(Theta_(k-1)) f_i``, the length's gradient in ``(q_(k-1), q_k)`` is

    g = ((u_x, u_y, r_f x u), -(u_x, u_y, r_m x u)),

and its Hessian ``a a^T / L`` with ``a = ((n_x, n_y, r_f x n), -(n_x, n_y, r_m x n))``, plus
``-(u . r_f)`` on ``(Theta_(k-1), Theta_(k-1))`` and ``+(u . r_m)`` on ``(Theta_k, Theta_k)``
(from ``d^2 F / d Theta_(k-1)^2 = -r_f`` and ``d^2 M / d Theta_k^2 = -r_m``). The moving
half is the single module's ``g`` and ``H``.

The coupling homotopy ``s`` (continuation from the modules apart, ``s = 0``, to the stack,
``s = 1``): body ``k``'s weight acts through ``s y_k + (1 - s) yhat_k``, ``yhat_k`` its height
in body ``k-1``'s frame, ``-sin(Theta_(k-1)) (x_k - x_(k-1)) + cos(Theta_(k-1)) (y_k - y_(k-1))``.
At ``s = 0`` every module is the single module with only its own body's mass on a level
base; the potential stays a potential (symmetric Hessian) for every ``s``.
"""

from __future__ import annotations

import numpy as np

from tdesign.kernels._jit import kernel
from tdesign.kernels.equilibrium import attachments, direction, end_vectors, pose, rotate

RES_TOL = 1e-11  # [N], [N m]
MAX_ANGLE_STEP = 0.3  # [rad]
BACKTRACKS = 8


@kernel()
def compose(params, z, q, dqdz, qloc, dqloc):  # type: ignore[no-untyped-def]
    """World poses ``q`` ``(N, 3)`` and ``dq/dz`` ``(3N, 3N)`` of the relative coordinates ``z``."""
    n = z.shape[0]
    for r in range(3 * n):
        for c in range(3 * n):
            dqdz[r, c] = 0.0
    for k in range(n):
        pose(params[k], z[k, 0], z[k, 1], z[k, 2], qloc, dqloc)
        if k == 0:
            a, px, py = 0.0, 0.0, 0.0
        else:
            a, px, py = q[k - 1, 2], q[k - 1, 0], q[k - 1, 1]
        ca, sa = np.cos(a), np.sin(a)
        q[k, 0] = px + ca * qloc[0] - sa * qloc[1]
        q[k, 1] = py + sa * qloc[0] + ca * qloc[1]
        q[k, 2] = a + z[k, 0]
        for c in range(3):
            dqdz[3 * k, 3 * k + c] = ca * dqloc[0, c] - sa * dqloc[1, c]
            dqdz[3 * k + 1, 3 * k + c] = sa * dqloc[0, c] + ca * dqloc[1, c]
            dqdz[3 * k + 2, 3 * k + c] = dqloc[2, c]
    # a change of z_j moves body j, and every body above it rigidly with it
    for k in range(n):
        for j in range(k):
            vx = q[k, 0] - q[j, 0]
            vy = q[k, 1] - q[j, 1]
            for c in range(3):
                a0 = dqdz[3 * j, 3 * j + c]
                a1 = dqdz[3 * j + 1, 3 * j + c]
                a2 = dqdz[3 * j + 2, 3 * j + c]
                dqdz[3 * k, 3 * j + c] = a0 - vy * a2
                dqdz[3 * k + 1, 3 * j + c] = a1 + vx * a2
                dqdz[3 * k + 2, 3 * j + c] = a2


@kernel()
def assemble(params, q, forces, s, held, grad, hess, tension, length):  # type: ignore[no-untyped-def]
    """Gradient ``(3N,)`` and Hessian ``(3N, 3N)`` of the potential at ``q``, coupling ``s``.

    ``held``: the lateral cables' ``k_lateral g g^T`` terms included (free lengths held, the
    stiffness ``K``); without them the Hessian is that of pure force sources (also the
    Jacobian of the equilibrium equations). Cable tensions and lengths into ``tension`` and
    ``length`` ``(N, 3)`` (central, left, right).
    """
    n = q.shape[0]
    for r in range(3 * n):
        grad[r] = 0.0
        for c in range(3 * n):
            hess[r, c] = 0.0
    idx = np.empty(6, dtype=np.int64)
    gv = np.empty(6)
    av = np.empty(6)
    for k in range(n):
        p = params[k]
        b0h, b1h, h0, h1, l0, w, kc, kl = p[0] / 2.0, p[1] / 2.0, p[2], p[3], p[4], p[5], p[8], p[9]
        mov = 3 * k
        if k == 0:
            ax, ay, ca, sa = 0.0, 0.0, 1.0, 0.0
        else:
            ax, ay = q[k - 1, 0], q[k - 1, 1]
            ca, sa = np.cos(q[k - 1, 2]), np.sin(q[k - 1, 2])
        cb, sb = np.cos(q[k, 2]), np.sin(q[k, 2])
        # weight of body k: s y_k + (1 - s) yhat_k (yhat_1 = y_1)
        grad[mov + 1] += s * w
        if k == 0:
            grad[1] += (1.0 - s) * w
        elif s != 1.0:
            cw = (1.0 - s) * w
            base = 3 * (k - 1)
            dx = q[k, 0] - ax
            dy = q[k, 1] - ay
            grad[mov] += -cw * sa
            grad[mov + 1] += cw * ca
            grad[base] += cw * sa
            grad[base + 1] += -cw * ca
            grad[base + 2] += cw * (-ca * dx - sa * dy)
            ia = base + 2
            hess[ia, ia] += cw * (sa * dx - ca * dy)
            hess[ia, mov] -= cw * ca
            hess[mov, ia] -= cw * ca
            hess[ia, mov + 1] -= cw * sa
            hess[mov + 1, ia] -= cw * sa
            hess[ia, base] += cw * ca
            hess[base, ia] += cw * ca
            hess[ia, base + 1] += cw * sa
            hess[base + 1, ia] += cw * sa
        for i in range(3):
            mx, my, fx, fy = attachments(b0h, b1h, h0, h1, i)
            rfx, rfy = rotate(ca, sa, fx, fy)
            rmx, rmy = rotate(cb, sb, mx, my)
            ell, inv, ux, uy = direction(ax + rfx - (q[k, 0] + rmx), ay + rfy - (q[k, 1] + rmy))
            if i == 0:
                t = kc * (ell - l0)
                kk = kc
            else:
                t = forces[k, i - 1]
                kk = kl if held else 0.0
            tension[k, i] = t
            length[k, i] = ell
            # moving end (body k) in slots 0..2, fixed end (body k-1) in 3..5
            g0, g1, g2, a0, a1, a2 = end_vectors(rmx, rmy, ux, uy)
            gv[0], gv[1], gv[2] = -g0, -g1, -g2
            av[0], av[1], av[2] = -a0, -a1, -a2
            idx[0], idx[1], idx[2] = mov, mov + 1, mov + 2
            m = 3
            if k > 0:
                base = 3 * (k - 1)
                gv[3], gv[4], gv[5], av[3], av[4], av[5] = end_vectors(rfx, rfy, ux, uy)
                idx[3], idx[4], idx[5] = base, base + 1, base + 2
                m = 6
            for r in range(m):
                grad[idx[r]] += t * gv[r]
                for c in range(m):
                    hess[idx[r], idx[c]] += kk * gv[r] * gv[c] + t * av[r] * av[c] * inv
            hess[mov + 2, mov + 2] += t * (ux * rmx + uy * rmy)
            if k > 0:
                hess[3 * k - 1, 3 * k - 1] -= t * (ux * rfx + uy * rfy)
    for r in range(3 * n):
        for c in range(r + 1, 3 * n):
            v = 0.5 * (hess[r, c] + hess[c, r])
            hess[r, c] = v
            hess[c, r] = v


@kernel()
def solve(a, b, x):  # type: ignore[no-untyped-def]
    """``x = a^-1 b`` (``a`` ``(n, n)``, ``b`` ``(n,)``) by Gaussian elimination with partial
    pivoting; False if ``a`` is singular."""
    n = a.shape[0]
    m = a.copy()
    v = b.copy()
    for col in range(n):
        piv = col
        for r in range(col + 1, n):
            if abs(m[r, col]) > abs(m[piv, col]):
                piv = r
        if m[piv, col] == 0.0 or m[piv, col] != m[piv, col]:
            return False
        if piv != col:
            for c in range(n):
                m[col, c], m[piv, c] = m[piv, c], m[col, c]
            v[col], v[piv] = v[piv], v[col]
        for r in range(col + 1, n):
            f = m[r, col] / m[col, col]
            for c in range(col, n):
                m[r, c] -= f * m[col, c]
            v[r] -= f * v[col]
    for r in range(n - 1, -1, -1):
        acc = v[r]
        for c in range(r + 1, n):
            acc -= m[r, c] * x[c]
        x[r] = acc / m[r, r]
    return True


@kernel()
def positive_definite(a):  # type: ignore[no-untyped-def]
    """True when the symmetric ``a`` is positive definite (a Cholesky factorisation exists)."""
    n = a.shape[0]
    low = np.zeros((n, n))
    for j in range(n):
        d = a[j, j]
        for c in range(j):
            d -= low[j, c] * low[j, c]
        if not d > 0.0:
            return False
        low[j, j] = np.sqrt(d)
        for r in range(j + 1, n):
            acc = a[r, j]
            for c in range(j):
                acc -= low[r, c] * low[j, c]
            low[r, j] = acc / low[j, j]
    return True


@kernel()
def evaluate(params, z, forces, s, res, jac, work):  # type: ignore[no-untyped-def]
    """Residual (gradient of U in ``q``) and its Jacobian in ``z``; returns its infinity norm."""
    q, dqdz, qloc, dqloc, hess, tension, length = work
    compose(params, z, q, dqdz, qloc, dqloc)
    assemble(params, q, forces, s, False, res, hess, tension, length)
    n = res.shape[0]
    norm = 0.0
    for r in range(n):
        a = abs(res[r])
        norm = a if (a > norm or a != a) else norm
        for c in range(n):
            acc = 0.0
            for j in range(n):
                acc += hess[r, j] * dqdz[j, c]
            jac[r, c] = acc
    return norm


def _work(n):  # type: ignore[no-untyped-def]
    m = 3 * n
    return (np.empty((n, 3)), np.empty((m, m)), np.empty(3), np.empty((3, 3)), np.empty((m, m)),
            np.empty((n, 3)), np.empty((n, 3)))


work_buffers = kernel()(_work)


@kernel()
def newton(params, z, forces, s, max_iter, res):  # type: ignore[no-untyped-def]
    """Damped Newton from ``z`` ``(N, 3)`` (updated in place); ``res`` ``(3N,)`` at the end.

    Steps capped at :data:`MAX_ANGLE_STEP` in every angle and ``0.25 max(l0, h1, b1)`` in
    every ``rho``; backtracking halves a step up to :data:`BACKTRACKS` times until the
    residual drops, else the start stalls; it stops once converged (:data:`RES_TOL`) or,
    after 10 iterations, when the residual no longer halves in 5. Returns the final
    residual norm (NaN when a central length is not positive).
    """
    n = z.shape[0]
    m = 3 * n
    work = work_buffers(n)
    jac = np.empty((m, m))
    r_t = np.empty(m)
    j_t = np.empty((m, m))
    step = np.empty(m)
    trial = np.empty((n, 3))
    history = np.empty(max_iter + 1)
    norm = evaluate(params, z, forces, s, res, jac, work)
    history[0] = norm
    for it in range(max_iter):
        if not norm > RES_TOL:
            break
        if it >= 10 and not norm < 0.5 * history[it - 5]:
            break
        if not solve(jac, res, step):
            break
        scale = 1.0
        for k in range(n):
            for j in range(3):
                if not np.isfinite(step[3 * k + j]):
                    step[3 * k + j] = 0.0
            ang = max(abs(step[3 * k]), abs(step[3 * k + 1]))
            scale = min(scale, MAX_ANGLE_STEP / max(ang, 1e-300))
            cap = 0.25 * max(params[k, 4], max(params[k, 3], params[k, 1]))
            scale = min(scale, cap / max(abs(step[3 * k + 2]), 1e-300))
        lam = scale
        accepted = False
        for _ in range(BACKTRACKS):
            for k in range(n):
                for j in range(3):
                    trial[k, j] = z[k, j] - lam * step[3 * k + j]
            n_t = evaluate(params, trial, forces, s, r_t, j_t, work)
            if n_t < norm:
                z[:, :] = trial
                res[:] = r_t
                jac[:, :] = j_t
                norm = n_t
                accepted = True
                break
            lam *= 0.5
        if not accepted:
            break
        history[it + 1] = norm
    for k in range(n):
        if not z[k, 2] > 0.0:
            return np.nan
    return norm


@kernel()
def tip_stiffness(kmat, out):  # type: ignore[no-untyped-def]
    """``K_tip = C_tt^-1`` of the tip's ``(x_N, y_N)``, ``C = K^-1``: ``out`` = ``(k_tip_max,
    k_tip_min, a, b, c)`` with ``K_tip = [[a, b], [b, c]]`` [N/m]; False if ``K`` is singular."""
    m = kmat.shape[0]
    e = np.zeros(m)
    cx = np.empty(m)
    cy = np.empty(m)
    e[m - 3] = 1.0
    if not solve(kmat, e, cx):
        return False
    e[m - 3] = 0.0
    e[m - 2] = 1.0
    if not solve(kmat, e, cy):
        return False
    c00, c01, c11 = cx[m - 3], 0.5 * (cx[m - 2] + cy[m - 3]), cy[m - 2]
    det = c00 * c11 - c01 * c01
    a, b, c = c11 / det, -c01 / det, c00 / det
    mean = 0.5 * (a + c)
    half = np.hypot(0.5 * (a - c), b)
    out[0], out[1], out[2], out[3], out[4] = mean + half, mean - half, a, b, c
    return True


@kernel()
def describe(params, z, forces, q, tension, length, kmat, kforce, tip):  # type: ignore[no-untyped-def]
    """Everything at the solution ``z``: world poses, tensions, lengths, ``K`` (free lengths
    held), ``K`` of pure force sources, ``tip`` = ``(residual, stable, stable_force_control,
    k_tip_max, k_tip_min, a, b, c)``."""
    n = z.shape[0]
    m = 3 * n
    dqdz = np.empty((m, m))
    qloc = np.empty(3)
    dqloc = np.empty((3, 3))
    grad = np.empty(m)
    compose(params, z, q, dqdz, qloc, dqloc)
    assemble(params, q, forces, 1.0, False, grad, kforce, tension, length)
    assemble(params, q, forces, 1.0, True, grad, kmat, tension, length)
    norm = 0.0
    for r in range(m):
        norm = max(norm, abs(grad[r]))
    tip[0] = norm
    tip[1] = 1.0 if positive_definite(kmat) else 0.0
    tip[2] = 1.0 if positive_definite(kforce) else 0.0
    out = np.empty(5)
    if tip_stiffness(kmat, out):
        for j in range(5):
            tip[3 + j] = out[j]
    else:
        for j in range(5):
            tip[3 + j] = np.nan


@kernel()
def solve_and_describe(params, z, forces, s, max_iter, tol, q, tension, length, kmat, kforce, tip):  # type: ignore[no-untyped-def]
    """:func:`newton` from ``z`` at coupling ``s``; at ``s = 1`` and convergence to ``tol``
    also :func:`describe`. Returns the final residual norm."""
    res = np.empty(3 * z.shape[0])
    norm = newton(params, z, forces, s, max_iter, res)
    if s == 1.0 and norm <= tol:
        describe(params, z, forces, q, tension, length, kmat, kforce, tip)
    return norm
