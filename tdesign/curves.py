"""Singularity and tension-boundary curves traced numerically on the torus (paper §3-4).

Curves, in the ``kind`` vocabulary of the CLI and CSV:

``parallel``
    ``det W = 0`` (parallel singularity).
``serial``
    ``phi = theta +- pi/2`` (C0, C1 and P aligned); exact lines, the circles of radii
    ``l0 + h1`` and ``|l0 - h1|`` about C0 in (x, y).
``t_<cable>_<min|max>``
    ``N_i - bound det W = 0`` with ``bound = t_min`` or ``t_max``: the tension of cable
    ``i`` at its bound. The smooth Cramer form is contoured, never the tension itself,
    which jumps through infinity at every parallel singularity (the model, in the docs).

Tracing: the smooth function is sampled on a periodic ``n x n`` node grid of the torus,
padded periodically, contoured by marching squares (``contourpy``), refined onto the
zero set by a few Newton steps along the gradient, then cut at the seams: where a
polyline leaves ``[-pi, pi]^2`` the crossing point is put exactly on the seam (and
refined along it), the piece ends there, and the copy of the curve beyond the seam is
the piece that starts on the opposite side. So no segment ever spans the torus and no
gap is left at a seam; the only points with an angle equal to ``+pi`` are such seam
ends.

``bounds_workspace`` -- the paper's check (§4) that the curve is a boundary of the
static workspace, made precise per point:

* tension boundary of cable ``i``: the two other closed-form tensions are within
  ``[t_min, t_max]`` (to ``1e-9`` of the force scale);
* parallel singularity: a pose at ``2 * (2 pi / n)`` from the point along the normal,
  on either side, is statically feasible (closed form); tensions diverge at a generic
  singular pose, so this is true only where the singularity touches the workspace;
* serial singularity: the pose on the line is statically feasible (closed form): the
  Cartesian image of the workspace folds there, so it is bounded by the circle.

Polylines are split where the flag changes (the pieces share the point of change).
Everything is pure numerics: no files, no plots.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from tdesign.design import Design
from tdesign.display import Plotted, Shown
from tdesign.geometry import CABLE_NAMES, FloatArray, forward
from tdesign.statics import cramer_numerators, tensions

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "BOUNDARY_KINDS",
    "KINDS",
    "CurveSet",
    "Polyline",
    "boundary_cable",
    "boundary_function",
    "feasible_closed_form",
    "serial_lines",
    "trace_curves",
    "trace_zero_set",
]

BOUNDARY_KINDS: tuple[str, ...] = (
    "t_central_min",
    "t_central_max",
    "t_left_min",
    "t_left_max",
    "t_right_min",
    "t_right_max",
)
#: Every curve kind, in plotting and CSV order.
KINDS: tuple[str, ...] = ("parallel", "serial", *BOUNDARY_KINDS)


def boundary_cable(kind: str) -> tuple[int, str]:
    """Cable index (0 central, 1 left, 2 right) and ``"min"``/``"max"`` of a tension boundary."""
    _, cable, which = kind.split("_")
    return CABLE_NAMES.index(cable), which

_TWO_PI = 2.0 * np.pi
_NEWTON_STEPS = 4
_FD_STEP = 1e-6
#: Refined curve points with ``|f|`` above this fraction of the grid's ``max |f|`` are
#: not on the zero set (jumps of ``f``) and are dropped.
_RESIDUAL_RTOL = 1e-6

Function = Callable[[FloatArray, FloatArray], FloatArray]


@dataclass(frozen=True, repr=False)
class Polyline(Shown):
    """One traced piece of a curve, inside ``[-pi, pi]^2``.

    Attributes
    ----------
    kind : str
        One of :data:`KINDS`.
    theta, phi : ndarray, shape (k,)
        Joint angles of the points [rad].
    x, y : ndarray, shape (k,)
        The output point P of each pose through Eq 1 [m].
    bounds_workspace : bool
        Whether this piece bounds the static workspace (module docstring).
    """

    kind: str
    theta: FloatArray
    phi: FloatArray
    x: FloatArray
    y: FloatArray
    bounds_workspace: bool

    def __len__(self) -> int:
        return int(self.theta.shape[0])


@dataclass(frozen=True, repr=False)
class CurveSet(Plotted):
    """All traced curves of a design (result of :func:`trace_curves`).

    Attributes
    ----------
    design : Design
    resolution : int
        Nodes per angle of the sampling grid.
    polylines : tuple of Polyline
        In :data:`KINDS` order; ``curve`` ids in :meth:`to_frame` are their indices.
    seconds : float
        Wall time of the tracing [s].
    """

    design: Design
    resolution: int
    polylines: tuple[Polyline, ...]
    seconds: float

    def by_kind(self, kind: str) -> list[Polyline]:
        """The polylines of one kind."""
        return [p for p in self.polylines if p.kind == kind]

    def separated(
        self, kind: str, space: str = "joint", bounds_workspace: bool | None = None
    ) -> tuple[FloatArray, FloatArray]:
        """Coordinates of all polylines of ``kind`` joined with NaN separators, for plotting.

        Parameters
        ----------
        kind : str
        space : {"joint", "cartesian"}
            ``(theta, phi)`` [rad] or ``(x, y)`` [m].
        bounds_workspace : bool, optional
            Keep only the pieces with this flag.
        """
        parts_a: list[FloatArray] = []
        parts_b: list[FloatArray] = []
        for p in self.by_kind(kind):
            if bounds_workspace is not None and p.bounds_workspace != bounds_workspace:
                continue
            a, b = (p.theta, p.phi) if space == "joint" else (p.x, p.y)
            parts_a += [a, np.array([np.nan])]
            parts_b += [b, np.array([np.nan])]
        if not parts_a:
            return np.empty(0), np.empty(0)
        return np.concatenate(parts_a), np.concatenate(parts_b)

    def to_frame(self) -> pd.DataFrame:
        """One row per point: ``kind, curve, bounds_workspace, point, theta, phi, x, y``.

        ``curve`` identifies the polyline (no NaN separator rows); ``point`` is the
        index of the point along it. Angles in rad, coordinates in m.
        """
        import pandas as pd

        columns: dict[str, list[Any]] = {
            k: [] for k in ("kind", "curve", "bounds_workspace", "point", "theta", "phi", "x", "y")
        }
        for cid, p in enumerate(self.polylines):
            k = len(p)
            columns["kind"] += [p.kind] * k
            columns["curve"] += [cid] * k
            columns["bounds_workspace"] += [bool(p.bounds_workspace)] * k
            columns["point"] += list(range(k))
            for name in ("theta", "phi", "x", "y"):
                columns[name] += getattr(p, name).tolist()
        return pd.DataFrame(columns)


def _check_kind(kind: str) -> None:
    if kind not in KINDS:
        from tdesign.errors import InputError

        raise InputError("curve", f"unknown curve kind {kind!r} (known: {', '.join(KINDS)})")


def boundary_function(
    design: Design, kind: str, theta: npt.ArrayLike, phi: npt.ArrayLike
) -> FloatArray:
    """The smooth function whose zero set is the curve ``kind``, batch-first.

    Parameters
    ----------
    design : Design
    kind : str
        ``"parallel"`` (``det W`` [m]), ``"serial"`` (``cos(phi - theta)`` [1]) or a
        tension boundary (``N_i - bound det W`` [N m]).
    theta, phi : array_like
        Joint angles [rad], broadcast together.

    Returns
    -------
    ndarray, shape (...)
    """
    _check_kind(kind)
    th = np.asarray(theta, dtype=float)
    ph = np.asarray(phi, dtype=float)
    if kind == "serial":
        return np.asarray(np.cos(ph - th) + 0.0 * th)
    numerators, det = cramer_numerators(design, th, ph)
    return _grid_values(design, kind, numerators, det)


def _grid_values(design: Design, kind: str, numerators: FloatArray, det: FloatArray) -> FloatArray:
    """:func:`boundary_function` of a non-serial ``kind`` from precomputed ``N`` and ``det W``."""
    if kind == "parallel":
        return det
    cable, which = boundary_cable(kind)
    bound = design.t_min if which == "min" else design.t_max
    return np.asarray(numerators[..., cable] - bound * det)


def feasible_closed_form(
    design: Design, theta: npt.ArrayLike, phi: npt.ArrayLike, rtol: float = 1e-9
) -> npt.NDArray[np.bool_]:
    """Static feasibility by the closed form ``t = N / det W`` (False at singular poses).

    Parameters
    ----------
    rtol : float
        Tolerance on the bounds, relative to ``max(1, t_max, m g)`` [1].
    """
    t = tensions(design, theta, phi)
    tol = rtol * max(1.0, abs(design.t_max), design.weight)
    with np.errstate(invalid="ignore"):
        ok = (t >= design.t_min - tol) & (t <= design.t_max + tol)
    return np.asarray(np.all(ok, axis=-1))


def _gradient(func: Function, th: FloatArray, ph: FloatArray) -> tuple[FloatArray, FloatArray]:
    h = _FD_STEP
    gt = (func(th + h, ph) - func(th - h, ph)) / (2 * h)
    gp = (func(th, ph + h) - func(th, ph - h)) / (2 * h)
    return gt, gp


def _accept(
    func: Function,
    origin: tuple[FloatArray, FloatArray],
    current: tuple[FloatArray, FloatArray, FloatArray],
    step: tuple[FloatArray, FloatArray],
    max_shift: float,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Take a step only where it lowers ``|func|`` and stays within ``max_shift`` of the origin.

    This safeguard keeps points put where the gradient nearly vanishes (crossings of
    two branches, double zeros), instead of letting Newton throw them off the curve.
    """
    th, ph, f = current
    cand_t = th + np.nan_to_num(step[0])
    cand_p = ph + np.nan_to_num(step[1])
    cand_f = func(cand_t, cand_p)
    near = np.hypot(cand_t - origin[0], cand_p - origin[1]) <= max_shift
    ok = near & (np.abs(cand_f) < np.abs(f))
    return np.where(ok, cand_t, th), np.where(ok, cand_p, ph), np.where(ok, cand_f, f)


