"""The tip's static workspace of a stack: where the tip can be held, and how dexterously.

The set of tip positions ``P_N`` reached by at least one statically feasible configuration,
on a square map of cells over the disc the arm can reach (radius :attr:`Stack.height`),
with, per cell, the span of the tip orientations ``Theta_N`` of the feasible configurations
there and flags of the stack's own singularities.

- ``N = 1``: the single module's Cartesian workspace (:func:`tdesign.workspace.cartesian_workspace`:
  each cell centre tested through both inverse branches), the same area.
- ``N = 2``: each cell centre ``X`` is decided over module 1's ``n x n`` joint grid: for
  every ``(theta_1, phi_1)`` where module 1 can be feasible, module 2's two inverse
  branches put the tip at ``X``, and the configuration counts when module 2 is feasible
  under its load and module 1's moment lies in its interval
  (:func:`tdesign.kernels.stack_grid.tip_map_two`). A counted cell has a feasible
  configuration with its tip exactly at the centre; a thin set of ``(theta_1, phi_1)``
  between grid nodes can be missed, so the count grows with ``n``. Both modules are decided
  by the closed form here (the LP's ill-conditioned poses are a set of measure zero).
- ``N >= 3``: the feasible points of a scrambled Sobol sample of the 2N-torus, binned by
  their tips (a cell counts when a feasible tip falls in it).

Area and its error estimate: the counted cells' area (less half the boundary cells' for
``N >= 3``, whose cells count when touched), with the error estimate the sum of half the
boundary cells' area (a counted cell with an uncounted 4-neighbour: the discretisation of
the boundary) and the change of the area from the half sample (module 1's grid at
``n / 2``, or the first half of the Sobol points: how far the sample is from filling every
cell). For ``N = 1`` only the first term applies (cell centres are decided exactly). It is
an estimate, not a bound: the sampled area converges from below as ``n`` grows.

Singularity flags per cell: the flags that *every* feasible configuration found there has,
so a flagged cell is one the tip reaches only close to a singular configuration of the
arm. Bit 1 (:data:`PARALLEL`): a module's ``det W_k`` changes sign within one joint cell
of the configuration; bit 2 (:data:`SERIAL`): a module within one joint cell of its serial
alignment ``phi_k = theta_k +- pi/2``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from tdesign.design import Design
from tdesign.display import Shown
from tdesign.errors import InputError
from tdesign.geometry import FloatArray
from tdesign.stack.model import Stack

__all__ = [
    "DEFAULT_SOBOL_TIP_CELLS",
    "DEFAULT_TIP_CELLS",
    "DEFAULT_TIP_GRID",
    "DEFAULT_TIP_SAMPLES",
    "ORIENTATION_BINS",
    "PARALLEL",
    "SERIAL",
    "TipWorkspace",
    "module_singular_flags",
    "tip_samples",
    "tip_workspace",
]

#: Cells per axis of the tip map (``N <= 2``).
DEFAULT_TIP_CELLS = 200
#: Cells per axis of the tip map of ``N >= 3`` (the Sobol points must fill them).
DEFAULT_SOBOL_TIP_CELLS = 64
#: Sobol points of the ``N >= 3`` tip map.
DEFAULT_TIP_SAMPLES = 1 << 22
#: Module 1's joint grid of the two-module tip map (cells per axis of its torus).
DEFAULT_TIP_GRID = 256
#: Orientation bins of ``[0, 2 pi)`` per cell (one 64-bit mask).
ORIENTATION_BINS = 64
#: Singularity flag bits.
PARALLEL, SERIAL = 1, 2
#: Cells per axis of the per-module flag grids of the Sobol map.
_FLAG_GRID = 256
#: Largest tip map accepted.
MAX_TIP_CELLS = 4096


@dataclass(frozen=True, repr=False)
class TipWorkspace(Shown):
    """The tip's static workspace on a map of ``m x m`` cells, indexed ``[i_x, j_y]``.

    Attributes
    ----------
    stack : Stack
    x, y : ndarray, shape (m,)
        Cell centres [m].
    reached : ndarray of bool, shape (m, m)
        A feasible configuration has its tip in the cell.
    orientation_range : ndarray, shape (m, m)
        Span of the tip orientations there [rad] (NaN where not reached), to within
        one bin of ``2 pi / bins``.
    flags : ndarray of uint8, shape (m, m)
        :data:`PARALLEL` and :data:`SERIAL` bits: the cell is reached only near such a
        singular configuration (see the module docstring).
    area, area_error : float
        Area of the tip workspace and its error estimate [m^2].
    boundary_area, fill_change : float
        The two parts of the error: half the boundary cells' area, and the change of the
        area from the half sample [m^2].
    method : str
        ``"cartesian"`` (``N = 1``), ``"grid"`` or ``"sobol"``.
    resolution : int
        The joint grid or the Sobol points.
    configurations : int
        Feasible configurations binned (``N >= 3``), module 1's candidate cells (``N = 2``)
        or feasible branches at the cell centres (``N = 1``).
    seconds : float
    """

    stack: Stack
    x: FloatArray
    y: FloatArray
    reached: npt.NDArray[np.bool_]
    orientation_range: FloatArray
    flags: npt.NDArray[np.uint8]
    area: float
    area_error: float
    boundary_area: float
    fill_change: float
    method: str
    resolution: int
    configurations: int
    seconds: float

    @property
    def cell_area(self) -> float:
        """Area of one map cell [m^2]."""
        return float((self.x[1] - self.x[0]) * (self.y[1] - self.y[0]))

    @property
    def median_orientation_range(self) -> float:
        """Median over the reached cells of the orientation span [rad] (NaN when none)."""
        vals = self.orientation_range[self.reached]
        return float(np.median(vals)) if vals.size else float("nan")

    def to_dict(self) -> dict[str, Any]:
        """Plain values (the tip part of ``tdesign workspace STACK --json``)."""
        return {
            "tip_area_m2": self.area,
            "tip_area_error_m2": self.area_error,
            "tip_boundary_error_m2": self.boundary_area,
            "tip_fill_change_m2": self.fill_change,
            "tip_method": self.method,
            "tip_resolution": self.resolution,
            "tip_cells": int(self.x.size),
            "tip_cell_m": float(self.x[1] - self.x[0]),
            "tip_configurations": self.configurations,
            "median_orientation_range_rad": self.median_orientation_range if self.reached.any() else None,
            "max_orientation_range_rad": (float(np.nanmax(self.orientation_range)) if self.reached.any()
                                          else None),
            "tip_parallel_cells": int(((self.flags & PARALLEL) > 0).sum()),
            "tip_serial_cells": int(((self.flags & SERIAL) > 0).sum()),
            "tip_seconds": self.seconds,
        }


def _boundary(reached: npt.NDArray[np.bool_]) -> int:
    """Reached cells with an unreached 4-neighbour (outside the map counts as unreached)."""
    pad = np.pad(reached, 1)
    inner = pad[:-2, 1:-1] & pad[2:, 1:-1] & pad[1:-1, :-2] & pad[1:-1, 2:]
    return int((reached & ~inner).sum())


def module_singular_flags(design: Design, n: int) -> npt.NDArray[np.uint8]:
    """:data:`PARALLEL` / :data:`SERIAL` bits of a module's ``n x n`` cell-centred joint grid.

    PARALLEL where ``det W`` has another sign in a 4-neighbour cell (across the seams),
    SERIAL within one cell of ``phi = theta +- pi/2``.
    """
    from tdesign.geometry import wrap_angle
    from tdesign.statics import det_w
    from tdesign.workspace import grid_axis

    axis = grid_axis(n)
    th, ph = np.meshgrid(axis, axis, indexing="ij")
    sign = np.sign(det_w(design, th, ph))
    change = np.zeros((n, n), dtype=bool)
    for ax in (0, 1):
        for step in (1, -1):
            change |= sign != np.roll(sign, step, axis=ax)
    cell = 2.0 * np.pi / n
    gap = np.minimum(np.abs(wrap_angle(ph - th - np.pi / 2)), np.abs(wrap_angle(ph - th + np.pi / 2)))
    return np.asarray(change * PARALLEL + (gap <= cell) * SERIAL, dtype=np.uint8)


def _window(stack: Stack, cells: int) -> tuple[FloatArray, float, float]:
    reach = stack.height
    edges = np.linspace(-reach, reach, cells + 1)
    centres = np.asarray(0.5 * (edges[:-1] + edges[1:]), dtype=float)
    return centres, float(-reach), float(cells / (2.0 * reach))


def _area(reached: npt.NDArray[np.bool_], cell: float, touched: bool) -> tuple[float, float]:
    """Area of the counted cells [m^2] (less half the boundary when cells count when touched)
    and half the boundary cells' area."""
    half_boundary = 0.5 * _boundary(reached) * cell
    counted = float(reached.sum()) * cell
    return (counted - half_boundary if touched else counted), half_boundary


