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

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from tdesign.design import BUILTIN_DESIGNS, Design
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
_UNITS = {"x": "m", "y": "m", "k1": "N/m", "k2": "N/m", "k3": "N m"}


def _fmt(value: float) -> str:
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

    d = design or BUILTIN_DESIGNS["fig5"]
    out = {}
    for forces in PAPER_SECTION5:
        found = [e for e in equilibria(d, *forces) if e.narrow and e.stable]
        if not found:
            raise RuntimeError(f"no narrow stable equilibrium of {d.name} under {forces} N")
        out[forces] = found[0]
    return out


def section5_rows(design: Design | None = None) -> list[dict[str, Any]]:
    """One record per force set and quantity: paper, computed, difference, tolerance, pass."""
    eqs = section5_equilibria(design)
    rows: list[dict[str, Any]] = []
    for forces, paper in PAPER_SECTION5.items():
        e = eqs[forces]
        computed = {"x": e.x, "y": e.y, "k1": float(e.k[0]), "k2": float(e.k[1]),
                    "k3": float(e.k[2])}
        for quantity, ref in paper.items():
            ours = computed[quantity]
            kind, tol = SECTION5_TOLERANCE[quantity]
            diff = ours - ref
            rel = diff / ref
            ok = abs(rel) <= tol if kind == "rel" else abs(diff) <= tol
            rows.append({
                "t_left": forces[0], "t_right": forces[1], "quantity": quantity,
                "unit": _UNITS[quantity], "paper": ref, "computed": ours, "difference": diff,
                "relative_difference": rel, "tolerance": f"{kind} {tol:g}", "pass": bool(ok),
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
    from tdesign.metrics import narrow_extent
    from tdesign.workspace import summarize

    rows = []
    for name in names:
        d = BUILTIN_DESIGNS[name]
        s = summarize(d, grid)
        data = s.to_dict()
        g = s.grid
        span, width = narrow_extent(g.feasible & g.antagonistic)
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
        _fmt(dev), "abs 1e-12 m", bool(serial) and dev <= 1e-12,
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


def _section5_regions(fig1a: Design, fig5: Design, grid1: Any, grid: int) -> list[Claim]:
    from scipy import ndimage

    from tdesign.lp import feasibility
    from tdesign.statics import hadamard_ratio, wrench_matrix
    from tdesign.workspace import CONDITION_THRESHOLD, cartesian_workspace, components

    out = []
    comps = components(grid1)
    total = float(grid1.feasible.sum() * grid1.cell_area)
    big = comps[0]
    wraps = big.theta_range[1] > math.pi or big.phi_range[1] > math.pi
    share = big.area_rad2 / total
    major = [c for c in comps if c.area_rad2 >= 0.01 * total]
    out.append(Claim(
        "5", "fig1a static workspace: components above 1 % of its area (regions); "
        "share of the largest; it crosses a seam",
        "one large region (opposite sides of Fig 3a joined) and two narrow regions",
        f"{len(major)} ({' '.join(c.region for c in major)}); largest {_fmt(share)}; "
        f"crosses a seam: {wraps}",
        "3 regions, largest >= 0.9, wraps", len(major) == 3 and share >= 0.9 and wraps
        and [c.region for c in major[1:]] == ["narrow", "narrow"],
    ))
    # The two largest narrow regions both reach the pose (0, -pi/2) (to a few cells: they
    # taper to zero width there, so no cell centre sits on it).
    narrow = grid1.feasible & grid1.antagonistic
    labels, _ = ndimage.label(narrow)
    sizes = np.bincount(labels.ravel())[1:]
    largest = np.argsort(-sizes, kind="stable")[:2] + 1
    cell = 2.0 * math.pi / grid1.n
    gaps = []
    for lab in largest:
        i, j = np.nonzero(labels == lab)
        d = _torus_distance((np.array([0.0]), np.array([-math.pi / 2])),
                            (grid1.theta[i], grid1.phi[j]))
        gaps.append(float(d[0]) / cell)
    ok = len(gaps) == 2 and max(gaps) <= 3.0
    out.append(Claim(
        "5", "fig1a: distance from (theta, phi) = (0, -pi/2) to the two largest narrow "
        "regions [cells]",
        "two narrow regions converge at a single point, theta = 0, phi = -pi/2",
        ", ".join(_fmt(g) for g in gaps), "<= 3 cells", ok,
    ))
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
        f"{_fmt(ratio)}; {_fmt(residual)}; LP feasible: {lp_ok}",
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
    from tdesign.geometry import is_antagonistic
    from tdesign.workspace import classify_poses

    eqs = section5_equilibria(fig5)
    out = []
    for row in section5_rows(fig5):
        forces = (row["t_left"], row["t_right"])
        out.append(Claim(
            "5", f"fig5 {row['quantity']} [{row['unit']}] under ({forces[0]:g} N, "
            f"{forces[1]:g} N)", _fmt(row["paper"]), _fmt(row["computed"]), row["tolerance"],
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
        rigid_ok = bool(classify_poses(fig5, pose_t, pose_p)[0]) and bool(
            is_antagonistic(fig5, pose_t, pose_p)[0])
        inside.append(rigid_ok and e.admissible(fig5) and e.narrow and e.stable)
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
        lambda: _section5_regions(fig1a, fig5, grid1, grid),
        lambda: _section5_stiffness(fig5),
    ]
    return [c.to_dict() for step in steps for c in step()]
