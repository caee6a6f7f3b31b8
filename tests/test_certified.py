"""Certified workspace: enclosures hold the exact values, boxes agree with the LP, bounds hold."""

from __future__ import annotations

import json
import math
from fractions import Fraction

import mpmath
import numpy as np
import pytest
from typer.testing import CliRunner

from tdesign.certified import certified_workspace, grid_discretisation_error
from tdesign.certified.branch import INSIDE, OUTSIDE, certify
from tdesign.certified.enclosure import ParamBox, enclose, point_functions
from tdesign.certified.polygon import box_polygons, clip, polygon_area
from tdesign.certified.robust import param_box, parse_tolerances
from tdesign.design import BUILTIN_DESIGNS, Design, DesignError
from tdesign.lp import feasibility
from tdesign.statics import cramer_numerators
from tdesign.workspace import classify_grid

DESIGNS = [BUILTIN_DESIGNS["fig1a"], BUILTIN_DESIGNS["fig5"],
           Design(name="odd", b0=0.05, b1=0.03, h0=0.02, h1=0.045, l0=0.03, mass=0.2, t_min=1.0, t_max=40.0)]


def _exact_rows(design: Design, theta: float, phi: float) -> list[mpmath.mpf]:
    """The seven functions at the pose ``pi (theta, phi)`` in 50-digit arithmetic, from the
    normalised W (angles in units of pi, as the enclosures take them)."""
    mp = mpmath.mp
    th, ph = mp.mpf(theta) * mp.pi, mp.mpf(phi) * mp.pi
    f = {k: mp.mpf(getattr(design, k)) for k in ("b0", "b1", "h0", "h1", "l0", "mass", "t_min", "t_max", "g")}
    ct, st, cp, sp = mp.cos(th), mp.sin(th), mp.cos(ph), mp.sin(ph)
    c1 = (f["l0"] * cp, f["h0"] + f["l0"] * sp)
    p = (c1[0] - f["h1"] * st, c1[1] + f["h1"] * ct)
    a1 = (p[0] - f["b1"] / 2 * ct, p[1] - f["b1"] / 2 * st)
    b1 = (p[0] + f["b1"] / 2 * ct, p[1] + f["b1"] / 2 * st)
    fixed = [(0, f["h0"]), (-f["b0"] / 2, 0), (f["b0"] / 2, 0)]
    moving = [c1, a1, b1]
    cols, lengths = [], []
    for fx, mv in zip(fixed, moving, strict=True):
        v = (fx[0] - mv[0], fx[1] - mv[1])
        r = (mv[0] - p[0], mv[1] - p[1])
        length = mp.sqrt(v[0] ** 2 + v[1] ** 2)
        u = (v[0] / length, v[1] / length)
        cols.append([u[0], u[1], r[0] * u[1] - r[1] * u[0]])
        lengths.append(length)
    w = mp.matrix([[cols[j][i] for j in range(3)] for i in range(3)])
    b = mp.matrix([0, f["mass"] * f["g"], 0])
    det = mp.det(w)
    numer = []
    for i in range(3):
        wi = w.copy()
        for r in range(3):
            wi[r, i] = b[r]
        numer.append(mp.det(wi))
    scale = lengths[0] * lengths[1] * lengths[2]
    if design.t_min == 0.0:
        a_rows = [numer[i] * scale / lengths[i] for i in range(3)]
    else:
        a_rows = [(numer[i] - f["t_min"] * det) * scale for i in range(3)]
    return [det * scale, *a_rows, *[(numer[i] - f["t_max"] * det) * scale for i in range(3)]]


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: d.name)
def test_enclosures_hold_the_50_digit_values_at_random_points_of_random_boxes(design: Design) -> None:
    mpmath.mp.dps = 50
    rng = np.random.default_rng(7)
    n = 40
    size = 10.0 ** rng.uniform(-6, -1, n)  # in units of pi, as every box edge
    th0 = rng.uniform(-1, 1 - size)
    ph0 = rng.uniform(-1, 1 - size)
    enc = enclose(th0, th0 + size, ph0, ph0 + size, ParamBox.from_design(design))
    for k in range(n):
        a, b = rng.uniform(size=2)
        for theta, phi in [(th0[k], ph0[k]), (th0[k] + size[k], ph0[k] + size[k]),
                           (th0[k] + a * size[k], ph0[k] + b * size[k])]:
            exact = _exact_rows(design, float(theta), float(phi))
            for row in range(7):
                assert mpmath.mpf(enc.lo[row, k]) <= exact[row] <= mpmath.mpf(enc.hi[row, k]), (k, row)