def _finish(stack: Stack, centres: FloatArray, mask: npt.NDArray[np.uint64], flags: npt.NDArray[np.uint8],
            half_mask: npt.NDArray[np.uint64], touched: bool, method: str, resolution: int, configurations: int,
            start: float) -> TipWorkspace:
    from tdesign.kernels import stack_grid as ks

    width = 2.0 * np.pi / ORIENTATION_BINS
    spans = np.empty(mask.shape)
    ks.orientation_spans(mask, ORIENTATION_BINS, width, spans)
    reached = mask != 0
    cell = float((centres[1] - centres[0]) ** 2)
    area, boundary = _area(reached, cell, touched)
    fill = abs(area - _area(half_mask != 0, cell, touched)[0])
    return TipWorkspace(stack, centres, centres.copy(), reached, spans, flags, area, boundary + fill, boundary,
                        fill, method, resolution, configurations, time.perf_counter() - start)


def _mapped_two(stack: Stack, n: int, centres: FloatArray
                ) -> tuple[npt.NDArray[np.uint64], npt.NDArray[np.uint8], int]:
    """Orientation masks, flags and module 1's candidate cells of the tip map of two modules."""
    from tdesign.geometry import forward
    from tdesign.kernels import design_params
    from tdesign.kernels import stack_grid as ks
    from tdesign.stack.statics import _scale
    from tdesign.workspace import grid_axis

    d1, d2 = stack.modules
    axis = grid_axis(n)
    cos, sin = np.cos(axis), np.sin(axis)
    w2 = d2.mass * d2.g
    force = d1.mass * d1.g + w2
    low = np.empty((n, n))
    high = np.empty((n, n))
    well = np.empty((n, n), dtype=np.bool_)
    ks.moment_intervals(design_params(d1), _scale(d1), cos, sin, cos, sin, force, low, high, well)
    i, j = np.nonzero(low <= high)
    th, ph = axis[i], axis[j]
    p1 = forward(d1, th, ph)
    flags1 = module_singular_flags(d1, n)[i, j]
    m = centres.size
    mask = np.zeros((m, m), dtype=np.uint64)
    flags = np.zeros((m, m), dtype=np.uint8)
    ks.tip_map_two(design_params(d2), _scale(d2), centres, centres, cos[i], sin[i], th,
                   np.ascontiguousarray(p1[:, 0]), np.ascontiguousarray(p1[:, 1]), low[i, j], high[i, j],
                   flags1, w2, ORIENTATION_BINS, module_singular_flags(d2, _FLAG_GRID), mask, flags)
    return mask, flags, int(i.size)


