"""Designs of the planar 2-DOF tensegrity manipulator: a frozen, validated dataclass.

A :class:`Design` holds the geometry, the mass, the tension bounds and the cable
stiffnesses of the model (see the docs). It validates itself on construction and raises
:class:`DesignError`, which names the offending field. Reading TOML files lives
here too because a design file is just a flat table of these fields; nothing in
this module prints.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tdesign.errors import InputError

__all__ = [
    "BUILTIN_DESIGNS",
    "DESIGN_FIELDS",
    "Design",
    "DesignError",
    "design_from_mapping",
    "load_design",
    "parse_overrides",
    "read_toml",
]


class DesignError(InputError):
    """An invalid design, design file or override; ``field`` names the culprit."""


_LENGTHS = ("b0", "b1", "h0", "h1", "l0")
#: Lengths [m] from a nanometre to a thousand kilometres; every other field at most 1e12.
_LENGTH_RANGE = (1e-9, 1e6)
_MAX_MAGNITUDE = 1e12


@dataclass(frozen=True)
class Design:
    """A planar 2-DOF tensegrity manipulator (the model (docs), "Built-in designs").

    Parameters
    ----------
    name : str
        Label used in reports and file metadata.
    b0, b1 : float
        Base length of the fixed (0) and moving (1) triangle [m].
    h0, h1 : float
        Altitude of the fixed and moving triangle [m].
    l0 : float
        Length of the central cable (free length when elastic) [m].
    mass : float
        Platform mass lumped at the output point P [kg].
    t_min, t_max : float
        Tension bounds shared by the three cables [N].
    k_central, k_lateral : float
        Axial stiffness of the central and of each lateral cable [N/m].
    g : float
        Gravitational acceleration, along -y [m/s^2].
    """

    name: str = "custom"
    b0: float = 0.078
    b1: float = 0.070
    h0: float = 0.040
    h1: float = 0.030
    l0: float = 0.025
    mass: float = 0.05
    t_min: float = 0.0
    t_max: float = 100.0
    k_central: float = 1.26e6
    k_lateral: float = 7735.0
    g: float = 9.81

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise DesignError("name", "must be a non-empty string")
        for field in DESIGN_FIELDS:
            if field == "name":
                continue
            value = getattr(self, field)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise DesignError(field, f"must be a number, got {value!r}")
            if not math.isfinite(value):
                raise DesignError(field, f"must be finite, got {value!r}")
            object.__setattr__(self, field, float(value))
        for field in ("b0", "b1", "h0", "h1", "l0", "k_central", "k_lateral"):
            if getattr(self, field) <= 0.0:
                raise DesignError(field, f"must be positive, got {getattr(self, field)!r}")
        # bounded magnitudes: products of a few fields must stay far from float overflow
        for field in DESIGN_FIELDS[1:]:
            low, high = _LENGTH_RANGE if field in _LENGTHS else (0.0, _MAX_MAGNITUDE)
            value = abs(getattr(self, field))
            if value > high or 0.0 < value < low:
                raise DesignError(
                    field, f"must be between {low:g} and {high:g} in SI units, got {getattr(self, field)!r}"
                )
        for field in ("mass", "g", "t_min"):
            if getattr(self, field) < 0.0:
                raise DesignError(field, f"must be non-negative, got {getattr(self, field)!r}")
        if self.t_min > self.t_max:
            raise DesignError("t_max", f"t_min = {self.t_min} exceeds t_max = {self.t_max}")

    @property
    def weight(self) -> float:
        """Weight of the platform, ``mass * g`` [N]."""
        return self.mass * self.g

    @property
    def congruent(self) -> bool:
        """True when both triangles have the same base and altitude."""
        return self.b0 == self.b1 and self.h0 == self.h1

    def replace(self, **changes: Any) -> Design:
        """Return a validated copy with some fields changed."""
        unknown = sorted(set(changes) - set(DESIGN_FIELDS))
        if unknown:
            raise DesignError(unknown[0], "unknown design field")
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, float | str]:
        """All fields, in declaration order."""
        return {f: getattr(self, f) for f in DESIGN_FIELDS}


DESIGN_FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(Design))

BUILTIN_DESIGNS: dict[str, Design] = {
    "fig1a": Design(
        name="fig1a", b0=0.078, b1=0.070, h0=0.040, h1=0.030, l0=0.025, mass=0.05,
        t_min=0.0, t_max=100.0, k_central=1.26e6, k_lateral=7735.0,
    ),
    "fig5": Design(
        name="fig5", b0=0.080, b1=0.080, h0=0.060, h1=0.060, l0=0.010, mass=0.05,
        t_min=0.0, t_max=200.0, k_central=1.26e6, k_lateral=7735.0,
    ),
}


def design_from_mapping(values: Mapping[str, Any], base: Design | None = None) -> Design:
    """Build a design from a flat mapping of field names to values.

    Missing fields are taken from ``base`` (default: the dataclass defaults);
    unknown keys are refused with :class:`DesignError`. A value may be a string with a
    unit (``"10 mm"``, ``"50 g"``, ``"7.7 kN/m"``), converted to SI by
    :func:`tdesign.units.to_si`; plain numbers are SI.
    """
    unknown = sorted(set(values) - set(DESIGN_FIELDS))
    if unknown:
        raise DesignError(unknown[0], f"unknown design field (known: {', '.join(DESIGN_FIELDS)})")
    start = base if base is not None else Design()
    return dataclasses.replace(start, **{k: _si(k, v) for k, v in values.items()})


def _si(field: str, value: Any) -> Any:
    """A field's value in SI: strings with a unit converted, everything else as given."""
    if field == "name" or not isinstance(value, str):
        return value
    from tdesign.units import to_si

    try:
        return to_si(field, value)
    except InputError as exc:
        raise DesignError(exc.field, str(exc).split(": ", 1)[1]) from None


