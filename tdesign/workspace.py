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
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
import numpy.typing as npt

from tdesign.design import Design
from tdesign.display import Plotted, Shown
from tdesign.geometry import FloatArray, attachment_points, forward
from tdesign.regions import (
    NARROW,
    REGION_NAMES,
    SUSPENDED,
    IndeterminatePose,
    Regions,
    indeterminate_poses,
    narrow_extent,
    regions,
)
from tdesign.statics import det_w, hadamard_ratio, tensions

if TYPE_CHECKING:
    from tdesign.lp import FeasibilityResult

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
    "projected_regions",
    "region_grid",
    "region_labels",
    "resolving_regions",
    "summarize",
]

Method = Literal["auto", "closed-form", "lp"]
METHODS: tuple[str, ...] = ("auto", "closed-form", "lp")

#: Below this conditioning proxy ``|det W| / (1 + arm^2)^(3/2)`` (a lower bound of the
#: Hadamard ratio of ``W``) the closed form is not trusted and the LP decides.
CONDITION_THRESHOLD = 1e-7
_CHUNK_POSES = 1 << 16
#: Grid on which the region of a single pose, or of a zoomed Cartesian window, is decided:
#: fine enough to resolve the narrow bands (a few cells wide at 600).
REGION_GRID = 1200
#: Coarsest grid that resolves the narrow bands; the modulation's region check uses at least
#: this grid (:func:`resolving_regions`).
MIN_REGION_GRID = 600


def grid_axis(n: int) -> FloatArray:
    """Cell centres of ``n`` equal cells on ``[-pi, pi)`` [rad]."""
    return np.asarray(-np.pi + (np.arange(n) + 0.5) * (2.0 * np.pi / n), dtype=float)


def _condition_scale(design: Design) -> float:
    arm = max(design.h1, design.b1 / 2.0)
    return float(CONDITION_THRESHOLD * (1.0 + arm * arm) ** 1.5)


def _lp(design: Design, theta: npt.ArrayLike, phi: npt.ArrayLike) -> FeasibilityResult:
    """:func:`tdesign.lp.feasibility`, imported on first use: most grids need no LP, and its
    solver and ``scipy.sparse`` cost a one-shot command a noticeable part of its start-up."""
    from tdesign.lp import feasibility

    return feasibility(design, theta, phi)


#: Grids smaller than this run the serial kernels: starting threads costs more than it saves.
_PARALLEL_CELLS = 1 << 20


def _parallel(cells: int) -> bool:
    """True when a kernel over ``cells`` grid cells should use the kernel threads."""
    from tdesign.kernels import kernel_threads

    return cells >= _PARALLEL_CELLS and kernel_threads() > 1


