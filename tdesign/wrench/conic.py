"""Wrench feasibility and capacity margin decided by Clarabel, valid at singular poses too.

Where ``W`` is singular the closed form of :mod:`tdesign.wrench.closed_form` fails and
conic programs decide, poses stacked block-diagonally as in :mod:`tdesign.lp`:

Box (an LP)
    A box of wrenches is balanced exactly when each of its vertices is (the tensions
    that balance a convex combination of wrenches are the same combination of theirs),
    so the pose is feasible when the static LP of :func:`tdesign.lp.feasibility_from_wrench`
    with the weight ``w_p + v`` is, for every vertex ``v``.
Disc (a second-order cone program)
    The tensions answer a force ``f`` of the disc ``|f| <= rho`` through an affine rule
    ``t(f) = t_c + K f`` with ``W t_c + w_p = 0`` and ``W K + E = 0`` (``E`` the force
    columns of the identity). With ``G = rho K`` the bounds over the whole disc are the
    cones ``||G_i|| <= t_max - t_c,i`` and ``||G_i|| <= t_c,i - t_min``, and ``W G + rho E = 0``
    is linear. Where ``W`` is regular the rule is the only one and the program is exact;
    where ``W`` is singular a disc fits only if both force directions lie in the column
    space of ``W``, which the program decides as well (there the rule is one admissible
    choice, so its ``rho`` is a lower bound; it is exact whenever that column space is
    not the force plane, i.e. unless all three cable lines pass through P).

    * :func:`disc_feasibility` minimises a slack ``s`` that relaxes the balance (weighted
      as in :mod:`tdesign.lp`) and the bounds, so every block is feasible; the pose
      resists the disc when ``s`` is below :func:`tdesign.lp.slack_tolerance`.
    * :func:`capacity_margin` maximises ``rho`` at the poses the static LP accepts (its
      balance and bounds relaxed by that tolerance), and is 0 elsewhere.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import clarabel
import numpy as np
import numpy.typing as npt
import scipy.sparse as sp

from tdesign.design import Design
from tdesign.geometry import FloatArray
from tdesign.lp import (
    _RHO,
    DEFAULT_BATCH,
    block_diagonal,
    feasibility_from_wrench,
    slack_tolerance,
    solver_settings,
)
from tdesign.statics import gravity_wrench
from tdesign.wrench.sets import ForceDisc, WrenchBox, WrenchSet

__all__ = ["ConicResult", "box_feasibility", "capacity_margin", "disc_feasibility", "set_feasibility"]

_VARS = 10  # t (3), G (3 x 2, row-major), and the slack s or the radius rho
_T, _G, _Z = slice(0, 3), slice(3, 9), 9
_AMBIGUOUS = 1e6  # as in tdesign.lp: slacks below this many tolerances are re-solved alone


@dataclass(frozen=True)
class ConicResult:
    """Outcome of a batch of conic programs, poses of shape ``(...)``.

    Attributes
    ----------
    feasible : ndarray of bool, shape (...)
        The pose balances every wrench of the set (for :func:`capacity_margin`: statically).
    value : ndarray, shape (...)
        The optimal slack [N] (feasibility) or the capacity margin [N].
    status : ndarray of str, shape (...)
        ``"feasible"``, ``"infeasible"`` or the Clarabel status of a failed solve.
    """

    feasible: npt.NDArray[np.bool_]
    value: FloatArray
    status: npt.NDArray[np.str_]


Program = tuple[sp.csc_matrix, FloatArray, list[Any], FloatArray]


def _stack(
    kinds: list[tuple[str, FloatArray, FloatArray]], n: int
) -> tuple[sp.csc_matrix, FloatArray, list[Any]]:
    """``A x + z = b`` from per-pose dense blocks ``(kind, A (n, r, v), b (n, r))`` grouped by cone.

    Kinds: ``"zero"``, ``"nonneg"``, ``"soc3"`` (consecutive triples of rows).
    """
    mats, rhs, cones = [], [], []
    for kind, a, b in kinds:
        mats.append(block_diagonal(a))
        rhs.append(b.reshape(-1))
        rows = a.shape[1] * n
        if kind == "zero":
            cones.append(clarabel.ZeroConeT(rows))
        elif kind == "nonneg":
            cones.append(clarabel.NonnegativeConeT(rows))
        else:
            cones.extend(clarabel.SecondOrderConeT(3) for _ in range(rows // 3))
    return sp.vstack(mats, format="csc"), np.concatenate(rhs), cones


def _balance_rows(w: FloatArray, cols: slice) -> FloatArray:
    """``W`` acting on the three variables of ``cols``, as rows of shape ``(n, 3, _VARS)``."""
    a = np.zeros((w.shape[0], 3, _VARS))
    a[:, :, cols] = w
    return a


def _g_balance(w: FloatArray) -> FloatArray:
    """``W G_j`` for the force columns ``j = 0, 1`` of ``G``: rows ``(n, 6, _VARS)``."""
    a = np.zeros((w.shape[0], 6, _VARS))
    for j in range(2):
        a[:, 3 * j : 3 * j + 3, 3 + j : 9 : 2] = w
    return a


def _cones(n: int, t_min: float, t_max: float, relax: float) -> tuple[FloatArray, FloatArray]:
    """The six cones ``(t_max + relax*z - t_i, G_i)`` and ``(t_i - t_min + relax*z, G_i)``.

    ``relax`` is the coefficient of the slack variable (0 when ``z`` is the radius).
    """
    a = np.zeros((n, 18, _VARS))
    b = np.zeros((n, 18))
    for i in range(3):
        for k, (sign, bound) in enumerate(((1.0, t_max), (-1.0, -t_min))):
            row = 6 * i + 3 * k
            a[:, row, i] = sign
            a[:, row, _Z] = -relax
            b[:, row] = bound
            a[:, row + 1, 3 + 2 * i] = -1.0
            a[:, row + 2, 4 + 2 * i] = -1.0
    return a, b


def _feasibility_program(w: FloatArray, w_p: FloatArray, rho: float, t_min: float, t_max: float) -> Program:
    """Minimise ``s``: balance residuals ``<= _RHO s``, cones relaxed by ``s`` (see module doc)."""
    n = w.shape[0]
    bal = np.concatenate([_balance_rows(w, _T), _g_balance(w)], axis=1)
    bal[:, :, _Z] = -_RHO
    neg = -bal
    neg[:, :, _Z] = -_RHO
    target = np.concatenate([-w_p, -rho * np.eye(3)[0], -rho * np.eye(3)[1]])
    nonneg_a = np.concatenate([bal, neg, np.zeros((n, 1, _VARS))], axis=1)
    nonneg_a[:, -1, _Z] = -1.0
    nonneg_b = np.tile(np.concatenate([target, -target, [0.0]]), (n, 1))
    cone_a, cone_b = _cones(n, t_min, t_max, relax=1.0)
    a, b, cones = _stack([("nonneg", nonneg_a, nonneg_b), ("soc3", cone_a, cone_b)], n)
    q = np.tile(np.eye(_VARS)[_Z], n)
    return a, b, cones, q


def _capacity_program(
    w: FloatArray, w_p: FloatArray, t_min: float, t_max: float, tolerance: float, rho_max: float
) -> Program:
    """Maximise ``rho``: ``W t + w_p = 0`` and the bounds within ``tolerance``, ``W G + rho E = 0``."""
    n = w.shape[0]
    zero_a = _g_balance(w)
    for j in range(2):
        zero_a[:, 3 * j + j, _Z] = 1.0
    bal = _balance_rows(w, _T)
    nonneg_a = np.concatenate([bal, -bal, np.zeros((n, 2, _VARS))], axis=1)
    nonneg_a[:, -2, _Z] = -1.0
    nonneg_a[:, -1, _Z] = 1.0
    eps = _RHO * tolerance
    nonneg_b = np.tile(np.concatenate([-w_p + eps, w_p + eps, [0.0, rho_max]]), (n, 1))
    cone_a, cone_b = _cones(n, t_min - tolerance, t_max + tolerance, relax=0.0)
    a, b, cones = _stack(
        [("zero", zero_a, np.zeros((n, 6))), ("nonneg", nonneg_a, nonneg_b), ("soc3", cone_a, cone_b)], n
    )
    q = -np.tile(np.eye(_VARS)[_Z], n)
    return a, b, cones, q


def _solve_batches(
    n: int, build: Callable[[npt.NDArray[np.intp]], Program], batch: int, settings: clarabel.DefaultSettings
) -> tuple[FloatArray, npt.NDArray[np.str_]]:
    """Solve the programs of ``n`` poses ``batch`` at a time; a failed block is re-solved pose by pose.

    Returns the optimal ``z`` per pose (NaN where unsolved) and the status strings
    (``"solved"`` or Clarabel's).
    """
    value = np.full(n, np.nan)
    status = np.full(n, "unsolved", dtype="<U24")

    def solve(index: npt.NDArray[np.intp]) -> bool:
        a, b, cones, q = build(index)
        p = sp.csc_matrix((a.shape[1], a.shape[1]))
        solution = clarabel.DefaultSolver(p, q, a, b, cones, settings).solve()
        if solution.status in (clarabel.SolverStatus.Solved, clarabel.SolverStatus.AlmostSolved):
            value[index] = np.asarray(solution.x).reshape(index.size, _VARS)[:, _Z]
            status[index] = "solved"
            return True
        status[index] = str(solution.status)
        return False

    everything = np.arange(n)
    step = max(1, batch)
    for start in range(0, n, step):
        index = everything[start : start + step]
        if not solve(index) and index.size > 1:
            for k in index:
                solve(np.array([k]))
    return value, status


def _flat(wrench: npt.ArrayLike) -> tuple[FloatArray, tuple[int, ...]]:
    w = np.asarray(wrench, dtype=float)
    return w.reshape(-1, 3, 3), w.shape[:-2]


def _static(design: Design, flat: FloatArray, batch: int, shift: FloatArray | None = None) -> ConicResult:
    """The static LP of :mod:`tdesign.lp` with the weight ``w_p + shift``, flat poses."""
    w_p = gravity_wrench(design) + (0.0 if shift is None else shift)
    res = feasibility_from_wrench(flat, w_p, design.t_min, design.t_max, slack_tolerance(design), batch)
    return ConicResult(res.feasible, res.slack, res.status)


def _screened(first: ConicResult, alive: npt.NDArray[np.bool_], later: ConicResult) -> ConicResult:
    """Merge the result of a later program, solved only at the poses ``alive`` after ``first``."""
    feasible, value, status = first.feasible.copy(), first.value.copy(), first.status.copy()
    feasible[alive] = later.feasible
    value[alive] = np.maximum(value[alive], later.value)
    status[alive] = later.status
    return ConicResult(feasible, value, status)


def box_feasibility(design: Design, wrench: npt.ArrayLike, box: WrenchBox, batch: int = DEFAULT_BATCH) -> ConicResult:
    """Box feasibility at wrench matrices ``W`` of shape ``(..., 3, 3)``: the static LP at every vertex.

    Vertices are tried in turn, each only at the poses that passed the ones before
    (first the zero wrench when the box holds it); ``value`` is the largest slack [N]
    of the programs solved at the pose.
    """
    flat, shape = _flat(wrench)
    vertices = list(box.vertices())
    if np.all(box.low <= 0.0) and np.all(box.high >= 0.0) and not box.is_zero:
        vertices.insert(0, np.zeros(3))
    result = _static(design, flat, batch, vertices[0])
    for vertex in vertices[1:]:
        alive = result.feasible
        if not alive.any():
            break
        result = _screened(result, alive, _static(design, flat[alive], batch, vertex))
    return ConicResult(result.feasible.reshape(shape), result.value.reshape(shape), result.status.reshape(shape))


def disc_feasibility(
    design: Design, wrench: npt.ArrayLike, disc: ForceDisc, batch: int = DEFAULT_BATCH
) -> ConicResult:
    """Disc feasibility at wrench matrices ``W`` of shape ``(..., 3, 3)`` by the slack SOCP.

    The static LP of :mod:`tdesign.lp` decides first (the disc holds the zero wrench);
    the SOCP then runs at the poses it accepts. ``value`` is the slack [N].
    """
    flat, shape = _flat(wrench)
    result = _static(design, flat, batch)
    alive = result.feasible
    if not disc.is_zero and alive.any():
        result = _screened(result, alive, _disc_program(design, flat[alive], disc, batch))
    return ConicResult(result.feasible.reshape(shape), result.value.reshape(shape), result.status.reshape(shape))


def _disc_program(design: Design, flat: FloatArray, disc: ForceDisc, batch: int) -> ConicResult:
    """The slack SOCP of a disc at flat poses (see the module doc)."""
    tol = slack_tolerance(design)
    w_p = gravity_wrench(design)

    def build(index: npt.NDArray[np.intp]) -> Program:
        return _feasibility_program(flat[index], w_p, disc.rho, design.t_min, design.t_max)

    settings = solver_settings()
    slack, solved = _solve_batches(flat.shape[0], build, batch, settings)
    if batch > 1:
        # as in tdesign.lp: a block's accuracy is relative to its whole objective
        ambiguous = np.nonzero((slack > tol) & (slack < _AMBIGUOUS * tol))[0]
        if ambiguous.size:
            slack[ambiguous], solved[ambiguous] = _solve_batches(
                ambiguous.size, lambda index: build(ambiguous[index]), 1, settings)
    slack = np.maximum(slack, 0.0)
    status = np.where(solved == "solved", np.where(slack <= tol, "feasible", "infeasible"), solved)
    return ConicResult(status == "feasible", slack, status)


def set_feasibility(
    design: Design, wrench: npt.ArrayLike, wrench_set: WrenchSet, batch: int = DEFAULT_BATCH
) -> ConicResult:
    """:func:`box_feasibility` or :func:`disc_feasibility`, by the type of ``wrench_set``."""
    if isinstance(wrench_set, WrenchBox):
        return box_feasibility(design, wrench, wrench_set, batch)
    return disc_feasibility(design, wrench, wrench_set, batch)


def capacity_margin(design: Design, wrench: npt.ArrayLike, batch: int = DEFAULT_BATCH) -> ConicResult:
    """Capacity margin [N] at wrench matrices ``W`` of shape ``(..., 3, 3)``.

    The static LP picks the feasible poses; there the SOCP maximises ``rho`` (see the
    module doc); elsewhere the margin is 0. ``feasible`` is the static verdict.
    """
    flat, shape = _flat(wrench)
    n = flat.shape[0]
    tol = slack_tolerance(design)
    w_p = gravity_wrench(design)
    static = _static(design, flat, batch)
    margin = np.zeros(n)
    status = np.asarray(static.status.copy())
    idx = np.flatnonzero(static.feasible)
    if idx.size:
        # rho never exceeds the largest force three bounded cables can exert
        rho_max = 3.0 * (design.t_max - design.t_min) + 1.0

        def build(index: npt.NDArray[np.intp]) -> Program:
            return _capacity_program(flat[idx[index]], w_p, design.t_min, design.t_max, tol, rho_max)

        value, solved = _solve_batches(idx.size, build, batch, solver_settings())
        margin[idx] = np.where(solved == "solved", np.maximum(value, 0.0), 0.0)
        status[idx] = np.where(solved == "solved", "feasible", solved)
    return ConicResult(static.feasible.reshape(shape), margin.reshape(shape), status.reshape(shape))
