"""Elastic kinetostatics and stiffness of the platform (paper §5; the model in the docs, "Elastic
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

The public functions are batch-first: poses ``(..., 3)``, tensions ``(..., 3)`` (cable
order central, left, right). The numbers come from the compiled kernels of
:mod:`tdesign.kernels.equilibrium` (one pose or one Newton start at a time, no Python
loop over poses).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from tdesign.design import Design
from tdesign.display import Shown
from tdesign.geometry import FloatArray, wrap_angle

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
#: Tolerance of :meth:`Equilibrium.admissible` on the tension bounds [N].
TENSION_TOL = 1e-9
_DEFAULT_GRID = 16


def body_points(design: Design) -> FloatArray:
    """Moving attachments ``(C1, A1, B1)`` in the body frame of P, shape ``(3, 2)`` [m]."""
    half = design.b1 / 2.0
    return np.array([[0.0, -design.h1], [-half, 0.0], [half, 0.0]], dtype=float)


def _batch(design: Design, q: npt.ArrayLike) -> tuple[FloatArray, FloatArray, tuple[int, ...]]:
    """Design parameters, poses as a C-contiguous ``(n, 3)`` array, and the batch shape."""
    from tdesign.kernels import design_params

    qa = np.asarray(q, dtype=float)
    if qa.shape[-1:] != (3,):
        raise ValueError(f"q must have a trailing axis of length 3, got shape {qa.shape}")
    return design_params(design), np.ascontiguousarray(qa.reshape(-1, 3)), qa.shape[:-1]


def _tensions(tension: npt.ArrayLike, shape: tuple[int, ...]) -> FloatArray:
    t = np.broadcast_to(np.asarray(tension, dtype=float), (*shape, 3))
    return np.ascontiguousarray(t.reshape(-1, 3))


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
    from tdesign.kernels import equilibrium as ke

    p, qa, shape = _batch(design, q)
    n = len(qa)
    length, grad = np.empty((n, 3)), np.empty((n, 3, 3))
    hess, unit = np.empty((n, 3, 3, 3)), np.empty((n, 3, 2))
    ke.cables_batch(p, qa, length, grad, hess, unit)
    return (length.reshape(*shape, 3), grad.reshape(*shape, 3, 3),
            hess.reshape(*shape, 3, 3, 3), unit.reshape(*shape, 3, 2))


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
    from tdesign.kernels import equilibrium as ke

    p, qa, shape = _batch(design, q)
    out = np.empty((len(qa), 3, 3))
    ke.stiffness_batch(p, qa, _tensions(tension, shape), out)
    return out.reshape(*shape, 3, 3)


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


def stiffness_modes(design: Design, q: npt.ArrayLike, tension: npt.ArrayLike) -> StiffnessModes:
    """Eigenvalues (descending), eigenvectors and directions of the stiffness matrix.

    Parameters
    ----------
    q : array_like, shape (..., 3)
        Pose [m, m, rad].
    tension : array_like, shape (..., 3)
        Tensions (central, left, right) [N].
    """
    from tdesign.kernels import equilibrium as ke

    p, qa, shape = _batch(design, q)
    n = len(qa)
    kmat, values, vectors = np.empty((n, 3, 3)), np.empty((n, 3)), np.empty((n, 3, 3))
    kind = np.empty((n, 3), dtype=np.int64)
    ke.modes_batch(p, qa, _tensions(tension, shape), kmat, values, vectors, kind)
    return StiffnessModes(values=values.reshape(*shape, 3), vectors=vectors.reshape(*shape, 3, 3),
                          kind=kind.reshape(*shape, 3))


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
    from tdesign.kernels import equilibrium as ke

    k = np.asarray(stiffness, dtype=float)
    u = np.asarray(unit_central, dtype=float)
    shape = np.broadcast_shapes(k.shape[:-2], u.shape[:-1])
    k = np.ascontiguousarray(np.broadcast_to(k, (*shape, 3, 3)).reshape(-1, 3, 3))
    u = np.ascontiguousarray(np.broadcast_to(u, (*shape, 2)).reshape(-1, 2))
    out = np.empty((len(k), 7))
    ke.point_stiffness_batch(k, u, out)
    out = out.reshape(*shape, 7)
    kp = np.stack([out[..., 4], out[..., 5], out[..., 5], out[..., 6]], axis=-1).reshape(*shape, 2, 2)
    return PointStiffness(
        cartesian=kp,
        kp_max=out[..., 0],
        kp_min=out[..., 1],
        k_perp=out[..., 2],
        k_theta=out[..., 3],
    )


# --------------------------------------------------------------------------------------
# Equilibria


@dataclass(frozen=True, repr=False)
class Equilibrium(Shown):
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


def _newton(
    design: Design,
    z0: FloatArray,
    t_left: float,
    t_right: float,
    rigid: bool,
    max_iter: int = _MAX_ITER,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Damped Newton (:func:`tdesign.kernels.equilibrium.newton`) from every row of ``z0``.

    Elastic: unknowns ``z = (theta, phi, rho)``; rigid: ``z = (theta, phi, t_central)``
    with ``rho = l0``. Coordinates in which the stiff central spring is a plain
    quadratic (``rho``) make the iteration robust for any ``k_central``.

    Returns ``z``, the residual (gradient of U) ``(n, 3)`` and the tensions ``(n, 3)``.
    """
    from tdesign.kernels import design_params
    from tdesign.kernels import equilibrium as ke

    z = np.array(z0, dtype=float, order="C")
    n = len(z)
    res, t, norm = np.empty((n, 3)), np.empty((n, 3)), np.empty(n)
    ke.newton_batch(design_params(design), z, np.full(n, t_left), np.full(n, t_right), rigid,
                    max_iter, res, t, norm)
    return z, res, t


