"""Joint-space static workspace of a stack: the feasible share of the 2N-torus.

- ``N = 1``: the single module's grid classification (:func:`tdesign.workspace.classify_grid`),
  the same numbers.
- ``N = 2``: the ``n^4`` cell-centred grid of the 4-torus, counted exactly by the kernels of
  :mod:`tdesign.kernels.stack_grid` in ``O(n^3)`` pose evaluations (module 1's feasibility
  at fixed ``(theta_1, phi_1)`` is an interval of the moment module 2's weight puts on it).
- ``N >= 3``: a scrambled Sobol estimate (:mod:`scipy.stats.qmc`, fixed seed) from
  ``scrambles`` independent scrambles of ``samples`` points each; the confidence interval
  is Student's t over the scrambles (each scramble is an unbiased estimate).

Each result also gives, per module, the share of the torus where that module's tensions
are out of bounds (the poses it limits) and the share where it alone is.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from tdesign.display import Shown
from tdesign.errors import InputError
from tdesign.geometry import FloatArray
from tdesign.stack.model import Stack

__all__ = [
    "DEFAULT_SAMPLES",
    "DEFAULT_SCRAMBLES",
    "SOBOL_SEED",
    "StackWorkspace",
    "TwoModuleGrid",
    "check_stack_grid",
    "joint_workspace",
    "two_module_grid",
]

#: Sobol points per scramble of the ``N >= 3`` estimate (a power of two).
DEFAULT_SAMPLES = 1 << 18
#: Independent scrambles of the ``N >= 3`` estimate (the confidence interval's sample).
DEFAULT_SCRAMBLES = 8
#: Seed of the first scramble; scramble ``r`` uses ``SOBOL_SEED + r``.
SOBOL_SEED = 20240611
#: Relative tension tolerance of the rounding band of a grid count (times ``max(1, t_max)``).
ROUNDING_TOLERANCE = 1e-9
#: Confidence level of the Sobol interval.
CONFIDENCE = 0.95
#: Peak memory of the 4-torus count per ``(theta_1, theta_2, phi_2)`` cell [bytes]: a state
#: byte, the moment, its sorted copies and the sort order; measured 60 (peak resident memory
#: of grid 160 less that of grid 16).
STACK_BYTES_PER_CELL = 64
#: Wall time per ``(theta_1, theta_2, phi_2)`` cell of the 4-torus count with its rounding
#: band (three counts) [s]: measured 4e-7 at grid 64 on a loaded 2-core machine, taken generous.
STACK_SECONDS_PER_CELL = 1e-6
#: Largest 4-torus grid accepted (``n^3`` cells are held at once).
MAX_STACK_GRID = 1024
#: Wall time per module and Sobol point [s], generous.
SOBOL_SECONDS_PER_POINT = 2e-6


def check_stack_grid(key: str, stack: Stack, grid: int, samples: int = DEFAULT_SAMPLES,
                     scrambles: int = DEFAULT_SCRAMBLES) -> None:
    """Refuse, before any work, a 2N-torus computation that would not fit or not end.

    The style of :mod:`tdesign.limits`: the estimate and the limit in one line.
    """
    from tdesign.limits import MAX_SECONDS, _check_memory, _duration, check_grid

    n_mod = stack.n_modules
    if n_mod == 1:
        check_grid(key, grid)
        return
    if n_mod == 2:
        if grid < 2:
            raise InputError(key, f"must be at least 2, got {grid}")
        if grid > MAX_STACK_GRID:
            raise InputError(key, f"grid {grid} of the 4-torus exceeds the limit of {MAX_STACK_GRID} "
                             f"({MAX_STACK_GRID}^3 cells are held in memory at once)")
        cells = float(grid) ** 3
        seconds = cells * STACK_SECONDS_PER_CELL
        if seconds > MAX_SECONDS:
            raise InputError(key, f"grid {grid} would take about {_duration(seconds)}, more than the "
                             f"{_duration(MAX_SECONDS)} limit")
        _check_memory(key, cells * STACK_BYTES_PER_CELL, f"4-torus grid {grid}, {STACK_BYTES_PER_CELL} bytes "
                      "per (theta_1, theta_2, phi_2) cell")
        return
    if samples < 2 or samples & (samples - 1):
        raise InputError("--samples", f"must be a power of two of at least 2 (Sobol points), got {samples}")
    if scrambles < 2:
        raise InputError("--scrambles", f"must be at least 2 (the confidence interval needs two), got {scrambles}")
    seconds = float(samples) * scrambles * n_mod * SOBOL_SECONDS_PER_POINT
    if seconds > MAX_SECONDS:
        raise InputError("--samples", f"{samples} x {scrambles} Sobol points would take about "
                         f"{_duration(seconds)}, more than the {_duration(MAX_SECONDS)} limit")


@dataclass(frozen=True, repr=False)
class StackWorkspace(Shown):
    """The feasible share of a stack's 2N-torus (see :func:`joint_workspace`).

    Attributes
    ----------
    stack : Stack
    method : str
        ``"grid"`` (cell centres, exact count) or ``"sobol"`` (estimate).
    resolution : int
        Cells per axis (grid) or Sobol points per scramble.
    joint_fraction : float
        Feasible share of the 2N-torus.
    ci_low, ci_high : float
        Its confidence interval (equal to it for a grid count).
    module_limits : tuple of float
        Per module, the share of the torus where its tensions are out of bounds.
    module_alone : tuple of float
        Per module, the share where it is the only module out of bounds.
    lp_poses : int
        Module poses decided by the LP (grid: module cells; Sobol: points).
    scrambles : int
    seconds : float
    rounding_band : (float, float) or None
        Grid of two modules: the share with every bound tightened, and loosened, by
        :data:`ROUNDING_TOLERANCE` of ``t_max``. Grid poses with a tension that close to a
        bound are decided by rounding (the grid can hit a singular set exactly, e.g. a
        module aligned with its load, both lateral tensions 0 up to 1e-15 N): the band says
        how much of the count rests on such ties.
    """

    stack: Stack
    method: str
    resolution: int
    joint_fraction: float
    ci_low: float
    ci_high: float
    module_limits: tuple[float, ...]
    module_alone: tuple[float, ...]
    lp_poses: int
    scrambles: int
    seconds: float
    rounding_band: tuple[float, float] | None = None

    def to_dict(self) -> dict[str, Any]:
        """The JSON of ``tdesign workspace STACK``."""
        return {
            "stack": self.stack.name,
            "n_modules": self.stack.n_modules,
            "joint_method": self.method,
            "grid" if self.method == "grid" else "samples": self.resolution,
            "scrambles": self.scrambles if self.method == "sobol" else None,
            "joint_fraction": self.joint_fraction,
            "joint_fraction_ci_low": self.ci_low,
            "joint_fraction_ci_high": self.ci_high,
            "confidence": CONFIDENCE if self.method == "sobol" else None,
            "modules": [
                {"module": k + 1, "limited_fraction": lim, "limited_alone_fraction": alone}
                for k, (lim, alone) in enumerate(zip(self.module_limits, self.module_alone, strict=True))
            ],
            "joint_fraction_rounding_band": None if self.rounding_band is None else list(self.rounding_band),
            "lp_poses": self.lp_poses,
            "joint_seconds": self.seconds,
        }


@dataclass(frozen=True)
class TwoModuleGrid:
    """The 4-torus of a two-module stack on an ``n^4`` cell-centred grid.

    Arrays are indexed by ``i`` (``theta_1``), ``j`` (``phi_1``) and the pair
    ``q = k n + l`` of ``(theta_2[k], phi_2[l])``.

    Attributes
    ----------
    axis : ndarray, shape (n,)
        Cell centres of every angle [rad].
    upper_feasible : ndarray of bool, shape (n, n^2)
        Module 2 feasible at ``(theta_1[i], theta_2, phi_2)``.
    moment : ndarray, shape (n, n^2)
        The moment of body 2's weight about P_1, module 1's ``m_z`` [N m].
    low, high : ndarray, shape (n, n)
        Module 1 is feasible at ``(theta_1[i], phi_1[j])`` for ``low <= m_z <= high``.
    in_all, in_feasible : ndarray of int64, shape (n, n)
        Pairs with ``m_z`` in the interval: all of them, and those where module 2 is feasible.
    lp_poses : int
        Module poses decided by the LP.
    order, upper_sorted, upper_count : ndarray
        Per row ``i`` the pairs where module 2 is feasible sorted by moment
        (``order[i, :upper_count[i]]``) and their moments.
    """

    axis: FloatArray
    upper_feasible: npt.NDArray[np.bool_]
    moment: FloatArray
    low: FloatArray
    high: FloatArray
    in_all: npt.NDArray[np.int64]
    in_feasible: npt.NDArray[np.int64]
    lp_poses: int
    order: npt.NDArray[np.int64]
    upper_sorted: FloatArray
    upper_count: npt.NDArray[np.int64]

    @property
    def n(self) -> int:
        """Cells per axis."""
        return int(self.axis.size)

    @property
    def feasible_count(self) -> int:
        """Feasible poses of the ``n^4`` grid."""
        return int(self.in_feasible.sum())


def two_module_grid(stack: Stack, n: int, method: str = "auto", bound_shift: float = 0.0) -> TwoModuleGrid:
    """Classify the ``n^4`` cell-centred grid of a two-module stack's 4-torus.

    Parameters
    ----------
    stack : Stack
        Two modules.
    n : int
        Cells per axis (cell centres as for one module, :func:`tdesign.workspace.grid_axis`).
    method : {"auto", "closed-form"}
        ``auto``: the LP decides at ill-conditioned module poses (module 2: the pose;
        module 1: its interval of moments, two LPs).
    bound_shift : float
        Closed-form decisions against ``[t_min + shift, t_max - shift]`` [N] (positive:
        stricter); the rounding band of :func:`joint_workspace` (the LP keeps the bounds).
    """
    from tdesign.geometry import forward
    from tdesign.kernels import design_params
    from tdesign.kernels import grid as kg
    from tdesign.kernels import stack_grid as ks
    from tdesign.stack.statics import _module_lp, _scale, moment_interval_lp
    from tdesign.workspace import _parallel, grid_axis

    if stack.n_modules != 2:
        raise InputError("stack", f"the 4-torus grid needs two modules, got {stack.n_modules}")
    if method not in ("auto", "closed-form"):
        raise InputError("method", f"the stack grid takes auto or closed-form, got {method!r}")
    d1, d2 = stack.modules
    p1, p2 = design_params(d1).copy(), design_params(d2).copy()
    for p in (p1, p2):
        p[6] += bound_shift
        p[7] -= bound_shift
    axis = grid_axis(n)
    cos, sin = np.cos(axis), np.sin(axis)
    th2, ph2 = np.meshgrid(axis, axis, indexing="ij")
    p2l = forward(d2, th2, ph2)
    x2l, y2l = np.ascontiguousarray(p2l[..., 0]), np.ascontiguousarray(p2l[..., 1])
    w2 = d2.mass * d2.g
    force = d1.mass * d1.g + w2
    decide = method == "closed-form"
    state = np.empty((n, n * n), dtype=np.uint8)
    moment = np.empty((n, n * n))
    counts = np.zeros(n, dtype=np.int64)
    parallel = _parallel(n ** 3)
    (ks.upper_states if parallel else ks.upper_states_serial)(
        p2, _scale(d2), cos, sin, cos, sin, cos, sin, x2l, y2l, w2, decide, state, moment, counts)
    lp_poses = 0
    if counts.any():
        i, q = np.nonzero(state == kg.UNDECIDED)
        t, p = axis[q // n], axis[q % n]
        load = np.stack([-w2 * sin[i], -w2 * cos[i], np.zeros(i.size)], axis=-1)
        state[i, q] = _module_lp(d2, t, p, load).feasible
        lp_poses += int(i.size)
    low = np.empty((n, n))
    high = np.empty((n, n))
    well = np.empty((n, n), dtype=np.bool_)
    ks.moment_intervals(p1, _scale(d1), cos, sin, cos, sin, force, low, high, well)
    if not decide:
        for i, j in zip(*np.nonzero(~well), strict=True):
            low[i, j], high[i, j] = moment_interval_lp(d1, float(axis[i]), float(axis[j]), force)
            lp_poses += 1
    upper = state.view(np.bool_)
    every = np.sort(moment, axis=1)
    order = np.argsort(np.where(upper, moment, np.inf), axis=1, kind="stable")
    upper_sorted = np.take_along_axis(moment, order, axis=1)
    upper_count = upper.sum(axis=1)
    in_all = np.empty((n, n), dtype=np.int64)
    in_feasible = np.empty((n, n), dtype=np.int64)
    (ks.count_joint if parallel else ks.count_joint_serial)(every, upper_sorted, upper_count, low, high,
                                                           in_all, in_feasible)
    return TwoModuleGrid(axis, upper, moment, low, high, in_all, in_feasible, lp_poses, order, upper_sorted,
                         upper_count)


def _grid_one(stack: Stack, n: int, method: str) -> StackWorkspace:
    from tdesign.workspace import classify_grid

    start = time.perf_counter()
    g = classify_grid(stack.modules[0], n, method)
    total = g.feasible.size
    share = float(g.feasible.sum() / total)
    limited = 1.0 - share
    return StackWorkspace(stack, "grid", n, share, share, share, (limited,), (limited,), g.lp_poses, 1,
                          time.perf_counter() - start)


def _grid_two(stack: Stack, n: int, method: str) -> StackWorkspace:
    start = time.perf_counter()
    g = two_module_grid(stack, n, method)
    pairs = n * n
    total = float(n) ** 4
    joint = g.feasible_count
    in_all = int(g.in_all.sum())
    upper_ok = int(g.upper_feasible.sum()) * n  # phi_1 is free for module 2
    lim1 = n * n * pairs - in_all
    lim2 = n * n * pairs - upper_ok
    both = lim1 - (upper_ok - joint)
    limits = (lim1 / total, lim2 / total)
    alone = ((lim1 - both) / total, (lim2 - both) / total)
    share = joint / total
    seconds = time.perf_counter() - start
    tol = ROUNDING_TOLERANCE * max(1.0, *(d.t_max for d in stack.modules))
    band = tuple(two_module_grid(stack, n, method, shift).feasible_count / total for shift in (tol, -tol))
    return StackWorkspace(stack, "grid", n, share, share, share, limits, alone, g.lp_poses, 1, seconds,
                          (band[0], band[1]))


def sobol_angles(n_modules: int, samples: int, seed: int) -> tuple[FloatArray, FloatArray]:
    """One scrambled Sobol sample of the 2N-torus: ``theta, phi`` of shape ``(samples, N)`` [rad]."""
    from scipy.stats import qmc

    u = qmc.Sobol(d=2 * n_modules, scramble=True, seed=seed).random(samples)
    angles = -np.pi + 2.0 * np.pi * u
    return np.ascontiguousarray(angles[:, 0::2]), np.ascontiguousarray(angles[:, 1::2])


def _sobol(stack: Stack, samples: int, scrambles: int, seed: int, method: str) -> StackWorkspace:
    from scipy.stats import t as student

    from tdesign.stack.statics import module_feasibility

    start = time.perf_counter()
    n_mod = stack.n_modules
    shares = np.empty(scrambles)
    limits = np.zeros(n_mod)
    alone = np.zeros(n_mod)
    chunk = 1 << 16
    for r in range(scrambles):
        theta, phi = sobol_angles(n_mod, samples, seed + r)
        ok = 0
        for lo in range(0, samples, chunk):
            feas = module_feasibility(stack, theta[lo : lo + chunk], phi[lo : lo + chunk], method)
            ok += int(feas.all(axis=1).sum())
            bad = ~feas
            limits += bad.sum(axis=0)
            alone += (bad & (bad.sum(axis=1) == 1)[:, None]).sum(axis=0)
        shares[r] = ok / samples
    mean = float(shares.mean())
    half = float(student.ppf(0.5 + CONFIDENCE / 2.0, scrambles - 1) * shares.std(ddof=1) / np.sqrt(scrambles))
    total = float(samples * scrambles)
    return StackWorkspace(stack, "sobol", samples, mean, max(0.0, mean - half), min(1.0, mean + half),
                          tuple(float(v / total) for v in limits), tuple(float(v / total) for v in alone),
                          0, scrambles, time.perf_counter() - start)


def joint_workspace(stack: Stack, grid: int = 64, method: str = "auto", samples: int = DEFAULT_SAMPLES,
                    scrambles: int = DEFAULT_SCRAMBLES, seed: int = SOBOL_SEED,
                    sobol: bool = False) -> StackWorkspace:
    """The feasible share of the 2N-torus and the share each module limits.

    Parameters
    ----------
    stack : Stack
    grid : int
        Cells per axis for ``N <= 2`` (cell centres, an exact count of the grid).
    method : {"auto", "closed-form"}
    samples, scrambles, seed : int
        The Sobol estimate of ``N >= 3`` (or of any ``N`` with ``sobol``): points per
        scramble (a power of two), independent scrambles, the first scramble's seed.
    sobol : bool
        Estimate by Sobol points even for ``N <= 2`` (tests, comparisons).

    Returns
    -------
    StackWorkspace
    """
    if sobol or stack.n_modules >= 3:
        return _sobol(stack, samples, scrambles, seed, method)
    if stack.n_modules == 1:
        return _grid_one(stack, grid, method)
    return _grid_two(stack, grid, method)
