"""Wrench-feasible workspace and capacity-margin maps: closed form where ``W`` is regular, Clarabel elsewhere.

The methods are those of :mod:`tdesign.workspace`: ``closed-form`` (Cramer everywhere),
``lp`` (the Clarabel programs of :mod:`tdesign.wrench.conic` at every pose: an LP for a
box, an SOCP for a disc and for the capacity margin) and ``auto`` (the closed form
where ``W`` is well conditioned, :data:`tdesign.workspace.CONDITION_THRESHOLD`, Clarabel
elsewhere). The closed form runs chunk by chunk on the thread pool of the workspace.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from tdesign.design import Design
from tdesign.geometry import FloatArray, inverse_trig
from tdesign.regions import NARROW
from tdesign.statics import wrench_matrix
from tdesign.workspace import (
    GridClassification,
    Method,
    _check_method,
    classify_grid,
    grid_axis,
    grid_regions,
    region_grid,
    resolving_regions,
)
from tdesign.wrench import closed_form, conic
from tdesign.wrench.sets import WrenchSet

_CHUNK_ELEMENTS = 1 << 15  # poses per numpy chunk

__all__ = [
    "CapacityMap",
    "PoseMap",
    "capacity_cartesian",
    "capacity_from_wrench",
    "capacity_grid",
    "capacity_map",
    "capacity_poses",
    "narrow_mask",
    "wrench_cartesian",
    "wrench_feasible_poses",
    "wrench_grid",
]

Trig = tuple[FloatArray, FloatArray, FloatArray, FloatArray]
Closed = Callable[[FloatArray, FloatArray, FloatArray, FloatArray], tuple[Any, npt.NDArray[np.bool_]]]
Conic = Callable[[FloatArray, FloatArray], Any]


@dataclass(frozen=True)
class PoseMap:
    """A value per pose of a grid or of a list of poses.

    Attributes
    ----------
    values : ndarray, shape (...)
        Wrench feasibility (bool) or capacity margin [N].
    lp_poses : int
        Poses decided by Clarabel.
    method : str
    seconds : float
        Wall time [s].
    """

    values: npt.NDArray[Any]
    lp_poses: int
    method: str
    seconds: float


def narrow_mask(design: Design, grid: GridClassification) -> npt.NDArray[np.bool_]:
    """The narrow region (:mod:`tdesign.regions`) on a classified torus grid, shape ``(n, n)``.

    The grid's own regions when it resolves the narrow bands (at least
    :func:`tdesign.workspace.region_grid` cells), else each feasible cell takes the
    region of its pose on the cached grid that does.
    """
    if grid.n >= region_grid(design):
        return np.asarray(grid_regions(design, grid).narrow)
    reg = resolving_regions(design)
    th, ph = np.meshgrid(grid.theta, grid.phi, indexing="ij")
    return np.asarray(reg.region_of(th, ph, grid.feasible) == NARROW)


def _evaluate(
    shape: tuple[int, ...],
    chunks: Sequence[Any],
    trig: Callable[[Any], Trig],
    angles: Callable[[tuple[npt.NDArray[np.intp], ...]], tuple[FloatArray, FloatArray]],
    closed: Closed,
    exact: Conic,
    method: str,
    dtype: Any,
) -> PoseMap:
    """Closed form per chunk on the pool, then Clarabel where it is not trusted (or everywhere)."""
    _check_method(method)
    start = time.perf_counter()
    out = np.zeros(shape, dtype=dtype)
    needed = np.ones(shape, dtype=bool) if method == "lp" else np.zeros(shape, dtype=bool)

    def work(chunk: Any) -> None:
        value, well = closed(*trig(chunk))
        out[chunk] = value
        if method == "auto":
            needed[chunk] = ~well

    if method != "lp":
        for chunk in chunks:  # cache-sized numpy chunks (a thread pool gave 1.05x on 2 cores)
            work(chunk)
    idx = np.nonzero(needed)
    if idx[0].size:
        out[idx] = exact(*angles(idx))
    return PoseMap(out, int(idx[0].size), method, time.perf_counter() - start)


def _wrench_kernels(design: Design, wrench_set: WrenchSet) -> tuple[Closed, Conic]:
    def closed(ct: FloatArray, st: FloatArray, cp: FloatArray, sp: FloatArray) -> tuple[Any, Any]:
        sens = closed_form.sensitivity_trig(design, ct, st, cp, sp)
        return closed_form.feasible(sens, wrench_set, design.t_min, design.t_max), sens.well

    def exact(theta: FloatArray, phi: FloatArray) -> Any:
        return conic.set_feasibility(design, wrench_matrix(design, theta, phi), wrench_set).feasible

    return closed, exact


def _capacity_kernels(design: Design) -> tuple[Closed, Conic]:
    """Signed capacity margin: the margin [N] where statically feasible, -1 elsewhere."""

    def closed(ct: FloatArray, st: FloatArray, cp: FloatArray, sp: FloatArray) -> tuple[Any, Any]:
        return closed_form.capacity_trig(design, ct, st, cp, sp)

    def exact(theta: FloatArray, phi: FloatArray) -> Any:
        res = conic.capacity_margin(design, wrench_matrix(design, theta, phi))
        return np.where(res.feasible, res.value, -1.0)

    return closed, exact


def _grid(n: int, kernels: tuple[Closed, Conic], method: str, dtype: Any, mirror: bool = False) -> PoseMap:
    """Evaluate on the ``n x n`` torus grid; with ``mirror`` (a mirror-symmetric quantity, even
    ``n``) only the rows ``theta >= 0`` and the rest by ``(theta, phi) -> (-theta, pi - phi)``."""
    axis = grid_axis(n)
    ct, st = np.cos(axis)[:, None], np.sin(axis)[:, None]
    cp, sp = np.cos(axis)[None, :], np.sin(axis)[None, :]
    mirror = mirror and n % 2 == 0
    first = n // 2 if mirror else 0
    rows = max(1, _CHUNK_ELEMENTS // n)
    chunks = [slice(i - first, min(n, i + rows) - first) for i in range(first, n, rows)]
    half = _evaluate(
        (n - first, n), chunks, lambda r: (ct[first:][r], st[first:][r], cp, sp),
        lambda idx: (axis[first + idx[0]], axis[idx[1]]), *kernels, method, dtype,
    )
    if not mirror:
        return half
    values = np.empty((n, n), dtype=dtype)
    values[first:] = half.values
    values[:first] = half.values[::-1][:, (first - 1 - np.arange(n)) % n]
    return PoseMap(values, half.lp_poses, half.method, half.seconds)


def _poses(trig: Trig, kernels: tuple[Closed, Conic], method: str, dtype: Any) -> PoseMap:
    flat = [np.asarray(a, dtype=float).ravel() for a in np.broadcast_arrays(*trig)]
    size = flat[0].size
    chunks = [slice(i, min(size, i + _CHUNK_ELEMENTS)) for i in range(0, size, _CHUNK_ELEMENTS)]

    def angles(idx: tuple[npt.NDArray[np.intp], ...]) -> tuple[FloatArray, FloatArray]:
        ct, st, cp, sp = (a[idx[0]] for a in flat)
        return np.arctan2(st, ct), np.arctan2(sp, cp)

    result = _evaluate((size,), chunks, lambda p: tuple(a[p] for a in flat), angles, *kernels, method, dtype)
    shape = np.broadcast_shapes(*(np.shape(a) for a in trig))
    return PoseMap(result.values.reshape(shape), result.lp_poses, result.method, result.seconds)


def _angle_trig(theta: npt.ArrayLike, phi: npt.ArrayLike) -> Trig:
    th, ph = np.broadcast_arrays(np.asarray(theta, dtype=float), np.asarray(phi, dtype=float))
    return np.cos(th), np.sin(th), np.cos(ph), np.sin(ph)


def wrench_feasible_poses(
    design: Design, theta: npt.ArrayLike, phi: npt.ArrayLike, wrench_set: WrenchSet, method: Method | str = "auto"
) -> npt.NDArray[np.bool_]:
    """Wrench feasibility of poses ``(theta, phi)`` [rad] of any shape ``(...)``.

    True where ``t_min <= t <= t_max`` balances the weight plus every wrench of the set.
    """
    return _poses(_angle_trig(theta, phi), _wrench_kernels(design, wrench_set), method, bool).values


def capacity_poses(
    design: Design, theta: npt.ArrayLike, phi: npt.ArrayLike, method: Method | str = "auto"
) -> FloatArray:
    """Capacity margin [N] of poses ``(theta, phi)`` [rad]: the largest force radius they resist."""
    signed = _poses(_angle_trig(theta, phi), _capacity_kernels(design), method, float).values
    return np.asarray(np.maximum(signed, 0.0), dtype=float)


def capacity_from_wrench(design: Design, wrench: npt.ArrayLike, method: Method | str = "auto") -> FloatArray:
    """Capacity margin [N] of wrench matrices ``W`` of shape ``(..., 3, 3)``, any platform geometry.

    The closed form where ``W`` is well conditioned, the Clarabel SOCP elsewhere (``auto``).
    """
    _check_method(method)
    w = np.asarray(wrench, dtype=float)
    sens = closed_form.sensitivity_from_wrench(design, w)
    margin = closed_form.capacity(sens, design.t_min, design.t_max)
    exact = np.ones(margin.shape, dtype=bool) if method == "lp" else ~sens.well if method == "auto" else None
    if exact is not None and exact.any():
        margin[exact] = conic.capacity_margin(design, w[exact]).value
    return np.asarray(margin)


def wrench_grid(design: Design, n: int, wrench_set: WrenchSet, method: Method | str = "auto") -> PoseMap:
    """Wrench feasibility on the ``n x n`` cell-centred torus grid, ``values[i, j]`` at ``(theta_i, phi_j)``."""
    return _grid(n, _wrench_kernels(design, wrench_set), method, bool)


def capacity_grid(design: Design, n: int, method: Method | str = "auto") -> PoseMap:
    """Capacity margin [N] on the ``n x n`` cell-centred torus grid, ``values[i, j]`` at ``(theta_i, phi_j)``."""
    result = _grid(n, _capacity_kernels(design), method, float, mirror=True)
    return PoseMap(np.maximum(result.values, 0.0), result.lp_poses, result.method, result.seconds)


def _cartesian(
    design: Design, n: int, kernels: tuple[Closed, Conic], method: str, dtype: Any,
    reduce: Callable[..., Any], mirror: bool = False,
) -> tuple[FloatArray, FloatArray, npt.NDArray[Any], int]:
    """Both assembly branches at every point of the annulus' box, combined by ``reduce`` over branches.

    With ``mirror`` (a quantity symmetric about x = 0) only the half ``x >= 0`` is
    evaluated. Returns ``x, y`` [m], the values ``[i_x, j_y]`` and the Clarabel poses.
    """
    radius = design.l0 + design.h1
    x = np.asarray(-radius + (np.arange(n) + 0.5) * (2.0 * radius / n), dtype=float)
    y = np.asarray(design.h0 - radius + (np.arange(n) + 0.5) * (2.0 * radius / n), dtype=float)
    half = n // 2 if mirror else 0
    ct, st, cp, sp, valid = inverse_trig(design, x[half:, None], y[None, :])
    inside = np.flatnonzero(valid)
    trig = (ct.reshape(-1)[inside], st.reshape(-1)[inside], cp.reshape(-1)[inside], sp.reshape(-1)[inside])
    result = _poses(trig, kernels, method, dtype)
    per_branch = np.zeros(valid.size, dtype=dtype)
    if dtype is float:
        per_branch[:] = -1.0
    per_branch[inside] = result.values
    values = np.empty((n, n), dtype=dtype)
    values[half:] = reduce(per_branch.reshape(valid.shape), axis=-1)
    values[:half] = values[::-1][:half]
    return x, y, values, result.lp_poses


def wrench_cartesian(
    design: Design, n: int, wrench_set: WrenchSet, method: Method | str = "auto"
) -> tuple[FloatArray, FloatArray, npt.NDArray[np.bool_]]:
    """Points P of the ``n x n`` box around the annulus where some assembly branch is wrench-feasible.

    Returns ``x, y`` (cell centres [m]) and ``feasible[i_x, j_y]``; the box is that of
    :func:`tdesign.workspace.cartesian_workspace`.
    """
    x, y, values, _ = _cartesian(design, n, _wrench_kernels(design, wrench_set), method, bool, np.any)
    return x, y, values


def capacity_cartesian(
    design: Design, n: int, method: Method | str = "auto"
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Capacity margin [N] at the points P of the ``n x n`` box around the annulus: the larger of the branches."""
    x, y, values, _ = _cartesian(design, n, _capacity_kernels(design), method, float, np.max, mirror=True)
    return x, y, np.maximum(values, 0.0)


