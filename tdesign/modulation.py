"""Stiffness modulation along a force ratio (the model guide, "Stiffness modulation").

Along ``t_left = F``, ``t_right = F / r`` the stable narrow equilibrium ``P(F)`` is followed
by continuation (Newton from the neighbouring level) over a geometric grid of levels, and
every boundary is root-found with Brent's method (that of :func:`tdesign.roots.brentq`,
scipy's algorithm) on a function of ``F`` along the branch; both compiled
(:mod:`tdesign.kernels.continuation`), one kernel call for the branch and one per end
(:func:`tdesign.continuation.boundary` decides which). The conditions, checked along the
whole branch, each a margin that is ``>= 0`` where it holds:

``t_central``, ``t_left``, ``t_right``
    the tension within ``[t_min, t_max]`` [N];
``stability``
    the equilibrium stable (lowest eigenvalue of ``K``, every free length held);
``region``
    the angles in, or within the cut radius ``eps`` of, the narrow region of the
    rigid-cable static workspace (:mod:`tdesign.regions`) [rad];
``cable_length``
    both lateral cables at least ``cable_min`` long [m];
``f_min``
    ``F`` at least the smallest force the actuators control [N];
``drift``
    (for ``F_lo`` only) ``|P(F) - P(F_max)| <= delta`` [m];
``k_floor``
    (service condition, off unless ``k_floor > 0``) ``k_perp >= k_floor`` [N/m]: a
    disturbance force ``d`` at P moves it by at most ``d / k_floor``; bounds ``F_lo``;
``load``
    (service condition, off unless ``load > 0``) the capacity margin at least ``load``
    [N]: the largest force at P, in any direction, that tensions within their bounds
    still balance at the equilibrium pose besides the weight; bounds ``F_max``.

Every length is that of the elastic equilibrium (the central cable stretched by
``t_central / k_central``), never the rigid geometry at the same angles; the capacity
margin too is that of the equilibrium's own geometry (``W = -(dL/dq)^T``).

``F_max`` is the largest level where every condition holds; ``F_lo`` the smallest level
with the drift within ``delta`` and every condition holding from there up to ``F_max``;
``branch_end`` names an end where the branch itself folds. No internal constant can set an
end: the lowest level searched is where ``f_min`` or a lateral ``t_min`` binds.

``M = k_perp(F_max) / k_perp(F_lo)`` with ``k_perp`` the stiffness felt at P perpendicular
to the central cable (:func:`tdesign.kinetostatics.stiffness_at_p`, unit-independent);
``M_eig`` is the same ratio of the paper's eigenvalue ``k2``. The status is ``"ok"`` only
when ``M`` is positive and finite and no end set by ``stability`` has lost its stiffness
(``k_perp`` there below :data:`_VANISHING` of the other end's: where ``K`` turns singular the
stiffness felt at P goes to zero, so ``M`` is 0 or unbounded, never a range).

A design can hold more than one narrow stable branch; each is analysed and the one with
the largest ``M`` is returned (``n_branches`` says how many; fig1a and fig5 hold one at
the default force ratio). Designs without a narrow equilibrium or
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

from tdesign.continuation import FOLD_RTOL, XTOL, boundary, python_root, walk_down
from tdesign.design import Design
from tdesign.display import Plotted
from tdesign.geometry import FloatArray
from tdesign.kernels import continuation as kc
from tdesign.kernels import equilibrium as ke
from tdesign.kinetostatics import MODE_KINDS, Equilibrium, _from_row, equilibria
from tdesign.regions import Regions

__all__ = [
    "CABLE_MIN",
    "F_MIN",
    "LIMITS",
    "STATUSES",
    "ModulationResult",
    "capacity_at",
    "check_options",
    "modulation",
]

#: Possible values of :attr:`ModulationResult.status`.
STATUSES: tuple[str, ...] = (
    "ok",
    "no_admissible_level",
    "no_narrow_equilibrium",
    "no_admissible_narrow_level",
    "no_positive_range",
)
#: Conditions that can set ``F_lo`` or ``F_max``.
LIMITS: tuple[str, ...] = (
    "drift",
    "f_min",
    "t_central",
    "t_left",
    "t_right",
    "cable_length",
    "stability",
    "region",
    "branch_end",
    "k_floor",
    "load",
)
#: Default shortest lateral cable [m].
CABLE_MIN = 5e-3
#: Default smallest lateral force the actuators control [N].
F_MIN = 1.0

_N_LEVELS = 48
_N_CURVE = 60
_VANISHING = 1e-6  # k_perp at a stability-limited end below this share of the other's: lost


@dataclass(frozen=True, repr=False)
class ModulationResult(Plotted):
    """Outcome of :func:`modulation` for one design.

    Attributes
    ----------
    status : str
        One of :data:`STATUSES`; every number below is NaN unless ``status == "ok"``.
    reason : str
        A sentence explaining the status.
    ratio, delta : float
        Force ratio ``t_left / t_right`` [1] and drift allowance [m].
    cable_min, f_min : float
        Shortest lateral cable [m] and smallest lateral force [N] allowed.
    f_lo, f_max : float
        Lowest and highest level ``F = t_left`` [N].
    f_lo_limit, f_max_limit : str
        Condition that sets each end, one of :data:`LIMITS`.
    drift : float
        ``|P(F_lo) - P(F_max)|`` [m]; equals ``delta`` when ``f_lo_limit == "drift"``.
    k_perp_lo, k_perp_max : float
        Stiffness felt at P perpendicular to the central cable at ``F_lo`` and ``F_max`` [N/m].
    k2_lo, k2_max : float
        The paper's perpendicular eigenvalue of ``K`` at both ends [N/m] (unit-dependent).
    modulation_range : float
        ``M = k_perp_max / k_perp_lo`` [1].
    modulation_range_eig : float
        ``M_eig = k2_max / k2_lo`` [1].
    p_lo, p_max : tuple of float
        Output point P at both ends [m].
    theta_max, phi_max : float
        Angles of the equilibrium at ``F_max`` [rad].
    n_branches : int
        Number of distinct narrow stable branches analysed.
    k_floor, load : float
        The service conditions: smallest ``k_perp`` [N/m] and capacity margin [N] kept
        along the branch (``0.0``: off).
    kp_max_lo, kp_min_lo, kp_max_max, kp_min_max : float
        Eigenvalues of the Cartesian stiffness ``K_P`` at P at ``F_lo`` and ``F_max`` [N/m].
    capacity_lo, capacity_max : float
        Capacity margin at both ends [N].
    cable_length_lo, cable_length_max : float
        Shortest lateral cable of the equilibrium at both ends [m].
    cable_length_min : float
        Shortest lateral cable along the branch from ``F_lo`` to ``F_max`` [m]; its margin
        is ``cable_length_min - cable_min`` (:attr:`cable_margin`).
    curve_capacity, curve_cable_length : ndarray
        Capacity margin [N] and shortest lateral cable [m] of each curve sample.
    curve_f, curve_x, curve_y, curve_k_perp, curve_k2, curve_drift, curve_t_central : ndarray
        The branch sampled over its admissible stretch down from ``F_max``: level [N],
        P [m], ``k_perp`` [N/m], ``k2`` [N/m], drift [m], central tension [N].
    curve_stable : ndarray of bool
        Stability of each sample.
    """

    status: str
    reason: str
    ratio: float
    delta: float
    cable_min: float = CABLE_MIN
    f_min: float = F_MIN
    f_lo: float = math.nan
    f_max: float = math.nan
    f_lo_limit: str = ""
    f_max_limit: str = ""
    drift: float = math.nan
    k_perp_lo: float = math.nan
    k_perp_max: float = math.nan
    k2_lo: float = math.nan
    k2_max: float = math.nan
    modulation_range: float = math.nan
    modulation_range_eig: float = math.nan
    p_lo: tuple[float, float] = (math.nan, math.nan)
    p_max: tuple[float, float] = (math.nan, math.nan)
    theta_max: float = math.nan
    phi_max: float = math.nan
    n_branches: int = 0
    k_floor: float = 0.0
    load: float = 0.0
    kp_max_lo: float = math.nan
    kp_min_lo: float = math.nan
    kp_max_max: float = math.nan
    kp_min_max: float = math.nan
    capacity_lo: float = math.nan
    capacity_max: float = math.nan
    cable_length_lo: float = math.nan
    cable_length_max: float = math.nan
    cable_length_min: float = math.nan
    curve_f: FloatArray = field(default_factory=lambda: np.empty(0))
    curve_x: FloatArray = field(default_factory=lambda: np.empty(0))
    curve_y: FloatArray = field(default_factory=lambda: np.empty(0))
    curve_k_perp: FloatArray = field(default_factory=lambda: np.empty(0))
    curve_k2: FloatArray = field(default_factory=lambda: np.empty(0))
    curve_drift: FloatArray = field(default_factory=lambda: np.empty(0))
    curve_t_central: FloatArray = field(default_factory=lambda: np.empty(0))
    curve_stable: np.ndarray[Any, np.dtype[np.bool_]] = field(
        default_factory=lambda: np.empty(0, dtype=bool)
    )
    curve_capacity: FloatArray = field(default_factory=lambda: np.empty(0))
    curve_cable_length: FloatArray = field(default_factory=lambda: np.empty(0))

    @property
    def cable_margin(self) -> float:
        """``cable_length_min - cable_min`` [m]: how far the shortest lateral cable along
        the branch stays above its bound."""
        return self.cable_length_min - self.cable_min

    @property
    def stiffness_ratio_lo(self) -> float:
        """``kp_max / kp_min`` of ``K_P`` at ``F_lo`` [1]."""
        return self.kp_max_lo / self.kp_min_lo

    @property
    def stiffness_ratio_max(self) -> float:
        """``kp_max / kp_min`` of ``K_P`` at ``F_max`` [1]."""
        return self.kp_max_max / self.kp_min_max

    @property
    def displacement_lo(self) -> float:
        """Largest displacement of P under a unit force at ``F_lo``, ``1 / kp_min`` [m/N]."""
        return 1.0 / self.kp_min_lo

    @property
    def displacement_max(self) -> float:
        """Largest displacement of P under a unit force at ``F_max``, ``1 / kp_min`` [m/N]."""
        return 1.0 / self.kp_min_max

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
            "cable_min": float(self.cable_min),
            "f_min": float(self.f_min),
            "f_lo": float(self.f_lo),
            "f_max": float(self.f_max),
            "f_lo_limit": self.f_lo_limit,
            "f_max_limit": self.f_max_limit,
            "drift": float(self.drift),
            "k_perp_lo": float(self.k_perp_lo),
            "k_perp_max": float(self.k_perp_max),
            "modulation_range": float(self.modulation_range),
            "k2_lo": float(self.k2_lo),
            "k2_max": float(self.k2_max),
            "modulation_range_eig": float(self.modulation_range_eig),
            "x_lo": float(self.p_lo[0]),
            "y_lo": float(self.p_lo[1]),
            "x_max": float(self.p_max[0]),
            "y_max": float(self.p_max[1]),
            "theta_max": float(self.theta_max),
            "phi_max": float(self.phi_max),
            "n_branches": int(self.n_branches),
            "k_floor": float(self.k_floor),
            "load": float(self.load),
            "kp_max_lo": float(self.kp_max_lo),
            "kp_min_lo": float(self.kp_min_lo),
            "kp_max_max": float(self.kp_max_max),
            "kp_min_max": float(self.kp_min_max),
            "stiffness_ratio_lo": float(self.stiffness_ratio_lo),
            "stiffness_ratio_max": float(self.stiffness_ratio_max),
            "displacement_lo": float(self.displacement_lo),
            "displacement_max": float(self.displacement_max),
            "capacity_lo": float(self.capacity_lo),
            "capacity_max": float(self.capacity_max),
            "cable_length_lo": float(self.cable_length_lo),
            "cable_length_max": float(self.cable_length_max),
            "cable_length_min": float(self.cable_length_min),
            "cable_margin": float(self.cable_margin),
        }
        if curve:
            out["curve"] = {
                "f": self.curve_f.tolist(),
                "x": self.curve_x.tolist(),
                "y": self.curve_y.tolist(),
                "k_perp": self.curve_k_perp.tolist(),
                "k2": self.curve_k2.tolist(),
                "drift": self.curve_drift.tolist(),
                "t_central": self.curve_t_central.tolist(),
                "stable": self.curve_stable.tolist(),
                "capacity": self.curve_capacity.tolist(),
                "cable_length": self.curve_cable_length.tolist(),
            }
        return out


# --------------------------------------------------------------------------------------
# conditions along the branch: each is >= 0 where satisfied


def _k2(e: Equilibrium) -> float:
    return e.k_of("perpendicular")


def capacity_at(design: Design, poses: FloatArray) -> FloatArray:
    """Capacity margin [N] of equilibrium poses ``q = (x, y, theta)``, shape ``(n, 3)``.

    The platform held at the pose's own geometry (the central cable as stretched):
    ``W = -(dL/dq)^T`` (:func:`tdesign.kinetostatics.cable_kinematics`), the closed form
    of :mod:`tdesign.wrench.closed_form` where ``W`` is well conditioned, the conic
    program elsewhere.
    """
    from tdesign.kinetostatics import cable_kinematics
    from tdesign.wrench.maps import capacity_from_wrench

    q = np.asarray(poses, dtype=float).reshape(-1, 3)
    _, grad, _, _ = cable_kinematics(design, q)
    return np.asarray(capacity_from_wrench(design, -np.swapaxes(grad, -1, -2)))


@dataclass(frozen=True)
class _Conditions:
    """The conditions of the module docstring for one design and set of options."""

    design: Design
    region: Regions
    cable_min: float
    f_min: float
    k_floor: float = 0.0
    load: float = 0.0
    # margins per equilibrium (the analysis asks for those of one equilibrium several times)
    _seen: dict[int, tuple[Equilibrium, dict[str, float]]] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )

    def margins(self, e: Equilibrium) -> dict[str, float]:
        hit = self._seen.get(id(e))
        if hit is not None and hit[0] is e:
            return dict(hit[1])
        out = self._margins(e)
        self._seen[id(e)] = (e, out)  # holds e, so its id stays its own
        return dict(out)

    def _margins(self, e: Equilibrium) -> dict[str, float]:
        d = self.design
        out = {
            name: min(t - d.t_min, d.t_max - t)
            for name, t in (("t_central", e.t_central), ("t_left", e.t_left), ("t_right", e.t_right))
        }
        out["stability"] = float(e.k[2])
        out["region"] = self.region.eps - float(self.region.distance_to_narrow(e.theta, e.phi))
        out["cable_length"] = min(e.lateral_lengths) - self.cable_min
        out["f_min"] = e.t_left - self.f_min
        if self.k_floor > 0.0:
            out["k_floor"] = e.k_perp - self.k_floor
        if self.load > 0.0:
            out["load"] = float(capacity_at(d, e.q)[0]) - self.load
        return out

    def with_drift(self, p_ref: FloatArray, delta: float) -> _Margins:
        """The margins with ``drift``: ``delta - |P - p_ref|`` [m]."""
        return _Margins(self, (float(p_ref[0]), float(p_ref[1])), float(delta))

    def options(self) -> FloatArray:
        """The float vector of :func:`tdesign.kernels.continuation.margin` (no drift)."""
        d, reg = self.design, self.region
        return np.array([d.t_min, d.t_max, self.cable_min, self.f_min, self.k_floor, 0.0, 0.0, 0.0,
                         reg.eps, 2.0 * np.pi / reg.n])

    def reach(self) -> int:
        """Cells the region's distance search spans (that of :meth:`Regions.distance_to_narrow`)."""
        return math.ceil(2.0 * self.region.eps / (2.0 * np.pi / self.region.n)) + 1


