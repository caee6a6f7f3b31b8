"""Elastic kinetostatics on plain floats: cable kinematics, stiffness, damped Newton.

The formulas are those documented in :mod:`tdesign.kinetostatics` (its wrappers check the
inputs and shape the outputs). Poses ``q = (x, y, theta)``; Newton unknowns
``z = (theta, phi, rho)`` (elastic, ``rho = |C0 C1|``) or ``(theta, phi, t_central)``
(rigid, ``rho = l0``). ``p`` is :func:`tdesign.kernels.design_params`.
"""

from __future__ import annotations

import numpy as np

from tdesign.kernels._jit import kernel

MAX_ITER = 60
RES_TOL = 1e-11  # [N], [N m]
MAX_ANGLE_STEP = 0.3  # [rad]
BACKTRACKS = 8


@kernel()
def cables(p, q, length, grad, hess, unit):  # type: ignore[no-untyped-def]
    """Lengths ``(3,)``, gradients ``(3, 3)``, Hessians ``(3, 3, 3)`` and unit vectors ``(3, 2)``.

    Cable ``i`` from its moving end ``P + R(theta) m_i`` to its fixed end; see
    :func:`tdesign.kinetostatics.cable_kinematics`.
    """
    _cables(p, q, np.cos(q[2]), np.sin(q[2]), length, grad, hess, unit)


@kernel(inline=True)
def attachments(b0h, b1h, h0, h1, i):  # type: ignore[no-untyped-def]
    """Ends of cable ``i`` (0 central, 1 left, 2 right): ``(mx, my)`` on the moving body in its
    own frame, ``(fx, fy)`` on the fixed one in its frame [m]."""
    if i == 0:
        return 0.0, -h1, 0.0, h0
    if i == 1:
        return -b1h, 0.0, -b0h, 0.0
    return b1h, 0.0, b0h, 0.0


@kernel(inline=True)
def rotate(c, s, x, y):  # type: ignore[no-untyped-def]
    """``(x, y)`` turned by the angle of cosine ``c`` and sine ``s``."""
    return c * x - s * y, s * x + c * y


@kernel(inline=True)
def direction(dx, dy):  # type: ignore[no-untyped-def]
    """Length, its inverse and the unit vector of ``(dx, dy)``."""
    ell = np.hypot(dx, dy)
    inv = 1.0 / ell
    return ell, inv, dx * inv, dy * inv


@kernel(inline=True)
def end_vectors(rx, ry, ux, uy):  # type: ignore[no-untyped-def]
    """``(g, a)`` of the end at offset ``r`` of a body of a cable along ``u`` (from that end):
    the length grows by ``-g . dq`` when the body moves by ``dq = (dx, dy, dtheta)``, and
    ``a a^T / length`` is the body's part of the length's Hessian, ``a`` along ``n = (-u_y, u_x)``."""
    nx, ny = -uy, ux
    return ux, uy, rx * uy - ry * ux, nx, ny, rx * ny - ry * nx


@kernel(inline=True)
def _cables(p, q, ct, st, length, grad, hess, unit):  # type: ignore[no-untyped-def]
    """:func:`cables` given ``cos`` and ``sin`` of ``theta = q[2]``."""
    b0h, b1h, h0, h1 = p[0] / 2.0, p[1] / 2.0, p[2], p[3]
    for i in range(3):
        bx, by, fx, fy = attachments(b0h, b1h, h0, h1, i)
        rx, ry = rotate(ct, st, bx, by)
        ell, inv, ux, uy = direction(fx - (q[0] + rx), fy - (q[1] + ry))
        length[i] = ell
        unit[i, 0] = ux
        unit[i, 1] = uy
        g0, g1, g2, a0, a1, a2 = end_vectors(rx, ry, ux, uy)
        grad[i, 0] = -g0
        grad[i, 1] = -g1
        grad[i, 2] = -g2
        hess[i, 0, 0] = a0 * a0 * inv
        hess[i, 0, 1] = a0 * a1 * inv
        hess[i, 0, 2] = a0 * a2 * inv
        hess[i, 1, 0] = a1 * a0 * inv
        hess[i, 1, 1] = a1 * a1 * inv
        hess[i, 1, 2] = a1 * a2 * inv
        hess[i, 2, 0] = a2 * a0 * inv
        hess[i, 2, 1] = a2 * a1 * inv
        hess[i, 2, 2] = a2 * a2 * inv + (ux * rx + uy * ry)


