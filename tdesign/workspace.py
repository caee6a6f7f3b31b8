"""Static workspace: which poses admit bounded tensions (paper §4, Fig 3-5).

Three methods decide a pose:

``closed-form``
    Cramer's rule ``t = N / det W`` (exact away from parallel singularities, wrong at them).
``lp``
    The Clarabel feasibility LP of :mod:`tdesign.lp` at every pose (the arbiter).
``auto``
    The closed form where ``W`` is well conditioned, the LP elsewhere (the default).

The closed-form kernel works on cosines and sines only, so on a grid the trigonometry
is done once per row and per column, and the kernel runs in cache-sized chunks on a
thread pool (numpy releases the GIL). Components and regions (narrow, suspended) come
from :mod:`tdesign.regions`: the feasible set is cut at the indeterminate poses and
joined across both seams of the torus.
"""

from __future__ import annotations

import functools
import os
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from tdesign.design import Design
from tdesign.geometry import FloatArray, attachment_points, forward, inverse_trig
from tdesign.lp import feasibility
from tdesign.regions import (
    NARROW,
    REGION_NAMES,
    IndeterminatePose,
    Regions,
    indeterminate_poses,
    narrow_extent,
    regions,
)
from tdesign.statics import det_w, hadamard_ratio, tensions

__all__ = [
    "METHODS",
    "MIN_REGION_GRID",
    "REGION_GRID",
    "CartesianWorkspace",
    "Component",
    "GridClassification",
    "Method",
    "WorkspaceSummary",
    "cartesian_workspace",
    "classify_grid",
    "classify_poses",
    "components",
    "design_regions",
    "grid_axis",
    "grid_regions",
    "pose_report",
    "region_labels",
    "resolving_regions",
    "summarize",
]

Method = Literal["auto", "closed-form", "lp"]
METHODS: tuple[str, ...] = ("auto", "closed-form", "lp")

#: Below this conditioning proxy ``|det W| / (1 + arm^2)^(3/2)`` (a lower bound of the
#: Hadamard ratio of ``W``) the closed form is not trusted and the LP decides.
CONDITION_THRESHOLD = 1e-7
#: Grid on which the region of a single pose, or of a zoomed Cartesian window, is decided:
#: fine enough to resolve the narrow bands (a few cells wide at 600).
REGION_GRID = 1200
#: Coarsest grid that resolves the narrow bands; the modulation's region check uses at least
#: this grid (:func:`resolving_regions`).
MIN_REGION_GRID = 600
_CHUNK_ELEMENTS = 1 << 15


def _threads() -> int:
    """Threads for the closed-form kernel: ``TDESIGN_THREADS`` if set, else the cores (at most 4)."""
    try:
        return max(1, int(os.environ.get("TDESIGN_THREADS", "0")) or min(4, os.cpu_count() or 1))
    except ValueError:
        return 1


def _run_chunks(work: Any, chunks: list[slice]) -> None:
    """Run ``work`` on every chunk: inline for one chunk or one thread, else on a pool."""
    threads = min(_threads(), len(chunks))
    if threads <= 1:
        for chunk in chunks:
            work(chunk)
        return
    with ThreadPoolExecutor(threads) as pool:
        list(pool.map(work, chunks))


def grid_axis(n: int) -> FloatArray:
    """Cell centres of ``n`` equal cells on ``[-pi, pi)`` [rad]."""
    return np.asarray(-np.pi + (np.arange(n) + 0.5) * (2.0 * np.pi / n), dtype=float)


def _condition_scale(design: Design) -> float:
    arm = max(design.h1, design.b1 / 2.0)
    return float(CONDITION_THRESHOLD * (1.0 + arm * arm) ** 1.5)


_scratch = threading.local()


def _buffers(shape: tuple[int, int]) -> tuple[FloatArray, npt.NDArray[np.bool_]]:
    """Per-thread scratch arrays, reused across chunks (no allocation in the hot loop)."""
    size = shape[0] * shape[1]
    have = getattr(_scratch, "floats", None)
    if have is None or have.shape[1] < size:
        _scratch.floats = np.empty((9, size))
        _scratch.bools = np.empty(size, dtype=bool)
    floats = _scratch.floats[:, :size].reshape(9, *shape)
    return floats, _scratch.bools[:size].reshape(shape)


