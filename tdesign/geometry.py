"""Geometry of the manipulator (paper §2, Eq 1; the model (docs) "Geometry").

Pure, batch-first functions: angles are arrays of any broadcastable shape ``(...)``
and points come back with a trailing axis of length 2, ``(..., 2)`` in metres.
Cables are always indexed 0 = central (C0-C1), 1 = left (A0-A1), 2 = right (B0-B1).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from tdesign.design import Design

__all__ = [
    "CABLE_NAMES",
    "FloatArray",
    "attachment_points",
    "cable_vectors",
    "fixed_points",
    "forward",
    "inverse",
    "inverse_trig",
    "is_antagonistic",
    "wrap_angle",
]

FloatArray = npt.NDArray[np.float64]
ArrayLike = npt.ArrayLike

CABLE_NAMES: tuple[str, str, str] = ("central", "left", "right")


def wrap_angle(angle: ArrayLike) -> FloatArray:
    """Map angles onto the torus interval ``[-pi, pi)`` [rad]."""
    a = np.asarray(angle, dtype=float)
    return np.asarray((a + np.pi) % (2.0 * np.pi) - np.pi, dtype=float)


def fixed_points(design: Design) -> FloatArray:
    """Fixed attachment points ``(C0, A0, B0)`` in cable order, shape ``(3, 2)`` [m]."""
    return np.array(
        [[0.0, design.h0], [-design.b0 / 2.0, 0.0], [design.b0 / 2.0, 0.0]], dtype=float
    )


def forward(design: Design, theta: ArrayLike, phi: ArrayLike) -> FloatArray:
    """Output point P of Eq 1, shape ``(..., 2)`` [m].

    Parameters
    ----------
    theta : array_like
        Platform orientation [rad].
    phi : array_like
        Angle of the central cable C0->C1 [rad].
    """
    th = np.asarray(theta, dtype=float)
    ph = np.asarray(phi, dtype=float)
    x = design.l0 * np.cos(ph) - design.h1 * np.sin(th)
    y = design.h0 + design.l0 * np.sin(ph) + design.h1 * np.cos(th)
    return np.stack(np.broadcast_arrays(x, y), axis=-1)


def attachment_points(design: Design, theta: ArrayLike, phi: ArrayLike) -> FloatArray:
    """Moving attachment points ``(C1, A1, B1)`` in cable order, shape ``(..., 3, 2)`` [m]."""
    th = np.asarray(theta, dtype=float)
    ph = np.asarray(phi, dtype=float)
    th, ph = np.broadcast_arrays(th, ph)
    ct, st = np.cos(th), np.sin(th)
    c1x = design.l0 * np.cos(ph)
    c1y = design.h0 + design.l0 * np.sin(ph)
    px = c1x - design.h1 * st
    py = c1y + design.h1 * ct
    half = design.b1 / 2.0
    xs = np.stack([c1x, px - half * ct, px + half * ct], axis=-1)
    ys = np.stack([c1y, py - half * st, py + half * st], axis=-1)
    return np.stack([xs, ys], axis=-1)


def cable_vectors(
    design: Design, theta: ArrayLike, phi: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Cable vectors from moving to fixed end, and moving ends relative to P.

    Returns
    -------
    v : ndarray, shape (..., 3, 2)
        ``fixed_i - moving_i`` for each cable [m]; its norm is the cable length.
    r : ndarray, shape (..., 3, 2)
        ``moving_i - P`` for each cable [m].
    """
    moving = attachment_points(design, theta, phi)
    th = np.asarray(theta, dtype=float)
    ph = np.asarray(phi, dtype=float)
    p = forward(design, th, ph)
    v = fixed_points(design) - moving
    r = moving - p[..., None, :]
    return v, r


def inverse_trig(
    design: Design, x: ArrayLike, y: ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, npt.NDArray[np.bool_]]:
    """Both assembly branches of the inverse of Eq 1, as cosines and sines.

    C1 lies on the circle of radius ``l0`` about C0 and on the circle of radius
    ``h1`` about P. Branch 0 takes the intersection on the left of the direction
    C0->P, branch 1 the one on the right. No trigonometric function is evaluated.

    Parameters
    ----------
    x, y : array_like
        Coordinates of the output point P [m], broadcast together to shape ``(...)``.

    Returns
    -------
    cos_theta, sin_theta, cos_phi, sin_phi : ndarray, shape (..., 2)
        Per branch; NaN where P is outside the annulus.
    valid : ndarray of bool, shape (..., 2)
        True where P lies in the annulus ``|l0 - h1| <= |P - C0| <= l0 + h1``.
    """
    px, py = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    dx = px[..., None]
    dy = (py - design.h0)[..., None]
    d2 = dx * dx + dy * dy
    d = np.sqrt(d2)
    l0, h1 = design.l0, design.h1
    sign = np.array([1.0, -1.0])
    with np.errstate(divide="ignore", invalid="ignore"):
        ok = (d >= abs(l0 - h1) * (1 - 1e-12)) & (d <= (l0 + h1) * (1 + 1e-12)) & (d > 0)
        a = (l0 * l0 - h1 * h1 + d2) / (2.0 * d)
        hgt = np.sqrt(np.where(ok, np.maximum(l0 * l0 - a * a, 0.0), np.nan))
        ex, ey = dx / d, dy / d
        c1x = a * ex - sign * hgt * ey
        c1y = a * ey + sign * hgt * ex
        cos_phi = c1x / l0
        sin_phi = c1y / l0
        # P - C1 = h1 (-sin theta, cos theta)
        sin_theta = -(dx - c1x) / h1
        cos_theta = (dy - c1y) / h1
    valid = np.broadcast_to(ok, cos_phi.shape)
    return cos_theta, sin_theta, cos_phi, sin_phi, np.asarray(valid)


def inverse(
    design: Design, x: ArrayLike, y: ArrayLike
) -> tuple[FloatArray, FloatArray, npt.NDArray[np.bool_]]:
    """Both assembly branches of the inverse of Eq 1, as angles.

    See :func:`inverse_trig` for the branches.

    Returns
    -------
    theta, phi : ndarray, shape (..., 2)
        Joint angles of each branch in ``[-pi, pi)`` [rad]; NaN where the branch does
        not exist.
    valid : ndarray of bool, shape (..., 2)
    """
    ct, st, cp, sp, valid = inverse_trig(design, x, y)
    theta = np.where(valid, wrap_angle(np.arctan2(st, ct)), np.nan)
    phi = np.where(valid, wrap_angle(np.arctan2(sp, cp)), np.nan)
    return theta, phi, valid


def is_antagonistic(design: Design, theta: ArrayLike, phi: ArrayLike) -> npt.NDArray[np.bool_]:
    """True where both lateral moving attachments A1, B1 lie above the base line (y > 0).

    Such poses make up the *narrow region* of the static workspace (the model (docs), "Regions").
    """
    pts = attachment_points(design, theta, phi)
    return np.asarray((pts[..., 1, 1] > 0.0) & (pts[..., 2, 1] > 0.0))
