"""Design optimisation at the designer's scale: which shape, for my reach, payload and actuators?

The stiffness modulation range ``M`` scales like ``delta t_max / (m g size)``, so a
search over free sizes only shrinks the design. A meaningful problem fixes the payload,
the force limits, ``delta`` and an envelope, and asks for the *shape*. An optimisation is
a TOML table::

    base = "fig5"                  # built-in name or design file: every non-searched field
    grid = 600                     # workspace cells per axis (600 resolves the narrow bands)
    ratio = 2.0                    # modulation force ratio t_left / t_right [1]
    delta = 1e-3                   # modulation drift allowance [m]
    f_min = 1.0                    # smallest lateral force the actuators control [N]
    cable_min = 0.005              # shortest lateral cable along the branch [m]
    mass = 0.05                    # payload [kg], t_min / t_max [N]: default the base's
    objective = "modulation_range" # or k_perp_max, narrow_theta_span, narrow_cartesian_area
    congruent = false              # true: b1 = b0, h1 = h0
    seed = 1

    [envelope]
    height = 0.13                  # h0 + l0 + h1, exactly (h1 is computed) [m]
    width_max = 0.08               # max(b0, b1) [m]

    [params]                       # searched geometry and its bounds [m]
    b0 = {min = 0.04, max = 0.08}
    b1 = {min = 0.04, max = 0.08}
    h0 = {min = 0.03, max = 0.09}
    l0 = {min = 0.005, max = 0.04}
    h1 = {min = 0.03, max = 0.09}  # with a height: bounds of the computed h1

    [constraints]                  # METRIC_min / METRIC_max on any metric of evaluate
    k_perp_max_min = 5000.0        # stiff enough at the top [N/m]
    narrow_theta_span_min = 1.5    # [rad]

    [search]                       # optional, these are the defaults
    popsize = 8                    # DE population = popsize * number of parameters
    maxiter = 12                   # DE generations after the initial population
    tol = 0.01
    polish = true                  # Nelder-Mead from the DE best
    polish_maxfev = 40

    [pareto]                       # optional: epsilon-constraint sweep
    objective = "k_perp_max"
    levels = 8                     # 8 runs spread along the front (see pareto), or a list
                                   # [5000.0, 6000.0]: one run per level, objective s.t. second >= level

With a height, ``h1 = height - h0 - l0`` (congruent: ``h0 = h1 = (height - l0) / 2``, and
``l0`` is searched), so the envelope holds by construction, not by a penalty; a point whose
computed height leaves its bounds is not evaluated. ``width_max`` caps the bases' upper
bounds. Every objective is maximised; each is a metric of :func:`tdesign.metrics.evaluate`
(:data:`OBJECTIVES`).

What the answer says (:class:`OptimiseResult`): the optimum (or, when nothing is
feasible, the least-violating design), the active set (which bounds, envelope limits and
constraints bind, with margins, and which conditions end the modulation), the
sensitivities ``d ln M / d ln p`` (central differences at a step that switches no limit
of the modulation, one-sided where the optimum sits on such a limit, with the limit
named), the bounds it is pinned to, and in Pareto mode the non-dominated front.

Layout: :mod:`~tdesign.optimise.spec` (the TOML table), :mod:`~tdesign.optimise.problem`
(search space, metrics and score), :mod:`~tdesign.optimise.search` (DE, polish, worker
pool), :mod:`~tdesign.optimise.pareto`, :mod:`~tdesign.optimise.analysis` (active set,
sensitivities, pinned bounds), :mod:`~tdesign.optimise.result`. Nothing here reads or
writes files or prints: progress goes to an optional callback.
"""

from __future__ import annotations

from tdesign.optimise.analysis import (
    SENSITIVITY_STEP,
    SENSITIVITY_STEPS,
    active_set,
    difference_scheme,
    pinned_to_bounds,
    sensitivities,
    sensitivity_analysis,
)
from tdesign.optimise.pareto import front, widest_gap
from tdesign.optimise.problem import (
    EXTRA_KEYS,
    INFEASIBLE_OFFSET,
    Evaluation,
    Problem,
    Space,
    modulation_record,
    score,
)
from tdesign.optimise.result import OptimiseResult, design_toml
from tdesign.optimise.search import Progress, optimise
from tdesign.optimise.spec import (
    GEOMETRY,
    OBJECTIVES,
    Bound,
    Constraint,
    Envelope,
    OptimiseSpec,
    Pareto,
    Search,
    constraint_metrics,
    parse_spec,
    spec_from_mapping,
)

__all__ = [
    "EXTRA_KEYS",
    "GEOMETRY",
    "INFEASIBLE_OFFSET",
    "OBJECTIVES",
    "SENSITIVITY_STEP",
    "SENSITIVITY_STEPS",
    "Bound",
    "Constraint",
    "Envelope",
    "Evaluation",
    "OptimiseResult",
    "OptimiseSpec",
    "Pareto",
    "Problem",
    "Progress",
    "Search",
    "Space",
    "active_set",
    "constraint_metrics",
    "design_toml",
    "difference_scheme",
    "front",
    "modulation_record",
    "optimise",
    "parse_spec",
    "pinned_to_bounds",
    "score",
    "sensitivities",
    "sensitivity_analysis",
    "spec_from_mapping",
    "widest_gap",
]
