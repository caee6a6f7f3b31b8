"""The paper's claims, checked: the rows of the report's tables (paper §3-5).

Each function computes one table of ``reports/tables/`` as a list of flat records
(plain ``str``, ``int``, ``float`` and ``bool``), deterministically: no timings, no
random numbers. Numbers meant for reading are formatted here (``%.7g``) so that the
CSV bytes do not depend on how a float prints.

:func:`reproduction_rows` returns one record per claim with the paper's value or
statement, ours, the tolerance and ``pass``; ``tests/test_report.py`` asserts that
every row passes (on coarser grids, same logic). Nothing here writes files or plots.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from tdesign.design import BUILTIN_DESIGNS, Design
from tdesign.digits import format_residual
from tdesign.geometry import FloatArray

__all__ = [
    "PAPER_SECTION5",
    "Claim",
    "eq3",
    "eq4",
    "polynomial_rows",
    "reproduction_rows",
    "section5_equilibria",
    "section5_rows",
    "workspace_metric_rows",
]

#: The paper's §5 table: forces (left, right) [N] -> x, y [m], k1, k2 [N/m], k3.
PAPER_SECTION5: dict[tuple[float, float], dict[str, float]] = {
    (20.0, 10.0): {"x": 0.02263, "y": 0.10486, "k1": 1.27567e6, "k2": 3323.0, "k3": 25.0},
    (100.0, 50.0): {"x": 0.02309, "y": 0.10454, "k1": 1.27567e6, "k2": 16279.0, "k3": 21.0},
}

#: Tolerances of the §5 comparison: (kind, value). Positions to 2e-5 m and stiffness to
#: 0.1 % (the model, in the docs); k3 is printed as an integer, so half a unit of its last digit.
SECTION5_TOLERANCE: dict[str, tuple[str, float]] = {
    "x": ("abs", 2e-5),
    "y": ("abs", 2e-5),
    "k1": ("rel", 1e-3),
    "k2": ("rel", 1e-3),
    "k3": ("abs", 0.5),
}
_UNITS = {"x": "m", "y": "m", "k1": "N/m", "k2": "N/m", "k3": "N m", "kp_max": "N/m",
          "kp_min": "N/m", "k_perp": "N/m", "k_theta": "N m/rad"}

#: The stiffness felt at P of the fig5 design under the §5 forces, from the model guide's
#: independent implementation (not in the paper): ``K_P`` eigenvalues, ``k_perp`` [N/m],
#: ``k_theta`` [N m/rad].
MODEL_STIFFNESS_AT_P: dict[tuple[float, float], dict[str, float]] = {
    (20.0, 10.0): {"kp_max": 185838.0, "kp_min": 2386.0, "k_perp": 2396.2, "k_theta": 25.149},
    (100.0, 50.0): {"kp_max": 321096.0, "kp_min": 4997.0, "k_perp": 5133.4, "k_theta": 21.524},
}
#: Tolerance of the stiffness at P: half a unit of the last printed digit, relative to the
#: smallest value (2386 N/m printed to 1 N/m): 5e-4 relative covers every entry.
MODEL_STIFFNESS_TOLERANCE = ("rel", 5e-4)

#: Narrow share of the torus of the independent implementation, by design and grid.
MODEL_NARROW_SHARE: dict[str, dict[int, float]] = {
    "fig1a": {600: 0.00299, 1200: 0.00303, 2000: 0.00302},
    "fig5": {600: 0.00448, 1200: 0.00448, 2000: 0.00444},
}

#: Grids of the region claims: the narrow bands are a few cells wide at 600, so coarser
#: grids do not resolve them.
REGION_CLAIM_GRIDS: tuple[int, ...] = (600, 1200)

#: Modulation of fig5 at r = 2, delta = 1 mm (independent implementation).
MODEL_MODULATION_FIG5: dict[str, float | str] = {
    "f_lo": 12.3578, "f_lo_limit": "drift", "f_max": 133.014, "f_max_limit": "t_central",
    "k_perp_lo": 1668.16, "k_perp_max": 5272.72, "modulation_range": 3.1608,
    "modulation_range_eig": 10.3999,
}


def _fmt(value: float) -> str:
    """7 significant digits: a claim's value beside a reference of 3-6 digits (a residual,
    whose digits are round-off, goes through :func:`tdesign.digits.format_residual`)."""
    return f"{value:.7g}"


# --------------------------------------------------------------------------------------
# §5 stiffness table


def section5_equilibria(design: Design | None = None) -> dict[tuple[float, float], Any]:
    """The narrow stable elastic equilibrium of the fig5 design under each §5 force set.

    Returns
    -------
    dict
        ``(t_left, t_right) -> Equilibrium`` (:class:`tdesign.kinetostatics.Equilibrium`).

    Raises
    ------
    RuntimeError
        If no narrow stable equilibrium exists for a force set.
    """
    from tdesign.kinetostatics import equilibria
    from tdesign.regions import NARROW
    from tdesign.workspace import design_regions

    d = design or BUILTIN_DESIGNS["fig5"]
    regions = design_regions(d)[1]
    out = {}
    for forces in PAPER_SECTION5:
        found = [e for e in equilibria(d, *forces)
                 if e.stable and regions.region_of(e.theta, e.phi, True) == NARROW]
        if not found:
            raise RuntimeError(f"no narrow stable equilibrium of {d.name} under {forces} N")
        out[forces] = found[0]
    return out


def section5_rows(design: Design | None = None) -> list[dict[str, Any]]:
    """One record per force set and quantity: reference, computed, difference, tolerance, pass.

    The paper's table (pose and the eigenvalues of ``K``, ``source == "paper"``) and,
    beside it, the stiffness felt at P against the model guide's independent values
    (``source == "model"``).
    """
    eqs = section5_equilibria(design)
    rows: list[dict[str, Any]] = []
    for forces, paper in PAPER_SECTION5.items():
        e = eqs[forces]
        computed = {"x": e.x, "y": e.y, "k1": float(e.k[0]), "k2": float(e.k[1]),
                    "k3": float(e.k[2]), "kp_max": e.kp_max, "kp_min": e.kp_min,
                    "k_perp": e.k_perp, "k_theta": e.k_theta}
        refs = [("paper", q, v, SECTION5_TOLERANCE[q]) for q, v in paper.items()]
        refs += [("model", q, v, MODEL_STIFFNESS_TOLERANCE)
                 for q, v in MODEL_STIFFNESS_AT_P[forces].items()]
        for source, quantity, ref, (kind, tol) in refs:
            ours = computed[quantity]
            diff = ours - ref
            rel = diff / ref
            ok = abs(rel) <= tol if kind == "rel" else abs(diff) <= tol
            rows.append({
                "t_left": forces[0], "t_right": forces[1], "source": source,
                "quantity": quantity, "unit": _UNITS[quantity], "reference": ref,
                "computed": ours, "difference": diff, "relative_difference": rel,
                "tolerance": f"{kind} {tol:g}", "pass": bool(ok),
            })
    return rows


# --------------------------------------------------------------------------------------
# workspace metrics and polynomials


def workspace_metric_rows(
    names: tuple[str, ...] = ("fig1a", "fig5"), grid: int = 1200
) -> list[dict[str, Any]]:
    """Workspace figures of the built-in designs, one record per design.

    Joint fractions and areas [rad^2], Cartesian areas [m^2], component counts (all, and
    those above 1 % of the workspace), and the extent of the narrow region [rad].
    """
    from tdesign.regions import narrow_extent
    from tdesign.workspace import summarize

    rows = []
    for name in names:
        d = BUILTIN_DESIGNS[name]
        s = summarize(d, grid)
        data = s.to_dict()
        span, width = narrow_extent(s.regions.narrow)
        total = data["joint_area_rad2"]
        major = [c for c in s.components if c.area_rad2 >= 0.01 * total]
        narrow_y = s.cartesian.y[np.nonzero(s.cartesian.narrow)[1]]
        rows.append({
            "design": name,
            "grid": grid,
            "joint_fraction": data["joint_fraction"],
            "joint_area_rad2": total,
            "narrow_joint_fraction": data["narrow_joint_fraction"],
            "narrow_joint_area_rad2": data["narrow_joint_area_rad2"],
            "narrow_antagonistic_share": data["narrow_antagonistic_share"],
            "n_indeterminate_poses": len(data["indeterminate_poses"]),
            "suspended_joint_area_rad2": data["suspended_joint_area_rad2"],
            "cartesian_area_m2": data["cartesian_area_m2"],
            "narrow_cartesian_area_m2": data["narrow_cartesian_area_m2"],
            "suspended_cartesian_area_m2": data["suspended_cartesian_area_m2"],
            "n_components": data["n_components"],
            "n_major_components": len(major),
            "major_regions": " ".join(c.region for c in major),
            "largest_component_share": s.components[0].area_rad2 / total,
            "n_narrow_components": data["n_narrow_components"],
            "narrow_theta_span_rad": span,
            "narrow_mean_width_rad": width,
            "narrow_y_min_m": float(narrow_y.min()) if narrow_y.size else 0.0,
            "narrow_y_max_m": float(narrow_y.max()) if narrow_y.size else 0.0,
            "lp_poses": data["lp_poses"],
        })
    return rows


def polynomial_rows(names: tuple[str, ...] = ("fig1a", "fig5")) -> list[dict[str, Any]]:
    """Exact Cartesian polynomials of every curve of the built-in designs, factored.

    One record per design and curve: factor degrees and multiplicities (``+``-joined,
    by increasing degree), total degree, degree in ``u = tan(theta/2)`` and whether a
    square root was squared (the zero set then holds the mirror curve ``t_i = -bound``).
    """
    from tdesign.algebra import CURVE_KINDS, implicit_polynomial

    rows = []
    for name in names:
        d = BUILTIN_DESIGNS[name]
        for curve in CURVE_KINDS:
            p = implicit_polynomial(d, curve)
            rows.append({
                "design": name,
                "curve": curve,
                "factor_degrees": "+".join(str(f.degree) for f in p.factors),
                "multiplicities": "+".join(str(f.multiplicity) for f in p.factors),
                "degree": p.degree,
                "n_terms": "+".join(str(len(f.poly.terms())) for f in p.factors),
                "degree_in_u": p.degree_in_u,
                "squared": p.squared,
            })
    return rows


# --------------------------------------------------------------------------------------
# the paper's Eq 3 and Eq 4


def eq3(design: Design) -> Any:
    """The paper's Eq 3 (parallel cable lines, congruent triangles) as a sympy expression."""
    from tdesign.algebra import X, Y, rational

    h, l0 = rational(design.h0), rational(design.l0)
    x, y = X, Y
    return (y**4 - 4 * y**3 * h + (4 * h**2 - l0**2 + 2 * x**2) * y**2 - 4 * x**2 * y * h
            + x**4 - x**2 * l0**2)


