"""Exact Cartesian equations of the singularity and tension-boundary curves (sympy).

The angles are eliminated as in the model (docs, "Singularities"): every condition is written
in the output point ``P = (x, y)`` and in ``s = sin theta``, ``c = cos theta`` with

    l0 cos phi = x + h1 s,     l0 sin phi = y - h0 - h1 c        (Eq 1),

so that ``cos^2 phi + sin^2 phi = 1`` becomes, with ``s^2 + c^2 = 1``, the constraint

    Q = x^2 + (y - h0)^2 + h1^2 - l0^2 + 2 h1 (x s - (y - h0) c) = 0,

linear in ``(s, c)``. The half-angle substitution ``u = tan(theta / 2)`` turns ``Q`` and
the condition ``F(s, c) = 0`` into polynomials in ``u`` (the factors ``1 + u^2`` cleared
and any remaining factor ``1 + u^2`` of ``F`` removed, as it only contributes the
spurious circle ``x^2 + (y - h0)^2 = 0``); the resultant in ``u`` is a polynomial in
``x, y`` whose real zero set is the curve. It is computed with sympy's subresultant
PRS on integer :class:`sympy.Poly` objects in ``(u, x, y)`` (denominators cleared):
for the fig1a design about 0.1 s per curve, 2 s for a squared lateral ``t_max``
boundary, while the same resultant over the coefficient domain ``QQ[x, y]`` took 14 s.
All design values enter as exact rationals, ``sympy.Rational(str(value))``.

Conditions ``F``:

``parallel``
    The paper's Eq 2 (``det W`` times a positive factor, see the model in the docs), multiplied by ``l0``.
``t_<cable>_<bound>``
    ``N_i - bound det W``. With ``V`` the wrench matrix built from the *unnormalised*
    cable vectors ``v_i`` (length ``L_i``), ``D = det V`` and ``D_i`` the same with
    column ``i`` replaced by ``-w_p``, ``N_i - bound det W = (L_i D_i - bound D) /
    (L_0 L_1 L_2)``. The central cable has ``L_0 = l0`` on the constraint, so its
    condition ``l0 D_0 - bound D`` is polynomial. A lateral cable with ``bound = 0``
    gives ``D_i``; with ``bound != 0`` the square root ``L_i`` is isolated and squared,
    ``L_i^2 D_i^2 - bound^2 D^2``, which adds the mirror curve ``t_i = -bound``; the
    result then carries ``squared = True``.

Nothing here prints or touches files.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt
import sympy as sp

from tdesign.curves import BOUNDARY_KINDS, boundary_cable
from tdesign.design import Design
from tdesign.display import Shown

__all__ = [
    "CURVE_KINDS",
    "Factor",
    "ImplicitPolynomial",
    "condition_in_u",
    "distance_estimate",
    "implicit_polynomial",
    "rational",
]

#: Curves with an exact Cartesian equation here, in the CSV's ``kind`` vocabulary.
CURVE_KINDS: tuple[str, ...] = ("parallel", *BOUNDARY_KINDS)

X, Y = sp.symbols("x y", real=True)
_U, _S, _C = sp.symbols("u s c", real=True)
_DOM = sp.QQ[X, Y]


@dataclass(frozen=True)
class Factor:
    """One irreducible factor over the rationals of an implicit polynomial.

    Attributes
    ----------
    poly : sympy.Poly
        The factor in ``x, y`` [m], primitive with integer coefficients and positive
        leading coefficient.
    multiplicity : int
        Its power in the resultant.
    """

    poly: sp.Poly
    multiplicity: int

    @property
    def degree(self) -> int:
        """Total degree in ``x, y``."""
        return int(self.poly.total_degree())

    @property
    def expr(self) -> str:
        """The factor as a string that :func:`sympy.sympify` parses in ``x`` and ``y``."""
        return str(self.poly.as_expr())

    def to_dict(self) -> dict[str, Any]:
        """``degree``, ``multiplicity``, ``n_terms`` and ``expr``, JSON-ready."""
        return {
            "degree": self.degree,
            "multiplicity": self.multiplicity,
            "n_terms": len(self.poly.terms()),
            "expr": self.expr,
        }


@dataclass(frozen=True, repr=False)
class ImplicitPolynomial(Shown):
    """Result of :func:`implicit_polynomial`.

    Attributes
    ----------
    curve : str
        One of :data:`CURVE_KINDS`.
    design : Design
        The design it was computed for.
    factors : tuple of Factor
        Irreducible factors over QQ of the resultant, by increasing degree.
    degree_in_u : int
        Degree in ``u = tan(theta/2)`` of the condition before elimination.
    squared : bool
        True when a square root (a lateral cable length) was isolated and squared; the
        zero set then also contains the mirror curve ``t_i = -bound``.
    seconds : float
        Wall time of the elimination and the factorisation [s].
    notes : tuple of str
        Plain-language remarks (e.g. what the squaring added).
    """

    curve: str
    design: Design
    factors: tuple[Factor, ...]
    degree_in_u: int
    squared: bool
    seconds: float
    notes: tuple[str, ...] = field(default=())

    @property
    def degree(self) -> int:
        """Total degree of the square-free product of the factors."""
        return sum(f.degree for f in self.factors)

    @property
    def product(self) -> sp.Poly:
        """Square-free product of the factors, a polynomial in ``x, y``."""
        out = sp.Poly(1, X, Y, domain="ZZ")
        for f in self.factors:
            out = out * f.poly
        return out

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready summary (factors with degree, multiplicity and expression)."""
        return {
            "curve": self.curve,
            "degree": self.degree,
            "degree_in_u": self.degree_in_u,
            "squared": self.squared,
            "seconds": self.seconds,
            "notes": list(self.notes),
            "factors": [f.to_dict() for f in self.factors],
        }