@kernel()
def stiffness(p, grad, hess, t, out):  # type: ignore[no-untyped-def]
    """``K = sum_i (k_i g_i g_i^T + t_i H_i)``, symmetrised, into ``out`` ``(3, 3)``."""
    k = (p[8], p[9], p[9])
    for r in range(3):
        for c in range(3):
            out[r, c] = 0.0
    for i in range(3):
        for r in range(3):
            for c in range(3):
                out[r, c] += k[i] * grad[i, r] * grad[i, c] + t[i] * hess[i, r, c]
    for r in range(3):
        for c in range(r + 1, 3):
            s = 0.5 * (out[r, c] + out[c, r])
            out[r, c] = s
            out[c, r] = s


@kernel(inline=True)
def pose(p, theta, phi, rho, q, dq):  # type: ignore[no-untyped-def]
    """``q`` and ``dq/dz`` for ``z = (theta, phi, rho)``; returns ``cos`` and ``sin`` of theta."""
    h0, h1 = p[2], p[3]
    ct, st, cp, sp = np.cos(theta), np.sin(theta), np.cos(phi), np.sin(phi)
    q[0] = rho * cp - h1 * st
    q[1] = h0 + rho * sp + h1 * ct
    q[2] = theta
    dq[0, 0], dq[0, 1], dq[0, 2] = -h1 * ct, -rho * sp, cp
    dq[1, 0], dq[1, 1], dq[1, 2] = -h1 * st, rho * cp, sp
    dq[2, 0], dq[2, 1], dq[2, 2] = 1.0, 0.0, 0.0
    return ct, st


@kernel(inline=True)
def evaluate(p, z, t_left, t_right, rigid, res, jac, t, work):  # type: ignore[no-untyped-def]
    """Residual (gradient of U), its Jacobian in ``z`` and the tensions at ``z``.

    Returns the infinity norm of the residual.
    """
    l0, mg, kc = p[4], p[5], p[8]
    q, dq, length, grad, hess, unit, jq = work
    rho = l0 if rigid else z[2]
    t[0] = z[2] if rigid else kc * (z[2] - l0)
    t[1] = t_left
    t[2] = t_right
    ct, st = pose(p, z[0], z[1], rho, q, dq)
    _cables(p, q, ct, st, length, grad, hess, unit)
    norm = 0.0
    for j in range(3):
        r = mg if j == 1 else 0.0
        r += t[0] * grad[0, j] + t[1] * grad[1, j] + t[2] * grad[2, j]
        res[j] = r
        a = abs(r)
        norm = a if (a > norm or a != a) else norm
    for j in range(3):
        for k in range(3):
            jq[j, k] = t[0] * hess[0, j, k] + t[1] * hess[1, j, k] + t[2] * hess[2, j, k]
            if not rigid:
                # t_central depends on rho only: d(t_c g_c)/dq = k_c g_c g_c^T + t_c H_c
                jq[j, k] += kc * grad[0, j] * grad[0, k]
    ncol = 2 if rigid else 3
    for j in range(3):
        for c in range(ncol):
            jac[j, c] = jq[j, 0] * dq[0, c] + jq[j, 1] * dq[1, c] + jq[j, 2] * dq[2, c]
        if rigid:
            jac[j, 2] = grad[0, j]
    return norm


@kernel()
def solve3(a, b, x):  # type: ignore[no-untyped-def]
    """``x = a^-1 b`` by Gaussian elimination with partial pivoting; False if singular."""
    return solve3_into(a, b, x, np.empty((3, 3)), np.empty(3))


