"""Per-design figures of merit: one flat record used by sweeps, the optimiser and ``evaluate``.

:func:`evaluate` turns a :class:`~tdesign.design.Design` into a flat mapping of
finite numbers and short strings, deterministic for given inputs, so that a table
of designs is one row per design with the same columns everywhere.

Groups of metrics
-----------------
``workspace``
    The figures of :func:`tdesign.workspace.summarize` (joint fractions and areas,
    Cartesian areas, component counts, the antagonistic share of the narrow region) and
    the extent of the narrow region on the torus: ``narrow_theta_span`` and
    ``narrow_mean_width``. Regions are those of :mod:`tdesign.regions` (cut at the
    indeterminate poses), taken on ``region_grid`` cells per axis: the workspace grid
    when it resolves the narrow bands, else the finer grid of
    :func:`tdesign.workspace.region_grid` (at least 600), whatever ``grid`` is.
``modulation``
    Stiffness modulation along a force ratio, from :func:`tdesign.modulation.modulation`
    on the regions of the same grid: ``f_lo``, ``f_max``, ``modulation_range`` (with the
    stiffness felt at P), ``modulation_range_eig`` (with the paper's eigenvalue),
    ``drift``, ``k_perp_lo``, ``k_perp_max``, ``k2_lo``, ``k2_max``, the limits that set
    both ends (``f_lo_limit``, ``f_max_limit``) and ``modulation_status``.
``capacity``
    Loads at P (:mod:`tdesign.wrench`): ``wrench_feasible_fraction`` of the torus grid
    for a wrench set (the static fraction without one), and ``capacity_narrow_median``,
    ``capacity_narrow_max``, the capacity margin [N] over the narrow region (of the
    grid that resolves it, as for the modulation).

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

from tdesign.design import Design
from tdesign.errors import InputError

if TYPE_CHECKING:
    from tdesign.modulation import ModulationResult
    from tdesign.workspace import WorkspaceSummary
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
    "workspace_record",
]

#: Numeric workspace figures, in column order.
WORKSPACE_KEYS: tuple[str, ...] = (
    "joint_fraction",
    "joint_area_rad2",
    "narrow_joint_fraction",
    "region_grid",
    "narrow_joint_area_rad2",
    "suspended_joint_area_rad2",
    "narrow_antagonistic_share",
    "cartesian_area_m2",
    "narrow_cartesian_area_m2",
    "suspended_cartesian_area_m2",
    "n_components",
    "n_narrow_components",
    "n_indeterminate_poses",
    "narrow_theta_span",
    "narrow_mean_width",
    "lp_poses",
)

#: Modulation figures, in column order (numeric, then the strings).
MODULATION_KEYS: tuple[str, ...] = (
    "f_lo",
    "f_max",
    "modulation_range",
    "modulation_range_eig",
    "drift",
    "k_perp_lo",
    "k_perp_max",
    "k2_lo",
    "k2_max",
    "f_lo_limit",
    "f_max_limit",
    "modulation_status",
)

_MODULATION_NUMERIC: tuple[str, ...] = MODULATION_KEYS[:-3]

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


def workspace_record(summary: WorkspaceSummary) -> dict[str, float | int]:
    """The ``workspace`` group of :func:`evaluate` from a workspace summary."""
    data = summary.figures()
    data["narrow_theta_span"] = data["narrow_theta_span_rad"]
    data["narrow_mean_width"] = data["narrow_mean_width_rad"]
    out: dict[str, float | int] = {}
    for key in WORKSPACE_KEYS:
        value = data[key]
        out[key] = int(value) if key.startswith(("n_", "lp_", "region_")) else float(value)
    return out


def modulation_record(result: ModulationResult) -> dict[str, float | str]:
    """The ``modulation`` group of :func:`evaluate` from one modulation analysis.

    Every number is ``0.0`` and both limits ``""`` unless the status is ``"ok"`` and all
    the numbers are finite.
    """
    zeros: dict[str, float | str] = {**dict.fromkeys(_MODULATION_NUMERIC, 0.0), "f_lo_limit": "", "f_max_limit": ""}
    if not result.ok:
        return {**zeros, "modulation_status": result.status}
    data: Mapping[str, Any] = result.to_dict()
    out: dict[str, float | str] = {key: float(data[key]) for key in _MODULATION_NUMERIC}
    bad = [key for key, value in out.items() if not math.isfinite(float(value))]
    if bad:
        return {**zeros, "modulation_status": f"non_finite_{bad[0]}"}
    out["f_lo_limit"] = result.f_lo_limit
    out["f_max_limit"] = result.f_max_limit
    out["modulation_status"] = "ok"
    return out


def evaluate(
    design: Design,
    grid: int = 300,
    metrics: Iterable[str] = ("workspace", "modulation"),
    ratio: float = 2.0,
    delta: float = 1e-3,
    method: str = "auto",
    cable_min: float = 5e-3,
    f_min: float = 1.0,
    wrench: WrenchSet | None = None,
    k_floor: float = 0.0,
    load: float = 0.0,
) -> dict[str, float | int | str]:
    """Figures of merit of one design, as a flat record.

    Parameters
    ----------
    design : Design
    grid : int
        Cells per axis of the workspace grid (joint torus and Cartesian box). Every
        region figure (narrow and suspended shares and areas, components, the
        modulation's region check, the capacity over the narrow region) is taken on the
        grid that resolves the narrow bands, ``region_grid`` in the record: this grid
        when it is at least :func:`tdesign.workspace.region_grid` of the design (600 or
        finer), else that grid.
    metrics : iterable of {"workspace", "modulation", "capacity"}
        Groups to compute; the keys are :func:`metric_names` of them, in that order.
    ratio : float
        Force ratio ``t_left / t_right`` of the modulation [-].
    delta : float
        Allowed drift of the end point for ``f_lo`` [m].
    method : {"auto", "closed-form", "lp"}
        Workspace classification method.
    cable_min : float
        Shortest admissible lateral cable along the modulation branch [m].
    f_min : float
        Smallest lateral force of the modulation branch [N].
    wrench : WrenchBox or ForceDisc, optional
        Wrench set of ``wrench_feasible_fraction`` (``capacity`` group); none: the static workspace.
    k_floor, load : float
        Service conditions of the modulation branch: smallest ``k_perp`` [N/m] and capacity
        margin [N] kept along it (``0``: off).

    Returns
    -------
    dict
        Keys of :func:`metric_names`; floats and ints are finite, the strings are
        ``f_lo_limit``, ``f_max_limit`` and ``modulation_status`` (see the module
        docstring for missing values).
    """
    from tdesign.modulation import check_options
    from tdesign.workspace import resolving_regions, summarize

    groups = check_metrics(metrics)
    check_options(float(ratio), float(delta), float(cable_min), float(f_min), float(k_floor), float(load))
    out: dict[str, float | int | str] = {}
    summary = summarize(design, int(grid), method)
    if "workspace" in groups:
        out.update(workspace_record(summary))
    if "modulation" in groups:
        from tdesign.modulation import modulation

        result = modulation(
            design, ratio=float(ratio), delta=float(delta), cable_min=float(cable_min),
            f_min=float(f_min), k_floor=float(k_floor), load=float(load),
            region=resolving_regions(design, summary),
        )
        out.update(modulation_record(result))
    if "capacity" in groups:
        from tdesign.wrench.summary import capacity_record

        out.update(capacity_record(design, summary, method, wrench))
    for key, value in out.items():
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(f"metric {key} is not finite ({value!r})")
    return out