def eq4(design: Design) -> Any:
    """The paper's Eq 4 (congruent triangles), with the erratum given in the docs (the model), in sympy."""
    import sympy as sp

    from tdesign.algebra import X, Y, rational

    h, b, l0 = rational(design.h0), rational(design.b0), rational(design.l0)
    x, y = X, Y
    half = sp.Rational(1, 2)
    r = -(l0**2) + x**2 + y**2
    return (
        (-256 * l0**2 + 256 * y**2) * h**8
        - 256 * y * (-3 * l0**2 + x**2 + 3 * y**2) * h**7
        + (960 * y**4 + (128 * b**2 - 1088 * l0**2 + 512 * x**2) * y**2 - 128 * b**2 * l0**2
           + 64 * x**4 + 64 * x**2 * l0**2 + 128 * l0**4) * h**6
        - 64 * (9 * y**4 + (5 * b**2 - 12 * l0**2 + 10 * x**2) * y**2
                + (-5 * l0**2 + x**2) * b**2 + x**4 - 4 * x**2 * l0**2 + 3 * l0**4) * y * h**5
        + (144 * y**6 + (320 * b**2 - 240 * l0**2 + 304 * x**2) * y**4
           + (16 * b**4 + (-384 * l0**2 + 160 * x**2) * b**2 + 176 * x**4
              - 224 * x**2 * l0**2 + 112 * l0**4) * y**2
           + 16 * (x - l0) * (x + l0) * (b**4 + (-4 * l0**2 - 2 * x**2) * b**2
                                         + (l0**2 + x**2) ** 2)) * h**4
        - 32 * (b**2 + x**2 * half + 9 * y**2 * half - 5 * l0**2 * half) * b**2 * y * r * h**3
        + 8 * b**2 * r * (3 * y**4 + (3 * b**2 - 4 * l0**2 + 2 * x**2) * y**2
                          + (-(l0**2) + x**2) * b**2 - x**4 + l0**4) * h**2
        - 8 * b**4 * y * r**2 * h
        + b**4 * r**3
    )