@kernel(inline=True)
def solve3_into(a, b, x, m, v):  # type: ignore[no-untyped-def]
    """:func:`solve3` with its working copies of ``a`` and ``b`` in ``m`` and ``v``."""
    m[:, :] = a
    v[:] = b
    for col in range(3):
        piv = col
        for r in range(col + 1, 3):
            if abs(m[r, col]) > abs(m[piv, col]):
                piv = r
        if m[piv, col] == 0.0:
            return False
        if piv != col:
            for c in range(3):
                m[col, c], m[piv, c] = m[piv, c], m[col, c]
            v[col], v[piv] = v[piv], v[col]
        for r in range(col + 1, 3):
            f = m[r, col] / m[col, col]
            for c in range(col, 3):
                m[r, c] -= f * m[col, c]
            v[r] -= f * v[col]
    for r in range(2, -1, -1):
        s = v[r]
        for c in range(r + 1, 3):
            s -= m[r, c] * x[c]
        x[r] = s / m[r, r]
    return True


def _work():  # type: ignore[no-untyped-def]
    return (np.empty(3), np.empty((3, 3)), np.empty(3), np.empty((3, 3)),
            np.empty((3, 3, 3)), np.empty((3, 2)), np.empty((3, 3)))


work_buffers = kernel()(_work)


def _scratch(max_iter):  # type: ignore[no-untyped-def]
    return (np.empty((3, 3)), np.empty(3), np.empty((3, 3)), np.empty(3), np.empty(3),
            np.empty(3), np.empty(max_iter + 1), np.empty((3, 3)), np.empty(3))


scratch_buffers = kernel()(_scratch)


@kernel()
def newton(p, z, t_left, t_right, rigid, max_iter, res, t):  # type: ignore[no-untyped-def]
    """:func:`newton_into` with its own buffers."""
    return newton_into(p, z, t_left, t_right, rigid, max_iter, res, t, work_buffers(),
                       scratch_buffers(max_iter))


@kernel(inline=True)
def newton_into(p, z, t_left, t_right, rigid, max_iter, res, t, work, scratch):  # type: ignore[no-untyped-def]
    """Damped Newton from ``z`` (updated in place); ``res``, ``t`` at the final ``z``.

    Steps capped at :data:`MAX_ANGLE_STEP` in the angles and ``0.25 max(l0, h1, b1)`` in
    ``rho``; backtracking halves a step up to :data:`BACKTRACKS` times until the residual
    drops, else the start stalls. A start also stops once it converged
    (:data:`RES_TOL`) or, after 10 iterations, when its residual no longer halves in 5.
    Returns the final residual norm.
    """
    jac, r_t, j_t, t_t, step, trial, history, m, v = scratch
    max_len_step = 0.25 * max(p[4], max(p[3], p[1]))
    norm = evaluate(p, z, t_left, t_right, rigid, res, jac, t, work)
    history[0] = norm
    for it in range(max_iter):
        if not norm > RES_TOL:
            break
        if it >= 10 and not norm < 0.5 * history[it - 5]:
            break
        if not solve3_into(jac, res, step, m, v):
            lstsq3(jac, res, step)
        for j in range(3):
            step[j] = -step[j] if np.isfinite(step[j]) else 0.0
        ang = max(abs(step[0]), abs(step[1]))
        scale = min(1.0, MAX_ANGLE_STEP / max(ang, 1e-300))
        if not rigid:
            scale = min(scale, max_len_step / max(abs(step[2]), 1e-300))
        for j in range(3):
            step[j] *= scale
        lam = 1.0
        accepted = False
        for _ in range(BACKTRACKS):
            for j in range(3):
                trial[j] = z[j] + lam * step[j]
            n_t = evaluate(p, trial, t_left, t_right, rigid, r_t, j_t, t_t, work)
            if n_t < norm:
                z[:] = trial
                res[:] = r_t
                jac[:, :] = j_t
                t[:] = t_t
                norm = n_t
                accepted = True
                break
            lam *= 0.5
        if not accepted:
            break
        history[it + 1] = norm
    return norm


