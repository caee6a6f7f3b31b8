"""The numpy implementations that the compiled kernels replaced, kept as references.

Used by the tests (the kernels must give the same feasible sets and solutions) and by
``pipelines/bench.py`` (speed-ups measured side by side in one run). Not part of the package.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from tdesign.continuation import Branch
from tdesign.design import Design
from tdesign.geometry import FloatArray, fixed_points, inverse_trig, wrap_angle
from tdesign.kernels.equilibrium import MAX_ITER as _MAX_ITER
from tdesign.kernels.equilibrium import RES_TOL as _RES_TOL
from tdesign.kinetostatics import (
    _DEFAULT_GRID,
    MODE_KINDS,
    Equilibrium,
    PointStiffness,
    StiffnessModes,
    _angle_starts,
    _check_forces,
    _sort_key,
    _weight_gradient,
    body_points,
)
from tdesign.lp import feasibility
from tdesign.regions import (
    NARROW,
    NARROW_RADIUS,
    NONE,
    Q_STAR,
    SUSPENDED,
    IndeterminatePose,
    Regions,
    _is_q_star,
    cut_radius,
    torus_distance,
)
from tdesign.workspace import Component, GridClassification, _condition_scale, grid_axis

_CHUNK_ELEMENTS = 1 << 15


def _buffers(shape: tuple[int, ...]) -> tuple[FloatArray, npt.NDArray[np.bool_]]:
    size = int(np.prod(shape))
    have = _buffers.__dict__.get("floats")
    if have is None or have.shape[1] < size:
        _buffers.__dict__["floats"] = np.empty((9, size))
        _buffers.__dict__["bools"] = np.empty(size, dtype=bool)
    floats = _buffers.__dict__["floats"][:, :size].reshape(9, *shape)
    return floats, _buffers.__dict__["bools"][:size].reshape(shape)


def _grid_kernel_into(
    design: Design,
    ct: FloatArray,
    st: FloatArray,
    cp: FloatArray,
    sp: FloatArray,
    ok: npt.NDArray[np.bool_],
    well: npt.NDArray[np.bool_],
) -> None:
    """Closed-form feasibility from ``cos/sin`` of theta and phi, written into ``ok`` and ``well``.

    Cramer's rule on unnormalised cable vectors ``v_i = fixed_i - moving_i``: with
    ``s_i = t_i / L_i`` the balance is ``[v_i; r_i x v_i] s = (0, m g, 0)``, solved with the
    2x2 minors of the force-x and moment rows; ``t_i = L_i s_i`` (``L_0 = l0``). ``well``
    marks poses whose ``W`` is well conditioned (:data:`CONDITION_THRESHOLD`).

    ``ct, st`` and ``cp, sp`` broadcast to the shape of ``ok``: ``(m, 1)`` theta rows and
    ``(1, n)`` phi columns on a grid, so phi-only and theta-only terms are computed once per
    row or column; every per-pose operation writes into per-thread scratch buffers.
    """
    b0h, b1h = design.b0 / 2.0, design.b1 / 2.0
    h0, h1, l0, mg = design.h0, design.h1, design.l0, design.weight
    lo, hi = design.t_min, design.t_max
    v0x, v0y = -l0 * cp, -l0 * sp
    vy_phi = -h0 - l0 * sp
    bc, bs = b1h * ct, b1h * st
    buf, flag = _buffers(ok.shape)
    v1x, v1y, v2x, v2y, m1, m2, m0, w1, w2 = buf
    np.add(-b0h - l0 * cp, h1 * st + bc, out=v1x)
    np.add(b0h - l0 * cp, h1 * st - bc, out=v2x)
    np.add(vy_phi, bs - h1 * ct, out=v1y)
    np.subtract(vy_phi, bs + h1 * ct, out=v2y)
    np.multiply(bs, v1x, out=m1)
    np.multiply(bc, v1y, out=w1)
    np.subtract(m1, w1, out=m1)
    np.multiply(bc, v2y, out=m2)
    np.multiply(bs, v2x, out=w1)
    np.subtract(m2, w1, out=m2)
    np.multiply((-h1 * l0) * ct, cp, out=m0)
    np.multiply((-h1 * l0) * st, sp, out=w1)
    np.add(m0, w1, out=m0)
    # minor0 -> w1, minor1 -> m2, minor2 -> m1 (order matters: each input used before reuse)
    np.multiply(v1x, m2, out=w1)
    np.multiply(v2x, m1, out=w2)
    np.subtract(w1, w2, out=w1)
    np.multiply(v0x, m2, out=m2)
    np.multiply(v2x, m0, out=w2)
    np.subtract(m2, w2, out=m2)
    np.multiply(v0x, m1, out=m1)
    np.multiply(v1x, m0, out=w2)
    np.subtract(m1, w2, out=m1)
    # det -> m0
    np.multiply(v1y, m2, out=m0)
    np.multiply(v0y, w1, out=w2)
    np.subtract(m0, w2, out=m0)
    np.multiply(v2y, m1, out=w2)
    np.subtract(m0, w2, out=m0)
    # cable lengths -> v1x, v2x
    for vx, vy in ((v1x, v1y), (v2x, v2y)):
        np.multiply(vx, vx, out=vx)
        np.multiply(vy, vy, out=vy)
        np.add(vx, vy, out=vx)
        np.sqrt(vx, out=vx)
    np.multiply(v1x, v2x, out=w2)
    np.multiply(w2, _condition_scale(design) * l0, out=w2)
    np.abs(m0, out=v1y)
    np.greater(v1y, w2, out=well)
    with np.errstate(divide="ignore", invalid="ignore"):
        np.divide(mg, m0, out=m0)
        np.multiply(w1, m0, out=w1)
        np.multiply(w1, -l0, out=w1)  # t0
        np.multiply(m2, m0, out=m2)
        np.multiply(m2, v1x, out=m2)  # t1
        np.multiply(m1, m0, out=m1)
        np.multiply(m1, v2x, out=m1)
        np.negative(m1, out=m1)  # t2
    np.greater_equal(w1, lo, out=ok)
    for t, bound, cmp in ((w1, hi, np.less_equal), (m2, lo, np.greater_equal),
                          (m2, hi, np.less_equal), (m1, lo, np.greater_equal),
                          (m1, hi, np.less_equal)):
        cmp(t, bound, out=flag)
        np.logical_and(ok, flag, out=ok)



def classify_grid_numpy(design: Design, n: int, method: str = "auto") -> npt.NDArray[np.bool_]:
    """The old ``classify_grid(...).feasible``: numpy kernel in chunks, mirror, LP."""
    axis = grid_axis(n)
    ct, st = np.cos(axis)[:, None], np.sin(axis)[:, None]
    cp, sp = np.cos(axis)[None, :], np.sin(axis)[None, :]
    feasible = np.empty((n, n), dtype=bool)
    lp_needed = np.zeros((n, n), dtype=bool)
    mirror = n % 2 == 0
    first_row = n // 2 if mirror else 0
    rows_per_chunk = max(1, _CHUNK_ELEMENTS // n)
    for i in range(first_row, n, rows_per_chunk):
        rows = slice(i, min(n, i + rows_per_chunk))
        _grid_kernel_into(design, ct[rows], st[rows], cp, sp, feasible[rows], lp_needed[rows])
        if method == "auto":
            np.logical_not(lp_needed[rows], out=lp_needed[rows])
        else:
            lp_needed[rows] = False
    if mirror:
        half = n // 2
        cols = (half - 1 - np.arange(n)) % n
        for arr in (feasible, lp_needed):
            arr[:half] = arr[half:][::-1][:, cols]
    idx = np.nonzero(lp_needed)
    if idx[0].size:
        feasible[idx] = feasibility(design, axis[idx[0]], axis[idx[1]]).feasible
    return feasible


def classify_trig_numpy(
    design: Design, ct: FloatArray, st: FloatArray, cp: FloatArray, sp: FloatArray, method: str
) -> npt.NDArray[np.bool_]:
    """The old ``_classify_chunks`` on flat cosines and sines (one chunk after another)."""
    size = ct.size
    feasible = np.zeros(size, dtype=bool)
    lp_needed = np.zeros(size, dtype=bool)
    finite = np.isfinite(ct) & np.isfinite(cp)
    for i in range(0, size, _CHUNK_ELEMENTS):
        part = slice(i, min(size, i + _CHUNK_ELEMENTS))
        well = np.empty((1, part.stop - part.start), dtype=bool)
        _grid_kernel_into(design, ct[None, part], st[None, part], cp[None, part], sp[None, part],
                          feasible[None, part], well)
        if method == "auto":
            lp_needed[part] = ~well[0] & finite[part]
    feasible &= finite
    idx = np.nonzero(lp_needed)[0]
    if idx.size:
        feasible[idx] = feasibility(design, np.arctan2(st[idx], ct[idx]), np.arctan2(sp[idx], cp[idx])).feasible
    return feasible


def cartesian_numpy(design: Design, n: int, method: str = "auto", region_grid: Any = None) -> dict[str, Any]:
    """The old ``cartesian_workspace`` on its default window: ``feasible``, ``narrow``, ``reachable``."""
    from tdesign.regions import NARROW
    from tdesign.workspace import design_regions

    radius = design.l0 + design.h1
    (x0, x1), (y0, y1) = (-radius, radius), (design.h0 - radius, design.h0 + radius)
    x = np.asarray(x0 + (np.arange(n) + 0.5) * ((x1 - x0) / n), dtype=float)
    y = np.asarray(y0 + (np.arange(n) + 0.5) * ((y1 - y0) / n), dtype=float)
    half = n // 2
    ct, st, cp, sp, valid = inverse_trig(design, x[half:, None], y[None, :])
    inside = np.flatnonzero(valid)
    flat = [a.reshape(-1)[inside] for a in (ct, st, cp, sp)]
    ok_inside = classify_trig_numpy(design, *flat, method)
    ok_flat = np.zeros(valid.size, dtype=bool)
    ok_flat[inside] = ok_inside
    ok = ok_flat.reshape(valid.shape)
    reg = design_regions(design)[1] if region_grid is None else region_grid
    narrow_flat = np.zeros(valid.size, dtype=bool)
    ct_f, st_f, cp_f, sp_f = (a[ok_inside] for a in flat)
    narrow_flat[inside[ok_inside]] = reg.region_of(np.arctan2(st_f, ct_f), np.arctan2(sp_f, cp_f), True) == NARROW
    narrow_branch = narrow_flat.reshape(valid.shape)

    def mirrored(right: Any) -> npt.NDArray[np.bool_]:
        full = np.empty((n, n), dtype=bool)
        full[half:] = right
        full[:half] = full[::-1][:half]
        return full

    return {"feasible": mirrored(ok.any(axis=-1)), "narrow": mirrored(narrow_branch.any(axis=-1)),
            "reachable": mirrored(valid.any(axis=-1))}


# ---- the numpy kinetostatics (old tdesign.kinetostatics) ----

def _cross(a0: FloatArray, a1: FloatArray, b0: FloatArray, b1: FloatArray) -> FloatArray:
    return np.asarray(a0 * b1 - a1 * b0)


def cable_kinematics_numpy(
    design: Design, q: npt.ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Cable lengths and their analytic gradient and Hessian in ``q = (x, y, theta)``.

    Parameters
    ----------
    design : Design
    q : array_like, shape (..., 3)
        Pose of P: ``x``, ``y`` [m] and ``theta`` [rad].

    Returns
    -------
    length : ndarray, shape (..., 3)
        ``L_i`` [m], cables (central, left, right).
    grad : ndarray, shape (..., 3, 3)
        ``grad[..., i, :] = dL_i/dq`` [1, 1, m].
    hess : ndarray, shape (..., 3, 3, 3)
        ``hess[..., i, :, :] = d^2 L_i / dq^2`` [1/m, 1/m, 1; ...; 1, 1, m].
    unit : ndarray, shape (..., 3, 2)
        Unit vectors from the moving to the fixed end of each cable [1].
    """
    qa = np.asarray(q, dtype=float)
    th = qa[..., 2:3]
    ct, st = np.cos(th), np.sin(th)
    body = body_points(design)
    rx = ct * body[:, 0] - st * body[:, 1]  # (..., 3)
    ry = st * body[:, 0] + ct * body[:, 1]
    fixed = fixed_points(design)
    dx = fixed[:, 0] - (qa[..., 0:1] + rx)
    dy = fixed[:, 1] - (qa[..., 1:2] + ry)
    length = np.hypot(dx, dy)
    ux, uy = dx / length, dy / length
    nx, ny = -uy, ux
    r_cross_u = _cross(rx, ry, ux, uy)
    r_cross_n = _cross(rx, ry, nx, ny)
    u_dot_r = ux * rx + uy * ry
    grad = -np.stack([ux, uy, r_cross_u], axis=-1)
    a = np.stack([nx, ny, r_cross_n], axis=-1)
    hess = a[..., :, None] * a[..., None, :] / length[..., None, None]
    hess[..., 2, 2] += u_dot_r
    unit = np.stack([ux, uy], axis=-1)
    return length, grad, hess, unit



