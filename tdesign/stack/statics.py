"""Rigid statics of a stack: every module's tensions under its own load (the model guide,
"Stacks").

Module ``k`` balances ``W_k t_k + G_k = 0`` with ``W_k`` the single module's wrench matrix
at ``(theta_k, phi_k)`` and ``G_k`` from :func:`tdesign.stack.frames.module_loads`. The
closed form is the single module's compiled Cramer rule
(:func:`tdesign.kernels.grid.pose_tensions_wrench`) with the load in place of the weight;
where a module's ``W_k`` is ill conditioned its own LP decides
(:func:`tdesign.lp.feasibility_from_wrench`, with that module's load). A pose is feasible
when every module is. Batch-first: angles ``(..., N)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from tdesign.design import Design
from tdesign.display import Shown
from tdesign.geometry import FloatArray
from tdesign.stack.frames import _angles, module_loads, stack_pose
from tdesign.stack.model import Stack

__all__ = [
    "CABLES",
    "StackStatics",
    "classify_stack_poses",
    "module_feasibility",
    "module_tensions",
    "moment_interval_lp",
    "pose_report",
    "stack_statics",
]

#: Cable names in the order of a module's tensions.
CABLES: tuple[str, ...] = ("central", "left", "right")


def _scale(design: Design) -> float:
    from tdesign.workspace import _condition_scale

    return _condition_scale(design)


def _module_closed_form(
    design: Design, theta: FloatArray, phi: FloatArray, load: FloatArray
) -> tuple[FloatArray, npt.NDArray[np.bool_]]:
    """Closed-form tensions ``(n, 3)`` [N] and ``well`` of flat poses of one module."""
    from tdesign.kernels import design_params
    from tdesign.kernels import grid as kg

    n = theta.size
    t = np.empty((n, 3))
    well = np.empty(n, dtype=np.bool_)
    lo = np.ascontiguousarray(load, dtype=float)
    kg.flat_tensions_wrench(design_params(design), _scale(design), np.cos(theta), np.sin(theta),
                            np.cos(phi), np.sin(phi), lo[:, 0].copy(), lo[:, 1].copy(), lo[:, 2].copy(), t, well)
    return t, well


def _module_lp(design: Design, theta: FloatArray, phi: FloatArray, load: FloatArray) -> Any:
    from tdesign.lp import feasibility_from_wrench, slack_tolerance
    from tdesign.statics import wrench_matrix

    return feasibility_from_wrench(wrench_matrix(design, theta, phi), load, design.t_min, design.t_max,
                                   slack_tolerance(design))


def module_tensions(
    stack: Stack, theta: npt.ArrayLike, phi: npt.ArrayLike
) -> tuple[FloatArray, npt.NDArray[np.bool_]]:
    """Closed-form tensions of every module, shape ``(..., N, 3)`` [N], and ``well`` ``(..., N)``.

    Cramer's rule of each module under its load ``G_k``; where ``well`` is False the
    closed form is not trusted (the LP of :func:`stack_statics` decides there).
    """
    th, ph = _angles(stack, theta, phi)
    shape = th.shape
    th2, ph2 = th.reshape(-1, stack.n_modules), ph.reshape(-1, stack.n_modules)
    loads = module_loads(stack, th2, ph2)
    t = np.empty((*th2.shape, 3))
    well = np.empty(th2.shape, dtype=np.bool_)
    for k, d in enumerate(stack.modules):
        t[:, k], well[:, k] = _module_closed_form(d, th2[:, k], ph2[:, k], loads[:, k])
    return t.reshape((*shape, 3)), well.reshape(shape)


def module_feasibility(
    stack: Stack, theta: npt.ArrayLike, phi: npt.ArrayLike, method: str = "auto"
) -> npt.NDArray[np.bool_]:
    """Feasibility of every module at every pose, shape ``(..., N)``.

    Parameters
    ----------
    stack : Stack
    theta, phi : array_like, shape (..., N)
        Joint angles [rad], module 1 first.
    method : {"auto", "closed-form", "lp"}
        As for one module: the closed form where ``W_k`` is well conditioned and the LP
        elsewhere, the closed form everywhere, or an LP per module and pose.
    """
    from tdesign.kernels import design_params
    from tdesign.kernels import grid as kg
    from tdesign.workspace import _check_method

    _check_method(method)
    th, ph = _angles(stack, theta, phi)
    shape = th.shape
    th2, ph2 = th.reshape(-1, stack.n_modules), ph.reshape(-1, stack.n_modules)
    loads = module_loads(stack, th2, ph2)
    out = np.empty(th2.shape, dtype=np.bool_)
    for k, d in enumerate(stack.modules):
        t, p, g = th2[:, k], ph2[:, k], loads[:, k]
        state = np.empty(t.size, dtype=np.uint8)
        kg.flat_states_wrench(design_params(d), _scale(d), np.cos(t), np.sin(t), np.cos(p), np.sin(p),
                              g[:, 0].copy(), g[:, 1].copy(), g[:, 2].copy(), method == "closed-form", state)
        if method == "lp":
            state.fill(kg.UNDECIDED)
        idx = np.nonzero(state == kg.UNDECIDED)[0]
        if idx.size:
            state[idx] = _module_lp(d, t[idx], p[idx], g[idx]).feasible
        out[:, k] = state.view(np.bool_)
    return out.reshape(shape)


def classify_stack_poses(
    stack: Stack, theta: npt.ArrayLike, phi: npt.ArrayLike, method: str = "auto"
) -> npt.NDArray[np.bool_]:
    """Static feasibility of stack poses (every module feasible), shape ``(...)``."""
    return np.asarray(module_feasibility(stack, theta, phi, method).all(axis=-1))


@dataclass(frozen=True, repr=False)
class StackStatics(Shown):
    """Statics of one stack pose, module by module (base first).

    Attributes
    ----------
    theta, phi : ndarray, shape (N,)
        Joint angles [rad].
    load : ndarray, shape (N, 3)
        Each module's load ``G_k`` in its base's frame [N, N, N m].
    tensions : ndarray, shape (N, 3)
        Tensions (central, left, right) [N]: Cramer's where ``W_k`` is well conditioned,
        the LP witness elsewhere (``source``).
    source : tuple of str
        ``"closed-form"`` or ``"lp"`` per module.
    module_feasible : ndarray of bool, shape (N,)
    slack : ndarray, shape (N,)
        The LP's optimal slack per module [N] (0 when feasible).
    margin : ndarray, shape (N, 3)
        ``min(t - t_min, t_max - t)`` per cable [N]; negative where a bound is violated.
    hadamard_ratio : ndarray, shape (N,)
        Conditioning of each ``W_k`` in ``[0, 1]`` (0 at a parallel singularity).
    """

    theta: FloatArray
    phi: FloatArray
    load: FloatArray
    tensions: FloatArray
    source: tuple[str, ...]
    module_feasible: npt.NDArray[np.bool_]
    slack: FloatArray
    margin: FloatArray
    hadamard_ratio: FloatArray

    @property
    def feasible(self) -> bool:
        """Every module's tensions are within its bounds."""
        return bool(self.module_feasible.all())

    @property
    def limiting(self) -> tuple[int, str]:
        """The module (from 1) and cable with the least margin: the one that limits the pose.

        Among infeasible modules, the one with the largest LP slack (the worst violation).
        """
        if not self.feasible:
            k = int(np.argmax(np.where(self.module_feasible, -np.inf, self.slack)))
        else:
            k = int(np.argmin(self.margin.min(axis=1)))
        return k + 1, CABLES[int(np.argmin(self.margin[k]))]

    def to_dict(self) -> dict[str, Any]:
        """Plain values, one entry per module."""
        module, cable = self.limiting
        return {
            "feasible": self.feasible,
            "limiting_module": module,
            "limiting_cable": cable,
            "modules": [
                {
                    "module": k + 1,
                    "theta": float(self.theta[k]),
                    "phi": float(self.phi[k]),
                    "load": {"f_x": float(self.load[k, 0]), "f_y": float(self.load[k, 1]),
                             "m_z": float(self.load[k, 2])},
                    "tensions": dict(zip(("t_central", "t_left", "t_right"),
                                         map(float, self.tensions[k]), strict=True)),
                    "tension_source": self.source[k],
                    "feasible": bool(self.module_feasible[k]),
                    "lp_slack": float(self.slack[k]),
                    "min_margin": float(self.margin[k].min()),
                    "hadamard_ratio": float(self.hadamard_ratio[k]),
                    "singular": self.source[k] == "lp",
                }
                for k in range(self.theta.size)
            ],
        }


