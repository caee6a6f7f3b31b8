"""Capacity margin along a stiffness-modulation branch: what each stiffness setting resists.

Along ``t_left = F``, ``t_right = F / ratio`` the narrow equilibrium of
:func:`tdesign.modulation.modulation` is followed from ``F_max`` down to ``F_lo`` by
continuation (:func:`tdesign.kinetostatics.refine_equilibrium`). At each level the
capacity margin is that of the platform held at the equilibrium geometry (the central
cable as stretched): the largest force at P, in any direction, that tensions within
``[t_min, t_max]`` balance besides the weight, from ``W = -(dL/dq)^T``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from tdesign.design import Design
from tdesign.geometry import FloatArray
from tdesign.kinetostatics import cable_kinematics, equilibria, refine_equilibrium
from tdesign.wrench.maps import capacity_from_wrench

__all__ = ["BranchCapacity", "capacity_along_branch"]


@dataclass(frozen=True)
class BranchCapacity:
    """Capacity margin at the levels of a modulation branch, ``F_lo`` to ``F_max``.

    Attributes
    ----------
    force : ndarray, shape (k,)
        Level ``F = t_left`` [N], increasing.
    k_perp : ndarray, shape (k,)
        Stiffness felt at P perpendicular to the central cable [N/m].
    capacity : ndarray, shape (k,)
        Capacity margin [N].
    x, y : ndarray, shape (k,)
        End point P [m].
    t_central : ndarray, shape (k,)
        Central tension [N].
    f_lo, f_max : float
        Ends of the branch [N].
    ratio : float
        ``t_left / t_right`` [1].
    """

    force: FloatArray
    k_perp: FloatArray
    capacity: FloatArray
    x: FloatArray
    y: FloatArray
    t_central: FloatArray
    f_lo: float
    f_max: float
    ratio: float

    def to_dict(self) -> dict[str, Any]:
        """Columns of the branch table: ``t_left, t_right, t_central`` [N], ``k_perp`` [N/m],
        ``capacity`` [N], ``x, y`` [m]."""
        return {"t_left": self.force, "t_right": self.force / self.ratio, "t_central": self.t_central,
                "k_perp": self.k_perp, "capacity": self.capacity, "x": self.x, "y": self.y}


def capacity_along_branch(
    design: Design, ratio: float = 2.0, delta: float = 1e-3, levels: int = 80, **options: Any
) -> BranchCapacity | None:
    """Capacity margin along the modulation branch of ``design``; ``None`` when it has none.

    Parameters
    ----------
    design : Design
    ratio : float
        ``t_left / t_right`` [1].
    delta : float
        Drift allowance of the modulation [m].
    levels : int
        Levels, geometric from ``F_lo`` to ``F_max``.
    **options
        Further keywords of :func:`tdesign.modulation.modulation` (``cable_min``,
        ``f_min``, ``region``).
    """
    from tdesign.modulation import modulation

    result = modulation(design, ratio=ratio, delta=delta, **options)
    if not result.ok:
        return None
    f_max = float(result.f_max)
    found = equilibria(design, f_max, f_max / ratio)
    start = min(found, key=lambda e: abs(e.theta - result.theta_max) + abs(e.phi - result.phi_max))
    forces = np.geomspace(float(result.f_lo), f_max, levels)
    chain = [start]
    for f in forces[-2::-1]:
        nxt = refine_equilibrium(design, float(f), float(f) / ratio, chain[-1])
        if nxt is None:
            raise RuntimeError(f"continuation left the branch at F = {f:g} N")
        chain.append(nxt)
    chain.reverse()
    q = np.array([e.q for e in chain])
    _, grad, _, _ = cable_kinematics(design, q)
    margin = capacity_from_wrench(design, -np.swapaxes(grad, -1, -2))
    return BranchCapacity(
        force=forces,
        k_perp=np.array([e.k_perp for e in chain]),
        capacity=margin,
        x=q[:, 0],
        y=q[:, 1],
        t_central=np.array([e.t_central for e in chain]),
        f_lo=float(result.f_lo),
        f_max=f_max,
        ratio=float(ratio),
    )