def _newton(
    func: Function, th: FloatArray, ph: FloatArray, max_shift: float
) -> tuple[FloatArray, FloatArray]:
    """Project points onto ``func = 0`` along the gradient, safeguarded (:func:`_accept`)."""
    origin = (th, ph)
    f = func(th, ph)
    for _ in range(_NEWTON_STEPS):
        gt, gp = _gradient(func, th, ph)
        g2 = gt * gt + gp * gp
        with np.errstate(divide="ignore", invalid="ignore"):
            dt = np.where(g2 > 0, -f * gt / g2, 0.0)
            dp = np.where(g2 > 0, -f * gp / g2, 0.0)
        th, ph, f = _accept(func, origin, (th, ph, f), (dt, dp), max_shift)
    return th, ph


def _newton_1d(
    func: Function, th: FloatArray, ph: FloatArray, along_phi: bool, max_shift: float
) -> tuple[FloatArray, FloatArray]:
    """Refine seam points along the seam only (the other angle held fixed), safeguarded."""
    origin = (th, ph)
    f = func(th, ph)
    h = _FD_STEP
    for _ in range(_NEWTON_STEPS):
        if along_phi:
            d = (func(th, ph + h) - func(th, ph - h)) / (2 * h)
        else:
            d = (func(th + h, ph) - func(th - h, ph)) / (2 * h)
        with np.errstate(divide="ignore", invalid="ignore"):
            delta = np.where(d != 0, -f / d, 0.0)
        zero = np.zeros_like(delta)
        step = (zero, delta) if along_phi else (delta, zero)
        th, ph, f = _accept(func, origin, (th, ph, f), step, max_shift)
    return th, ph


