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
The affine parts of undecided boxes count in the outer bound; the inner bound uses whole
inside boxes only (a part's polygon need not touch its neighbours).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from tdesign.certified.branch import INSIDE, OUTSIDE, BoxSet

__all__ = ["NarrowBounds", "adjacent_pairs", "narrow_bounds"]

IntArray = npt.NDArray[np.int64]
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


def _distances(boxes: BoxSet, theta: float, phi: float) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Smallest and largest torus distance from a point to each box [rad]."""
    u = boxes.unit
    half = 0.5 * boxes.size * u
    cx = -math.pi + boxes.x0 * u + half
    cy = -math.pi + boxes.y0 * u + half
    dx = np.abs((cx - theta + math.pi) % (2.0 * math.pi) - math.pi)
    dy = np.abs((cy - phi + math.pi) % (2.0 * math.pi) - math.pi)
    near = np.hypot(np.maximum(dx - half, 0.0), np.maximum(dy - half, 0.0))
    far = np.hypot(dx + half, dy + half)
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


def narrow_bounds(
    boxes: BoxSet,
    poses: Sequence[tuple[float, float]],
    q_star: tuple[float, float],
    eps: float,
    radius: float,
) -> NarrowBounds:
    """Inner and outer bounds of the narrow region's area from the boxes of a certification.

    Parameters
    ----------
    boxes : BoxSet
    poses : sequence of (theta, phi)
        The indeterminate poses ``Z`` [rad] (``q_star`` among them).
    q_star : (theta, phi)
        The pose the narrow region reaches [rad].
    eps : float
        Radius of the disc cut about every point of ``Z`` [rad].
    radius : float
        A component is narrow when it enters this disc about ``q_star`` [rad].
    """
    touch_any = np.zeros(boxes.x0.size, dtype=bool)
    inside_any = np.zeros(boxes.x0.size, dtype=bool)
    for theta, phi in poses:
        near, far = _distances(boxes, theta, phi)
        touch_any |= near <= eps * (1.0 + 1e-9)
        inside_any |= far <= eps * (1.0 - 1e-9)
    near_q, far_q = _distances(boxes, *q_star)
    in_q = far_q <= eps * (1.0 - 1e-9)
    touch_q = near_q <= eps * (1.0 + 1e-9)
    reach = near_q <= radius * (1.0 - 1e-9)
    reach_outer = near_q <= radius * (1.0 + 1e-9)
    a, b = adjacent_pairs(boxes)
    inside = boxes.status == INSIDE
    inner_comp = _components_meeting(inside & ~touch_any, a, b, reach)
    inner_set = inner_comp | (inside & in_q)
    possible = (boxes.status != OUTSIDE) & (boxes.outer_part > 0.0)
    outer_comp = _components_meeting(possible & ~inside_any, a, b, reach_outer)
    outer_set = outer_comp | (possible & touch_q)
    return NarrowBounds(
        inner_rad2=float(math.fsum(boxes.inner_part[inner_set])),
        outer_rad2=float(math.fsum(boxes.outer_part[outer_set])),
        inner_boxes=inner_set,
        outer_boxes=outer_set,
    )