def _grid_kernel_into(
    design: Design,
    ct: FloatArray,
    st: FloatArray,
    cp: FloatArray,
    sp: FloatArray,
    ok: npt.NDArray[np.bool_],
    well: npt.NDArray[np.bool_],
) -> None:
    """Closed-form feasibility from ``cos/sin`` of theta and phi, written into ``ok`` and ``well``.

    Cramer's rule on unnormalised cable vectors ``v_i = fixed_i - moving_i``: with
    ``s_i = t_i / L_i`` the balance is ``[v_i; r_i x v_i] s = (0, m g, 0)``, solved with the
    2x2 minors of the force-x and moment rows; ``t_i = L_i s_i`` (``L_0 = l0``). ``well``
    marks poses whose ``W`` is well conditioned (:data:`CONDITION_THRESHOLD`).

    ``ct, st`` and ``cp, sp`` broadcast to the shape of ``ok``: ``(m, 1)`` theta rows and
    ``(1, n)`` phi columns on a grid, so phi-only and theta-only terms are computed once per
    row or column; every per-pose operation writes into per-thread scratch buffers.
    """
    b0h, b1h = design.b0 / 2.0, design.b1 / 2.0
    h0, h1, l0, mg = design.h0, design.h1, design.l0, design.weight
    lo, hi = design.t_min, design.t_max
    v0x, v0y = -l0 * cp, -l0 * sp
    vy_phi = -h0 - l0 * sp
    bc, bs = b1h * ct, b1h * st
    buf, flag = _buffers(ok.shape)
    v1x, v1y, v2x, v2y, m1, m2, m0, w1, w2 = buf
    np.add(-b0h - l0 * cp, h1 * st + bc, out=v1x)
    np.add(b0h - l0 * cp, h1 * st - bc, out=v2x)
    np.add(vy_phi, bs - h1 * ct, out=v1y)
    np.subtract(vy_phi, bs + h1 * ct, out=v2y)
    np.multiply(bs, v1x, out=m1)
    np.multiply(bc, v1y, out=w1)
    np.subtract(m1, w1, out=m1)
    np.multiply(bc, v2y, out=m2)
    np.multiply(bs, v2x, out=w1)
    np.subtract(m2, w1, out=m2)
    np.multiply((-h1 * l0) * ct, cp, out=m0)
    np.multiply((-h1 * l0) * st, sp, out=w1)
    np.add(m0, w1, out=m0)
    # minor0 -> w1, minor1 -> m2, minor2 -> m1 (order matters: each input used before reuse)
    np.multiply(v1x, m2, out=w1)
    np.multiply(v2x, m1, out=w2)
    np.subtract(w1, w2, out=w1)
    np.multiply(v0x, m2, out=m2)
    np.multiply(v2x, m0, out=w2)
    np.subtract(m2, w2, out=m2)
    np.multiply(v0x, m1, out=m1)
    np.multiply(v1x, m0, out=w2)
    np.subtract(m1, w2, out=m1)
    # det -> m0
    np.multiply(v1y, m2, out=m0)
    np.multiply(v0y, w1, out=w2)
    np.subtract(m0, w2, out=m0)
    np.multiply(v2y, m1, out=w2)
    np.subtract(m0, w2, out=m0)
    # cable lengths -> v1x, v2x
    for vx, vy in ((v1x, v1y), (v2x, v2y)):
        np.multiply(vx, vx, out=vx)
        np.multiply(vy, vy, out=vy)
        np.add(vx, vy, out=vx)
        np.sqrt(vx, out=vx)
    np.multiply(v1x, v2x, out=w2)
    np.multiply(w2, _condition_scale(design) * l0, out=w2)
    np.abs(m0, out=v1y)
    np.greater(v1y, w2, out=well)
    with np.errstate(divide="ignore", invalid="ignore"):
        np.divide(mg, m0, out=m0)
        np.multiply(w1, m0, out=w1)
        np.multiply(w1, -l0, out=w1)  # t0
        np.multiply(m2, m0, out=m2)
        np.multiply(m2, v1x, out=m2)  # t1
        np.multiply(m1, m0, out=m1)
        np.multiply(m1, v2x, out=m1)
        np.negative(m1, out=m1)  # t2
    np.greater_equal(w1, lo, out=ok)
    for t, bound, cmp in ((w1, hi, np.less_equal), (m2, lo, np.greater_equal),
                          (m2, hi, np.less_equal), (m1, lo, np.greater_equal),
                          (m1, hi, np.less_equal)):
        cmp(t, bound, out=flag)
        np.logical_and(ok, flag, out=ok)