def _normalised(expr: Any) -> Any:
    """Integer, content-free, positive-leading-coefficient form of a polynomial in x, y."""
    import sympy as sp

    from tdesign.algebra import X, Y

    p = sp.Poly(sp.expand(expr), X, Y, domain="QQ")
    _, p = p.clear_denoms(convert=True)
    p = p.primitive()[1]
    return -p if p.LC() < 0 else p


def _proportional(a: Any, b: Any) -> bool:
    """True when two polynomials in x, y differ by a nonzero rational factor only."""
    return bool(_normalised(a) == _normalised(b))


# --------------------------------------------------------------------------------------
# reproduction rows


@dataclass(frozen=True)
class Claim:
    """One checked claim of the paper: what it says, what we get, and whether they agree."""

    section: str
    quantity: str
    paper: str
    ours: str
    tolerance: str
    passed: bool

    def to_dict(self) -> dict[str, Any]:
        """The CSV record (``pass`` as the column name)."""
        return {"section": self.section, "quantity": self.quantity, "paper": self.paper,
                "ours": self.ours, "tolerance": self.tolerance, "pass": self.passed}


def _torus_distance(
    points: tuple[FloatArray, FloatArray], to: tuple[FloatArray, FloatArray]
) -> FloatArray:
    """Distance on the torus from each point to the nearest of ``to`` [rad]."""
    from scipy.spatial import cKDTree

    two_pi = 2.0 * math.pi

    def wrap(t: FloatArray, p: FloatArray) -> FloatArray:
        out = np.stack([np.mod(t + math.pi, two_pi), np.mod(p + math.pi, two_pi)], axis=1)
        return np.asarray(np.minimum(out, np.nextafter(two_pi, 0.0)))

    tree = cKDTree(wrap(*to), boxsize=two_pi)
    dist, _ = tree.query(wrap(*points))
    return np.asarray(dist)


