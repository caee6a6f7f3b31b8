"""Elastic kinetostatics of a stack: equilibria, stiffness ``K`` and the stiffness at the tip
(the model guide, "Stacks" and "Elastic kinetostatics and stiffness").

Every body ``k`` has a world pose ``q_k = (x_k, y_k, Theta_k)`` (its output point ``P_k`` and
absolute orientation), ``3N`` unknowns. Module ``k``'s cables join body ``k-1`` (the ground
for ``k = 1``) to body ``k``; the central cable is a linear spring, the lateral cables force
sources (``t_left``, ``t_right`` of every module given). An equilibrium is a zero of the
gradient of

    U(q) = sum_k m_k g y_k + sum_k [k_central (L_c - l0)^2 / 2 + t_left L_l + t_right L_r],

and the stiffness ``K`` is its Hessian with every lateral free length held (the lateral
terms ``k_lateral (L - L_free)^2 / 2``), ``sum (k_i g_i g_i^T + t_i H_i)`` over every cable,
``g_i`` and ``H_i`` the analytic gradient and Hessian of its length in the poses of both
bodies it joins (:mod:`tdesign.kernels.stack_equilibrium`). Stable when ``K`` is positive
definite; ``stable_force_control`` without the ``k_lateral`` terms (pure force sources).

The stiffness at the tip: ``C = K^-1``, ``C_tt`` its 2 x 2 block of the tip's
``(x_N, y_N)``, ``K_tip = C_tt^-1`` (every other coordinate free) with eigenvalues
``k_tip_max >= k_tip_min`` [N/m]. For ``N = 1`` it is the single module's ``K_P``.

The *narrow branch*: every module starts at its own narrow equilibrium as a single module
(its lateral forces, only its own body's mass, a level base; the stable equilibrium with a
taut central cable in, or within ``eps`` of, the narrow region of its rigid static
workspace), these relative poses are composed from base to tip and the stack is solved
from there: a direct Newton, else continuation in the coupling ``s`` (0: the modules apart,
1: the stack; see the kernel module). Other equilibria by multi-start
(:func:`stack_equilibria`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from tdesign.design import Design
from tdesign.display import Shown
from tdesign.geometry import FloatArray, wrap_angle
from tdesign.kinetostatics import Equilibrium, equilibria
from tdesign.regions import Regions
from tdesign.stack.model import Stack

__all__ = [
    "NoNarrowEquilibrium",
    "StackEquilibrium",
    "accepted_residual",
    "cable_lengths",
    "equilibrium_residual",
    "module_narrow_equilibria",
    "module_regions",
    "narrow_equilibrium",
    "refine_stack_equilibrium",
    "solve_from",
    "stack_equilibria",
    "stack_params",
    "stiffness_matrix",
    "stiffness_table",
    "tip_stiffness",
    "world_poses",
]

_MAX_ITER = 60
#: Largest accepted residual (infinity norm of the gradient of U) [N, N m].
TOL = 1e-9
#: An angle moving more than this in one continuation step means Newton left the branch [rad].
MAX_JUMP = 0.5
_MIN_COUPLING_STEP = 1.0 / 1024.0
_EPS = 2.220446049250313e-16


def accepted_residual(design_or_stack: Design | Stack, tol: float = TOL) -> float:
    """The largest residual accepted as an equilibrium [N, N m]: ``tol``, or the rounding floor
    ``256 eps k_central max(l0, h1, b1)`` of the stiffest central cable when that is larger
    (a central tension is ``k_central`` times a difference of lengths, so it cannot be
    resolved finer than ``k_central`` times their rounding; only cables far stiffer than
    fig5's, 1e8 N/m and up, reach it)."""
    modules = design_or_stack.modules if isinstance(design_or_stack, Stack) else (design_or_stack,)
    floor = max(256.0 * _EPS * d.k_central * max(d.l0, d.h1, d.b1) for d in modules)
    return max(float(tol), floor)


def stack_params(stack: Stack) -> FloatArray:
    """Every module's :func:`tdesign.kernels.design_params`, shape ``(N, 10)``, base first."""
    from tdesign.kernels import design_params

    return np.ascontiguousarray(np.stack([design_params(d) for d in stack.modules]))


def _forces(stack: Stack, forces: npt.ArrayLike) -> FloatArray:
    f = np.asarray(forces, dtype=float)
    n = stack.n_modules
    if f.size != 2 * n:
        raise ValueError(f"a stack of {n} modules needs {2 * n} lateral forces (left, right per module), got {f.size}")
    f = np.ascontiguousarray(f.reshape(n, 2))
    if not np.isfinite(f).all():
        raise ValueError("lateral forces must be finite")
    return f


def _poses(stack: Stack, q: npt.ArrayLike) -> FloatArray:
    qa = np.asarray(q, dtype=float)
    n = stack.n_modules
    if qa.size != 3 * n:
        raise ValueError(f"a stack of {n} modules has {3 * n} pose coordinates, got {qa.size}")
    return np.ascontiguousarray(qa.reshape(n, 3))


def world_poses(stack: Stack, z: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
    """World poses of every body from each module's ``(theta_k, phi_k, rho_k)``.

    Parameters
    ----------
    z : array_like, shape (N, 3)
        Each module's platform angle and central-cable angle in its base's frame [rad] and
        central length ``|C0 C1|`` [m].

    Returns
    -------
    q : ndarray, shape (N, 3)
        ``(x_k, y_k, Theta_k)`` [m, m, rad].
    dq_dz : ndarray, shape (3N, 3N)
        Jacobian of the flattened ``q`` in the flattened ``z``.
    """
    from tdesign.kernels import stack_equilibrium as ks

    za = _poses(stack, z)
    n = stack.n_modules
    q, dqdz = np.empty((n, 3)), np.empty((3 * n, 3 * n))
    ks.compose(stack_params(stack), za, q, dqdz, np.empty(3), np.empty((3, 3)))
    return q, dqdz


def _derivatives(
    stack: Stack, q: npt.ArrayLike, forces: npt.ArrayLike, held: bool, coupling: float
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    from tdesign.kernels import stack_equilibrium as ks

    qa = _poses(stack, q)
    f = _forces(stack, forces)
    n = stack.n_modules
    grad, hess = np.empty(3 * n), np.empty((3 * n, 3 * n))
    tension, length = np.empty((n, 3)), np.empty((n, 3))
    ks.assemble(stack_params(stack), qa, f, float(coupling), bool(held), grad, hess, tension, length)
    return grad, hess, tension, length


def equilibrium_residual(
    stack: Stack, q: npt.ArrayLike, forces: npt.ArrayLike, *, coupling: float = 1.0
) -> FloatArray:
    """Gradient of ``U`` in the world poses ``q`` ``(N, 3)``: zero at an equilibrium.

    Rows ``(x_1, y_1, Theta_1, ..., Theta_N)`` [N, N, N m]; minus the net wrench on each body
    (its cables, the cables of the module above, its weight). ``forces``: ``(N, 2)`` or
    ``2N`` lateral forces, (left, right) per module [N]. ``coupling`` (``s``) is the
    continuation parameter of the narrow branch (1: the stack).
    """
    return _derivatives(stack, q, forces, False, coupling)[0]


def cable_lengths(stack: Stack, q: npt.ArrayLike) -> FloatArray:
    """Every module's cable lengths (central, left, right) at the world poses ``q``,
    shape ``(N, 3)`` [m]."""
    return _derivatives(stack, q, np.zeros((stack.n_modules, 2)), False, 1.0)[3]


def stiffness_matrix(
    stack: Stack, q: npt.ArrayLike, forces: npt.ArrayLike, *, held: bool = True
) -> FloatArray:
    """``K = d^2 U / dq^2`` ``(3N, 3N)`` at the world poses ``q``, analytic.

    ``held``: the lateral free lengths held (``k_lateral`` terms in); False gives the
    Hessian of pure force sources (force control). Blocks [N/m], [N], [N m].
    """
    return _derivatives(stack, q, forces, held, 1.0)[1]


def tip_stiffness(stiffness: npt.ArrayLike) -> tuple[FloatArray, float, float]:
    """``K_tip = C_tt^-1`` of the tip's ``(x_N, y_N)`` from ``K`` ``(3N, 3N)``.

    Returns
    -------
    k_tip : ndarray, shape (2, 2)
        [N/m]; NaN when ``K`` is singular.
    k_tip_max, k_tip_min : float
        Its eigenvalues [N/m].
    """
    from tdesign.kernels import stack_equilibrium as ks

    k = np.ascontiguousarray(np.asarray(stiffness, dtype=float))
    out = np.empty(5)
    if not ks.tip_stiffness(k, out):
        return np.full((2, 2), np.nan), math.nan, math.nan
    return np.array([[out[2], out[3]], [out[3], out[4]]]), float(out[0]), float(out[1])


@dataclass(frozen=True, repr=False)
class StackEquilibrium(Shown):
    """One equilibrium of a stack under given lateral forces.

    Attributes
    ----------
    forces : ndarray, shape (N, 2)
        Lateral forces (left, right) of every module [N].
    z : ndarray, shape (N, 3)
        Each module's ``(theta_k, phi_k)`` in its base's frame [rad] (not wrapped) and its
        central length ``rho_k`` [m].
    q : ndarray, shape (N, 3)
        World pose ``(x_k, y_k, Theta_k)`` of every body [m, m, rad].
    tension : ndarray, shape (N, 3)
        Tensions (central, left, right) of every module [N].
    length : ndarray, shape (N, 3)
        Cable lengths (central, left, right) of every module [m].
    stiffness : ndarray, shape (3N, 3N)
        ``K`` with every free length held [N/m, N, N m].
    stiffness_force_control : ndarray, shape (3N, 3N)
        The same without the ``k_lateral`` terms (pure force sources).
    stable, stable_force_control : bool
        Whether each is positive definite.
    residual : float
        Infinity norm of the gradient of ``U`` [N, N m].
    k_tip : ndarray, shape (2, 2)
        ``K_tip = C_tt^-1`` [N/m].
    k_tip_max, k_tip_min : float
        Its eigenvalues [N/m].
    """

    forces: FloatArray
    z: FloatArray
    q: FloatArray
    tension: FloatArray
    length: FloatArray
    stiffness: FloatArray
    stiffness_force_control: FloatArray
    stable: bool
    stable_force_control: bool
    residual: float
    k_tip: FloatArray
    k_tip_max: float
    k_tip_min: float

    @property
    def n_modules(self) -> int:
        """Number of modules ``N``."""
        return int(self.z.shape[0])

    @property
    def theta(self) -> FloatArray:
        """Each module's platform angle in its base's frame, wrapped to ``[-pi, pi)`` [rad]."""
        return wrap_angle(self.z[:, 0])

    @property
    def phi(self) -> FloatArray:
        """Each module's central-cable angle in its base's frame, wrapped [rad]."""
        return wrap_angle(self.z[:, 1])

    @property
    def tip(self) -> FloatArray:
        """Tip point ``P_N`` in the world frame [m]."""
        return np.asarray(self.q[-1, :2])

    @property
    def tip_theta(self) -> float:
        """Absolute orientation of the tip body, wrapped [rad]."""
        return float(wrap_angle(self.q[-1, 2]))

    @property
    def lowest_eigenvalue(self) -> float:
        """Smallest eigenvalue of ``K`` (the stability margin; mixed units)."""
        return float(np.linalg.eigvalsh(self.stiffness)[0])

    @property
    def compliance(self) -> FloatArray:
        """``C = K^-1`` ``(3N, 3N)``."""
        return np.asarray(np.linalg.inv(self.stiffness))

    def to_dict(self) -> dict[str, Any]:
        """Plain scalars: the tip, its stiffness, the flags, and per module ``k`` (from 1) its
        forces, angles, tensions and lateral lengths (``t_central_k``, ...)."""
        out: dict[str, Any] = {
            "tip_x": float(self.q[-1, 0]),
            "tip_y": float(self.q[-1, 1]),
            "tip_theta": self.tip_theta,
            "k_tip_max": self.k_tip_max,
            "k_tip_min": self.k_tip_min,
            "stable": self.stable,
            "stable_force_control": self.stable_force_control,
            "residual": self.residual,
        }
        th, ph = self.theta, self.phi
        for k in range(self.n_modules):
            j = k + 1
            out[f"t_left_{j}"] = float(self.forces[k, 0])
            out[f"t_right_{j}"] = float(self.forces[k, 1])
            out[f"t_central_{j}"] = float(self.tension[k, 0])
            out[f"theta_{j}"] = float(th[k])
            out[f"phi_{j}"] = float(ph[k])
            out[f"length_left_{j}"] = float(self.length[k, 1])
            out[f"length_right_{j}"] = float(self.length[k, 2])
        return out


def _newton(params: FloatArray, z: FloatArray, forces: FloatArray, coupling: float) -> float:
    from tdesign.kernels import stack_equilibrium as ks

    res = np.empty(z.size)
    return float(ks.newton(params, z, forces, float(coupling), _MAX_ITER, res))


def _describe(params: FloatArray, z: FloatArray, forces: FloatArray) -> StackEquilibrium:
    from tdesign.kernels import stack_equilibrium as ks

    n = z.shape[0]
    q, tension, length = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
    kmat, kforce, tip = np.empty((3 * n, 3 * n)), np.empty((3 * n, 3 * n)), np.empty(8)
    ks.describe(params, z, forces, q, tension, length, kmat, kforce, tip)
    return _equilibrium(forces, z, q, tension, length, kmat, kforce, tip)


def _equilibrium(
    forces: FloatArray, z: FloatArray, q: FloatArray, tension: FloatArray, length: FloatArray,
    kmat: FloatArray, kforce: FloatArray, tip: FloatArray,
) -> StackEquilibrium:
    return StackEquilibrium(
        forces=forces, z=z, q=q, tension=tension, length=length, stiffness=kmat,
        stiffness_force_control=kforce, stable=bool(tip[1] > 0.0),
        stable_force_control=bool(tip[2] > 0.0), residual=float(tip[0]),
        k_tip=np.array([[tip[5], tip[6]], [tip[6], tip[7]]]), k_tip_max=float(tip[3]),
        k_tip_min=float(tip[4]),
    )


def _jumped(z: FloatArray, z0: FloatArray, max_jump: float) -> bool:
    d = np.remainder(z[:, :2] - z0[:, :2] + np.pi, 2.0 * np.pi) - np.pi
    return bool(np.abs(d).max() > max_jump)


def _continue_coupling(
    params: FloatArray, z0: FloatArray, forces: FloatArray, tol: float
) -> FloatArray | None:
    """Follow the equilibrium from ``z0`` (a solution at coupling 0) to coupling 1."""
    z = z0.copy()
    s, ds = 0.0, 0.25
    while s < 1.0:
        s_new = min(1.0, s + ds)
        trial = z.copy()
        norm = _newton(params, trial, forces, s_new)
        if norm <= tol and not _jumped(trial, z, MAX_JUMP):
            z, s = trial, s_new
            ds = min(2.0 * ds, 0.5)
        else:
            ds *= 0.5
            if ds < _MIN_COUPLING_STEP:
                return None
    return z


def solve_from(
    stack: Stack,
    forces: npt.ArrayLike,
    start: npt.ArrayLike,
    *,
    decoupled: bool = False,
    tol: float = TOL,
) -> StackEquilibrium | None:
    """The equilibrium reached by Newton from ``start``; None if none.

    Parameters
    ----------
    forces : array_like, shape (N, 2) or (2N,)
        Lateral forces (left, right) of every module [N].
    start : array_like, shape (N, 3)
        Each module's ``(theta_k, phi_k, rho_k)`` [rad, rad, m].
    decoupled : bool
        ``start`` solves the modules apart (coupling 0): when the direct Newton fails or
        moves an angle by more than :data:`MAX_JUMP`, continue in the coupling from there.
    tol : float
        Largest accepted residual [N, N m].
    """
    params = stack_params(stack)
    f = _forces(stack, forces)
    tol = accepted_residual(stack, tol)
    z0 = np.array(_poses(stack, start), dtype=float)
    z = z0.copy()
    norm = _newton(params, z, f, 1.0)
    if decoupled and not (norm <= tol and not _jumped(z, z0, MAX_JUMP)):
        # the direct Newton failed or left the branch it started on: follow the coupling
        found = _continue_coupling(params, z0, f, tol)
        if found is None:
            return None
        z = found
    elif not norm <= tol:
        return None
    return _describe(params, z, f)


def refine_stack_equilibrium(
    stack: Stack, forces: npt.ArrayLike, start: StackEquilibrium, *, tol: float = TOL
) -> StackEquilibrium | None:
    """Newton from a nearby equilibrium (continuation in the forces); None if it fails or an
    angle jumps by more than :data:`MAX_JUMP` (Newton left the branch)."""
    from tdesign.kernels import stack_equilibrium as ks

    params = stack_params(stack)
    f = _forces(stack, forces)
    tol = accepted_residual(stack, tol)
    n = stack.n_modules
    z = start.z.copy()
    q, tension, length = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
    kmat, kforce, tip = np.empty((3 * n, 3 * n)), np.empty((3 * n, 3 * n)), np.empty(8)
    norm = ks.solve_and_describe(params, z, f, 1.0, 15, tol, q, tension, length, kmat, kforce, tip)
    if not norm <= tol or _jumped(z, start.z, MAX_JUMP):
        return None
    return _equilibrium(f, z, q, tension, length, kmat, kforce, tip)


def module_regions(stack: Stack) -> tuple[Regions, ...]:
    """Each module's regions as a single module (its own body's mass, a level base), on the
    grid that resolves the narrow bands (:func:`tdesign.workspace.resolving_regions`)."""
    from tdesign.workspace import resolving_regions

    return tuple(resolving_regions(d) for d in stack.modules)


def _in_narrow(region: Regions, theta: float, phi: float) -> bool:
    return float(region.eps - float(region.distance_to_narrow(theta, phi))) >= 0.0


def module_narrow_equilibria(
    stack: Stack, forces: npt.ArrayLike, regions: Sequence[Regions] | None = None
) -> tuple[Equilibrium | None, ...]:
    """Every module's narrow equilibrium as a single module under its own lateral forces.

    The first stable equilibrium (in :func:`tdesign.kinetostatics.equilibria`'s order) with
    the central cable within its bounds' lower end and the angles in, or within ``eps`` of,
    the module's narrow region; None for a module without one.
    """
    f = _forces(stack, forces)
    regs = module_regions(stack) if regions is None else tuple(regions)
    out: list[Equilibrium | None] = []
    for k, d in enumerate(stack.modules):
        found = None
        for e in equilibria(d, float(f[k, 0]), float(f[k, 1]), tol=accepted_residual(d)):
            if e.stable and e.t_central >= d.t_min and _in_narrow(regs[k], e.theta, e.phi):
                found = e
                break
        out.append(found)
    return tuple(out)


def narrow_equilibrium(
    stack: Stack, forces: npt.ArrayLike, regions: Sequence[Regions] | None = None
) -> StackEquilibrium | None:
    """The equilibrium of the narrow branch (module docstring); None when a module has no
    narrow equilibrium of its own or the stack's solve from them fails.

    Parameters
    ----------
    forces : array_like, shape (N, 2) or (2N,)
        Lateral forces (left, right) of every module [N].
    regions : sequence of Regions, optional
        Each module's regions (default :func:`module_regions`).
    """
    seeds = module_narrow_equilibria(stack, forces, regions)
    if any(e is None for e in seeds):
        return None
    start = np.array([[e.theta, e.phi, e.central_length] for e in seeds if e is not None])
    return solve_from(stack, forces, start, decoupled=True)


def stack_equilibria(
    stack: Stack, forces: npt.ArrayLike, *, grid: int = 16, tol: float = TOL
) -> tuple[StackEquilibrium, ...]:
    """Every equilibrium found under the lateral forces: multi-start.

    Starts: every combination of the modules' own equilibria as single modules (their
    lateral forces, own body's mass, level base; :func:`tdesign.kinetostatics.equilibria`
    with ``grid``), each solved by Newton, with continuation in the coupling when the
    direct Newton fails. De-duplicated by the angles (1e-7 rad).

    Returns
    -------
    tuple of StackEquilibrium
        Stable ones first, then by the angles.
    """
    f = _forces(stack, forces)
    per_module = [
        [(e.theta, e.phi, e.central_length)
         for e in equilibria(d, float(f[k, 0]), float(f[k, 1]), grid=grid, tol=accepted_residual(d, tol))]
        for k, d in enumerate(stack.modules)
    ]
    found: list[StackEquilibrium] = []
    for combo in itertools.product(*per_module):
        e = solve_from(stack, f, np.array(combo), decoupled=True, tol=tol)
        if e is None:
            continue
        if any(_same(e, other) for other in found):
            continue
        found.append(e)
    return tuple(sorted(found, key=lambda e: (not e.stable, *e.theta.tolist(), *e.phi.tolist())))


def _same(a: StackEquilibrium, b: StackEquilibrium, tol: float = 1e-7) -> bool:
    d = np.remainder(a.z[:, :2] - b.z[:, :2] + np.pi, 2.0 * np.pi) - np.pi
    return bool(np.abs(d).max() < tol)


class NoNarrowEquilibrium(ValueError):
    """A force case without a narrow equilibrium; ``module`` names the module (from 1) that
    has none of its own, 0 when the stack's solve failed."""

    def __init__(self, case: int, module: int) -> None:
        self.case = case
        self.module = module
        where = f"module {module} has no narrow equilibrium of its own" if module else \
            "the stack's Newton from its modules' narrow equilibria did not converge"
        super().__init__(f"case {case}: {where}")


def stiffness_table(
    stack: Stack, cases: Sequence[npt.ArrayLike], regions: Sequence[Regions] | None = None
) -> Any:
    """The narrow equilibrium of every force case as a :class:`pandas.DataFrame` (``tdesign
    stiffness STACK``).

    Parameters
    ----------
    cases : sequence of array_like
        Each ``2N`` lateral forces (left, right per module, base first) [N].

    Returns
    -------
    pandas.DataFrame
        One row per case: ``case`` (from 1), the columns of :meth:`StackEquilibrium.to_dict`
        and ``narrow_k``, whether module ``k``'s angles are in, or within ``eps`` of, its
        narrow region.

    Raises
    ------
    NoNarrowEquilibrium
        For the first case without a narrow equilibrium.
    """
    import pandas as pd

    regs = module_regions(stack) if regions is None else tuple(regions)
    rows = []
    for i, forces in enumerate(cases, start=1):
        e = narrow_equilibrium(stack, forces, regs)
        if e is None:
            seeds = module_narrow_equilibria(stack, forces, regs)
            missing = [k for k, s in enumerate(seeds, start=1) if s is None]
            raise NoNarrowEquilibrium(i, missing[0] if missing else 0)
        narrow = {f"narrow_{k}": _in_narrow(regs[k - 1], float(e.theta[k - 1]), float(e.phi[k - 1]))
                  for k in range(1, stack.n_modules + 1)}
        rows.append({"case": i, **e.to_dict(), **narrow})
    return pd.DataFrame(rows)
