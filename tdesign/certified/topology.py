"""The narrow region from box connectivity: proven inner and outer bounds of its area.

The narrow region (:mod:`tdesign.regions`) is the union of the components of the feasible
set ``F`` minus the discs of radius ``eps`` about the indeterminate poses ``Z`` that enter
the disc of radius ``R`` about ``Q*``, plus ``F`` inside ``Q*``'s own disc. With the proven
inner set ``I`` (inside boxes) and the outer set ``O`` (inside and undecided boxes),
``I <= F <= O``:

inner bound
    a component of the inside boxes, with every box that meets a disc of ``Z`` removed, is
    connected inside ``F`` minus the discs, so when one of its boxes meets the ``R`` disc it
    lies in the narrow region: their area, plus the inside boxes within ``Q*``'s disc.
outer bound
    every narrow component of ``F`` lies in a component of the outer boxes with only the
    boxes wholly inside a disc removed (a larger set, so larger components) that meets the
    ``R`` disc: the area of ``O`` in those components, plus ``O`` meeting ``Q*``'s disc.

Boxes are adjacent when they share a stretch of edge, across both seams of the torus.
The affine parts of undecided boxes count in the outer bound. In the inner bound an
undecided box's proven part (a convex feasible region, :mod:`~tdesign.certified.polygon`)
joins an inside neighbour when it is proven to reach the shared side and that side lies
within the neighbour's side: a point of the side is then in both, so their union is
connected in ``F``. The discs are taken about the certified boxes of ``Z``
(:mod:`~tdesign.certified.indeterminate`), all distances bounded in outward rounding.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from tdesign.certified.branch import INSIDE, OUTSIDE, UNDECIDED, BoxSet
from tdesign.certified.polygon import SIDE_BITS, _round_down, _round_up
from tdesign.certified.trig import PI_HI, PI_LO

__all__ = ["NarrowBounds", "adjacent_pairs", "narrow_bounds"]

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]


@dataclass(frozen=True)
class NarrowBounds:
    """Proven bounds of the narrow region's area [rad^2] and the boxes of each."""

    inner_rad2: float
    outer_rad2: float
    inner_boxes: BoolArray
    outer_boxes: BoolArray


def _pairs_along(start: IntArray, end: IntArray, lo: IntArray, hi: IntArray, units: int) -> tuple[IntArray, IntArray]:
    """Pairs ``(a, b)`` where box ``a``'s far side (at ``end``) meets box ``b``'s near side
    (at ``start``) over a stretch of positive length (``[lo, hi)`` across)."""
    line_a = end % units
    width = units + 1
    order = np.lexsort((lo, start))
    key_lo = start[order] * width + lo[order]
    key_hi = start[order] * width + hi[order]
    first = np.searchsorted(key_hi, line_a * width + lo, side="right")
    last = np.searchsorted(key_lo, line_a * width + hi, side="left")
    counts = np.maximum(last - first, 0)
    a = np.repeat(np.arange(start.size), counts)
    offsets = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    b = order[np.repeat(first, counts) + offsets]
    return a.astype(np.int64), b.astype(np.int64)


def adjacent_pairs(boxes: BoxSet) -> tuple[IntArray, IntArray]:
    """Every pair of boxes sharing a stretch of edge (east-west and north-south, wrapped)."""
    x1, y1 = boxes.x0 + boxes.size, boxes.y0 + boxes.size
    a1, b1 = _pairs_along(boxes.x0, x1, boxes.y0, y1, boxes.units)
    a2, b2 = _pairs_along(boxes.y0, y1, boxes.x0, x1, boxes.units)
    return np.concatenate([a1, a2]), np.concatenate([b1, b2])