def _tile(a: FloatArray) -> npt.NDArray[np.int64]:
    """Index of the ``2 pi`` period holding each angle; ``+pi`` belongs to period 0."""
    k = np.floor((a + np.pi) / _TWO_PI).astype(np.int64)
    return np.asarray(
        np.where(np.isclose(a, np.pi + _TWO_PI * (k - 1), atol=1e-12, rtol=0), k - 1, k)
    )


def _cut_at_seams(
    th: FloatArray, ph: FloatArray
) -> Iterator[tuple[FloatArray, FloatArray, npt.NDArray[np.int64]]]:
    """Split an unwrapped polyline into the pieces inside ``[-pi, pi]^2``.

    Yields each piece with a flag per point: 0 for a point of the input, 1 (2) for a
    point inserted on a theta (phi) seam.
    """
    kt, kp = _tile(th), _tile(ph)
    pieces: list[tuple[list[float], list[float], list[int]]] = []
    cur_t: list[float] = []
    cur_p: list[float] = []
    cur_seam: list[int] = []
    for idx in range(len(th)):
        if idx > 0 and (kt[idx] != kt[idx - 1] or kp[idx] != kp[idx - 1]):
            # Crossing parameters of every seam line between the two points.
            t0, p0, t1, p1 = th[idx - 1], ph[idx - 1], th[idx], ph[idx]
            events: list[tuple[float, int]] = []
            for a0, a1, k0, k1, axis in (
                (t0, t1, kt[idx - 1], kt[idx], 1),
                (p0, p1, kp[idx - 1], kp[idx], 2),
            ):
                # Seams between the tiles, consistent with _tile's convention at +-pi.
                for m in range(min(k0, k1), max(k0, k1)):
                    frac = (np.pi + _TWO_PI * m - a0) / (a1 - a0) if a1 != a0 else 0.0
                    events.append((float(np.clip(frac, 0.0, 1.0)), axis))
            for s, axis in sorted(events):
                ct = t0 + s * (t1 - t0)
                cp = p0 + s * (p1 - p0)
                # The crossing point ends one piece and starts the next.
                if cur_t:
                    pieces.append(([*cur_t, ct], [*cur_p, cp], [*cur_seam, axis]))
                cur_t, cur_p, cur_seam = [ct], [cp], [axis]
        cur_t.append(th[idx])
        cur_p.append(ph[idx])
        cur_seam.append(0)
    if cur_t:
        pieces.append((cur_t, cur_p, cur_seam))
    for pt, pp, seam_list in pieces:
        a = np.asarray(pt)
        b = np.asarray(pp)
        seam = np.asarray(seam_list)
        keep = np.ones(len(a), dtype=bool)
        keep[1:] = (np.diff(a) != 0) | (np.diff(b) != 0)
        a, b, seam = a[keep], b[keep], seam[keep]
        # Keep the pieces in the central tile; the others are periodic copies.
        mid = len(a) // 2
        ref_t = 0.5 * (a[0] + a[-1]) if len(a) < 3 else a[mid]
        ref_p = 0.5 * (b[0] + b[-1]) if len(b) < 3 else b[mid]
        if _tile(np.asarray(ref_t)) != 0 or _tile(np.asarray(ref_p)) != 0:
            continue
        if len(a) >= 2:
            yield a, b, seam