@dataclass(frozen=True)
class GridClassification:
    """Feasibility of every pose of an ``n x n`` cell-centred grid of the torus.

    Arrays are indexed ``[i, j]`` for ``(theta[i], phi[j])``.

    Attributes
    ----------
    theta, phi : ndarray, shape (n,)
        Cell centres [rad].
    feasible : ndarray of bool, shape (n, n)
    antagonistic : ndarray of bool, shape (n, n)
        Both lateral moving attachments above the base line (a descriptive property,
        not the definition of a region).
    lp_poses : int
        Poses decided by the LP.
    method : str
    seconds : float
        Wall time of the classification [s].
    """

    theta: FloatArray
    phi: FloatArray
    feasible: npt.NDArray[np.bool_]
    antagonistic: npt.NDArray[np.bool_]
    lp_poses: int
    method: str
    seconds: float

    @property
    def n(self) -> int:
        """Cells per axis."""
        return int(self.theta.size)

    @property
    def cell_area(self) -> float:
        """Area of one cell [rad^2]."""
        return float((2.0 * np.pi / self.n) ** 2)


def _check_method(method: str) -> None:
    if method not in METHODS:
        from tdesign.errors import InputError

        raise InputError("method", f"unknown method {method!r} (choose {', '.join(METHODS)})")


