"""Figures of merit of a stack as a flat record: its row of a sweep and of ``tdesign evaluate STACK``.

Two groups, as for one module (:mod:`tdesign.metrics`):

``workspace``
    The feasible share of the 2N-torus (:func:`~tdesign.stack.workspace.joint_workspace`:
    an exact grid count for ``N <= 2``, a scrambled Sobol estimate with its 95 % interval
    for ``N >= 3``; the interval equals the count for a grid), the share of the torus each
    module limits, the tip workspace (:func:`~tdesign.stack.tip.tip_workspace`: area and its
    error estimate, median and widest orientation span over the reached cells, cells near a
    singularity), the arm's height and total mass.
``modulation``
    The stack's stiffness modulation along its narrow branch
    (:func:`~tdesign.stack.modulation.stack_modulation`): the levels ``F_lo`` and ``F_max``,
    the tip's drift, ``k_tip_min`` and ``k_tip_max`` at both ends, their range and the
    condition (and module) that sets each end. The columns carry a ``tip_`` prefix: they are
    the tip's, and a one-module stack's agree with the single module's ``modulation`` group
    to about 1e-9, not bit for bit (another solver path), so they do not share its names.
``stiffness``
    The narrow equilibrium under one case of lateral forces (``forces``, left and right per
    module, base first; :func:`~tdesign.stack.elastic.narrow_equilibrium`): the tip, its
    stiffness ``k_tip_max`` and ``k_tip_min``, both stabilities and every module's central
    tension, the row of ``tdesign stiffness STACK --forces``; ``stiffness_status`` is
    ``no_narrow_equilibrium`` (numbers 0, flags false) when there is none.

A one-module stack's ``joint_fraction`` and ``lp_poses`` are the single module's, bit for
bit (the same grid classification). Missing values follow :mod:`tdesign.metrics`: a
modulation without a range gives 0.0 for its numbers and ``""`` for its limits, an empty tip
workspace 0.0 for its orientation spans. Nothing here prints or writes files.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from tdesign.errors import InputError
from tdesign.stack.model import Stack
from tdesign.stack.tip import DEFAULT_TIP_GRID, TipWorkspace, tip_cells_for, tip_samples, tip_workspace
from tdesign.stack.workspace import DEFAULT_SAMPLES, DEFAULT_SCRAMBLES, StackWorkspace, joint_workspace

__all__ = [
    "STACK_METRIC_GROUPS",
    "STACK_MODULATION_KEYS",
    "StackEvaluation",
    "check_stack_forces",
    "check_stack_metrics",
    "stack_evaluation",
    "stack_metric_names",
    "stack_stiffness_keys",
    "stack_workspace_keys",
]

#: The stack's metric groups (the single module's ``capacity`` has no stack form).
STACK_METRIC_GROUPS: tuple[str, ...] = ("workspace", "modulation", "stiffness")

#: The ``modulation`` group of a stack, in column order (numbers, then modules and strings).
STACK_MODULATION_KEYS: tuple[str, ...] = (
    "tip_f_lo",
    "tip_f_max",
    "tip_range",
    "tip_drift",
    "k_tip_min_lo",
    "k_tip_min_max",
    "k_tip_max_lo",
    "k_tip_max_max",
    "tip_f_lo_module",
    "tip_f_max_module",
    "tip_f_lo_limit",
    "tip_f_max_limit",
    "tip_modulation_status",
)
_MODULATION_NUMERIC = STACK_MODULATION_KEYS[:8]


def stack_workspace_keys(n_modules: int) -> tuple[str, ...]:
    """The ``workspace`` group of an ``n_modules`` stack, in column order."""
    return (
        "joint_fraction",
        "joint_fraction_ci_low",
        "joint_fraction_ci_high",
        "joint_method",
        *(f"module_{k}_limited_fraction" for k in range(1, n_modules + 1)),
        "tip_area_m2",
        "tip_area_error_m2",
        "median_orientation_range_rad",
        "max_orientation_range_rad",
        "tip_parallel_cells",
        "tip_serial_cells",
        "height_m",
        "total_mass_kg",
        "lp_poses",
    )


def stack_stiffness_keys(n_modules: int) -> tuple[str, ...]:
    """The ``stiffness`` group of an ``n_modules`` stack, in column order."""
    return ("tip_x", "tip_y", "tip_theta", "k_tip_max", "k_tip_min", "stable", "stable_force_control",
            *(f"t_central_{k}" for k in range(1, n_modules + 1)), "stiffness_status")


def check_stack_forces(forces: Sequence[float], n_modules: int, key: str = "forces") -> tuple[float, ...]:
    """``2N`` finite, non-negative lateral forces (left, right per module, base first) [N]."""
    values = tuple(forces)
    if len(values) != 2 * n_modules:
        raise InputError(key, f"a stack of {n_modules} modules needs {2 * n_modules} forces (left, right per "
                         f"module, base first), got {len(values)}")
    for v in values:
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise InputError(key, f"forces are finite numbers in N, got {v!r}")
        if v < 0.0:
            raise InputError(key, f"lateral forces are cable tensions, never negative, got {v!r}")
    return tuple(float(v) for v in values)


def check_stack_metrics(metrics: Iterable[str], key: str = "metrics") -> tuple[str, ...]:
    """Validate the metric groups of a stack; returns them in canonical order without duplicates."""
    chosen = list(metrics)
    unknown = [m for m in chosen if m not in STACK_METRIC_GROUPS]
    if unknown:
        raise InputError(key, f"{unknown[0]!r} is not a metric group of a stack (known: "
                         f"{', '.join(STACK_METRIC_GROUPS)})")
    if not chosen:
        raise InputError(key, "choose at least one metric group")
    return tuple(m for m in STACK_METRIC_GROUPS if m in chosen)


def stack_metric_names(metrics: Iterable[str], n_modules: int) -> tuple[str, ...]:
    """Keys of :attr:`StackEvaluation.record` for these groups, in order."""
    groups = check_stack_metrics(metrics)
    out: tuple[str, ...] = ()
    if "workspace" in groups:
        out += stack_workspace_keys(n_modules)
    if "modulation" in groups:
        out += STACK_MODULATION_KEYS
    if "stiffness" in groups:
        out += stack_stiffness_keys(n_modules)
    return out


@dataclass(frozen=True)
class StackEvaluation:
    """What :func:`stack_evaluation` computed: the flat ``record`` and the results behind it.

    ``joint`` and ``tip`` are None without the ``workspace`` group, ``modulation`` (a
    :class:`~tdesign.stack.modulation.StackModulationResult`) without ``modulation``,
    ``equilibrium`` (a :class:`~tdesign.stack.elastic.StackEquilibrium`) without
    ``stiffness`` or a narrow equilibrium.
    """

    record: dict[str, float | int | str | bool]
    joint: StackWorkspace | None = None
    tip: TipWorkspace | None = None
    modulation: Any = None
    equilibrium: Any = None


def _workspace_record(stack: Stack, joint: StackWorkspace, tip: TipWorkspace) -> dict[str, float | int | str | bool]:
    data = tip.to_dict()
    out: dict[str, float | int | str | bool] = {
        "joint_fraction": float(joint.joint_fraction),
        "joint_fraction_ci_low": float(joint.ci_low),
        "joint_fraction_ci_high": float(joint.ci_high),
        "joint_method": joint.method,
    }
    for k, share in enumerate(joint.module_limits, start=1):
        out[f"module_{k}_limited_fraction"] = float(share)
    out["tip_area_m2"] = float(tip.area)
    out["tip_area_error_m2"] = float(tip.area_error)
    for key in ("median_orientation_range_rad", "max_orientation_range_rad"):
        value = data[key]
        out[key] = 0.0 if value is None else float(value)  # no reached cell: no span
    out["tip_parallel_cells"] = int(data["tip_parallel_cells"])
    out["tip_serial_cells"] = int(data["tip_serial_cells"])
    out["height_m"] = float(stack.height)
    out["total_mass_kg"] = stack.total_mass
    out["lp_poses"] = int(joint.lp_poses)
    return out


def _modulation_record(result: Any) -> dict[str, float | int | str | bool]:
    zeros: dict[str, float | int | str | bool] = {
        **dict.fromkeys(_MODULATION_NUMERIC, 0.0), "tip_f_lo_module": 0, "tip_f_max_module": 0,
        "tip_f_lo_limit": "", "tip_f_max_limit": "",
    }
    if not result.ok:
        return {**zeros, "tip_modulation_status": result.status}
    numbers = {
        "tip_f_lo": result.f_lo, "tip_f_max": result.f_max, "tip_range": result.tip_range,
        "tip_drift": result.drift, "k_tip_min_lo": result.k_tip_min_lo, "k_tip_min_max": result.k_tip_min_max,
        "k_tip_max_lo": result.k_tip_max_lo, "k_tip_max_max": result.k_tip_max_max,
    }
    out: dict[str, float | int | str | bool] = {key: float(value) for key, value in numbers.items()}
    bad = [key for key, value in out.items() if not math.isfinite(float(value))]
    if bad:
        return {**zeros, "tip_modulation_status": f"non_finite_{bad[0]}"}
    out["tip_f_lo_module"] = int(result.f_lo_module)
    out["tip_f_max_module"] = int(result.f_max_module)
    out["tip_f_lo_limit"] = result.f_lo_limit
    out["tip_f_max_limit"] = result.f_max_limit
    out["tip_modulation_status"] = "ok"
    return out


def _stiffness_record(stack: Stack, e: Any) -> dict[str, float | int | str | bool]:
    n = stack.n_modules
    zeros: dict[str, float | int | str | bool] = {
        "tip_x": 0.0, "tip_y": 0.0, "tip_theta": 0.0, "k_tip_max": 0.0, "k_tip_min": 0.0, "stable": False,
        "stable_force_control": False, **{f"t_central_{k}": 0.0 for k in range(1, n + 1)},
    }
    if e is None:
        return {**zeros, "stiffness_status": "no_narrow_equilibrium"}
    data = e.to_dict()
    out: dict[str, float | int | str | bool] = {}
    for key in stack_stiffness_keys(n)[:-1]:
        value = data[key]
        out[key] = bool(value) if key.startswith("stable") else float(value)
    bad = [k for k, v in out.items() if isinstance(v, float) and not math.isfinite(v)]
    if bad:
        return {**zeros, "stiffness_status": f"non_finite_{bad[0]}"}
    out["stiffness_status"] = "ok"
    return out


def stack_evaluation(
    stack: Stack,
    grid: int = 64,
    metrics: Iterable[str] = ("workspace",),
    ratio: float = 2.0,
    delta: float = 1e-3,
    cable_min: float = 5e-3,
    f_min: float = 1.0,
    samples: int = DEFAULT_SAMPLES,
    scrambles: int = DEFAULT_SCRAMBLES,
    tip_cells: int | None = None,
    tip_grid: int = DEFAULT_TIP_GRID,
    forces: Sequence[float] | None = None,
) -> StackEvaluation:
    """Figures of merit of a stack (see the module docstring).

    Parameters
    ----------
    stack : Stack
    grid : int
        Cells per axis of the 2N-torus grid of ``N <= 2`` [1].
    metrics : iterable of {"workspace", "modulation"}
    ratio : float
        ``t_left / t_right`` of every module along the modulation [1].
    delta : float
        Allowed tip drift for ``F_lo`` [m].
    cable_min : float
        Shortest lateral cable of every module along the modulation [m].
    f_min : float
        Smallest level ``F`` [N].
    samples, scrambles : int
        Sobol points per scramble (a power of two) and scrambles of ``N >= 3``; the tip map
        of ``N >= 3`` takes as many points (:func:`~tdesign.stack.tip.tip_samples`).
    tip_cells : int, optional
        Cells per axis of the tip map (default :func:`~tdesign.stack.tip.tip_workspace`'s;
        for one module ``grid``, the single module's Cartesian grid).
    tip_grid : int
        Module 1's joint grid of a two-module tip map [1].
    forces : sequence of float, optional
        The ``stiffness`` group's lateral forces, ``2N`` of them (left, right per module,
        base first) [N].

    Returns
    -------
    StackEvaluation
        ``record`` has the keys of :func:`stack_metric_names`; its floats are finite.
    """
    groups = check_stack_metrics(metrics)
    case: tuple[float, ...] = ()
    if "stiffness" in groups:
        if forces is None:
            raise InputError("forces", "the stiffness group needs the lateral forces (left, right per module)")
        case = check_stack_forces(forces, stack.n_modules)
    record: dict[str, float | int | str | bool] = {}
    joint = tip = result = e = None
    if "workspace" in groups:
        joint = joint_workspace(stack, int(grid), samples=int(samples), scrambles=int(scrambles))
        tip = tip_workspace(stack, tip_cells_for(stack, grid, tip_cells), grid=int(tip_grid),
                            samples=tip_samples(int(samples), int(scrambles)))
        record.update(_workspace_record(stack, joint, tip))
    if "modulation" in groups:
        from tdesign.stack.modulation import stack_modulation

        result = stack_modulation(stack, ratio=float(ratio), delta=float(delta), cable_min=float(cable_min),
                                  f_min=float(f_min))
        record.update(_modulation_record(result))
    if "stiffness" in groups:
        from tdesign.stack.elastic import narrow_equilibrium

        e = narrow_equilibrium(stack, case)
        record.update(_stiffness_record(stack, e))
    for key, value in record.items():
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(f"metric {key} is not finite ({value!r})")
    return StackEvaluation(record, joint, tip, result, e)