def _rational_trig(u: Fraction) -> tuple[Fraction, Fraction]:
    return (1 - u * u) / (1 + u * u), 2 * u / (1 + u * u)


def test_enclosures_hold_exact_rational_values_of_det_and_numerators() -> None:
    # At cos/sin from a rational half-angle tangent, D = det V and Nt_i are exact rationals.
    design = BUILTIN_DESIGNS["fig1a"]
    f = {k: Fraction(getattr(design, k)) for k in ("b0", "b1", "h0", "h1", "l0", "mass", "g")}
    rng = np.random.default_rng(3)
    for _ in range(30):
        u_t = Fraction(int(rng.integers(-400, 400)), int(rng.integers(1, 300)))
        u_p = Fraction(int(rng.integers(-400, 400)), int(rng.integers(1, 300)))
        ct, st = _rational_trig(u_t)
        cp, sp = _rational_trig(u_p)
        theta, phi = 2 * math.atan(float(u_t)) / math.pi, 2 * math.atan(float(u_p)) / math.pi
        h = 10.0 ** rng.uniform(-5, -1)  # units of pi: far above the rounding of theta
        enc = enclose(np.array([theta - h]), np.array([theta + h]), np.array([phi - h]), np.array([phi + h]),
                      ParamBox.from_design(design))
        c1 = (f["l0"] * cp, f["h0"] + f["l0"] * sp)
        p = (c1[0] - f["h1"] * st, c1[1] + f["h1"] * ct)
        half = f["b1"] / 2
        moving = [c1, (p[0] - half * ct, p[1] - half * st), (p[0] + half * ct, p[1] + half * st)]
        fixed = [(Fraction(0), f["h0"]), (-f["b0"] / 2, Fraction(0)), (f["b0"] / 2, Fraction(0))]
        cols = []
        for fx, mv in zip(fixed, moving, strict=True):
            v = (fx[0] - mv[0], fx[1] - mv[1])
            r = (mv[0] - p[0], mv[1] - p[1])
            cols.append((v[0], v[1], r[0] * v[1] - r[1] * v[0]))

        def det3(c: list[tuple[Fraction, Fraction, Fraction]]) -> Fraction:
            (a, b, cc), (d, e, ff), (g, hh, i) = c
            return a * (e * i - ff * hh) - d * (b * i - cc * hh) + g * (b * ff - cc * e)

        load = (Fraction(0), f["mass"] * f["g"], Fraction(0))
        values = [det3(cols)] + [det3([load if j == i else cols[j] for j in range(3)]) for i in range(3)]
        for row, value in enumerate(values):
            assert Fraction(enc.lo[row, 0]) <= value <= Fraction(enc.hi[row, 0])


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: d.name)
def test_point_functions_are_det_w_and_numerators_times_the_cable_lengths(design: Design) -> None:
    from tdesign.geometry import cable_vectors

    rng = np.random.default_rng(1)
    th, ph = rng.uniform(-np.pi, np.pi, 50), rng.uniform(-np.pi, np.pi, 50)
    rows = point_functions(design, th / np.pi, ph / np.pi)
    numer, det = cramer_numerators(design, th, ph)
    v, _ = cable_vectors(design, th, ph)
    lengths = np.linalg.norm(v, axis=-1)
    scale = lengths.prod(axis=-1)
    np.testing.assert_allclose(rows[0], det * scale, rtol=1e-9, atol=1e-18)
    b = (numer - design.t_max * det[:, None]) * scale[:, None]
    np.testing.assert_allclose(rows[4:].T, b, rtol=1e-8, atol=1e-15)


def test_affine_error_shrinks_quadratically_with_the_box() -> None:
    design = BUILTIN_DESIGNS["fig1a"]
    rng = np.random.default_rng(5)
    c = rng.uniform(-0.95, 0.95, (2, 200))
    errors = []
    for h in (3e-3, 1.5e-3):
        enc = enclose(c[0] - h, c[0] + h, c[1] - h, c[1] + h, ParamBox.from_design(design))
        errors.append(enc.error)
    ratio = np.median(errors[1] / errors[0], axis=1)
    assert np.all((ratio > 0.2) & (ratio < 0.3))


def test_clipped_polygon_area_matches_a_fine_count() -> None:
    rng = np.random.default_rng(2)
    n = 60
    u, v, count = box_polygons(np.ones(n), np.ones(n), 8)
    lines = [(rng.normal(size=n), rng.normal(size=n), rng.normal(size=n) * 0.7) for _ in range(4)]
    for a, b, k in lines:
        u, v, count = clip(u, v, count, a, b, k)
    area = polygon_area(u, v, count)
    m = 400
    g = -1 + (np.arange(m) + 0.5) * (2 / m)
    gu, gv = np.meshgrid(g, g, indexing="ij")
    inside = np.ones((n, m, m), dtype=bool)
    for a, b, k in lines:
        inside &= a[:, None, None] * gu + b[:, None, None] * gv + k[:, None, None] >= 0
    np.testing.assert_allclose(area, inside.mean(axis=(1, 2)) * 4, atol=0.02)