def _tip_two(stack: Stack, n: int, cells: int) -> TipWorkspace:
    start = time.perf_counter()
    centres, _, _ = _window(stack, cells)
    mask, flags, count = _mapped_two(stack, n, centres)
    half_mask, _, _ = _mapped_two(stack, max(2, n // 2), centres)
    return _finish(stack, centres, mask, flags, half_mask, False, "grid", n, count, start)


def _flag_cell(angle: FloatArray) -> npt.NDArray[np.int64]:
    """Cell of an angle [rad] on the :data:`_FLAG_GRID` grid of the flags."""
    return np.asarray(np.floor((angle + np.pi) * (_FLAG_GRID / (2 * np.pi))).astype(np.int64) % _FLAG_GRID)


def _tip_sobol(stack: Stack, samples: int, cells: int, seed: int) -> TipWorkspace:
    from tdesign.kernels import stack_grid as ks
    from tdesign.stack.frames import stack_pose
    from tdesign.stack.statics import classify_stack_poses
    from tdesign.stack.workspace import sobol_angles

    start = time.perf_counter()
    centres, x0, inv = _window(stack, cells)
    theta, phi = sobol_angles(stack.n_modules, samples, seed)
    flag_grids = [module_singular_flags(d, _FLAG_GRID) for d in stack.modules]
    m = centres.size
    masks = [np.zeros((m, m), dtype=np.uint64) for _ in range(2)]
    flags = np.zeros((m, m), dtype=np.uint8)
    scratch = np.zeros((m, m), dtype=np.uint8)
    count = 0
    chunk = 1 << 16
    for lo in range(0, samples, chunk):
        th, ph = theta[lo : lo + chunk], phi[lo : lo + chunk]
        ok = classify_stack_poses(stack, th, ph)
        th, ph = th[ok], ph[ok]
        count += int(ok.sum())
        pose = stack_pose(stack, th, ph)
        tip = pose.tip
        flag = np.zeros(th.shape[0], dtype=np.uint8)
        for k, grid_k in enumerate(flag_grids):
            flag |= grid_k[_flag_cell(th[:, k]), _flag_cell(ph[:, k])]
        first_half = lo < samples // 2
        for target, fl in ((masks[0], flags), (masks[1], scratch)) if first_half else ((masks[0], flags),):
            ks.bin_tips(np.ascontiguousarray(tip[:, 0]), np.ascontiguousarray(tip[:, 1]),
                        np.ascontiguousarray(pose.orientation[:, -1]), flag, x0, x0, inv, ORIENTATION_BINS,
                        target, fl)
    return _finish(stack, centres, masks[0], flags, masks[1], True, "sobol", samples, count, start)


def _tip_one(stack: Stack, cells: int) -> TipWorkspace:
    from tdesign.geometry import inverse, wrap_angle
    from tdesign.workspace import cartesian_workspace, classify_poses

    start = time.perf_counter()
    d = stack.modules[0]
    cart = cartesian_workspace(d, cells)
    reached = cart.feasible.copy()
    xx, yy = np.meshgrid(cart.x, cart.y, indexing="ij")
    th, ph, valid = inverse(d, xx[reached], yy[reached])
    ok = valid.copy()
    ok[valid] = classify_poses(d, th[valid], ph[valid])
    both = ok.all(axis=-1)
    span = np.zeros(th.shape[0])
    span[both] = np.abs(wrap_angle(th[both, 0] - th[both, 1]))
    spans = np.full(reached.shape, np.nan)
    spans[reached] = span
    flags = np.zeros(reached.shape, dtype=np.uint8)
    boundary = 0.5 * _boundary(reached) * cart.cell_area
    return TipWorkspace(stack, cart.x, cart.y, reached, spans, flags, cart.area, boundary, boundary, 0.0,
                        "cartesian", cells, int(ok.sum()), time.perf_counter() - start)


def tip_samples(samples: int, scrambles: int) -> int:
    """Sobol points of the tip map of ``N >= 3``: as many as the joint estimate's, a power of two."""
    return 1 << max(1, int(samples * scrambles).bit_length() - 1)


def tip_cells_for(stack: Stack, joint_grid: int, tip_cells: int | None) -> int | None:
    """Cells per axis of the tip map that goes with a joint grid [1].

    ``tip_cells`` when given; for one module the joint grid itself (the single module's
    Cartesian grid has as many cells as its torus grid, so a one-module stack's tip area is
    the design's Cartesian area); else ``None`` (:func:`tip_workspace`'s default).
    """
    if tip_cells is None and stack.n_modules == 1:
        return int(joint_grid)
    return tip_cells


def tip_workspace(stack: Stack, cells: int | None = None, grid: int = DEFAULT_TIP_GRID,
                  samples: int = DEFAULT_TIP_SAMPLES, seed: int = 20240611) -> TipWorkspace:
    """The tip's static workspace: area with its error, map, orientation spans, singularity flags.

    Parameters
    ----------
    stack : Stack
    cells : int, optional
        Cells per axis of the map over ``[-H, H]^2``, ``H`` the stack's height [1]
        (default :data:`DEFAULT_TIP_CELLS`, :data:`DEFAULT_SOBOL_TIP_CELLS` for ``N >= 3``;
        for ``N = 1`` the single module's Cartesian grid over its annulus).
    grid : int
        Module 1's joint grid of ``N = 2`` (cells per axis).
    samples : int
        Sobol points of ``N >= 3`` (a power of two).
    seed : int
        Sobol seed.

    Returns
    -------
    TipWorkspace
    """
    if cells is None:
        cells = DEFAULT_SOBOL_TIP_CELLS if stack.n_modules >= 3 else DEFAULT_TIP_CELLS
    if not 4 <= cells <= MAX_TIP_CELLS:
        raise InputError("--tip-cells", f"must be in 4..{MAX_TIP_CELLS}, got {cells}")
    if stack.n_modules == 1:
        return _tip_one(stack, cells)
    if stack.n_modules == 2:
        return _tip_two(stack, grid, cells)
    if samples < 2 or samples & (samples - 1):
        raise InputError("--samples", f"must be a power of two of at least 2, got {samples}")
    return _tip_sobol(stack, samples, cells, seed)
