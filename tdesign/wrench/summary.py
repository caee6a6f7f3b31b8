"""Figures of a capacity map and of a wrench-feasible workspace, as plain records."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from tdesign.design import Design
from tdesign.errors import InputError
from tdesign.geometry import FloatArray
from tdesign.workspace import WorkspaceSummary, resolving_regions
from tdesign.wrench.maps import CapacityMap, capacity_grid, wrench_cartesian, wrench_grid
from tdesign.wrench.sets import WrenchSet, parse_box, parse_disc

__all__ = [
    "WrenchWorkspace",
    "capacity_record",
    "capacity_summary",
    "median_max",
    "wrench_set_option",
    "wrench_workspace",
]


def median_max(values: FloatArray, mask: npt.NDArray[np.bool_]) -> tuple[float, float]:
    """Median and maximum of ``values`` over ``mask`` [N]; ``(0.0, 0.0)`` for an empty mask."""
    picked = values[mask]
    if picked.size == 0:
        return 0.0, 0.0
    return float(np.median(picked)), float(picked.max())


def capacity_summary(cmap: CapacityMap, narrow: npt.NDArray[np.bool_]) -> dict[str, Any]:
    """The JSON summary of ``tdesign capacity``: margins [N] over the static workspace and the narrow region."""
    g = cmap.grid
    median, top = median_max(cmap.joint, g.feasible)
    narrow_median, narrow_top = median_max(cmap.joint, narrow)
    plane_median, plane_top = median_max(cmap.plane, cmap.plane_feasible)
    return {
        "grid": g.n,
        "method": g.method,
        "capacity_median": median,
        "capacity_max": top,
        "capacity_narrow_median": narrow_median,
        "capacity_narrow_max": narrow_top,
        "capacity_plane_median": plane_median,
        "capacity_plane_max": plane_top,
        "joint_fraction": float(g.feasible.mean()),
        "narrow_joint_fraction": float(narrow.mean()),
        "lp_poses": cmap.lp_poses,
        "map_seconds": cmap.seconds,
    }


def wrench_set_option(box: str | None, rho: float | str | None) -> WrenchSet | None:
    """The wrench set of the ``--wrench`` / ``--force-disc`` options (at most one), validated."""
    if box is not None and rho is not None:
        raise InputError("wrench", "give --wrench or --force-disc, not both")
    if box is not None:
        return parse_box(box)
    if rho is not None:
        return parse_disc(rho)
    return None


@dataclass(frozen=True)
class WrenchWorkspace:
    """The wrench-feasible part of a static workspace, on its torus grid and in the plane.

    Attributes
    ----------
    label : str
        The wrench set, e.g. ``fx=-1:1,fy=-1:1,mz=0:0`` or ``|f|<=0.5``.
    joint : ndarray of bool, shape (n, n)
        Wrench-feasible poses of the summary's grid.
    narrow : ndarray of bool, shape (m, m)
        Wrench-feasible poses of the static narrow region, on the grid that resolves the
        narrow bands (``m``: the summary's ``region_grid``, which may be finer than ``n``).
    plane : ndarray of bool, shape (n, n)
        Wrench-feasible points P (some branch), ``[i_x, j_y]``.
    cell_area : float
        Area of a plane cell [m^2].
    lp_poses : int
        Torus poses decided by Clarabel.
    """

    label: str
    joint: npt.NDArray[np.bool_]
    narrow: npt.NDArray[np.bool_]
    plane: npt.NDArray[np.bool_]
    cell_area: float
    lp_poses: int

    def to_dict(self) -> dict[str, Any]:
        """The keys ``tdesign workspace --wrench`` adds to its JSON."""
        total = self.joint.size
        return {
            "wrench_set": self.label,
            "wrench_feasible_fraction": float(self.joint.sum() / total),
            "wrench_narrow_fraction": float(self.narrow.sum() / self.narrow.size),
            "wrench_cartesian_area_m2": float(self.plane.sum() * self.cell_area),
            "wrench_lp_poses": self.lp_poses,
        }


def wrench_workspace(design: Design, summary: WorkspaceSummary, wrench_set: WrenchSet, method: str) -> WrenchWorkspace:
    """Wrench-feasible poses of ``summary``'s torus grid and of the plane box of the same size.

    The narrow part is the wrench-feasible part of the static narrow region, counted on the
    grid that resolves the narrow bands (:func:`tdesign.workspace.resolving_regions`, the
    summary's ``region_grid``) like every other region figure, whatever the user's grid.
    """
    n = summary.grid.n
    joint = wrench_grid(design, n, wrench_set, method)
    x, y, plane = wrench_cartesian(design, n, wrench_set, method)
    reg = resolving_regions(design, summary)
    fine = joint if reg.n == n else wrench_grid(design, reg.n, wrench_set, method)
    narrow = fine.values & reg.narrow
    cell = float((x[1] - x[0]) * (y[1] - y[0]))
    lp_poses = joint.lp_poses + (0 if fine is joint else fine.lp_poses)
    return WrenchWorkspace(wrench_set.label(), joint.values, narrow, plane, cell, lp_poses)


def capacity_record(
    design: Design, summary: WorkspaceSummary, method: str, wrench_set: WrenchSet | None
) -> dict[str, float]:
    """The ``capacity`` metric group (keys :data:`tdesign.metrics.CAPACITY_KEYS`).

    The wrench-feasible fraction of ``summary``'s torus grid for ``wrench_set`` (the zero
    set, i.e. the static fraction, when ``None``) and the median and maximum capacity
    margin [N] over the narrow region (0 when it is empty), on the grid that resolves it
    (:func:`tdesign.workspace.resolving_regions`, as the modulation's region check).
    """
    reg = resolving_regions(design, summary)
    margin = capacity_grid(design, reg.n, method).values
    median, top = median_max(margin, reg.narrow)
    if wrench_set is None or wrench_set.is_zero:
        fraction = float(summary.grid.feasible.mean())
    else:
        fraction = float(wrench_grid(design, summary.grid.n, wrench_set, method).values.mean())
    return {"wrench_feasible_fraction": fraction, "capacity_narrow_median": median, "capacity_narrow_max": top}
