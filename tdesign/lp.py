"""Static feasibility of poses decided by a linear program solved with Clarabel.

For every pose the LP asks whether tensions ``t_min <= t_i <= t_max`` exist with
``W t + w_p = 0``. It is written in an always-feasible form so that many poses can be
stacked into one block-diagonal problem: with one slack ``s >= 0`` per pose::

    minimise  sum_k s_k
    subject to  |W_k t_k + w_p| <= rho s_k  (component-wise),
                t_min - s_k <= t_k <= t_max + s_k.

A pose is feasible exactly when its optimal slack is zero; the optimal ``t_k`` is then
a witness. The small weight ``rho`` makes a balance violation far dearer than a bound
violation, so the slack is (nearly) the largest bound violation of the best balancing
tensions [N]: a natural measure of *how* infeasible a pose is. This is exact at singular poses, where
the closed form ``t = N / det W`` fails.
"""

from __future__ import annotations

from dataclasses import dataclass

import clarabel
import numpy as np
import numpy.typing as npt
import scipy.sparse as sp

from tdesign.design import Design
from tdesign.geometry import FloatArray
from tdesign.statics import gravity_wrench, wrench_matrix

__all__ = [
    "FeasibilityResult",
    "block_diagonal",
    "feasibility",
    "feasibility_from_wrench",
    "slack_tolerance",
    "solver_settings",
]

_ROWS_PER_POSE = 13
_RHO = 1e-3  # balance residual allowed per unit of slack
_AMBIGUOUS = 1e6  # slacks below this many tolerances are re-solved alone
_VARS_PER_POSE = 4  # t_central, t_left, t_right, slack
DEFAULT_BATCH = 100


@dataclass(frozen=True)
class FeasibilityResult:
    """Outcome of :func:`feasibility` for a batch of poses of shape ``(...)``.

    Attributes
    ----------
    feasible : ndarray of bool, shape (...)
        True where bounded tensions balance the platform.
    witness : ndarray, shape (..., 3)
        The LP's tensions (central, left, right) [N]; a balancing, admissible vector
        where ``feasible``, the least-violating one elsewhere.
    slack : ndarray, shape (...)
        Optimal slack: the smallest bound or balance violation of any tension vector [N].
    status : ndarray of str, shape (...)
        ``"feasible"``, ``"infeasible"``, or the Clarabel status when the solve failed.
    """

    feasible: npt.NDArray[np.bool_]
    witness: FloatArray
    slack: FloatArray
    status: npt.NDArray[np.str_]


def slack_tolerance(design: Design) -> float:
    """Slack below which a pose counts as feasible [N]: 1e-10 of the design's force scale."""
    return 1e-10 * max(1.0, abs(design.t_max), design.weight)


def solver_settings() -> clarabel.DefaultSettings:
    """Clarabel settings of every tdesign program: quiet, tight tolerances, no presolve."""
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = 1e-11
    settings.tol_gap_rel = 1e-11
    settings.tol_feas = 1e-11
    settings.presolve_enable = False
    return settings


def block_diagonal(block: FloatArray) -> sp.csc_matrix:
    """The block-diagonal sparse matrix of ``n`` dense blocks, ``block`` of shape ``(n, r, v)``."""
    n, r, v = block.shape
    rows = np.arange(n)[:, None, None] * r + np.arange(r)[None, :, None]
    cols = np.arange(n)[:, None, None] * v + np.arange(v)[None, None, :]
    rows_b, cols_b = np.broadcast_arrays(rows, cols)
    keep = block != 0.0
    return sp.csc_matrix((block[keep], (rows_b[keep], cols_b[keep])), shape=(n * r, n * v))