def _newton_batch(p, z, t_left, t_right, rigid, max_iter, res, t, norm):  # type: ignore[no-untyped-def]
    """:func:`newton` on every row of ``z`` ``(n, 3)`` (in place), forces per row."""
    work = work_buffers()
    scratch = scratch_buffers(max_iter)
    for k in range(z.shape[0]):
        norm[k] = newton_into(p, z[k], t_left[k], t_right[k], rigid, max_iter, res[k], t[k], work, scratch)


newton_batch = kernel()(_newton_batch)


@kernel()
def rigid_tension_guess(p, theta, phi, t_left, t_right):  # type: ignore[no-untyped-def]
    """Least-squares central tension at the pose ``(theta, phi)`` on ``rho = l0``."""
    q = np.empty(3)
    dq = np.empty((3, 3))
    length, grad, hess, unit = np.empty(3), np.empty((3, 3)), np.empty((3, 3, 3)), np.empty((3, 2))
    pose(p, theta, phi, p[4], q, dq)
    cables(p, q, length, grad, hess, unit)
    num = 0.0
    den = 0.0
    for j in range(3):
        rest = (p[5] if j == 1 else 0.0) + t_left * grad[1, j] + t_right * grad[2, j]
        num += grad[0, j] * rest
        den += grad[0, j] * grad[0, j]
    return -num / den


@kernel(inline=True)
def _rotate_columns(a, pp, qq, c, s):  # type: ignore[no-untyped-def]
    """Columns ``pp, qq`` of ``a`` times the Jacobi rotation ``[[c, s], [-s, c]]``."""
    for k in range(3):
        akp = a[k, pp]
        akq = a[k, qq]
        a[k, pp] = c * akp - s * akq
        a[k, qq] = s * akp + c * akq


@kernel()
def eigh3(a, w, v):  # type: ignore[no-untyped-def]
    """Eigenvalues ``w`` (ascending) and eigenvectors (columns of ``v``) of a symmetric 3x3.

    Cyclic Jacobi rotations until the off-diagonal part vanishes to rounding: accurate to
    a few ulps of ``|a|``, and no LAPACK (keeps scipy out of a one-shot command).
    """
    m = a.copy()
    for r in range(3):
        for c in range(3):
            v[r, c] = 1.0 if r == c else 0.0
    for _ in range(50):
        off = m[0, 1] * m[0, 1] + m[0, 2] * m[0, 2] + m[1, 2] * m[1, 2]
        scale = m[0, 0] * m[0, 0] + m[1, 1] * m[1, 1] + m[2, 2] * m[2, 2] + 2.0 * off
        if off <= 1e-36 * scale:
            break
        for pp in range(2):
            for qq in range(pp + 1, 3):
                apq = m[pp, qq]
                if apq == 0.0:
                    continue
                theta = (m[qq, qq] - m[pp, pp]) / (2.0 * apq)
                t = (1.0 if theta >= 0.0 else -1.0) / (abs(theta) + np.sqrt(theta * theta + 1.0))
                c = 1.0 / np.sqrt(t * t + 1.0)
                s = t * c
                _rotate_columns(m, pp, qq, c, s)
                _rotate_columns(m.T, pp, qq, c, s)  # the rows
                _rotate_columns(v, pp, qq, c, s)
    for k in range(3):
        w[k] = m[k, k]
    # sort ascending (insertion sort on three entries), columns of v along
    for i in range(1, 3):
        j = i
        while j > 0 and w[j - 1] > w[j]:
            w[j - 1], w[j] = w[j], w[j - 1]
            for r in range(3):
                v[r, j - 1], v[r, j] = v[r, j], v[r, j - 1]
            j -= 1


