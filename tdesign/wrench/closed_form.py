"""Wrench feasibility and capacity margin in closed form, where ``W`` is regular.

With ``W`` invertible the tensions are affine in the external wrench ``w`` at P:

    t(w) = t0 - S w,   t0 = W^-1 (-w_p),   S = W^-1,

so over a box of wrenches each tension ranges over ``t0_i - S_i . c +- |S_i| . h``
(``c`` the centre, ``h`` the half widths: the extremes sit at the vertices), and over
the disc ``|f| <= rho`` of forces over ``t0_i +- rho ||(S_i0, S_i1)||``. The *capacity
margin*, the largest such ``rho`` the pose resists, is therefore

    rho* = max(0, min_i min(t0_i - t_min, t_max - t0_i) / ||(S_i0, S_i1)||).

Everything is computed from the cosines and sines of the angles with the unnormalised
cable vectors ``v_i`` (``W = V diag(1/L_i)``, so ``W^-1 = diag(L_i) V^-1``), in exactly
the arithmetic of the static closed form of :mod:`tdesign.workspace`, so a zero wrench
set reproduces the static workspace bit for bit. Near a parallel singularity ``S``
grows without bound and ``rho*`` tends to zero; poses whose conditioning is below
:data:`tdesign.workspace.CONDITION_THRESHOLD` are flagged (``well`` False) and left
to the conic programs of :mod:`tdesign.wrench.conic`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from tdesign.design import Design
from tdesign.geometry import FloatArray
from tdesign.statics import gravity_wrench
from tdesign.workspace import _condition_scale
from tdesign.wrench.sets import WrenchBox, WrenchSet

__all__ = [
    "Sensitivity",
    "capacity",
    "capacity_trig",
    "feasible",
    "sensitivity",
    "sensitivity_from_wrench",
    "sensitivity_trig",
    "tension_range",
]


@dataclass(frozen=True)
class Sensitivity:
    """Static tensions and their sensitivity to an external wrench, poses of shape ``(...)``.

    Attributes
    ----------
    tensions : ndarray, shape (..., 3)
        ``t0``, the tensions that balance the weight alone (central, left, right) [N].
    inverse : ndarray, shape (..., 3, 3)
        ``S = W^-1``: ``t(w) = t0 - S w``; columns per unit ``(f_x, f_y, m_z)``
        [1, 1, 1/m].
    well : ndarray of bool, shape (...)
        ``W`` is well conditioned: the closed form is trusted.
    """

    tensions: FloatArray
    inverse: FloatArray
    well: npt.NDArray[np.bool_]


class _Parts(NamedTuple):
    """Cramer's rule on the unnormalised columns ``(v_i, r_i x v_i)`` of one batch of poses."""

    v: tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]
    m: tuple[FloatArray, FloatArray, FloatArray]
    lengths: tuple[float, FloatArray, FloatArray]
    det: FloatArray
    tensions: tuple[FloatArray, FloatArray, FloatArray]
    well: npt.NDArray[np.bool_]

    def adjugate_row(self, i: int) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Row ``i`` of ``adj V``: the cross product of the other two columns (cyclic)."""
        vx, vy = self.v[0::2], self.v[1::2]
        j, k = (i + 1) % 3, (i + 2) % 3
        return (vy[j] * self.m[k] - self.m[j] * vy[k], self.m[j] * vx[k] - vx[j] * self.m[k],
                vx[j] * vy[k] - vy[j] * vx[k])


def _parts(design: Design, ct: FloatArray, st: FloatArray, cp: FloatArray, sp: FloatArray) -> _Parts:
    """The arithmetic of ``tdesign.workspace``'s static kernel, allocating (see module doc)."""
    b0h, b1h = design.b0 / 2.0, design.b1 / 2.0
    h0, h1, l0, mg = design.h0, design.h1, design.l0, design.weight
    v0x, v0y = -l0 * cp, -l0 * sp
    vy_phi = -h0 - l0 * sp
    bc, bs = b1h * ct, b1h * st
    v1x = (-b0h - l0 * cp) + (h1 * st + bc)
    v2x = (b0h - l0 * cp) + (h1 * st - bc)
    v1y = vy_phi + (bs - h1 * ct)
    v2y = vy_phi - (bs + h1 * ct)
    m1 = bs * v1x - bc * v1y
    m2 = bc * v2y - bs * v2x
    m0 = ((-h1 * l0) * ct) * cp + ((-h1 * l0) * st) * sp
    # 2x2 minors of the force-x and moment rows: -/+ the y entries of the adjugate rows
    minor0 = v1x * m2 - v2x * m1
    minor1 = v0x * m2 - v2x * m0
    minor2 = v0x * m1 - v1x * m0
    det = (v1y * minor1 - v0y * minor0) - v2y * minor2
    len1 = np.sqrt(v1x * v1x + v1y * v1y)
    len2 = np.sqrt(v2x * v2x + v2y * v2y)
    well = np.abs(det) > (len1 * len2) * (_condition_scale(design) * l0)
    with np.errstate(divide="ignore", invalid="ignore"):
        g = mg / det
        t0 = ((minor0 * g) * (-l0), (minor1 * g) * len1, -((minor2 * g) * len2))
    return _Parts((v0x, v0y, v1x, v1y, v2x, v2y), (m0, m1, m2), (l0, len1, len2), det, t0, well)


