"""Certified feasible share of a two-module stack's 4-torus: proven inner and outer bounds.

The structure (the model guide, "Stacks"): module 2's load in body 1's frame is its weight
turned by ``-theta_1``, with no moment about ``P_2``, so module 2's feasibility depends on
``(theta_1, theta_2, phi_2)``; module 1 carries the fixed force ``(0, -(m_1 + m_2) g)`` and the
moment ``M = -m_2 g x_world(P_2 - P_1)``, which depends on ``(theta_1, theta_2, phi_2)`` too,
and its tensions are affine in ``M``: module 1 is feasible exactly for ``M`` in an interval
``I(theta_1, phi_1)``. The 4-torus is cut into boxes ``T x F x B`` (``T`` of ``theta_1``,
``F`` of ``phi_1``, ``B`` of ``(theta_2, phi_2)``, edges multiples of ``pi`` by dyadic
floats, so exact); per ``T``:

1. module 2's enclosures on each ``B`` (:func:`~tdesign.certified.loads.upper_rows`) with
   ``T``'s proven sine and cosine decide it on ``T x B`` and enclose ``M``;
2. module 1's enclosures on each ``T x F`` (:func:`~tdesign.certified.loads.lower_rows`) give
   an inner interval of ``M`` (every ``M`` in it is feasible at every pose of ``T x F``) and
   an outer one (no ``M`` outside it is feasible anywhere there): :func:`moment_bounds`;
3. :func:`~tdesign.certified.stack_kernel.count_rows` counts the proven and the possible
   boxes for every ``F`` and ``B`` at once.

A box where a module is singular (its ``D`` of both signs) is never proven feasible; module
1's outer interval there is the hull of both signs' (at ``D = 0`` a balance needs every
numerator zero). The counts are integers of finest cells; the shares are their quotients by
the number of cells, rounded outwards.

Refinement: the resolution grows level by level (:data:`LEVELS`) until the relative gap
``(outer - inner) / inner`` is below the precision, or the next level's work (estimated
before it runs) would exceed the budget. A level decides only inside what the last one left
open: the pairs ``T x B`` whose module 2 was proven infeasible, the boxes ``T x F`` where
module 1 holds no moment, and the boxes ``B`` infeasible at every ``theta_1`` have no children
(a box inside a proven infeasible one is infeasible). Each level's bounds are proven on their
own; the result keeps the best of each. For one module the single-module certification is
used and its areas divided by ``(2 pi)^2`` (outward).

Where the gap lives, and what closes it (s2): boxes decided as a whole close the bounds at
first order in the box size, and two bands carry nearly all of the gap, module 2's undecided
pairs (its feasibility boundary in ``(theta_1, theta_2, phi_2)``, set mostly by the size of
``B``) and module 1's boxes ``T x F`` (its inner and outer moment intervals differ by the
variation of its limits over the box). Two steps work on them without more pairs:

- module 2 on an undecided pair is decided again by the centred form of each constraint
  ``sin(theta_1) P_i + cos(theta_1) Q_i - t D`` about ``B``'s centre (the slopes of ``P``,
  ``Q``, ``D`` over ``B`` combined before they are bounded, so their cancellation is kept),
  and the pair weighs the parts of ``B``, bisected up to ``depth`` times, that this form
  proves (:func:`~tdesign.certified.stack_kernel.count_row`);
- module 1 is decided on ``k_t x k_f`` parts of each box ``T x F`` from the box's mean-value
  data (:mod:`~tdesign.certified.moment_kernel`): a part of ``T`` has the moments of
  ``T x B`` and fewer poses, so each part counts against the pair's moment interval as a box
  of its own.

On s2 the gap of the level 2048 x 2048 x 512 falls from 0.154 (boxes as a whole) to 0.045
(``depth`` 3, parts 2 x 4); the bench gives its time.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from tdesign.certified.interval import Interval
from tdesign.certified.loads import enclose_slopes, lower_ratios, upper_rows, weights
from tdesign.certified.trig import PI, cos_sin_pi_box, times_pi
from tdesign.errors import InputError
from tdesign.stack.model import Stack

__all__ = ["CertifiedStack", "certified_stack", "grid_share_error", "moment_bounds"]

FloatArray = npt.NDArray[np.float64]

#: Bins of the moment axis per unit of the largest moment (the kernel's end rounding).
MOMENT_BINS = 1 << 14
#: Resolutions tried, ``(n_theta1, n_phi1, n_2, depth, k_t, k_f)``: ``n_2^2`` boxes of
#: ``(theta_2, phi_2)``; module 2's undecided pairs weighed by parts of ``B`` bisected up to
#: ``depth`` times; module 1 decided on ``k_t x k_f`` parts of each box ``T x F``.
LEVELS: tuple[tuple[int, int, int, int, int, int], ...] = (
    (32, 32, 32, 0, 1, 1), (64, 64, 64, 0, 1, 1), (128, 128, 128, 0, 1, 1), (256, 256, 256, 0, 1, 1),
    (512, 512, 512, 0, 1, 1), (2048, 2048, 512, 3, 2, 4), (4096, 4096, 512, 3, 2, 4), (4096, 4096, 1024, 3, 2, 4),
)
#: Cost of enclosing one box (module 1 or 2) in units of one pair of the compiled count
#: (measured: about 4 us a box, 0.2 us a pair, on 2 cores).
WORK_PER_BOX = 20.0
#: Work of one undecided pair per bisection of its parts (about that many parts decided).
PART_WORK = 8.0
#: Work of one part of module 1's boxes (about a tenth of a box enclosed afresh).
PART_WORK_1 = 2.0
#: Default work budget: no level starts whose work (estimated before it runs) would take the
#: total past it (for s2 the levels up to 2048 x 2048 x 512, about 3e8 done). Counted, not timed,
#: so the result is the same on every machine; the time is in the bench.
DEFAULT_WORK = 4.0e8


@dataclass(frozen=True)
class CertifiedStack:
    """Proven bounds of the feasible share of a stack's 2N-torus.

    Attributes
    ----------
    stack : Stack
    inner_fraction, outer_fraction : float
        Shares of the 2N-torus proven feasible and not proven infeasible [1].
    resolution : tuple of int
        The last level: boxes per axis ``(theta_1, phi_1, theta_2 = phi_2)``, the bisections
        of module 2's undecided pairs, module 1's parts per box along ``theta_1`` and ``phi_1``
        (:data:`LEVELS`).
    history : tuple of dict
        Per level: resolution, bounds and wall time.
    precision : float
        Target relative gap.
    seconds : float
        Wall time [s].
    """

    stack: Stack
    inner_fraction: float
    outer_fraction: float
    resolution: tuple[int, ...]
    history: tuple[dict[str, Any], ...]
    precision: float
    seconds: float

    @property
    def relative_gap(self) -> float:
        """``(outer - inner) / inner`` (inf when nothing is proven)."""
        if self.inner_fraction <= 0.0:
            return math.inf
        return (self.outer_fraction - self.inner_fraction) / self.inner_fraction

    @property
    def inner_rad(self) -> float:
        """Proven lower bound of the feasible volume [rad^(2N)]."""
        return float((Interval(self.inner_fraction) * _torus_volume(2 * self.stack.n_modules)).lo)

    @property
    def outer_rad(self) -> float:
        """Proven upper bound of the feasible volume [rad^(2N)]."""
        return float((Interval(self.outer_fraction) * _torus_volume(2 * self.stack.n_modules)).hi)

    def to_dict(self) -> dict[str, Any]:
        """The JSON keys of ``tdesign workspace STACK --certified`` (shares [1], time [s])."""
        return {
            "certified_inner_fraction": self.inner_fraction,
            "certified_outer_fraction": self.outer_fraction,
            "certified_relative_gap": self.relative_gap,
            "certified_inner_rad": self.inner_rad,
            "certified_outer_rad": self.outer_rad,
            "certified_resolution": list(self.resolution),
            "certified_levels": [dict(h) for h in self.history],
            "precision": self.precision,
            "certified_seconds": self.seconds,
        }


def _torus_volume(dims: int) -> Interval:
    """Enclosure of ``(2 pi)^dims`` [rad^dims]."""
    side = PI * 2.0
    out = Interval(1.0)
    for _ in range(dims):
        out = out * side
    return out


def _edges(n: int) -> tuple[FloatArray, FloatArray]:
    """Edges of ``n`` equal boxes of ``[-1, 1)`` (units of pi; exact for a power of two)."""
    e = -1.0 + np.arange(n + 1) * (2.0 / n)
    return np.asarray(e[:-1]), np.asarray(e[1:])


def _half_line(e0: FloatArray, gamma: FloatArray, inner: bool) -> tuple[FloatArray, FloatArray]:
    """``{M : e0 + M gamma >= 0}`` as ``[lo, hi]`` (``lo > hi`` empty), the ends rounded
    inwards (``inner``) or outwards."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # an overflow is a correct infinity
        r = -e0 / np.where(gamma == 0.0, 1.0, gamma)
    towards_lo = np.nextafter(r, np.inf if inner else -np.inf)  # a lower end
    towards_hi = np.nextafter(r, -np.inf if inner else np.inf)  # an upper end
    lo = np.where(gamma > 0.0, towards_lo, -np.inf)
    hi = np.where(gamma < 0.0, towards_hi, np.inf)
    empty = (gamma == 0.0) & (e0 < 0.0)
    return np.where(empty, np.inf, lo), np.where(empty, -np.inf, hi)


