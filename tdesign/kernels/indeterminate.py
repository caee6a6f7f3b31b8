"""The residuals that vanish at an indeterminate pose, and the Gauss-Newton that finds them.

At a pose ``(theta, phi)`` the columns of ``W`` are ``(u_i, r_i x u_i)`` (unit cable
vectors from the moving to the fixed end, moving ends relative to P) and the Cramer
numerators ``N_i`` are ``det W`` with column ``i`` replaced by ``-w_p = (0, m g, 0)``.
An indeterminate pose is a common zero of ``(N_0, N_1, N_2) / (m g)`` and ``det W`` [m].
``p`` is the vector of :func:`tdesign.kernels.design_params`.
"""

from __future__ import annotations

import math

import numpy as np

from tdesign.kernels._jit import kernel

_FD_STEP = 1e-7  # central-difference step of the Jacobian [rad]
_MAX_STEP = 0.2  # largest Gauss-Newton step [rad]


@kernel(inline=True)
def _column(fx, fy, mx, my, px, py):  # type: ignore[no-untyped-def]
    vx = fx - mx
    vy = fy - my
    length = math.sqrt(vx * vx + vy * vy)
    ux = vx / length
    uy = vy / length
    return ux, uy, (mx - px) * uy - (my - py) * ux


@kernel()
def z_residual(p, theta, phi, out):  # type: ignore[no-untyped-def]
    """``out[:] = (N_0 / (m g), N_1 / (m g), N_2 / (m g), det W)`` at one pose [m]."""
    b0h, b1h, h0, h1, l0 = p[0] / 2.0, p[1] / 2.0, p[2], p[3], p[4]
    ct, st = math.cos(theta), math.sin(theta)
    c1x = l0 * math.cos(phi)
    c1y = h0 + l0 * math.sin(phi)
    px = c1x - h1 * st
    py = c1y + h1 * ct
    a0x, a0y, m0 = _column(0.0, h0, c1x, c1y, px, py)
    a1x, a1y, m1 = _column(-b0h, 0.0, px - b1h * ct, py - b1h * st, px, py)
    a2x, a2y, m2 = _column(b0h, 0.0, px + b1h * ct, py + b1h * st, px, py)
    # cofactors of the columns' pairs: (c_j x c_k) for b = (0, mg, 0) only the y-row matters
    det = a0x * (a1y * m2 - m1 * a2y) - a0y * (a1x * m2 - m1 * a2x) + m0 * (a1x * a2y - a1y * a2x)
    # N_i / (m g): column i replaced by (0, 1, 0)
    out[0] = -(a1x * m2 - m1 * a2x)
    out[1] = a0x * m2 - m0 * a2x
    out[2] = -(a0x * m1 - m0 * a1x)
    out[3] = det


@kernel()
def residual_grid(p, axis, out):  # type: ignore[no-untyped-def]
    """``sum |residual|`` at every pose of the grid ``axis x axis``, into ``out`` (n, n)."""
    r = np.empty(4)
    n = axis.size
    for i in range(n):
        for j in range(n):
            z_residual(p, axis[i], axis[j], r)
            out[i, j] = abs(r[0]) + abs(r[1]) + abs(r[2]) + abs(r[3])


@kernel()
def gauss_newton(p, starts, iterations, z, residual):  # type: ignore[no-untyped-def]
    """Gauss-Newton from each start on the four residuals in the two angles.

    Writes the end points into ``z`` (k, 2) and their residuals into ``residual`` (k, 4).
    The Jacobian is by central differences (step 1e-7 rad); a step is capped at 0.2 rad.
    """
    r = np.empty(4)
    hi = np.empty(4)
    lo = np.empty(4)
    jac = np.empty((4, 2))
    for k in range(starts.shape[0]):
        t, f = starts[k, 0], starts[k, 1]
        for _ in range(iterations):
            z_residual(p, t, f, r)
            for c in range(2):
                dt = _FD_STEP if c == 0 else 0.0
                df = _FD_STEP if c == 1 else 0.0
                z_residual(p, t + dt, f + df, hi)
                z_residual(p, t - dt, f - df, lo)
                for m in range(4):
                    jac[m, c] = (hi[m] - lo[m]) / (2.0 * _FD_STEP)
            a = b = c2 = g0 = g1 = 0.0
            for m in range(4):
                a += jac[m, 0] * jac[m, 0]
                b += jac[m, 0] * jac[m, 1]
                c2 += jac[m, 1] * jac[m, 1]
                g0 += jac[m, 0] * r[m]
                g1 += jac[m, 1] * r[m]
            det = a * c2 - b * b
            if det == 0.0 or not math.isfinite(det):
                break
            d0 = (c2 * g0 - b * g1) / det
            d1 = (a * g1 - b * g0) / det
            if not (math.isfinite(d0) and math.isfinite(d1)):
                break
            big = max(abs(d0), abs(d1))
            if big > _MAX_STEP:
                d0 *= _MAX_STEP / big
                d1 *= _MAX_STEP / big
            t -= d0
            f -= d1
            if big < 1e-15:
                break
        z[k, 0] = t
        z[k, 1] = f
        z_residual(p, t, f, r)
        for m in range(4):
            residual[k, m] = r[m]