def _joined(curves: Any, kinds: tuple[str, ...], flag: bool | None = None) -> tuple[
    FloatArray, FloatArray
]:
    th = [p.theta for k in kinds for p in curves.by_kind(k)
          if flag is None or p.bounds_workspace == flag]
    ph = [p.phi for k in kinds for p in curves.by_kind(k)
          if flag is None or p.bounds_workspace == flag]
    if not th:
        return np.empty(0), np.empty(0)
    return np.concatenate(th), np.concatenate(ph)


def _section3(fig1a: Design, fig5: Design, curves1: Any, grid: int) -> list[Claim]:
    from tdesign.algebra import implicit_polynomial
    from tdesign.geometry import forward
    from tdesign.statics import det_w, eq2

    out = []
    p1 = implicit_polynomial(fig1a, "parallel")
    f1 = [(f.degree, f.multiplicity) for f in p1.factors]
    out.append(Claim(
        "3", "fig1a parallel singularity in (x, y): factors (degree x multiplicity)",
        "one irreducible polynomial of degree 10",
        " + ".join(f"{d}x{m}" for d, m in f1), "exact", f1 == [(10, 1)],
    ))
    p5 = implicit_polynomial(fig5, "parallel")
    f5 = [(f.degree, f.multiplicity) for f in p5.factors]
    out.append(Claim(
        "3", "fig5 (congruent) parallel singularity in (x, y): factors",
        "two factors, degree 4 (Eq 3) and degree 6 (Eq 4)",
        " + ".join(f"{d}x{m}" for d, m in f5), "exact", f5 == [(4, 1), (6, 1)],
    ))
    by_degree = {f.degree: f.poly.as_expr() for f in p5.factors}
    for degree, eq, label in ((4, eq3, "Eq 3"), (6, eq4, "Eq 4")):
        ok = degree in by_degree and _proportional(by_degree[degree], eq(fig5))
        out.append(Claim(
            "3", f"fig5 degree-{degree} factor against the paper's {label}",
            f"{label} (with b = b0 = b1, h = h0 = h1)",
            "proportional (equal up to a rational factor)" if ok else "not proportional",
            "exact (rational arithmetic)", ok,
        ))
    axis = -math.pi + (np.arange(grid) + 0.5) * (2.0 * math.pi / grid)
    th, ph = np.meshgrid(axis, axis, indexing="ij")
    a, b = np.sign(eq2(fig1a, th, ph)), np.sign(det_w(fig1a, th, ph))
    both = (a != 0) & (b != 0)
    agree = float(np.mean(a[both] == b[both]))
    out.append(Claim(
        "3", f"fig1a sign of Eq 2 equals sign of det W ({grid}x{grid} grid)",
        "Eq 2 is the parallel singularity condition",
        f"fraction of poses with equal signs {_fmt(agree)}", "= 1", agree == 1.0,
    ))
    serial = curves1.by_kind("serial")
    radii = np.array([abs(fig1a.l0 - fig1a.h1), fig1a.l0 + fig1a.h1])
    dev = 0.0
    for pl in serial:
        p = forward(fig1a, pl.theta, pl.phi)
        r = np.hypot(p[:, 0], p[:, 1] - fig1a.h0)
        dev = max(dev, float(np.min(np.abs(r[:, None] - radii[None, :]), axis=1).max()))
    out.append(Claim(
        "3", "fig1a serial singularities phi = theta +- pi/2 in (x, y): max distance "
        "from the circles about C0 [m]",
        "two circles about C0 of radii |l0 - h1| and l0 + h1",
        format_residual(dev, 1e-12), "abs 1e-12 m", bool(serial) and dev <= 1e-12,
    ))
    return out


