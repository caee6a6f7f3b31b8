"""Convex polygons clipped by half-planes, vectorised over a batch (Sutherland-Hodgman).

Each polygon of the batch is a row of vertex arrays ``u, v`` of shape ``(n, K)`` with a
count ``(n,)``; vertices beyond the count are padding. Clipping a convex polygon by one
half-plane adds at most one vertex, so ``K = 4 + lines`` columns suffice for a box.
A vertex on an axis-parallel box side keeps that side's coordinate exactly (it is
interpolated between two points with the same coordinate).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = ["box_polygons", "clip", "polygon_area"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.intp]


def box_polygons(half_u: FloatArray, half_v: FloatArray, columns: int) -> tuple[FloatArray, FloatArray, IntArray]:
    """Boxes ``[-half_u, half_u] x [-half_v, half_v]`` as counter-clockwise polygons."""
    n = half_u.size
    u, v = np.zeros((n, columns)), np.zeros((n, columns))
    u[:, :4] = np.stack([-half_u, half_u, half_u, -half_u], axis=1)
    v[:, :4] = np.stack([-half_v, -half_v, half_v, half_v], axis=1)
    return u, v, np.full(n, 4, dtype=np.intp)


def _next(x: FloatArray, count: IntArray) -> FloatArray:
    """Each row's next vertex, the last valid one wrapping to the first."""
    out = np.roll(x, -1, axis=1)
    rows = np.arange(x.shape[0])
    last = np.maximum(count - 1, 0)
    out[rows, last] = x[:, 0]
    return out


def clip(
    u: FloatArray, v: FloatArray, count: IntArray, a: FloatArray, b: FloatArray, k: FloatArray
) -> tuple[FloatArray, FloatArray, IntArray]:
    """Keep the part of each polygon where ``a u + b v + k >= 0``."""
    n, columns = u.shape
    valid = np.arange(columns)[None, :] < count[:, None]
    s = a[:, None] * u + b[:, None] * v + k[:, None]
    s_next, u_next, v_next = _next(s, count), _next(u, count), _next(v, count)
    inside = s >= 0.0
    keep = valid & inside
    cross = valid & (inside != (s_next >= 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(cross, s / np.where(cross, s - s_next, 1.0), 0.0)
    mask = np.stack([keep, cross], axis=2).reshape(n, 2 * columns)
    pos = np.cumsum(mask, axis=1) - 1
    rows, cols = np.nonzero(mask & (pos < columns))
    target = pos[rows, cols]
    out_u, out_v = np.zeros((n, columns)), np.zeros((n, columns))
    src, is_cross = cols // 2, (cols % 2) == 1
    tt = np.where(is_cross, t[rows, src], 0.0)
    uu, vv = u[rows, src], v[rows, src]
    out_u[rows, target] = uu + tt * (u_next[rows, src] - uu)
    out_v[rows, target] = vv + tt * (v_next[rows, src] - vv)
    return out_u, out_v, np.minimum(mask.sum(axis=1), columns).astype(np.intp)


def polygon_area(u: FloatArray, v: FloatArray, count: IntArray) -> FloatArray:
    """Shoelace area of each polygon (0 for fewer than three vertices)."""
    columns = u.shape[1]
    idx = np.arange(columns)[None, :]
    valid = idx < count[:, None]
    cross = u * _next(v, count) - _next(u, count) * v
    area = 0.5 * np.where(valid, cross, 0.0).sum(axis=1)
    return np.asarray(np.where(count >= 3, np.abs(area), 0.0))
