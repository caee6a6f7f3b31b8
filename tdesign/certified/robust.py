"""Design fields as intervals: the workspace a build within tolerance is guaranteed to have.

``NAME=HW`` gives field ``NAME`` the range ``[value - HW, value + HW]`` (its ends rounded
outwards, so it holds every real value within the tolerance of the float ``value``). With such a
:class:`~tdesign.certified.enclosure.ParamBox` the branch and prune encloses every
function over the poses *and* the designs of a box, so its inner boxes are feasible for
every design in the tolerance box (the robust workspace) and its outer area bounds the
poses feasible for some design.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from fractions import Fraction

from tdesign.certified.enclosure import STATIC_FIELDS, ParamBox
from tdesign.design import Design, DesignError, parse_overrides

__all__ = ["LENGTH_FIELDS", "param_box", "parse_tolerances"]

#: The geometric fields (``--tol`` on "every length").
LENGTH_FIELDS: tuple[str, ...] = ("b0", "b1", "h0", "h1", "l0")


def parse_tolerances(items: Iterable[str]) -> dict[str, float]:
    """Parse ``NAME=HW`` items (half-widths) into a mapping; refuses bad names and values.

    Raises
    ------
    DesignError
        Not ``NAME=HW``, unknown field, a field the static workspace does not depend on,
        a repeated field, or a half-width that is not a finite number >= 0.
    """
    out: dict[str, float] = {}
    for item in items:
        ((key, raw),) = parse_overrides([item]).items()
        if key not in STATIC_FIELDS:
            raise DesignError(key, f"does not affect the static workspace (use one of {', '.join(STATIC_FIELDS)})")
        if key in out:
            raise DesignError(key, "tolerance given twice")
        value = float(raw)
        if not (math.isfinite(value) and value >= 0.0):
            raise DesignError(key, f"half-width must be a finite number >= 0, got {value!r}")
        out[key] = value
    return out


def param_box(design: Design, tolerances: Mapping[str, float]) -> ParamBox:
    """The box of designs ``value +- half-width``; both ends must be valid designs.

    Raises
    ------
    DesignError
        When an end of the range is not a valid design (a length reaching 0, t_min > t_max).
    """
    base = ParamBox.from_design(design)
    lo = dict(base.lo)
    hi = dict(base.hi)
    build_lo, build_hi = dict(base.lo), dict(base.hi)
    for field, half in tolerances.items():
        # one float step outwards: the range holds every real value within the tolerance;
        # the build ends are the floats just inside it (real builds, for the robust outer bound)
        value = float(getattr(design, field))
        lo[field] = math.nextafter(value - half, -math.inf) if half > 0 else value
        hi[field] = math.nextafter(value + half, math.inf) if half > 0 else value
        build_lo[field] = _inwards(Fraction(value) - Fraction(half), up=True)
        build_hi[field] = _inwards(Fraction(value) + Fraction(half), up=False)
    changes_lo = {f: lo[f] for f in tolerances}
    changes_hi = {f: hi[f] for f in tolerances}
    try:
        design.replace(**changes_lo)
        design.replace(**changes_hi)
    except DesignError as exc:
        raise DesignError(exc.field, f"the tolerance range leaves the valid designs ({exc})") from None
    if hi["t_min"] > lo["t_max"]:
        raise DesignError("t_min", "the tolerance ranges of t_min and t_max overlap")
    return ParamBox(lo, hi, design.g, build_lo, build_hi, dict(base.lo))


def _inwards(x: Fraction, up: bool) -> float:
    """The float nearest ``x`` on the side towards the inside (above it when ``up``)."""
    f = float(x)
    if up and Fraction(f) < x:
        f = math.nextafter(f, math.inf)
    if not up and Fraction(f) > x:
        f = math.nextafter(f, -math.inf)
    return f