def moment_bounds(lo: FloatArray, hi: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Module 1's inner and outer intervals of moments from :func:`~tdesign.certified.loads.lower_ratios`.

    Parameters
    ----------
    lo, hi : ndarray, shape (19, ...) or (10, ...)
        Enclosures of ``D``, ``a_i``, ``b_i``, ``J_i`` on boxes of ``(theta_1, phi_1)``, and
        (19 rows) of the tight moments ``a_i / J_i``, ``-b_i / J_i`` and the natural
        extensions of ``J_i`` (the ratios are used where those have one strict sign).

    Returns
    -------
    in_lo, in_hi, out_lo, out_hi : ndarray
        Every ``M`` [N m] in ``[in_lo, in_hi]`` is feasible at every pose of the box; no
        ``M`` outside ``[out_lo, out_hi]`` is feasible at any (``lo > hi``: empty).

    Notes
    -----
    With ``s = sgn D`` the conditions are ``e + M c >= 0`` for ``(e, c) = (s a_i, -s J_i)``
    and ``(s b_i, s J_i)``. Over intervals ``[e] x [c]`` it holds for every member when
    ``e_lo + M c_lo >= 0`` and ``e_lo + M c_hi >= 0`` (``min(M c_lo, M c_hi)`` is the least
    of ``M c``), and for some member only if ``e_hi + M c_lo >= 0`` or ``e_hi + M c_hi >= 0``:
    the larger half-line when ``c`` has one sign, every ``M`` otherwise. Where ``c`` has one
    sign the tight moment ``-e / c`` enclosed as one function (its mean-value form keeps the
    dependence of ``e`` and ``c`` on the pose) gives a second inner and outer half-line:
    the hull of the two inner ones is inner, the intersection of the outer ones outer. Where
    ``D`` takes both signs nothing is inner and the outer interval is the hull of both signs'.
    """
    d_lo, d_hi = lo[0], hi[0]
    shape = d_lo.shape
    ratios = lo.shape[0] >= 19
    sides: dict[float, tuple[FloatArray, FloatArray, FloatArray, FloatArray]] = {}
    for s in (1.0, -1.0):
        i_lo, i_hi = np.full(shape, -np.inf), np.full(shape, np.inf)
        o_lo, o_hi = np.full(shape, -np.inf), np.full(shape, np.inf)
        for i in range(3):
            a = (lo[1 + i], hi[1 + i]) if s > 0 else (-hi[1 + i], -lo[1 + i])
            b = (lo[4 + i], hi[4 + i]) if s > 0 else (-hi[4 + i], -lo[4 + i])
            j = (lo[7 + i], hi[7 + i]) if s > 0 else (-hi[7 + i], -lo[7 + i])
            valid = ((lo[16 + i] > 0.0) | (hi[16 + i] < 0.0)) if ratios else np.zeros(shape, dtype=bool)
            if ratios:  # a quotient is NaN where its denominator's enclosure (box or centre) reached 0
                valid &= np.isfinite(lo[10 + i]) & np.isfinite(hi[10 + i]) & np.isfinite(lo[13 + i]) \
                    & np.isfinite(hi[13 + i])
            for e, c, row in ((a, (-j[1], -j[0]), 10 + i), (b, j, 13 + i)):
                # this constraint's inner interval, from [e] and [c] ...
                c_lo, c_hi = np.full(shape, -np.inf), np.full(shape, np.inf)
                for gamma in c:
                    h_lo, h_hi = _half_line(e[0], gamma, inner=True)
                    c_lo, c_hi = np.maximum(c_lo, h_lo), np.minimum(c_hi, h_hi)
                one_sign = (c[0] > 0.0) | (c[1] < 0.0)
                l1, u1 = _half_line(e[1], c[0], inner=False)
                l2, u2 = _half_line(e[1], c[1], inner=False)
                o_lo = np.maximum(o_lo, np.where(one_sign, np.minimum(l1, l2), -np.inf))
                o_hi = np.minimum(o_hi, np.where(one_sign, np.maximum(u1, u2), np.inf))
                if ratios:
                    # ... and from the tight moment enclosed as one function (M >= it where
                    # c > 0, M <= it where c < 0): the hull of both inner intervals is inner,
                    # the intersection of both outer ones outer
                    r_lo, r_hi = lo[row], hi[row]
                    up, down = valid & (c[0] > 0.0), valid & (c[1] < 0.0)
                    c_lo = np.where(up, np.minimum(c_lo, r_hi), c_lo)
                    c_hi = np.where(down, np.maximum(c_hi, r_lo), c_hi)
                    o_lo = np.where(up, np.maximum(o_lo, r_lo), o_lo)
                    o_hi = np.where(down, np.minimum(o_hi, r_hi), o_hi)
                i_lo, i_hi = np.maximum(i_lo, c_lo), np.minimum(i_hi, c_hi)
        sides[s] = (i_lo, i_hi, o_lo, o_hi)
    pos, neg = d_lo > 0.0, d_hi < 0.0
    p, n = sides[1.0], sides[-1.0]
    in_lo = np.where(pos, p[0], np.where(neg, n[0], np.inf))
    in_hi = np.where(pos, p[1], np.where(neg, n[1], -np.inf))
    p_ok, n_ok = p[2] <= p[3], n[2] <= n[3]
    hull_lo = np.where(p_ok & n_ok, np.minimum(p[2], n[2]), np.where(p_ok, p[2], n[2]))
    hull_hi = np.where(p_ok & n_ok, np.maximum(p[3], n[3]), np.where(p_ok, p[3], n[3]))
    out_lo = np.where(pos, p[2], np.where(neg, n[2], hull_lo))
    out_hi = np.where(pos, p[3], np.where(neg, n[3], hull_hi))
    return in_lo, in_hi, out_lo, out_hi


@dataclass(frozen=True)
class _Level:
    """What a level proved that the next, finer one reuses (each of its boxes lies in one
    box of this level, so what is proven infeasible here is there).

    Attributes
    ----------
    n1, nf, n2 : int
        Boxes per axis of ``theta_1``, ``phi_1`` and ``(theta_2, phi_2)``.
    codes : ndarray of int64, shape (m,)
        The boxes ``B`` kept, ``i n2 + j`` (the others are proven infeasible for module 2 at
        every ``theta_1``).
    upper : ndarray, shape (2, 9, m)
        Module 2's enclosures on them.
    row_ptr : ndarray of int64, shape (n1 + 1,)
        Row ``t``'s pairs are ``pairs[row_ptr[t]:row_ptr[t + 1]]``.
    pairs : ndarray of int32
        Indices into ``codes`` of the boxes ``B`` decided with each ``T`` (every other pair
        is proven infeasible for module 2).
    status : ndarray of uint8
        Module 2 on each pair (0 proven infeasible, 1 proven feasible, 2 undecided).
    held : ndarray of bool, shape (n1, nf)
        Module 1's outer interval on ``T x F`` is not empty.
    seconds, sizes : tuple
        Wall time [s] and count of its three parts: module 2's enclosures (boxes ``B``
        enclosed), module 1's (boxes ``T x F``) and the pairs (the compiled count).
    """

    n1: int
    nf: int
    n2: int
    codes: npt.NDArray[np.int64]
    upper: FloatArray
    row_ptr: npt.NDArray[np.int64]
    pairs: npt.NDArray[np.int32]
    status: npt.NDArray[np.uint8]
    held: npt.NDArray[np.bool_]
    seconds: tuple[float, float, float] = (0.0, 0.0, 0.0)
    sizes: tuple[int, int, int] = (0, 0, 0)

    def next_work(self, n1: int, nf: int, n2: int, depth: int = 0, parts: tuple[int, int] = (1, 1)) -> float:
        """Work of the next level at this resolution (:data:`WORK_PER_BOX` per box enclosed,
        1 per pair, :data:`PART_WORK` per undecided pair and bisection, :data:`PART_WORK_1`
        per part of module 1's boxes), known before it
        runs: the children of what this level left open, exactly, and their undecided pairs
        estimated as this level's times ``r_1 r_2`` (a boundary band, refined ``r`` times
        along each axis)."""
        r1, rf, r2 = n1 // self.n1, nf // self.nf, n2 // self.n2
        keep = self.status != 0
        used = np.zeros(self.codes.size, dtype=bool)
        used[self.pairs[keep]] = True
        boxes = (int(used.sum()) * r2 * r2 if r2 > 1 else 0) + int(self.held.sum()) * r1 * rf
        undecided = int((self.status == 2).sum()) * r1 * r2
        part_work = PART_WORK * depth * undecided + PART_WORK_1 * parts[0] * parts[1] * int(self.held.sum()) * r1 * rf
        return float(WORK_PER_BOX * boxes + int(keep.sum()) * r1 * r2 * r2 + part_work)

    @property
    def work(self) -> float:
        """Work of this level (as :meth:`next_work`)."""
        return float(WORK_PER_BOX * (self.sizes[0] + self.sizes[1]) + self.sizes[2])


def _children(prev: _Level, n1: int, n2: int) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64],
                                                       npt.NDArray[np.int64], npt.NDArray[np.int32]]:
    """The pairs of the next level inside the last level's pairs not proven infeasible.

    Returns the parents' indices of the new boxes ``B`` (with ``r^2`` children each, in
    order), their codes, the new ``row_ptr`` and ``pairs``.
    """
    from tdesign.certified.stack_kernel import expand_pairs

    r1, r2 = n1 // prev.n1, n2 // prev.n2
    rr = r2 * r2
    keep = prev.status != 0
    used = np.zeros(prev.codes.size, dtype=bool)
    used[prev.pairs[keep]] = True
    parents = np.flatnonzero(used)
    rank = (np.cumsum(used) - 1).astype(np.int32)
    px, py = prev.codes[parents] // prev.n2, prev.codes[parents] % prev.n2
    dx, dy = (a.ravel() for a in np.meshgrid(np.arange(r2), np.arange(r2), indexing="ij"))
    codes = ((px[:, None] * r2 + dx) * n2 + py[:, None] * r2 + dy).ravel()
    row_ptr = np.zeros(n1 + 1, dtype=np.int64)
    pairs = np.empty(int(keep.sum()) * r1 * rr, dtype=np.int32)
    expand_pairs(prev.row_ptr, prev.pairs, prev.status, rank, r1, rr, row_ptr, pairs)
    return parents, codes, row_ptr, pairs


#: Boxes enclosed at once (bounds the memory of the interval temporaries).
CHUNK = 1 << 16


def _enclose_upper(design: Any, weight: Interval, th_lo: FloatArray, th_hi: FloatArray, ph_lo: FloatArray,
                   ph_hi: FloatArray) -> FloatArray:
    """Module 2's rows on boxes ``B`` as the kernel reads them: shape (2, ROWS, n), the box
    enclosures of :func:`~tdesign.certified.loads.upper_rows`, then the centre enclosures and
    slopes of its first seven (:data:`~tdesign.certified.stack_kernel.CENTRE`)."""
    from tdesign.certified.stack_kernel import CENTRE, ROWS

    out = np.empty((2, ROWS, th_lo.size))

    def work(part: slice) -> None:
        lo, hi, c_lo, c_hi, g_lo, g_hi = enclose_slopes(
            lambda ct, st, cp, sp: upper_rows(ct, st, cp, sp, design, weight),
            th_lo[part], th_hi[part], ph_lo[part], ph_hi[part])
        for end, (box, centre, grad) in enumerate(((lo, c_lo, g_lo), (hi, c_hi, g_hi))):
            out[end, :CENTRE, part] = box
            out[end, CENTRE:CENTRE + 7, part] = centre[:7]
            out[end, CENTRE + 7:, part] = grad[:7].reshape(14, -1)

    _chunked(work, th_lo.size)
    return out


def _chunked(work: Callable[[slice], None], n: int) -> None:
    """``work`` on every chunk of :data:`CHUNK` of ``n`` items, on the kernels' threads (numpy
    and the compiled kernels release the GIL; each chunk writes its own slice)."""
    from concurrent.futures import ThreadPoolExecutor

    from tdesign.kernels import kernel_threads

    parts = [slice(i, min(n, i + CHUNK)) for i in range(0, n, CHUNK)]
    threads = min(kernel_threads(), len(parts))
    if threads <= 1:
        for part in parts:
            work(part)
        return
    with ThreadPoolExecutor(threads) as pool:
        list(pool.map(work, parts))


def _part_offsets(n2: int, depth: int) -> FloatArray:
    """``offsets[L, i]``: enclosure [rad] of part ``i`` of ``2^L`` of a side of a box ``B``
    (side ``2 pi / n2``) as an offset from the side's centre (shape (depth + 1, 2^depth, 2))."""
    out = np.zeros((depth + 1, 1 << depth, 2))
    side = 2.0 / n2  # units of pi; every end below is exact (dyadic)
    for lev in range(depth + 1):
        k = 1 << lev
        i = np.arange(k)
        off = times_pi(-0.5 * side + i * (side / k), -0.5 * side + (i + 1) * (side / k))
        out[lev, :k, 0], out[lev, :k, 1] = off.lo, off.hi
    return out