def _angle_starts(n: int) -> FloatArray:
    grid = -np.pi + (np.arange(n) + 0.5) * (2.0 * np.pi / n)
    th, ph = np.meshgrid(grid, grid, indexing="ij")
    return np.stack([th.ravel(), ph.ravel()], axis=-1)


def _from_row(row: FloatArray, rigid: bool) -> Equilibrium:
    """An :class:`Equilibrium` from a row of :data:`tdesign.kernels.equilibrium.FIELDS`.

    Filled in like the dataclass's ``__init__`` would, without its 22 ``object.__setattr__``
    calls (a frozen dataclass): they cost more than the Newton step of a continuation.
    """
    v = row.tolist()
    e = object.__new__(Equilibrium)
    e.__dict__.update(
        x=v[0],
        y=v[1],
        theta=(v[2] + math.pi) % (2.0 * math.pi) - math.pi,  # wrap_angle, on a float
        phi=(v[3] + math.pi) % (2.0 * math.pi) - math.pi,
        t_central=v[4],
        t_left=v[5],
        t_right=v[6],
        central_length=v[7],
        lateral_lengths=(v[35], v[36]),
        antagonistic=v[8] > 0.0,
        stable=v[9] > 0.0,
        stable_force_control=v[37] > 0.0,
        residual=v[10],
        stiffness=row[11:20].reshape(3, 3),
        k=row[20:23],
        vectors=row[23:32].reshape(3, 3),
        kind=(MODE_KINDS[int(v[32])], MODE_KINDS[int(v[33])], MODE_KINDS[int(v[34])]),
        kp_max=v[38],
        kp_min=v[39],
        k_perp=v[40],
        k_theta=v[41],
        rigid=rigid,
    )
    return e