def _section4(fig1a: Design, curves1: Any, grid: Any) -> list[Claim]:
    out = []
    par_bound = [p for p in curves1.by_kind("parallel") if p.bounds_workspace]
    length = sum(float(np.hypot(np.diff(p.theta), np.diff(p.phi)).sum()) for p in par_bound)
    out.append(Claim(
        "4", "fig1a length of parallel singularity that bounds the static workspace [rad]",
        "parallel singularities contribute to the static workspace boundary",
        _fmt(length), "> 0", length > 0.0,
    ))
    par = _joined(curves1, ("parallel",))
    tmax = _joined(curves1, ("t_central_max", "t_left_max", "t_right_max"))
    dist = _torus_distance(tmax, par)
    p95 = float(np.percentile(dist, 95.0))
    out.append(Claim(
        "4", "fig1a t_i = t_max = 100 N curves: 95th percentile of the distance to the "
        "parallel singularity in (theta, phi) [rad]",
        "the t_max curves are very close to the singularity curves",
        f"{_fmt(p95)} (max {_fmt(float(dist.max()))})", "<= 0.05 rad", p95 <= 0.05,
    ))
    # Fig 4, the double check: the boundary of the scanned workspace lies on the curves.
    feasible = grid.feasible
    boundary = feasible & ~(
        np.roll(feasible, 1, 0) & np.roll(feasible, -1, 0)
        & np.roll(feasible, 1, 1) & np.roll(feasible, -1, 1)
    )
    i, j = np.nonzero(boundary)
    kinds = tuple(k for k in ("parallel", "t_central_min", "t_left_min", "t_right_min",
                              "t_central_max", "t_left_max", "t_right_max"))
    curve_pts = _joined(curves1, kinds, flag=True)
    cell = 2.0 * math.pi / grid.n
    d = _torus_distance((grid.theta[i], grid.phi[j]), curve_pts)
    share = float(np.mean(d <= 2.0 * cell))
    out.append(Claim(
        "4", f"fig1a scan (Fig 4, {grid.n}x{grid.n}): share of workspace boundary cells "
        "within 2 cells of a traced boundary curve",
        "scanning theta and phi gives the same static workspace as the boundary curves",
        _fmt(share), ">= 0.99", share >= 0.99,
    ))
    return out