def stack_statics(stack: Stack, theta: npt.ArrayLike, phi: npt.ArrayLike) -> StackStatics:
    """Every module's load, tensions and feasibility at one pose.

    Parameters
    ----------
    stack : Stack
    theta, phi : array_like, shape (N,)
        Joint angles [rad], module 1 first.

    Returns
    -------
    StackStatics
    """
    from tdesign.statics import hadamard_ratio
    from tdesign.workspace import CONDITION_THRESHOLD

    th, ph = _angles(stack, theta, phi)
    if th.ndim != 1:
        raise ValueError(f"one pose: angles of shape ({stack.n_modules},), got {th.shape}")
    loads = module_loads(stack, th, ph) + 0.0  # no negative zeros in reports
    n = stack.n_modules
    t = np.empty((n, 3))
    slack = np.zeros(n)
    feasible = np.empty(n, dtype=np.bool_)
    ratio = np.empty(n)
    sources: list[str] = []
    for k, d in enumerate(stack.modules):
        tk, pk, gk = th[k : k + 1], ph[k : k + 1], loads[k : k + 1]
        closed, _ = _module_closed_form(d, tk, pk, gk)
        ratio[k] = float(hadamard_ratio(d, tk, pk)[0])
        lp = _module_lp(d, tk, pk, gk)
        feasible[k] = bool(lp.feasible[0])
        slack[k] = float(lp.slack[0])
        if ratio[k] < CONDITION_THRESHOLD or not np.isfinite(closed).all():
            t[k] = lp.witness[0]
            sources.append("lp")
        else:
            t[k] = closed[0]
            sources.append("closed-form")
    lo = np.array([d.t_min for d in stack.modules])[:, None]
    hi = np.array([d.t_max for d in stack.modules])[:, None]
    margin = np.minimum(t - lo, hi - t)
    return StackStatics(th, ph, loads, t, tuple(sources), feasible, slack, margin, ratio)