@dataclass(frozen=True)
class _Margins:
    """The margins of :class:`_Conditions`, with ``drift`` from ``p_ref`` when it is given."""

    conditions: _Conditions
    p_ref: tuple[float, float] | None = None
    delta: float = 0.0

    def __call__(self, e: Equilibrium) -> dict[str, float]:
        out = self.conditions.margins(e)
        if self.p_ref is not None:
            out["drift"] = self.delta - float(np.hypot(e.x - self.p_ref[0], e.y - self.p_ref[1]))
        return out

    def options(self) -> FloatArray:
        """:meth:`_Conditions.options` with ``delta`` and ``p_ref``."""
        out = self.conditions.options()
        if self.p_ref is not None:
            out[5], out[6], out[7] = self.delta, self.p_ref[0], self.p_ref[1]
        return out


def _binding(margins: dict[str, float], names: tuple[str, ...]) -> str:
    """The condition among ``names`` with the smallest margin (the one that binds)."""
    return min(names, key=lambda k: margins[k])


# --------------------------------------------------------------------------------------
# continuation


class _Branch:
    """Continuation along ``t_left = F, t_right = F / ratio``, compiled
    (:mod:`tdesign.kernels.continuation`): the branch over the levels, the curve, the end
    of the branch and the root of a condition, one kernel call each."""

    def __init__(self, design: Design, ratio: float) -> None:
        from tdesign.kernels import design_params

        self.design = design
        self.ratio = float(ratio)
        self.params = design_params(design)

    @staticmethod
    def _start(e: Equilibrium) -> FloatArray:
        return np.array([e.theta, e.phi, e.central_length])

    @staticmethod
    def level_of(e: Equilibrium) -> float:
        """``F = t_left`` [N]."""
        return e.t_left

    def step(self, e: Equilibrium, level: float, depth: int = kc.STEP_DEPTH) -> Equilibrium | None:
        """Equilibrium at ``level`` from ``e`` (at a nearby level), a failed step split up to
        ``depth`` times."""
        row = np.empty(ke.N_FIELDS)
        ok = kc.step(self.params, self._start(e), e.t_left, float(level), self.ratio, int(depth), row)
        return _from_row(row, False) if ok else None

    def track(
        self, seed: Equilibrium, seed_index: int, levels: FloatArray
    ) -> list[Equilibrium | None]:
        """Equilibria at every level, continued outward from ``levels[seed_index]``."""
        rows = np.empty((len(levels), ke.N_FIELDS))
        found = np.empty(len(levels), dtype=np.bool_)
        kc.track(self.params, self._start(seed), seed.t_left, seed_index, np.asarray(levels, dtype=float),
                 self.ratio, rows, found)
        out: list[Equilibrium | None] = [_from_row(r, False) if ok else None for r, ok in zip(rows, found, strict=True)]
        out[seed_index] = seed
        return out

    def follow(self, e: Equilibrium, levels: FloatArray) -> FloatArray:
        """Rows of :data:`~tdesign.kernels.equilibrium.FIELDS` at ``levels`` in turn from
        ``e``, up to the first level the branch does not reach."""
        rows = np.empty((len(levels), ke.N_FIELDS))
        count = kc.follow(self.params, self._start(e), e.t_left, np.asarray(levels, dtype=float), self.ratio,
                          rows)
        return rows[:count]

    def end(self, e_ok: Equilibrium, f_bad: float) -> tuple[float, Equilibrium]:
        """Last level of the branch between ``e_ok.t_left`` and ``f_bad`` (bisection)."""
        row = np.empty(ke.N_FIELDS)
        f_end, moved = kc.branch_end(self.params, self._start(e_ok), e_ok.t_left, float(f_bad), self.ratio,
                                     FOLD_RTOL, row)
        return float(f_end), (_from_row(row, False) if moved else e_ok)

    def root(
        self, e_ok: Equilibrium, f_bad: float, name: str, margins: Callable[[Equilibrium], dict[str, float]]
    ) -> tuple[float, Equilibrium] | None:
        """Level between ``e_ok`` (``name`` holds) and ``f_bad`` (it fails) where the margin
        ``name`` crosses zero, with its equilibrium; None when it does not change sign along
        the branch. Brent's method (:func:`tdesign.roots.brentq`) to :data:`~tdesign.continuation.XTOL`,
        compiled for the margins of :class:`_Margins` but the capacity margin (a conic
        program where ``W`` is ill conditioned)."""
        f_ok = e_ok.t_left
        if name == "load" or not isinstance(margins, _Margins):
            return python_root(self, e_ok, f_bad, name, margins)
        xtol = XTOL * max(1.0, abs(f_ok))
        row = np.empty(ke.N_FIELDS)
        reg = margins.conditions.region
        status, root = kc.boundary_root(
            self.params, self._start(e_ok), f_ok, float(f_bad), self.ratio, kc.CONDITIONS.index(name),
            margins.options(), reg.labels, margins.conditions.reach(), xtol, 1e-15, row)
        if status == 1:
            return None
        if status == 2:
            raise ValueError(f"the margin {name} is NaN along the branch; solver cannot continue.")
        if status == 3:
            raise RuntimeError("brentq failed to converge after 100 iterations")
        assert status == 0  # brentq only evaluated levels where the branch exists
        return float(root), _from_row(row, False)