@dataclass(frozen=True)
class CapacityMap:
    """Capacity margin over the static workspace, in joint space and in the plane of P.

    Attributes
    ----------
    grid : GridClassification
        The static workspace on the torus grid.
    joint : ndarray, shape (n, n)
        Capacity margin [N] at ``(theta_i, phi_j)``; 0 off the static workspace.
    x, y : ndarray, shape (n,)
        Cell centres of the plane grid (the box around the annulus) [m].
    plane : ndarray, shape (n, n)
        Capacity margin [N] at ``(x_i, y_j)``, the better assembly branch.
    plane_feasible : ndarray of bool, shape (n, n)
        The static workspace in the plane (some branch feasible).
    lp_poses : int
        Poses decided by Clarabel (joint and plane).
    seconds : float
        Wall time [s].
    """

    grid: GridClassification
    joint: FloatArray
    x: FloatArray
    y: FloatArray
    plane: FloatArray
    plane_feasible: npt.NDArray[np.bool_]
    lp_poses: int
    seconds: float


def capacity_map(design: Design, n: int, method: Method | str = "auto") -> CapacityMap:
    """Static workspace and capacity margin on an ``n x n`` torus grid and an ``n x n`` plane grid."""
    start = time.perf_counter()
    grid = classify_grid(design, n, method)
    joint = capacity_grid(design, n, method)
    x, y, plane, lp_plane = _cartesian(design, n, _capacity_kernels(design), method, float, np.max, mirror=True)
    return CapacityMap(grid, joint.values, x, y, np.maximum(plane, 0.0), plane >= 0.0,
                       joint.lp_poses + lp_plane, time.perf_counter() - start)
