"""Vectorised interval arithmetic with outward rounding, and a first-order interval AD.

An :class:`Interval` holds two float64 arrays ``lo <= hi`` of one shape (a batch of
intervals); a :class:`Dual` holds an interval value and the interval enclosures of its
partial derivatives along ``k`` directions (forward-mode automatic differentiation in
interval arithmetic). Only the operations the statics needs exist: ``+``, ``-``, ``*``,
:func:`square`, :func:`sqrt`, and the enclosures of cosine and sine on an interval.

Rounding
--------
Every endpoint is computed in round-to-nearest and then moved at least one ulp outward:
``hi + (|hi| 2^-52 + 2^-1074)`` (``lo`` likewise downwards). For a normal float ``|x| 2^-52``
is at least ``ulp(x)`` and is computed exactly (a power-of-two scaling); below the normal
range ``2^-1074`` is the spacing itself; rounding to nearest is monotone, so the result is at
least the next float (as ``np.nextafter`` would give, at a quarter of its cost). IEEE 754 rounds
``+``, ``-``, ``*`` and ``sqrt`` correctly, so the exact result of an operation on the
float endpoints lies within half an ulp of the computed one: one ulp outward contains it,
and by induction every computed interval contains the exact real value of its expression
for every real input in the input intervals. No endpoint is ever infinite: where a derivative is
unbounded (:func:`norm` at zero length) a finite Lipschitz bound replaces it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Union

import numpy as np
import numpy.typing as npt

__all__ = ["Dual", "Interval", "norm", "sqrt", "square"]

FloatArray = npt.NDArray[np.float64]
Number = Union["Interval", float]

_EPS = 2.0**-52
_TINY = 5e-324


def _down(x: FloatArray) -> FloatArray:
    """At most ``x`` minus one ulp (``|x| 2^-52`` is at least an ulp of a normal ``x``)."""
    return np.asarray(x - (np.abs(x) * _EPS + _TINY))


def _up(x: FloatArray) -> FloatArray:
    """At least ``x`` plus one ulp."""
    return np.asarray(x + (np.abs(x) * _EPS + _TINY))


def _min(*xs: FloatArray) -> FloatArray:
    out = xs[0]
    for x in xs[1:]:
        out = np.minimum(out, x)
    return out


def _max(*xs: FloatArray) -> FloatArray:
    out = xs[0]
    for x in xs[1:]:
        out = np.maximum(out, x)
    return out


class Interval:
    """A batch of closed intervals ``[lo, hi]`` (float64 arrays of one shape).

    ``point`` marks a degenerate interval of a float constant (``lo`` is ``hi``),
    multiplied by the cheaper scalar rule.
    """

    __slots__ = ("hi", "lo", "point")

    def __init__(self, lo: npt.ArrayLike, hi: npt.ArrayLike | None = None) -> None:
        self.lo: FloatArray = np.asarray(lo, dtype=float)
        self.hi: FloatArray = self.lo if hi is None else np.asarray(hi, dtype=float)
        self.point = hi is None

    @staticmethod
    def exact(value: float) -> Interval:
        """The degenerate interval of a float (exactly representable) constant."""
        return Interval(float(value))

    def __repr__(self) -> str:
        return f"Interval({self.lo!r}, {self.hi!r})"

    @property
    def mid(self) -> FloatArray:
        """Midpoint (rounded; not an enclosure)."""
        return np.asarray(0.5 * self.lo + 0.5 * self.hi)

    def intersect(self, other: Interval) -> Interval:
        """Intersection of two enclosures of one quantity (both contain it, so it does)."""
        return Interval(np.maximum(self.lo, other.lo), np.minimum(self.hi, other.hi))

    def __neg__(self) -> Interval:
        return Interval(-self.hi, -self.lo)

    def __add__(self, other: object) -> Interval:
        if isinstance(other, Dual):
            return NotImplemented
        o = _as_interval(other)
        return Interval(_down(self.lo + o.lo), _up(self.hi + o.hi))

    __radd__ = __add__

    def __sub__(self, other: object) -> Interval:
        if isinstance(other, Dual):
            return NotImplemented
        o = _as_interval(other)
        return Interval(_down(self.lo - o.hi), _up(self.hi - o.lo))

    def __rsub__(self, other: object) -> Interval:
        return _as_interval(other) - self

    def __mul__(self, other: object) -> Interval:
        if isinstance(other, Dual):
            return NotImplemented
        o = _as_interval(other)
        if o.point and o.lo.ndim == 0:
            return self._scale(float(o.lo))
        if self.point and self.lo.ndim == 0:
            return o._scale(float(self.lo))
        a, b, c, d = self.lo * o.lo, self.lo * o.hi, self.hi * o.lo, self.hi * o.hi
        return Interval(_down(_min(a, b, c, d)), _up(_max(a, b, c, d)))

    __rmul__ = __mul__

    def _scale(self, c: float) -> Interval:
        if c == 0.0:
            zero = np.zeros(np.broadcast(self.lo, self.hi).shape)
            return Interval(zero, zero.copy())
        lo, hi = (self.lo * c, self.hi * c) if c > 0 else (self.hi * c, self.lo * c)
        return Interval(_down(lo), _up(hi))


def _as_interval(x: object) -> Interval:
    if isinstance(x, Interval):
        return x
    if isinstance(x, int | float):
        return Interval.exact(float(x))
    raise TypeError(f"cannot combine an interval with {type(x).__name__}")


def square(x: Interval) -> Interval:
    """``x**2``, tight when ``x`` contains 0 (unlike ``x * x``)."""
    a, b = x.lo * x.lo, x.hi * x.hi
    lo = np.where((x.lo <= 0.0) & (x.hi >= 0.0), 0.0, _down(np.minimum(a, b)))
    return Interval(np.maximum(lo, 0.0), _up(np.maximum(a, b)))


def sqrt(x: Interval) -> Interval:
    """Square root of the non-negative part of ``x``."""
    return Interval(_down(np.sqrt(np.maximum(x.lo, 0.0))), _up(np.sqrt(np.maximum(x.hi, 0.0))))


def _reciprocal_positive(x: Interval) -> tuple[Interval, npt.NDArray[np.bool_]]:
    """``1 / x`` where ``x.lo > 0`` (IEEE division is correctly rounded), and that mask;
    ``[1, 1]`` elsewhere (the caller replaces those)."""
    positive = x.lo > 0.0
    lo = _down(1.0 / np.where(positive, x.hi, 1.0))
    hi = _up(1.0 / np.where(positive, x.lo, 1.0))
    return Interval(lo, hi), positive


class Dual:
    """An interval value with interval partial derivatives along ``k`` directions.

    ``grad[j]`` is ``None`` where the derivative is identically zero (constants). The
    value and the derivatives enclose the function and its gradient over the whole box
    the inputs were seeded on; products follow the product rule in interval arithmetic.
    """

    __slots__ = ("grad", "val")

    def __init__(self, val: Interval, grad: Sequence[Interval | None]) -> None:
        self.val = val
        self.grad = list(grad)

    def __neg__(self) -> Dual:
        return Dual(-self.val, [None if g is None else -g for g in self.grad])

    def __add__(self, other: object) -> Dual:
        if isinstance(other, Dual):
            return Dual(self.val + other.val, [_gadd(a, b) for a, b in zip(self.grad, other.grad, strict=True)])
        return Dual(self.val + _as_interval(other), self.grad)

    __radd__ = __add__

    def __sub__(self, other: object) -> Dual:
        if isinstance(other, Dual):
            return self + (-other)
        return Dual(self.val - _as_interval(other), self.grad)

    def __rsub__(self, other: object) -> Dual:
        return (-self) + other

    def __mul__(self, other: object) -> Dual:
        if isinstance(other, Dual):
            grad = [
                _gadd(None if db is None else self.val * db, None if da is None else other.val * da)
                for da, db in zip(self.grad, other.grad, strict=True)
            ]
            return Dual(self.val * other.val, grad)
        o = _as_interval(other)
        return Dual(self.val * o, [None if g is None else g * o for g in self.grad])

    __rmul__ = __mul__


def _gadd(a: Interval | None, b: Interval | None) -> Interval | None:
    if a is None:
        return b
    if b is None:
        return a
    return a + b


def norm(x: Interval | Dual, y: Interval | Dual) -> Interval | Dual:
    """Euclidean length ``sqrt(x^2 + y^2)`` of a vector, on intervals or duals.

    The derivative ``(x x' + y y') / L`` is unbounded where the box reaches ``L = 0``; the
    length is 1-Lipschitz in ``(x, y)``, so (Lebourg's mean-value theorem, with the Clarke
    gradient at ``L = 0``) each derivative also lies in ``[-M, M]`` with ``M`` an upper
    bound of ``sqrt(x'^2 + y'^2)``: the enclosure is the intersection of both.
    """
    if isinstance(x, Interval) and isinstance(y, Interval):
        return sqrt(square(x) + square(y))
    if not (isinstance(x, Dual) and isinstance(y, Dual)):
        raise TypeError("norm takes two intervals or two duals")
    length = sqrt(square(x.val) + square(y.val))
    inv, positive = _reciprocal_positive(length)
    grad: list[Interval | None] = []
    for gx, gy in zip(x.grad, y.grad, strict=True):
        if gx is None and gy is None:
            grad.append(None)
            continue
        zero = Interval.exact(0.0)
        gx_, gy_ = gx if gx is not None else zero, gy if gy is not None else zero
        chain = (x.val * gx_ + y.val * gy_) * inv
        bound = sqrt(square(gx_) + square(gy_)).hi
        grad.append(Interval(np.where(positive, np.maximum(chain.lo, -bound), -bound),
                             np.where(positive, np.minimum(chain.hi, bound), bound)))

    return Dual(length, grad)