def _module1(design: Any, force: Interval, n1: int, nf: int, todo: npt.NDArray[np.bool_], parts: tuple[int, int]
             ) -> tuple[npt.NDArray[np.int64], tuple[FloatArray, FloatArray, FloatArray, FloatArray]]:
    """Module 1's inner and outer moment intervals on the ``kt x kf`` parts of the boxes
    ``T x F`` marked ``todo`` (``n1 nf``, ``T`` major), row by row: row ``t``'s are
    ``[f_ptr[t]:f_ptr[t + 1]]`` of the four arrays (:func:`~tdesign.certified.moment_kernel.part_moment_bounds`)."""
    from tdesign.certified.moment_kernel import part_moment_bounds

    kt, kf = parts
    t_lo, t_hi = _edges(n1)
    f_lo, f_hi = _edges(nf)
    idx = np.flatnonzero(todo)
    tt, ff = idx // nf, idx % nf
    f_ptr = np.zeros(n1 + 1, dtype=np.int64)
    f_ptr[1:] = np.cumsum(np.bincount(tt, minlength=n1)) * (kt * kf)
    off_t = _part_offsets(n1, kt.bit_length() - 1)[-1, :kt]
    off_f = _part_offsets(nf, kf.bit_length() - 1)[-1, :kf]
    out = tuple(np.empty((idx.size, kt * kf)) for _ in range(4))

    def work(part: slice) -> None:
        rows = enclose_slopes(lambda ct, st, cp, sp: lower_ratios(ct, st, cp, sp, design, force),
                              t_lo[tt[part]], t_hi[tt[part]], f_lo[ff[part]], f_hi[ff[part]])
        part_moment_bounds(*rows, off_t, off_f, *(o[part] for o in out))

    _chunked(work, idx.size)
    return f_ptr, tuple(o.ravel() for o in out)  # type: ignore[return-value]


