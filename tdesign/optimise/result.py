"""The outcome of an optimisation and the design file of its optimum."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from tdesign.design import DESIGN_FIELDS, Design
from tdesign.display import Plotted
from tdesign.optimise.analysis import SENSITIVITY_STEPS
from tdesign.optimise.convergence import FirstOrder
from tdesign.optimise.spec import GEOMETRY, OBJECTIVES, OptimiseSpec

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["SENSITIVITY_METHOD", "OptimiseResult", "design_toml"]

#: How the sensitivities are computed, as the JSON states it.
SENSITIVITY_METHOD = (
    "d ln m / d ln p by differences in ln p at p (1 +- h), h in sensitivity_steps: central at "
    "the largest h at which neither side switches a limit of the modulation (status, F_max "
    "or F_lo limit), else one-sided on the side that keeps them; each parameter's scheme, "
    "step, left and right derivatives and the switches are in sensitivity_detail"
)


@dataclass(frozen=True, repr=False)
class OptimiseResult(Plotted):
    """Outcome of :func:`tdesign.optimise.optimise`.

    Attributes
    ----------
    spec : OptimiseSpec
    best_design, base_design : Design
        The optimum (the least-violating design when nothing is feasible) and the base
        design with the spec's payload.
    best_metrics, base_metrics : dict
        :func:`tdesign.metrics.evaluate` records under the spec's grid, ratio, delta,
        ``cable_min`` and ``f_min``.
    best_feasible, base_feasible : bool
        Whether each meets the spec's envelope and constraints.
    best_objective, base_objective : float
        Their scores (``-value`` when feasible).
    best_violation : float
        The optimum's violation (0 when feasible).
    history : list of dict
        Every evaluation in order: ``evaluation, run, epsilon, stage, generation``, the
        five geometry fields, ``objective, feasible, violation`` and the metrics record.
    active : dict
        :func:`tdesign.optimise.analysis.active_set` of the optimum.
    pinned_to_bounds : list of dict
        :func:`tdesign.optimise.analysis.pinned_to_bounds`: empty when the optimum is
        inside its search box.
    sensitivity : dict
        ``{param: {metric: d ln metric / d ln param or None}}`` at the optimum.
    sensitivity_step : float
        The largest relative step tried (each parameter's own step and scheme are in
        ``sensitivity_detail``).
    sensitivity_detail : dict
        ``{param: ...}`` of :func:`tdesign.optimise.analysis.difference_scheme`: the
        scheme (central, forward, backward), the step, the left and right derivatives,
        whether they agree (``smooth``), and the limits of the modulation that switch
        within the steps (``switches``: side, step, limit, from, to).
    runs : list of dict
        Pareto mode: best of each epsilon level (``epsilon``, fields, metrics, feasible).
    front : list of dict
        Pareto mode: the non-dominated evaluations (feasible under the spec's own
        constraints) in (objective, second), by the second ascending.
    first_order : FirstOrder or None
        The first-order check at the optimum (:mod:`tdesign.optimise.convergence`):
        ``converged`` and its residual; ``None`` when not run (no sensitivities, nothing
        feasible, or a robust objective, whose quantile the sensitivities do not measure).
    seconds : float
    workers, seed : int
    """

    spec: OptimiseSpec
    best_design: Design
    base_design: Design
    best_metrics: dict[str, Any]
    base_metrics: dict[str, Any]
    best_feasible: bool
    base_feasible: bool
    best_objective: float
    base_objective: float
    history: list[dict[str, Any]]
    active: dict[str, Any]
    seconds: float
    workers: int
    seed: int
    best_violation: float = 0.0
    pinned_to_bounds: list[dict[str, Any]] = field(default_factory=list)
    sensitivity: dict[str, dict[str, float | None]] = field(default_factory=dict)
    sensitivity_step: float = 0.0
    sensitivity_detail: dict[str, dict[str, Any]] = field(default_factory=dict)
    runs: list[dict[str, Any]] = field(default_factory=list)
    front: list[dict[str, Any]] = field(default_factory=list)
    first_order: FirstOrder | None = None

    @property
    def converged(self) -> bool | None:
        """Whether the first-order conditions hold at the optimum (``None``: not checked)."""
        return None if self.first_order is None else self.first_order.converged

    @property
    def value(self) -> float:
        """The best design's objective metric (maximised): with a robust objective, its
        quantile over the builds within tolerance (``robust_value``)."""
        if self.spec.robust is not None:
            return float(self.best_metrics["robust_value"])
        return float(self.best_metrics[OBJECTIVES[self.spec.objective]])

    @property
    def base_value(self) -> float:
        """The base design's objective metric (its quantile with a robust objective)."""
        if self.spec.robust is not None:
            return float(self.base_metrics["robust_value"])
        return float(self.base_metrics[OBJECTIVES[self.spec.objective]])

    def comparison(self) -> pd.DataFrame:
        """The base design beside the optimum: one row per geometry field, per metric of the
        best design's record (``""`` where the base has none) and ``feasible``.

        Returns
        -------
        pandas.DataFrame
            Columns ``metric``, ``base``, ``best`` (object dtype: numbers, strings and
            flags as they are); ``.itertuples(index=False)`` gives the
            ``(metric, base, best)`` triples this returned as a list before.
        """
        import pandas as pd

        rows: list[tuple[str, Any, Any]] = [
            (n, getattr(self.base_design, n), getattr(self.best_design, n)) for n in GEOMETRY]
        rows += [(k, self.base_metrics.get(k, ""), v) for k, v in self.best_metrics.items()]
        rows.append(("feasible", self.base_feasible, self.best_feasible))
        return pd.DataFrame(rows, columns=["metric", "base", "best"], dtype=object)

    def history_frame(self) -> pd.DataFrame:
        """Every evaluation in order, one row each (the columns of :attr:`history`, the CSV
        ``tdesign optimise --history`` writes)."""
        import pandas as pd

        return pd.DataFrame(self.history)

    def to_dict(self, history: bool = False) -> dict[str, Any]:
        """Plain-Python view for JSON (``None`` where a sensitivity is undefined); the
        history only when asked."""
        names = self.spec.param_names()
        out: dict[str, Any] = {
            "objective": self.spec.objective,
            "metric": OBJECTIVES[self.spec.objective],
            "value": self.value,
            "base_value": self.base_value,
            "best_design": self.best_design.to_dict(),
            "base_design": self.base_design.to_dict(),
            "best_params": {n: float(getattr(self.best_design, n)) for n in names},
            "best_metrics": dict(self.best_metrics),
            "base_metrics": dict(self.base_metrics),
            "best_feasible": self.best_feasible,
            "base_feasible": self.base_feasible,
            "best_objective": self.best_objective,
            "base_objective": self.base_objective,
            "best_violation": self.best_violation,
            "active": self.active,
            "pinned_to_bounds": self.pinned_to_bounds,
            "sensitivity": self.sensitivity,
            "sensitivity_step": self.sensitivity_step,
            "sensitivity_steps": list(SENSITIVITY_STEPS) if self.sensitivity else [],
            "sensitivity_method": SENSITIVITY_METHOD,
            "sensitivity_detail": self.sensitivity_detail,
            "evaluations": len(self.history),
            "seconds": self.seconds,
            "workers": self.workers,
            "seed": self.seed,
            "spec": self.spec.to_dict(),
            "spec_sha256": self.spec.digest(),
            "runs": self.runs,
            "front": self.front,
            "converged": self.converged,
            "first_order": None if self.first_order is None else self.first_order.to_dict(),
        }
        if history:
            out["history"] = self.history
        return out


def design_toml(design: Design, comment: Iterable[str] = ()) -> str:
    """A flat design file (keys exactly :data:`~tdesign.design.DESIGN_FIELDS`), exact floats.

    Written with ``tomli_w``, so every TOML reader parses it whatever the name holds;
    each line of ``comment`` becomes a ``#`` line at the top.
    """
    import tomli_w

    fields = design.to_dict()
    if set(fields) != set(DESIGN_FIELDS):  # pragma: no cover - to_dict is exhaustive
        raise ValueError("design fields changed")
    from tdesign.io import printable

    head = "".join(f"# {printable(line)}\n" for text in comment for line in str(text).splitlines())
    return head + tomli_w.dumps(fields)
