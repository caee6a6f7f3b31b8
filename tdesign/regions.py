"""Indeterminate poses and the regions of the static workspace (paper §5; the model guide).

The static workspace on the torus of angles falls into pieces that touch one another
only at *indeterminate poses* ``Z``: poses where ``det W = 0`` and every Cramer numerator
``N_i`` vanishes too, so that the three cable lines meet in one point on the vertical
through P and a whole line of tension vectors balances the weight. They are isolated
points of the torus; ``Q* = (0, -pi/2)`` is one for every design (mirror symmetry).

Whether two grid cells on either side of such a contact are 4-neighbours is a matter of
the grid, so regions are taken after *cutting* there: the cells within
``eps = max(3 cells, 0.01 rad)`` of a point of ``Z`` are removed, the rest of the feasible
set is joined into components (4-connectivity, across both seams of the torus), and

- the *narrow region* is the union of the components that enter the disc of radius
  :data:`NARROW_RADIUS` about ``Q*``, plus the feasible cells inside ``Q*``'s own cut disc;
- every other feasible pose is the *suspended region*.

*Antagonistic* (both lateral moving attachments above the base line) is a descriptive
property of a pose, reported as a share; it does not define a region.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from tdesign.design import Design
from tdesign.display import Shown
from tdesign.geometry import FloatArray, forward, wrap_angle
from tdesign.statics import wrench_matrix

__all__ = [
    "NARROW",
    "NARROW_RADIUS",
    "NONE",
    "Q_STAR",
    "REGION_NAMES",
    "SUSPENDED",
    "IndeterminatePose",
    "Regions",
    "cut_radius",
    "indeterminate_poses",
    "label_torus",
    "narrow_extent",
    "regions",
    "torus_distance",
]

#: ``(theta, phi)`` of the indeterminate pose every design has, where the narrow bands meet [rad].
Q_STAR: tuple[float, float] = (0.0, -math.pi / 2.0)
#: A component belongs to the narrow region when it enters this disc about ``Q*`` [rad].
NARROW_RADIUS = 0.1
#: Smallest cut radius about a point of ``Z`` [rad].
MIN_CUT_RADIUS = 0.01
#: Cut radius in cells of the grid.
CUT_CELLS = 3

#: Region codes of :attr:`Regions.labels`.
NONE, NARROW, SUSPENDED = 0, 1, 2
REGION_NAMES: tuple[str, str, str] = ("none", "narrow", "suspended")

_START_GRID = 128  # grid whose local minima start the search for Z (a test checks 384 finds no more)
_GN_ITER = 40
_Z_TOL = 1e-10  # converged when every residual is below this times the design's size [m]
_SAME_POSE = 1e-6  # [rad]


@dataclass(frozen=True)
class IndeterminatePose:
    """A point of ``Z``: ``det W = 0`` and ``adj(W) w_p = 0``.

    Attributes
    ----------
    theta, phi : float
        Angles, on ``[-pi, pi)`` [rad].
    x, y : float
        Output point P [m].
    self_stress : tuple of float
        Unit null vector ``s`` of ``W`` (``W s = 0``), cables (central, left, right),
        signed so that its largest component is positive [1]. The tensions balancing
        the weight there form the line ``t_p + lambda s``.
    """

    theta: float
    phi: float
    x: float
    y: float
    self_stress: tuple[float, float, float]

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python view for JSON."""
        return {
            "theta": self.theta,
            "phi": self.phi,
            "x": self.x,
            "y": self.y,
            "self_stress": list(self.self_stress),
        }


def torus_distance(
    theta_a: npt.ArrayLike, phi_a: npt.ArrayLike, theta_b: npt.ArrayLike, phi_b: npt.ArrayLike
) -> FloatArray:
    """Euclidean distance on the flat torus ``[-pi, pi)^2`` [rad], broadcast."""
    dt = np.abs(wrap_angle(np.subtract(theta_a, theta_b)))
    dp = np.abs(wrap_angle(np.subtract(phi_a, phi_b)))
    return np.asarray(np.hypot(dt, dp))