def _adjacent_with_sides(boxes: BoxSet) -> tuple[IntArray, IntArray, IntArray, IntArray]:
    """:func:`adjacent_pairs` with the side bit of each box on the shared edge."""
    x1, y1 = boxes.x0 + boxes.size, boxes.y0 + boxes.size
    a1, b1 = _pairs_along(boxes.x0, x1, boxes.y0, y1, boxes.units)  # a's theta-high side, b's theta-low
    a2, b2 = _pairs_along(boxes.y0, y1, boxes.x0, x1, boxes.units)  # a's phi-high side, b's phi-low
    side_a = np.concatenate([np.full(a1.size, SIDE_BITS[1]), np.full(a2.size, SIDE_BITS[3])])
    side_b = np.concatenate([np.full(b1.size, SIDE_BITS[0]), np.full(b2.size, SIDE_BITS[2])])
    return np.concatenate([a1, a2]), np.concatenate([b1, b2]), side_a, side_b


def _distance_sq_bounds(boxes: BoxSet, target: Sequence[float]) -> tuple[FloatArray, FloatArray]:
    """Proven lower and upper bounds of the smallest and the largest squared torus distance
    between each box and a target box ``(theta_lo, theta_hi, phi_lo, phi_hi)`` (units of pi):
    ``near`` <= min over both boxes, ``far`` >= max over both [rad^2]."""
    t0, t1, p0, p1 = boxes.edges_pi()
    near = np.full(t0.shape, np.inf)
    far = np.full(t0.shape, np.inf)
    for s_th in (-2.0, 0.0, 2.0):
        for s_ph in (-2.0, 0.0, 2.0):
            a0, a1 = target[0] + s_th, target[1] + s_th
            b0, b1 = target[2] + s_ph, target[3] + s_ph
            gap_th = np.maximum(np.maximum(a0 - t1, t0 - a1), 0.0)  # exact or rounded: bounded below next
            gap_ph = np.maximum(np.maximum(b0 - p1, p0 - b1), 0.0)
            span_th = np.maximum(t1 - a0, a1 - t0)
            span_ph = np.maximum(p1 - b0, b1 - p0)
            lo = _round_down(_round_down(_round_down(gap_th) ** 2 + _round_down(gap_ph) ** 2) * PI_LO * PI_LO)
            hi = _round_up(_round_up(_round_up(span_th) ** 2 + _round_up(span_ph) ** 2) * PI_HI * PI_HI)
            near = np.minimum(near, np.maximum(_round_down(lo), 0.0))
            far = np.minimum(far, _round_up(hi))
    return near, far