def _block_problem(
    wrench: FloatArray, w_p: FloatArray, t_min: float, t_max: float
) -> tuple[sp.csc_matrix, FloatArray, FloatArray]:
    """Stack the LPs of ``n`` poses, ``wrench`` of shape ``(n, 3, 3)``, into ``A x + s = b``."""
    n = wrench.shape[0]
    ones3 = np.ones(3)
    eye3 = np.eye(3)
    # Dense per-pose block of G in G x <= h, shape (13, 4).
    block = np.zeros((n, _ROWS_PER_POSE, _VARS_PER_POSE))
    block[:, 0:3, 0:3] = wrench
    block[:, 0:3, 3] = -_RHO
    block[:, 3:6, 0:3] = -wrench
    block[:, 3:6, 3] = -_RHO
    block[:, 6:9, 0:3] = eye3
    block[:, 6:9, 3] = -1.0
    block[:, 9:12, 0:3] = -eye3
    block[:, 9:12, 3] = -1.0
    block[:, 12, 3] = -1.0
    a = block_diagonal(block)
    if w_p.ndim == 1:
        h_block = np.concatenate([-w_p, w_p, t_max * ones3, -t_min * ones3, [0.0]])
        b = np.tile(h_block, n)
    else:  # a load per pose (a module of a stack)
        bounds = np.broadcast_to(np.concatenate([t_max * ones3, -t_min * ones3, [0.0]]), (n, 7))
        b = np.concatenate([-w_p, w_p, bounds], axis=1).ravel()
    q = np.tile(np.array([0.0, 0.0, 0.0, 1.0]), n)
    return a, b, q


def feasibility_from_wrench(
    wrench: FloatArray,
    w_p: FloatArray,
    t_min: float,
    t_max: float,
    tolerance: float,
    batch: int = DEFAULT_BATCH,
) -> FeasibilityResult:
    """Decide feasibility for wrench matrices of shape ``(..., 3, 3)``.

    Poses are solved ``batch`` at a time as one block-diagonal Clarabel problem.
    ``batch=1`` is the plain per-pose loop. ``w_p`` is the load at P, shape ``(3,)`` for
    every pose or ``(..., 3)``, one per pose (a module of a stack carries its own).
    """
    w = np.asarray(wrench, dtype=float)
    shape = w.shape[:-2]
    flat = w.reshape(-1, 3, 3)
    n = flat.shape[0]
    witness = np.zeros((n, 3))
    slack = np.full(n, np.inf)
    status = np.empty(n, dtype="<U24")
    settings = solver_settings()
    w_p = np.asarray(w_p, dtype=float)

    if w_p.ndim > 1:
        w_p = np.broadcast_to(w_p, (*shape, 3)).reshape(-1, 3)

    def solve(index: npt.NDArray[np.intp]) -> None:
        m = index.size
        a, b, q = _block_problem(flat[index], w_p if w_p.ndim == 1 else w_p[index], t_min, t_max)
        p = sp.csc_matrix((m * _VARS_PER_POSE, m * _VARS_PER_POSE))
        cones = [clarabel.NonnegativeConeT(m * _ROWS_PER_POSE)]
        solution = clarabel.DefaultSolver(p, q, a, b, cones, settings).solve()
        if solution.status in (clarabel.SolverStatus.Solved, clarabel.SolverStatus.AlmostSolved):
            x = np.asarray(solution.x).reshape(m, _VARS_PER_POSE)
            witness[index] = x[:, :3]
            slack[index] = np.maximum(x[:, 3], 0.0)
            status[index] = np.where(slack[index] <= tolerance, "feasible", "infeasible")
        else:
            status[index] = str(solution.status)

    everything = np.arange(n)
    step = max(1, batch)
    for start in range(0, n, step):
        solve(everything[start : start + step])
    if step > 1:
        # In a block the solver's accuracy is relative to the whole objective, so a pose
        # whose slack is small but above the tolerance is decided again on its own.
        ambiguous = np.nonzero((slack > tolerance) & (slack < _AMBIGUOUS * tolerance))[0]
        for k in ambiguous:
            solve(np.array([k]))
    feasible = status == "feasible"
    return FeasibilityResult(
        feasible=feasible.reshape(shape),
        witness=witness.reshape((*shape, 3)),
        slack=slack.reshape(shape),
        status=status.reshape(shape),
    )


def feasibility(
    design: Design,
    theta: npt.ArrayLike,
    phi: npt.ArrayLike,
    batch: int = DEFAULT_BATCH,
) -> FeasibilityResult:
    """Decide, with Clarabel, whether bounded tensions balance each pose.

    Parameters
    ----------
    design : Design
    theta, phi : array_like
        Poses [rad], broadcast together to shape ``(...)``.
    batch : int
        Poses per block-diagonal solve; 1 gives one Clarabel problem per pose.

    Returns
    -------
    FeasibilityResult
    """
    w = wrench_matrix(design, theta, phi)
    return feasibility_from_wrench(
        w, gravity_wrench(design), design.t_min, design.t_max, slack_tolerance(design), batch
    )