def _self_stress(design: Design, theta: float, phi: float) -> tuple[float, float, float]:
    w = wrench_matrix(design, theta, phi)
    _, _, vt = np.linalg.svd(w)
    s = vt[-1]
    s = s * np.sign(s[int(np.argmax(np.abs(s)))])
    return (float(s[0]), float(s[1]), float(s[2]))


def indeterminate_poses(design: Design, start_grid: int = _START_GRID) -> tuple[IndeterminatePose, ...]:
    """Every indeterminate pose of a design on the torus, ``Q*`` among them.

    The local minima of ``|det W| + sum_i |N_i| / (m g)`` on a ``start_grid`` x
    ``start_grid`` grid (default 128) start a
    batched Gauss-Newton on the four residuals ``(N_0, N_1, N_2) / (m g)`` and ``det W``
    [m] in the two angles; the starts that converge to residuals below
    ``1e-10 * max(b0, b1, h0, h1, l0)`` are kept, de-duplicated to 1e-6 rad.

    Returns
    -------
    tuple of IndeterminatePose
        Sorted by ``theta`` then ``phi``.
    """
    from tdesign.kernels import design_params
    from tdesign.kernels.indeterminate import gauss_newton, residual_grid

    params = design_params(design)
    axis = -np.pi + (np.arange(start_grid) + 0.5) * (2.0 * np.pi / start_grid)
    f = np.empty((start_grid, start_grid))
    residual_grid(params, axis, f)
    is_min = np.ones(f.shape, dtype=bool)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            if di or dj:
                is_min &= f <= np.roll(f, (di, dj), axis=(0, 1))
    i, j = np.nonzero(is_min)
    starts = np.concatenate([np.stack([axis[i], axis[j]], axis=-1), np.array([Q_STAR])])
    z = np.empty_like(starts)
    r = np.empty((len(starts), 4))
    gauss_newton(params, starts, _GN_ITER, z, r)
    size = max(design.b0, design.b1, design.h0, design.h1, design.l0)
    ok = np.abs(r).max(axis=-1) <= _Z_TOL * size
    # angles within rounding of pi map to -pi, so that a point is reported once, the same way
    cand = wrap_angle(np.round(z[ok], 12))
    # a start is kept unless it lies within _SAME_POSE of one kept before it
    near = torus_distance(cand[:, None, 0], cand[:, None, 1], cand[None, :, 0], cand[None, :, 1]) < _SAME_POSE
    kept: list[int] = []
    for k in range(len(cand)):
        if not near[k, kept].any():
            kept.append(k)
    found = [(float(cand[k, 0]), float(cand[k, 1])) for k in kept]
    out = []
    for t, p in sorted(found, key=lambda a: (round(a[0], 9), round(a[1], 9))):
        pt = forward(design, t, p)
        out.append(IndeterminatePose(t, p, float(pt[0]), float(pt[1]), _self_stress(design, t, p)))
    return tuple(out)


def cut_radius(n: int) -> float:
    """Radius of the disc cut about each indeterminate pose on an ``n x n`` grid [rad]."""
    return max(CUT_CELLS * 2.0 * math.pi / n, MIN_CUT_RADIUS)


def label_torus(mask: npt.NDArray[np.bool_]) -> tuple[npt.NDArray[np.int32], int]:
    """Connected components (4-neighbour) of a mask on the torus, joined across both seams.

    Returns
    -------
    labels : ndarray of int32, shape of ``mask``
        ``0`` outside the mask, ``1..count`` for the components, numbered by their first
        cell in row-major order (reproducible).
    count : int
    """
    return _labels(mask, np.int32)