@kernel()
def lstsq3(a, b, x):  # type: ignore[no-untyped-def]
    """Minimum-norm least-squares ``x`` of ``a x = b`` (the pseudo-inverse, for singular ``a``)."""
    ata = np.empty((3, 3))
    atb = np.empty(3)
    for r in range(3):
        atb[r] = a[0, r] * b[0] + a[1, r] * b[1] + a[2, r] * b[2]
        for c in range(3):
            ata[r, c] = a[0, r] * a[0, c] + a[1, r] * a[1, c] + a[2, r] * a[2, c]
    w = np.empty(3)
    v = np.empty((3, 3))
    eigh3(ata, w, v)
    cut = 1e-12 * max(abs(w[2]), 1e-300)  # rounding of a^T a is ~1e-16 |a|^2
    for r in range(3):
        x[r] = 0.0
    for k in range(3):
        if w[k] > cut:
            coef = (v[0, k] * atb[0] + v[1, k] * atb[1] + v[2, k] * atb[2]) / w[k]
            for r in range(3):
                x[r] += coef * v[r, k]


_PERMS = np.array([(0, 1, 2), (0, 2, 1), (1, 0, 2), (1, 2, 0), (2, 0, 1), (2, 1, 0)])


@kernel()
def modes(kmat, unit_central, values, vectors, kind):  # type: ignore[no-untyped-def]
    """Eigenvalues (descending), eigenvectors (largest component positive), direction kinds.

    ``kind[j]``: 0 along the central cable, 1 perpendicular, 2 rotational, the assignment
    of modes to directions maximising the squared eigenvector components.
    """
    w = np.empty(3)
    v = np.empty((3, 3))
    eigh3(kmat, w, v)
    ux, uy = unit_central[0], unit_central[1]
    score = np.empty((3, 3))
    for j in range(3):
        src = 2 - j
        values[j] = w[src]
        big = 0
        for r in range(1, 3):
            if abs(v[r, src]) > abs(v[big, src]):
                big = r
        sign = -1.0 if v[big, src] < 0.0 else 1.0
        for r in range(3):
            vectors[r, j] = v[r, src] * sign
        a = vectors[0, j] * ux + vectors[1, j] * uy
        b = -vectors[0, j] * uy + vectors[1, j] * ux
        score[j, 0] = a * a
        score[j, 1] = b * b
        score[j, 2] = vectors[2, j] ** 2
    best = 0
    best_total = -1.0
    for k in range(6):
        total = score[0, _PERMS[k, 0]] + score[1, _PERMS[k, 1]] + score[2, _PERMS[k, 2]]
        if total > best_total:
            best_total = total
            best = k
    for j in range(3):
        kind[j] = _PERMS[best, j]


@kernel()
def finish(p, z, t, rigid, q, kmat, values, vectors, kind, unit_central):  # type: ignore[no-untyped-def]
    """Pose, stiffness matrix and modes at the solutions ``z`` ``(n, 3)`` with tensions ``t``."""
    dq = np.empty((3, 3))
    length, grad, hess, unit = np.empty(3), np.empty((3, 3)), np.empty((3, 3, 3)), np.empty((3, 2))
    for k in range(z.shape[0]):
        rho = p[4] if rigid else z[k, 2]
        pose(p, z[k, 0], z[k, 1], rho, q[k], dq)
        cables(p, q[k], length, grad, hess, unit)
        stiffness(p, grad, hess, t[k], kmat[k])
        unit_central[k, 0] = unit[0, 0]
        unit_central[k, 1] = unit[0, 1]
        modes(kmat[k], unit[0], values[k], vectors[k], kind[k])


@kernel()
def cables_batch(p, q, length, grad, hess, unit):  # type: ignore[no-untyped-def]
    """:func:`cables` for every row of ``q`` ``(n, 3)``."""
    for k in range(q.shape[0]):
        cables(p, q[k], length[k], grad[k], hess[k], unit[k])


@kernel()
def stiffness_batch(p, q, t, out):  # type: ignore[no-untyped-def]
    """:func:`stiffness` at every row of ``q`` ``(n, 3)`` with tensions ``t`` ``(n, 3)``."""
    length, grad, hess, unit = np.empty(3), np.empty((3, 3)), np.empty((3, 3, 3)), np.empty((3, 2))
    for k in range(q.shape[0]):
        cables(p, q[k], length, grad, hess, unit)
        stiffness(p, grad, hess, t[k], out[k])