def rational(value: float) -> sp.Rational:
    """The exact rational a design's decimal value stands for (``0.078 -> 39/500``)."""
    return sp.Rational(str(value))


def _params(design: Design) -> dict[str, sp.Rational]:
    return {k: rational(getattr(design, k)) for k in ("b0", "b1", "h0", "h1", "l0", "mass", "g", "t_min", "t_max")}


def _eq2(p: dict[str, sp.Rational]) -> sp.Expr:
    """``l0`` times Eq 2 with ``cos phi, sin phi`` replaced through Eq 1."""
    b0, b1, h0, h1, l0 = p["b0"], p["b1"], p["h0"], p["h1"], p["l0"]
    s, c = _S, _C
    xc = X + h1 * s  # l0 cos phi
    ys = Y - h0 - h1 * c  # l0 sin phi
    k = h1 * b0 + b1 * h0
    q = b1**2 + 4 * h1**2
    term1 = 4 * s * k * xc**2
    term2 = (-b0 * q * c**2 - 4 * (h0 + ys) * k * c + b0 * b1**2 - 4 * b1 * h0 * h1) * xc
    term3 = (-ys * q * c + (b1 * b0 - 4 * h1 * h0) * ys - 4 * l0**2 * h1) * b0 * s
    return sp.expand(term1 + term2 + term3)


def _wrench_columns(p: dict[str, sp.Rational]) -> list[list[sp.Expr]]:
    """Columns ``(v_x, v_y, r x v)`` of the unnormalised wrench matrix, and ``L_i^2``."""
    b0, b1, h0, h1 = p["b0"], p["b1"], p["h0"], p["h1"]
    s, c = _S, _C
    fixed = [(0, h0), (-b0 / 2, 0), (b0 / 2, 0)]
    rel = [(h1 * s, -h1 * c), (-b1 / 2 * c, -b1 / 2 * s), (b1 / 2 * c, b1 / 2 * s)]
    cols = []
    for (fx, fy), (rx, ry) in zip(fixed, rel, strict=True):
        vx = fx - (X + rx)
        vy = fy - (Y + ry)
        moment = rx * vy - ry * vx
        cols.append([sp.expand(e) for e in (vx, vy, moment, vx**2 + vy**2)])
    return cols


