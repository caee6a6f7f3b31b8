"""A certified static workspace: interval enclosures, branch and prune, proven area bounds.

:func:`certified_workspace` runs the whole chain for a design (or a box of designs given by
tolerances): :mod:`~tdesign.certified.trig` encloses cosine and sine (angles in units of pi),
:mod:`~tdesign.certified.enclosure` encloses ``det W`` and the sign conditions on boxes of
poses, :mod:`~tdesign.certified.branch` proves boxes inside or outside (with
:mod:`~tdesign.certified.polygon`'s proven areas on the last level),
:mod:`~tdesign.certified.indeterminate` proves the indeterminate poses and their count, and
:mod:`~tdesign.certified.topology` bounds the narrow region from the boxes' connectivity.
For a box of designs the inner bound holds for every build (the robust workspace), its own
outer bound excludes what some build cannot hold, and the union's outer bound what no build
can.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from tdesign.certified.branch import INSIDE, UNDECIDED, CertifiedWorkspace, certify
from tdesign.certified.indeterminate import CertifiedIndeterminate, certify_indeterminate, enclosing_boxes
from tdesign.certified.robust import param_box
from tdesign.certified.topology import NarrowBounds, narrow_bounds
from tdesign.design import Design
from tdesign.display import Plotted
from tdesign.errors import InputError

__all__ = ["CertificationError", "CertifiedSummary", "certified_workspace", "check_precision",
           "grid_discretisation_error"]

#: ``Q* = (0, -pi/2)`` as a degenerate box in units of pi (exact).
Q_STAR_PI = (0.0, 0.0, -0.5, -0.5)


class CertificationError(InputError):
    """A proof the result needs did not go through (the result would not be proven)."""

    def __init__(self, message: str) -> None:
        super().__init__("certified", message)

#: Most halvings below the 64 x 64 root boxes, for one design and for a range of designs
#: (where the gap the design range leaves cannot close, deeper levels only cost time).
MAX_LEVEL = 12
MAX_LEVEL_ROBUST = 8


@dataclass(frozen=True, repr=False)
class CertifiedSummary(Plotted):
    """A certification and the narrow region's bounds from it."""

    workspace: CertifiedWorkspace
    narrow: NarrowBounds
    indeterminate: CertifiedIndeterminate
    narrow_robust: NarrowBounds | None
    tolerances: Mapping[str, float]
    precision: float
    seconds: float

    def to_dict(self) -> dict[str, Any]:
        """The JSON keys of ``tdesign workspace --certified`` (areas [rad^2], time [s])."""
        w, b = self.workspace, self.workspace.boxes
        robust: dict[str, Any] = {}
        if self.tolerances and self.narrow_robust is not None:
            robust = {
                "robust_inner_rad2": w.inner_rad2,
                "robust_outer_rad2": w.robust_outer_rad2,
                "robust_relative_gap": (w.robust_outer_rad2 - w.inner_rad2) / w.inner_rad2
                if w.inner_rad2 > 0 else math.inf,
                "union_outer_rad2": w.outer_rad2,
                "narrow_robust_inner_rad2": self.narrow_robust.inner_rad2,
                "narrow_robust_outer_rad2": self.narrow_robust.outer_rad2,
                "narrow_union_outer_rad2": self.narrow.outer_rad2,
            }
        return {
            "certified_inner_rad2": w.inner_rad2,
            "certified_outer_rad2": w.outer_rad2,
            "certified_relative_gap": w.relative_gap,
            "narrow_certified_inner_rad2": self.narrow.inner_rad2,
            "narrow_certified_outer_rad2": self.narrow.outer_rad2,
            "indeterminate": {
                "count": self.indeterminate.count,
                "count_proven": self.indeterminate.proven,
                "max_box_width_rad": float(self.indeterminate.widths_rad.max(initial=0.0)),
            },
            "boxes": {
                "total": int(b.x0.size),
                "inside": int((b.status == INSIDE).sum()),
                "undecided": int((b.status == UNDECIDED).sum()),
                "levels": w.levels,
            },
            **robust,
            "precision": self.precision,
            "tolerances": dict(self.tolerances),
            "seconds": self.seconds,
        }