def _levels(design: Design, ratio: float, f_min: float) -> tuple[float, float]:
    """Range of ``F`` with ``F >= f_min`` and both lateral forces within the bounds [N]."""
    f_a = max(design.t_min, ratio * design.t_min, f_min)
    f_b = min(design.t_max, ratio * design.t_max)
    return f_a, f_b


def _seeds(
    conditions: _Conditions, ratio: float, levels: FloatArray
) -> list[tuple[int, Equilibrium]]:
    design = conditions.design
    seeds = []
    for idx in (len(levels) - 1, len(levels) // 2, len(levels) // 6):
        f = float(levels[idx])
        for e in equilibria(design, f, f / ratio):
            if not (e.stable and e.t_central >= design.t_min):
                continue
            if conditions.margins(e)["region"] >= 0.0:
                seeds.append((idx, e))
    return seeds


def _same(a: Equilibrium, b: Equilibrium) -> bool:
    return (
        abs(math.remainder(a.theta - b.theta, 2 * math.pi)) < 1e-6
        and abs(math.remainder(a.phi - b.phi, 2 * math.pi)) < 1e-6
    )


def _holds(margins: dict[str, float]) -> bool:
    return min(margins.values()) >= 0.0


def _analyse_branch(
    branch: _Branch,
    conditions: _Conditions,
    track: list[Equilibrium | None],
    levels: FloatArray,
    ratio: float,
    delta: float,
) -> ModulationResult:
    options: dict[str, Any] = {"cable_min": conditions.cable_min, "f_min": conditions.f_min,
                               "k_floor": conditions.k_floor, "load": conditions.load}
    ok_top = [i for i, e in enumerate(track) if e is not None and _holds(conditions.margins(e))]
    if not ok_top:
        return ModulationResult(
            "no_admissible_narrow_level",
            "the narrow branch has no level where every condition holds (tensions, stability, "
            "region, cable length" + (", k_floor" if conditions.k_floor > 0.0 else "")
            + (", load" if conditions.load > 0.0 else "") + ")",
            ratio,
            delta,
            **options,
        )
    i_max = ok_top[-1]
    e_top = track[i_max]
    assert e_top is not None
    if i_max == len(levels) - 1:
        # the top level puts the larger lateral force at t_max
        f_max, e_max = float(levels[i_max]), e_top
        f_max_limit = _binding(conditions.margins(e_max), ("t_left", "t_right"))
    else:
        f_max, e_max, f_max_limit = boundary(branch, e_top, float(levels[i_max + 1]), _Margins(conditions))
    p_max = np.array([e_max.x, e_max.y])
    full = conditions.with_drift(p_max, delta)

    def downward(conds: _Margins) -> tuple[float, Equilibrium, str]:
        # the lowest level is where f_min or a lateral t_min binds
        return walk_down(branch, track, levels, i_max, e_max, conds, lambda m: ("f_min", "t_left", "t_right"))

    f_lo, e_lo, f_lo_limit = downward(full)
    f_adm, _, _ = downward(_Margins(conditions))
    drift = float(np.hypot(e_lo.x - p_max[0], e_lo.y - p_max[1]))

    # the curve over the admissible stretch, continued down from F_max
    curve_f = np.geomspace(f_max, f_adm, _N_CURVE)
    chain = branch.follow(e_max, curve_f)[::-1]
    curve_drift = np.hypot(chain[:, 0] - p_max[0], chain[:, 1] - p_max[1])
    curve_k2 = np.array([_k2_of_row(r) for r in chain], dtype=float)
    design = conditions.design
    poses = np.concatenate([np.array([e_lo.q, e_max.q]), _poses_of_rows(chain)])
    capacity = capacity_at(design, poses)
    cable_min_along = _shortest_lateral(branch, e_lo, e_max, chain)
    limits_known = f_lo_limit in LIMITS and f_max_limit in LIMITS
    m_range = e_max.k_perp / e_lo.k_perp
    status, reason = "ok", ""
    if not limits_known:
        status, reason = "no_admissible_narrow_level", (
            f"an end is not set by a known limit ({f_lo_limit}, {f_max_limit})")
    elif not (math.isfinite(m_range) and m_range > 0.0) or (
        f_max_limit == "stability" and e_max.k_perp <= _VANISHING * abs(e_lo.k_perp)
    ) or (f_lo_limit == "stability" and e_lo.k_perp <= _VANISHING * abs(e_max.k_perp)):
        status, reason = "no_positive_range", (
            f"k_perp is {e_lo.k_perp:.6g} N/m at F_lo ({f_lo_limit}) and {e_max.k_perp:.6g} N/m at "
            f"F_max ({f_max_limit}): no positive, finite range (a stability-limited end has lost "
            "its stiffness)")
    return ModulationResult(
        status,
        reason,
        ratio,
        delta,
        **options,
        f_lo=f_lo,
        f_max=f_max,
        f_lo_limit=f_lo_limit,
        f_max_limit=f_max_limit,
        drift=drift,
        k_perp_lo=e_lo.k_perp,
        k_perp_max=e_max.k_perp,
        k2_lo=_k2(e_lo),
        k2_max=_k2(e_max),
        modulation_range=m_range,
        modulation_range_eig=_k2(e_max) / _k2(e_lo),
        p_lo=(e_lo.x, e_lo.y),
        p_max=(e_max.x, e_max.y),
        theta_max=e_max.theta,
        phi_max=e_max.phi,
        kp_max_lo=e_lo.kp_max,
        kp_min_lo=e_lo.kp_min,
        kp_max_max=e_max.kp_max,
        kp_min_max=e_max.kp_min,
        capacity_lo=float(capacity[0]),
        capacity_max=float(capacity[1]),
        cable_length_lo=min(e_lo.lateral_lengths),
        cable_length_max=min(e_max.lateral_lengths),
        cable_length_min=cable_min_along,
        curve_f=chain[:, 5].copy(),
        curve_x=chain[:, 0].copy(),
        curve_y=chain[:, 1].copy(),
        curve_k_perp=chain[:, 40].copy(),
        curve_k2=curve_k2,
        curve_drift=curve_drift,
        curve_t_central=chain[:, 4].copy(),
        curve_stable=chain[:, 9] > 0.0,
        curve_capacity=capacity[2:],
        curve_cable_length=np.minimum(chain[:, 35], chain[:, 36]),
    )


def _k2_of_row(row: FloatArray) -> float:
    """:func:`_k2` of a row of :data:`~tdesign.kernels.equilibrium.FIELDS`."""
    kinds = [int(k) for k in row[32:35]]
    return float(row[20 + kinds.index(MODE_KINDS.index("perpendicular"))])


def _poses_of_rows(rows: FloatArray) -> FloatArray:
    """``q = (x, y, theta)`` of rows of :data:`~tdesign.kernels.equilibrium.FIELDS`, theta
    wrapped as :class:`Equilibrium` has it, shape ``(n, 3)``."""
    out = np.empty((len(rows), 3))
    out[:, 0], out[:, 1] = rows[:, 0], rows[:, 1]
    out[:, 2] = (rows[:, 2] + math.pi) % (2.0 * math.pi) - math.pi
    return out


def _shortest_lateral(branch: _Branch, e_lo: Equilibrium, e_max: Equilibrium, chain: FloatArray) -> float:
    """Shortest lateral cable of the elastic equilibria from ``F_lo`` to ``F_max`` [m].

    The smallest of both ends and of the curve samples (rows, by rising level) between
    them; a minimum at an inner sample is refined by a bounded scalar search between its
    neighbours.
    """
    inner = chain[(chain[:, 5] > e_lo.t_left) & (chain[:, 5] < e_max.t_left)]
    levels = [e_lo.t_left, *inner[:, 5].tolist(), e_max.t_left]
    lengths = [min(e_lo.lateral_lengths), *np.minimum(inner[:, 35], inner[:, 36]).tolist(),
               min(e_max.lateral_lengths)]
    i = int(np.argmin(lengths))
    if i in (0, len(levels) - 1):
        return float(lengths[i])
    from scipy.optimize import minimize_scalar

    start = _from_row(inner[i - 1], False)

    def shortest(level: float) -> float:
        e = branch.step(start, level)
        return math.inf if e is None else min(e.lateral_lengths)

    found = minimize_scalar(shortest, bounds=(levels[i - 1], levels[i + 1]), method="bounded",
                            options={"xatol": 1e-9 * max(1.0, start.t_left)})
    return float(min(lengths[i], float(found.fun)))


def check_options(
    ratio: float, delta: float, cable_min: float = CABLE_MIN, f_min: float = F_MIN,
    k_floor: float = 0.0, load: float = 0.0,
) -> None:
    """Validate the modulation options; raises :class:`~tdesign.errors.InputError` naming one.

    ``ratio``, ``delta`` and ``f_min`` must be positive and finite, ``cable_min``,
    ``k_floor`` and ``load`` non-negative and finite (``0`` turns a service condition off).
    """
    from tdesign.errors import InputError

    for name, value in (("ratio", ratio), ("delta", delta), ("f_min", f_min)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
            raise InputError(name, f"must be a positive finite number, got {value!r}")
    for name, value in (("cable_min", cable_min), ("k_floor", k_floor), ("load", load)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0.0):
            raise InputError(name, f"must be a non-negative finite number, got {value!r}")


def modulation(
    design: Design,
    ratio: float = 2.0,
    delta: float = 1e-3,
    *,
    cable_min: float = CABLE_MIN,
    f_min: float = F_MIN,
    k_floor: float = 0.0,
    load: float = 0.0,
    region: Regions | None = None,
) -> ModulationResult:
    """Stiffness modulation range of a design along a force ratio.

    Parameters
    ----------
    design : Design
    ratio : float
        ``r = t_left / t_right`` [1], positive.
    delta : float
        Allowed drift of the output point from its position at ``F_max`` [m], positive.
    cable_min : float
        Shortest admissible lateral cable [m], non-negative.
    f_min : float
        Smallest lateral force ``F = t_left`` the actuators control [N], positive.
    k_floor : float
        Service condition: smallest acceptable ``k_perp`` along the branch [N/m]; ``0``
        (default) is off.
    load : float
        Service condition: capacity margin the pose keeps along the branch [N]; ``0``
        (default) is off.
    region : Regions, optional
        Regions of the rigid-cable static workspace that decide the narrow region; default
        those of a :data:`tdesign.workspace.MIN_REGION_GRID` grid (600 cells per axis, the
        coarsest that resolves the narrow bands).

    Returns
    -------
    ModulationResult
        ``status == "ok"`` with ``F_lo``, ``F_max``, drift, ``k_perp`` and ``k2`` at both
        ends, ``M``, ``M_eig``, the service figures at both ends and the sampled curve;
        otherwise a status from :data:`STATUSES` and a reason.

    Raises
    ------
    InputError
        If an option is out of range (:func:`check_options`).
    """
    check_options(ratio, delta, cable_min, f_min, k_floor, load)
    options: dict[str, Any] = {"cable_min": cable_min, "f_min": f_min, "k_floor": float(k_floor),
                               "load": float(load)}
    f_a, f_b = _levels(design, ratio, f_min)
    if f_b <= 0.0 or f_a > f_b:
        return ModulationResult(
            "no_admissible_level",
            f"no level F >= {f_min:g} N keeps both lateral forces within "
            f"[{design.t_min:g}, {design.t_max:g}] N at ratio {ratio:g}",
            ratio,
            delta,
            **options,
        )
    if region is None:
        from tdesign.workspace import resolving_regions

        region = resolving_regions(design)
    conditions = _Conditions(design, region, float(cable_min), float(f_min), float(k_floor),
                             float(load))
    levels = np.geomspace(f_a, f_b, _N_LEVELS) if f_a < f_b else np.array([f_b])
    branch = _Branch(design, ratio)
    tracks: list[list[Equilibrium | None]] = []
    for idx, seed in _seeds(conditions, ratio, levels):
        known = tracks and any(t[idx] is not None and _same(t[idx], seed) for t in tracks)  # type: ignore[arg-type]
        if not known:
            tracks.append(branch.track(seed, idx, levels))
    if not tracks:
        return ModulationResult(
            "no_narrow_equilibrium",
            "no stable equilibrium in the narrow region with a taut central cable at any seed level",
            ratio,
            delta,
            **options,
        )
    results = [_analyse_branch(branch, conditions, t, levels, ratio, delta) for t in tracks]
    ok = [r for r in results if r.ok]
    best = max(ok, key=lambda r: r.modulation_range) if ok else results[0]
    return dataclasses.replace(best, n_branches=len(tracks))