def classify_grid(design: Design, n: int, method: Method | str = "auto") -> GridClassification:
    """Classify the ``n x n`` cell-centred grid of ``[-pi, pi)^2``.

    Parameters
    ----------
    design : Design
    n : int
        Cells per axis.
    method : {"auto", "closed-form", "lp"}

    Returns
    -------
    GridClassification
    """
    _check_method(method)
    if n < 2:
        from tdesign.errors import InputError

        raise InputError("grid", f"must be at least 2, got {n}")
    start = time.perf_counter()
    axis = grid_axis(n)
    ct, st = np.cos(axis)[:, None], np.sin(axis)[:, None]
    cp, sp = np.cos(axis)[None, :], np.sin(axis)[None, :]
    feasible = np.empty((n, n), dtype=bool)
    antagonistic = np.empty((n, n), dtype=bool)
    lp_needed = np.zeros((n, n), dtype=bool)
    py_phi = design.h0 + design.l0 * sp
    b1h = design.b1 / 2.0
    # Mirror symmetry x -> -x of every design: (theta, phi) -> (-theta, pi - phi) with
    # the lateral cables swapped maps feasible poses to feasible poses. On an even grid
    # it maps cell (i, j) to (n-1-i, n/2-1-j mod n), so half the rows suffice.
    mirror = n % 2 == 0
    first_row = n // 2 if mirror else 0

    def block(rows: slice) -> None:
        c, s = ct[rows], st[rows]
        antagonistic[rows] = (py_phi + design.h1 * c) > b1h * np.abs(s)
        if method == "lp":
            lp_needed[rows] = True
            return
        _grid_kernel_into(design, c, s, cp, sp, feasible[rows], lp_needed[rows])
        if method == "auto":
            np.logical_not(lp_needed[rows], out=lp_needed[rows])
        else:
            lp_needed[rows] = False

    rows_per_chunk = max(1, _CHUNK_ELEMENTS // n)
    chunks = [slice(i, min(n, i + rows_per_chunk)) for i in range(first_row, n, rows_per_chunk)]
    _run_chunks(block, chunks)
    if mirror:
        half = n // 2
        cols = (half - 1 - np.arange(n)) % n
        for arr in (feasible, antagonistic, lp_needed):
            arr[:half] = arr[half:][::-1][:, cols]
    idx = np.nonzero(lp_needed)
    if idx[0].size:
        result = feasibility(design, axis[idx[0]], axis[idx[1]])
        feasible[idx] = result.feasible
    seconds = time.perf_counter() - start
    return GridClassification(
        theta=axis,
        phi=axis.copy(),
        feasible=feasible,
        antagonistic=antagonistic,
        lp_poses=int(idx[0].size),
        method=str(method),
        seconds=seconds,
    )


def _classify_chunks(
    design: Design,
    size: int,
    trig: Any,
    method: str,
) -> tuple[npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
    """Feasibility of ``size`` poses whose cosines and sines ``trig(part)`` yields per chunk.

    Returns ``(feasible, lp_used)``, flat. The closed form runs chunk by chunk on the
    thread pool; the LP then decides the ill-conditioned poses (``auto``) or all (``lp``).
    """
    _check_method(method)
    feasible = np.zeros(size, dtype=bool)
    lp_needed = np.zeros(size, dtype=bool)
    finite = np.ones(size, dtype=bool)

    def block(part: slice) -> None:
        ct, st, cp, sp = (a[None, :] for a in trig(part))
        finite[part] = np.isfinite(ct[0]) & np.isfinite(cp[0])
        if method == "lp":
            return
        well = np.empty(ct.shape, dtype=bool)
        _grid_kernel_into(design, ct, st, cp, sp, feasible[None, part], well)
        if method == "auto":
            lp_needed[part] = ~well[0] & finite[part]

    parts = [slice(i, min(size, i + _CHUNK_ELEMENTS)) for i in range(0, size, _CHUNK_ELEMENTS)]
    _run_chunks(block, parts)
    feasible &= finite
    if method == "lp":
        lp_needed = finite
    idx = np.nonzero(lp_needed)[0]
    if idx.size:
        ct, st, cp, sp = (np.asarray(a) for a in trig(idx))
        feasible[idx] = feasibility(design, np.arctan2(st, ct), np.arctan2(sp, cp)).feasible
    return feasible, lp_needed


def classify_poses(
    design: Design, theta: npt.ArrayLike, phi: npt.ArrayLike, method: Method | str = "auto"
) -> npt.NDArray[np.bool_]:
    """Static feasibility of arbitrary poses ``(theta, phi)`` [rad] of any shape ``(...)``.

    Parameters
    ----------
    design : Design
    theta, phi : array_like
        Poses [rad], broadcast together.
    method : {"auto", "closed-form", "lp"}

    Returns
    -------
    ndarray of bool, shape (...)
    """
    th, ph = np.broadcast_arrays(np.asarray(theta, dtype=float), np.asarray(phi, dtype=float))
    shape = th.shape
    th_flat, ph_flat = th.ravel(), ph.ravel()

    def trig(part: Any) -> tuple[FloatArray, ...]:
        t, p = th_flat[part], ph_flat[part]
        return np.cos(t), np.sin(t), np.cos(p), np.sin(p)

    ok, _ = _classify_chunks(design, th_flat.size, trig, method)
    return ok.reshape(shape)


def region_labels(reg: Regions) -> npt.NDArray[np.str_]:
    """``"narrow"``, ``"suspended"`` or ``"none"`` (infeasible) per cell of a region grid."""
    return np.asarray(np.array(REGION_NAMES)[reg.labels])


@dataclass(frozen=True)
class Component:
    """A connected component of the static workspace on the torus, after the cut at ``Z``.

    ``theta_range`` and ``phi_range`` are the shortest arcs ``[lo, hi]`` covering the
    component [rad]; ``hi`` exceeds ``pi`` when the arc wraps across the seam.
    ``antagonistic_share`` is the share of its cells whose lateral attachments are both
    above the base line [1].
    """

    area_rad2: float
    cells: int
    region: str
    antagonistic_share: float
    theta_range: tuple[float, float]
    phi_range: tuple[float, float]

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python view for JSON."""
        return {
            "area_rad2": self.area_rad2,
            "cells": self.cells,
            "region": self.region,
            "antagonistic_share": self.antagonistic_share,
            "theta_range": list(self.theta_range),
            "phi_range": list(self.phi_range),
            "theta_span": self.theta_range[1] - self.theta_range[0],
            "phi_span": self.phi_range[1] - self.phi_range[0],
        }


def _circular_range(occupied: npt.NDArray[np.bool_], axis: FloatArray) -> tuple[float, float]:
    """Shortest arc of cell edges covering the occupied cells of a periodic axis."""
    n = occupied.size
    step = 2.0 * np.pi / n
    if occupied.all():
        return (-np.pi, np.pi)
    # The arc is the complement of the longest circular run of empty cells.
    start = int(np.argmax(occupied))  # rotate so that the sequence starts occupied
    rolled = np.roll(occupied, -start)
    occ = np.flatnonzero(rolled)
    gaps = np.diff(np.append(occ, occ[0] + n)) - 1  # empty cells after each occupied one
    k = int(np.argmax(gaps))
    first = (start + occ[(k + 1) % occ.size]) % n
    lo = float(axis[first] - step / 2.0)
    return (lo, lo + float((n - gaps[k]) * step))


def components(grid: GridClassification, reg: Regions) -> list[Component]:
    """Components of the static workspace after the cut at the indeterminate poses.

    Sorted by decreasing area; ties by their first cell, so the order is reproducible.
    Cells inside the cut discs belong to no component (they still count in the regions).
    """
    count = reg.n_components
    if count == 0:
        return []
    flat = reg.components.ravel()
    cells = np.bincount(flat, minlength=count + 1)[1:]
    antag = np.bincount(flat, weights=grid.antagonistic.ravel(), minlength=count + 1)[1:]
    order = sorted(range(count), key=lambda k: (-cells[k], k))
    narrow = set(reg.narrow_components)
    out = []
    for k in order:
        member = reg.components == k + 1
        out.append(
            Component(
                area_rad2=float(cells[k] * grid.cell_area),
                cells=int(cells[k]),
                region="narrow" if k + 1 in narrow else "suspended",
                antagonistic_share=float(antag[k] / cells[k]),
                theta_range=_circular_range(member.any(axis=1), grid.theta),
                phi_range=_circular_range(member.any(axis=0), grid.phi),
            )
        )
    return out


def grid_regions(
    design: Design, grid: GridClassification, poses: tuple[IndeterminatePose, ...] | None = None
) -> Regions:
    """Regions of a classified grid, cut at the design's indeterminate poses."""
    z = indeterminate_poses(design) if poses is None else poses
    return regions(grid.feasible, grid.theta, z)


def resolving_regions(design: Design, summary: WorkspaceSummary | None = None) -> Regions:
    """Regions on a grid that resolves the narrow bands: ``summary``'s own when its grid is
    at least :data:`MIN_REGION_GRID`, else those of :func:`design_regions` on that grid."""
    if summary is not None and summary.grid.n >= MIN_REGION_GRID:
        return summary.regions
    return design_regions(design, MIN_REGION_GRID)[1]


@functools.lru_cache(maxsize=8)
def design_regions(design: Design, n: int = REGION_GRID) -> tuple[GridClassification, Regions]:
    """Classified ``n x n`` grid (method ``auto``) and its regions, cached per design."""
    grid = classify_grid(design, n)
    return grid, grid_regions(design, grid)


@dataclass(frozen=True)
class CartesianWorkspace:
    """Static workspace in the plane of P, on an ``n x n`` grid of the annulus' box.

    A point belongs when either assembly branch is feasible; it is narrow when a
    feasible branch lies in the narrow region of the joint torus
    (:mod:`tdesign.regions`), suspended otherwise.

    Attributes
    ----------
    x, y : ndarray, shape (n,)
        Cell centres [m].
    feasible, narrow, reachable : ndarray of bool, shape (n, n), indexed ``[i_x, j_y]``
    cell_area : float
        [m^2]
    """

    x: FloatArray
    y: FloatArray
    feasible: npt.NDArray[np.bool_]
    narrow: npt.NDArray[np.bool_]
    reachable: npt.NDArray[np.bool_]
    cell_area: float

    @property
    def area(self) -> float:
        """Static workspace area [m^2]."""
        return float(self.feasible.sum() * self.cell_area)

    @property
    def narrow_area(self) -> float:
        """Narrow-region area [m^2]."""
        return float(self.narrow.sum() * self.cell_area)


def cartesian_workspace(
    design: Design,
    n: int,
    method: Method | str = "auto",
    window: tuple[tuple[float, float], tuple[float, float]] | None = None,
    region_grid: Regions | None = None,
) -> CartesianWorkspace:
    """Map the static workspace to (x, y) through both branches of the inverse of Eq 1.

    Parameters
    ----------
    design : Design
    n : int
        Cells per axis.
    method : {"auto", "closed-form", "lp"}
    window : ((x_min, x_max), (y_min, y_max)), optional
        The rectangle to grid [m]; default the square around the reachable annulus.
    region_grid : Regions, optional
        Regions of the joint torus that decide which feasible branch is narrow; default
        those of :func:`design_regions` at :data:`REGION_GRID`.

    Notes
    -----
    Every design is mirror symmetric about x = 0, so on a window symmetric about
    x = 0 only the half ``x >= 0`` is classified; only points inside the annulus are.
    """
    if window is None:
        radius = design.l0 + design.h1
        window = ((-radius, radius), (design.h0 - radius, design.h0 + radius))
    (x0, x1), (y0, y1) = window
    if not (x1 > x0 and y1 > y0):
        from tdesign.errors import InputError

        raise InputError("window", f"must be increasing ranges, got {window!r}")
    x = np.asarray(x0 + (np.arange(n) + 0.5) * ((x1 - x0) / n), dtype=float)
    y = np.asarray(y0 + (np.arange(n) + 0.5) * ((y1 - y0) / n), dtype=float)
    half = n // 2 if x0 == -x1 else 0
    ct, st, cp, sp, valid = inverse_trig(design, x[half:, None], y[None, :])
    inside = np.flatnonzero(valid)
    flat = [a.reshape(-1)[inside] for a in (ct, st, cp, sp)]
    ok_inside, _ = _classify_chunks(design, inside.size, lambda part: [a[part] for a in flat], method)
    ok_flat = np.zeros(valid.size, dtype=bool)
    ok_flat[inside] = ok_inside
    ok = ok_flat.reshape(valid.shape)
    reg = design_regions(design)[1] if region_grid is None else region_grid
    narrow_flat = np.zeros(valid.size, dtype=bool)
    feasible_idx = inside[ok_inside]
    ct_f, st_f, cp_f, sp_f = (a[ok_inside] for a in flat)
    narrow_flat[feasible_idx] = (
        reg.region_of(np.arctan2(st_f, ct_f), np.arctan2(sp_f, cp_f), True) == NARROW
    )
    narrow_branch = narrow_flat.reshape(valid.shape)

    def mirrored(right: Any) -> npt.NDArray[np.bool_]:
        full = np.empty((n, n), dtype=bool)
        full[half:] = right
        full[:half] = full[::-1][:half]
        return full

    return CartesianWorkspace(
        x=x,
        y=y,
        feasible=mirrored(ok.any(axis=-1)),
        narrow=mirrored(narrow_branch.any(axis=-1)),
        reachable=mirrored(valid.any(axis=-1)),
        cell_area=float((x1 - x0) * (y1 - y0) / (n * n)),
    )


@dataclass(frozen=True)
class WorkspaceSummary:
    """Figures of a static workspace (joint and Cartesian), see :func:`summarize`.

    ``components`` are those of the whole workspace after the cut at the indeterminate
    poses (each narrow or suspended); ``narrow_components`` the narrow ones among them.
    """

    grid: GridClassification
    regions: Regions
    components: list[Component]
    cartesian: CartesianWorkspace
    seconds: float
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def narrow_components(self) -> list[Component]:
        """The components that make up the narrow region."""
        return [c for c in self.components if c.region == "narrow"]

    def to_dict(self) -> dict[str, Any]:
        """The JSON summary of ``tdesign workspace``."""
        g = self.grid
        total = g.n * g.n
        narrow = self.regions.narrow
        n_narrow = int(narrow.sum())
        narrow_comps = self.narrow_components
        span, width = narrow_extent(narrow)
        return {
            "grid": g.n,
            "method": g.method,
            "joint_fraction": float(g.feasible.sum() / total),
            "joint_area_rad2": float(g.feasible.sum() * g.cell_area),
            "narrow_joint_fraction": float(n_narrow / total),
            "narrow_joint_area_rad2": float(n_narrow * g.cell_area),
            "suspended_joint_area_rad2": float(self.regions.suspended.sum() * g.cell_area),
            "narrow_theta_span_rad": span,
            "narrow_mean_width_rad": width,
            "narrow_antagonistic_share": float((narrow & g.antagonistic).sum() / n_narrow)
            if n_narrow
            else 0.0,
            "cartesian_area_m2": self.cartesian.area,
            "narrow_cartesian_area_m2": self.cartesian.narrow_area,
            "suspended_cartesian_area_m2": self.cartesian.area - self.cartesian.narrow_area,
            "cut_radius_rad": self.regions.eps,
            "indeterminate_poses": self.regions.summary_poses(),
            "n_components": len(self.components),
            "components": [c.to_dict() for c in self.components],
            "n_narrow_components": len(narrow_comps),
            "narrow_components": [c.to_dict() for c in narrow_comps],
            "lp_poses": g.lp_poses,
            "classify_seconds": g.seconds,
            "seconds": self.seconds,
            **self.extra,
        }


def summarize(design: Design, n: int, method: Method | str = "auto") -> WorkspaceSummary:
    """Classify the joint grid, cut it into regions, find its components and map it to (x, y).

    Parameters
    ----------
    design : Design
    n : int
        Cells per axis, in joint space and in the Cartesian box.
    method : {"auto", "closed-form", "lp"}
    """
    start = time.perf_counter()
    grid = classify_grid(design, n, method)
    reg = grid_regions(design, grid)
    comps = components(grid, reg)
    cart = cartesian_workspace(design, n, method, region_grid=reg)
    return WorkspaceSummary(grid, reg, comps, cart, time.perf_counter() - start)


def grid_tensions(design: Design, grid: GridClassification) -> FloatArray:
    """Tensions at every grid pose, shape ``(n, n, 3)`` [N]; LP witness where ill-conditioned."""
    th, ph = np.meshgrid(grid.theta, grid.phi, indexing="ij")
    t = tensions(design, th, ph)
    bad = ~np.isfinite(t).all(axis=-1) | (hadamard_ratio(design, th, ph) < CONDITION_THRESHOLD)
    if bad.any():
        t[bad] = feasibility(design, th[bad], ph[bad]).witness
    return t


def pose_report(design: Design, theta: float, phi: float) -> dict[str, Any]:
    """Everything about one pose: points, ``det W``, tensions, feasibility, region.

    At an ill-conditioned pose the tensions are the LP witness, and ``tension_source``
    says ``"lp"``; elsewhere they are Cramer's (``"closed-form"``). The region is that
    of the component the pose lies in on the :data:`REGION_GRID` grid (``region_grid``).
    """
    th, ph = np.asarray(float(theta)), np.asarray(float(phi))
    pts = attachment_points(design, th, ph)
    p = forward(design, th, ph)
    det = float(det_w(design, th, ph))
    ratio = float(hadamard_ratio(design, th, ph))
    singular = ratio < CONDITION_THRESHOLD
    lp = feasibility(design, th[None], ph[None])
    if singular:
        t = lp.witness[0]
        source = "lp"
    else:
        t = tensions(design, th, ph)
        source = "closed-form"
    feasible = bool(lp.feasible[0])
    antag = bool(pts[1, 1] > 0.0 and pts[2, 1] > 0.0)
    reg = design_regions(design)[1]
    region = REGION_NAMES[int(reg.region_of(th, ph, feasible))]
    return {
        "theta": float(theta),
        "phi": float(phi),
        "P": p.tolist(),
        "C1": pts[0].tolist(),
        "A1": pts[1].tolist(),
        "B1": pts[2].tolist(),
        "det_w": det,
        "hadamard_ratio": ratio,
        "singular": bool(singular),
        "feasible": feasible,
        "antagonistic": antag,
        "region": region,
        "region_grid": REGION_GRID,
        "tension_source": source,
        "lp_slack": float(lp.slack[0]),
        "tensions": {"t_central": float(t[0]), "t_left": float(t[1]), "t_right": float(t[2])},
    }
