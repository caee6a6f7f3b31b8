"""Is the answer a maximum? The first-order conditions at the optimum (pure numerics).

In ``u = ln p`` of the searched parameters, the sensitivities of
:func:`tdesign.optimise.analysis.sensitivity_analysis` give the gradient ``g_A`` of
``ln m`` in the optimum's own *regime* (the conditions that set the modulation's ends)
and, where a limit of the modulation switches within the steps, the gradient ``g_B`` on
the far side of that switch: there ``m`` has a kink and is locally the smaller of two
smooth pieces. The active limits of the search (a bound of a parameter, a derived bound,
the envelope's width, a constraint of the spec the step crosses) each forbid the
directions ``v`` with ``n_j . v > 0``.

A design is first-order optimal (Clarke stationary) when no allowed direction raises
every piece, i.e. when some convex combination of the pieces' gradients is a
non-negative combination of the active limits' normals:

    residual = min over lambda in the simplex, mu >= 0 of || sum lambda_k g_k - sum mu_j n_j ||_inf

is zero. It is at most :data:`STATIONARY_TOL` for a converged design (a free parameter's
``|d ln m / d ln p|`` within it, or its move blocked by a named limit); the limits with
weight in the minimiser are those that hold the optimum.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["STATIONARY_TOL", "FirstOrder", "first_order", "stationarity"]

#: The largest residual ``|d ln m / d ln p|`` of a converged design.
STATIONARY_TOL = 0.05

Vector = np.ndarray[Any, np.dtype[np.float64]]


@dataclass(frozen=True)
class FirstOrder:
    """The first-order check at one point.

    Attributes
    ----------
    converged : bool
        ``residual <= STATIONARY_TOL``.
    residual : float
        The stationarity residual of the module docstring [1].
    direction : dict
        ``{param: component}`` of the residual vector: the direction in ``ln p`` that
        still raises ``m`` (zero when converged).
    holding : list of str
        The limits with weight in the minimiser (bounds, envelope, constraints, switches
        of the modulation's ends): what holds the optimum.
    params : dict
        ``{param: {"slope", "side", "blocked_by"}}``: ``d ln m / d ln p`` in the
        optimum's regime (``None`` where undefined), the side ``m`` rises on, and the
        limit that side crosses (``""`` when none).
    """

    converged: bool
    residual: float
    direction: dict[str, float] = field(default_factory=dict)
    holding: list[str] = field(default_factory=list)
    params: dict[str, dict[str, Any]] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python view for JSON."""
        return {"converged": self.converged, "residual": self.residual, "tolerance": STATIONARY_TOL,
                "direction": dict(self.direction), "holding": list(self.holding),
                "params": {k: dict(v) for k, v in self.params.items()}}


def stationarity(pieces: Sequence[Vector], normals: Sequence[Vector]) -> tuple[float, Vector, Vector, Vector]:
    """``min || G lambda - N mu ||_2`` over ``lambda`` in the simplex and ``mu >= 0``.

    Returns the infinity norm of the minimising residual, the residual vector,
    ``lambda`` and ``mu`` (non-negative least squares with the simplex's sum as a heavily
    weighted extra row: the residual is accurate to about ``1e-6`` of the largest slope).
    """
    from scipy.optimize import nnls

    g = np.column_stack(pieces)
    n = np.column_stack(normals) if normals else np.zeros((g.shape[0], 0))
    weight = 1e3 * max(1.0, float(np.abs(g).max()))
    a = np.vstack([np.hstack([g, -n]), np.hstack([np.full(g.shape[1], weight), np.zeros(n.shape[1])])])
    b = np.concatenate([np.zeros(g.shape[0]), [weight]])
    x, _ = nnls(a, b, maxiter=50 * a.shape[1])
    lam, mu = x[: g.shape[1]], x[g.shape[1]:]
    lam = lam / lam.sum() if lam.sum() > 0 else lam
    r = g @ lam - n @ mu
    return float(np.abs(r).max()), r, lam, mu


def first_order(
    metric: str,
    names: Sequence[str],
    detail: Mapping[str, Mapping[str, Any]],
    limits: Sequence[tuple[str, Vector]],
    blocked_at: Callable[[str, str, float], str],
    tol: float = STATIONARY_TOL,
) -> FirstOrder:
    """The first-order check (module docstring) from the sensitivities at the optimum.

    Parameters
    ----------
    metric : str
        The maximised metric (a key of each scheme's ``value``).
    names : sequence of str
        The searched parameters, in order.
    detail : mapping
        ``{param: difference_scheme(...)}`` of
        :func:`tdesign.optimise.analysis.sensitivity_analysis`.
    limits : sequence of (name, normal)
        The active limits of the search space near the point, each with its outward
        normal in ``ln p`` (a move ``v`` with ``normal . v > 0`` crosses it).
    blocked_at : callable
        ``blocked_at(param, side, step)``: the name of a limit of the search box, the
        envelope or the spec that the move ``p (1 +- step)`` crosses, ``""`` when none;
        asked for each parameter on the side ``m`` rises on.
    tol : float
    """
    k = len(names)
    base = np.zeros(k)
    params: dict[str, dict[str, Any]] = {}
    undefined = False
    kinks: dict[str, Vector] = {}
    normals: list[tuple[str, Vector]] = list(limits)
    for i, name in enumerate(names):
        d = detail[name]
        slope = d["value"].get(metric)
        side = "" if slope is None or slope == 0 else ("up" if slope > 0 else "down")
        by = blocked_at(name, side, float(d["step"]) or 1e-4) if side else ""
        params[name] = {"slope": slope, "side": side, "blocked_by": by}
        if slope is None:
            undefined = True
            continue
        base[i] = slope
        if by and not any(by == n for n, _ in normals):
            unit = np.zeros(k)
            unit[i] = 1.0 if side == "up" else -1.0
            normals.append((by, unit))
    for i, name in enumerate(names):
        for s in detail[name].get("switches", ()):
            beyond = None if s["slope"] is None else s["slope"].get(metric)
            label = f"{s['limit']}: {s['from']} -> {s['to'] or '-'}"
            piece = kinks.setdefault(label, base.copy())
            if beyond is not None:
                piece[i] = beyond
            else:  # nothing known beyond: the switch blocks that side outright
                unit = np.zeros(k)
                unit[i] = 1.0 if s["side"] == "up" else -1.0
                normals.append((label, unit))
    pieces = [("", base), *kinks.items()]
    residual, r, lam, mu = stationarity([p for _, p in pieces], [n for _, n in normals])
    if undefined:
        residual = max(residual, 1.0)
    holding = [name for (name, _), w in zip(pieces[1:], lam[1:], strict=True) if w > 1e-9]
    holding += [name for (name, _), w in zip(normals, mu, strict=True) if w > 1e-9]
    converged = residual <= tol
    return FirstOrder(converged, residual,
                      {} if converged else {n: float(v) for n, v in zip(names, r, strict=True)},
                      list(dict.fromkeys(holding)), params)
