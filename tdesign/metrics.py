"""Per-design figures of merit: one flat record used by sweeps, the optimiser and ``evaluate``.

:func:`evaluate` turns a :class:`~tdesign.design.Design` into a flat mapping of
finite numbers and short strings, deterministic for given inputs, so that a table
of designs is one row per design with the same columns everywhere.

Groups of metrics
-----------------
``workspace``
    The figures of :func:`tdesign.workspace.summarize` (joint fractions and areas,
    Cartesian areas, component counts) and the extent of the narrow region on the
    torus: ``narrow_theta_span`` and ``narrow_mean_width``.
``modulation``
    Stiffness modulation along a force ratio (MODEL.md, "Stiffness modulation"),
    from :func:`tdesign.modulation.modulation`: ``f_lo``, ``f_max``,
    ``modulation_range``, ``drift``, ``k2_lo``, ``k2_max`` and ``modulation_status``.
``capacity``
    Loads at P (:mod:`tdesign.wrench`): ``wrench_feasible_fraction`` of the torus grid
    for a wrench set (the static fraction without one), and ``capacity_narrow_median``,
    ``capacity_narrow_max``, the capacity margin [N] over the narrow region.

Missing values
--------------
NaN never appears in the record. When the modulation cannot be computed for a
design (``modulation_status`` is not ``"ok"``: no narrow equilibrium, no admissible
level) every numeric modulation field is
``0.0`` and the status string says why. The fields are always present, so every row
of a sweep has the same columns.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from tdesign.design import Design
from tdesign.errors import InputError

if TYPE_CHECKING:
    from tdesign.modulation import ModulationResult
    from tdesign.wrench.sets import WrenchSet

__all__ = [
    "CAPACITY_KEYS",
    "METRIC_GROUPS",
    "MODULATION_KEYS",
    "WORKSPACE_KEYS",
    "check_metrics",
    "evaluate",
    "metric_names",
    "modulation_record",
    "narrow_extent",
]

#: Numeric workspace figures, in column order.
WORKSPACE_KEYS: tuple[str, ...] = (
    "joint_fraction",
    "joint_area_rad2",
    "narrow_joint_fraction",
    "narrow_joint_area_rad2",
    "suspended_joint_area_rad2",
    "cartesian_area_m2",
    "narrow_cartesian_area_m2",
    "suspended_cartesian_area_m2",
    "n_components",
    "n_narrow_components",
    "narrow_theta_span",
    "narrow_mean_width",
    "lp_poses",
)

#: Modulation figures, in column order (numeric, then the status string).
MODULATION_KEYS: tuple[str, ...] = (
    "f_lo",
    "f_max",
    "modulation_range",
    "drift",
    "k2_lo",
    "k2_max",
    "modulation_status",
)

_MODULATION_NUMERIC: tuple[str, ...] = MODULATION_KEYS[:-1]

#: Load figures (:func:`tdesign.wrench.summary.capacity_record`), in column order.
CAPACITY_KEYS: tuple[str, ...] = ("wrench_feasible_fraction", "capacity_narrow_median", "capacity_narrow_max")

#: The metric groups :func:`evaluate` knows, with their keys.
METRIC_GROUPS: dict[str, tuple[str, ...]] = {
    "workspace": WORKSPACE_KEYS,
    "modulation": MODULATION_KEYS,
    "capacity": CAPACITY_KEYS,
}


def check_metrics(metrics: Iterable[str]) -> tuple[str, ...]:
    """Validate metric group names; returns them in canonical order without duplicates."""
    chosen = list(metrics)
    unknown = [m for m in chosen if m not in METRIC_GROUPS]
    if unknown:
        raise InputError(
            "metrics", f"unknown metric group {unknown[0]!r} (known: {', '.join(METRIC_GROUPS)})"
        )
    if not chosen:
        raise InputError("metrics", "choose at least one metric group")
    return tuple(m for m in METRIC_GROUPS if m in chosen)


def metric_names(metrics: Iterable[str]) -> tuple[str, ...]:
    """Keys of the record :func:`evaluate` returns for these metric groups, in order."""
    return tuple(k for m in check_metrics(metrics) for k in METRIC_GROUPS[m])


def narrow_extent(
    narrow: np.ndarray[Any, np.dtype[np.bool_]],
) -> tuple[float, float]:
    """Theta span and mean phi-width of a narrow set on an ``n x n`` torus grid [rad].

    Parameters
    ----------
    narrow : ndarray of bool, shape (n, n)
        Narrow cells, indexed ``[i_theta, j_phi]`` as in
        :class:`~tdesign.workspace.GridClassification`.

    Returns
    -------
    theta_span : float
        Measure of the union of the theta columns that hold a narrow cell, i.e. the
        number of such columns times the cell width [rad]. On the torus this is the
        union of every narrow component's theta coverage, so two components side by
        side in theta add up and one crossing the seam is not cut.
    mean_width : float
        Mean, over those columns, of the measure of the narrow set in the column
        (narrow cells times the cell width) [rad]; ``0.0`` when the set is empty.
    """
    n = narrow.shape[0]
    step = 2.0 * math.pi / n
    per_column = narrow.sum(axis=1)
    occupied = per_column > 0
    count = int(occupied.sum())
    if count == 0:
        return 0.0, 0.0
    return float(count * step), float(per_column[occupied].mean() * step)


def _workspace_record(design: Design, grid: int, method: str) -> dict[str, float | int]:
    from tdesign.workspace import summarize

    summary = summarize(design, grid, method)
    data = summary.to_dict()
    g = summary.grid
    span, width = narrow_extent(g.feasible & g.antagonistic)
    data["narrow_theta_span"] = span
    data["narrow_mean_width"] = width
    out: dict[str, float | int] = {}
    for key in WORKSPACE_KEYS:
        value = data[key]
        out[key] = int(value) if key.startswith(("n_", "lp_")) else float(value)
    return out


def modulation_record(result: ModulationResult) -> dict[str, float | str]:
    """The ``modulation`` group of :func:`evaluate` from one modulation analysis.

    Every number is ``0.0`` unless the status is ``"ok"`` and all of them are finite.
    """
    zeros: dict[str, float | str] = dict.fromkeys(_MODULATION_NUMERIC, 0.0)
    if not result.ok:
        return {**zeros, "modulation_status": result.status}
    data: Mapping[str, Any] = result.to_dict()
    out: dict[str, float | str] = {key: float(data[key]) for key in _MODULATION_NUMERIC}
    bad = [key for key, value in out.items() if not math.isfinite(float(value))]
    if bad:
        return {**zeros, "modulation_status": f"non_finite_{bad[0]}"}
    out["modulation_status"] = "ok"
    return out


def evaluate(
    design: Design,
    grid: int = 300,
    metrics: Iterable[str] = ("workspace", "modulation"),
    ratio: float = 2.0,
    delta: float = 1e-3,
    method: str = "auto",
    wrench: WrenchSet | None = None,
) -> dict[str, float | int | str]:
    """Figures of merit of one design, as a flat record.

    Parameters
    ----------
    design : Design
    grid : int
        Cells per axis of the workspace grid (joint torus and Cartesian box).
    metrics : iterable of {"workspace", "modulation", "capacity"}
        Groups to compute; the keys are :func:`metric_names` of them, in that order.
    ratio : float
        Force ratio ``t_left / t_right`` of the modulation [-].
    delta : float
        Allowed drift of the end point for ``f_lo`` [m].
    method : {"auto", "closed-form", "lp"}
        Workspace classification method.
    wrench : WrenchBox or ForceDisc, optional
        Wrench set of ``wrench_feasible_fraction`` (``capacity`` group); none: the static workspace.

    Returns
    -------
    dict
        Keys of :func:`metric_names`; floats and ints are finite, the only string is
        ``modulation_status`` (see the module docstring for missing values).
    """
    groups = check_metrics(metrics)
    out: dict[str, float | int | str] = {}
    if "workspace" in groups:
        out.update(_workspace_record(design, int(grid), method))
    if "modulation" in groups:
        from tdesign.modulation import modulation

        out.update(modulation_record(modulation(design, ratio=float(ratio), delta=float(delta))))
    if "capacity" in groups:
        from tdesign.wrench.summary import capacity_record

        out.update(capacity_record(design, int(grid), method, wrench))
    for key, value in out.items():
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(f"metric {key} is not finite ({value!r})")
    return out
