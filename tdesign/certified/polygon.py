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

__all__ = ["SIDE_BITS", "Line", "box_polygons", "clip", "complement_area_lower", "polygon_area", "proven_area_lower",
           "region_area_lower"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.intp]
BoolArray = npt.NDArray[np.bool_]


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


Line = tuple[FloatArray, FloatArray, FloatArray]


def _dedupe(u: FloatArray, v: FloatArray, count: IntArray) -> tuple[FloatArray, FloatArray, IntArray]:
    """Drop every vertex equal to its successor (the last compared with the first)."""
    n, columns = u.shape
    valid = np.arange(columns)[None, :] < count[:, None]
    same = (u == _next(u, count)) & (v == _next(v, count)) & valid & (count[:, None] > 1)
    keep = valid & ~same
    order = np.argsort(~keep, axis=1, kind="stable")
    rows = np.arange(n)[:, None]
    return u[rows, order], v[rows, order], keep.sum(axis=1).astype(np.intp)


def _product_lo(a: FloatArray, b: FloatArray) -> FloatArray:
    return _round_down(a * b)


def _round_down(x: FloatArray) -> FloatArray:
    return np.asarray(x - (np.abs(x) * 2.0**-52 + 5e-324))


def _round_up(x: FloatArray) -> FloatArray:
    return np.asarray(x + (np.abs(x) * 2.0**-52 + 5e-324))


def proven_area_lower(u: FloatArray, v: FloatArray, count: IntArray, lines: list[Line],
                      half: FloatArray) -> FloatArray:
    """A proven lower bound of the area of ``R = [-half, half]^2 ∩ {a u + b v + k >= 0}``.

    ``(u, v, count)`` is any candidate polygon (e.g. :func:`clip` of the box by the lines
    moved slightly inwards); it is accepted only when, checked in outward-rounded
    arithmetic, every vertex lies in ``R``, every turn is strictly to the left and the edge
    directions turn once around (counted from the exact signs of the float differences):
    then it is a convex polygon inside the convex set ``R``, and its outward-rounded
    shoelace area is a lower bound of ``R``'s. A rejected polygon gives 0.

    Parameters
    ----------
    u, v : ndarray, shape (n, K)
    count : ndarray of int, shape (n,)
    lines : list of (a, b, k), each of shape (n,)
    half : ndarray, shape (n,)
        Half-side of each box (a float; the box is exactly ``[-half, half]^2``).
    """
    u = np.clip(u, -half[:, None], half[:, None])
    v = np.clip(v, -half[:, None], half[:, None])
    u, v, count = _dedupe(u, v, count)
    n, columns = u.shape
    valid = np.arange(columns)[None, :] < count[:, None]
    ok = count >= 3
    inside = (np.abs(u) <= half[:, None]) & (np.abs(v) <= half[:, None])
    for a, b, k in lines:
        s = _round_down(_round_down(_product_lo(a[:, None], u) + _product_lo(b[:, None], v)) + k[:, None])
        inside &= s >= 0.0
    ok &= (inside | ~valid).all(axis=1)
    un, vn = _next(u, count), _next(v, count)
    du, dv = un - u, vn - v  # exact signs
    du_lo, du_hi, dv_lo, dv_hi = _round_down(du), _round_up(du), _round_down(dv), _round_up(dv)
    # turn at the end of edge i: cross(e_i, e_(i+1)) > 0
    du2_lo, du2_hi = _next(du_lo, count), _next(du_hi, count)
    dv2_lo, dv2_hi = _next(dv_lo, count), _next(dv_hi, count)
    first = np.minimum(np.minimum(du_lo * dv2_lo, du_lo * dv2_hi), np.minimum(du_hi * dv2_lo, du_hi * dv2_hi))
    second = np.maximum(np.maximum(dv_lo * du2_lo, dv_lo * du2_hi), np.maximum(dv_hi * du2_lo, dv_hi * du2_hi))
    turn_lo = _round_down(_round_down(first) - _round_up(second))
    ok &= ((turn_lo > 0.0) | ~valid).all(axis=1)
    upper = (dv > 0.0) | ((dv == 0.0) & (du > 0.0))
    wraps = valid & ~upper & _next(upper.astype(float), count).astype(bool)
    ok &= wraps.sum(axis=1) == 1
    term = _round_down(_product_lo(u, vn) - _round_up(un * v))
    total = np.zeros(n)
    for j in range(columns):
        total = np.where(valid[:, j], _round_down(total + term[:, j]), total)
    return np.asarray(np.where(ok, np.maximum(0.5 * total, 0.0), 0.0))


#: Lines are moved this share of their scale inwards to build candidate polygons (the
#: proof then checks the candidates against the unmoved lines).
_SHRINK = 2.0**-46


def _classify(lines: list[Line], half: float) -> tuple[list[BoolArray], BoolArray]:
    """Per line, the boxes it cuts; and the boxes some line excludes whole (both proven:
    a line not cutting keeps the whole box)."""
    cuts, empty = [], np.zeros(lines[0][0].size, dtype=bool)
    for a, b, k in lines:
        reach = _round_up(_round_up(np.abs(a) * half) + _round_up(np.abs(b) * half))
        keeps = _round_down(k - reach) >= 0.0
        none = _round_up(k + reach) < 0.0
        empty |= none
        cuts.append(~keeps & ~none)
    return cuts, empty


def _shrunk(a: FloatArray, b: FloatArray, k: FloatArray, half: float) -> FloatArray:
    return np.asarray(k - _SHRINK * (np.abs(a) * half + np.abs(b) * half + np.abs(k)))


