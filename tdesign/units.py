"""Physical units of design values: ``"10 mm"``, ``"50 g"``, ``"7.7 kN/m"`` to SI floats.

Every design field has a dimension (:data:`FIELD_DIMENSIONS`). A plain number is taken
as SI (m, kg, N, N/m, m/s^2); a string is a number with a unit, parsed by pint and
converted to SI, or refused with an :class:`~tdesign.errors.InputError` that names the
field when its dimension is wrong (``b0 = "5 kg"``). pint is imported only when a value
is a string, so plain numbers cost nothing.

:func:`implausible_sizes` names the fields whose SI values are unlikely for a
manipulator of this kind (a length above 2 m or below 0.1 mm, a mass above 100 kg)
with the unit they were probably written in; the command-line layer prints it.
"""

from __future__ import annotations

import functools
import math
from typing import Any

from tdesign.errors import InputError

__all__ = [
    "FIELD_DIMENSIONS",
    "FIELD_UNITS",
    "implausible_sizes",
    "si_entry",
    "to_si",
]

#: Dimension of each numeric design field, as pint spells it.
FIELD_DIMENSIONS: dict[str, str] = {
    "b0": "[length]",
    "b1": "[length]",
    "h0": "[length]",
    "h1": "[length]",
    "l0": "[length]",
    "mass": "[mass]",
    "t_min": "[force]",
    "t_max": "[force]",
    "k_central": "[force] / [length]",
    "k_lateral": "[force] / [length]",
    "g": "[acceleration]",
}

#: The SI unit each field is stored in (what a plain number means).
FIELD_UNITS: dict[str, str] = {
    "b0": "m", "b1": "m", "h0": "m", "h1": "m", "l0": "m", "mass": "kg",
    "t_min": "N", "t_max": "N", "k_central": "N/m", "k_lateral": "N/m", "g": "m/s^2",
}

#: Plausible SI ranges of the sizes: lengths [m], mass [kg].
LENGTH_PLAUSIBLE = (1e-4, 2.0)
MASS_MAX = 100.0


@functools.cache
def _registry() -> Any:
    import pint

    return pint.UnitRegistry()


def to_si(field: str, value: Any, dimension: str | None = None, key: str | None = None) -> Any:
    """``value`` in the SI unit of ``field`` [SI]; values that are not strings are returned as given.

    A converted value is rounded to 15 significant digits (below double precision's
    round-off of the conversion), so ``"80 mm"`` is exactly ``0.08``.

    Parameters
    ----------
    field : str
        Name used in error messages, and the key of :data:`FIELD_DIMENSIONS` when
        ``dimension`` is not given.
    value : str or number
        ``"10 mm"``, ``"50 g"``, ``"7.7 kN/m"``, ``"0.08"`` (SI), or a number (returned as is).
    dimension : str, optional
        pint dimension, e.g. ``"[length]"``; default that of ``field``.
    key : str, optional
        What the error names (``params.l0.min``, ``--tol l0``); default ``field``.

    Raises
    ------
    InputError
        Not a number with a unit, a unit pint does not know, or the wrong dimension.
    """
    if not isinstance(value, str):
        return value
    field, name = key or field, field
    text = value.strip()
    try:
        return float(text)  # a bare number in a string: SI, no need for pint
    except ValueError:
        pass
    dim = dimension if dimension is not None else FIELD_DIMENSIONS.get(name)
    if dim is None:
        raise InputError(field, f"expected a number, got {text!r}")
    import pint

    ureg = _registry()
    try:
        quantity = ureg.Quantity(text)
    except (pint.errors.PintError, ValueError, TypeError, AttributeError, SyntaxError, ZeroDivisionError):
        raise InputError(field, f"expected a number with a unit such as '10 mm', got {text!r}") from None
    if not isinstance(quantity, ureg.Quantity) or isinstance(quantity.magnitude, complex):
        raise InputError(field, f"expected a number with a unit such as '10 mm', got {text!r}")
    if quantity.dimensionless and quantity.unitless:
        out = float(quantity.magnitude)
    elif not quantity.check(dim):
        unit = FIELD_UNITS.get(name, dim)
        raise InputError(field, f"expected a {_dimension_name(dim)} (e.g. {unit}), got {text!r}")
    else:
        # to 15 significant digits: "80 mm" is 0.08 exactly, not 0.08 plus the round-off of
        # the conversion factor, so a design in mm is the same design as in m
        out = float(f"{float(quantity.to_base_units().magnitude):.15g}")
    if not math.isfinite(out):
        raise InputError(field, f"must be finite, got {text!r}")
    return out


def si_entry(field: str, value: Any, key: str) -> Any:
    """A specification's entry for a design field with its strings in SI (:func:`to_si`).

    A string is converted; a list element-wise; a table's ``min``, ``max``, ``halfwidth``
    and ``sigma`` (``num`` is a count); anything else is returned as given, for the
    caller's own checks. Errors name ``key`` (``params.l0[1]``, ``tolerance.l0.sigma``).
    """
    if isinstance(value, str):
        return to_si(field, value, key=key)
    if isinstance(value, list):
        return [si_entry(field, v, f"{key}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, dict):
        return {k: si_entry(field, v, f"{key}.{k}") if k in ("min", "max", "halfwidth", "sigma") else v
                for k, v in value.items()}
    return value


def _dimension_name(dim: str) -> str:
    names = {
        "[length]": "length", "[mass]": "mass", "[force]": "force",
        "[force] / [length]": "stiffness", "[acceleration]": "acceleration",
    }
    return names.get(dim, dim)


def implausible_sizes(values: dict[str, Any]) -> list[str]:
    """Messages for the sizes of a design that are implausible in SI, one a field.

    A length above 2 m was probably written in mm (or cm), one below 0.1 mm in a larger
    unit than m is unlikely, so the smallest is flagged as too small; a mass above 100 kg
    was probably written in g.

    Parameters
    ----------
    values : mapping
        Design fields in SI (:meth:`tdesign.design.Design.to_dict`).

    Returns
    -------
    list of str
        ``"b0 = 80 m is implausible: a length above 2 m (was it in mm? write '80 mm')"`` and
        the like; empty when every size is plausible.
    """
    out = []
    low, high = LENGTH_PLAUSIBLE
    for field in ("b0", "b1", "h0", "h1", "l0"):
        value = values.get(field)
        if not isinstance(value, int | float):
            continue
        if value > high:
            out.append(f"{field} = {value:g} m is implausible, a length above {high:g} m "
                       f"(in mm? write '{value:g} mm')")
        elif 0.0 < value < low:
            out.append(f"{field} = {value:g} m is implausible, a length below 0.1 mm "
                       f"(converted twice? a plain number is in m, a unit can be given: '{value * 1e3:g} mm')")
    mass = values.get("mass")
    if isinstance(mass, int | float) and mass > MASS_MAX:
        out.append(f"mass = {mass:g} kg is implausible, above {MASS_MAX:g} kg (in g? write '{mass:g} g')")
    return out
