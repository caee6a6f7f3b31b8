"""Wrench sets at P: a box of force and moment ranges and a disc of forces.

An external wrench ``w = (f_x [N], f_y [N], m_z [N m])`` acts at P besides the weight;
the platform balances it when ``W t + w_p + w = 0`` with ``t_min <= t <= t_max``. A pose
is *wrench-feasible* for a set when it balances every wrench of the set.

Both sets are frozen, validated dataclasses; :func:`parse_box` reads the command-line
form ``fx=-1:1,fy=-1:1,mz=-0.01:0.01`` (components left out are zero).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from tdesign.errors import InputError
from tdesign.geometry import FloatArray

__all__ = ["COMPONENTS", "ForceDisc", "WrenchBox", "WrenchSet", "parse_box", "parse_disc"]

#: Components of a wrench at P, in the row order of ``W``.
COMPONENTS: tuple[str, str, str] = ("fx", "fy", "mz")


def _check_range(name: str, low: float, high: float) -> None:
    if not (math.isfinite(low) and math.isfinite(high)):
        raise InputError(name, f"range must be finite, got {low!r}:{high!r}")
    if low > high:
        raise InputError(name, f"empty range {low!r}:{high!r} (low exceeds high)")


@dataclass(frozen=True)
class WrenchBox:
    """The box ``fx in [a, b], fy in [c, d], mz in [e, f]`` of external wrenches at P.

    Attributes
    ----------
    fx, fy : tuple of float
        Force ranges ``(low, high)`` [N].
    mz : tuple of float
        Moment range ``(low, high)`` [N m].
    """

    fx: tuple[float, float] = (0.0, 0.0)
    fy: tuple[float, float] = (0.0, 0.0)
    mz: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        for name in COMPONENTS:
            low, high = getattr(self, name)
            _check_range(name, float(low), float(high))

    @property
    def low(self) -> FloatArray:
        """Lower corner ``(fx, fy, mz)`` [N, N, N m]."""
        return np.array([self.fx[0], self.fy[0], self.mz[0]], dtype=float)

    @property
    def high(self) -> FloatArray:
        """Upper corner ``(fx, fy, mz)`` [N, N, N m]."""
        return np.array([self.fx[1], self.fy[1], self.mz[1]], dtype=float)

    @property
    def centre(self) -> FloatArray:
        """Centre of the box [N, N, N m]."""
        return (self.low + self.high) / 2.0

    @property
    def half_width(self) -> FloatArray:
        """Half the edge lengths [N, N, N m]."""
        return (self.high - self.low) / 2.0

    @property
    def is_zero(self) -> bool:
        """True when the only wrench of the set is zero."""
        return bool(np.all(self.low == 0.0) and np.all(self.high == 0.0))

    def vertices(self) -> FloatArray:
        """The distinct corners of the box, shape ``(k, 3)`` with ``k`` in 1, 2, 4, 8."""
        ranges = [sorted({lo, hi}) for lo, hi in (self.fx, self.fy, self.mz)]
        return np.array(list(itertools.product(*ranges)), dtype=float)

    def label(self) -> str:
        """The command-line form, e.g. ``fx=-1:1,fy=-1:1,mz=0:0``."""
        return ",".join(f"{n}={lo:g}:{hi:g}" for n, (lo, hi) in zip(COMPONENTS, (self.fx, self.fy, self.mz),
                                                                     strict=True))


@dataclass(frozen=True)
class ForceDisc:
    """Every force of magnitude at most ``rho`` [N] at P, in any direction, no moment."""

    rho: float

    def __post_init__(self) -> None:
        if not math.isfinite(self.rho) or self.rho < 0.0:
            raise InputError("force-disc", f"radius must be a finite number >= 0, got {self.rho!r}")

    @property
    def is_zero(self) -> bool:
        """True when the only wrench of the set is zero."""
        return self.rho == 0.0

    def label(self) -> str:
        """Short description, e.g. ``|f|<=0.5``."""
        return f"|f|<={self.rho:g}"


WrenchSet = WrenchBox | ForceDisc


def parse_box(text: str) -> WrenchBox:
    """Parse ``fx=A:B,fy=C:D[,mz=E:F]`` into a :class:`WrenchBox`; left-out components are 0.

    Raises
    ------
    InputError
        Unknown or repeated component, a malformed or empty range (``fx=1:-1``); the
        message names the component.
    """
    ranges: dict[str, tuple[float, float]] = {}
    for item in text.split(","):
        name, sep, raw = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise InputError("wrench", f"expected COMPONENT=LOW:HIGH, got {item.strip()!r}")
        if name not in COMPONENTS:
            raise InputError(name, f"unknown wrench component (known: {', '.join(COMPONENTS)})")
        if name in ranges:
            raise InputError(name, "component given twice")
        parts = raw.split(":")
        try:
            if len(parts) != 2:
                raise ValueError
            low, high = float(parts[0]), float(parts[1])
        except ValueError:
            raise InputError(name, f"expected LOW:HIGH numbers, got {raw.strip()!r}") from None
        _check_range(name, low, high)
        ranges[name] = (low, high)
    return WrenchBox(**ranges)


def parse_disc(value: float | str) -> ForceDisc:
    """A :class:`ForceDisc` of radius ``value`` [N]; a bad radius is an :class:`InputError`."""
    try:
        rho = float(value)
    except (TypeError, ValueError):
        raise InputError("force-disc", f"radius must be a number, got {value!r}") from None
    return ForceDisc(rho)