def trace_zero_set(
    func: Function, n: int, values: FloatArray | None = None
) -> list[tuple[FloatArray, FloatArray]]:
    """Polylines of the zero set of a smooth ``2 pi``-periodic function on the torus.

    Parameters
    ----------
    func : callable
        ``func(theta, phi) -> values``, batch-first, periodic in both angles.
    n : int
        Nodes per angle of the sampling grid (spacing ``2 pi / n``).
    values : ndarray, shape (n, n), optional
        ``func`` on the nodes ``-pi + k 2 pi / n`` (``[i_theta, j_phi]``), when the
        caller has it already.

    Returns
    -------
    list of (theta, phi)
        Arrays of points [rad] in ``[-pi, pi]``; pieces are cut at the seams, with
        their seam end points exactly on ``+-pi``.
    """
    import contourpy

    step = _TWO_PI / n
    nodes = -np.pi + np.arange(n) * step
    if values is None:
        th, ph = np.meshgrid(nodes, nodes, indexing="ij")
        values = func(th, ph)
    padded = np.pad(values, ((1, 2), (1, 2)), mode="wrap")
    axis = -np.pi + np.arange(-1, n + 2) * step
    gen = contourpy.contour_generator(x=axis, y=axis, z=padded.T)
    # Marching squares also "finds" zeros where the function jumps (a lateral cable of
    # zero length makes its unit vector, and so N_i, discontinuous): such points stay
    # far from zero after refinement and are dropped, splitting the polyline there.
    tol = _RESIDUAL_RTOL * float(np.max(np.abs(values)))
    pieces: list[tuple[FloatArray, FloatArray, npt.NDArray[np.int64]]] = []
    for line in gen.lines(0.0):
        pts = np.asarray(line, dtype=float)
        if len(pts) < 2:
            continue
        lt, lp = _newton(func, pts[:, 0], pts[:, 1], max_shift=0.5 * step)
        good = np.abs(func(lt, lp)) <= tol
        closed = bool(np.allclose(pts[0], pts[-1], rtol=0, atol=1e-12))
        if closed:
            # Start a closed loop at a point to be cut away (off the central tile, or off
            # the zero set), so that the pieces kept come out whole.
            cut = np.flatnonzero((_tile(lt) != 0) | (_tile(lp) != 0) | ~good)
            if cut.size:
                r = int(cut[0])
                lt = np.concatenate([lt[r:-1], lt[: r + 1]])
                lp = np.concatenate([lp[r:-1], lp[: r + 1]])
                good = np.concatenate([good[r:-1], good[: r + 1]])
        for run in _runs(good):
            pieces.extend(_cut_at_seams(lt[run], lp[run]))
    out: list[tuple[FloatArray, FloatArray]] = []
    for a, b, seam in pieces:
        for axis_flag, along_phi in ((1, True), (2, False)):
            sel = seam == axis_flag
            if sel.any():
                rt, rp = _newton_1d(func, a[sel], b[sel], along_phi, max_shift=step)
                a[sel], b[sel] = rt, rp
                # Seam points sit exactly on the seam.
                if axis_flag == 1:
                    a[sel] = np.where(a[sel] > 0, np.pi, -np.pi)
                else:
                    b[sel] = np.where(b[sel] > 0, np.pi, -np.pi)
        out.append((a, b))
    return out