@kernel()
def modes_batch(p, q, t, kmat, values, vectors, kind):  # type: ignore[no-untyped-def]
    """Stiffness matrix and :func:`modes` at every row of ``q`` with tensions ``t``."""
    length, grad, hess, unit = np.empty(3), np.empty((3, 3)), np.empty((3, 3, 3)), np.empty((3, 2))
    for k in range(q.shape[0]):
        cables(p, q[k], length, grad, hess, unit)
        stiffness(p, grad, hess, t[k], kmat[k])
        modes(kmat[k], unit[0], values[k], vectors[k], kind[k])


@kernel()
def rigid_tension_guesses(p, angles, t_left, t_right):  # type: ignore[no-untyped-def]
    """:func:`rigid_tension_guess` at every row ``(theta, phi)`` of ``angles``."""
    out = np.empty(angles.shape[0])
    for k in range(angles.shape[0]):
        out[k] = rigid_tension_guess(p, angles[k, 0], angles[k, 1], t_left, t_right)
    return out


@kernel()
def distinct(theta, phi, tol):  # type: ignore[no-untyped-def]
    """Indices of the first of every group of poses within ``tol`` in both angles (on the torus)."""
    keep = np.empty(theta.size, dtype=np.int64)
    count = 0
    two_pi = 2.0 * np.pi
    for i in range(theta.size):
        new = True
        for k in range(count):
            j = keep[k]
            dt = theta[i] - theta[j]
            dp = phi[i] - phi[j]
            if (abs(dt - two_pi * np.round(dt / two_pi)) < tol
                    and abs(dp - two_pi * np.round(dp / two_pi)) < tol):
                new = False
                break
        if new:
            keep[count] = i
            count += 1
    return keep[:count]


@kernel(inline=True)
def point_stiffness(k, ux, uy):  # type: ignore[no-untyped-def]
    """``(kp_max, kp_min, k_perp, k_theta, a, b, c)``: the stiffness felt at P, rotation free.

    ``K_P = K_tt - K_t theta K_theta t / K_theta theta`` [N/m], its eigenvalues, ``1 / (n^T
    K_P^-1 n)`` with ``n = (-u_y, u_x)`` perpendicular to the central cable, and the moment
    stiffness with P free ``K_theta theta - K_theta t K_tt^-1 K_t theta`` [N m/rad];
    ``K_P = [[a, b], [b, c]]``. ``inf`` or NaN where a block is singular.
    """
    tr0, tr1, rr = k[0, 2], k[1, 2], k[2, 2]
    a = k[0, 0] - tr0 * tr0 / rr
    b = k[0, 1] - tr0 * tr1 / rr
    c = k[1, 1] - tr1 * tr1 / rr
    mean = 0.5 * (a + c)
    half = np.hypot(0.5 * (a - c), b)
    n0, n1 = -uy, ux
    n_c_n = (c * n0 * n0 - 2.0 * b * n0 * n1 + a * n1 * n1) / (a * c - b * b)
    det_tt = k[0, 0] * k[1, 1] - k[0, 1] * k[0, 1]
    quad = (k[1, 1] * tr0 * tr0 - 2.0 * k[0, 1] * tr0 * tr1 + k[0, 0] * tr1 * tr1) / det_tt
    return mean + half, mean - half, 1.0 / n_c_n, rr - quad, a, b, c


@kernel()
def point_stiffness_batch(k, unit, out):  # type: ignore[no-untyped-def]
    """:func:`point_stiffness` of every ``k[i]`` ``(3, 3)`` with ``unit[i]``, into ``out[i, :7]``."""
    for i in range(k.shape[0]):
        values = point_stiffness(k[i], unit[i, 0], unit[i, 1])
        for c in range(7):
            out[i, c] = values[c]


#: Columns of the rows written by :func:`describe`.
FIELDS = (
    "x", "y", "theta", "phi", "t_central", "t_left", "t_right", "central_length",
    "antagonistic", "stable", "residual",
    "k00", "k01", "k02", "k10", "k11", "k12", "k20", "k21", "k22",
    "k1", "k2", "k3", "v00", "v01", "v02", "v10", "v11", "v12", "v20", "v21", "v22",
    "kind1", "kind2", "kind3", "length_left", "length_right", "stable_force_control",
    "kp_max", "kp_min", "k_perp", "k_theta",
)
N_FIELDS = len(FIELDS)


