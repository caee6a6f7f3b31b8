"""Branch and prune on the torus: boxes proven inside, proven outside, or split.

The torus ``[-pi, pi)^2`` starts as ``root x root`` boxes. On every level each box's
enclosure (:func:`~tdesign.certified.enclosure.enclose`) decides it:

inside
    ``D`` has one strict sign on the box and every ``A_i sgn D >= 0``, ``B_i sgn D <= 0``
    holds on all of it: every pose is feasible (for every design of the range).
outside
    no pose with ``D >= 0`` is feasible (some ``A_i < 0`` or ``B_i > 0`` on the whole box,
    or ``D < 0`` there) and no pose with ``D <= 0`` is (some ``A_j > 0`` or ``B_j < 0``, or
    ``D > 0``). At ``D = 0`` a strict sign of ``A_i = B_i = L_i Nt_i`` means ``N_i != 0``:
    no tension balances. So a box across a singular curve is excluded where the tensions
    ``t ~ N / D`` leave the bounds on both sides, e.g. where the ``N_i`` have mixed signs,
    even when no single cable decides it.
undecided
    split into four, down to ``max_level`` levels.

Boxes around the workspace boundary, around singular curves where the workspace touches
them and around indeterminate poses stay undecided. On the last level the affine bound of
each undecided box with a strict sign of ``D`` certifies part of it: the convex polygon
where every lower affine bound is non-negative is proven feasible, the polygon where every
upper bound is non-negative contains the feasible part (:mod:`~tdesign.certified.polygon`).
Since the affine bound's error is quadratic in the box size, the gap between the inner and
the outer area shrinks like ``h^2`` rather than ``h``. Both areas are proven
(:mod:`~tdesign.certified.polygon`): the inner one clips the largest float square inside the
true box (whose half-side is ``pi`` times an exact float) and accepts the candidate polygon
only when a check in outward-rounded arithmetic shows it convex and inside the region; the
outer one is the smallest float square around the true box minus proven lower bounds of
the convex pieces of the complement. Box areas and their sums are rounded outwards too.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from tdesign.certified.enclosure import Enclosure, ParamBox, enclose
from tdesign.certified.polygon import Line, _round_down, _round_up, complement_area_lower, region_area_lower
from tdesign.certified.trig import PI_HI, PI_LO
from tdesign.display import Shown
from tdesign.errors import InputError

__all__ = ["INSIDE", "OUTSIDE", "UNDECIDED", "BoxSet", "CertifiedWorkspace", "certify", "decide"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
BoolArray = npt.NDArray[np.bool_]

OUTSIDE, INSIDE, UNDECIDED = 0, 1, 2
_CHUNK = 1 << 14
#: For one design, the affine refinement starts once the undecided area is below this many
#: times the target gap (before, every undecided box is split anyway).
_TRIGGER = 30.0
#: A box whose pose part of the affine error is below this share of its design part is not split.
_DESIGN_LIMITED = 0.1
_FIELDS = ("lo", "hi", "centre_lo", "centre_hi", "slope", "error", "design_error", "centre", "robust_error",
           "design_shift")


@dataclass(frozen=True)
class BoxSet:
    """The leaves of the subdivision, in integer units of the finest level.

    Box ``k`` is ``[-pi + x0 u, -pi + (x0 + size) u] x [-pi + y0 u, ...]`` with
    ``u = 2 pi / units`` [rad].

    Attributes
    ----------
    x0, y0, size : ndarray of int64, shape (m,)
    status : ndarray of int8, shape (m,)
        :data:`OUTSIDE`, :data:`INSIDE` or :data:`UNDECIDED`.
    inner_part, outer_part : ndarray, shape (m,)
        Area of a box proven feasible, and area not proven infeasible [rad^2]: the whole
        box or 0 for decided boxes, the affine polygons for refined undecided ones.
    units : int
        Finest cells per axis.
    inner_sides : ndarray of int64, shape (m,)
        Sides of the box the proven-feasible part reaches (bits of
        :data:`~tdesign.certified.polygon.SIDE_BITS`: theta low, theta high, phi low, phi
        high): all four for inside boxes, none for outside ones.
    robust_outer_part : ndarray, shape (m,)
        For a design range, the area of a box not proven infeasible for some build (an
        outer bound of the robust set, feasible for every build) [rad^2]; ``outer_part``
        for one design.
    """

    x0: IntArray
    y0: IntArray
    size: IntArray
    status: npt.NDArray[np.int8]
    inner_part: FloatArray
    outer_part: FloatArray
    units: int
    inner_sides: IntArray
    robust_outer_part: FloatArray

    @property
    def unit(self) -> float:
        """Side of a finest cell [rad]."""
        return 2.0 * math.pi / self.units

    def edges_pi(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``theta_lo, theta_hi, phi_lo, phi_hi`` of every box in units of pi (exact) [-]."""
        step = 2.0 / self.units
        th = np.asarray(-1.0 + self.x0 * step, dtype=float)
        ph = np.asarray(-1.0 + self.y0 * step, dtype=float)
        return th, np.asarray(th + self.size * step), ph, np.asarray(ph + self.size * step)

    def edges(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``theta_lo, theta_hi, phi_lo, phi_hi`` of every box [rad] (rounded: for drawing
        and sampling; the proofs use :meth:`edges_pi`)."""
        u = self.unit
        th = np.asarray(-math.pi + self.x0 * u, dtype=float)
        ph = np.asarray(-math.pi + self.y0 * u, dtype=float)
        return th, np.asarray(th + self.size * u), ph, np.asarray(ph + self.size * u)

    def select(self, mask: BoolArray) -> BoxSet:
        """The boxes where ``mask`` holds."""
        return BoxSet(self.x0[mask], self.y0[mask], self.size[mask], self.status[mask],
                      self.inner_part[mask], self.outer_part[mask], self.units, self.inner_sides[mask],
                      self.robust_outer_part[mask])

    def contains(self, theta: npt.ArrayLike, phi: npt.ArrayLike) -> npt.NDArray[np.intp]:
        """Index of the box holding each pose (wrapped onto the torus), ``-1`` if none."""
        th = (np.asarray(theta, dtype=float) + math.pi) % (2.0 * math.pi)
        ph = (np.asarray(phi, dtype=float) + math.pi) % (2.0 * math.pi)
        ix = np.minimum((th / self.unit).astype(np.int64), self.units - 1)
        iy = np.minimum((ph / self.unit).astype(np.int64), self.units - 1)
        out = np.full(ix.shape, -1, dtype=np.intp)
        for s in np.unique(self.size):
            sel = np.flatnonzero(self.size == s)
            keys = (self.x0[sel] // s) * (self.units // s + 1) + self.y0[sel] // s
            order = np.argsort(keys)
            q = (ix // s) * (self.units // s + 1) + iy // s
            pos = np.searchsorted(keys[order], q)
            pos = np.minimum(pos, sel.size - 1)
            hit = keys[order][pos] == q
            out[hit] = sel[order[pos[hit]]]
        return out


@dataclass(frozen=True, repr=False)
class CertifiedWorkspace(Shown):
    """Proven bounds of the static workspace's area on the torus.

    Attributes
    ----------
    inner_rad2 : float
        Area proven feasible [rad^2] (for every build of a design range).
    outer_rad2 : float
        Area not proven infeasible: every feasible pose (for some build of a design range:
        the union over the builds) lies in it [rad^2].
    boxes : BoxSet
        Every leaf (inside, outside, undecided).
    levels : int
        Subdivision levels used below the root.
    seconds : float
        Wall time [s].
    robust_outer_rad2 : float
        For a design range, the area not proven infeasible for some build: an outer bound
        of the robust set itself, whose inner bound is ``inner_rad2`` [rad^2]; for one
        design ``outer_rad2``.
    """

    inner_rad2: float
    outer_rad2: float
    boxes: BoxSet
    levels: int
    seconds: float
    robust_outer_rad2: float = math.nan

    @property
    def relative_gap(self) -> float:
        """``(outer - inner) / inner`` (inf when nothing is proven)."""
        return (self.outer_rad2 - self.inner_rad2) / self.inner_rad2 if self.inner_rad2 > 0 else math.inf


def decide(enc: Enclosure) -> tuple[BoolArray, BoolArray]:
    """``(inside, outside)`` per box from its enclosure (see the module docstring)."""
    lo, hi = enc.lo, enc.hi
    d_pos, d_neg = lo[0] > 0.0, hi[0] < 0.0
    a_lo, a_hi, b_lo, b_hi = lo[1:4], hi[1:4], lo[4:7], hi[4:7]
    inside = (d_pos & (a_lo >= 0.0).all(0) & (b_hi <= 0.0).all(0)) | (
        d_neg & (a_hi <= 0.0).all(0) & (b_lo >= 0.0).all(0)
    )
    no_positive = ((a_hi < 0.0) | (b_lo > 0.0)).any(0)  # no feasible pose with D >= 0
    no_negative = ((a_lo > 0.0) | (b_hi < 0.0)).any(0)  # no feasible pose with D <= 0
    outside = (no_positive | d_neg) & (no_negative | d_pos)
    return inside & ~outside, outside


def _affine_parts(enc: Enclosure, half_lo: float, half_hi: float, robust: bool = False
                  ) -> tuple[FloatArray, FloatArray, FloatArray, IntArray, FloatArray]:
    """Proven inner and outer polygon areas of boxes whose true half-width lies in
    ``[half_lo, half_hi]`` [rad^2], and the part of their difference that halving the boxes
    could remove (all of it for one design; for a design range, nothing where the design
    range, not the box size, keeps a box undecided); and the sides of each box its inner
    polygon's region is proven to reach (bits of :data:`~tdesign.certified.polygon.SIDE_BITS`);
    and for a design range (``robust``) the outer bound of the robust set (poses feasible for
    every build) from each row's worst build (:class:`~tdesign.certified.enclosure.Enclosure`)."""
    n = enc.lo.shape[1]
    sides = np.zeros(n, dtype=np.int64)
    box_hi = float(_round_up(np.asarray((2.0 * half_hi) ** 2)))
    inner = np.zeros(n)
    outer = np.full(n, box_hi)
    sign = np.where(enc.lo[0] > 0.0, 1.0, np.where(enc.hi[0] < 0.0, -1.0, 0.0))
    improvable = outer - inner
    robust_outer = outer.copy()
    ok = (sign != 0.0) & np.isfinite(enc.error[1:]).all(0)
    idx = np.flatnonzero(ok)
    if idx.size == 0:
        return inner, outer, improvable, sides, robust_outer
    s = sign[idx]
    lines_in: list[Line] = []
    lines_out: list[Line] = []
    lines_rob: list[Line] = []
    for row in range(1, 7):
        sigma = s if row < 4 else -s  # sigma f >= 0 is the condition
        f_lo, f_hi = enc.centre_lo[row, idx], enc.centre_hi[row, idx]
        low0 = np.where(sigma > 0, f_lo, -f_hi)
        high0 = np.where(sigma > 0, f_hi, -f_lo)
        a = sigma * enc.slope[row, 0, idx]
        b = sigma * enc.slope[row, 1, idx]
        e = enc.error[row, idx]
        lines_in.append((a, b, _round_down(low0 - e)))
        lines_out.append((a, b, _round_up(high0 + e)))
        if robust:
            k_rob = _round_up(_round_up(high0 + enc.robust_error[row, idx]) - enc.design_shift[row, idx])
            lines_rob.append((a, b, k_rob))
    inner[idx], sides[idx] = region_area_lower(lines_in, half_lo, half_hi)
    outer[idx] = np.minimum(_round_up(box_hi - complement_area_lower(lines_out, half_hi)), box_hi)
    improvable[idx] = outer[idx] - inner[idx]
    if robust:
        rob = np.minimum(_round_up(box_hi - complement_area_lower(lines_rob, half_hi)), box_hi)
        robust_outer[idx] = np.minimum(rob, outer[idx])
    if (enc.design_error[1:, idx] > 0.0).any():
        # Halving a box cannot decide it where, on every row straddling 0, the pose part of
        # the affine error is below _DESIGN_LIMITED times the design part.
        lo, hi = enc.lo[1:, idx], enc.hi[1:, idx]
        err, derr = enc.error[1:, idx], enc.design_error[1:, idx]
        straddle = (lo < 0.0) & (hi > 0.0)
        limited = (~straddle | (err - derr <= _DESIGN_LIMITED * derr)).all(0)
        improvable[idx] = np.where(limited, 0.0, improvable[idx])
    return inner, outer, improvable, sides, robust_outer


def _enclose_chunked(th0: FloatArray, th1: FloatArray, ph0: FloatArray, ph1: FloatArray,
                     params: ParamBox) -> Enclosure:
    from concurrent.futures import ThreadPoolExecutor

    from tdesign.kernels import kernel_threads

    n = th0.size
    parts = [slice(i, min(n, i + _CHUNK)) for i in range(0, n, _CHUNK)]
    results: dict[int, Enclosure] = {}

    def work(part: slice) -> None:
        results[part.start] = enclose(th0[part], th1[part], ph0[part], ph1[part], params)

    threads = min(kernel_threads(), len(parts))
    if threads <= 1:
        for part in parts:
            work(part)
    else:  # numpy releases the GIL in the array operations
        with ThreadPoolExecutor(threads) as pool:
            list(pool.map(work, parts))
    encs = [results[p.start] for p in parts]
    if len(encs) == 1:
        return encs[0]
    return Enclosure(*(np.concatenate([getattr(e, f) for e in encs], axis=-1) for f in _FIELDS))


def certify(
    params: ParamBox,
    precision: float = 1e-3,
    root: int = 64,
    max_level: int = 12,
) -> CertifiedWorkspace:
    """Branch and prune the torus until ``(outer - inner) / inner <= precision``.

    For a range of designs the gap cannot close (the poses feasible for some but not all
    designs remain); the subdivision then stops when the part of the gap that smaller
    boxes could remove is below ``precision`` times the inner area.

    Parameters
    ----------
    params : ParamBox
        A design (degenerate box) or a range of designs.
    precision : float
        Target relative gap; the subdivision also stops after ``max_level`` levels.
    root : int
        Boxes per axis at the start.
    max_level : int
        Most halvings of the root boxes.

    Returns
    -------
    CertifiedWorkspace
    """
    if not (precision > 0.0 and math.isfinite(precision)):
        raise InputError("precision", f"must be a positive number, got {precision!r}")
    if root < 1 or root & (root - 1):
        raise InputError("root", f"must be a power of two (exact box edges), got {root!r}")
    start = time.perf_counter()
    units = root << max_level
    ix, iy = (a.ravel().astype(np.int64) for a in np.meshgrid(np.arange(root), np.arange(root), indexing="ij"))
    leaves: list[_Leaves] = []
    inner_area = 0.0
    robust = bool(params.varying)
    final_gap = 0.0  # gap of the undecided boxes kept (refined) on earlier levels
    level = 0
    fields = _FIELDS
    while True:
        width = 2.0 * math.pi / (root << level)
        step = 2.0 / (root << level)  # box side in units of pi (a power of two: exact)
        th0 = np.asarray(-1.0 + ix * step, dtype=float)
        ph0 = np.asarray(-1.0 + iy * step, dtype=float)
        enc = _enclose_chunked(th0, np.asarray(th0 + step), ph0, np.asarray(ph0 + step), params)
        inside, outside = decide(enc)
        undecided = np.flatnonzero(~inside & ~outside)
        scale = 1 << (max_level - level)
        leaves.append((ix[inside], iy[inside], scale, INSIDE, None, None, None, None))
        leaves.append((ix[outside], iy[outside], scale, OUTSIDE, None, None, None, None))
        inner_area += float(inside.sum()) * width * width
        keep = np.zeros(undecided.size, dtype=bool)
        part_in = part_out = np.zeros(0)
        part_sides = np.zeros(0, dtype=np.int64)
        part_rob = np.zeros(0)
        und_area = float(undecided.size) * width * width
        if undecided.size and (level == max_level or robust
                               or final_gap + und_area <= _TRIGGER * precision * inner_area):
            sub = Enclosure(*(getattr(enc, f)[..., undecided] for f in fields))
            half_lo = float(_round_down(np.asarray(0.5 * step * PI_LO)))
            half_hi = float(_round_up(np.asarray(0.5 * step * PI_HI)))
            part_in, part_out, gap, part_sides, part_rob = _affine_parts(sub, half_lo, half_hi, robust)
            if robust:
                # The robust set lies in the nominal build's feasible set too: its sharper
                # signs of D decide boxes the design range leaves straddling a singular curve.
                u = undecided
                nominal = _enclose_chunked(th0[u], np.asarray(th0[u] + step), ph0[u], np.asarray(ph0[u] + step),
                                           params.nominal_box())
                _, out_nominal = decide(nominal)
                _, outer_nominal, _, _, _ = _affine_parts(nominal, half_lo, half_hi)
                part_rob = np.where(out_nominal, 0.0, np.minimum(part_rob, outer_nominal))
                part_rob = np.maximum(part_rob, part_in)
                gap = gap + (part_rob - part_in)  # the union's improvable part and the robust gap
            budget = precision * (inner_area + float(part_in.sum()))
            if level == max_level or final_gap + float(gap.sum()) <= budget:
                keep[:] = True
            else:
                # Keep the boxes with the smallest improvable gaps within half the remaining
                # budget; split the others.
                order = np.argsort(gap, kind="stable")
                room = 0.5 * (budget - final_gap)
                keep[order[np.cumsum(gap[order]) <= room]] = True
            final_gap += float(gap[keep].sum())
            leaves.append((ix[undecided[keep]], iy[undecided[keep]], scale, UNDECIDED,
                           part_in[keep], part_out[keep], part_sides[keep], part_rob[keep]))
        split = undecided[~keep]
        if split.size == 0:
            break
        ux, uy = ix[split], iy[split]
        ix = np.concatenate([2 * ux, 2 * ux + 1, 2 * ux, 2 * ux + 1])
        iy = np.concatenate([2 * uy, 2 * uy, 2 * uy + 1, 2 * uy + 1])
        level += 1
    boxes = _assemble(leaves, units)
    inner, outer = proven_sums(boxes)
    robust_outer = math.nextafter(math.fsum(boxes.robust_outer_part.tolist()), math.inf)
    return CertifiedWorkspace(inner, outer, boxes, level, time.perf_counter() - start, robust_outer)


def box_area_bounds(size: int, units: int) -> tuple[float, float]:
    """Proven ``(lower, upper)`` of the area of a box of ``size`` finest cells [rad^2]:
    ``(2 pi size / units)^2`` with ``2 size / units`` an exact float."""
    side = 2.0 * size / units
    lo = float(_round_down(_round_down(np.asarray(side * PI_LO)) ** 2))
    hi = float(_round_up(_round_up(np.asarray(side * PI_HI)) ** 2))
    return lo, hi


def proven_sums(boxes: BoxSet) -> tuple[float, float]:
    """The inner and outer parts summed, rounded down and up [rad^2] (``math.fsum`` is
    correctly rounded: one float step outwards holds the exact sum)."""
    inner = math.nextafter(math.fsum(boxes.inner_part.tolist()), -math.inf)
    outer = math.nextafter(math.fsum(boxes.outer_part.tolist()), math.inf)
    return max(inner, 0.0), outer


_Leaves = tuple[IntArray, IntArray, int, int, FloatArray | None, FloatArray | None, IntArray | None,
                FloatArray | None]


def _assemble(leaves: list[_Leaves], units: int) -> BoxSet:
    xs, ys, sizes, status, inner, outer, sides, rob = [], [], [], [], [], [], [], []
    for x, y, scale, st, p_in, p_out, p_sides, p_rob in leaves:
        area_lo, area_hi = box_area_bounds(scale, units)
        xs.append(x * scale)
        ys.append(y * scale)
        sizes.append(np.full(x.size, scale, dtype=np.int64))
        status.append(np.full(x.size, st, dtype=np.int8))
        inner.append(p_in if p_in is not None else np.full(x.size, area_lo if st == INSIDE else 0.0))
        outer.append(p_out if p_out is not None else np.full(x.size, 0.0 if st == OUTSIDE else area_hi))
        sides.append(p_sides if p_sides is not None else np.full(x.size, 15 if st == INSIDE else 0, dtype=np.int64))
        rob.append(p_rob if p_rob is not None else outer[-1])
    return BoxSet(np.concatenate(xs), np.concatenate(ys), np.concatenate(sizes), np.concatenate(status),
                  np.concatenate(inner), np.concatenate(outer), units, np.concatenate(sides),
                  np.concatenate(rob))