def _labels(mask: npt.NDArray[np.bool_], dtype: Any) -> tuple[npt.NDArray[Any], int]:
    """:func:`label_torus` into ``dtype``, or ``np.int32`` when ``dtype`` cannot hold the count.

    Found from the runs of the mask (:mod:`tdesign.kernels.labels`): no temporary image.
    """
    from tdesign.kernels.labels import paint, torus_runs

    offsets, start, stop, comp, count = torus_runs(np.ascontiguousarray(mask, dtype=bool))
    if count > np.iinfo(dtype).max:
        dtype = np.int32
    out = np.empty(mask.shape, dtype=dtype)
    paint(offsets, start, stop, comp, out)
    return out, int(count)


@dataclass(frozen=True, repr=False)
class Regions(Shown):
    """Narrow and suspended regions of a feasibility grid of the torus.

    Attributes
    ----------
    theta, phi : ndarray, shape (n,)
        Cell centres of the grid [rad].
    labels : ndarray of int8, shape (n, n)
        :data:`NONE`, :data:`NARROW` or :data:`SUSPENDED` per cell, indexed ``[i_theta, j_phi]``.
    components : ndarray of uint16 (int32 past 65535 components), shape (n, n)
        Component of each feasible cell after the cut (``0``: infeasible, or inside a cut disc).
    n_components : int
    narrow_components : tuple of int
        Labels of the components that make up the narrow region.
    poses : tuple of IndeterminatePose
        The points of ``Z`` the grid was cut at.
    eps : float
        Cut radius [rad].
    """

    theta: FloatArray
    phi: FloatArray
    labels: npt.NDArray[np.int8]
    components: npt.NDArray[np.uint16] | npt.NDArray[np.int32]
    n_components: int
    narrow_components: tuple[int, ...]
    poses: tuple[IndeterminatePose, ...]
    eps: float
    _distances: dict[tuple[int, int], float] = field(default_factory=dict, init=False, repr=False, compare=False)

    @property
    def narrow(self) -> npt.NDArray[np.bool_]:
        """Narrow cells, shape ``(n, n)``."""
        return np.asarray(self.labels == NARROW)

    @property
    def suspended(self) -> npt.NDArray[np.bool_]:
        """Suspended cells, shape ``(n, n)``."""
        return np.asarray(self.labels == SUSPENDED)

    @property
    def n(self) -> int:
        """Cells per axis."""
        return int(self.theta.size)

    def cell_index(self, theta: npt.ArrayLike, phi: npt.ArrayLike) -> tuple[npt.NDArray[np.intp], ...]:
        """Grid cell ``(i, j)`` of poses of any shape [rad], broadcast."""
        n = self.n
        step = 2.0 * np.pi / n
        th, ph = np.broadcast_arrays(wrap_angle(theta), wrap_angle(phi))
        i = np.floor((th + np.pi) / step).astype(np.intp) % n
        j = np.floor((ph + np.pi) / step).astype(np.intp) % n
        return i, j

    def region_of(self, theta: npt.ArrayLike, phi: npt.ArrayLike, feasible: npt.ArrayLike) -> npt.NDArray[np.int8]:
        """Region code of poses whose feasibility is known, shape of the broadcast inputs.

        A feasible pose takes the region of its cell; when its cell is infeasible on the
        grid (a pose on the boundary), that of the nearest feasible cell within
        :data:`CUT_CELLS` + 2 cells, else suspended. A pose within ``eps`` of a point of
        ``Z`` takes narrow for ``Q*`` and suspended otherwise, as the cells there do.
        """
        th, ph, ok = np.broadcast_arrays(
            np.asarray(theta, dtype=float), np.asarray(phi, dtype=float), np.asarray(feasible, dtype=bool)
        )
        from tdesign.kernels.labels import disc_codes

        i, j = self.cell_index(th, ph)
        out = np.full(th.shape, NONE, dtype=np.int8)
        out[ok] = self._nearest_labels(i[ok], j[ok])  # the window search only where it is needed
        if self.poses:
            centres = np.array([(z.theta, z.phi) for z in self.poses])
            codes = np.array([NARROW if _is_q_star(z) else SUSPENDED for z in self.poses], dtype=np.int8)
            flat = out.reshape(-1)  # a view: out is a fresh contiguous array
            disc_codes(*(np.ascontiguousarray(a.ravel()) for a in (th, ph, ok)), centres, codes, self.eps, flat)
        return out

    def _nearest_labels(self, i: npt.NDArray[np.intp], j: npt.NDArray[np.intp]) -> npt.NDArray[np.int8]:
        """Label of cell ``(i, j)``, or of the nearest labelled cell within ``CUT_CELLS + 2``
        cells, else :data:`SUSPENDED` (a window search per cell: no image-sized temporaries)."""
        from tdesign.kernels.labels import nearest_labels

        out = np.empty(i.size, dtype=np.int8)
        rows, cols = (np.ascontiguousarray(a.ravel(), dtype=np.int64) for a in (i, j))
        nearest_labels(self.labels, rows, cols, CUT_CELLS + 2, NONE, SUSPENDED, out)
        return out.reshape(i.shape)

    def distance_to_narrow(self, theta: npt.ArrayLike, phi: npt.ArrayLike) -> FloatArray:
        """Distance from poses to the nearest narrow cell centre on the torus [rad]; 0 inside.

        Exact for distances up to ``2 eps`` (the grid is padded periodically by that much);
        ``inf`` beyond.
        """
        if isinstance(theta, float) and isinstance(phi, float) and math.isfinite(theta + phi):
            cell = self._cell_of(theta, phi)
            hit = self._distances.get(cell)  # continuation and root finding revisit cells
            if hit is None:
                hit = self._distances[cell] = float(self._cell_distances(*(np.array([c]) for c in cell))[0])
            return np.asarray(hit)
        i, j = self.cell_index(theta, phi)
        return np.asarray(self._cell_distances(i, j).reshape(i.shape))

    def _cell_distances(self, i: npt.NDArray[np.intp], j: npt.NDArray[np.intp]) -> FloatArray:
        """Distances from the centres of the cells ``(i, j)`` to the nearest narrow cell centre,
        flat [rad]."""
        from tdesign.kernels.labels import distances_to

        step = 2.0 * np.pi / self.n
        out = np.empty(i.size)
        rows, cols = (np.ascontiguousarray(a.ravel(), dtype=np.int64) for a in (i, j))
        distances_to(self.labels, rows, cols, NARROW, math.ceil(2.0 * self.eps / step) + 1, out)
        return np.asarray(out * step)

    def _cell_of(self, theta: float, phi: float) -> tuple[int, int]:
        """:meth:`cell_index` of one pose on Python floats (the same operations)."""
        n = self.n
        step = 2.0 * math.pi / n
        wrap = 2.0 * math.pi
        i = math.floor((((theta + math.pi) % wrap - math.pi) + math.pi) / step) % n
        j = math.floor((((phi + math.pi) % wrap - math.pi) + math.pi) / step) % n
        return i, j

    def contacts(self) -> list[tuple[IndeterminatePose, tuple[int, ...]]]:
        """Components that touch at each point of ``Z``: those with a cell within ``eps`` +
        2 cells of it (the rim of its cut disc), as ``(pose, labels)`` pairs."""
        step = 2.0 * np.pi / self.n
        reach = self.eps + 2.0 * step
        th, ph = np.meshgrid(self.theta, self.phi, indexing="ij")
        out = []
        for z in self.poses:
            near = (torus_distance(th, ph, z.theta, z.phi) <= reach) & (self.components > 0)
            out.append((z, tuple(int(k) for k in np.unique(self.components[near]))))
        return out

    def summary_poses(self) -> list[dict[str, Any]]:
        """The points of ``Z`` as plain dictionaries (``theta``, ``phi``, ``x``, ``y``, ``self_stress``)."""
        return [z.to_dict() for z in self.poses]


