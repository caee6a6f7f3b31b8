"""Stiffness modulation of a stack (the model guide, "Stiffness modulation" and "Stacks").

Every module on its narrow branch; all lateral forces scaled by one level ``F``: module
``k`` pulls ``t_left = F``, ``t_right = F / r_k`` (each module at its own ratio ``r_k``).
The stack's narrow equilibrium (:func:`tdesign.stack.elastic.narrow_equilibrium`) at a seed
level is followed by continuation in ``F`` over a geometric grid of levels, and every
boundary is root-found with :func:`tdesign.roots.brentq` (:mod:`tdesign.continuation`). The
conditions of the single module, checked in every module ``k`` (each a margin ``>= 0`` where it holds, named
``NAME`` for the stack and ``NAME.k`` for module ``k``):

``t_central.k``, ``t_left.k``, ``t_right.k``
    module ``k``'s tensions within its ``[t_min, t_max]`` [N];
``stability``
    the stack's equilibrium stable (lowest eigenvalue of ``K``, every free length held);
``region.k``
    module ``k``'s angles in, or within ``eps`` of, the narrow region of its own rigid
    static workspace as a single module (its own body's mass, a level base) [rad];
``cable_length.k``
    module ``k``'s lateral cables at least ``cable_min_k`` long [m];
``f_min``
    ``F`` at least the smallest force the actuators control [N];
``drift``
    (for ``F_lo`` only) the tip within ``delta`` of its place at ``F_max`` [m].

``cable_min`` is a length per module: one number applies to every module as it is (a
hardware limit); :func:`similar_cable_min` scales it with each module's size, the model
guide's similarity (a module ``s`` times the size of the reference behaves as the
reference with ``cable_min`` times ``s``).

The tip's range ``k_tip_min(F_max) / k_tip_min(F_lo)``: how far the stiffness felt at the
tip (its softest direction, :func:`tdesign.stack.elastic.tip_stiffness`) can be tuned while
the tip stays within ``delta``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tdesign.continuation import Branch, boundary, walk_down
from tdesign.display import Shown
from tdesign.geometry import FloatArray
from tdesign.modulation import CABLE_MIN, F_MIN, check_options
from tdesign.regions import Regions
from tdesign.stack.elastic import (
    StackEquilibrium,
    module_regions,
    narrow_equilibrium,
    refine_stack_equilibrium,
)
from tdesign.stack.model import Stack

__all__ = [
    "STACK_STATUSES",
    "PayloadLimit",
    "StackModulationResult",
    "similar_cable_min",
    "stack_modulation",
    "tip_payload",
]

#: Possible values of :attr:`StackModulationResult.status`.
STACK_STATUSES: tuple[str, ...] = (
    "ok",
    "no_admissible_level",
    "no_narrow_equilibrium",
    "no_admissible_narrow_level",
)

_N_LEVELS = 48
_N_CURVE = 40


def similar_cable_min(stack: Stack, reference_height: float, cable_min: float = CABLE_MIN) -> tuple[float, ...]:
    """``cable_min`` of every module scaled with its size: ``cable_min * H_k / reference_height``,
    ``H_k = h0 + l0 + h1`` of module ``k`` [m].

    For ``fig5-N`` (fig5 scaled by ``1/N``) with fig5's height as the reference, every
    module's ``cable_min`` is ``cable_min / N``.
    """
    if not (math.isfinite(reference_height) and reference_height > 0.0):
        raise ValueError(f"reference_height must be positive, got {reference_height!r}")
    return tuple(cable_min * (d.h0 + d.l0 + d.h1) / reference_height for d in stack.modules)


@dataclass(frozen=True, repr=False)
class StackModulationResult(Shown):
    """Outcome of :func:`stack_modulation`.

    Attributes
    ----------
    status : str
        One of :data:`STACK_STATUSES`; the numbers are NaN unless ``status == "ok"``.
    reason : str
    ratios : tuple of float
        ``t_left / t_right`` of every module [1].
    delta : float
        Allowed tip drift [m].
    cable_min : tuple of float
        Shortest lateral cable of every module [m].
    f_min : float
        [N].
    f_lo, f_max : float
        Lowest and highest level ``F`` [N].
    f_lo_limit, f_max_limit : str
        The condition that sets each end (``drift``, ``f_min``, ``stability``,
        ``branch_end``, or a module's ``t_central``, ``t_left``, ``t_right``,
        ``cable_length``, ``region``).
    f_lo_module, f_max_module : int
        The module (from 1) whose condition sets each end; 0 for a condition of the stack.
    drift : float
        ``|tip(F_lo) - tip(F_max)|`` [m].
    k_tip_min_lo, k_tip_min_max, k_tip_max_lo, k_tip_max_max : float
        Eigenvalues of ``K_tip`` at both ends [N/m].
    tip_range : float
        ``k_tip_min(F_max) / k_tip_min(F_lo)`` [1].
    tip_lo, tip_max : tuple of float
        The tip at both ends [m].
    lo, top : StackEquilibrium or None
        The equilibria at both ends.
    curve_f, curve_tip_x, curve_tip_y, curve_k_tip_min, curve_k_tip_max, curve_drift : ndarray
        The branch sampled from its lowest admissible level up to ``F_max`` [N, m, m, N/m,
        N/m, m].
    """

    status: str
    reason: str
    ratios: tuple[float, ...]
    delta: float
    cable_min: tuple[float, ...]
    f_min: float
    f_lo: float = math.nan
    f_max: float = math.nan
    f_lo_limit: str = ""
    f_max_limit: str = ""
    f_lo_module: int = 0
    f_max_module: int = 0
    drift: float = math.nan
    k_tip_min_lo: float = math.nan
    k_tip_min_max: float = math.nan
    k_tip_max_lo: float = math.nan
    k_tip_max_max: float = math.nan
    tip_range: float = math.nan
    tip_lo: tuple[float, float] = (math.nan, math.nan)
    tip_max: tuple[float, float] = (math.nan, math.nan)
    lo: StackEquilibrium | None = None
    top: StackEquilibrium | None = None
    curve_f: FloatArray = field(default_factory=lambda: np.empty(0))
    curve_tip_x: FloatArray = field(default_factory=lambda: np.empty(0))
    curve_tip_y: FloatArray = field(default_factory=lambda: np.empty(0))
    curve_k_tip_min: FloatArray = field(default_factory=lambda: np.empty(0))
    curve_k_tip_max: FloatArray = field(default_factory=lambda: np.empty(0))
    curve_drift: FloatArray = field(default_factory=lambda: np.empty(0))

    @property
    def ok(self) -> bool:
        """True when ``status == "ok"``."""
        return self.status == "ok"

    def to_dict(self, curve: bool = False) -> dict[str, Any]:
        """Plain floats, ints and strings (NaN where undefined); the curve as lists if asked."""
        out: dict[str, Any] = {
            "status": self.status,
            "reason": self.reason,
            "ratios": list(self.ratios),
            "delta": float(self.delta),
            "cable_min": list(self.cable_min),
            "f_min": float(self.f_min),
            "f_lo": float(self.f_lo),
            "f_max": float(self.f_max),
            "f_lo_limit": self.f_lo_limit,
            "f_max_limit": self.f_max_limit,
            "f_lo_module": int(self.f_lo_module),
            "f_max_module": int(self.f_max_module),
            "drift": float(self.drift),
            "k_tip_min_lo": float(self.k_tip_min_lo),
            "k_tip_min_max": float(self.k_tip_min_max),
            "k_tip_max_lo": float(self.k_tip_max_lo),
            "k_tip_max_max": float(self.k_tip_max_max),
            "tip_range": float(self.tip_range),
            "tip_x_lo": float(self.tip_lo[0]),
            "tip_y_lo": float(self.tip_lo[1]),
            "tip_x_max": float(self.tip_max[0]),
            "tip_y_max": float(self.tip_max[1]),
        }
        if curve:
            out["curve"] = {
                "f": self.curve_f.tolist(),
                "tip_x": self.curve_tip_x.tolist(),
                "tip_y": self.curve_tip_y.tolist(),
                "k_tip_min": self.curve_k_tip_min.tolist(),
                "k_tip_max": self.curve_k_tip_max.tolist(),
                "drift": self.curve_drift.tolist(),
            }
        return out


Margins = dict[str, float]


@dataclass(frozen=True)
class _Conditions:
    stack: Stack
    regions: tuple[Regions, ...]
    cable_min: tuple[float, ...]
    f_min: float
    _seen: dict[int, tuple[StackEquilibrium, Margins]] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )

    def margins(self, e: StackEquilibrium) -> Margins:
        hit = self._seen.get(id(e))
        if hit is not None and hit[0] is e:
            return dict(hit[1])
        out: Margins = {}
        for k, d in enumerate(self.stack.modules):
            j = k + 1
            for i, name in enumerate(("t_central", "t_left", "t_right")):
                t = float(e.tension[k, i])
                out[f"{name}.{j}"] = min(t - d.t_min, d.t_max - t)
            reg = self.regions[k]
            out[f"region.{j}"] = reg.eps - float(reg.distance_to_narrow(float(e.theta[k]), float(e.phi[k])))
            out[f"cable_length.{j}"] = float(min(e.length[k, 1], e.length[k, 2])) - self.cable_min[k]
        out["stability"] = e.lowest_eigenvalue
        out["f_min"] = float(e.forces[0, 0]) - self.f_min
        self._seen[id(e)] = (e, out)
        return dict(out)

    def with_drift(self, tip_ref: FloatArray, delta: float) -> Callable[[StackEquilibrium], Margins]:
        def margins(e: StackEquilibrium) -> Margins:
            out = self.margins(e)
            out["drift"] = delta - float(np.hypot(*(e.tip - tip_ref)))
            return out

        return margins


def _holds(m: Margins) -> bool:
    return min(m.values()) >= 0.0


def _binding(m: Margins, names: Sequence[str]) -> str:
    return min(names, key=lambda k: m[k])


def _split(limit: str) -> tuple[str, int]:
    name, _, module = limit.partition(".")
    return name, int(module) if module else 0


class _Branch(Branch[StackEquilibrium]):
    """Continuation along ``t_left_k = F``, ``t_right_k = F / r_k``."""

    def __init__(self, stack: Stack, ratios: tuple[float, ...]) -> None:
        self.stack = stack
        self.ratios = np.array(ratios, dtype=float)

    def forces(self, level: float) -> FloatArray:
        return np.stack([np.full(len(self.ratios), level), level / self.ratios], axis=-1)

    def refine(self, e: StackEquilibrium, level: float) -> StackEquilibrium | None:
        return refine_stack_equilibrium(self.stack, self.forces(level), e)

    def level_of(self, e: StackEquilibrium) -> float:
        return float(e.forces[0, 0])


def _check(
    stack: Stack, ratio: float | Sequence[float], cable_min: float | Sequence[float]
) -> tuple[tuple[float, ...], tuple[float, ...]]:
    from tdesign.errors import InputError

    n = stack.n_modules
    ratios = (float(ratio),) * n if isinstance(ratio, int | float) else tuple(float(r) for r in ratio)
    cmins = (float(cable_min),) * n if isinstance(cable_min, int | float) else tuple(float(c) for c in cable_min)
    if len(ratios) != n:
        raise InputError("ratio", f"give one ratio or one per module ({n}), got {len(ratios)}")
    if len(cmins) != n:
        raise InputError("cable_min", f"give one cable_min or one per module ({n}), got {len(cmins)}")
    return ratios, cmins


def stack_modulation(
    stack: Stack,
    ratio: float | Sequence[float] = 2.0,
    delta: float = 1e-3,
    *,
    cable_min: float | Sequence[float] = CABLE_MIN,
    f_min: float = F_MIN,
    regions: Sequence[Regions] | None = None,
) -> StackModulationResult:
    """Stiffness modulation of a stack along one force level ``F``.

    Parameters
    ----------
    stack : Stack
    ratio : float or sequence of float
        ``t_left / t_right`` of every module (one number for all) [1], positive.
    delta : float
        Allowed drift of the tip from its place at ``F_max`` [m], positive.
    cable_min : float or sequence of float
        Shortest lateral cable, one for every module or one per module [m] (see
        :func:`similar_cable_min`).
    f_min : float
        Smallest level ``F`` the actuators control [N].
    regions : sequence of Regions, optional
        Every module's regions (default :func:`tdesign.stack.elastic.module_regions`).

    Returns
    -------
    StackModulationResult
        Nothing raises for a valid stack: the status says when there is no range.

    Raises
    ------
    InputError
        An option out of range, or a per-module sequence of the wrong length.
    """
    ratios, cmins = _check(stack, ratio, cable_min)
    for r in ratios:
        check_options(r, delta, 0.0, f_min)
    for c in cmins:
        check_options(1.0, delta, c, f_min)
    base: dict[str, Any] = {"ratios": ratios, "delta": float(delta), "cable_min": cmins, "f_min": float(f_min)}
    f_a = max(max(d.t_min, r * d.t_min, f_min) for d, r in zip(stack.modules, ratios, strict=True))
    f_b = min(min(d.t_max, r * d.t_max) for d, r in zip(stack.modules, ratios, strict=True))
    if f_b <= 0.0 or f_a > f_b:
        return StackModulationResult("no_admissible_level", f"no level F >= {f_min:g} N keeps every "
                                     "module's lateral forces within its tension bounds", **base)
    regs = module_regions(stack) if regions is None else tuple(regions)
    conditions = _Conditions(stack, regs, cmins, float(f_min))
    levels = np.geomspace(f_a, f_b, _N_LEVELS) if f_a < f_b else np.array([f_b])
    branch = _Branch(stack, ratios)
    track: list[StackEquilibrium | None] | None = None
    for idx in sorted({len(levels) - 1, len(levels) // 2, len(levels) // 6}, reverse=True):
        seed = narrow_equilibrium(stack, branch.forces(float(levels[idx])), regs)
        if seed is not None and seed.stable:
            track = branch.track(seed, idx, levels)
            break
    if track is None:
        return StackModulationResult("no_narrow_equilibrium", "no stable narrow equilibrium of the "
                                     "stack at any seed level", **base)
    ok_top = [i for i, e in enumerate(track) if e is not None and _holds(conditions.margins(e))]
    if not ok_top:
        return StackModulationResult("no_admissible_narrow_level", "the narrow branch has no level "
                                     "where every condition holds in every module", **base)
    i_max = ok_top[-1]
    e_top = track[i_max]
    assert e_top is not None
    if i_max == len(levels) - 1:
        f_max, e_max = float(levels[i_max]), e_top
        lateral = [k for k in conditions.margins(e_max) if k.startswith(("t_left.", "t_right."))]
        f_max_limit = _binding(conditions.margins(e_max), lateral)
    else:
        f_max, e_max, f_max_limit = boundary(branch, e_top, float(levels[i_max + 1]), conditions.margins)
    tip_max = e_max.tip.copy()
    full = conditions.with_drift(tip_max, delta)

    def lower(m: Margins) -> list[str]:
        return ["f_min", *(k for k in m if k.startswith(("t_left.", "t_right.")))]

    def downward(conds: Callable[[StackEquilibrium], Margins]) -> tuple[float, StackEquilibrium, str]:
        return walk_down(branch, track, levels, i_max, e_max, conds, lower)

    f_lo, e_lo, f_lo_limit = downward(full)
    f_adm, _, _ = downward(conditions.margins)
    curve = np.geomspace(f_max, f_adm, _N_CURVE) if f_adm < f_max else np.array([f_max])
    rows = [(float(f), e_c.tip[0], e_c.tip[1], e_c.k_tip_min, e_c.k_tip_max, float(np.hypot(*(e_c.tip - tip_max))))
            for f, e_c in zip(curve, branch.follow(e_max, curve), strict=False)]
    arr = np.array(rows[::-1], dtype=float).reshape(-1, 6)
    lo_name, lo_module = _split(f_lo_limit)
    max_name, max_module = _split(f_max_limit)
    return StackModulationResult(
        "ok", "", **base, f_lo=f_lo, f_max=f_max, f_lo_limit=lo_name, f_max_limit=max_name,
        f_lo_module=lo_module, f_max_module=max_module,
        drift=float(np.hypot(*(e_lo.tip - tip_max))),
        k_tip_min_lo=e_lo.k_tip_min, k_tip_min_max=e_max.k_tip_min,
        k_tip_max_lo=e_lo.k_tip_max, k_tip_max_max=e_max.k_tip_max,
        tip_range=e_max.k_tip_min / e_lo.k_tip_min,
        tip_lo=(float(e_lo.tip[0]), float(e_lo.tip[1])),
        tip_max=(float(tip_max[0]), float(tip_max[1])), lo=e_lo, top=e_max,
        curve_f=arr[:, 0], curve_tip_x=arr[:, 1], curve_tip_y=arr[:, 2],
        curve_k_tip_min=arr[:, 3], curve_k_tip_max=arr[:, 4], curve_drift=arr[:, 5],
    )


@dataclass(frozen=True)
class PayloadLimit:
    """The largest extra tip mass a stack carries at one level on its narrow branch.

    Attributes
    ----------
    payload : float
        Extra mass at the tip (added to ``m_N``) [kg]; every condition of
        :func:`stack_modulation` but the drift holds in every module up to it.
    limit : str
        The condition that sets it (``branch_end`` when the branch folds).
    module : int
        Its module (from 1), 0 for a condition of the stack.
    equilibrium : StackEquilibrium
        The equilibrium at that payload.
    """

    payload: float
    limit: str
    module: int
    equilibrium: StackEquilibrium


def tip_payload(
    stack: Stack,
    level: float,
    ratio: float | Sequence[float] = 2.0,
    *,
    cable_min: float | Sequence[float] = CABLE_MIN,
    f_min: float = F_MIN,
    regions: Sequence[Regions] | None = None,
    max_payload: float = 100.0,
    rtol: float = 1e-9,
) -> PayloadLimit | None:
    """Largest extra tip mass with every condition holding at the level ``F`` (the narrow
    branch followed by continuation in the payload, the end by bisection to ``rtol``).

    The regions stay those of the stack without the payload (the payload is a load, not part
    of the design). None when the stack has no admissible narrow equilibrium at ``level``.
    """
    ratios, cmins = _check(stack, ratio, cable_min)
    regs = module_regions(stack) if regions is None else tuple(regions)
    conditions = _Conditions(stack, regs, cmins, float(f_min))
    forces = _Branch(stack, ratios).forces(float(level))
    e0 = narrow_equilibrium(stack, forces, regs)
    if e0 is None or not _holds(conditions.margins(e0)):
        return None
    m_tip = stack.modules[-1].mass
    from tdesign.stack.elastic import solve_from

    def at(extra: float, start: StackEquilibrium) -> StackEquilibrium | None:
        loaded = stack.replace_module(stack.n_modules, mass=m_tip + extra)
        return solve_from(loaded, forces, start.z)

    def good(e: StackEquilibrium | None, start: StackEquilibrium) -> bool:
        if e is None or float(np.abs(np.remainder(e.z[:, :2] - start.z[:, :2] + np.pi, 2 * np.pi) - np.pi).max()) > 0.5:
            return False
        return _holds(conditions.margins(e))

    m_ok, e_ok = 0.0, e0
    step = 0.01
    m_bad: float | None = None
    while m_ok < max_payload:
        trial = min(m_ok + step, max_payload)
        e = at(trial, e_ok)
        if good(e, e_ok):
            assert e is not None
            m_ok, e_ok = trial, e
            step *= 2.0
        else:
            m_bad = trial
            break
    if m_bad is None:
        return PayloadLimit(m_ok, "max_payload", 0, e_ok)
    while m_bad - m_ok > rtol * max(m_bad, 1e-12):
        mid = 0.5 * (m_ok + m_bad)
        e = at(mid, e_ok)
        if good(e, e_ok):
            assert e is not None
            m_ok, e_ok = mid, e
        else:
            m_bad = mid
    beyond = at(m_bad, e_ok)
    if beyond is None or (not good(beyond, e_ok) and _holds(conditions.margins(beyond))):
        return PayloadLimit(m_ok, "branch_end", 0, e_ok)
    name, module = _split(_binding(conditions.margins(beyond), list(conditions.margins(beyond))))
    return PayloadLimit(m_ok, name, module, e_ok)