def _stiffness(
    design: Design, grad: FloatArray, hess: FloatArray, t: FloatArray, lateral_springs: bool = True
) -> FloatArray:
    """``sum_i (k_i g_i g_i^T + t_i H_i)``; ``lateral_springs=False`` drops the lateral ``k_i``
    terms (pure force sources: the lateral free lengths are not held)."""
    k_lat = design.k_lateral if lateral_springs else 0.0
    k = np.array([design.k_central, k_lat, k_lat])
    kk = np.einsum("i,...ij,...ik->...jk", k, grad, grad)
    kt = np.einsum("...i,...ijk->...jk", t, hess)
    out = kk + kt
    return np.asarray(0.5 * (out + np.swapaxes(out, -1, -2)))



_PERMS = np.array(
    [(0, 1, 2), (0, 2, 1), (1, 0, 2), (1, 2, 0), (2, 0, 1), (2, 1, 0)], dtype=int
)


def _modes(stiffness: FloatArray, unit_central: FloatArray) -> StiffnessModes:
    w, v = np.linalg.eigh(stiffness)
    w = w[..., ::-1]
    v = v[..., :, ::-1]
    big = np.argmax(np.abs(v), axis=-2)
    sign = np.sign(np.take_along_axis(v, big[..., None, :], axis=-2))
    v = v * np.where(sign == 0, 1.0, sign)
    ux, uy = unit_central[..., 0:1], unit_central[..., 1:2]
    along = (v[..., 0, :] * ux + v[..., 1, :] * uy) ** 2
    perp = (-v[..., 0, :] * uy + v[..., 1, :] * ux) ** 2
    rot = v[..., 2, :] ** 2
    score = np.stack([along, perp, rot], axis=-1)  # (..., mode, kind)
    modes_idx = np.arange(3)
    totals = score[..., modes_idx, _PERMS].sum(axis=-1)  # (..., 6)
    best = np.argmax(totals, axis=-1)
    kind = _PERMS[best]
    return StiffnessModes(values=np.asarray(w), vectors=np.asarray(v), kind=kind)



