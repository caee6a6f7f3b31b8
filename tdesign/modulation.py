"""Stiffness modulation along a force ratio (MODEL.md, "Stiffness modulation").

Along ``t_left = F``, ``t_right = F / r`` the narrow equilibrium ``P(F)`` is followed by
continuation (Newton from the neighbouring level, :func:`tdesign.kinetostatics.refine_equilibrium`)
over a geometric grid of levels, and every boundary is root-found with
:func:`scipy.optimize.brentq` on a smooth function of ``F`` along the branch:

- ``F_max``: the largest level of the branch with every tension (central included) within
  ``[t_min, t_max]`` and the pose in the narrow region;
- ``F_lo(delta)``: going down from ``F_max``, the smallest level of the same connected
  stretch with ``drift(F) = |P(F) - P(F_max)| <= delta``, admissible tensions, a stable
  equilibrium and a narrow pose; which of these conditions stops it is reported;
- ``M = k2(F_max) / k2(F_lo)`` with ``k2`` the eigenvalue of the mode perpendicular to the
  central cable.

A design can hold more than one narrow stable branch (fig1a holds two); each is analysed
and the one with the largest ``M`` is returned. Designs without a narrow equilibrium or
without an admissible level give a result whose ``status`` says so; nothing raises for a
valid design, so sweeps and optimisers can call :func:`modulation` on any design.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import brentq

from tdesign.design import Design
from tdesign.geometry import FloatArray
from tdesign.kinetostatics import Equilibrium, equilibria, refine_equilibrium

__all__ = ["STATUSES", "ModulationResult", "modulation"]

#: Possible values of :attr:`ModulationResult.status`.
STATUSES: tuple[str, ...] = (
    "ok",
    "no_admissible_level",
    "no_narrow_equilibrium",
    "no_admissible_narrow_level",
    "unstable_at_f_max",
)

_N_LEVELS = 48
_N_CURVE = 60
_LOW_FRACTION = 1e-3  # lowest level searched, as a fraction of the highest [1]
_XTOL = 1e-12  # brentq absolute tolerance on F, relative to the level scale
_FOLD_RTOL = 1e-9  # bisection tolerance on the end (fold) of a branch, relative


@dataclass(frozen=True)
class ModulationResult:
    """Outcome of :func:`modulation` for one design.

    Attributes
    ----------
    status : str
        One of :data:`STATUSES`; every number below is NaN unless ``status == "ok"``
        (``f_max`` and ``k2_max`` may be set with ``"unstable_at_f_max"``).
    reason : str
        A sentence explaining the status.
    ratio, delta : float
        Force ratio ``t_left / t_right`` [1] and drift allowance [m].
    f_lo, f_max : float
        Lowest and highest level ``F = t_left`` [N].
    f_lo_limit, f_max_limit : str
        Condition that sets each end: ``"drift"``, ``"t_central"``, ``"t_left"``,
        ``"t_right"`` (a tension bound), ``"stability"``, ``"region"``, ``"branch_end"`` or
        ``"lowest_level"``.
    drift : float
        ``|P(F_lo) - P(F_max)|`` [m]; equals ``delta`` when ``f_lo_limit == "drift"``.
    k2_lo, k2_max : float
        Perpendicular stiffness at ``F_lo`` and ``F_max`` [N/m].
    modulation_range : float
        ``M = k2_max / k2_lo`` [1].
    p_lo, p_max : tuple of float
        Output point P at both ends [m].
    theta_max, phi_max : float
        Angles of the equilibrium at ``F_max`` [rad].
    n_branches : int
        Number of distinct narrow stable branches analysed.
    curve_f, curve_x, curve_y, curve_k2, curve_drift, curve_t_central : ndarray
        The branch sampled over its admissible stretch ``[F_low_admissible, F_max]``:
        level [N], P [m], perpendicular stiffness [N/m], drift [m], central tension [N].
    curve_stable : ndarray of bool
        Stability of each sample.
    """

    status: str
    reason: str
    ratio: float
    delta: float
    f_lo: float = math.nan
    f_max: float = math.nan
    f_lo_limit: str = ""
    f_max_limit: str = ""
    drift: float = math.nan
    k2_lo: float = math.nan
    k2_max: float = math.nan
    modulation_range: float = math.nan
    p_lo: tuple[float, float] = (math.nan, math.nan)
    p_max: tuple[float, float] = (math.nan, math.nan)
    theta_max: float = math.nan
    phi_max: float = math.nan
    n_branches: int = 0
    curve_f: FloatArray = field(default_factory=lambda: np.empty(0))
    curve_x: FloatArray = field(default_factory=lambda: np.empty(0))
    curve_y: FloatArray = field(default_factory=lambda: np.empty(0))
    curve_k2: FloatArray = field(default_factory=lambda: np.empty(0))
    curve_drift: FloatArray = field(default_factory=lambda: np.empty(0))
    curve_t_central: FloatArray = field(default_factory=lambda: np.empty(0))
    curve_stable: np.ndarray[Any, np.dtype[np.bool_]] = field(
        default_factory=lambda: np.empty(0, dtype=bool)
    )

    @property
    def ok(self) -> bool:
        """True when ``status == "ok"``."""
        return self.status == "ok"

    def to_dict(self, curve: bool = False) -> dict[str, Any]:
        """Plain floats, ints and strings (NaN where undefined); curves as lists if asked."""
        out: dict[str, Any] = {
            "status": self.status,
            "reason": self.reason,
            "ratio": float(self.ratio),
            "delta": float(self.delta),
            "f_lo": float(self.f_lo),
            "f_max": float(self.f_max),
            "f_lo_limit": self.f_lo_limit,
            "f_max_limit": self.f_max_limit,
            "drift": float(self.drift),
            "k2_lo": float(self.k2_lo),
            "k2_max": float(self.k2_max),
            "modulation_range": float(self.modulation_range),
            "x_lo": float(self.p_lo[0]),
            "y_lo": float(self.p_lo[1]),
            "x_max": float(self.p_max[0]),
            "y_max": float(self.p_max[1]),
            "theta_max": float(self.theta_max),
            "phi_max": float(self.phi_max),
            "n_branches": int(self.n_branches),
        }
        if curve:
            out["curve"] = {
                "f": self.curve_f.tolist(),
                "x": self.curve_x.tolist(),
                "y": self.curve_y.tolist(),
                "k2": self.curve_k2.tolist(),
                "drift": self.curve_drift.tolist(),
                "t_central": self.curve_t_central.tolist(),
                "stable": self.curve_stable.tolist(),
            }
        return out


# --------------------------------------------------------------------------------------
# conditions along the branch: each is >= 0 where satisfied, smooth in F


def _k2(e: Equilibrium) -> float:
    return e.k_of("perpendicular")


def _tension_margins(design: Design, e: Equilibrium) -> dict[str, float]:
    out = {}
    for name, t in (("t_central", e.t_central), ("t_left", e.t_left), ("t_right", e.t_right)):
        out[name] = min(t - design.t_min, design.t_max - t)
    return out


def _region_margin(design: Design, e: Equilibrium) -> float:
    half = design.b1 / 2.0
    s = half * abs(math.sin(e.theta))
    return e.y - s  # min of the heights of A1 and B1 [m]


def _conditions(
    design: Design, e: Equilibrium, p_ref: FloatArray | None, delta: float
) -> dict[str, float]:
    cond = _tension_margins(design, e)
    cond["region"] = _region_margin(design, e)
    if p_ref is not None:
        cond["stability"] = float(e.k[2])
        cond["drift"] = delta - float(np.hypot(e.x - p_ref[0], e.y - p_ref[1]))
    return cond


# --------------------------------------------------------------------------------------
# continuation


class _Branch:
    """Continuation along ``t_left = F, t_right = F / ratio``."""

    def __init__(self, design: Design, ratio: float) -> None:
        self.design = design
        self.ratio = ratio

    def step(self, e: Equilibrium, level: float, depth: int = 4) -> Equilibrium | None:
        """Equilibrium at ``level`` from ``e`` (at a nearby level), subdividing if needed."""
        new = refine_equilibrium(self.design, level, level / self.ratio, e)
        if new is not None or depth == 0:
            return new
        both_positive = level > 0 and e.t_left > 0
        mid = math.sqrt(level * e.t_left) if both_positive else 0.5 * (level + e.t_left)
        half = self.step(e, mid, depth - 1)
        return None if half is None else self.step(half, level, depth - 1)

    def track(
        self, seed: Equilibrium, seed_index: int, levels: FloatArray
    ) -> list[Equilibrium | None]:
        """Equilibria at every level, continued outward from ``levels[seed_index]``."""
        out: list[Equilibrium | None] = [None] * len(levels)
        out[seed_index] = seed
        for direction in (1, -1):
            e: Equilibrium | None = seed
            i = seed_index + direction
            while e is not None and 0 <= i < len(levels):
                e = self.step(e, float(levels[i]))
                out[i] = e
                i += direction
        return out

    def end(self, e_ok: Equilibrium, f_bad: float) -> tuple[float, Equilibrium]:
        """Last level of the branch between ``e_ok.t_left`` and ``f_bad`` (bisection)."""
        f_ok = e_ok.t_left
        for _ in range(60):
            if abs(f_bad - f_ok) <= _FOLD_RTOL * max(1.0, abs(f_ok)):
                break
            mid = 0.5 * (f_ok + f_bad)
            e = self.step(e_ok, mid, depth=2)
            if e is None:
                f_bad = mid
            else:
                f_ok, e_ok = mid, e
        return f_ok, e_ok


def _boundary(
    branch: _Branch,
    e_ok: Equilibrium,
    f_bad: float,
    conditions: Callable[[Equilibrium], dict[str, float]],
) -> tuple[float, Equilibrium, str]:
    """Level between ``e_ok`` (all conditions hold) and ``f_bad`` where the first one fails."""
    e_bad = branch.step(e_ok, f_bad)
    limit_if_none = ""
    if e_bad is None:
        f_end, e_end = branch.end(e_ok, f_bad)
        if min(conditions(e_end).values()) >= 0.0:
            return f_end, e_end, "branch_end"
        f_bad, e_bad, limit_if_none = f_end, e_end, "branch_end"
    failing = [k for k, v in conditions(e_bad).items() if v < 0.0]
    f_ok = e_ok.t_left
    best: tuple[float, str] | None = None
    for name in failing:

        def g(level: float, name: str = name) -> float:
            e = branch.step(e_ok, level)
            if e is None:
                return -1.0
            return conditions(e)[name]

        g_ok, g_bad = g(f_ok), g(f_bad)
        if not (g_ok >= 0.0 > g_bad):  # no sign change: the condition fails only off the branch
            continue
        root = float(brentq(g, f_ok, f_bad, xtol=_XTOL * max(1.0, abs(f_ok)), rtol=1e-15))
        if best is None or abs(root - f_ok) < abs(best[0] - f_ok):
            best = (root, name)
    if best is None:
        return f_ok, e_ok, limit_if_none or "branch_end"
    root, name = best
    e_root = branch.step(e_ok, root)
    assert e_root is not None  # brentq only evaluated levels where the branch exists
    # the root is the last level where the condition holds up to brentq's tolerance
    return root, e_root, name


def _levels(design: Design, ratio: float) -> tuple[float, float]:
    """Range of ``F`` with both lateral forces within the bounds [N]."""
    f_a = max(design.t_min, ratio * design.t_min)
    f_b = min(design.t_max, ratio * design.t_max)
    return f_a, f_b


def _seeds(design: Design, ratio: float, levels: FloatArray) -> list[tuple[int, Equilibrium]]:
    seeds = []
    for idx in (len(levels) - 1, len(levels) // 2, len(levels) // 6):
        f = float(levels[idx])
        for e in equilibria(design, f, f / ratio):
            if e.narrow and e.stable and e.t_central >= design.t_min:
                seeds.append((idx, e))
    return seeds


def _same(a: Equilibrium, b: Equilibrium) -> bool:
    return (
        abs(math.remainder(a.theta - b.theta, 2 * math.pi)) < 1e-6
        and abs(math.remainder(a.phi - b.phi, 2 * math.pi)) < 1e-6
    )


def _analyse_branch(
    branch: _Branch, track: list[Equilibrium | None], levels: FloatArray, ratio: float, delta: float
) -> ModulationResult:
    design = branch.design

    def admissible(e: Equilibrium) -> dict[str, float]:
        return _conditions(design, e, None, delta)

    ok_top = [
        i for i, e in enumerate(track) if e is not None and min(admissible(e).values()) >= 0.0
    ]
    if not ok_top:
        return ModulationResult(
            "no_admissible_narrow_level",
            "the narrow branch has no level with every tension within the bounds",
            ratio,
            delta,
        )
    i_max = ok_top[-1]
    e_top = track[i_max]
    assert e_top is not None
    if i_max == len(levels) - 1:
        # the top level puts the larger lateral force at t_max
        f_max, e_max = float(levels[i_max]), e_top
        f_max_limit = "t_left" if ratio >= 1 else "t_right"
    else:
        f_max, e_max, f_max_limit = _boundary(branch, e_top, float(levels[i_max + 1]), admissible)
    k2_max = _k2(e_max)
    p_max = np.array([e_max.x, e_max.y])
    common: dict[str, Any] = {
        "f_max": f_max,
        "f_max_limit": f_max_limit,
        "k2_max": k2_max,
        "p_max": (e_max.x, e_max.y),
        "theta_max": e_max.theta,
        "phi_max": e_max.phi,
    }
    if not e_max.stable:
        return ModulationResult(
            "unstable_at_f_max",
            "the narrow equilibrium at F_max is unstable",
            ratio,
            delta,
            **common,
        )

    def full(e: Equilibrium) -> dict[str, float]:
        return _conditions(design, e, p_max, delta)

    def downward(
        conds: Callable[[Equilibrium], dict[str, float]],
    ) -> tuple[float, Equilibrium, str]:
        # walk down the grid from F_max while the conditions hold, then root-find the edge
        e_ok = e_max
        for i in range(i_max, -1, -1):
            f = float(levels[i])
            if f >= e_ok.t_left:
                continue
            e = track[i]
            if e is None or min(conds(e).values()) < 0.0:
                return _boundary(branch, e_ok, f, conds)
            e_ok = e
        return e_ok.t_left, e_ok, "lowest_level"

    f_lo, e_lo, f_lo_limit = downward(full)
    f_adm, _, _ = downward(admissible)
    k2_lo = _k2(e_lo)
    drift = float(np.hypot(e_lo.x - p_max[0], e_lo.y - p_max[1]))

    # the curve over the admissible stretch, continued down from F_max
    curve_f = np.geomspace(f_max, f_adm, _N_CURVE) if f_adm > 0 else np.linspace(f_max, 0, _N_CURVE)
    rows = []
    e_c: Equilibrium | None = e_max
    for f in curve_f:
        e_c = branch.step(e_c, float(f)) if e_c is not None else None
        if e_c is None:
            break
        rows.append(
            (float(f), e_c.x, e_c.y, _k2(e_c), float(np.hypot(e_c.x - p_max[0], e_c.y - p_max[1])),
             e_c.t_central, e_c.stable)
        )
    arr = np.array([r[:6] for r in rows[::-1]], dtype=float).reshape(-1, 6)
    stable = np.array([r[6] for r in rows[::-1]], dtype=bool)
    return ModulationResult(
        "ok",
        "",
        ratio,
        delta,
        f_lo=f_lo,
        f_lo_limit=f_lo_limit,
        drift=drift,
        k2_lo=k2_lo,
        modulation_range=k2_max / k2_lo,
        p_lo=(e_lo.x, e_lo.y),
        curve_f=arr[:, 0],
        curve_x=arr[:, 1],
        curve_y=arr[:, 2],
        curve_k2=arr[:, 3],
        curve_drift=arr[:, 4],
        curve_t_central=arr[:, 5],
        curve_stable=stable,
        **common,
    )


def modulation(design: Design, ratio: float = 2.0, delta: float = 1e-3) -> ModulationResult:
    """Stiffness modulation range of a design along a force ratio.

    Parameters
    ----------
    design : Design
    ratio : float
        ``r = t_left / t_right`` [1], positive.
    delta : float
        Allowed drift of the output point from its position at ``F_max`` [m], positive.

    Returns
    -------
    ModulationResult
        ``status == "ok"`` with ``F_lo``, ``F_max``, drift, ``k2`` at both ends, ``M`` and
        the sampled curve; otherwise a status from :data:`STATUSES` and a reason.

    Raises
    ------
    ValueError
        If ``ratio`` or ``delta`` is not a positive finite number.
    """
    if not (math.isfinite(ratio) and ratio > 0.0):
        raise ValueError(f"ratio must be positive and finite, got {ratio!r}")
    if not (math.isfinite(delta) and delta > 0.0):
        raise ValueError(f"delta must be positive and finite, got {delta!r}")
    f_a, f_b = _levels(design, ratio)
    if f_b <= 0.0 or f_a > f_b:
        return ModulationResult(
            "no_admissible_level",
            f"no level F keeps both lateral forces within [{design.t_min:g}, {design.t_max:g}] N "
            f"at ratio {ratio:g}",
            ratio,
            delta,
        )
    f_start = max(f_a, _LOW_FRACTION * f_b)
    levels = np.geomspace(f_start, f_b, _N_LEVELS) if f_start < f_b else np.array([f_b])
    branch = _Branch(design, ratio)
    tracks: list[list[Equilibrium | None]] = []
    for idx, seed in _seeds(design, ratio, levels):
        known = tracks and any(t[idx] is not None and _same(t[idx], seed) for t in tracks)  # type: ignore[arg-type]
        if not known:
            tracks.append(branch.track(seed, idx, levels))
    if not tracks:
        return ModulationResult(
            "no_narrow_equilibrium",
            "no stable narrow-region equilibrium with a taut central cable at any seed level",
            ratio,
            delta,
        )
    results = [_analyse_branch(branch, t, levels, ratio, delta) for t in tracks]
    ok = [r for r in results if r.ok]
    best = max(ok, key=lambda r: r.modulation_range) if ok else results[0]
    return _with_branches(best, len(tracks))


def _with_branches(result: ModulationResult, n: int) -> ModulationResult:
    return dataclasses.replace(result, n_branches=n)