@pytest.fixture(scope="module")
def fig1a_certified() -> object:
    return certify(ParamBox.from_design(BUILTIN_DESIGNS["fig1a"]), precision=3e-3)


def test_poses_in_inner_boxes_are_feasible_and_in_outside_boxes_infeasible_by_the_lp(fig1a_certified: object) -> None:
    design = BUILTIN_DESIGNS["fig1a"]
    boxes = fig1a_certified.boxes  # type: ignore[attr-defined]
    rng = np.random.default_rng(11)
    t0, t1, p0, p1 = boxes.edges()
    for status, expect in ((INSIDE, True), (OUTSIDE, False)):
        idx = rng.choice(np.flatnonzero(boxes.status == status), 600)
        th = t0[idx] + (t1[idx] - t0[idx]) * rng.uniform(size=idx.size)
        ph = p0[idx] + (p1[idx] - p0[idx]) * rng.uniform(size=idx.size)
        assert np.all(feasibility(design, th, ph).feasible == expect)
    # and uniform poses: every one in an inside box is feasible, every one in an outside box is not
    th, ph = rng.uniform(-np.pi, np.pi, 1500), rng.uniform(-np.pi, np.pi, 1500)
    where = boxes.contains(th, ph)
    assert np.all(where >= 0)
    lp = feasibility(design, th, ph).feasible
    status = boxes.status[where]
    assert np.all(lp[status == INSIDE])
    assert not np.any(lp[status == OUTSIDE])


def test_the_bounds_reach_the_target_gap_and_hold_the_grid_estimates(fig1a_certified: object) -> None:
    work = fig1a_certified
    assert work.relative_gap <= 3e-3  # type: ignore[attr-defined]
    for n in (1200, 2000):
        grid = classify_grid(BUILTIN_DESIGNS["fig1a"], n)
        area = grid.feasible.sum() * grid.cell_area
        err = grid_discretisation_error(grid.feasible, grid.cell_area)
        assert work.inner_rad2 - err <= area <= work.outer_rad2 + err  # type: ignore[attr-defined]
        assert err < 0.05 * area


def test_narrow_bounds_hold_the_reference_narrow_share() -> None:
    # MODEL.md's independent reference: fig1a narrow share 0.00302 of the torus at grid 2000.
    summary = certified_workspace(BUILTIN_DESIGNS["fig1a"], precision=1e-3)
    torus = 4 * np.pi**2
    assert summary.narrow.inner_rad2 <= 0.00302 * torus <= summary.narrow.outer_rad2
    assert summary.narrow.outer_rad2 - summary.narrow.inner_rad2 < 0.04 * summary.narrow.inner_rad2
    # the cut is at the certified indeterminate poses: eight, proven, in boxes of 1e-10 rad
    assert summary.indeterminate.count == 8
    assert summary.indeterminate.proven
    assert summary.to_dict()["indeterminate"]["max_box_width_rad"] <= 1e-10


def test_zero_tolerances_give_the_plain_certification() -> None:
    design = BUILTIN_DESIGNS["fig5"]
    plain = certify(ParamBox.from_design(design), precision=1e-2)
    zero = certify(param_box(design, dict.fromkeys(("b0", "b1", "h0", "h1", "l0"), 0.0)), precision=1e-2)
    assert (zero.inner_rad2, zero.outer_rad2) == (plain.inner_rad2, plain.outer_rad2)


def test_robust_bounds_bracket_the_plain_ones_and_every_corner_design() -> None:
    design = BUILTIN_DESIGNS["fig1a"]
    plain = certify(ParamBox.from_design(design), precision=1e-2, max_level=6)
    robust = certify(param_box(design, {"l0": 2e-4, "h1": 2e-4}), precision=1e-2, max_level=6)
    assert robust.inner_rad2 < plain.inner_rad2 <= plain.outer_rad2 < robust.outer_rad2
    # poses in robust inner boxes are feasible for the corner designs
    boxes = robust.boxes
    rng = np.random.default_rng(4)
    idx = rng.choice(np.flatnonzero(boxes.status == INSIDE), 300)
    t0, t1, p0, p1 = boxes.edges()
    th = t0[idx] + (t1[idx] - t0[idx]) * rng.uniform(size=idx.size)
    ph = p0[idx] + (p1[idx] - p0[idx]) * rng.uniform(size=idx.size)
    for s0 in (-1, 1):
        for s1 in (-1, 1):
            corner = design.replace(l0=design.l0 + s0 * 2e-4, h1=design.h1 + s1 * 2e-4)
            assert feasibility(corner, th, ph).feasible.all()