#: Bits of the sides of a box (u = -half, u = +half, v = -half, v = +half).
SIDE_BITS = (1, 2, 4, 8)


def _sides_reached(u: FloatArray, v: FloatArray, count: IntArray, lines: list[Line],
                   half_lo: float, half_hi: float) -> IntArray:
    """Bit mask of the sides of the true box (half-side in ``[half_lo, half_hi]``) on which
    a point of the region is proven: a vertex of the candidate on a side of the inner
    square, moved onto the true side (its coordinate any value in ``+-[half_lo, half_hi]``),
    still meets every line."""
    n, columns = u.shape
    valid = np.arange(columns)[None, :] < count[:, None]
    out = np.zeros(n, dtype=np.int64)
    for bit, (coord, sign) in zip(SIDE_BITS, ((u, -1.0), (u, 1.0), (v, -1.0), (v, 1.0)), strict=True):
        on_side = valid & (coord == sign * half_lo)
        ok = on_side.copy()
        ends = (sign * half_lo, sign * half_hi)
        for a, b, k in lines:
            along, free = (a, b) if coord is u else (b, a)
            other = v if coord is u else u
            moved = np.minimum(along[:, None] * ends[0], along[:, None] * ends[1])
            s_lo = _round_down(_round_down(_round_down(moved) + _product_lo(free[:, None], other)) + k[:, None])
            ok &= s_lo >= 0.0
        out |= np.where(ok.any(axis=1), bit, 0)
    return out


def region_area_lower(lines: list[Line], half: float, half_hi: float | None = None
                      ) -> tuple[FloatArray, IntArray]:
    """Proven lower bound of the area of ``[-half, half]^2 ∩ {a u + b v + k >= 0}`` per box,
    and (when ``half_hi`` is given) the sides of the box ``[-h, h]^2``, ``h`` any value in
    ``[half, half_hi]``, that the region is proven to reach (bits of :data:`SIDE_BITS`)."""
    cuts, empty = _classify(lines, half)
    full = float(_round_down(np.asarray((2.0 * half) ** 2)))
    cut_any = np.stack(cuts).any(0) & ~empty
    area = np.where(empty, 0.0, full)
    n = area.size
    hv = np.full(n, half)
    columns = 4 + len(lines)
    u, v, count = box_polygons(hv, hv, columns)
    count = np.where(empty, 0, count)
    sel = np.flatnonzero(cut_any)
    if sel.size:
        us, vs, cs = u[sel], v[sel], count[sel]
        checks: list[Line] = []
        zero = np.zeros(sel.size)
        for (a, b, k), c in zip(lines, cuts, strict=True):
            rows = np.flatnonzero(c[sel] & (cs > 0))
            a_s, b_s, k_s = a[sel], b[sel], k[sel]
            if rows.size:
                us[rows], vs[rows], cs[rows] = clip(us[rows], vs[rows], cs[rows], a_s[rows], b_s[rows],
                                                    _shrunk(a_s[rows], b_s[rows], k_s[rows], half))
            checks.append((np.where(c[sel], a_s, zero), np.where(c[sel], b_s, zero), np.where(c[sel], k_s, 1.0)))
        area[sel] = proven_area_lower(us, vs, cs, checks, hv[sel])
        u[sel], v[sel] = np.clip(us, -half, half), np.clip(vs, -half, half)
        count[sel] = np.where(area[sel] > 0.0, cs, 0)
    if half_hi is None:
        return area, np.zeros(n, dtype=np.int64)
    return area, _sides_reached(u, v, count, lines, half, half_hi)


def complement_area_lower(lines: list[Line], half: float) -> FloatArray:
    """Proven lower bound of the area of the box ``[-half, half]^2`` outside
    ``{a u + b v + k >= 0 for every line}``, per box.

    The complement is the disjoint union of the convex pieces
    ``C_j = box ∩ {l_i >= 0, i < j} ∩ {l_j < 0}``; each is bounded below by
    :func:`proven_area_lower` (its closure, the same area). A box some line excludes
    whole has the whole box (rounded down) as complement.
    """
    n = lines[0][0].size
    cuts, empty = _classify(lines, half)
    full = float(_round_down(np.asarray((2.0 * half) ** 2)))
    total = np.where(empty, full, 0.0)
    live = ~empty
    hv = np.full(n, half)
    columns = 5 + len(lines)
    u, v, count = box_polygons(hv, hv, columns)
    zero = np.zeros(n)
    checks: list[Line] = []
    for (a, b, k), c in zip(lines, cuts, strict=True):
        rows = np.flatnonzero(c & live & (count > 0))
        if rows.size:
            cu, cv, cc = clip(u[rows], v[rows], count[rows], -a[rows], -b[rows],
                              _shrunk(a[rows], b[rows], -k[rows], half))
            piece_checks = [(ca[rows], cb[rows], ck[rows]) for ca, cb, ck in checks]
            piece_checks.append((-a[rows], -b[rows], -k[rows]))
            piece = proven_area_lower(cu, cv, cc, piece_checks, hv[rows])
            total[rows] = _round_down(total[rows] + piece)
            u[rows], v[rows], count[rows] = clip(u[rows], v[rows], count[rows], a[rows], b[rows],
                                                 _shrunk(a[rows], b[rows], k[rows], half))
        checks.append((np.where(c, a, zero), np.where(c, b, zero), np.where(c, k, 1.0)))  # 0 u + 0 v + 1 >= 0
    return total
