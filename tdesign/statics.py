"""Rigid statics of the platform (paper §4, Eq 5; the model (docs) "Statics").

``W(theta, phi) t + w_p = 0`` with the columns of the 3x3 wrench matrix ``W`` equal
to ``(u_i, r_i x u_i)``: ``u_i`` the unit vector from the moving to the fixed end of
cable ``i`` and ``r_i`` the moving end relative to P. Rows are ``(f_x, f_y, m_z)``:
forces in N per unit tension, moments in N m per unit tension (so a row of ``W`` is in
m). All functions are batch-first over poses of any shape ``(...)``.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from tdesign.design import Design
from tdesign.geometry import FloatArray, cable_vectors

__all__ = [
    "cramer_numerators",
    "det_w",
    "eq2",
    "gravity_wrench",
    "hadamard_ratio",
    "tensions",
    "wrench_matrix",
]


def _cross2(a: FloatArray, b: FloatArray) -> FloatArray:
    return np.asarray(a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0])


def wrench_matrix(design: Design, theta: npt.ArrayLike, phi: npt.ArrayLike) -> FloatArray:
    """Wrench matrix ``W``, shape ``(..., 3, 3)``; column ``i`` is cable ``i``.

    Rows ``(f_x [1], f_y [1], m_z [m])`` per unit tension.
    """
    v, r = cable_vectors(design, theta, phi)
    length = np.linalg.norm(v, axis=-1)
    u = v / length[..., None]
    moment = _cross2(r, u)
    return np.stack([u[..., 0], u[..., 1], moment], axis=-2)


def gravity_wrench(design: Design) -> FloatArray:
    """Gravity wrench ``w_p = (0, -m g, 0)`` at P [N, N, N m]."""
    return np.array([0.0, -design.weight, 0.0])


def _triple(a: FloatArray, b: FloatArray, c: FloatArray) -> FloatArray:
    """``a . (b x c)`` over the last axis: the determinant of columns ``(a, b, c)``."""
    return np.asarray(np.einsum("...i,...i->...", a, np.cross(b, c)))


def det_w(design: Design, theta: npt.ArrayLike, phi: npt.ArrayLike) -> FloatArray:
    """``det W`` [m]; zero on parallel singularities."""
    w = wrench_matrix(design, theta, phi)
    return _triple(w[..., :, 0], w[..., :, 1], w[..., :, 2])


def cramer_numerators(
    design: Design, theta: npt.ArrayLike, phi: npt.ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Cramer numerators ``N_i`` and ``det W`` of ``W t = -w_p``.

    ``N_i`` is ``det W`` with column ``i`` replaced by ``-w_p``; ``t_i = N_i / det W``.
    Both are smooth in the angles, so the tension boundary ``t_i = bound`` is the zero
    set of ``N_i - bound * det W``.

    Returns
    -------
    numerators : ndarray, shape (..., 3) [N m]
    det : ndarray, shape (...) [m]
    """
    w = wrench_matrix(design, theta, phi)
    c0, c1, c2 = w[..., :, 0], w[..., :, 1], w[..., :, 2]
    b = np.broadcast_to(-gravity_wrench(design), c0.shape)
    numerators = np.stack([_triple(b, c1, c2), _triple(c0, b, c2), _triple(c0, c1, b)], axis=-1)
    return numerators, _triple(c0, c1, c2)


def tensions(design: Design, theta: npt.ArrayLike, phi: npt.ArrayLike) -> FloatArray:
    """Cable tensions ``t = N / det W`` (central, left, right) [N], shape ``(..., 3)``.

    Infinite or NaN at parallel singularities; use :func:`tdesign.lp.feasibility` there.
    """
    numerators, det = cramer_numerators(design, theta, phi)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.asarray(numerators / det[..., None])


def hadamard_ratio(design: Design, theta: npt.ArrayLike, phi: npt.ArrayLike) -> FloatArray:
    """``|det W| / prod ||W[:, i]||`` in ``[0, 1]``: 0 at a parallel singularity.

    A scale-free measure of how well conditioned the closed form is.
    """
    w = wrench_matrix(design, theta, phi)
    norms = np.prod(np.linalg.norm(w, axis=-2), axis=-1)
    return np.asarray(np.abs(_triple(w[..., :, 0], w[..., :, 1], w[..., :, 2])) / norms)


def eq2(design: Design, theta: npt.ArrayLike, phi: npt.ArrayLike) -> FloatArray:
    """Left-hand side of the paper's Eq 2 (parallel singularity condition), as printed.

    Has the sign of ``det W`` everywhere (the model (docs), "Singularities") [m^4].
    """
    th = np.asarray(theta, dtype=float)
    ph = np.asarray(phi, dtype=float)
    b0, b1, h0, h1, l0 = design.b0, design.b1, design.h0, design.h1, design.l0
    st, ct, sp, cp = np.sin(th), np.cos(th), np.sin(ph), np.cos(ph)
    k = h1 * b0 + b1 * h0
    q = b1 * b1 + 4.0 * h1 * h1
    term1 = 4.0 * l0 * st * k * cp * cp
    term2 = (
        -b0 * q * ct * ct - 4.0 * (h0 + l0 * sp) * k * ct + b0 * b1 * b1 - 4.0 * b1 * h0 * h1
    ) * cp
    term3 = (-sp * q * ct + (b1 * b0 - 4.0 * h1 * h0) * sp - 4.0 * l0 * h1) * b0 * st
    return np.asarray(term1 + term2 + term3)