def _region_claims(design: Design, grid: int) -> list[Claim]:
    """The paper's account of the regions of a design, checked on one grid."""
    from tdesign.regions import Q_STAR, torus_distance
    from tdesign.workspace import components, design_regions

    g, reg = design_regions(design, grid)
    comps = components(g, reg)
    total = float(g.feasible.sum() * g.cell_area)
    area = np.bincount(reg.components.ravel(), minlength=reg.n_components + 1) * g.cell_area
    major = {k for k in range(1, reg.n_components + 1) if area[k] >= 0.01 * total}
    narrow = sorted(reg.narrow_components)
    suspended = sorted(major - set(narrow))
    # suspended components joined where they touch at a point of Z (union-find)
    group = {k: k for k in suspended}

    def root(k: int) -> int:
        while group[k] != k:
            k = group[k]
        return k

    for _, touching in reg.contacts():
        ids = [k for k in touching if k in group]
        for a, b in itertools.pairwise(ids):
            group[root(b)] = root(a)
    roots = {root(k) for k in suspended}
    share = float(sum(area[k] for k in suspended) / total) if suspended else 0.0
    wraps = any(
        c.theta_range[1] > math.pi or c.phi_range[1] > math.pi
        for c in comps
        if c.region == "suspended" and c.area_rad2 >= 0.01 * total
    )
    out = [Claim(
        "5", f"{design.name} static workspace on a {grid} grid, cut at its {len(reg.poses)} "
        "indeterminate poses: suspended components above 1 % of its area (joined where they "
        "touch at a point of Z), their share, a seam crossed; narrow components (those "
        "reaching Q*)",
        "one large region (opposite sides of Fig 3a joined) and two narrow regions",
        f"{len(suspended)} suspended piece(s) forming {len(roots)} region(s), share "
        f"{_fmt(share)}, crosses a seam: {wraps}; {len(narrow)} narrow",
        "1 region, share >= 0.9, wraps; 2 narrow",
        len(roots) == 1 and share >= 0.9 and wraps and len(narrow) == 2,
    )]
    # both narrow components reach the cut disc of Q*
    th, ph = np.meshgrid(g.theta, g.phi, indexing="ij")
    dist = torus_distance(th, ph, *Q_STAR)
    gaps = [float(dist[reg.components == k].min()) for k in narrow]
    reach = reg.eps + 2.0 * (2.0 * math.pi / g.n)
    out.append(Claim(
        "5", f"{design.name} ({grid} grid): distance from Q* = (0, -pi/2) to each narrow "
        f"component [rad] (cut radius {_fmt(reg.eps)} rad)",
        "two narrow regions converge at a single point, theta = 0, phi = -pi/2",
        ", ".join(_fmt(v) for v in gaps), f"<= cut radius + 2 cells ({_fmt(reach)})",
        len(gaps) == 2 and max(gaps) <= reach,
    ))
    return out


def _model_claims(grids: tuple[int, ...]) -> list[Claim]:
    """The model guide's reference values of the regions and of the modulation of fig5."""
    from tdesign.modulation import modulation
    from tdesign.workspace import design_regions

    out = []
    for name, ref in MODEL_NARROW_SHARE.items():
        for n in sorted(set(grids) | set(ref)):
            if n not in ref:
                continue
            share = float(design_regions(BUILTIN_DESIGNS[name], n)[1].narrow.mean())
            out.append(Claim(
                "5", f"{name}: narrow share of the torus, grid {n} (model guide reference)",
                _fmt(ref[n]), _fmt(share), "rel 3e-3 (the reference's 3 digits)",
                abs(share / ref[n] - 1.0) <= 3e-3 or abs(share - ref[n]) <= 5e-6,
            ))
    r = modulation(BUILTIN_DESIGNS["fig5"])
    ours = r.to_dict()
    for key, ref_value in MODEL_MODULATION_FIG5.items():
        if isinstance(ref_value, str):
            out.append(Claim("5", f"fig5 modulation (r = 2, delta = 1 mm): {key}", ref_value,
                             str(ours[key]), "exact", ours[key] == ref_value))
        else:
            value = float(ours[key])
            out.append(Claim(
                "5", f"fig5 modulation (r = 2, delta = 1 mm): {key} (model guide reference)",
                _fmt(ref_value), _fmt(value), "rel 1e-4 (the reference's 6 digits)",
                abs(value / ref_value - 1.0) <= 1e-4,
            ))
    return out