@dataclass(frozen=True, repr=False)
class GridClassification(Shown):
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
    from tdesign.kernels import design_params
    from tdesign.kernels import grid as kg

    start = time.perf_counter()
    axis = grid_axis(n)
    cos, sin = np.cos(axis), np.sin(axis)
    state = np.empty((n, n), dtype=np.uint8)
    antagonistic = np.empty((n, n), dtype=bool)
    # Mirror symmetry x -> -x of every design: (theta, phi) -> (-theta, pi - phi) with
    # the lateral cables swapped maps feasible poses to feasible poses. On an even grid
    # it maps cell (i, j) to (n-1-i, n/2-1-j mod n), so half the rows suffice (the kernel
    # writes each row's image while the row is in cache).
    mirror = n % 2 == 0
    first_row = n // 2 if mirror else 0
    parallel = _parallel(n * n)
    rows = kg.grid_rows if parallel else kg.grid_rows_serial
    counts = np.zeros(n, dtype=np.int64)
    rows(design_params(design), _condition_scale(design), cos, sin, cos, sin, first_row,
         method == "closed-form", mirror, state, antagonistic, counts)
    if method == "lp":
        state.fill(kg.UNDECIDED)
        counts.fill(n)
    idx = kg.undecided(state, counts) if counts.any() else np.empty(0, dtype=np.int64)
    if idx.size:
        result = _lp(design, axis[idx // n], axis[idx % n])
        state.reshape(-1)[idx] = result.feasible
    seconds = time.perf_counter() - start
    return GridClassification(
        theta=axis,
        phi=axis.copy(),
        feasible=state.view(np.bool_),
        antagonistic=antagonistic,
        lp_poses=int(idx.size),
        method=str(method),
        seconds=seconds,
    )


def _classify_trig(
    design: Design, ct: FloatArray, st: FloatArray, cp: FloatArray, sp: FloatArray, method: str
) -> npt.NDArray[np.bool_]:
    """Feasibility of flat poses given by their cosines and sines (NaN: no pose, infeasible).

    The closed form decides the well-conditioned poses (``auto``) or all (``closed-form``);
    the LP the others, or every finite pose (``lp``).
    """
    _check_method(method)
    from tdesign.kernels import design_params
    from tdesign.kernels import grid as kg

    state = np.empty(ct.size, dtype=np.uint8)
    kg.flat_states(design_params(design), _condition_scale(design), ct, st, cp, sp,
                   method == "closed-form", state)
    if method == "lp":
        state[np.isfinite(ct) & np.isfinite(cp)] = kg.UNDECIDED
    idx = kg.undecided(state[None, :], np.array([ct.size]))
    if idx.size:
        angles = (np.arctan2(st[idx], ct[idx]), np.arctan2(sp[idx], cp[idx]))
        state[idx] = _lp(design, *angles).feasible
    return state.view(np.bool_)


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
    _check_method(method)
    th, ph = np.broadcast_arrays(np.asarray(theta, dtype=float), np.asarray(phi, dtype=float))
    th_flat, ph_flat = th.ravel(), ph.ravel()
    out = np.empty(th_flat.size, dtype=bool)
    for lo in range(0, th_flat.size, _CHUNK_POSES):
        t, p = th_flat[lo : lo + _CHUNK_POSES], ph_flat[lo : lo + _CHUNK_POSES]
        out[lo : lo + t.size] = _classify_trig(design, np.cos(t), np.sin(t), np.cos(p), np.sin(p), method)
    return out.reshape(th.shape)


def region_labels(reg: Regions) -> npt.NDArray[np.str_]:
    """``"narrow"``, ``"suspended"`` or ``"none"`` (infeasible) per cell of a region grid."""
    return np.asarray(np.array(REGION_NAMES)[reg.labels])


@dataclass(frozen=True, repr=False)
class Component(Shown):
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


def _arc(first: int, gap: int, axis: FloatArray) -> tuple[float, float]:
    """The arc of cell edges from cell ``first`` over all but ``gap`` cells of the axis."""
    if gap == 0:
        return (-np.pi, np.pi)
    step = 2.0 * np.pi / axis.size
    lo = float(axis[first] - step / 2.0)
    return (lo, lo + float((axis.size - gap) * step))


def components(grid: GridClassification, reg: Regions) -> list[Component]:
    """Components of the static workspace after the cut at the indeterminate poses.

    Sorted by decreasing area; ties by their first cell, so the order is reproducible.
    Cells inside the cut discs belong to no component (they still count in the regions).
    Measured on the runs of the label image (:mod:`tdesign.kernels.labels`), one pass.
    """
    from tdesign.kernels import labels as kl

    count = reg.n_components
    if count == 0:
        return []
    n, m = reg.components.shape
    offsets, start, stop, comp = kl.label_runs(reg.components)
    cells, antag, _ = kl.run_stats(offsets, start, stop, comp, count, grid.antagonistic, m)
    rows = np.repeat(np.arange(n), np.diff(offsets))
    by_row = np.lexsort((rows, comp))
    theta_arc = kl.circular_arcs(comp[by_row], rows[by_row], rows[by_row] + 1, count, n)
    by_col = np.lexsort((start, comp))
    phi_arc = kl.circular_arcs(comp[by_col], start[by_col], stop[by_col], count, m)
    order = sorted(range(count), key=lambda k: (-cells[k], k))
    narrow = set(reg.narrow_components)
    out = []
    for k in order:
        out.append(
            Component(
                area_rad2=float(cells[k] * grid.cell_area),
                cells=int(cells[k]),
                region="narrow" if k + 1 in narrow else "suspended",
                antagonistic_share=float(antag[k] / cells[k]),
                theta_range=_arc(int(theta_arc[0][k]), int(theta_arc[1][k]), grid.theta),
                phi_range=_arc(int(phi_arc[0][k]), int(phi_arc[1][k]), grid.phi),
            )
        )
    return out


@functools.lru_cache(maxsize=16)
def _indeterminate_poses(design: Design) -> tuple[IndeterminatePose, ...]:
    return indeterminate_poses(design)


def grid_regions(
    design: Design, grid: GridClassification, poses: tuple[IndeterminatePose, ...] | None = None
) -> Regions:
    """Regions of a classified grid, cut at the design's indeterminate poses."""
    z = _indeterminate_poses(design) if poses is None else poses
    return regions(grid.feasible, grid.theta, z)


#: A narrow band counts as resolved when its mean phi-width is at least this many cells.
BAND_CELLS = 4
#: Finest grid :func:`region_grid` chooses.
MAX_REGION_GRID = 2400


@functools.lru_cache(maxsize=64)
def region_grid(design: Design) -> int:
    """Cells per axis of the grid on which the design's regions are taken [1].

    :data:`MIN_REGION_GRID` (600), doubled while the narrow region's mean phi-width spans
    fewer than :data:`BAND_CELLS` cells, up to :data:`MAX_REGION_GRID`. The
    classifications are cached (:func:`design_regions`).
    """
    n = MIN_REGION_GRID
    while n < MAX_REGION_GRID:
        _, width = narrow_extent(design_regions(design, n)[1].narrow)
        if width == 0.0 or width * n / (2.0 * np.pi) >= BAND_CELLS:
            break
        n *= 2
    return n


def resolving_regions(design: Design, summary: WorkspaceSummary | None = None) -> Regions:
    """Regions on a grid that resolves the narrow bands: ``summary``'s (always on such a
    grid, :attr:`WorkspaceSummary.resolved`), else those of :func:`design_regions` on the
    grid of :func:`region_grid`."""
    if summary is not None:
        return summary.resolved
    return design_regions(design, region_grid(design))[1]


@functools.lru_cache(maxsize=8)
def design_regions(design: Design, n: int = REGION_GRID) -> tuple[GridClassification, Regions]:
    """Classified ``n x n`` grid (method ``auto``) and its regions, cached per design."""
    grid = classify_grid(design, n)
    return grid, grid_regions(design, grid)


def projected_regions(grid: GridClassification, resolved: Regions) -> Regions:
    """Regions of a coarse grid whose labels come from a resolving grid's.

    Each feasible cell of ``grid`` takes the region of its centre on ``resolved``
    (:meth:`~tdesign.regions.Regions.region_of`); the components are those of ``grid``'s
    own cut at ``resolved``'s indeterminate poses (kept for their shape only: region
    figures come from ``resolved``).
    """
    import dataclasses

    own = regions(grid.feasible, grid.theta, resolved.poses)
    i, j = np.nonzero(grid.feasible)  # only these need a look-up (the nearest-cell search is the cost)
    labels = np.zeros(grid.feasible.shape, dtype=np.int8)
    labels[i, j] = resolved.region_of(grid.theta[i], grid.phi[j], True)
    return dataclasses.replace(own, labels=labels)


@dataclass(frozen=True, repr=False)
class CartesianWorkspace(Shown):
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
        return float(np.count_nonzero(self.feasible) * self.cell_area)  # count_nonzero: 6x a bool sum

    @property
    def narrow_area(self) -> float:
        """Narrow-region area [m^2]."""
        return float(np.count_nonzero(self.narrow) * self.cell_area)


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
    _check_method(method)
    from tdesign.kernels import cartesian as kc
    from tdesign.kernels import design_params

    half = n // 2 if x0 == -x1 else 0
    params = design_params(design)
    parallel = _parallel(n * n)
    code = np.empty((n, n), dtype=np.uint8)
    (kc.codes if parallel else kc.codes_serial)(
        params, _condition_scale(design), x, y, half, method == "closed-form", code
    )
    if method == "lp":
        both = (kc.FEAS | kc.UNDEC) * 3  # the FEAS and UNDEC bits of both branches
        reach = code[half:] & kc.REACHABLE
        code[half:] = (code[half:] & np.uint8(0xFF ^ both)) | reach * np.uint8(kc.UNDEC * 3)
    todo = kc.branches(code, half, n, kc.UNDEC)
    if len(todo):
        ok = _lp(design, *_branch_angles(design, x, y, todo)).feasible
        np.bitwise_or.at(code, (todo[ok, 0], todo[ok, 1]), (kc.FEAS << todo[ok, 2]).astype(np.uint8))
    reg = design_regions(design)[1] if region_grid is None else region_grid
    rows = max(1, _CHUNK_POSES // n)
    for lo in range(half, n, rows):  # the region of every feasible branch, a block of rows at a time
        part = kc.branches(code, lo, min(n, lo + rows), kc.FEAS)
        narrow_branch = part[reg.region_of(*_branch_angles(design, x, y, part), True) == NARROW]
        bits = (kc.NARROW << narrow_branch[:, 2]).astype(np.uint8)
        np.bitwise_or.at(code, (narrow_branch[:, 0], narrow_branch[:, 1]), bits)
    narrow = np.empty((n, n), dtype=bool)
    reachable = np.empty((n, n), dtype=bool)
    (kc.finish if parallel else kc.finish_serial)(code, half, narrow, reachable)
    return CartesianWorkspace(
        x=x,
        y=y,
        feasible=code.view(np.bool_),
        narrow=narrow,
        reachable=reachable,
        cell_area=float((x1 - x0) * (y1 - y0) / (n * n)),
    )


def _branch_angles(
    design: Design, x: FloatArray, y: FloatArray, where: npt.NDArray[np.int64]
) -> tuple[FloatArray, FloatArray]:
    """``(theta, phi)`` of the branches ``where[:, 2]`` at the points ``(x[i], y[j])`` [rad].

    The cosines and sines come from the kernel's inverse of Eq 1 (the operations of
    :func:`tdesign.geometry.inverse_trig`), one branch per row; the angles from numpy.
    """
    from tdesign.kernels import cartesian as kc
    from tdesign.kernels import design_params

    trig = np.empty((4, len(where)))
    kc.branch_cos_sin(design_params(design), x, y, np.ascontiguousarray(where), trig)
    return np.arctan2(trig[1], trig[0]), np.arctan2(trig[3], trig[2])


@dataclass(frozen=True, repr=False)
class WorkspaceSummary(Plotted):
    """Figures of a static workspace (joint and Cartesian), see :func:`summarize`.

    ``grid``, :attr:`regions` and ``cartesian`` are on the user's grid (:attr:`regions`
    labelled from the resolving grid when that is finer); ``components`` and every region
    figure of :meth:`to_dict` come from the grid that resolves the narrow bands
    (:attr:`region_classification`, :attr:`resolved`, :attr:`region_cartesian`), which is
    the user's grid itself when it is at least :func:`region_grid` of the design.
    ``narrow_components`` are the narrow ones among ``components``.

    ``grid_regions`` is ``None`` when the user's grid is coarser than the resolving one:
    :attr:`regions` are then projected from :attr:`resolved` on first use. The
    :attr:`components` too are measured on first use: :meth:`figures` (what an optimiser
    records) needs neither, only the counts the regions keep.
    """

    grid: GridClassification
    grid_regions: Regions | None
    cartesian: CartesianWorkspace
    seconds: float
    extra: dict[str, Any] = field(default_factory=dict)
    resolved_grid: GridClassification | None = None
    resolved_regions: Regions | None = None
    resolved_cartesian: CartesianWorkspace | None = None

    def __post_init__(self) -> None:
        if self.grid_regions is None and self.resolved_regions is None:
            raise ValueError("a summary needs the regions of its grid or of a resolving grid")

    @functools.cached_property
    def regions(self) -> Regions:
        """The regions on the user's grid (:func:`projected_regions` of :attr:`resolved`
        when that grid is coarser than the resolving one)."""
        if self.grid_regions is not None:
            return self.grid_regions
        assert self.resolved_regions is not None
        return projected_regions(self.grid, self.resolved_regions)

    @functools.cached_property
    def components(self) -> list[Component]:
        """:func:`components` of :attr:`resolved` on :attr:`region_classification`."""
        return components(self.region_classification, self.resolved)

    @property
    def region_classification(self) -> GridClassification:
        """The classified grid the regions are taken on."""
        return self.grid if self.resolved_grid is None else self.resolved_grid

    @property
    def resolved(self) -> Regions:
        """The regions on :attr:`region_classification`."""
        return self.regions if self.resolved_regions is None else self.resolved_regions

    @property
    def region_cartesian(self) -> CartesianWorkspace:
        """The Cartesian workspace whose narrow and suspended areas are reported."""
        return self.cartesian if self.resolved_cartesian is None else self.resolved_cartesian

    @property
    def narrow_components(self) -> list[Component]:
        """The components that make up the narrow region."""
        return [c for c in self.components if c.region == "narrow"]

    def figures(self) -> dict[str, Any]:
        """The numbers of :meth:`to_dict`, without its lists (components, poses).

        ``joint_*``, ``cartesian_area_m2`` and ``lp_poses`` are of the user's grid; the
        narrow and suspended figures, the component counts and the cut radius of the
        ``region_grid`` (``region_source`` says whether that is the user's grid or a
        finer one chosen from the design).
        """
        g = self.grid
        r = self.region_classification
        reg = self.resolved
        total = r.n * r.n
        # counted a block of rows at a time: no second image-sized temporary
        blocks = [slice(k, k + 1024) for k in range(0, r.n, 1024)]
        n_suspended = sum(int(np.count_nonzero(reg.labels[b] == SUSPENDED)) for b in blocks)
        narrow = reg.narrow
        n_narrow = int(np.count_nonzero(narrow))
        n_feasible = int(np.count_nonzero(g.feasible))
        n_narrow_antag = sum(int(np.count_nonzero(narrow[b] & r.antagonistic[b])) for b in blocks)
        span, width = narrow_extent(narrow)
        cart = self.region_cartesian
        return {
            "grid": g.n,
            "method": g.method,
            "region_grid": r.n,
            "region_source": "grid" if self.resolved_grid is None else "resolving grid",
            "joint_fraction": float(n_feasible / (g.n * g.n)),
            "joint_area_rad2": float(n_feasible * g.cell_area),
            "narrow_joint_fraction": float(n_narrow / total),
            "narrow_joint_area_rad2": float(n_narrow * r.cell_area),
            "suspended_joint_area_rad2": float(n_suspended * r.cell_area),
            "narrow_theta_span_rad": span,
            "narrow_mean_width_rad": width,
            "narrow_antagonistic_share": float(n_narrow_antag / n_narrow)
            if n_narrow
            else 0.0,
            "cartesian_area_m2": self.cartesian.area,
            "narrow_cartesian_area_m2": cart.narrow_area,
            "suspended_cartesian_area_m2": cart.area - cart.narrow_area,
            "cut_radius_rad": reg.eps,
            "n_indeterminate_poses": len(reg.poses),
            "n_components": reg.n_components,
            "n_narrow_components": len(reg.narrow_components),
            "lp_poses": g.lp_poses,
            "classify_seconds": g.seconds,
            "seconds": self.seconds,
        }

    def to_dict(self) -> dict[str, Any]:
        """The JSON summary of ``tdesign workspace``: :meth:`figures` with the
        indeterminate poses and the components (all, and the narrow ones) listed, and
        :attr:`extra`."""
        out: dict[str, Any] = {}
        for key, value in self.figures().items():
            if key == "n_indeterminate_poses":  # the list says it
                out["indeterminate_poses"] = self.resolved.summary_poses()
                continue
            out[key] = value
            if key == "n_components":
                out["components"] = [c.to_dict() for c in self.components]
            elif key == "n_narrow_components":
                out["narrow_components"] = [c.to_dict() for c in self.narrow_components]
        return {**out, **self.extra}


def summarize(design: Design, n: int, method: Method | str = "auto") -> WorkspaceSummary:
    """Classify the joint grid, cut it into regions, find its components and map it to (x, y).

    Parameters
    ----------
    design : Design
    n : int
        Cells per axis, in joint space and in the Cartesian box.
    method : {"auto", "closed-form", "lp"}

    Notes
    -----
    The regions (narrow share, span, width, narrow Cartesian area, components) are taken
    on ``n`` when ``n`` is at least :func:`region_grid` of the design, else on that grid
    (method ``auto``, cached per design, and its Cartesian box of the same size): a coarse
    ``n`` misses the narrow bands, a few cells wide at 600. ``to_dict()["region_grid"]``
    says which grid it was.
    """
    start = time.perf_counter()
    grid = classify_grid(design, n, method)
    fine = region_grid(design)
    if n >= fine:
        reg = grid_regions(design, grid)
        cart = cartesian_workspace(design, n, method, region_grid=reg)
        return WorkspaceSummary(grid, reg, cart, time.perf_counter() - start)
    fine_grid, fine_reg = design_regions(design, fine)
    cart = cartesian_workspace(design, n, method, region_grid=fine_reg)
    fine_cart = _resolved_cartesian(design, fine)
    return WorkspaceSummary(grid, None, cart, time.perf_counter() - start,
                            resolved_grid=fine_grid, resolved_regions=fine_reg, resolved_cartesian=fine_cart)


@functools.lru_cache(maxsize=8)
def _resolved_cartesian(design: Design, n: int) -> CartesianWorkspace:
    """:func:`cartesian_workspace` at ``n`` (method ``auto``) with the regions of
    :func:`design_regions` there, cached per design."""
    return cartesian_workspace(design, n, region_grid=design_regions(design, n)[1])


def grid_tensions(design: Design, grid: GridClassification) -> FloatArray:
    """Tensions at every grid pose, shape ``(n, n, 3)`` [N]; LP witness where ill-conditioned."""
    th, ph = np.meshgrid(grid.theta, grid.phi, indexing="ij")
    t = tensions(design, th, ph)
    bad = ~np.isfinite(t).all(axis=-1) | (hadamard_ratio(design, th, ph) < CONDITION_THRESHOLD)
    if bad.any():
        t[bad] = _lp(design, th[bad], ph[bad]).witness
    return t


def pose_report(design: Design, theta: float, phi: float) -> dict[str, Any]:
    """Everything about one pose: points, ``det W``, tensions, feasibility, region.

    At an ill-conditioned pose the tensions are the LP witness, and ``tension_source``
    says ``"lp"``; elsewhere they are Cramer's (``"closed-form"``). The region is that
    of the component the pose lies in on the :data:`REGION_GRID` grid, or on the finer one
    of :func:`region_grid` when the design's bands need it (``region_grid``).
    """
    th, ph = np.asarray(float(theta)), np.asarray(float(phi))
    pts = attachment_points(design, th, ph)
    p = forward(design, th, ph)
    det = float(det_w(design, th, ph))
    ratio = float(hadamard_ratio(design, th, ph))
    singular = ratio < CONDITION_THRESHOLD
    lp = _lp(design, th[None], ph[None])
    if singular:
        t = lp.witness[0]
        source = "lp"
    else:
        t = tensions(design, th, ph)
        source = "closed-form"
    feasible = bool(lp.feasible[0])
    antag = bool(pts[1, 1] > 0.0 and pts[2, 1] > 0.0)
    n = max(REGION_GRID, region_grid(design))
    reg = design_regions(design, n)[1]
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
        "region_grid": n,
        "tension_source": source,
        "lp_slack": float(lp.slack[0]),
        "tensions": {"t_central": float(t[0]), "t_left": float(t[1]), "t_right": float(t[2])},
    }