def _reduce_trig(expr: sp.Expr) -> sp.Poly:
    """``expr`` as a polynomial in ``s, c`` with ``c`` of degree at most 1 (``c^2 = 1 - s^2``)."""
    poly = sp.Poly(sp.expand(expr), _S, _C)
    rem = sp.reduced(poly.as_expr(), [_C**2 + _S**2 - 1], _C, _S)[1]
    return sp.Poly(sp.expand(rem), _S, _C)


def _condition(curve: str, p: dict[str, sp.Rational]) -> tuple[sp.Expr, bool]:
    """The condition ``F(x, y, s, c)`` of ``curve`` and whether a root was squared."""
    if curve == "parallel":
        return _eq2(p), False
    i, which = boundary_cable(curve)
    bound = p["t_min"] if which == "min" else p["t_max"]
    cols = _wrench_columns(p)
    mat = sp.Matrix([[cols[j][r] for j in range(3)] for r in range(3)])
    gravity = sp.Matrix([0, p["mass"] * p["g"], 0])  # -w_p
    d = sp.expand(mat.det(method="berkowitz"))
    mat_i = mat.copy()
    mat_i[:, i] = gravity
    d_i = sp.expand(mat_i.det(method="berkowitz"))
    if i == 0:
        return sp.expand(p["l0"] * d_i - bound * d), False
    if bound == 0:
        return d_i, False
    return sp.expand(cols[i][3] * d_i**2 - bound**2 * d**2), True


def _to_u(expr: sp.Expr) -> sp.Poly:
    """Half-angle form in ``u`` over ``QQ[x, y]``, ``(1 + u^2)`` factors cleared and removed."""
    reduced = _reduce_trig(expr)
    deg = reduced.total_degree()
    s_u = sp.Poly(2 * _U, _U, domain=_DOM)
    c_u = sp.Poly(1 - _U**2, _U, domain=_DOM)
    w_u = sp.Poly(1 + _U**2, _U, domain=_DOM)
    out = sp.Poly(0, _U, domain=_DOM)
    for (a, b), coeff in reduced.terms():
        term = s_u**a * c_u**b * w_u ** (deg - a - b)
        out = out + term * sp.Poly(coeff, _U, domain=_DOM)
    while not out.is_zero:
        quo, rem = sp.div(out, w_u)
        if not rem.is_zero:
            break
        out = quo
    return out


def condition_in_u(design: Design, curve: str) -> tuple[sp.Poly, sp.Poly, bool]:
    """The condition of ``curve`` and the Eq 1 constraint as polynomials in ``u``.

    Parameters
    ----------
    design : Design
    curve : str
        One of :data:`CURVE_KINDS`.

    Returns
    -------
    condition, constraint : sympy.Poly
        Polynomials in ``u = tan(theta/2)`` over ``QQ[x, y]`` (``x, y`` in m).
    squared : bool
        Whether a cable-length square root was squared away.
    """
    if curve not in CURVE_KINDS:
        from tdesign.errors import InputError

        raise InputError("curve", f"unknown curve {curve!r} (known: {', '.join(CURVE_KINDS)})")
    p = _params(design)
    h0, h1, l0 = p["h0"], p["h1"], p["l0"]
    yy = Y - h0
    constraint = X**2 + yy**2 + h1**2 - l0**2 + 2 * h1 * (X * _S - yy * _C)
    cond, squared = _condition(curve, p)
    return _to_u(cond), _to_u(constraint), squared


def _primitive(poly: sp.Poly) -> sp.Poly:
    """Integer-coefficient, content-free, positive leading coefficient."""
    p = sp.Poly(poly.as_expr(), X, Y, domain="QQ")
    _, p = p.clear_denoms(convert=True)
    p = p.primitive()[1]
    if p.LC() < 0:
        p = -p
    return p