def _runs(mask: npt.NDArray[np.bool_]) -> list[slice]:
    """Slices of the runs of at least two consecutive True values."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(np.int8), [0]])))
    return [slice(a, b) for a, b in zip(edges[::2], edges[1::2], strict=True) if b - a >= 2]


def serial_lines(n: int) -> list[tuple[FloatArray, FloatArray]]:
    """``phi = theta +- pi/2`` as seam-cut pieces (exact)."""
    theta = np.linspace(-np.pi, np.pi, n + 1)
    out = []
    for sign in (1.0, -1.0):
        # The line leaves the square through the phi seam: its periodic copies (k = +-1)
        # hold the part that comes back on the other side.
        for k in (-1, 0, 1):
            phi = theta + sign * np.pi / 2 + _TWO_PI * k
            for a, b, _ in _cut_at_seams(theta, phi):
                out.append((a, b))
    return out


def _flags(
    design: Design, kind: str, th: FloatArray, ph: FloatArray, delta: float
) -> npt.NDArray[np.bool_]:
    """Per-point ``bounds_workspace`` (module docstring)."""
    if kind == "serial":
        return feasible_closed_form(design, th, ph)
    if kind == "parallel":
        func: Function = lambda a, b: boundary_function(design, "parallel", a, b)  # noqa: E731
        gt, gp = _gradient(func, th, ph)
        norm = np.hypot(gt, gp)
        with np.errstate(divide="ignore", invalid="ignore"):
            nt = np.where(norm > 0, gt / norm, 0.0)
            np_ = np.where(norm > 0, gp / norm, 0.0)
        plus = feasible_closed_form(design, th + delta * nt, ph + delta * np_)
        minus = feasible_closed_form(design, th - delta * nt, ph - delta * np_)
        return np.asarray(plus | minus)
    i, _ = boundary_cable(kind)
    t = tensions(design, th, ph)
    tol = 1e-9 * max(1.0, abs(design.t_max), design.weight)
    others = [j for j in range(3) if j != i]
    with np.errstate(invalid="ignore"):
        ok = (t[..., others] >= design.t_min - tol) & (t[..., others] <= design.t_max + tol)
    return np.asarray(np.all(ok, axis=-1))


def _split_by_flag(
    th: FloatArray, ph: FloatArray, flags: npt.NDArray[np.bool_]
) -> Iterator[tuple[FloatArray, FloatArray, bool]]:
    """Runs of equal flag; consecutive runs share their boundary point."""
    change = np.flatnonzero(flags[1:] != flags[:-1]) + 1
    starts = np.concatenate([[0], change])
    ends = np.concatenate([change, [len(th) - 1]])
    for s, e in zip(starts, ends, strict=True):
        # A run of one point at the start takes the next point to stay a segment.
        stop = max(e, s + 1) if e < len(th) - 1 else len(th) - 1
        piece = slice(s, stop + 1)
        if stop - s >= 1:
            yield th[piece], ph[piece], bool(flags[s])


def trace_curves(design: Design, resolution: int = 720, kinds: tuple[str, ...] = KINDS) -> CurveSet:
    """Trace the singularity and tension-boundary curves of a design on the torus.

    Parameters
    ----------
    design : Design
    resolution : int
        Nodes per angle of the sampling grid (spacing ``2 pi / resolution``).
    kinds : tuple of str
        Subset of :data:`KINDS`.

    Returns
    -------
    CurveSet
        Polylines in ``(theta, phi)`` [rad] with their ``(x, y)`` images [m] and the
        ``bounds_workspace`` flag, split at the seams and where the flag changes.

    Raises
    ------
    tdesign.errors.InputError
        Unknown kind or a resolution below 16.
    """
    for kind in kinds:
        _check_kind(kind)
    if resolution < 16:
        from tdesign.errors import InputError

        raise InputError("resolution", f"must be at least 16, got {resolution}")
    start = time.perf_counter()
    step = _TWO_PI / resolution
    nodes = -np.pi + np.arange(resolution) * step
    # N_i and det W on the sampling grid once, for every tension boundary and det W itself.
    numerators, det = cramer_numerators(design, *np.meshgrid(nodes, nodes, indexing="ij"))
    polylines: list[Polyline] = []
    for kind in KINDS:
        if kind not in kinds:
            continue
        if kind == "serial":
            raw = serial_lines(resolution)
        else:
            raw = trace_zero_set(
                functools.partial(boundary_function, design, kind),
                resolution,
                _grid_values(design, kind, numerators, det),
            )
        for th_raw, ph_raw in raw:
            th = np.clip(th_raw, -np.pi, np.pi)
            ph = np.clip(ph_raw, -np.pi, np.pi)
            flags = _flags(design, kind, th, ph, 2.0 * step)
            for a, b, flag in _split_by_flag(th, ph, flags):
                p = forward(design, a, b)
                polylines.append(
                    Polyline(kind, a.copy(), b.copy(), p[:, 0].copy(), p[:, 1].copy(), flag)
                )
    return CurveSet(design, resolution, tuple(polylines), time.perf_counter() - start)