def _components_meeting(nodes: BoolArray, a: IntArray, b: IntArray, target: BoolArray) -> BoolArray:
    """Boxes of ``nodes`` whose component (over the pairs) holds a box of ``target``."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    n = nodes.size
    keep = nodes[a] & nodes[b]
    graph = coo_matrix((np.ones(int(keep.sum())), (a[keep], b[keep])), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    hit = np.unique(label[nodes & target])
    return np.asarray(nodes & np.isin(label, hit))


def _reach_proven(boxes: BoxSet, q_star: Sequence[float], r_sq_lo: float) -> BoolArray:
    """Boxes proven to hold a pose within ``R`` of ``Q*`` (strict): their nearest point to
    the (tiny) box of ``Q*`` is at most its far distance, bounded above."""
    t0, t1, p0, p1 = boxes.edges_pi()
    out = np.zeros(t0.shape, dtype=bool)
    for s_th in (-2.0, 0.0, 2.0):
        for s_ph in (-2.0, 0.0, 2.0):
            # the point of the box nearest the target's centre, and its largest distance to the target
            c_th = 0.5 * (q_star[0] + q_star[1]) + s_th
            c_ph = 0.5 * (q_star[2] + q_star[3]) + s_ph
            x = np.clip(c_th, t0, t1)
            y = np.clip(c_ph, p0, p1)
            dx = np.maximum(np.abs(x - (q_star[0] + s_th)), np.abs(x - (q_star[1] + s_th)))
            dy = np.maximum(np.abs(y - (q_star[2] + s_ph)), np.abs(y - (q_star[3] + s_ph)))
            d = _round_up(_round_up(_round_up(dx) ** 2 + _round_up(dy) ** 2) * PI_HI * PI_HI)
            out |= _round_up(d) < r_sq_lo
    return out


def narrow_bounds(
    boxes: BoxSet,
    poses: Sequence[Sequence[float]],
    q_star: Sequence[float],
    eps: float,
    radius: float,
    outer_part: FloatArray | None = None,
    held: Sequence[Sequence[float]] | None = None,
) -> NarrowBounds:
    """Inner and outer bounds of the narrow region's area from the boxes of a certification.

    Parameters
    ----------
    boxes : BoxSet
    poses : sequence of (theta_lo, theta_hi, phi_lo, phi_hi)
        Boxes each holding one point of ``Z`` and together all of ``Z`` [units of pi]
        (:mod:`~tdesign.certified.indeterminate`; ``q_star`` among them).
    q_star : (theta_lo, theta_hi, phi_lo, phi_hi)
        A box holding the pose the narrow region reaches [units of pi].
    eps : float
        Radius of the disc cut about every point of ``Z`` [rad].
    radius : float
        A component is narrow when it enters this disc about ``q_star`` [rad].
    held : sequence of (theta_lo, theta_hi, phi_lo, phi_hi), optional
        Boxes each proven to hold a point of the cut set (default ``poses``, whose boxes
        then must each hold one): only a box inside the disc about such a box is left out of
        the outer bound's components. ``poses`` then need only cover the cut set.
    outer_part : ndarray, optional
        The outer part of each box (default ``boxes.outer_part``; the robust set's own outer
        parts, ``boxes.robust_outer_part``, give the robust narrow region's outer bound).
    """
    touch_any = np.zeros(boxes.x0.size, dtype=bool)
    inside_any = np.zeros(boxes.x0.size, dtype=bool)
    eps_lo, eps_hi = float(_round_down(np.asarray(eps * eps))), float(_round_up(np.asarray(eps * eps)))
    r_lo, r_hi = float(_round_down(np.asarray(radius * radius))), float(_round_up(np.asarray(radius * radius)))
    for z in poses:
        near, _ = _distance_sq_bounds(boxes, z)
        touch_any |= near <= eps_hi  # may meet the disc about a point of Z in z
    for z in poses if held is None else held:
        _, far = _distance_sq_bounds(boxes, z)
        inside_any |= far < eps_lo  # inside that disc whichever point of z it is
    near_q, far_q = _distance_sq_bounds(boxes, q_star)
    in_q = far_q < eps_lo
    touch_q = near_q <= eps_hi
    # the minimum distance of a box to Q* is attained: reaching the open R disc is near < R
    reach = _reach_proven(boxes, q_star, r_lo)
    reach_outer = near_q <= r_hi
    a, b, side_a, side_b = _adjacent_with_sides(boxes)
    inside = boxes.status == INSIDE
    part = (boxes.status == UNDECIDED) & (boxes.inner_part > 0.0)
    sides = boxes.inner_sides
    # an undecided box joins an inside neighbour when its proven part reaches the shared
    # side and that side lies within the neighbour's (it is not longer)
    reaches_a = (sides[a] & side_a) != 0
    reaches_b = (sides[b] & side_b) != 0
    joined = ((inside[a] & inside[b])
              | (inside[a] & part[b] & reaches_b & (boxes.size[b] <= boxes.size[a]))
              | (inside[b] & part[a] & reaches_a & (boxes.size[a] <= boxes.size[b])))
    inner_comp = _components_meeting((inside | part) & ~touch_any, a[joined], b[joined], inside & reach)
    inner_set = inner_comp | ((inside | part) & in_q)
    outer = boxes.outer_part if outer_part is None else outer_part
    possible = (boxes.status != OUTSIDE) & (outer > 0.0)
    outer_comp = _components_meeting(possible & ~inside_any, a, b, reach_outer & possible)
    outer_set = outer_comp | (possible & touch_q)
    return NarrowBounds(
        inner_rad2=max(math.nextafter(math.fsum(boxes.inner_part[inner_set].tolist()), -math.inf), 0.0),
        outer_rad2=math.nextafter(math.fsum(outer[outer_set].tolist()), math.inf),
        inner_boxes=inner_set,
        outer_boxes=outer_set,
    )