def _section5_regions(fig1a: Design, fig5: Design, grids: tuple[int, ...], grid: int) -> list[Claim]:
    from tdesign.lp import feasibility
    from tdesign.statics import hadamard_ratio, wrench_matrix
    from tdesign.workspace import CONDITION_THRESHOLD, cartesian_workspace

    out = []
    for n in grids:
        out += _region_claims(fig1a, n)
    # fig5's singular pose theta = 0, phi = -pi/2: every t_l = t_r = (t_c - m g)/2 balances.
    th, ph = np.array([0.0]), np.array([-math.pi / 2])
    ratio = float(hadamard_ratio(fig5, th, ph)[0])
    mg = fig5.weight
    tcs = np.array([mg + 1.0, 50.0, 150.0, fig5.t_max])
    t = np.stack([tcs, (tcs - mg) / 2.0, (tcs - mg) / 2.0], axis=-1)
    w = wrench_matrix(fig5, th, ph)[0]
    wp = np.array([0.0, -mg, 0.0])
    residual = float(np.abs(t @ w.T + wp).max())
    lp_ok = bool(feasibility(fig5, th, ph).feasible[0])
    within = bool(np.all((t >= fig5.t_min) & (t <= fig5.t_max)))
    out.append(Claim(
        "5", "fig5 pose theta = 0, phi = -pi/2: conditioning |det W|/prod|w_i|; max balance "
        "residual of t_l = t_r = (t_c - m g)/2 for t_c = m g + 1, 50, 150, 200 N [N]; LP",
        "singular (all cables vertical), feasible with t_left = t_right = (t_central - m g)/2",
        f"{format_residual(ratio, CONDITION_THRESHOLD)}; {format_residual(residual, 1e-9)}; "
        f"LP feasible: {lp_ok}",
        f"conditioning < {CONDITION_THRESHOLD:g}, residual <= 1e-9 N",
        ratio < CONDITION_THRESHOLD and residual <= 1e-9 and lp_ok and within,
    ))
    cart = cartesian_workspace(fig5, grid)
    ys = cart.y[np.nonzero(cart.feasible)[1]]
    ny = cart.y[np.nonzero(cart.narrow)[1]]
    sy = cart.y[np.nonzero(cart.feasible & ~cart.narrow)[1]]
    ok = ny.size > 0 and float(ny.min()) > float(np.median(sy)) and float(ny.max()) >= float(
        np.percentile(ys, 99.0))
    out.append(Claim(
        "5", "fig5 (x, y): narrow region y range vs median y of the suspended region [m]",
        "a narrow workspace in the upper part, a wide one at the bottom",
        f"narrow y in [{_fmt(float(ny.min()))}, {_fmt(float(ny.max()))}], suspended median "
        f"{_fmt(float(np.median(sy)))}", "narrow above the median, reaching the top", ok,
    ))
    return out