def _level(stack: Stack, n1: int, nf: int, n2: int, prev: _Level | None = None, depth: int = 0,
           parts: tuple[int, int] = (1, 1)) -> tuple[int, int, int, _Level]:
    """Proven and possible counts of cells at one resolution, the cell count and what the
    next level reuses (``prev``: the last level, each of its counts per axis dividing these;
    ``depth``: module 2's undecided pairs are weighed by parts of ``B`` bisected up to
    ``depth`` times; ``parts``: module 1 is decided on ``kt x kf`` equal parts of each box
    ``T x F``, powers of two; a cell is ``1 / (4^depth kt kf)`` of a box)."""
    from tdesign.certified.stack_kernel import count_rows

    if prev is not None and (n1 % prev.n1 or nf % prev.nf or n2 % prev.n2):
        prev = None  # not nested in the last level's boxes: nothing to reuse
    d1, d2 = stack.modules
    w2 = weights((d2.mass,), d2.g)
    force = weights((d1.mass, d2.mass), d1.g)
    t_lo, t_hi = _edges(n1)
    b_lo, b_hi = _edges(n2)
    clock = time.perf_counter()
    seconds = {"upper": 0.0, "lower": 0.0, "pairs": 0.0}
    if prev is None:
        codes = np.arange(n2 * n2, dtype=np.int64)
        row_ptr = np.arange(n1 + 1, dtype=np.int64) * codes.size
        pairs = np.tile(np.arange(codes.size, dtype=np.int32), n1)
        upper = None
    else:
        parents, codes, row_ptr, pairs = _children(prev, n1, n2)
        upper = np.ascontiguousarray(prev.upper[:, :, parents]) if n2 == prev.n2 else None
    upper_new = upper is None
    seconds["pairs"] += time.perf_counter() - clock
    clock = time.perf_counter()
    if upper is None:
        ix, iy = codes // n2, codes % n2
        upper = _enclose_upper(d2, w2, b_lo[ix], b_hi[ix], b_lo[iy], b_hi[iy])
    seconds["upper"] = time.perf_counter() - clock
    clock = time.perf_counter()
    # boxes T x F of module 1: those whose parent held some moment, each in kt x kf parts
    tt, ff = (a.ravel() for a in np.meshgrid(np.arange(n1), np.arange(nf), indexing="ij"))
    todo = np.ones(n1 * nf, dtype=bool) if prev is None else \
        prev.held[tt // (n1 // prev.n1), ff // (nf // prev.nf)]
    f_ptr, m1 = _module1(d1, force, n1, nf, todo, parts)
    held = np.zeros(n1 * nf, dtype=bool)
    held[todo] = (m1[2] <= m1[3]).reshape(-1, parts[0] * parts[1]).any(axis=1)
    seconds["lower"] = time.perf_counter() - clock
    clock = time.perf_counter()
    cos_t, sin_t = cos_sin_pi_box(t_lo, t_hi)
    t_min, t_max = float(d2.t_min), float(d2.t_max)
    status = np.zeros(pairs.size, dtype=np.uint8)
    seconds["pairs"] += time.perf_counter() - clock
    clock = time.perf_counter()
    offsets = _part_offsets(n2, depth)
    m_max = 1.01 * float(w2.hi) * float(d2.l0 + d2.h1 + d2.h0)  # bins only: any increasing edges do
    edges = np.concatenate([[-np.inf], np.linspace(-m_max, m_max, MOMENT_BINS + 1), [np.inf]])
    inner = np.zeros(n1, dtype=np.int64)
    outer = np.zeros(n1, dtype=np.int64)
    count_rows(sin_t.lo, sin_t.hi, cos_t.lo, cos_t.hi, upper, row_ptr, pairs, status, offsets, depth,
               t_min, t_max, float(w2.lo), float(w2.hi), edges, f_ptr, *m1, inner, outer)
    seconds["pairs"] += time.perf_counter() - clock
    n_parts = parts[0] * parts[1]
    undecided = int((status == 2).sum())  # those left undecided by their parts too
    state = _Level(n1, nf, n2, codes, upper, row_ptr, pairs, status, held.reshape(n1, nf),
                   (seconds["upper"], seconds["lower"], seconds["pairs"]),
                   (codes.size if upper_new else 0, int(todo.sum()),
                    pairs.size + int(undecided * PART_WORK * depth + todo.sum() * n_parts * PART_WORK_1)))
    return int(inner.sum()), int(outer.sum()), n1 * nf * n_parts * n2 * n2 * (1 << (2 * depth)), state


def _share(count: int, cells: int, up: bool) -> float:
    """``count / cells`` rounded outwards (Python's int division is correctly rounded)."""
    q = count / cells
    return float(np.nextafter(q, np.inf if up else -np.inf)) if count else 0.0


def certified_stack(stack: Stack, precision: float = 5e-2, work: float | None = None,
                    levels: tuple[tuple[int, ...], ...] = LEVELS) -> CertifiedStack:
    """Prove inner and outer bounds of a stack's feasible share of its 2N-torus.

    Parameters
    ----------
    stack : Stack
        One or two modules.
    precision : float
        Target relative gap ``(outer - inner) / inner``; refinement stops there.
    work : float, optional
        No level is started whose work (boxes enclosed times :data:`WORK_PER_BOX` plus pairs
        counted, known before it runs) would take the total past it; default
        :data:`DEFAULT_WORK`. The first level always runs.
    levels : tuple of (int, int, int) or (int, int, int, int)
        Resolutions ``(n_theta1, n_phi1, n_2[, depth])`` to try in turn, powers of two
        (default :data:`LEVELS`; ``depth`` 0 when left out).

    Returns
    -------
    CertifiedStack
    """
    from tdesign.certified import certified_workspace, check_precision

    check_precision(precision)
    budget = DEFAULT_WORK if work is None else float(work)
    if stack.n_modules > 2:
        raise InputError("stack", f"a certified share needs one or two modules, got {stack.n_modules}")
    start = time.perf_counter()
    if stack.n_modules == 1:
        cert = certified_workspace(stack.modules[0], precision)
        w = cert.workspace
        area = _torus_volume(2)  # divisions correctly rounded, then one step outwards
        inner = max(float(np.nextafter(w.inner_rad2 / float(area.hi), -np.inf)), 0.0)
        outer = float(np.nextafter(w.outer_rad2 / float(area.lo), np.inf))
        seconds = time.perf_counter() - start
        hist = ({"levels": w.levels, "inner_fraction": inner, "outer_fraction": outer, "seconds": seconds},)
        return CertifiedStack(stack, inner, outer, (), hist, float(precision), seconds)
    _level(stack, 2, 2, 2, None, 1)  # compiles the kernel (or loads it from the cache) outside the timed levels
    history: list[dict[str, Any]] = []
    inner = 0.0
    outer = 1.0
    resolution: tuple[int, ...] = ()
    last = 0.0
    done = 0.0
    prev: _Level | None = None
    for n1, nf, n2, *rest in levels:
        depth = int(rest[0]) if rest else 0
        parts = (int(rest[1]), int(rest[2])) if len(rest) > 1 else (1, 1)
        if prev is not None and done + prev.next_work(n1, nf, n2, depth, parts) > budget:
            break
        t0 = time.perf_counter()
        c_in, c_out, cells, prev = _level(stack, n1, nf, n2, prev, depth, parts)
        last = time.perf_counter() - t0
        done += prev.work
        inner = max(inner, _share(c_in, cells, up=False))
        outer = min(outer, _share(c_out, cells, up=True))
        resolution = (n1, nf, n2, depth, *parts)
        history.append({"resolution": list(resolution), "inner_fraction": inner, "outer_fraction": outer,
                        "work": prev.work, "seconds": last})
        if inner > 0.0 and (outer - inner) <= precision * inner:
            break
    return CertifiedStack(stack, inner, outer, resolution, tuple(history), float(precision),
                          time.perf_counter() - start)


def grid_share_error(stack: Stack, n: int) -> tuple[float, float]:
    """A two-module stack's ``n^4`` cell-centred grid share and its discretisation error [1].

    The error is the share of boundary cells (a cell whose neighbour along any of the four
    axes, across the seams, differs from it): only such a cell can be partly feasible, so
    the true share lies within it of the grid's when the grid resolves the boundary.
    """
    from tdesign.stack.workspace import two_module_grid

    g = two_module_grid(stack, n)
    m = g.moment[:, None, :]
    feasible = (g.upper_feasible[:, None, :] & (g.low[:, :, None] <= m) & (m <= g.high[:, :, None])).reshape(n, n, n, n)
    edge = np.zeros(feasible.shape, dtype=bool)
    for axis in range(4):
        for shift in (1, -1):
            edge |= feasible != np.roll(feasible, shift, axis=axis)
    return g.feasible_count / n**4, float(edge.mean())
