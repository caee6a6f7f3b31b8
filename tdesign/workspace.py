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
thread pool (numpy releases the GIL). Components of the workspace are joined across
both seams of the torus; each is labelled narrow, suspended or mixed (MODEL.md).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from tdesign.design import Design
from tdesign.geometry import FloatArray, attachment_points, forward, inverse_trig
from tdesign.lp import feasibility
from tdesign.statics import det_w, hadamard_ratio, tensions

__all__ = [
    "METHODS",
    "CartesianWorkspace",
    "Component",
    "GridClassification",
    "Method",
    "WorkspaceSummary",
    "cartesian_workspace",
    "classify_grid",
    "classify_poses",
    "components",
    "grid_axis",
    "pose_report",
    "region_labels",
    "summarize",
]

Method = Literal["auto", "closed-form", "lp"]
METHODS: tuple[str, ...] = ("auto", "closed-form", "lp")

#: Below this conditioning proxy ``|det W| / (1 + arm^2)^(3/2)`` (a lower bound of the
#: Hadamard ratio of ``W``) the closed form is not trusted and the LP decides.
CONDITION_THRESHOLD = 1e-7
_CHUNK_POSES = 1 << 16


def grid_axis(n: int) -> FloatArray:
    """Cell centres of ``n`` equal cells on ``[-pi, pi)`` [rad]."""
    return np.asarray(-np.pi + (np.arange(n) + 0.5) * (2.0 * np.pi / n), dtype=float)


def _condition_scale(design: Design) -> float:
    arm = max(design.h1, design.b1 / 2.0)
    return float(CONDITION_THRESHOLD * (1.0 + arm * arm) ** 1.5)


#: Grids smaller than this run the serial kernels: starting threads costs more than it saves.
_PARALLEL_CELLS = 1 << 20