def pose_report(stack: Stack, theta: npt.ArrayLike, phi: npt.ArrayLike) -> dict[str, Any]:
    """Everything about one stack pose: every body's world pose and every module's statics."""
    s = stack_statics(stack, theta, phi)
    pose = stack_pose(stack, s.theta, s.phi)
    out = s.to_dict()
    for k, m in enumerate(out["modules"]):
        m["P_world"] = pose.position[k].tolist()
        m["orientation_world"] = float(pose.orientation[k])
    return {"stack": stack.name, "n_modules": stack.n_modules, "tip": pose.tip.tolist(),
            "tip_orientation": float(pose.orientation[-1]), **out}


def moment_interval_lp(design: Design, theta: float, phi: float, force: float) -> tuple[float, float]:
    """Moments ``m_z`` [N m] for which bounded tensions balance ``(0, -force, m_z)``, by LP.

    The set is an interval (the projection of a polytope); two LPs find its ends. Empty
    gives ``(inf, -inf)``. Used at module 1's ill-conditioned cells of the 4-torus count.
    """
    import clarabel
    import scipy.sparse as sp

    from tdesign.lp import solver_settings
    from tdesign.statics import wrench_matrix

    w = wrench_matrix(design, np.asarray(theta), np.asarray(phi))
    a = np.zeros((9, 4))
    a[0:3, 0:3] = w
    a[2, 3] = 1.0
    a[3:6, 0:3] = np.eye(3)
    a[6:9, 0:3] = -np.eye(3)
    b = np.concatenate([[0.0, force, 0.0], np.full(3, design.t_max), np.full(3, -design.t_min)])
    cones = [clarabel.ZeroConeT(3), clarabel.NonnegativeConeT(6)]
    ends: list[float] = []
    for sign in (1.0, -1.0):
        q = np.array([0.0, 0.0, 0.0, sign])
        sol = clarabel.DefaultSolver(sp.csc_matrix((4, 4)), q, sp.csc_matrix(a), b, cones,
                                     solver_settings()).solve()
        if sol.status not in (clarabel.SolverStatus.Solved, clarabel.SolverStatus.AlmostSolved):
            return np.inf, -np.inf
        ends.append(float(sol.x[3]))
    return ends[0], ends[1]