def _section5_stiffness(fig5: Design) -> list[Claim]:
    from tdesign.regions import NARROW
    from tdesign.workspace import classify_poses, design_regions

    eqs = section5_equilibria(fig5)
    out = []
    for row in section5_rows(fig5):
        forces = (row["t_left"], row["t_right"])
        out.append(Claim(
            "5", f"fig5 {row['quantity']} [{row['unit']}] under ({forces[0]:g} N, "
            f"{forces[1]:g} N)" + (" (model guide reference)" if row["source"] == "model" else ""),
            _fmt(row["reference"]), _fmt(row["computed"]), row["tolerance"],
            row["pass"],
        ))
    lo, hi = eqs[(20.0, 10.0)], eqs[(100.0, 50.0)]
    pl, ph = PAPER_SECTION5[(20.0, 10.0)], PAPER_SECTION5[(100.0, 50.0)]
    paper_move = math.hypot(ph["x"] - pl["x"], ph["y"] - pl["y"])
    move = math.hypot(hi.x - lo.x, hi.y - lo.y)
    out.append(Claim(
        "5", "fig5 displacement between the two poses [m]", _fmt(paper_move), _fmt(move),
        "abs 3e-5 m", abs(move - paper_move) <= 3e-5,
    ))
    inside = []
    for e in (lo, hi):
        pose_t, pose_p = np.array([e.theta]), np.array([e.phi])
        rigid_ok = bool(classify_poses(fig5, pose_t, pose_p)[0])
        narrow = design_regions(fig5)[1].region_of(pose_t, pose_p, rigid_ok)[0] == NARROW
        inside.append(rigid_ok and e.admissible(fig5) and bool(narrow) and e.stable)
    out.append(Claim(
        "5", "fig5 both poses: stable, admissible tensions, and their angles in the narrow "
        "region of the static workspace (Fig 5)",
        "the poses shown in Fig 5 (upper, narrow region)", f"{inside[0]}, {inside[1]}",
        "exact", all(inside),
    ))
    k1r = float(hi.k[0] / lo.k[0])
    out.append(Claim(
        "5", "fig5 k1(100, 50) / k1(20, 10)", "remains almost unchanged (1.27567e6 both)",
        _fmt(k1r), "abs 1e-3", abs(k1r - 1.0) <= 1e-3,
    ))
    k2r = float(hi.k[1] / lo.k[1])
    paper_k2r = ph["k2"] / pl["k2"]
    out.append(Claim(
        "5", "fig5 k2(100, 50) / k2(20, 10)", f"almost multiplied by 5 ({_fmt(paper_k2r)})",
        _fmt(k2r), "rel 5e-3", abs(k2r / paper_k2r - 1.0) <= 5e-3,
    ))
    kp_ratio = hi.k_perp / lo.k_perp
    ref_ratio = (MODEL_STIFFNESS_AT_P[(100.0, 50.0)]["k_perp"]
                 / MODEL_STIFFNESS_AT_P[(20.0, 10.0)]["k_perp"])
    out.append(Claim(
        "5", "fig5 k_perp(100, 50) / k_perp(20, 10): the stiffness felt at P perpendicular to "
        "the central cable, rotation free (model guide; unit-independent)",
        f"{_fmt(ref_ratio)} (not the eigenvalue's 4.9)", _fmt(kp_ratio), "rel 1e-3",
        abs(kp_ratio / ref_ratio - 1.0) <= 1e-3,
    ))
    out.append(Claim(
        "5", "fig5 k3(100, 50) vs k3(20, 10)", "the rotational stiffness decreases slightly "
        "(25 -> 21)", f"{_fmt(float(lo.k[2]))} -> {_fmt(float(hi.k[2]))}",
        "decrease, ratio in [0.7, 1)", 0.7 <= float(hi.k[2] / lo.k[2]) < 1.0,
    ))
    return out


def reproduction_rows(grid: int = 1200, resolution: int = 720) -> list[dict[str, Any]]:
    """Every claim of the paper we check, one record each (``pass`` True when reproduced).

    Parameters
    ----------
    grid : int
        Cells per axis of the workspace grids.
    resolution : int
        Nodes per angle of the curve tracing.
    """
    from tdesign.curves import trace_curves
    from tdesign.workspace import classify_grid

    fig1a, fig5 = BUILTIN_DESIGNS["fig1a"], BUILTIN_DESIGNS["fig5"]
    curves1 = trace_curves(fig1a, resolution)
    grid1 = classify_grid(fig1a, grid)
    steps: list[Callable[[], list[Claim]]] = [
        lambda: _section3(fig1a, fig5, curves1, grid),
        lambda: _section4(fig1a, curves1, grid1),
        lambda: _section5_regions(fig1a, fig5, REGION_CLAIM_GRIDS, grid),
        lambda: _section5_stiffness(fig5),
        lambda: _model_claims((*REGION_CLAIM_GRIDS, 2000) if grid >= 1200 else REGION_CLAIM_GRIDS),
    ]
    return [c.to_dict() for step in steps for c in step()]
