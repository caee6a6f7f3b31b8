"""Reference formulations in cvxpy: readable, one pose at a time, slow.

These state the wrench-feasibility and capacity-margin programs the way a reader
checks them against the definitions; the tests compare the fast paths of
:mod:`tdesign.wrench.closed_form` and :mod:`tdesign.wrench.conic` with them on random
and singular poses. Each function loops over poses (one re-solve of a parametrised
problem per pose) and is not meant for maps.

For a pose with wrench matrix ``W`` and weight ``w_p``:

box
    for every vertex ``v`` a tension vector ``t_v`` with ``W t_v + w_p + v = 0`` and
    ``t_min <= t_v <= t_max``.
disc of radius ``rho``
    ``t(f) = t_c + K f`` balancing every force ``f`` (``W t_c + w_p = 0``, ``W K + E = 0``
    with ``E`` the force columns of the identity), written with ``G = rho K``:
    ``W G + rho E = 0`` and ``||G_i|| <= t_max - t_c,i``, ``||G_i|| <= t_c,i - t_min``.
capacity margin
    the largest ``rho`` of the disc program (0 when it is infeasible: the pose does not
    even balance the weight).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from tdesign.design import Design
from tdesign.geometry import FloatArray
from tdesign.statics import gravity_wrench, wrench_matrix
from tdesign.wrench.sets import ForceDisc, WrenchBox, WrenchSet

__all__ = ["capacity_reference", "feasible_reference"]


def _solved(problem: object) -> bool:
    import cvxpy as cp

    return bool(problem.status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE))  # type: ignore[attr-defined]


def _disc_problem(design: Design, rho: float | None) -> tuple[object, object, object]:
    """The disc program with ``W`` a parameter; ``rho`` fixed, or maximised when ``None``.

    Returns ``(problem, W parameter, rho expression)``.
    """
    import cvxpy as cp

    w = cp.Parameter((3, 3))
    t_c = cp.Variable(3)
    g = cp.Variable((3, 2))
    radius = cp.Variable(nonneg=True) if rho is None else cp.Constant(rho)
    e = np.eye(3)[:, :2]
    cons = [w @ t_c + gravity_wrench(design) == 0, w @ g + radius * e == 0]
    for i in range(3):
        norm = cp.norm(g[i], 2)  # type: ignore[attr-defined]
        cons += [norm <= design.t_max - t_c[i], norm <= t_c[i] - design.t_min]
    objective = cp.Maximize(radius) if rho is None else cp.Minimize(0)
    return cp.Problem(objective, cons), w, radius


def _box_problem(design: Design, box: WrenchBox) -> tuple[object, object]:
    import cvxpy as cp

    w = cp.Parameter((3, 3))
    cons = []
    for vertex in box.vertices():
        t = cp.Variable(3)
        cons += [w @ t + gravity_wrench(design) + vertex == 0, t >= design.t_min, t <= design.t_max]
    return cp.Problem(cp.Minimize(0), cons), w


def feasible_reference(
    design: Design, theta: npt.ArrayLike, phi: npt.ArrayLike, wrench_set: WrenchSet
) -> npt.NDArray[np.bool_]:
    """Wrench feasibility of each pose by cvxpy (Clarabel), shape of the broadcast angles."""
    import cvxpy as cp

    w_all = wrench_matrix(design, theta, phi)
    flat = w_all.reshape(-1, 3, 3)
    if isinstance(wrench_set, ForceDisc):
        problem, w, _ = _disc_problem(design, wrench_set.rho)
    else:
        problem, w = _box_problem(design, wrench_set)
    out = np.zeros(flat.shape[0], dtype=bool)
    for k, matrix in enumerate(flat):
        w.value = matrix  # type: ignore[attr-defined]
        problem.solve(solver=cp.CLARABEL)  # type: ignore[attr-defined]
        out[k] = _solved(problem)
    return out.reshape(w_all.shape[:-2])


def capacity_reference(design: Design, theta: npt.ArrayLike, phi: npt.ArrayLike) -> FloatArray:
    """Capacity margin [N] of each pose by cvxpy (Clarabel), shape of the broadcast angles."""
    import cvxpy as cp

    w_all = wrench_matrix(design, theta, phi)
    flat = w_all.reshape(-1, 3, 3)
    problem, w, radius = _disc_problem(design, None)
    out = np.zeros(flat.shape[0])
    for k, matrix in enumerate(flat):
        w.value = matrix  # type: ignore[attr-defined]
        problem.solve(solver=cp.CLARABEL)  # type: ignore[attr-defined]
        out[k] = float(radius.value) if _solved(problem) else 0.0  # type: ignore[attr-defined]
    return out.reshape(w_all.shape[:-2])