@kernel(inline=True)
def _describe_one(p, z, t, res, rigid, out, buf):  # type: ignore[no-untyped-def]
    q, dq, length, grad, hess, unit, kmat, kforce, values, vectors, kind, w = buf
    rho = p[4] if rigid else z[2]
    ct, st = pose(p, z[0], z[1], rho, q, dq)
    _cables(p, q, ct, st, length, grad, hess, unit)
    stiffness(p, grad, hess, t, kmat)
    modes(kmat, unit[0], values, vectors, kind)
    # pure force sources: the lateral spring terms dropped
    for r in range(3):
        for c in range(3):
            kforce[r, c] = p[8] * grad[0, r] * grad[0, c] + (
                t[0] * hess[0, r, c] + t[1] * hess[1, r, c] + t[2] * hess[2, r, c])
    for r in range(3):
        for c in range(r + 1, 3):
            s = 0.5 * (kforce[r, c] + kforce[c, r])
            kforce[r, c] = s
            kforce[c, r] = s
    eigh3(kforce, w, dq)  # dq reused as scratch for the eigenvectors
    half = p[1] / 2.0
    out[0], out[1], out[2], out[3] = q[0], q[1], z[0], z[1]
    out[4], out[5], out[6], out[7] = t[0], t[1], t[2], rho
    out[8] = 1.0 if (q[1] - half * st > 0.0 and q[1] + half * st > 0.0) else 0.0
    out[9] = 1.0 if values[2] > 0.0 else 0.0
    out[10] = max(abs(res[0]), max(abs(res[1]), abs(res[2])))
    for r in range(3):
        for c in range(3):
            out[11 + 3 * r + c] = kmat[r, c]
            out[23 + 3 * r + c] = vectors[r, c]
        out[20 + r] = values[r]
        out[32 + r] = kind[r]
    out[35], out[36] = length[1], length[2]
    out[37] = 1.0 if w[0] > 0.0 else 0.0
    out[38], out[39], out[40], out[41], _, _, _ = point_stiffness(kmat, unit[0, 0], unit[0, 1])


def _describe_buffers():  # type: ignore[no-untyped-def]
    return (np.empty(3), np.empty((3, 3)), np.empty(3), np.empty((3, 3)), np.empty((3, 3, 3)),
            np.empty((3, 2)), np.empty((3, 3)), np.empty((3, 3)), np.empty(3), np.empty((3, 3)),
            np.empty(3, dtype=np.int64), np.empty(3))


describe_buffers = kernel()(_describe_buffers)


@kernel()
def describe(p, z, t, res, rigid, out):  # type: ignore[no-untyped-def]
    """Everything about the solutions ``z`` ``(n, 3)``: one row of :data:`FIELDS` each."""
    buf = describe_buffers()
    for k in range(z.shape[0]):
        _describe_one(p, z[k], t[k], res[k], rigid, out[k], buf)


@kernel()
def refine(p, z0, t_left, t_right, rigid, max_iter, tol, max_jump, out):  # type: ignore[no-untyped-def]
    """Newton from ``z0`` (a nearby equilibrium), described into ``out``; False if it fails.

    It fails when the residual stays above ``tol``, the central length is not positive
    (elastic) or an angle moved by more than ``max_jump`` (Newton left the branch).
    """
    z = z0.copy()
    res = np.empty(3)
    t = np.empty(3)
    norm = newton(p, z, t_left, t_right, rigid, max_iter, res, t)
    if not norm <= tol or (not rigid and z[2] <= 0.0):
        return False
    two_pi = 2.0 * np.pi
    for j in range(2):
        d = z[j] - z0[j]
        if abs(d - two_pi * np.round(d / two_pi)) > max_jump:
            return False
    _describe_one(p, z, t, res, rigid, out, describe_buffers())
    return True