def implicit_polynomial(design: Design, curve: str = "parallel") -> ImplicitPolynomial:
    """Implicit Cartesian equation of a singularity or tension-boundary curve, factored.

    Parameters
    ----------
    design : Design
        Its decimal values enter as exact rationals.
    curve : str
        ``"parallel"`` or ``"t_<central|left|right>_<min|max>"``.

    Returns
    -------
    ImplicitPolynomial
        The irreducible factors over QQ (in ``x, y`` [m]) of the resultant, with the
        wall time of the elimination.

    Raises
    ------
    tdesign.errors.InputError
        Unknown ``curve``.
    """
    start = time.perf_counter()
    cond, constraint, squared = condition_in_u(design, curve)
    # Dense multivariate arithmetic over ZZ[u, x, y] is much faster than Poly in u over
    # QQ[x, y] (0.6 s against 14 s for the fig1a lateral t_max boundary).
    f_int = sp.Poly(cond.as_expr(), _U, X, Y, domain="QQ").clear_denoms(convert=True)[1]
    q_int = sp.Poly(constraint.as_expr(), _U, X, Y, domain="QQ").clear_denoms(convert=True)[1]
    res = sp.resultant(f_int, q_int)
    res_poly = sp.Poly(res.as_expr(), X, Y, domain="QQ")
    _, factor_pairs = res_poly.factor_list()
    factors = [Factor(_primitive(f), int(m)) for f, m in factor_pairs if f.total_degree() > 0]
    factors.sort(key=lambda f: (f.degree, f.expr))
    seconds = time.perf_counter() - start
    notes: list[str] = []
    if squared:
        notes.append(
            "a lateral cable length (square root) was isolated and squared: the zero set "
            "also contains the mirror curve t_i = -bound"
        )
    return ImplicitPolynomial(
        curve=curve,
        design=design,
        factors=tuple(factors),
        degree_in_u=int(cond.degree()),
        squared=squared,
        seconds=seconds,
        notes=tuple(notes),
    )


def distance_estimate(
    poly: sp.Poly, x: npt.ArrayLike, y: npt.ArrayLike, digits: int | None = None
) -> npt.NDArray[np.float64]:
    """First-order distance to the zero set, ``|p| / |grad p|`` [m].

    Scale-free in the polynomial (any constant factor cancels).

    Parameters
    ----------
    poly : sympy.Poly
        A polynomial in ``x, y``.
    x, y : array_like
        Points [m], broadcast together.
    digits : int, optional
        Evaluate with mpmath at this many significant digits (one point at a time;
        needed for the degree-26 squared boundaries, whose float64 evaluation cancels
        catastrophically). Default: float64, vectorised.
    """
    xa, ya = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    p = sp.Poly(poly.as_expr(), X, Y)
    if digits is not None:
        import mpmath

        expr = p.as_expr()
        funcs = [sp.lambdify((X, Y), e, modules="mpmath") for e in (expr, sp.diff(expr, X), sp.diff(expr, Y))]
        out = np.empty(xa.shape)
        with mpmath.workdps(digits):
            for k in np.ndindex(xa.shape):
                px, py = mpmath.mpf(float(xa[k])), mpmath.mpf(float(ya[k]))
                v, dx, dy = (f(px, py) for f in funcs)
                out[k] = float(abs(v) / mpmath.sqrt(dx * dx + dy * dy))
        return out
    value = np.zeros(xa.shape)
    gx = np.zeros(xa.shape)
    gy = np.zeros(xa.shape)
    for (i, j), coeff in p.terms():
        c = float(coeff)
        value += c * xa**i * ya**j
        if i:
            gx += c * i * xa ** (i - 1) * ya**j
        if j:
            gy += c * j * xa**i * ya ** (j - 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.asarray(np.abs(value) / np.hypot(gx, gy))