def sensitivity_trig(
    design: Design, ct: FloatArray, st: FloatArray, cp: FloatArray, sp: FloatArray
) -> Sensitivity:
    """:class:`Sensitivity` from ``cos/sin`` of theta and phi, broadcast to shape ``(...)``."""
    parts = _parts(design, ct, st, cp, sp)
    with np.errstate(divide="ignore", invalid="ignore"):
        rows = [np.stack(np.broadcast_arrays(*parts.adjugate_row(i)), axis=-1)
                * (parts.lengths[i] / parts.det)[..., None] for i in range(3)]
    t0 = np.stack(np.broadcast_arrays(*parts.tensions), axis=-1)
    return Sensitivity(tensions=t0, inverse=np.stack(rows, axis=-2),
                       well=np.asarray(np.broadcast_to(parts.well, t0.shape[:-1])))


def sensitivity_from_wrench(design: Design, wrench: npt.ArrayLike) -> Sensitivity:
    """:class:`Sensitivity` of wrench matrices ``W`` of shape ``(..., 3, 3)`` (unit cable columns).

    For a platform geometry the angles do not describe, e.g. an elastic equilibrium whose
    central cable is stretched (``W = -grad L^T`` of :func:`tdesign.kinetostatics.cable_kinematics`).
    ``well`` is ``|det W|`` above the threshold of the grid kernels.
    """
    w = np.asarray(wrench, dtype=float)
    det = np.linalg.det(w)
    well = np.abs(det) > _condition_scale(design)
    inverse = np.full(w.shape, np.nan)
    inverse[well] = np.linalg.inv(w[well])
    t0 = inverse @ -gravity_wrench(design)
    return Sensitivity(tensions=np.asarray(t0), inverse=inverse, well=np.asarray(well))


def sensitivity(design: Design, theta: npt.ArrayLike, phi: npt.ArrayLike) -> Sensitivity:
    """:class:`Sensitivity` at poses ``(theta, phi)`` [rad], broadcast to shape ``(...)``."""
    th = np.asarray(theta, dtype=float)
    ph = np.asarray(phi, dtype=float)
    return sensitivity_trig(design, np.cos(th), np.sin(th), np.cos(ph), np.sin(ph))


def tension_range(sens: Sensitivity, wrench_set: WrenchSet) -> tuple[FloatArray, FloatArray]:
    """Smallest and largest tension of each cable over the set, each shape ``(..., 3)`` [N]."""
    s = sens.inverse
    with np.errstate(invalid="ignore", over="ignore"):  # inf and NaN at exactly singular poses
        if isinstance(wrench_set, WrenchBox):
            centre = sens.tensions - s @ wrench_set.centre
            spread = np.abs(s) @ wrench_set.half_width
        else:
            centre = sens.tensions
            spread = wrench_set.rho * np.hypot(s[..., 0], s[..., 1])
        return centre - spread, centre + spread


def feasible(sens: Sensitivity, wrench_set: WrenchSet, t_min: float, t_max: float) -> npt.NDArray[np.bool_]:
    """True where every wrench of the set is balanced within ``[t_min, t_max]``, shape ``(...)``.

    Meaningful where ``sens.well``; a zero set gives the static closed form exactly.
    """
    if wrench_set.is_zero:
        low = high = sens.tensions
    else:
        low, high = tension_range(sens, wrench_set)
    with np.errstate(invalid="ignore"):
        return np.asarray(np.all((low >= t_min) & (high <= t_max), axis=-1))


def capacity(sens: Sensitivity, t_min: float, t_max: float) -> FloatArray:
    """Capacity margin: the largest force radius ``rho`` [N] the pose resists, shape ``(...)``.

    Zero where the pose is statically infeasible (or on its boundary).
    """
    s = sens.inverse
    t0 = sens.tensions
    margin = np.minimum(t0 - t_min, t_max - t0)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = margin / np.hypot(s[..., 0], s[..., 1])
    out = np.fmin.reduce(np.where(margin == 0.0, 0.0, ratio), axis=-1)
    return np.asarray(np.where(out > 0.0, out, 0.0))


def capacity_trig(
    design: Design, ct: FloatArray, st: FloatArray, cp: FloatArray, sp: FloatArray
) -> tuple[FloatArray, npt.NDArray[np.bool_]]:
    """Signed capacity margin [N] and the ``well`` flag from ``cos/sin`` of the angles, shape ``(...)``.

    The margin where the pose is statically feasible, ``-1`` where it is not (so a map
    gives the static workspace too); the fused form of :func:`capacity` of :func:`sensitivity_trig` for maps: only the
    force columns of ``S`` are formed, ``||(S_i0, S_i1)|| = L_i ||adj(V)_i[:2]|| / |det V|``.
    """
    parts = _parts(design, ct, st, cp, sp)
    abs_det = np.abs(parts.det)
    ratios = []
    with np.errstate(divide="ignore", invalid="ignore"):
        for i, t0 in enumerate(parts.tensions):
            x, y, _ = parts.adjugate_row(i)
            margin = np.minimum(t0 - design.t_min, design.t_max - t0)
            ratio = margin * abs_det / (parts.lengths[i] * np.sqrt(x * x + y * y))
            ratios.append(np.where(margin == 0.0, 0.0, ratio))
    signed = np.fmin.reduce(np.stack(ratios), axis=0)
    static = (parts.tensions[0] >= design.t_min) & (parts.tensions[0] <= design.t_max)
    for t0 in parts.tensions[1:]:
        static &= (t0 >= design.t_min) & (t0 <= design.t_max)
    return np.where(static, np.where(signed > 0.0, signed, 0.0), -1.0), np.asarray(parts.well)
