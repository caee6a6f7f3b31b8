"""How a result shows itself in a notebook: a short ``repr``, an HTML table and ``plot``.

A result type inherits :class:`Shown` (or :class:`Plotted`, when it has a figure) and is
declared with ``@dataclass(repr=False)``; what it shows is one function here per type
(:data:`_SUMMARIES`, keyed by the class name), which picks the design, the grid and the
key figures with their units. The text is a title line and at most
:data:`MAX_LINES` - 1 ``name: value`` lines; ``_repr_html_`` is the same as a two-column
table. ``plot(ax=None)`` draws the result's figure on one axes and returns it.

Imports point down: the result modules import this one, and this one imports neither a
result's module (the functions read attributes) nor the plotting layer. The drawing
functions live in :mod:`tdesign.plots.results`, which registers one per type name with
:func:`register_drawer` when it is imported. The one place the core names the plotting
layer is :data:`PLOT_MODULE`: :meth:`Plotted.plot` imports that module by name the first
time a figure is asked for (as pandas finds its plotting backend), so that
``import tdesign`` and every computation stay free of matplotlib.
"""

from __future__ import annotations

import html
import importlib
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

__all__ = ["MAX_LINES", "PLOT_MODULE", "Plotted", "Shown", "drawer", "register_drawer", "summary_lines"]

#: Most lines of a result's ``repr`` [1].
MAX_LINES = 20
#: Components, factors or parameters listed before "... and N more".
_LIST = 6