def _is_q_star(z: IndeterminatePose) -> bool:
    return float(torus_distance(z.theta, z.phi, *Q_STAR)) < _SAME_POSE


def regions(
    feasible: npt.NDArray[np.bool_],
    axis: FloatArray,
    poses: tuple[IndeterminatePose, ...],
) -> Regions:
    """Cut a feasibility grid at the indeterminate poses and label its regions.

    Parameters
    ----------
    feasible : ndarray of bool, shape (n, n)
        Feasible cells, indexed ``[i_theta, j_phi]``.
    axis : ndarray, shape (n,)
        Cell centres on both axes [rad].
    poses : tuple of IndeterminatePose
        From :func:`indeterminate_poses`.

    Returns
    -------
    Regions
    """
    n = axis.size
    eps = cut_radius(n)
    step = 2.0 * np.pi / n

    def box(theta: float, phi: float, radius: float) -> tuple[Any, npt.NDArray[np.bool_]]:
        """Index box of the cells within ``radius`` of a pose, and that disc in it."""
        span = math.ceil(radius / step) + 1
        local = np.arange(-span, span + 1)
        i0 = int(np.floor((wrap_angle(theta) + np.pi) / step))
        j0 = int(np.floor((wrap_angle(phi) + np.pi) / step))
        ii, jj = (i0 + local) % n, (j0 + local) % n
        return np.ix_(ii, jj), torus_distance(axis[ii][:, None], axis[jj][None, :], theta, phi) <= radius

    # every array is one byte a cell, or the label image; the discs are cut in place
    mask = np.array(feasible, dtype=bool)
    q_discs = []
    for z in poses:
        where, disc = box(z.theta, z.phi, eps)
        mask[where] = mask[where] & ~disc
        if _is_q_star(z):
            q_discs.append((where, disc))
    comps, count = _labels(mask, np.uint16)
    del mask
    where, near_q = box(*Q_STAR, NARROW_RADIUS)
    local = comps[where]
    narrow_ids = tuple(int(k) for k in np.unique(local[near_q & (local > 0)]))
    labels = np.asarray(feasible, dtype=np.int8) * np.int8(SUSPENDED)
    for k in narrow_ids:
        labels[comps == k] = NARROW
    for where, disc in q_discs:
        sub = labels[where]
        sub[np.asarray(feasible)[where] & disc] = NARROW
        labels[where] = sub
    return Regions(
        theta=axis,
        phi=axis.copy(),
        labels=labels,
        components=comps,
        n_components=count,
        narrow_components=narrow_ids,
        poses=poses,
        eps=eps,
    )


def narrow_extent(
    narrow: np.ndarray[Any, np.dtype[np.bool_]],
) -> tuple[float, float]:
    """Theta span and mean phi-width of a narrow set on an ``n x n`` torus grid [rad].

    Parameters
    ----------
    narrow : ndarray of bool, shape (n, n)
        Narrow cells, indexed ``[i_theta, j_phi]`` as in
        :class:`~tdesign.workspace.GridClassification`.

    Returns
    -------
    theta_span : float
        Measure of the union of the theta columns that hold a narrow cell, i.e. the
        number of such columns times the cell width [rad]. On the torus this is the
        union of every narrow component's theta coverage, so two components side by
        side in theta add up and one crossing the seam is not cut.
    mean_width : float
        Mean, over those columns, of the measure of the narrow set in the column
        (narrow cells times the cell width) [rad]; ``0.0`` when the set is empty.
    """
    n = narrow.shape[0]
    step = 2.0 * math.pi / n
    per_column = narrow.sum(axis=1)
    occupied = per_column > 0
    count = int(occupied.sum())
    if count == 0:
        return 0.0, 0.0
    return float(count * step), float(per_column[occupied].mean() * step)
