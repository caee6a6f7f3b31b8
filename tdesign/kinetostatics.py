"""Elastic kinetostatics and stiffness of the platform (paper §5; MODEL.md, "Elastic
kinetostatics and stiffness").

The pose is ``q = (x, y, theta)`` of the output point P. The lateral cables are force
sources (``t_left``, ``t_right`` given); the central cable is a linear spring of stiffness
``k_central`` and free length ``l0``, so its tension is ``k_central (|C0 C1| - l0)``. An
equilibrium is a zero of the gradient of the potential

    U(q) = m g y + sum_i k_i (L_i(q) - L_free,i)^2 / 2,

whose Hessian at the equilibrium (every free length held) is the stiffness matrix

    K = sum_i (k_i g_i g_i^T + t_i H_i),

``g_i`` and ``H_i`` being the gradient and Hessian of the length of cable ``i`` in ``q``.
For a body point ``M(q) = P + R(theta) m`` with ``r = R(theta) m``, ``L = |F - M|`` and
``u = (F - M) / L``, ``n = (-u_y, u_x)``:

    g = -(u_x, u_y, r x u),    H = a a^T / L + (u . r) e_theta e_theta^T,  a = (n_x, n_y, r x n),

the last term coming from ``d^2 M / d theta^2 = -r``. All of it is analytic.

With ``rigid=True`` the central cable keeps the length ``l0`` (the paper's §4 model) and
the unknowns are ``(theta, phi, t_central)``; the stiffness reported there is the same
formula with the design's ``k_central`` at the rigid equilibrium.

The numerical core is batch-first: poses ``(..., 3)``, tensions ``(..., 3)`` (cable order
central, left, right), and the multi-start Newton solves all starts at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from tdesign.design import Design
from tdesign.geometry import FloatArray, fixed_points, wrap_angle

__all__ = [
    "Equilibrium",
    "PointStiffness",
    "StiffnessModes",
    "body_points",
    "cable_kinematics",
    "equilibria",
    "equilibrium_residual",
    "refine_equilibrium",
    "stiffness_at_p",
    "stiffness_matrix",
    "stiffness_modes",
]

#: Names of the stiffness directions, in the order of :attr:`StiffnessModes.kind`.
MODE_KINDS: tuple[str, str, str] = ("along", "perpendicular", "rotational")

_MAX_ITER = 60
_RES_TOL = 1e-11  # [N], [N m]; tighter than the 1e-9 N promised
#: Tolerance of :meth:`Equilibrium.admissible` on the tension bounds [N].
TENSION_TOL = 1e-9
_DEFAULT_GRID = 16


def body_points(design: Design) -> FloatArray:
    """Moving attachments ``(C1, A1, B1)`` in the body frame of P, shape ``(3, 2)`` [m]."""
    half = design.b1 / 2.0
    return np.array([[0.0, -design.h1], [-half, 0.0], [half, 0.0]], dtype=float)


def _cross(a0: FloatArray, a1: FloatArray, b0: FloatArray, b1: FloatArray) -> FloatArray:
    return np.asarray(a0 * b1 - a1 * b0)


def cable_kinematics(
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


def _weight_gradient(design: Design) -> FloatArray:
    return np.array([0.0, design.weight, 0.0])


def equilibrium_residual(design: Design, q: npt.ArrayLike, tension: npt.ArrayLike) -> FloatArray:
    """Gradient of the potential, ``m g e_y + sum_i t_i g_i``: zero at an equilibrium.

    Equal to minus the net wrench on the platform, ``-(W t + w_p)`` in the rows
    ``(f_x, f_y, m_z)`` of :func:`tdesign.statics.wrench_matrix`.

    Parameters
    ----------
    q : array_like, shape (..., 3)
        Pose [m, m, rad].
    tension : array_like, shape (..., 3)
        Tensions (central, left, right) [N].

    Returns
    -------
    ndarray, shape (..., 3)
        [N, N, N m].
    """
    _, grad, _, _ = cable_kinematics(design, q)
    t = np.asarray(tension, dtype=float)
    return np.asarray(_weight_gradient(design) + np.einsum("...i,...ij->...j", t, grad))


def stiffness_matrix(design: Design, q: npt.ArrayLike, tension: npt.ArrayLike) -> FloatArray:
    """Stiffness ``K = d^2U/dq^2 = sum_i (k_i g_i g_i^T + t_i H_i)``, every free length held.

    Parameters
    ----------
    q : array_like, shape (..., 3)
        Pose [m, m, rad].
    tension : array_like, shape (..., 3)
        Tensions (central, left, right) [N]; the lateral free lengths are those that
        give these tensions with ``k_lateral``.

    Returns
    -------
    ndarray, shape (..., 3, 3)
        Symmetric; blocks [N/m] (translation), [N] (coupling), [N m] (rotation).
    """
    _, grad, hess, _ = cable_kinematics(design, q)
    t = np.asarray(tension, dtype=float)
    return _stiffness(design, grad, hess, t)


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


@dataclass(frozen=True)
class StiffnessModes:
    """Eigen-decomposition of a stiffness matrix, batch shape ``(...)``.

    Attributes
    ----------
    values : ndarray, shape (..., 3)
        Eigenvalues ``k1 >= k2 >= k3`` (units mixed as in the paper: N/m for the
        translational modes, N m for the rotational one).
    vectors : ndarray, shape (..., 3, 3)
        ``vectors[..., :, j]`` is the unit eigenvector of ``values[..., j]`` in
        ``(x, y, theta)``, sign fixed so that its largest component is positive.
    kind : ndarray of int, shape (..., 3)
        Index into :data:`MODE_KINDS` of each mode: 0 along the central cable, 1
        perpendicular to it, 2 rotational (the assignment maximising the squared
        eigenvector components in those directions).
    """

    values: FloatArray
    vectors: FloatArray
    kind: npt.NDArray[np.int_]

    def by_kind(self, kind: str) -> FloatArray:
        """Eigenvalue of the mode of the given kind (``"along"``, ...), shape ``(...)``."""
        idx = MODE_KINDS.index(kind)
        pos = np.argmax(self.kind == idx, axis=-1)
        return np.asarray(np.take_along_axis(self.values, pos[..., None], axis=-1)[..., 0])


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


def stiffness_modes(design: Design, q: npt.ArrayLike, tension: npt.ArrayLike) -> StiffnessModes:
    """Eigenvalues (descending), eigenvectors and directions of the stiffness matrix.

    Parameters
    ----------
    q : array_like, shape (..., 3)
        Pose [m, m, rad].
    tension : array_like, shape (..., 3)
        Tensions (central, left, right) [N].
    """
    _, grad, hess, unit = cable_kinematics(design, q)
    k = _stiffness(design, grad, hess, np.asarray(tension, dtype=float))
    return _modes(k, unit[..., 0, :])


@dataclass(frozen=True)
class PointStiffness:
    """The stiffness felt at P, rotation free (batch shape ``(...)``).

    With the compliance ``C = K^-1`` and its translational block ``C_tt``:

    Attributes
    ----------
    cartesian : ndarray, shape (..., 2, 2)
        ``K_P = C_tt^-1 = K_tt - K_t theta K_theta theta^-1 K_theta t`` [N/m].
    kp_max, kp_min : ndarray, shape (...)
        Eigenvalues of ``K_P``, ``kp_max >= kp_min`` [N/m].
    k_perp : ndarray, shape (...)
        ``1 / (n^T C_tt n)``, ``n`` the unit vector perpendicular to the central cable [N/m].
    k_theta : ndarray, shape (...)
        ``1 / C_theta theta``: moment stiffness with P free [N m/rad].
    """

    cartesian: FloatArray
    kp_max: FloatArray
    kp_min: FloatArray
    k_perp: FloatArray
    k_theta: FloatArray


def stiffness_at_p(stiffness: npt.ArrayLike, unit_central: npt.ArrayLike) -> PointStiffness:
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


# --------------------------------------------------------------------------------------
# Equilibria


@dataclass(frozen=True)
class Equilibrium:
    """One equilibrium pose under given lateral forces.

    Attributes
    ----------
    x, y : float
        Output point P [m].
    theta, phi : float
        Platform orientation and central cable angle, wrapped to ``[-pi, pi)`` [rad].
    t_central, t_left, t_right : float
        Cable tensions [N].
    central_length : float
        ``|C0 C1|`` [m] (``l0`` plus the elastic stretch).
    lateral_lengths : tuple of float
        Lengths of the left and right cables [m].
    antagonistic : bool
        True when A1 and B1 lie above the base line (descriptive; the region of a pose is
        decided by :mod:`tdesign.regions`).
    stable : bool
        True when the stiffness matrix (every free length held) is positive definite.
    stable_force_control : bool
        True when it stays positive definite without the lateral spring terms (pure force
        sources, the lateral free lengths not held).
    residual : float
        Infinity norm of the net wrench [N, N m].
    stiffness : ndarray, shape (3, 3)
        ``K`` [N/m, N, N m].
    k : ndarray, shape (3,)
        Eigenvalues ``k1 >= k2 >= k3``.
    vectors : ndarray, shape (3, 3)
        Eigenvectors as columns, in ``(x, y, theta)``.
    kind : tuple of str
        Direction of each eigenvalue: ``"along"``, ``"perpendicular"``, ``"rotational"``.
    kp_max, kp_min, k_perp : float
        Stiffness felt at P, rotation free [N/m] (:func:`stiffness_at_p`).
    k_theta : float
        Moment stiffness with P free [N m/rad].
    rigid : bool
        True for the rigid-central-cable model.
    """

    x: float
    y: float
    theta: float
    phi: float
    t_central: float
    t_left: float
    t_right: float
    central_length: float
    lateral_lengths: tuple[float, float]
    antagonistic: bool
    stable: bool
    stable_force_control: bool
    residual: float
    stiffness: FloatArray
    k: FloatArray
    vectors: FloatArray
    kind: tuple[str, str, str]
    kp_max: float
    kp_min: float
    k_perp: float
    k_theta: float
    rigid: bool = False

    @property
    def q(self) -> FloatArray:
        """``(x, y, theta)`` [m, m, rad]."""
        return np.array([self.x, self.y, self.theta])

    def k_of(self, kind: str) -> float:
        """Eigenvalue of the mode of the given kind (``"perpendicular"``, ...)."""
        return float(self.k[self.kind.index(kind)])

    def admissible(self, design: Design, tol: float = TENSION_TOL) -> bool:
        """True when every tension lies within ``[t_min - tol, t_max + tol]`` [N].

        ``tol`` (default :data:`TENSION_TOL`) absorbs the root-finding error of levels
        that put a tension exactly on a bound, such as ``F_max``.
        """
        t = (self.t_central, self.t_left, self.t_right)
        return all(design.t_min - tol <= ti <= design.t_max + tol for ti in t)

    def to_dict(self) -> dict[str, float | str | bool]:
        """Plain scalars: pose, tensions, stability, eigenvalues, eigenvectors, stiffness at P."""
        out: dict[str, float | str | bool] = {
            "t_left": self.t_left,
            "t_right": self.t_right,
            "antagonistic": self.antagonistic,
            "stable": self.stable,
            "stable_force_control": self.stable_force_control,
            "x": self.x,
            "y": self.y,
            "theta": self.theta,
            "phi": self.phi,
            "t_central": self.t_central,
            "central_length": self.central_length,
            "residual": self.residual,
        }
        for j in range(3):
            out[f"k{j + 1}"] = float(self.k[j])
        for j in range(3):
            out[f"k{j + 1}_kind"] = self.kind[j]
        for j in range(3):
            for c, name in enumerate(("x", "y", "theta")):
                out[f"v{j + 1}_{name}"] = float(self.vectors[c, j])
        out["kp_max"] = self.kp_max
        out["kp_min"] = self.kp_min
        out["k_perp"] = self.k_perp
        out["k_theta"] = self.k_theta
        return out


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
        _, grad, hess, _ = cable_kinematics(design, q)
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


def _angle_starts(n: int) -> FloatArray:
    grid = -np.pi + (np.arange(n) + 0.5) * (2.0 * np.pi / n)
    th, ph = np.meshgrid(grid, grid, indexing="ij")
    return np.stack([th.ravel(), ph.ravel()], axis=-1)


def _rigid_tc_guess(
    design: Design, angles: FloatArray, t_left: float, t_right: float
) -> FloatArray:
    """Least-squares central tension at poses on ``rho = l0``."""
    z = np.concatenate([angles, np.full((len(angles), 1), design.l0)], axis=-1)
    q, _ = _pose_from_angles(design, z)
    _, grad, _, _ = cable_kinematics(design, q)
    rest = _weight_gradient(design) + t_left * grad[:, 1, :] + t_right * grad[:, 2, :]
    gc = grad[:, 0, :]
    return np.asarray(-np.einsum("ni,ni->n", gc, rest) / np.einsum("ni,ni->n", gc, gc))


def _finish(
    design: Design, z: FloatArray, res: FloatArray, t: FloatArray, rigid: bool
) -> list[Equilibrium]:
    rho = np.full(len(z), design.l0) if rigid else z[:, 2]
    zq = np.stack([z[:, 0], z[:, 1], rho], axis=-1)
    q, _ = _pose_from_angles(design, zq)
    length, grad, hess, unit = cable_kinematics(design, q)
    kmat = _stiffness(design, grad, hess, t)
    k_force = _stiffness(design, grad, hess, t, lateral_springs=False)
    modes = _modes(kmat, unit[:, 0, :])
    at_p = stiffness_at_p(kmat, unit[:, 0, :])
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


def _sort_key(e: Equilibrium) -> tuple[int, int, float, float]:
    return (not e.antagonistic, not e.stable, e.theta, e.phi)


def _check_forces(t_left: float, t_right: float) -> tuple[float, float]:
    tl, tr = float(t_left), float(t_right)
    if not (math.isfinite(tl) and math.isfinite(tr)):
        raise ValueError(f"lateral forces must be finite, got ({t_left!r}, {t_right!r})")
    return tl, tr


def equilibria(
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


def refine_equilibrium(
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