def parse_overrides(items: Iterable[str]) -> dict[str, float | str]:
    """Parse ``KEY=VALUE`` strings into a mapping of design fields.

    ``name`` keeps its value as a string; every other field is a number in SI or a
    number with a unit (``l0=10mm``, ``mass=50 g``, ``k_lateral=7.7 kN/m``), see
    :mod:`tdesign.units`.
    """
    out: dict[str, float | str] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise DesignError(item or "--set", "expected KEY=VALUE")
        if key not in DESIGN_FIELDS:
            raise DesignError(key, "unknown design field")
        if key == "name":
            out[key] = raw.strip()
            continue
        if not raw.strip():
            raise DesignError(key, "expected a number, got ''")
        out[key] = float(_si(key, raw))
    return out


def read_toml(path: Path) -> dict[str, Any]:
    """The table of a TOML file (a design or a stack file); bad TOML is a one-line :class:`DesignError`."""
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise DesignError(str(path), f"bad TOML: {exc}") from None
    except RecursionError:
        raise DesignError(str(path), "bad TOML: nested too deeply") from None


def load_design(spec: str | Path, overrides: Iterable[str] = ()) -> Design:
    """Resolve a built-in name or a TOML design file, then apply ``KEY=VALUE`` overrides.

    Parameters
    ----------
    spec : str or Path
        A key of :data:`BUILTIN_DESIGNS` or the path of a flat TOML file whose keys
        are design field names. A file without ``name`` is named after its stem.
    overrides : iterable of str
        ``KEY=VALUE`` items applied last.

    Raises
    ------
    DesignError
        Unknown name, unreadable file, bad TOML, unknown key or invalid value.
    """
    text = str(spec)
    if text in BUILTIN_DESIGNS:
        design = BUILTIN_DESIGNS[text]
    else:
        path = Path(text)
        if not path.is_file():
            known = ", ".join(BUILTIN_DESIGNS)
            raise DesignError("design", f"{text!r} is neither a built-in ({known}) nor a file")
        values = read_toml(path)
        nested = [k for k, v in values.items() if isinstance(v, dict)]
        if nested:
            raise DesignError(nested[0], "design files are flat: tables are not allowed")
        values.setdefault("name", path.stem)
        design = design_from_mapping(values)
    changes = parse_overrides(overrides)
    return design.replace(**changes) if changes else design