def test_the_robust_sets_own_outer_bound_excludes_only_poses_some_build_cannot_hold() -> None:
    import itertools

    design = BUILTIN_DESIGNS["fig1a"]
    tol = {"l0": 2e-4, "h1": 2e-4}
    plain = certify(ParamBox.from_design(design), precision=1e-2, max_level=6)
    robust = certify(param_box(design, tol), precision=1e-2, max_level=6)
    # robust inner <= robust outer <= union outer, and the nominal design's bounds in between
    assert robust.inner_rad2 <= robust.robust_outer_rad2 <= robust.outer_rad2
    assert robust.robust_outer_rad2 < plain.outer_rad2 < robust.outer_rad2
    assert robust.robust_outer_rad2 - robust.inner_rad2 < 0.5 * (robust.outer_rad2 - robust.inner_rad2)
    # boxes the robust outer bound drops: every pose in them is infeasible for some corner build
    boxes = robust.boxes
    dropped = np.flatnonzero((boxes.robust_outer_part == 0.0) & (boxes.outer_part > 0.0))
    assert dropped.size > 50
    rng = np.random.default_rng(8)
    idx = rng.choice(dropped, 150)
    t0, t1, p0, p1 = boxes.edges()
    th = t0[idx] + (t1[idx] - t0[idx]) * rng.uniform(size=idx.size)
    ph = p0[idx] + (p1[idx] - p0[idx]) * rng.uniform(size=idx.size)
    feasible_all = np.ones(idx.size, dtype=bool)
    for signs in itertools.product((-1, 1), repeat=2):
        corner = design.replace(**{f: getattr(design, f) + s * h for (f, h), s in zip(tol.items(), signs, strict=True)})
        feasible_all &= feasibility(corner, th, ph).feasible
    feasible_all &= feasibility(design, th, ph).feasible
    assert not feasible_all.any()


@pytest.mark.parametrize(("items", "field"), [
    (["l0"], "l0"), (["nope=1"], "nope"), (["k_lateral=1"], "k_lateral"), (["l0=-1"], "l0"),
    (["l0=nan"], "l0"), (["l0=1e-4", "l0=2e-4"], "l0"),
])
def test_bad_tolerances_are_refused(items: list[str], field: str) -> None:
    with pytest.raises(DesignError) as err:
        parse_tolerances(items)
    assert err.value.field == field


def test_cli_writes_the_certified_keys_and_refuses_bad_options(tmp_path: object) -> None:
    from pathlib import Path

    from tdesign.cli import app

    out = Path(str(tmp_path)) / "c.json"
    runner = CliRunner()
    res = runner.invoke(app, ["workspace", "fig5", "--grid", "100", "--certified", "--precision", "2e-2",
                              "--json", str(out)])
    assert res.exit_code == 0, res.output
    data = json.loads(out.read_text())
    for key in ("certified_inner_rad2", "certified_outer_rad2", "narrow_certified_inner_rad2",
                "narrow_certified_outer_rad2", "boxes", "seconds"):
        assert key in data
    assert data["certified_inner_rad2"] <= data["certified_outer_rad2"]
    assert data["indeterminate"]["count"] == 8
    assert data["indeterminate"]["count_proven"]
    # robust: the robust set's own bounds beside the union's outer bound
    res = runner.invoke(app, ["workspace", "fig5", "--grid", "100", "--certified", "--precision", "2e-2",
                              "--tol", "l0=1e-4", "--json", str(out)])
    assert res.exit_code == 0, res.output
    data = json.loads(out.read_text())
    assert data["robust_inner_rad2"] <= data["robust_outer_rad2"] <= data["union_outer_rad2"]
    assert data["narrow_robust_inner_rad2"] <= data["narrow_robust_outer_rad2"] <= data["narrow_union_outer_rad2"]
    assert "every build" in res.output
    for bad in (["--precision", "0"], ["--precision", "nan"], ["--tol", "l0=x"], ["--tol", "h0=1"]):
        res = runner.invoke(app, ["workspace", "fig5", "--certified", *bad, "--json", str(tmp_path) + "/bad.json"])
        assert res.exit_code == 2
        assert len(res.output.strip().splitlines()) == 1
        assert not (Path(str(tmp_path)) / "bad.json").exists()
