"""Is the answer a maximum? The first-order conditions at the optimum (pure).

At an interior maximum every free parameter's ``d ln m / d ln p`` is near zero; at a
maximum on a limit, moving a parameter the way ``m`` rises is blocked by a named limit:
a bound of the search box (or a derived bound, or the envelope), a constraint of the
spec, or a limit of the modulation that switches on that side (``F_max`` or ``F_lo``
passing to another condition) beyond which ``m`` no longer rises. A parameter that
neither is stationary nor blocked still improves the answer: the search has not
converged, and :func:`tdesign.optimise.search.optimise` continues locally on those.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

__all__ = ["STATIONARY_TOL", "FirstOrder", "first_order"]

#: A free parameter is stationary when ``|d ln m / d ln p|`` is at most this.
STATIONARY_TOL = 0.05


@dataclass(frozen=True)
class FirstOrder:
    """The first-order check at one point.

    Attributes
    ----------
    converged : bool
        Every parameter is stationary or blocked.
    residual : float
        Largest ``|d ln m / d ln p|`` over the parameters that still improve (0 when
        converged) [1].
    params : dict
        ``{param: {"slope", "state", "side", "blocked_by"}}``: the derivative (``None``
        where undefined), ``state`` one of ``"stationary"``, ``"blocked"``,
        ``"improves"``, the side ``m`` rises on (``"up"`` or ``"down"``, ``""`` when
        stationary) and the limit that blocks it.
    """

    converged: bool
    residual: float
    params: dict[str, dict[str, Any]] = field(default_factory=dict)

    @property
    def improving(self) -> tuple[str, ...]:
        """Parameters that still improve the objective."""
        return tuple(n for n, d in self.params.items() if d["state"] == "improves")

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python view for JSON."""
        return {"converged": self.converged, "residual": self.residual,
                "tolerance": STATIONARY_TOL, "params": {k: dict(v) for k, v in self.params.items()}}


def first_order(
    metric: str,
    detail: Mapping[str, Mapping[str, Any]],
    blocked_at: Callable[[str, str, float], str],
    tol: float = STATIONARY_TOL,
) -> FirstOrder:
    """The first-order check from the sensitivities of :func:`tdesign.optimise.analysis.sensitivity_analysis`.

    Parameters
    ----------
    metric : str
        The maximised metric (a key of each scheme's ``value``).
    detail : mapping
        ``{param: difference_scheme(...)}``.
    blocked_at : callable
        ``blocked_at(param, side, step)``: the name of a limit of the search box, the
        envelope or the spec that the move ``p (1 +- step)`` on ``side`` crosses, ``""``
        when none does.
    tol : float
        :data:`STATIONARY_TOL`.
    """
    params: dict[str, dict[str, Any]] = {}
    residual = 0.0
    for name, d in detail.items():
        slope = d["value"].get(metric)
        switches = list(d.get("switches", ()))
        if slope is None:
            # both sides leave the regime at every step: the point sits on limits both ways
            limits = sorted({f"{s['limit']}: {s['from']} -> {s['to'] or '-'}" for s in switches})
            state = "blocked" if limits else "improves"
            params[name] = {"slope": None, "state": state, "side": "",
                            "blocked_by": "; ".join(limits)}
            if state == "improves":
                residual = max(residual, 1.0)
            continue
        if abs(slope) <= tol:
            params[name] = {"slope": slope, "state": "stationary", "side": "", "blocked_by": ""}
            continue
        side = "up" if slope > 0 else "down"
        sign = 1.0 if side == "up" else -1.0
        by = blocked_at(name, side, float(d["step"]) or 1e-4)
        if not by:
            for s in switches:
                if s["side"] != side:
                    continue
                beyond = None if s["slope"] is None else s["slope"].get(metric)
                if beyond is None or sign * beyond <= tol:
                    by = f"{s['limit']}: {s['from']} -> {s['to'] or '-'}"
                    break
        state = "blocked" if by else "improves"
        params[name] = {"slope": slope, "state": state, "side": side, "blocked_by": by}
        if state == "improves":
            residual = max(residual, abs(slope))
    converged = all(p["state"] != "improves" for p in params.values())
    return FirstOrder(converged, 0.0 if converged else residual, params)


def improving_names(check: FirstOrder, names: Sequence[str]) -> list[int]:
    """Indices in ``names`` of the parameters that still improve."""
    return [i for i, n in enumerate(names) if n in check.improving]