def _parallel(cells: int) -> bool:
    """True when a kernel over ``cells`` grid cells should use the kernel threads."""
    from tdesign.kernels import kernel_threads

    return cells >= _PARALLEL_CELLS and kernel_threads() > 1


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
        Both lateral moving attachments above the base line (narrow-region poses).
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
    # it maps cell (i, j) to (n-1-i, n/2-1-j mod n), so half the rows suffice.
    mirror = n % 2 == 0
    first_row = n // 2 if mirror else 0
    parallel = _parallel(n * n)
    rows = kg.grid_rows if parallel else kg.grid_rows_serial
    counts = np.zeros(n, dtype=np.int64)
    rows(design_params(design), _condition_scale(design), cos, sin, cos, sin, first_row,
         method == "closed-form", state, antagonistic, counts)
    if mirror:
        cols = (n // 2 - 1 - np.arange(n)) % n
        mirror_rows = kg.mirror_rows if parallel else kg.mirror_rows_serial
        mirror_rows(state, cols)
        mirror_rows(antagonistic, cols)
        counts[: n // 2] = counts[n // 2 :][::-1]
    if method == "lp":
        state.fill(kg.UNDECIDED)
        counts.fill(n)
    idx = kg.undecided(state, counts)
    if idx.size:
        result = feasibility(design, axis[idx // n], axis[idx % n])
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
        state[idx] = feasibility(design, *angles).feasible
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


def region_labels(
    feasible: npt.NDArray[np.bool_], antagonistic: npt.NDArray[np.bool_]
) -> npt.NDArray[np.str_]:
    """``"narrow"``, ``"suspended"`` or ``"none"`` (infeasible) per pose."""
    return np.where(feasible, np.where(antagonistic, "narrow", "suspended"), "none")


@dataclass(frozen=True)
class Component:
    """A connected component of the static workspace on the torus.

    ``theta_range`` and ``phi_range`` are the shortest arcs ``[lo, hi]`` covering the
    component [rad]; ``hi`` exceeds ``pi`` when the arc wraps across the seam.
    """

    area_rad2: float
    cells: int
    region: str
    narrow_share: float
    theta_range: tuple[float, float]
    phi_range: tuple[float, float]

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python view for JSON."""
        return {
            "area_rad2": self.area_rad2,
            "cells": self.cells,
            "region": self.region,
            "narrow_share": self.narrow_share,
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


def components(
    grid: GridClassification, mask: npt.NDArray[np.bool_] | None = None
) -> list[Component]:
    """Connected components (4-neighbour) of the feasible set, joined across both seams.

    Sorted by decreasing area; ties by their first cell, so the order is reproducible.
    Found from the runs of the mask (:mod:`tdesign.kernels.labels`): no label image.
    """
    from tdesign.kernels import labels as kl

    feasible = np.ascontiguousarray(grid.feasible if mask is None else mask)
    n, m = feasible.shape
    parallel = _parallel(n * m)
    counts = np.empty(n, dtype=np.int64)
    (kl.row_runs if parallel else kl.row_runs_serial)(feasible, counts)
    offsets = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    start = np.empty(offsets[-1], dtype=np.int64)
    stop = np.empty(offsets[-1], dtype=np.int64)
    (kl.fill_runs if parallel else kl.fill_runs_serial)(feasible, offsets, start, stop)
    comp, n_comp = kl.components_of_runs(offsets, start, stop, m)
    if n_comp == 0:
        return []
    cells, narrow, first = kl.run_stats(offsets, start, stop, comp, n_comp, grid.antagonistic, m)
    rows = np.repeat(np.arange(n), counts)
    by_row = np.lexsort((rows, comp))  # runs are in row order: sorted by (comp, row)
    theta_arc = kl.circular_arcs(comp[by_row], rows[by_row], rows[by_row] + 1, n_comp, n)
    by_col = np.lexsort((start, comp))
    phi_arc = kl.circular_arcs(comp[by_col], start[by_col], stop[by_col], n_comp, m)
    order = sorted(range(n_comp), key=lambda k: (-cells[k], first[k]))
    out = []
    for k in order:
        share = float(narrow[k] / cells[k])
        region = "narrow" if share == 1.0 else "suspended" if share == 0.0 else "mixed"
        out.append(
            Component(
                area_rad2=float(cells[k] * grid.cell_area),
                cells=int(cells[k]),
                region=region,
                narrow_share=share,
                theta_range=_arc(int(theta_arc[0][k]), int(theta_arc[1][k]), grid.theta),
                phi_range=_arc(int(phi_arc[0][k]), int(phi_arc[1][k]), grid.phi),
            )
        )
    return out


@dataclass(frozen=True)
class CartesianWorkspace:
    """Static workspace in the plane of P, on an ``n x n`` grid of the annulus' box.

    A point belongs when either assembly branch is feasible; it is narrow when a
    feasible branch is antagonistic, suspended otherwise.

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
    todo = kc.undecided_branches(code, half)
    if len(todo):
        ct, st, cp, sp, _ = inverse_trig(design, x[todo[:, 0]], y[todo[:, 1]])
        b = todo[:, 2]
        rows = np.arange(len(todo))
        angles = (np.arctan2(st[rows, b], ct[rows, b]), np.arctan2(sp[rows, b], cp[rows, b]))
        ok = feasibility(design, *angles).feasible
        np.bitwise_or.at(code, (todo[ok, 0], todo[ok, 1]), (kc.FEAS << todo[ok, 2]).astype(np.uint8))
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


@dataclass(frozen=True)
class WorkspaceSummary:
    """Figures of a static workspace (joint and Cartesian), see :func:`summarize`.

    ``components`` are those of the whole workspace (region ``mixed`` when one holds
    narrow and suspended poses); ``narrow_components`` those of the narrow region alone.
    """

    grid: GridClassification
    components: list[Component]
    narrow_components: list[Component]
    cartesian: CartesianWorkspace
    seconds: float
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """The JSON summary of ``tdesign workspace``."""
        g = self.grid
        total = g.n * g.n
        narrow = g.feasible & g.antagonistic
        return {
            "grid": g.n,
            "method": g.method,
            "joint_fraction": float(g.feasible.sum() / total),
            "joint_area_rad2": float(g.feasible.sum() * g.cell_area),
            "narrow_joint_fraction": float(narrow.sum() / total),
            "narrow_joint_area_rad2": float(narrow.sum() * g.cell_area),
            "suspended_joint_area_rad2": float((g.feasible & ~g.antagonistic).sum() * g.cell_area),
            "cartesian_area_m2": self.cartesian.area,
            "narrow_cartesian_area_m2": self.cartesian.narrow_area,
            "suspended_cartesian_area_m2": self.cartesian.area - self.cartesian.narrow_area,
            "n_components": len(self.components),
            "components": [c.to_dict() for c in self.components],
            "n_narrow_components": len(self.narrow_components),
            "narrow_components": [c.to_dict() for c in self.narrow_components],
            "lp_poses": g.lp_poses,
            "classify_seconds": g.seconds,
            "seconds": self.seconds,
            **self.extra,
        }


def summarize(design: Design, n: int, method: Method | str = "auto") -> WorkspaceSummary:
    """Classify the joint grid, find its components and map it to (x, y).

    Parameters
    ----------
    design : Design
    n : int
        Cells per axis, in joint space and in the Cartesian box.
    method : {"auto", "closed-form", "lp"}
    """
    start = time.perf_counter()
    grid = classify_grid(design, n, method)
    comps = components(grid)
    narrow = components(grid, grid.feasible & grid.antagonistic)
    cart = cartesian_workspace(design, n, method)
    return WorkspaceSummary(grid, comps, narrow, cart, time.perf_counter() - start)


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
    says ``"lp"``; elsewhere they are Cramer's (``"closed-form"``).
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
    region = ("narrow" if antag else "suspended") if feasible else "none"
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
        "tension_source": source,
        "lp_slack": float(lp.slack[0]),
        "tensions": {"t_central": float(t[0]), "t_left": float(t[1]), "t_right": float(t[2])},
    }