def _finish(
    design: Design, z: FloatArray, res: FloatArray, t: FloatArray, rigid: bool
) -> list[Equilibrium]:
    from tdesign.kernels import design_params
    from tdesign.kernels import equilibrium as ke

    rows = np.empty((len(z), ke.N_FIELDS))
    ke.describe(design_params(design), np.ascontiguousarray(z), np.ascontiguousarray(t),
                np.ascontiguousarray(res), rigid, rows)
    return [_from_row(row, rigid) for row in rows]


def _sort_key(e: Equilibrium) -> tuple[int, int, float, float]:
    return (not e.antagonistic, not e.stable, e.theta, e.phi)


def _check_forces(t_left: float, t_right: float) -> tuple[float, float]:
    tl, tr = float(t_left), float(t_right)
    if not (math.isfinite(tl) and math.isfinite(tr)):
        raise ValueError(f"lateral forces must be finite, got ({t_left!r}, {t_right!r})")
    return tl, tr


def _elastic_from_rigid(
    design: Design, starts: FloatArray, t_left: float, t_right: float, tol: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The elastic Newton from the rigid solutions ``starts`` (rows ``theta, phi, rho``).

    The rigid multi-start lands on a few poses many times over (about 160 of 256 starts on
    6 poses for fig5): the elastic Newton runs from the first start of every pose (within
    1e-7 rad, the tolerance of the final de-duplication), the one whose solution the full
    run would keep, and from all of them if any of those fails. Rows are independent in
    the kernel, so the equilibria found are the full run's, bit for bit.
    """
    from tdesign.kernels import equilibrium as ke

    first = ke.distinct(wrap_angle(starts[:, 0]), wrap_angle(starts[:, 1]), 1e-7)
    z, res, t = _newton(design, starts[first], t_left, t_right, rigid=False)
    if ((np.abs(res).max(axis=-1) <= tol) & (z[:, 2] > 0.0)).all():
        return z, res, t
    return _newton(design, starts, t_left, t_right, rigid=False)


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
    from tdesign.kernels import design_params
    from tdesign.kernels import equilibrium as ke

    tc0 = ke.rigid_tension_guesses(design_params(design), angles, tl, tr)
    z0 = np.concatenate([angles, tc0[:, None]], axis=-1)
    z, res, t = _newton(design, z0, tl, tr, rigid=True)
    ok = np.abs(res).max(axis=-1) <= tol
    if not rigid:
        rigid_z = z[ok]
        stretch = rigid_z[:, 2] / design.k_central
        starts = np.stack([rigid_z[:, 0], rigid_z[:, 1], design.l0 + stretch], axis=-1)
        if len(starts) == 0 or np.abs(stretch).max() > 0.05 * design.l0:
            # a soft central cable: its equilibria may be far from the rigid ones
            grid_starts = np.concatenate([angles, np.full((n, 1), design.l0)], axis=-1)
            starts = np.concatenate([starts, grid_starts])
            z, res, t = _newton(design, starts, tl, tr, rigid=False)
        else:
            z, res, t = _elastic_from_rigid(design, starts, tl, tr, tol)
        ok = (np.abs(res).max(axis=-1) <= tol) & (z[:, 2] > 0.0)
    z, res, t = z[ok], res[ok], t[ok]
    keep = ke.distinct(wrap_angle(z[:, 0]), wrap_angle(z[:, 1]), 1e-7)
    found = _finish(design, z[keep], res[keep], t[keep], rigid)
    return tuple(sorted(found, key=_sort_key))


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
    from tdesign.kernels import design_params
    from tdesign.kernels import equilibrium as ke

    tl, tr = _check_forces(t_left, t_right)
    third = start.t_central if rigid else start.central_length
    row = np.empty(ke.N_FIELDS)
    # from a nearby equilibrium Newton converges in a few steps; failing fast keeps
    # continuation cheap near folds; a jump in the angles means Newton left the branch
    ok = ke.refine(design_params(design), np.array([start.theta, start.phi, third]), tl, tr, rigid,
                   15, tol, 0.5, row)
    return _from_row(row, rigid) if ok else None