def _g(value: Any, digits: int = 5) -> str:
    """A number with ``digits`` significant digits; round-off (below 1e-12) as 0."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        return str(value)
    if v != v:  # NaN: an undefined figure
        return "-"
    return "0" if abs(v) < 1e-12 else f"{v:.{digits}g}"


def _pair(p: Sequence[float], digits: int = 5) -> str:
    return "(" + ", ".join(_g(v, digits) for v in p) + ")"


Rows = list[tuple[str, str]]


def _workspace(s: Any) -> tuple[str, Rows]:
    d = s.to_dict()  # the figures as `tdesign workspace` reports them, wherever they come from
    region_grid = d.get("region_grid")
    rows: Rows = [
        ("grid", f"{d['grid']} x {d['grid']} (theta, phi), method {d['method']}"
                 + (f"; regions on a {region_grid} grid" if region_grid and region_grid != d["grid"] else "")),
        ("joint fraction", f"{_g(d['joint_fraction'])} ({_g(d['joint_area_rad2'])} rad^2)"),
        ("narrow fraction", f"{_g(d['narrow_joint_fraction'])} ({_g(d['narrow_joint_area_rad2'])} rad^2)"),
        ("Cartesian area", f"{_g(d['cartesian_area_m2'])} m^2 (narrow {_g(d['narrow_cartesian_area_m2'])} m^2)"),
        ("components", f"{d['n_components']} ({d['n_narrow_components']} narrow)"),
        ("indeterminate poses", f"{len(s.regions.poses)}, cut radius {_g(d['cut_radius_rad'])} rad"),
        ("seconds", _g(d["seconds"], 3)),
    ]
    return "WorkspaceSummary: static workspace", rows


def _grid(g: Any) -> tuple[str, Rows]:
    return "GridClassification", [
        ("grid", f"{g.n} x {g.n}, method {g.method}"),
        ("feasible cells", f"{int(g.feasible.sum())} ({_g(g.feasible.mean())} of the torus)"),
        ("LP poses", str(g.lp_poses)),
        ("seconds", _g(g.seconds, 3)),
    ]


def _cartesian(c: Any) -> tuple[str, Rows]:
    return "CartesianWorkspace", [
        ("grid", f"{c.x.size} x {c.y.size}, x in [{_g(c.x[0])}, {_g(c.x[-1])}] m, "
                 f"y in [{_g(c.y[0])}, {_g(c.y[-1])}] m"),
        ("area", f"{_g(c.area)} m^2"),
        ("narrow area", f"{_g(c.narrow_area)} m^2"),
    ]


def _regions(r: Any) -> tuple[str, Rows]:
    return "Regions", [
        ("grid", f"{r.theta.size} x {r.phi.size}"),
        ("components", f"{r.n_components} ({len(r.narrow_components)} narrow)"),
        ("narrow cells", str(int(r.narrow.sum()))),
        ("indeterminate poses", f"{len(r.poses)}, cut radius {_g(r.eps)} rad"),
    ]


def _component(c: Any) -> tuple[str, Rows]:
    return f"Component ({c.region})", [
        ("area", f"{_g(c.area_rad2)} rad^2 ({c.cells} cells)"),
        ("theta range", f"{_pair(c.theta_range)} rad"),
        ("phi range", f"{_pair(c.phi_range)} rad"),
        ("antagonistic share", _g(c.antagonistic_share)),
    ]


def _curves(s: Any) -> tuple[str, Rows]:
    counts: dict[str, int] = {}
    bounding: dict[str, int] = {}
    for p in s.polylines:
        counts[p.kind] = counts.get(p.kind, 0) + 1
        bounding[p.kind] = bounding.get(p.kind, 0) + int(bool(p.bounds_workspace))
    rows: Rows = [("resolution", f"{s.resolution} nodes per angle")]
    rows += [(k, f"{n} polylines ({bounding[k]} bound the workspace)") for k, n in counts.items()]
    rows.append(("seconds", _g(s.seconds, 3)))
    return f"CurveSet of {s.design.name}", rows


def _polyline(p: Any) -> tuple[str, Rows]:
    return f"Polyline ({p.kind})", [
        ("points", str(len(p))),
        ("bounds the workspace", str(bool(p.bounds_workspace))),
    ]


def _polynomial(p: Any) -> tuple[str, Rows]:
    facs = ", ".join(f"degree {f.degree} x{f.multiplicity}" for f in p.factors[:_LIST])
    more = f" ... and {len(p.factors) - _LIST} more" if len(p.factors) > _LIST else ""
    return f"ImplicitPolynomial of {p.design.name}: {p.curve}", [
        ("factors", facs + more),
        ("degree", str(p.degree)),
        ("degree in u = tan(theta/2)", str(p.degree_in_u)),
        ("squared", str(bool(p.squared))),
    ]


def _modulation(m: Any) -> tuple[str, Rows]:
    rows: Rows = [
        ("status", m.status + ("" if m.ok else f": {m.reason}")),
        ("ratio, delta", f"{_g(m.ratio)}, {_g(m.delta)} m"),
    ]
    if m.ok:
        rows += [
            ("F_lo", f"{_g(m.f_lo)} N (limit: {m.f_lo_limit})"),
            ("F_max", f"{_g(m.f_max)} N (limit: {m.f_max_limit})"),
            ("k_perp", f"{_g(m.k_perp_lo)} -> {_g(m.k_perp_max)} N/m"),
            ("modulation range M", _g(m.modulation_range)),
            ("drift", f"{_g(m.drift)} m"),
            ("P at F_max", f"{_pair(m.p_max)} m"),
        ]
    return "ModulationResult", rows


def _optimise(r: Any) -> tuple[str, Rows]:
    names = list(r.spec.param_names())
    params = ", ".join(f"{n} {_g(getattr(r.best_design, n))}" for n in names[:_LIST])
    rows: Rows = [
        ("objective", f"{r.spec.objective} (maximised)"),
        ("best", f"{_g(r.value)} ({'feasible' if r.best_feasible else 'infeasible'})"),
        ("base", f"{_g(r.base_value)} ({r.base_design.name})"),
        ("best parameters [m]", params + (" ..." if len(names) > _LIST else "")),
        ("evaluations", f"{len(r.history)} in {_g(r.seconds, 3)} s, seed {r.seed}"),
    ]
    if r.front:
        rows.append(("Pareto front", f"{len(r.front)} designs"))
    return "OptimiseResult", rows


def _capacity(c: Any) -> tuple[str, Rows]:
    import numpy as np

    inside = c.joint[c.grid.feasible]
    return "CapacityMap: capacity margin over the static workspace", [
        ("grid", f"{c.grid.n} x {c.grid.n} (theta, phi), {c.x.size} x {c.y.size} (x, y)"),
        ("joint space", f"median {_g(np.median(inside) if inside.size else 0.0)} N, "
                        f"max {_g(inside.max() if inside.size else 0.0)} N"),
        ("plane", f"max {_g(c.plane.max() if c.plane.size else 0.0)} N"),
        ("LP poses", str(c.lp_poses)),
        ("seconds", _g(c.seconds, 3)),
    ]


def _certified(s: Any) -> tuple[str, Rows]:
    w = s.workspace
    return "CertifiedSummary: proven area bounds on the torus", [
        ("joint area", f"[{_g(w.inner_rad2, 6)}, {_g(w.outer_rad2, 6)}] rad^2 (gap {_g(w.relative_gap, 3)})"),
        ("narrow area", f"[{_g(s.narrow.inner_rad2, 6)}, {_g(s.narrow.outer_rad2, 6)}] rad^2"),
        ("boxes", f"{int(w.boxes.x0.size)}, {w.levels} levels"),
        ("precision", _g(s.precision)),
        ("tolerances", ", ".join(f"{k} {_g(v)}" for k, v in s.tolerances.items()) or "none"),
        ("seconds", _g(s.seconds, 3)),
    ]


def _certified_workspace(w: Any) -> tuple[str, Rows]:
    return "CertifiedWorkspace", [
        ("area", f"[{_g(w.inner_rad2, 6)}, {_g(w.outer_rad2, 6)}] rad^2 (gap {_g(w.relative_gap, 3)})"),
        ("boxes", f"{int(w.boxes.x0.size)}, {w.levels} levels"),
    ]


def _pose(r: Any) -> tuple[str, Rows]:
    t = r["tensions"]
    return "PoseReport", [
        ("pose", f"theta {_g(r['theta'])} rad, phi {_g(r['phi'])} rad"),
        ("P", f"{_pair(r['P'])} m"),
        ("region", f"{r['region']} ({'feasible' if r['feasible'] else 'infeasible'}"
                   f"{', singular' if r['singular'] else ''})"),
        ("tensions [N]", f"central {_g(t['t_central'])}, left {_g(t['t_left'])}, right {_g(t['t_right'])}"
                         f" ({r['tension_source']})"),
        ("det W", f"{_g(r['det_w'])} m"),
    ]


def _equilibrium(e: Any) -> tuple[str, Rows]:
    return "Equilibrium" + (" (rigid central cable)" if e.rigid else ""), [
        ("P", f"({_g(e.x)}, {_g(e.y)}) m, theta {_g(e.theta)} rad, phi {_g(e.phi)} rad"),
        ("tensions [N]", f"central {_g(e.t_central)}, left {_g(e.t_left)}, right {_g(e.t_right)}"),
        ("stable", f"{bool(e.stable)} (force control: {bool(e.stable_force_control)})"),
        ("k1, k2, k3", ", ".join(_g(v) for v in e.k) + " (" + ", ".join(e.kind) + ")"),
        ("k_perp, k_theta", f"{_g(e.k_perp)} N/m, {_g(e.k_theta)} N m/rad"),
    ]


def _robustness(r: Any) -> tuple[str, Rows]:
    spec, probs = r.spec, r.probabilities
    tols = ", ".join(f"{t.name} +-{_g(t.halfwidth)}" if t.sigma is None else f"{t.name} sigma {_g(t.sigma)}"
                     for t in spec.tolerances[:_LIST])
    more = f" ... and {len(spec.tolerances) - _LIST} more" if len(spec.tolerances) > _LIST else ""
    rows: Rows = [
        ("samples", f"{r.samples} ({r.failed} failed), scrambled Sobol, seed {spec.seed}, grid {spec.grid}"),
        ("tolerances [SI]", tols + more),
    ]
    labels = {"narrow_region": "P(narrow region)", "modulation_ok": "P(modulation ok)",
              "keep": f"P(M > {_g(spec.keep)} x nominal)"}
    rows += [(label, _g(probs[k], 4)) for k, label in labels.items() if probs.get(k) is not None]
    stats = r.summary["statistics"]
    for key in ("narrow_joint_fraction", "modulation_range", "k_perp_max", "joint_fraction"):
        s = stats.get(key)
        if s is None or s["p50"] is None:
            continue
        rows.append((key, f"nominal {_g(s['nominal'])}, p5 {_g(s['p5'])}, p50 {_g(s['p50'])}, "
                          f"p95 {_g(s['p95'])}; most influential {s['most_influential'] or '-'}"))
    return "RobustnessStudy: metrics under manufacturing tolerances", rows


def _vector(values: Any, digits: int = 5) -> str:
    """Per-module values, module 1 first (the first :data:`_LIST`, then how many more)."""
    items = [_g(v, digits) for v in list(values)]
    more = f" ... and {len(items) - _LIST} more" if len(items) > _LIST else ""
    return "(" + ", ".join(items[:_LIST]) + ")" + more


def _stack_joint(w: Any) -> tuple[str, Rows]:
    interval = "" if w.method == "grid" else f" [{_g(w.ci_low)}, {_g(w.ci_high)}]"
    rows: Rows = [
        ("stack", f"{w.stack.name}, {w.stack.n_modules} modules"),
        ("method", f"{w.method}, resolution {w.resolution}"
                   + (f", {w.scrambles} scrambles" if w.method == "sobol" else "")),
        ("joint fraction", _g(w.joint_fraction) + interval),
        ("module limits", _vector(w.module_limits)),
        ("module alone", _vector(w.module_alone)),
        ("LP poses", str(w.lp_poses)),
    ]
    if w.rounding_band is not None:
        rows.append(("rounding band", _pair(w.rounding_band)))
    rows.append(("seconds", _g(w.seconds, 3)))
    return "StackWorkspace: feasible share of the 2N-torus", rows


def _stack_tip(t: Any) -> tuple[str, Rows]:
    return "TipWorkspace: the tip's static workspace", [
        ("stack", f"{t.stack.name}, {t.stack.n_modules} modules"),
        ("map", f"{t.x.size} x {t.y.size} cells, x in [{_g(t.x[0])}, {_g(t.x[-1])}] m, "
                f"y in [{_g(t.y[0])}, {_g(t.y[-1])}] m"),
        ("area", f"{_g(t.area)} +- {_g(t.area_error, 2)} m^2"),
        ("reached cells", str(int(t.reached.sum()))),
        ("method", f"{t.method}, resolution {t.resolution}, {t.configurations} configurations"),
        ("seconds", _g(t.seconds, 3)),
    ]


def _stack_summary(s: Any) -> tuple[str, Rows]:
    j, t = s.joint, s.tip
    interval = "" if j.method == "grid" else f" [{_g(j.ci_low)}, {_g(j.ci_high)}]"
    return "StackWorkspaceSummary: static workspace of a stack", [
        ("stack", f"{j.stack.name}, {j.stack.n_modules} modules"),
        ("joint fraction", f"{_g(j.joint_fraction)}{interval} ({j.method}, resolution {j.resolution})"),
        ("tip area", f"{_g(t.area)} +- {_g(t.area_error, 2)} m^2 ({t.x.size} x {t.y.size} cells)"),
        ("seconds", f"{_g(j.seconds, 3)} (joint), {_g(t.seconds, 3)} (tip)"),
    ]


def _stack_statics(s: Any) -> tuple[str, Rows]:
    rows: Rows = [
        ("pose", f"theta {_vector(s.theta)} rad, phi {_vector(s.phi)} rad"),
        ("feasible", f"{s.feasible} (per module {tuple(bool(v) for v in s.module_feasible)})"),
    ]
    for k, t in enumerate(s.tensions[:_LIST]):
        rows.append((f"module {k + 1} tensions [N]", f"central {_g(t[0])}, left {_g(t[1])}, right {_g(t[2])}"
                                                    f" ({s.source[k]})"))
    if len(s.tensions) > _LIST:
        rows.append(("...", f"and {len(s.tensions) - _LIST} more modules"))
    module, cable = s.limiting
    rows.append(("limiting", f"module {module}, {cable} cable"))
    return "StackStatics: statics of one stack pose", rows


def _stack_equilibrium(e: Any) -> tuple[str, Rows]:
    tip = e.q[-1]
    return "StackEquilibrium: one equilibrium of a stack", [
        ("modules", str(e.n_modules)),
        ("tip", f"({_g(tip[0])}, {_g(tip[1])}) m, orientation {_g(tip[2])} rad"),
        ("stable", f"{bool(e.stable)} (force control: {bool(e.stable_force_control)})"),
        ("K_tip eigenvalues", f"{_g(e.k_tip_min)}, {_g(e.k_tip_max)} N/m"),
        ("residual", _g(e.residual, 3)),
    ]


def _of_module(k: int) -> str:
    return f" of module {k}" if k else ""


def _stack_modulation(m: Any) -> tuple[str, Rows]:
    rows: Rows = [
        ("status", m.status + ("" if m.status == "ok" else f": {m.reason}")),
        ("ratios, delta", f"{_vector(m.ratios)}, {_g(m.delta)} m"),
    ]
    if m.status == "ok":
        rows += [
            ("F_lo", f"{_g(m.f_lo)} N (limit: {m.f_lo_limit}{_of_module(m.f_lo_module)})"),
            ("F_max", f"{_g(m.f_max)} N (limit: {m.f_max_limit}{_of_module(m.f_max_module)})"),
            ("K_tip min", f"{_g(m.k_tip_min_lo)} -> {_g(m.k_tip_min_max)} N/m"),
            ("K_tip max", f"{_g(m.k_tip_max_lo)} -> {_g(m.k_tip_max_max)} N/m"),
            ("tip range", f"{_g(m.tip_range)} (K_tip min at F_max / at F_lo)"),
            ("drift", f"{_g(m.drift)} m"),
        ]
    return "StackModulationResult", rows


_SUMMARIES: dict[str, Callable[[Any], tuple[str, Rows]]] = {
    "WorkspaceSummary": _workspace,
    "GridClassification": _grid,
    "CartesianWorkspace": _cartesian,
    "Regions": _regions,
    "Component": _component,
    "CurveSet": _curves,
    "Polyline": _polyline,
    "ImplicitPolynomial": _polynomial,
    "ModulationResult": _modulation,
    "OptimiseResult": _optimise,
    "CapacityMap": _capacity,
    "CertifiedSummary": _certified,
    "CertifiedWorkspace": _certified_workspace,
    "PoseReport": _pose,
    "Equilibrium": _equilibrium,
    "RobustnessStudy": _robustness,
    "StackWorkspace": _stack_joint,
    "TipWorkspace": _stack_tip,
    "StackWorkspaceSummary": _stack_summary,
    "StackStatics": _stack_statics,
    "StackEquilibrium": _stack_equilibrium,
    "StackModulationResult": _stack_modulation,
}


def summary_lines(result: Any) -> tuple[str, Rows]:
    """The title and the ``(name, value)`` rows a result shows (at most :data:`MAX_LINES` - 1)."""
    title, rows = _SUMMARIES[type(result).__name__](result)
    design = getattr(result, "design", None)
    if design is not None and hasattr(design, "name") and design.name not in title:
        rows.insert(0, ("design", str(design.name)))
    return title, rows[: MAX_LINES - 1]


class Shown:
    """A short ``repr`` and an HTML table (see the module docstring)."""

    __slots__ = ()

    def __repr__(self) -> str:
        title, rows = summary_lines(self)
        width = max((len(k) for k, _ in rows), default=0)
        return "\n".join([f"<{title}>", *(f"  {k.ljust(width)}  {v}" for k, v in rows)])

    def _repr_html_(self) -> str:
        title, rows = summary_lines(self)
        body = "".join(f"<tr><th style='text-align:left'>{html.escape(k)}</th>"
                       f"<td style='text-align:left'>{html.escape(v)}</td></tr>" for k, v in rows)
        return f"<table><caption style='text-align:left'><b>{html.escape(title)}</b></caption>{body}</table>"


class Plotted(Shown):
    """:class:`Shown`, and ``plot(ax=None, **options)``: the result's figure on one axes."""

    __slots__ = ()

    def plot(self, ax: Any = None, **options: Any) -> Any:
        """Draw the result on ``ax`` (a new figure's axes when ``None``) and return the axes.

        ``options`` are those of the type's drawing function in
        :mod:`tdesign.plots.results` (for instance ``space="cartesian"``).
        """
        return drawer(type(self).__name__)(self, ax, **options)


#: The module whose import registers the drawing functions (:func:`register_drawer`).
PLOT_MODULE = "tdesign.plots.results"

Draw = Callable[..., Any]
_D = TypeVar("_D", bound=Draw)
#: ``plot(result, ax, **options) -> axes`` per result type name, filled by :data:`PLOT_MODULE`.
_DRAWERS: dict[str, Draw] = {}


def register_drawer(type_name: str) -> Callable[[_D], _D]:
    """Decorator: ``plot(result, ax, **options)`` draws results of the type named ``type_name``."""

    def register(plot: _D) -> _D:
        _DRAWERS[type_name] = plot
        return plot

    return register


def drawer(type_name: str) -> Draw:
    """The registered drawing function of a result type (importing :data:`PLOT_MODULE` once).

    Raises
    ------
    TypeError
        The type has no figure.
    """
    if type_name not in _DRAWERS:
        importlib.import_module(PLOT_MODULE)
    try:
        return _DRAWERS[type_name]
    except KeyError:
        raise TypeError(f"{type_name} has no figure") from None
