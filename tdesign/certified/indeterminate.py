"""Certified indeterminate poses: each point of ``Z`` in a tiny proven box, none elsewhere.

``Z`` is the set of poses where ``det W`` and the three Cramer numerators ``N_i`` vanish
(:mod:`tdesign.regions`). With ``V = W diag(L)`` (unnormalised cable vectors, lengths
``L_i > 0``) the zeros are those of ``det V`` and of ``adj(V) (0, m g, 0)``, i.e. of ``det V``
and the three minors ``M_i`` of ``V`` without its y row (``N_i`` is ``+-m g M_i`` up to the
positive factor ``L_0 L_1 L_2 / L_i``).

Four equations in two unknowns
------------------------------
Where ``det V = 0`` and ``V`` has rank 2, ``adj(V) = r l^T`` with ``V r = 0``, ``l^T V = 0``,
so the numerators are ``r_i (l . w_p)``: all of them vanish as soon as one with
``r_j != 0`` does; where the rank is lower ``adj(V) = 0`` and all vanish anyway. Row ``j`` of
``adj(V)`` is ``r_j l^T``; its entries are the three cofactors of ``V`` with column ``j``
deleted: ``M_j`` and the minors without the x row (``K_j``) and without the moment row
(``C_j``). Hence on a box where ``K_j`` or ``C_j`` is proven nonzero, a zero of the square
system ``F_j = (det V, M_j)`` is a point of ``Z``, and every point of ``Z`` is a zero of
``F_j``. A Krawczyk test ``K(X) ⊂ int X`` (``K(X) = c - Y F(c) + (I - Y J(X)) (X - c)``,
``J(X)`` the interval Jacobian, ``Y`` a float inverse of its midpoint) proves that ``F_j``
has exactly one zero in ``X``: ``X`` then holds exactly one point of ``Z``. Iterating
``X <- K(X) ∩ X`` shrinks the box around it (quadratically) to the requested width.

The rest of the torus
---------------------
A box is free of ``Z`` when ``det V`` or one ``M_i`` has a proven strict sign on it
(natural interval extension intersected with the mean-value form). The torus is split
until every box is free or lies inside one of the Krawczyk boxes; then ``Z`` has exactly
as many points as there are Krawczyk boxes, each inside its tight box.
Angles are in units of pi, as everywhere in :mod:`tdesign.certified`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from tdesign.certified.enclosure import STATIC_FIELDS, ParamBox, cable_matrix
from tdesign.certified.interval import Dual, Interval, square
from tdesign.certified.trig import PI, PI_HI, cos_sin_pi, cos_sin_pi_box, times_pi

__all__ = ["CertifiedIndeterminate", "certify_indeterminate", "enclosing_boxes", "krawczyk"]

FloatArray = npt.NDArray[np.float64]
Num = Any

#: Half-widths tried for the uniqueness box, largest first [units of pi].
_RADII = tuple(2.0**-k for k in (5, 6, 7, 9, 11, 13, 15, 18, 21))
#: The exclusion gives up (the count unproven) when more boxes than this stay open.
_MAX_OPEN = 20_000
#: Default width of the tight boxes [rad].
TIGHT_WIDTH = 1e-10


def _z_rows(ct: Num, st: Num, cp: Num, sp: Num, p: Mapping[str, Num]) -> list[Num]:
    """``det V``, ``M_0..2``, ``K_0..2``, ``C_0..2``, ``L_1^2``, ``L_2^2`` (module docstring)."""
    vx, vy, m = cable_matrix(ct, st, cp, sp, p)
    others = ((1, 2), (0, 2), (0, 1))
    minors_x_m = [vx[a] * m[b] - vx[b] * m[a] for a, b in others]  # without the y row
    minors_y_m = [vy[a] * m[b] - vy[b] * m[a] for a, b in others]  # without the x row
    minors_x_y = [vx[a] * vy[b] - vx[b] * vy[a] for a, b in others]  # without the moment row
    det = vy[1] * minors_x_m[1] - vy[0] * minors_x_m[0] - vy[2] * minors_x_m[2]
    lengths = [square(vx[i]) + square(vy[i]) if isinstance(vx[i], Interval) else vx[i] * vx[i] + vy[i] * vy[i]
               for i in (1, 2)]
    return [det, *minors_x_m, *minors_y_m, *minors_x_y, *lengths]


def _params(box: ParamBox) -> dict[str, Interval]:
    return {f: Interval(box.lo[f], box.hi[f]) if f in box.varying else Interval.exact(box.lo[f])
            for f in STATIC_FIELDS}


def _at_points(f_th: FloatArray, f_ph: FloatArray, box: ParamBox) -> list[Interval]:
    """:func:`_z_rows` at poses, over the whole design range: for a range, the mean-value
    form in the design fields (value at the midpoint design plus the design gradient over
    the range times the offsets) intersected with the natural extension."""
    ct, st = cos_sin_pi(f_th)
    cp, sp = cos_sin_pi(f_ph)
    natural = [r if isinstance(r, Interval) else r.val for r in _z_rows(ct, st, cp, sp, _params(box))]
    varying = box.varying
    if not varying:
        return natural
    mid = {f: Interval.exact(box.mid(f)) if f in varying else Interval.exact(box.lo[f]) for f in STATIC_FIELDS}
    at_mid = _z_rows(ct, st, cp, sp, mid)
    seeded: dict[str, Any] = {}
    for f in STATIC_FIELDS:
        if f in varying:
            grad: list[Interval | None] = [None] * len(varying)
            grad[varying.index(f)] = Interval.exact(1.0)
            seeded[f] = Dual(Interval(box.lo[f], box.hi[f]), grad)
        else:
            seeded[f] = Interval.exact(box.lo[f])
    duals = _z_rows(Dual(ct, [None] * len(varying)), Dual(st, [None] * len(varying)),
                    Dual(cp, [None] * len(varying)), Dual(sp, [None] * len(varying)), seeded)
    offsets = [Interval(box.lo[f], box.hi[f]) - Interval.exact(box.mid(f)) for f in varying]
    out = []
    for value, centre, dual in zip(natural, at_mid, duals, strict=True):
        mean_value = centre
        for g, o in zip(dual.grad, offsets, strict=True):
            if g is not None:
                mean_value = mean_value + g * o
        out.append(value.intersect(mean_value))
    return out


def _on_boxes(th_lo: FloatArray, th_hi: FloatArray, ph_lo: FloatArray, ph_hi: FloatArray,
              box: ParamBox) -> tuple[list[Interval], list[list[Interval]]]:
    """Values and gradients ``d/d(theta/pi), d/d(phi/pi)`` of :func:`_z_rows` over boxes."""
    cb_th, sb_th = cos_sin_pi_box(th_lo, th_hi)
    cb_ph, sb_ph = cos_sin_pi_box(ph_lo, ph_hi)
    zero = None
    dct, dst = Dual(cb_th, [-(sb_th * PI), zero]), Dual(sb_th, [cb_th * PI, zero])
    dcp, dsp = Dual(cb_ph, [zero, -(sb_ph * PI)]), Dual(sb_ph, [zero, cb_ph * PI])
    p: dict[str, Any] = dict(_params(box))
    rows = _z_rows(dct, dst, dcp, dsp, p)
    values, grads = [], []
    for r in rows:
        values.append(r.val)
        grads.append([g if g is not None else Interval.exact(0.0) * r.val for g in r.grad])
    return values, grads


def _free_of_z(th_lo: FloatArray, th_hi: FloatArray, ph_lo: FloatArray, ph_hi: FloatArray,
               box: ParamBox) -> npt.NDArray[np.bool_]:
    """Boxes where ``det V`` or some ``M_i`` has a proven strict sign."""
    values, grads = _on_boxes(th_lo, th_hi, ph_lo, ph_hi, box)
    c_th, c_ph = 0.5 * th_lo + 0.5 * th_hi, 0.5 * ph_lo + 0.5 * ph_hi
    centre = _at_points(c_th, c_ph, box)
    off_th = Interval(th_lo) - Interval(c_th)
    off_th = Interval(off_th.lo, (Interval(th_hi) - Interval(c_th)).hi)
    off_ph = Interval(ph_lo) - Interval(c_ph)
    off_ph = Interval(off_ph.lo, (Interval(ph_hi) - Interval(c_ph)).hi)
    free = np.zeros(np.shape(th_lo), dtype=bool)
    for row in range(4):
        mean_value = centre[row] + grads[row][0] * off_th + grads[row][1] * off_ph
        enc = values[row].intersect(mean_value)
        free |= (enc.lo > 0.0) | (enc.hi < 0.0)
    return free


def krawczyk(x_lo: FloatArray, x_hi: FloatArray, j: int, box: ParamBox
             ) -> tuple[npt.NDArray[np.bool_], FloatArray, FloatArray]:
    """One Krawczyk step for ``F_j = (det V, M_j)`` on boxes ``X`` (rows ``(theta, phi)``
    in units of pi, shape ``(2, n)``).

    Returns
    -------
    unique : ndarray of bool
        ``K(X) ⊂ int X`` and, on ``X``, ``K_j`` or ``C_j`` proven nonzero and both lateral
        cables of positive length: ``X`` holds exactly one point of ``Z``.
    k_lo, k_hi : ndarray, shape (2, n)
        ``K(X) ∩ X`` (holds every zero of ``F_j`` in ``X``).
    """
    values, grads = _on_boxes(x_lo[0], x_hi[0], x_lo[1], x_hi[1], box)
    c = 0.5 * x_lo + 0.5 * x_hi
    centre = _at_points(c[0], c[1], box)
    f_c = [centre[0], centre[1 + j]]
    jac = [grads[0], grads[1 + j]]  # jac[row][col]
    mid = np.array([[jac[r][k].mid for k in range(2)] for r in range(2)])  # (2, 2, n)
    det = mid[0, 0] * mid[1, 1] - mid[0, 1] * mid[1, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        y = np.array([[mid[1, 1], -mid[0, 1]], [-mid[1, 0], mid[0, 0]]]) / det
    y = np.where(np.isfinite(y), y, 0.0)
    offset = [Interval(x_lo[k]) - Interval(c[k]) for k in range(2)]
    offset = [Interval(offset[k].lo, (Interval(x_hi[k]) - Interval(c[k])).hi) for k in range(2)]
    k_lo, k_hi = np.empty_like(x_lo), np.empty_like(x_hi)
    inside = np.ones(x_lo.shape[1], dtype=bool)
    for r in range(2):
        term = Interval(c[r]) - (f_c[0] * Interval(y[r, 0]) + f_c[1] * Interval(y[r, 1]))
        for k in range(2):
            ident = 1.0 if r == k else 0.0
            m = Interval(ident) - (jac[0][k] * Interval(y[r, 0]) + jac[1][k] * Interval(y[r, 1]))
            term = term + m * offset[k]
        inside &= (term.lo > x_lo[r]) & (term.hi < x_hi[r])
        k_lo[r] = np.maximum(term.lo, x_lo[r])
        k_hi[r] = np.minimum(term.hi, x_hi[r])
    cofactor = [values[4 + j], values[7 + j]]
    nonzero = np.zeros_like(inside)
    for cf in cofactor:
        nonzero |= (cf.lo > 0.0) | (cf.hi < 0.0)
    lengths_ok = (values[10].lo > 0.0) & (values[11].lo > 0.0)
    return inside & nonzero & lengths_ok & np.isfinite(det) & (det != 0.0), k_lo, k_hi


@dataclass(frozen=True)
class CertifiedIndeterminate:
    """The proven indeterminate poses of a design (or of every design of a range).

    Attributes
    ----------
    tight : ndarray, shape (m, 4)
        ``theta_lo, theta_hi, phi_lo, phi_hi`` of a box holding exactly one point of ``Z``
        [units of pi].
    unique : ndarray, shape (m, 4)
        The Krawczyk box around it: no other point of ``Z`` lies in it [units of pi].
    unresolved : int
        Boxes of the torus neither proven free of ``Z`` nor inside a Krawczyk box (0 when
        the count is proven).
    candidates_failed : int
        Floating-point candidates no Krawczyk box was found for.
    seconds : float
    open_boxes : ndarray, shape (k, 4)
        The boxes of the torus the exclusion left open (neither free of ``Z`` nor inside a
        Krawczyk box) [units of pi]: with the tight boxes they hold every point of ``Z``
        (of every design of a range), proven or not.
    """

    tight: FloatArray
    unique: FloatArray
    unresolved: int
    candidates_failed: int
    seconds: float
    open_boxes: FloatArray
    @property
    def count(self) -> int:
        """Number of proven points of ``Z``."""
        return int(self.tight.shape[0])

    @property
    def proven(self) -> bool:
        """Whether ``Z`` has exactly :attr:`count` points (the rest of the torus is free)."""
        return self.unresolved == 0

    @property
    def widths_rad(self) -> FloatArray:
        """Largest side of each tight box [rad] (rounded up)."""
        side = np.maximum(self.tight[:, 1] - self.tight[:, 0], self.tight[:, 3] - self.tight[:, 2])
        return times_pi(side).hi

    def centres_rad(self) -> FloatArray:
        """Midpoints of the tight boxes ``(theta, phi)`` [rad], shape (m, 2) (rounded)."""
        return np.stack([0.5 * (self.tight[:, 0] + self.tight[:, 1]),
                         0.5 * (self.tight[:, 2] + self.tight[:, 3])], axis=1) * math.pi


def _prove_one(centre: FloatArray, box: ParamBox, width: float) -> tuple[FloatArray, FloatArray] | None:
    """Largest Krawczyk box about a candidate ``(theta, phi)`` [units of pi], then its
    contraction to ``width`` [units of pi]; ``None`` if no radius of :data:`_RADII` works."""
    for radius in _RADII:
        x_lo = np.stack([centre - radius] * 3, axis=1)  # three columns: j = 0, 1, 2
        x_hi = np.stack([centre + radius] * 3, axis=1)
        for j in range(3):
            ok, _, _ = krawczyk(x_lo[:, j:j + 1], x_hi[:, j:j + 1], j, box)
            if not ok[0]:
                continue
            unique = np.array([x_lo[0, j], x_hi[0, j], x_lo[1, j], x_hi[1, j]])
            lo, hi = x_lo[:, j:j + 1].copy(), x_hi[:, j:j + 1].copy()
            for _ in range(80):
                _, k_lo, k_hi = krawczyk(lo, hi, j, box)
                shrunk = (k_hi - k_lo).max() < 0.999 * (hi - lo).max()
                lo, hi = k_lo, k_hi
                if (hi - lo).max() <= width or not shrunk:
                    break
            tight = np.array([lo[0, 0], hi[0, 0], lo[1, 0], hi[1, 0]])
            return unique, tight
    return None


def _inside_any(th_lo: FloatArray, th_hi: FloatArray, ph_lo: FloatArray, ph_hi: FloatArray,
                unique: FloatArray) -> npt.NDArray[np.bool_]:
    """Boxes inside some uniqueness box, also across the seams (shifts by 2 in units of pi)."""
    out = np.zeros(th_lo.shape, dtype=bool)
    for u in unique:
        for s_th in (-2.0, 0.0, 2.0):
            for s_ph in (-2.0, 0.0, 2.0):
                out |= ((th_lo >= u[0] + s_th) & (th_hi <= u[1] + s_th)
                        & (ph_lo >= u[2] + s_ph) & (ph_hi <= u[3] + s_ph))
    return out


def certify_indeterminate(
    box: ParamBox,
    candidates: Sequence[tuple[float, float]],
    width_rad: float = TIGHT_WIDTH,
    root: int = 64,
    max_level: int = 14,
) -> CertifiedIndeterminate:
    """Prove the points of ``Z`` near ``candidates`` and that there are no others.

    Parameters
    ----------
    box : ParamBox
        A design, or a range of designs (each box then holds exactly one zero for every
        design of the range; the exclusion holds for all of them).
    candidates : sequence of (theta, phi)
        Floating-point indeterminate poses [rad] (e.g. :func:`tdesign.regions.indeterminate_poses`).
    width_rad : float
        Largest side of a tight box [rad].
    root, max_level : int
        Boxes per axis of the exclusion's start grid and its most halvings.

    Returns
    -------
    CertifiedIndeterminate
    """
    start = time.perf_counter()
    width = width_rad / PI_HI * (1.0 - 2.0**-40)  # in units of pi, so that pi * width <= width_rad
    uniques: list[FloatArray] = []
    tights: list[FloatArray] = []
    failed = 0
    for theta, phi in candidates:
        centre = np.array([theta / math.pi, phi / math.pi])
        if uniques and _inside_any(np.array([centre[0]]), np.array([centre[0]]), np.array([centre[1]]),
                                   np.array([centre[1]]), np.array(uniques))[0]:
            continue  # already proven: its uniqueness box holds this candidate's zero
        proof = _prove_one(centre, box, width)
        if proof is None:
            failed += 1
            continue
        # a new zero must not lie in a box proven before (it would be the same point)
        tight = proof[1]
        if uniques and _inside_any(np.array([tight[0]]), np.array([tight[1]]), np.array([tight[2]]),
                                   np.array([tight[3]]), np.array(uniques))[0]:
            continue
        uniques.append(proof[0])
        tights.append(tight)
    unique = np.array(uniques).reshape(-1, 4)
    step = 2.0 / root
    ix, iy = (a.ravel() for a in np.meshgrid(np.arange(root), np.arange(root), indexing="ij"))
    th0, ph0 = -1.0 + ix * step, -1.0 + iy * step
    unresolved = 0
    open_boxes = np.zeros((0, 4))
    for level in range(max_level + 1):
        th1, ph1 = th0 + step, ph0 + step
        covered = _inside_any(th0, th1, ph0, ph1, unique)
        rest = np.flatnonzero(~covered)
        free = _free_of_z(th0[rest], th1[rest], ph0[rest], ph1[rest], box)
        open_ = rest[~free]
        if open_.size == 0 or level == max_level or open_.size > _MAX_OPEN:
            unresolved = int(open_.size)
            open_boxes = np.stack([th0[open_], th1[open_], ph0[open_], ph1[open_]], axis=1)
            break
        step *= 0.5
        t, p = th0[open_], ph0[open_]
        th0 = np.concatenate([t, t + step, t, t + step])
        ph0 = np.concatenate([p, p, p + step, p + step])
    return CertifiedIndeterminate(np.array(tights).reshape(-1, 4), unique, unresolved, failed,
                                  time.perf_counter() - start, open_boxes)


def enclosing_boxes(result: CertifiedIndeterminate, near: Sequence[tuple[float, float]],
                    radius: float = 0.1, most: int = 200) -> list[tuple[float, ...]]:
    """Few boxes that together hold every point of ``Z`` a result encloses [units of pi]:
    its tight boxes, the bounding box of the open boxes within ``radius`` [rad] of each pose
    of ``near`` [rad], and the other open boxes one by one (at most ``most`` of them).

    Raises
    ------
    ValueError
        When more than ``most`` open boxes lie away from every pose of ``near``.
    """
    out = [tuple(float(v) for v in b) for b in result.tight]
    boxes = result.open_boxes
    left = np.ones(boxes.shape[0], dtype=bool)
    r = radius / math.pi
    for theta, phi in near:
        c = (theta / math.pi, phi / math.pi)
        # shift each open box by a multiple of 2 towards the pose (the torus)
        mid_th = 0.5 * (boxes[:, 0] + boxes[:, 1])
        mid_ph = 0.5 * (boxes[:, 2] + boxes[:, 3])
        s_th = 2.0 * np.round((c[0] - mid_th) / 2.0)
        s_ph = 2.0 * np.round((c[1] - mid_ph) / 2.0)
        close = left & (np.abs(mid_th + s_th - c[0]) <= r) & (np.abs(mid_ph + s_ph - c[1]) <= r)
        if close.any():
            out.append((float((boxes[close, 0] + s_th[close]).min()), float((boxes[close, 1] + s_th[close]).max()),
                        float((boxes[close, 2] + s_ph[close]).min()), float((boxes[close, 3] + s_ph[close]).max())))
            left &= ~close
    if left.sum() > most:
        raise ValueError(f"{int(left.sum())} boxes that may hold indeterminate poses lie away from every candidate")
    out += [tuple(float(v) for v in b) for b in boxes[left]]
    return out