def check_precision(precision: float) -> float:
    """The target relative gap, refused unless ``0 < precision < 1``."""
    if not (0.0 < precision < 1.0):
        raise InputError("precision", f"must be a number in (0, 1), got {precision!r}")
    return float(precision)


def certified_workspace(
    design: Design, precision: float = 1e-3, tolerances: Mapping[str, float] | None = None
) -> CertifiedSummary:
    """Certify the static workspace of a design, or of every design within tolerances.

    Parameters
    ----------
    design : Design
    precision : float
        Target ``(outer - inner) / inner`` of the joint area.
    tolerances : mapping of str to float, optional
        Half-widths of design fields [m, kg, N]; the result is then the robust workspace.

    Returns
    -------
    CertifiedSummary
        The narrow region's bounds cut at the certified indeterminate poses (boxes that hold
        every point of ``Z``, of every design of the range in robust mode; see
        :mod:`~tdesign.certified.indeterminate`) with the fine-grid cut radius
        :data:`tdesign.regions.MIN_CUT_RADIUS`.

    Raises
    ------
    CertificationError
        When ``Z`` cannot be proven complete (the narrow bounds would not be proven).
    """
    from tdesign.regions import MIN_CUT_RADIUS, NARROW_RADIUS, indeterminate_poses

    start = time.perf_counter()
    tol = dict(tolerances or {})
    box = param_box(design, tol)
    work = certify(box, check_precision(precision), max_level=MAX_LEVEL_ROBUST if box.varying else MAX_LEVEL)
    candidates = [(z.theta, z.phi) for z in indeterminate_poses(design)]
    zeros = certify_indeterminate(box.nominal_box() if box.varying else box, candidates)
    if not zeros.proven:
        raise CertificationError(
            f"{design.name}: the indeterminate poses could not be proven complete "
            f"({zeros.unresolved} boxes of the torus undecided); the narrow region has no proven bounds")
    cuts = [tuple(b) for b in zeros.tight]
    if box.varying:
        # Z of every build: boxes that hold all of it (proven free elsewhere); the outer
        # bound leaves out only boxes inside the disc about a proven point (the nominal's)
        try:
            cover = enclosing_boxes(certify_indeterminate(box, candidates), candidates)
        except ValueError as exc:
            raise CertificationError(f"{design.name}: {exc}") from None
        narrow = narrow_bounds(work.boxes, cover, Q_STAR_PI, MIN_CUT_RADIUS, NARROW_RADIUS, held=cuts)
        narrow_robust: NarrowBounds | None = narrow_bounds(
            work.boxes, cover, Q_STAR_PI, MIN_CUT_RADIUS, NARROW_RADIUS, work.boxes.robust_outer_part, held=cuts)
    else:
        narrow = narrow_bounds(work.boxes, cuts, Q_STAR_PI, MIN_CUT_RADIUS, NARROW_RADIUS)
        narrow_robust = None
    return CertifiedSummary(work, narrow, zeros, narrow_robust, tol, float(precision), time.perf_counter() - start)


def grid_discretisation_error(feasible: Any, cell_area: float) -> float:
    """Error bound of a grid's area estimate: boundary cells times the cell area [rad^2].

    A cell is on the boundary when one of its four neighbours (across both seams) differs
    from it; only such a cell can be partly feasible and partly not, so the true area lies
    within this of ``feasible.sum() * cell_area`` when the boundary is resolved by the grid.
    """
    import numpy as np

    f = np.asarray(feasible, dtype=bool)
    edge = np.zeros(f.shape, dtype=bool)
    for axis in (0, 1):
        for shift in (1, -1):
            edge |= f != np.roll(f, shift, axis=axis)
    return float(edge.sum() * cell_area)