def stiffness_at_p_numpy(stiffness: npt.ArrayLike, unit_central: npt.ArrayLike) -> PointStiffness:
    """Stiffness felt at P from ``K`` in ``(x, y, theta)`` (unit-independent design figures).

    Parameters
    ----------
    stiffness : array_like, shape (..., 3, 3)
        ``K`` [N/m, N, N m].
    unit_central : array_like, shape (..., 2)
        Unit vector along the central cable [1].

    Returns
    -------
    PointStiffness
        NaN where ``K`` is singular.
    """
    k = np.asarray(stiffness, dtype=float)
    u = np.asarray(unit_central, dtype=float)
    k_tt = k[..., :2, :2]
    k_tr = k[..., :2, 2]
    k_rr = k[..., 2, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        kp = k_tt - k_tr[..., :, None] * k_tr[..., None, :] / k_rr[..., None, None]
        a, b, c = kp[..., 0, 0], kp[..., 0, 1], kp[..., 1, 1]
        mean, half = 0.5 * (a + c), np.hypot(0.5 * (a - c), b)
        det_kp = a * c - b * b
        n = np.stack([-u[..., 1], u[..., 0]], axis=-1)
        # n^T K_P^-1 n with K_P^-1 = adj(K_P) / det(K_P)
        n_c_n = (c * n[..., 0] ** 2 - 2.0 * b * n[..., 0] * n[..., 1] + a * n[..., 1] ** 2) / det_kp
        k_perp = 1.0 / n_c_n
        # 1 / C_theta theta = K_theta theta - K_theta t K_tt^-1 K_t theta
        det_tt = k_tt[..., 0, 0] * k_tt[..., 1, 1] - k_tt[..., 0, 1] ** 2
        quad = (
            k_tt[..., 1, 1] * k_tr[..., 0] ** 2
            - 2.0 * k_tt[..., 0, 1] * k_tr[..., 0] * k_tr[..., 1]
            + k_tt[..., 0, 0] * k_tr[..., 1] ** 2
        ) / det_tt
        k_theta = k_rr - quad
    return PointStiffness(
        cartesian=np.asarray(kp),
        kp_max=np.asarray(mean + half),
        kp_min=np.asarray(mean - half),
        k_perp=np.asarray(k_perp),
        k_theta=np.asarray(k_theta),
    )



def _pose_from_angles(design: Design, z: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``q`` and ``dq/dz`` for ``z = (theta, phi, rho)``, ``rho = |C0 C1|``."""
    th, ph, rho = z[..., 0], z[..., 1], z[..., 2]
    ct, st, cp, sp = np.cos(th), np.sin(th), np.cos(ph), np.sin(ph)
    h1 = design.h1
    q = np.stack([rho * cp - h1 * st, design.h0 + rho * sp + h1 * ct, th], axis=-1)
    zero, one = np.zeros_like(th), np.ones_like(th)
    dq = np.stack(
        [
            np.stack([-h1 * ct, -rho * sp, cp], axis=-1),
            np.stack([-h1 * st, rho * cp, sp], axis=-1),
            np.stack([one, zero, zero], axis=-1),
        ],
        axis=-2,
    )
    return q, dq


def _newton(
    design: Design,
    z0: FloatArray,
    t_left: FloatArray,
    t_right: FloatArray,
    rigid: bool,
    max_iter: int = _MAX_ITER,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Damped Newton on a batch of starts.

    Elastic: unknowns ``z = (theta, phi, rho)``; rigid: ``z = (theta, phi, t_central)``
    with ``rho = l0``. Coordinates in which the stiff central spring is a plain
    quadratic (``rho``) make the iteration robust for any ``k_central``.

    Returns ``z``, the residual (gradient of U) ``(n, 3)`` and the tensions ``(n, 3)``.
    """
    z = z0.copy()
    weight = _weight_gradient(design)
    kc, l0 = design.k_central, design.l0
    max_angle_step = 0.3
    max_len_step = 0.25 * max(design.l0, design.h1, design.b1)

    def evaluate(
        zz: FloatArray, tl: FloatArray, tr: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        if rigid:
            zq = np.stack([zz[:, 0], zz[:, 1], np.full(len(zz), l0)], axis=-1)
            tc = zz[:, 2]
        else:
            zq = zz
            tc = kc * (zz[:, 2] - l0)
        q, dq = _pose_from_angles(design, zq)
        _, grad, hess, _ = cable_kinematics_numpy(design, q)
        t = np.stack([tc, tl, tr], axis=-1)
        res = weight + np.einsum("ni,nij->nj", t, grad)
        jq = np.einsum("ni,nijk->njk", t, hess)
        if rigid:
            jac = np.empty((len(zz), 3, 3))
            jac[:, :, :2] = np.einsum("njk,nkl->njl", jq, dq[:, :, :2])
            jac[:, :, 2] = grad[:, 0, :]
        else:
            # t_central depends on rho only: d(t_c g_c)/dq = k_c g_c g_c^T + t_c H_c
            jq = jq + kc * grad[:, 0, :, None] * grad[:, 0, None, :]
            jac = np.einsum("njk,nkl->njl", jq, dq)
        return res, jac, t, q

    res, jac, t, _ = evaluate(z, t_left, t_right)
    norm = np.abs(res).max(axis=-1)
    active = np.ones(len(z), dtype=bool)
    history = [norm.copy()]
    for it in range(max_iter):
        active &= norm > _RES_TOL
        if it >= 10:
            # drop starts that stopped converging (Newton near a root gains far more)
            active &= norm < 0.5 * history[-6]
        if not active.any():
            break
        idx = np.nonzero(active)[0]
        with np.errstate(all="ignore"):
            try:
                step = -np.linalg.solve(jac[idx], res[idx][..., None])[..., 0]
            except np.linalg.LinAlgError:
                step = -np.einsum("nij,nj->ni", np.linalg.pinv(jac[idx]), res[idx])
        step = np.where(np.isfinite(step), step, 0.0)
        ang = np.abs(step[:, :2]).max(axis=-1)
        scale = np.minimum(1.0, max_angle_step / np.maximum(ang, 1e-300))
        if not rigid:
            scale = np.minimum(scale, max_len_step / np.maximum(np.abs(step[:, 2]), 1e-300))
        step *= scale[:, None]
        # backtracking: accept the first of step, step/2, ... that lowers the residual
        accepted = np.zeros(len(idx), dtype=bool)
        best_z = z[idx].copy()
        lam = 1.0
        for _ in range(8):
            trial = z[idx] + lam * step
            r_t, j_t, t_t, _ = evaluate(trial, t_left[idx], t_right[idx])
            n_t = np.abs(r_t).max(axis=-1)
            take = ~accepted & (n_t < norm[idx])
            if take.any():
                sel = idx[take]
                best_z[take] = trial[take]
                res[sel], jac[sel], t[sel], norm[sel] = r_t[take], j_t[take], t_t[take], n_t[take]
                accepted |= take
            if accepted.all():
                break
            lam *= 0.5
        z[idx] = best_z
        stalled = idx[~accepted]
        active[stalled] = False
        history.append(norm.copy())
    return z, res, t



def _rigid_tc_guess(
    design: Design, angles: FloatArray, t_left: float, t_right: float
) -> FloatArray:
    """Least-squares central tension at poses on ``rho = l0``."""
    z = np.concatenate([angles, np.full((len(angles), 1), design.l0)], axis=-1)
    q, _ = _pose_from_angles(design, z)
    _, grad, _, _ = cable_kinematics_numpy(design, q)
    rest = _weight_gradient(design) + t_left * grad[:, 1, :] + t_right * grad[:, 2, :]
    gc = grad[:, 0, :]
    return np.asarray(-np.einsum("ni,ni->n", gc, rest) / np.einsum("ni,ni->n", gc, gc))


def _finish(
    design: Design, z: FloatArray, res: FloatArray, t: FloatArray, rigid: bool
) -> list[Equilibrium]:
    rho = np.full(len(z), design.l0) if rigid else z[:, 2]
    zq = np.stack([z[:, 0], z[:, 1], rho], axis=-1)
    q, _ = _pose_from_angles(design, zq)
    length, grad, hess, unit = cable_kinematics_numpy(design, q)
    kmat = _stiffness(design, grad, hess, t)
    k_force = _stiffness(design, grad, hess, t, lateral_springs=False)
    modes = _modes(kmat, unit[:, 0, :])
    at_p = stiffness_at_p_numpy(kmat, unit[:, 0, :])
    stable_force = np.linalg.eigvalsh(k_force)[:, 0] > 0.0
    half = design.b1 / 2.0
    y_a = q[:, 1] - half * np.sin(q[:, 2])
    y_b = q[:, 1] + half * np.sin(q[:, 2])
    antagonistic = (y_a > 0.0) & (y_b > 0.0)
    theta = wrap_angle(z[:, 0])
    phi = wrap_angle(z[:, 1])
    out = []
    for i in range(len(z)):
        out.append(
            Equilibrium(
                x=float(q[i, 0]),
                y=float(q[i, 1]),
                theta=float(theta[i]),
                phi=float(phi[i]),
                t_central=float(t[i, 0]),
                t_left=float(t[i, 1]),
                t_right=float(t[i, 2]),
                central_length=float(rho[i]),
                lateral_lengths=(float(length[i, 1]), float(length[i, 2])),
                antagonistic=bool(antagonistic[i]),
                stable=bool(modes.values[i, 2] > 0.0),
                stable_force_control=bool(stable_force[i]),
                residual=float(np.abs(res[i]).max()),
                stiffness=kmat[i],
                k=modes.values[i],
                vectors=modes.vectors[i],
                kind=tuple(MODE_KINDS[j] for j in modes.kind[i]),  # type: ignore[arg-type]
                kp_max=float(at_p.kp_max[i]),
                kp_min=float(at_p.kp_min[i]),
                k_perp=float(at_p.k_perp[i]),
                k_theta=float(at_p.k_theta[i]),
                rigid=rigid,
            )
        )
    return out


def _dedupe(eqs: list[Equilibrium], tol: float = 1e-7) -> list[Equilibrium]:
    kept: list[Equilibrium] = []
    for e in eqs:
        if any(
            abs(math.remainder(e.theta - k.theta, 2 * math.pi)) < tol
            and abs(math.remainder(e.phi - k.phi, 2 * math.pi)) < tol
            for k in kept
        ):
            continue
        kept.append(e)
    return kept



def equilibria_numpy(
    design: Design,
    t_left: float,
    t_right: float,
    *,
    rigid: bool = False,
    grid: int = _DEFAULT_GRID,
    tol: float = 1e-9,
) -> tuple[Equilibrium, ...]:
    """Every equilibrium found under the lateral forces ``(t_left, t_right)``.

    Multi-start Newton: the rigid model (unknowns ``theta, phi, t_central``) is solved
    from a ``grid x grid`` set of starts over the torus of angles; for the elastic model
    its solutions and the same grid (on ``|C0 C1| = l0``) start a Newton in
    ``(theta, phi, |C0 C1|)``. Converged solutions are de-duplicated.

    Parameters
    ----------
    design : Design
    t_left, t_right : float
        Forces of the left and right cables [N] (force sources).
    rigid : bool
        Keep ``|C0 C1| = l0`` (paper §4) instead of the elastic central cable.
    grid : int
        Starts per angle.
    tol : float
        Largest accepted residual (infinity norm of the net wrench) [N, N m].

    Returns
    -------
    tuple of Equilibrium
        Antagonistic stable ones first, then by ``theta`` and ``phi``; empty if none.
    """
    tl, tr = _check_forces(t_left, t_right)
    angles = _angle_starts(grid)
    n = len(angles)
    tc0 = _rigid_tc_guess(design, angles, tl, tr)
    z0 = np.concatenate([angles, tc0[:, None]], axis=-1)
    z, res, t = _newton(design, z0, np.full(n, tl), np.full(n, tr), rigid=True)
    ok = np.abs(res).max(axis=-1) <= tol
    if not rigid:
        rigid_z = z[ok]
        stretch = rigid_z[:, 2] / design.k_central
        starts = np.stack([rigid_z[:, 0], rigid_z[:, 1], design.l0 + stretch], axis=-1)
        if len(starts) == 0 or np.abs(stretch).max() > 0.05 * design.l0:
            # a soft central cable: its equilibria may be far from the rigid ones
            grid_starts = np.concatenate([angles, np.full((n, 1), design.l0)], axis=-1)
            starts = np.concatenate([starts, grid_starts])
        m = len(starts)
        z, res, t = _newton(design, starts, np.full(m, tl), np.full(m, tr), rigid=False)
        ok = (np.abs(res).max(axis=-1) <= tol) & (z[:, 2] > 0.0)
    found = _finish(design, z[ok], res[ok], t[ok], rigid)
    return tuple(sorted(_dedupe(found), key=_sort_key))


def refine_equilibrium_numpy(
    design: Design,
    t_left: float,
    t_right: float,
    start: Equilibrium,
    *,
    rigid: bool = False,
    tol: float = 1e-9,
) -> Equilibrium | None:
    """Newton from a nearby equilibrium (continuation in the forces); None if it fails.

    Parameters
    ----------
    t_left, t_right : float
        New lateral forces [N].
    start : Equilibrium
        Equilibrium at nearby forces; its ``theta``, ``phi`` and central length (or
        tension, when ``rigid``) start the iteration.
    """
    tl, tr = _check_forces(t_left, t_right)
    third = start.t_central if rigid else start.central_length
    z0 = np.array([[start.theta, start.phi, third]])
    # from a nearby equilibrium Newton converges in a few steps; failing fast keeps
    # continuation cheap near folds
    z, res, t = _newton(design, z0, np.array([tl]), np.array([tr]), rigid=rigid, max_iter=15)
    if not (np.abs(res[0]).max() <= tol) or (not rigid and z[0, 2] <= 0.0):
        return None
    # stay on the same branch: a jump in the angles means Newton left it
    jump = max(
        abs(math.remainder(z[0, 0] - start.theta, 2 * math.pi)),
        abs(math.remainder(z[0, 1] - start.phi, 2 * math.pi)),
    )
    if jump > 0.5:
        return None
    return _finish(design, z, res, t, rigid)[0]


# ---- the label-image components (old tdesign.workspace.components) ----

def _circular_range(occupied: npt.NDArray[np.bool_], axis: FloatArray) -> tuple[float, float]:
    """Shortest arc of cell edges covering the occupied cells of a periodic axis."""
    n = occupied.size
    step = 2.0 * np.pi / n
    if occupied.all():
        return (-np.pi, np.pi)
    # The arc is the complement of the longest circular run of empty cells.
    start = int(np.argmax(occupied))  # rotate so that the sequence starts occupied
    rolled = np.roll(occupied, -start)
    occ = np.flatnonzero(rolled)
    gaps = np.diff(np.append(occ, occ[0] + n)) - 1  # empty cells after each occupied one
    k = int(np.argmax(gaps))
    first = (start + occ[(k + 1) % occ.size]) % n
    lo = float(axis[first] - step / 2.0)
    return (lo, lo + float((n - gaps[k]) * step))


def components_numpy(grid: GridClassification, reg: Regions) -> list[Component]:
    """Components of the static workspace after the cut at the indeterminate poses.

    Sorted by decreasing area; ties by their first cell, so the order is reproducible.
    Cells inside the cut discs belong to no component (they still count in the regions).
    """
    count = reg.n_components
    if count == 0:
        return []
    flat = reg.components.ravel()
    cells = np.bincount(flat, minlength=count + 1)[1:]
    antag = np.bincount(flat, weights=grid.antagonistic.ravel(), minlength=count + 1)[1:]
    order = sorted(range(count), key=lambda k: (-cells[k], k))
    narrow = set(reg.narrow_components)
    out = []
    for k in order:
        member = reg.components == k + 1
        out.append(
            Component(
                area_rad2=float(cells[k] * grid.cell_area),
                cells=int(cells[k]),
                region="narrow" if k + 1 in narrow else "suspended",
                antagonistic_share=float(antag[k] / cells[k]),
                theta_range=_circular_range(member.any(axis=1), grid.theta),
                phi_range=_circular_range(member.any(axis=0), grid.phi),
            )
        )
    return out


def label_torus_numpy(mask: npt.NDArray[np.bool_]) -> tuple[npt.NDArray[np.int32], int]:
    """Connected components (4-neighbour) of a mask on the torus, joined across both seams.

    Returns
    -------
    labels : ndarray of int32, shape of ``mask``
        ``0`` outside the mask, ``1..count`` for the components, numbered by their first
        cell in row-major order (reproducible).
    count : int
    """
    from scipy import ndimage
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    labels, count = ndimage.label(mask)
    if count == 0:
        return labels.astype(np.int32), 0
    pairs = []
    for a, b in ((labels[0, :], labels[-1, :]), (labels[:, 0], labels[:, -1])):
        both = (a > 0) & (b > 0)
        pairs.append(np.stack([a[both], b[both]], axis=1))
    edges = np.concatenate(pairs, axis=0) - 1
    graph = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(count, count))
    n_comp, merged = connected_components(graph, directed=False)
    # renumber by first appearance so the labels do not depend on scipy's order
    first = np.full(n_comp, labels.size, dtype=np.int64)
    flat = labels.ravel()
    occupied = np.flatnonzero(flat)
    np.minimum.at(first, merged[flat[occupied] - 1], occupied)
    rank = np.empty(n_comp, dtype=np.int32)
    rank[np.argsort(first, kind="stable")] = np.arange(1, n_comp + 1, dtype=np.int32)
    out = np.zeros(labels.shape, dtype=np.int32)
    out.ravel()[occupied] = rank[merged[flat[occupied] - 1]]
    return out, int(n_comp)


def regions_numpy(
    feasible: npt.NDArray[np.bool_],
    axis: FloatArray,
    poses: tuple[IndeterminatePose, ...],
) -> Regions:
    """Cut a feasibility grid at the indeterminate poses and label its regions.

    Parameters
    ----------
    feasible : ndarray of bool, shape (n, n)
        Feasible cells, indexed ``[i_theta, j_phi]``.
    axis : ndarray, shape (n,)
        Cell centres on both axes [rad].
    poses : tuple of IndeterminatePose
        From :func:`indeterminate_poses`.

    Returns
    -------
    Regions
    """
    n = axis.size
    eps = cut_radius(n)
    cut = np.zeros((n, n), dtype=bool)
    q_disc = np.zeros((n, n), dtype=bool)
    step = 2.0 * np.pi / n
    span = math.ceil(eps / step) + 1
    local = np.arange(-span, span + 1)
    for z in poses:
        i0 = int(np.floor((wrap_angle(z.theta) + np.pi) / step))
        j0 = int(np.floor((wrap_angle(z.phi) + np.pi) / step))
        ii = (i0 + local) % n
        jj = (j0 + local) % n
        d = torus_distance(axis[ii][:, None], axis[jj][None, :], z.theta, z.phi)
        disc = d <= eps
        cut[np.ix_(ii, jj)] |= disc
        if _is_q_star(z):
            q_disc[np.ix_(ii, jj)] |= disc
    comps, count = label_torus_numpy(feasible & ~cut)
    near_q = torus_distance(axis[:, None], axis[None, :], *Q_STAR) <= NARROW_RADIUS
    narrow_ids = tuple(int(k) for k in np.unique(comps[near_q & (comps > 0)]))
    labels = np.where(feasible, SUSPENDED, NONE).astype(np.int8)
    labels[np.isin(comps, narrow_ids) & (comps > 0)] = NARROW
    labels[feasible & q_disc] = NARROW
    return Regions(
        theta=axis,
        phi=axis.copy(),
        labels=labels,
        components=comps,
        n_components=count,
        narrow_components=narrow_ids,
        poses=poses,
        eps=eps,
    )


# ---- the continuation in Python, one Newton call per step (old tdesign.modulation._Branch) ----


def _row_of(e: Equilibrium) -> FloatArray:
    """The fields of a row of :data:`tdesign.kernels.equilibrium.FIELDS` the modulation reads."""
    from tdesign.kernels.equilibrium import FIELDS

    row = np.full(len(FIELDS), np.nan)
    row[:8] = (e.x, e.y, e.theta, e.phi, e.t_central, e.t_left, e.t_right, e.central_length)
    row[9] = 1.0 if e.stable else 0.0
    row[20:23] = e.k
    row[32:35] = [MODE_KINDS.index(k) for k in e.kind]
    row[35:37] = e.lateral_lengths
    row[40] = e.k_perp
    return row


class PythonBranch(Branch[Equilibrium]):
    """The modulation's continuation as it was in Python: :func:`refine` per step, the
    same subdivision, bisection and Brent root finding (the oracle of the compiled one).

    ``refine`` is :func:`tdesign.kinetostatics.refine_equilibrium` or its numpy twin.
    """

    newton: Any = None

    def __init__(self, design: Design, ratio: float) -> None:
        from tdesign.kinetostatics import refine_equilibrium

        self.design, self.ratio = design, ratio
        self._refine = refine_equilibrium if self.newton is None else self.newton

    def refine(self, e: Equilibrium, level: float) -> Equilibrium | None:
        return self._refine(self.design, level, level / self.ratio, e)  # type: ignore[no-any-return]

    def level_of(self, e: Equilibrium) -> float:
        return e.t_left

    def follow(self, e: Equilibrium, levels: FloatArray) -> FloatArray:  # type: ignore[override]
        from tdesign.kernels.equilibrium import N_FIELDS

        return np.array([_row_of(c) for c in super().follow(e, levels)], dtype=float).reshape(-1, N_FIELDS)
