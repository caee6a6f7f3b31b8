"""Tests that pin the workspace numerics mutation testing found loose (small grids, fast)."""

from __future__ import annotations

import numpy as np
import pytest

from tdesign.design import BUILTIN_DESIGNS, Design
from tdesign.regions import NARROW, SUSPENDED, narrow_extent
from tdesign.statics import tensions
from tdesign.workspace import CartesianWorkspace, WorkspaceSummary, classify_grid, grid_axis, summarize


@pytest.mark.parametrize("name", ["fig1a", "fig5"])
def test_three_methods_agree_on_a_48_grid(name: str) -> None:
    # The small twin of test_workspace's 400-grid comparison, cheap enough for every mutant.
    design = BUILTIN_DESIGNS[name]
    n = 48
    auto = classify_grid(design, n, "auto")
    closed = classify_grid(design, n, "closed-form")
    lp = classify_grid(design, n, "lp")
    assert lp.lp_poses == n * n
    assert closed.lp_poses == 0
    assert (auto.method, closed.method, lp.method) == ("auto", "closed-form", "lp")
    th, ph = np.meshgrid(grid_axis(n), grid_axis(n), indexing="ij")
    t = tensions(design, th, ph)
    with np.errstate(invalid="ignore"):
        near = np.any((np.abs(t - design.t_min) < 1e-9) | (np.abs(t - design.t_max) < 1e-9), axis=-1)
        inside = np.all((t >= design.t_min) & (t <= design.t_max), axis=-1)
    np.testing.assert_array_equal(closed.feasible[~near], inside[~near])
    for other in (closed, lp):
        disagree = (auto.feasible != other.feasible) & ~near
        assert not disagree.any(), f"{other.method}: {int(disagree.sum())} poses disagree"
    assert 0.05 < auto.feasible.mean() < 0.3


SUMMARY_KEYS = [
    "grid", "method", "region_grid", "region_source", "joint_fraction", "joint_area_rad2", "narrow_joint_fraction",
    "narrow_joint_area_rad2", "suspended_joint_area_rad2", "narrow_theta_span_rad",
    "narrow_mean_width_rad", "narrow_antagonistic_share", "cartesian_area_m2",
    "narrow_cartesian_area_m2", "suspended_cartesian_area_m2", "cut_radius_rad",
    "indeterminate_poses", "n_components", "components", "n_narrow_components",
    "narrow_components", "lp_poses", "classify_seconds", "seconds",
]


@pytest.fixture  # per test: mutmut maps each test to the code its own set-up runs
def fig5_summary() -> WorkspaceSummary:
    return summarize(BUILTIN_DESIGNS["fig5"], 240)


def test_summary_record_recomputed_from_its_arrays(fig5_summary: WorkspaceSummary) -> None:
    s = fig5_summary
    d = s.to_dict()
    assert list(d) == SUMMARY_KEYS
    g = s.grid
    # the 240 grid is too coarse for the narrow bands: the regions are those of the 600 grid
    r, reg, cart = s.region_classification, s.resolved, s.region_cartesian
    assert (d["region_grid"], d["region_source"]) == (r.n, "resolving grid") == (600, "resolving grid")
    assert reg.n == cart.x.size == 600
    assert s.cartesian.x.size == 240
    cell = r.cell_area
    narrow = reg.labels == NARROW
    assert narrow.any()
    assert (d["grid"], d["method"], d["lp_poses"]) == (240, "auto", g.lp_poses)
    assert d["joint_fraction"] == g.feasible.mean()
    assert d["joint_area_rad2"] == pytest.approx(g.feasible.sum() * g.cell_area, rel=1e-15)
    assert d["narrow_joint_fraction"] == narrow.mean()
    assert d["narrow_joint_area_rad2"] == pytest.approx(narrow.sum() * cell, rel=1e-15)
    assert d["suspended_joint_area_rad2"] == pytest.approx((reg.labels == SUSPENDED).sum() * cell, rel=1e-15)
    assert d["narrow_antagonistic_share"] == (narrow & r.antagonistic).sum() / narrow.sum()
    assert 0.0 < d["narrow_antagonistic_share"] <= 1.0
    assert (d["narrow_theta_span_rad"], d["narrow_mean_width_rad"]) == narrow_extent(narrow)
    assert d["cartesian_area_m2"] == s.cartesian.feasible.sum() * s.cartesian.cell_area
    assert d["narrow_cartesian_area_m2"] == cart.narrow.sum() * cart.cell_area
    assert d["suspended_cartesian_area_m2"] == pytest.approx(
        (cart.feasible.sum() - cart.narrow.sum()) * cart.cell_area, rel=1e-12)
    assert d["cut_radius_rad"] == reg.eps
    assert d["indeterminate_poses"] == reg.summary_poses()
    assert d["n_components"] == len(s.components) == len(d["components"])
    assert d["components"] == [c.to_dict() for c in s.components]
    assert d["n_narrow_components"] == len(d["narrow_components"]) == 2
    assert d["narrow_components"] == [c.to_dict() for c in s.components if c.region == "narrow"]
    assert d["classify_seconds"] == g.seconds
    assert 0.0 < g.seconds <= d["seconds"] == s.seconds


def test_component_record(fig5_summary: WorkspaceSummary) -> None:
    for c in fig5_summary.components:
        d = c.to_dict()
        assert list(d) == ["area_rad2", "cells", "region", "antagonistic_share", "theta_range",
                           "phi_range", "theta_span", "phi_span"]
        assert (d["area_rad2"], d["cells"], d["region"], d["antagonistic_share"]) == (
            c.area_rad2, c.cells, c.region, c.antagonistic_share)
        assert d["theta_range"] == list(c.theta_range)
        assert d["phi_range"] == list(c.phi_range)
        assert d["theta_span"] == c.theta_range[1] - c.theta_range[0] > 0.0
        assert d["phi_span"] == c.phi_range[1] - c.phi_range[0] > 0.0


@pytest.mark.parametrize(("theta", "phi", "singular"), [(-2.075, -1.607, False), (0.0, -np.pi / 2, True)])
def test_pose_report_recomputed_from_the_model(theta: float, phi: float, singular: bool) -> None:
    from tdesign.geometry import attachment_points, forward
    from tdesign.lp import feasibility
    from tdesign.statics import det_w, hadamard_ratio
    from tdesign.workspace import REGION_GRID, design_regions, pose_report

    d = BUILTIN_DESIGNS["fig5"]
    r = pose_report(d, theta, phi)
    assert list(r) == ["theta", "phi", "P", "C1", "A1", "B1", "det_w", "hadamard_ratio", "singular",
                       "feasible", "antagonistic", "region", "region_grid", "tension_source", "lp_slack",
                       "tensions"]
    pts = attachment_points(d, theta, phi)
    assert (r["theta"], r["phi"]) == (theta, phi)
    assert r["P"] == forward(d, theta, phi).tolist()
    assert [r["C1"], r["A1"], r["B1"]] == pts.tolist()
    assert r["det_w"] == float(det_w(d, theta, phi))
    assert r["hadamard_ratio"] == float(hadamard_ratio(d, theta, phi))
    assert r["singular"] is singular
    lp = feasibility(d, np.array([theta]), np.array([phi]))
    assert r["feasible"] is bool(lp.feasible[0]) is True
    assert r["lp_slack"] == float(lp.slack[0])
    assert r["antagonistic"] is bool(pts[1, 1] > 0 and pts[2, 1] > 0)
    reg = design_regions(d)[1]
    assert r["region"] == ("narrow" if reg.region_of(theta, phi, True) == NARROW else "suspended")
    assert r["region"] == ("narrow" if singular else "suspended")
    assert r["region_grid"] == REGION_GRID == 1200
    t = r["tensions"]
    assert list(t) == ["t_central", "t_left", "t_right"]
    expected = lp.witness[0] if singular else tensions(d, theta, phi)
    assert [t["t_central"], t["t_left"], t["t_right"]] == expected.tolist()
    assert r["tension_source"] == ("lp" if singular else "closed-form")


def test_grid_tensions_use_the_lp_witness_only_where_ill_conditioned() -> None:
    from tdesign.lp import feasibility
    from tdesign.workspace import GridClassification, grid_tensions

    d = BUILTIN_DESIGNS["fig5"]
    axis_t, axis_p = np.array([0.0, -2.075]), np.array([-np.pi / 2, -1.607])
    grid = GridClassification(theta=axis_t, phi=axis_p, feasible=np.ones((2, 2), bool),
                              antagonistic=np.ones((2, 2), bool), lp_poses=0, method="auto", seconds=0.0)
    t = grid_tensions(d, grid)
    assert t.shape == (2, 2, 3)
    np.testing.assert_array_equal(t[1], tensions(d, -2.075, axis_p))  # well conditioned
    np.testing.assert_array_equal(t[0, 1], tensions(d, 0.0, -1.607))
    witness = feasibility(d, np.array([0.0]), np.array([-np.pi / 2])).witness[0]
    np.testing.assert_array_equal(t[0, 0], witness)  # W singular there: the LP's tensions
    assert np.isfinite(t).all()


def test_resolving_regions_use_a_grid_of_at_least_600(fig5_summary: WorkspaceSummary) -> None:
    from tdesign.workspace import MIN_REGION_GRID, design_regions, grid_regions, resolving_regions

    d = BUILTIN_DESIGNS["fig5"]
    assert MIN_REGION_GRID == 600
    reg = resolving_regions(d, fig5_summary)  # the summary's 240 grid is too coarse
    assert reg is fig5_summary.resolved
    assert reg.n == 600
    grid = classify_grid(d, 600)
    np.testing.assert_array_equal(reg.labels, grid_regions(d, grid).labels)
    design_regions.cache_clear()  # computed here, not taken from an earlier test's cache
    reg = resolving_regions(d)
    np.testing.assert_array_equal(reg.labels, grid_regions(d, grid).labels)
    assert resolving_regions(d) is reg  # cached per design
    fine = summarize(d, 600)
    assert resolving_regions(d, fine) is fine.regions
    cached_grid, cached_reg = design_regions(d, 600)
    np.testing.assert_array_equal(cached_grid.feasible, grid.feasible)
    assert cached_grid.method == "auto"
    assert cached_reg is reg


@pytest.mark.parametrize("method", ["auto", "lp", "closed-form"])
def test_cartesian_cells_are_their_inverse_branches_classified(
    fig5_summary: WorkspaceSummary, method: str
) -> None:
    from tdesign.geometry import inverse
    from tdesign.workspace import cartesian_workspace, classify_poses

    d = BUILTIN_DESIGNS["fig5"]
    reg = fig5_summary.regions
    n = 40

    def check(cart: CartesianWorkspace) -> None:
        x, y = np.meshgrid(cart.x, cart.y, indexing="ij")
        theta, phi, valid = inverse(d, x, y)
        np.testing.assert_array_equal(cart.reachable, valid.any(axis=-1))
        ok = np.zeros(valid.shape, dtype=bool)
        ok[valid] = classify_poses(d, theta[valid], phi[valid], method)
        np.testing.assert_array_equal(cart.feasible, ok.any(axis=-1))
        narrow = np.zeros(valid.shape, dtype=bool)
        narrow[ok] = reg.region_of(theta[ok], phi[ok], True) == NARROW
        np.testing.assert_array_equal(cart.narrow, narrow.any(axis=-1))
        assert cart.feasible.sum() > 30
        assert cart.feasible.dtype == cart.narrow.dtype == cart.reachable.dtype == np.bool_

    cart = cartesian_workspace(d, n, method, region_grid=reg)
    check(cart)
    zoom = cartesian_workspace(d, n, method, window=((0.015, 0.03), (0.098, 0.112)), region_grid=reg)
    check(zoom)  # around the paper's section 5 equilibria: in the narrow region
    assert zoom.narrow.any()
    assert zoom.cell_area == pytest.approx(0.015 * 0.014 / n**2, rel=1e-12)
    radius = d.l0 + d.h1
    assert cart.cell_area == pytest.approx((2 * radius / n) ** 2, rel=1e-12)
    np.testing.assert_allclose(cart.x, -radius + (np.arange(n) + 0.5) * 2 * radius / n, rtol=0, atol=1e-15)
    np.testing.assert_allclose(cart.y, d.h0 - radius + (np.arange(n) + 0.5) * 2 * radius / n, rtol=0, atol=1e-15)
    # an asymmetric window is classified in full, not by the mirror: the same cells here
    shifted = cartesian_workspace(d, n, method, window=((-radius, radius * (1 + 1e-15)),
                                                          (d.h0 - radius, d.h0 + radius)), region_grid=reg)
    np.testing.assert_array_equal(shifted.feasible, cart.feasible)
    np.testing.assert_array_equal(shifted.narrow, cart.narrow)


def test_cartesian_window_must_increase(fig5_summary: WorkspaceSummary) -> None:
    from tdesign.errors import InputError
    from tdesign.workspace import cartesian_workspace

    with pytest.raises(InputError, match=r"window.*increasing"):
        cartesian_workspace(BUILTIN_DESIGNS["fig5"], 10, window=((0.1, 0.0), (0.0, 0.1)),
                            region_grid=fig5_summary.regions)
    with pytest.raises(InputError, match="window"):
        cartesian_workspace(BUILTIN_DESIGNS["fig5"], 10, window=((0.0, 0.1), (0.1, 0.1)),
                            region_grid=fig5_summary.regions)


def test_classify_poses_in_chunks_matches_the_grid(fig5_summary: WorkspaceSummary) -> None:
    from tdesign.workspace import classify_poses

    d = BUILTIN_DESIGNS["fig5"]
    n = 264  # 69 696 poses: two chunks of 65 536
    grid = classify_grid(d, n)
    th, ph = np.meshgrid(grid.theta, grid.phi, indexing="ij")
    np.testing.assert_array_equal(classify_poses(d, th, ph), grid.feasible)
    assert classify_poses(d, th[:2, :3], ph[:2, :3]).shape == (2, 3)


def test_classify_poses_methods_at_an_exactly_singular_pose() -> None:
    from tdesign.workspace import classify_poses

    d = BUILTIN_DESIGNS["fig5"]
    th, ph = np.array([0.0, np.pi / 10, -2.075]), np.array([-np.pi / 2, -0.45 * np.pi, -1.607])
    # (0, -pi/2) is feasible only through the LP: Cramer's rule fails at det W ~ 0
    assert classify_poses(d, th, ph, "auto").tolist() == [True, False, True]
    assert classify_poses(d, th, ph, "lp").tolist() == [True, False, True]
    assert classify_poses(d, th, ph, "closed-form").tolist() == [False, False, True]
    out = classify_poses(d, th[:, None], ph[None, :2])
    assert out.dtype == np.bool_
    assert out.shape == (3, 2)


def test_classify_poses_converts_its_angles_to_double(fig5_summary: WorkspaceSummary) -> None:
    from tdesign.workspace import classify_poses

    d = BUILTIN_DESIGNS["fig5"]
    g = fig5_summary.grid
    th, ph = np.meshgrid(g.theta[::4], g.phi[::4], indexing="ij")
    half_t, half_p = th.astype(np.float16), ph.astype(np.float16)
    expected = classify_poses(d, half_t.astype(float), half_p.astype(float))
    np.testing.assert_array_equal(classify_poses(d, half_t, ph.astype(np.float16).astype(float)), expected)
    np.testing.assert_array_equal(classify_poses(d, half_t.astype(float), half_p), expected)


def test_region_labels_name_every_cell(fig5_summary: WorkspaceSummary) -> None:
    from tdesign.workspace import region_labels

    reg = fig5_summary.regions
    names = region_labels(reg)
    assert names.shape == reg.labels.shape
    np.testing.assert_array_equal(names == "narrow", reg.labels == NARROW)
    np.testing.assert_array_equal(names == "suspended", reg.labels == SUSPENDED)
    np.testing.assert_array_equal(names == "none", ~fig5_summary.grid.feasible)
    assert set(np.unique(names)) == {"narrow", "suspended", "none"}


def test_summarize_passes_its_method_and_regions_on() -> None:
    from tdesign.workspace import cartesian_workspace

    d = BUILTIN_DESIGNS["fig5"]
    s = summarize(d, 60, "closed-form")
    assert s.grid.method == "closed-form"
    assert s.grid.lp_poses == 0
    cart = cartesian_workspace(d, 60, "closed-form", region_grid=s.regions)
    np.testing.assert_array_equal(s.cartesian.feasible, cart.feasible)
    np.testing.assert_array_equal(s.cartesian.narrow, cart.narrow)
    assert 0.0 < s.seconds < 60.0


def test_a_workspace_without_narrow_cells_has_a_zero_antagonistic_share() -> None:
    heavy = BUILTIN_DESIGNS["fig1a"].replace(name="heavy", mass=50.0)  # nothing feasible
    d = summarize(heavy, 20).to_dict()
    assert d["joint_fraction"] == d["narrow_joint_fraction"] == 0.0
    assert d["narrow_antagonistic_share"] == 0.0


def test_window_errors_name_the_window(fig5_summary: WorkspaceSummary) -> None:
    from tdesign.errors import InputError
    from tdesign.workspace import cartesian_workspace

    with pytest.raises(InputError, match="increasing") as info:
        cartesian_workspace(BUILTIN_DESIGNS["fig5"], 10, window=((0.05, 0.05), (0.0, 0.1)),
                            region_grid=fig5_summary.regions)
    assert info.value.field == "window"


def test_a_cartesian_grid_of_several_region_blocks(fig5_summary: WorkspaceSummary) -> None:
    # 400 cells a side, an asymmetric window (no mirror): the regions are looked up 163 rows
    # at a time (65 536 // 400), so in three blocks
    from tdesign.geometry import inverse
    from tdesign.workspace import cartesian_workspace, classify_poses

    d = BUILTIN_DESIGNS["fig5"]
    reg = fig5_summary.regions
    r = d.l0 + d.h1
    cart = cartesian_workspace(d, 400, window=((-r, r * (1 + 1e-15)), (d.h0 - r, d.h0 + r)), region_grid=reg)
    x, y = np.meshgrid(cart.x, cart.y, indexing="ij")
    theta, phi, valid = inverse(d, x, y)
    ok = np.zeros(valid.shape, dtype=bool)
    ok[valid] = classify_poses(d, theta[valid], phi[valid])
    narrow = np.zeros(valid.shape, dtype=bool)
    narrow[ok] = reg.region_of(theta[ok], phi[ok], True) == NARROW
    # the Cartesian kernel's own trigonometry may decide a few near-boundary cells otherwise
    assert (cart.narrow != narrow.any(axis=-1)).sum() <= 10
    assert cart.narrow[:163].sum() > 20
    assert cart.narrow[163:326].sum() > 20  # the second block


def _torus_components(mask: np.ndarray) -> list:
    from tdesign.regions import regions
    from tdesign.workspace import GridClassification, components

    n = mask.shape[0]
    axis = grid_axis(n)
    grid = GridClassification(theta=axis, phi=axis.copy(), feasible=mask, antagonistic=mask.copy(),
                              lp_poses=0, method="auto", seconds=0.0)
    return components(grid, regions(mask, axis, ()))


def test_component_arcs_are_cell_edges_and_wrap_across_the_seam() -> None:
    n = 20
    step = 2 * np.pi / n
    mask = np.zeros((n, n), dtype=bool)
    mask[5:9, 2:5] = True  # 4 x 3 cells
    mask[12:14, :] = True  # a ring around phi
    mask[16:18, [0, 1, n - 1]] = True  # across the phi seam
    comps = _torus_components(mask)
    assert [c.cells for c in comps] == [40, 12, 6]
    ring, box, seam = comps
    assert box.theta_range == pytest.approx((-np.pi + 5 * step, -np.pi + 9 * step), abs=1e-12)
    assert box.phi_range == pytest.approx((-np.pi + 2 * step, -np.pi + 5 * step), abs=1e-12)
    assert ring.phi_range == (-np.pi, np.pi)
    assert ring.theta_range == pytest.approx((-np.pi + 12 * step, -np.pi + 14 * step), abs=1e-12)
    assert seam.phi_range == pytest.approx((np.pi - step, np.pi + 2 * step), abs=1e-12)
    assert box.area_rad2 == pytest.approx(12 * step * step, rel=1e-12)
    assert box.antagonistic_share == 1.0
    one = np.zeros((n, n), dtype=bool)
    one[3:5, 3:5] = True
    assert [c.cells for c in _torus_components(one)] == [4]
    assert _torus_components(np.zeros((n, n), dtype=bool)) == []


def test_grid_regions_cut_at_the_poses_given(fig5_summary: WorkspaceSummary) -> None:
    from tdesign.regions import regions
    from tdesign.workspace import grid_regions

    d, g = BUILTIN_DESIGNS["fig5"], fig5_summary.grid
    uncut = grid_regions(d, g, poses=())
    np.testing.assert_array_equal(uncut.components, regions(g.feasible, g.theta, ()).components)
    assert uncut.poses == ()
    assert uncut.n_components < fig5_summary.regions.n_components  # the cuts split components
    assert grid_regions(d, g).poses == fig5_summary.regions.poses != ()


def test_summary_counts_over_more_than_one_block_of_rows() -> None:
    # a synthetic 1100-cell grid (the record counts 1024 rows at a time): a band of phi
    # through Q* (narrow) and one far from it (suspended), both around the whole theta circle
    from tdesign.regions import Q_STAR, regions
    from tdesign.workspace import CartesianWorkspace, GridClassification, WorkspaceSummary

    n = 1100
    axis = grid_axis(n)
    j = int(np.searchsorted(axis, Q_STAR[1]))
    feasible = np.zeros((n, n), dtype=bool)
    feasible[:, j - 3 : j + 4] = True
    feasible[:, (j + n // 2) % n] = True
    antagonistic = np.zeros((n, n), dtype=bool)
    antagonistic[::3] = True
    grid = GridClassification(theta=axis, phi=axis.copy(), feasible=feasible, antagonistic=antagonistic,
                              lp_poses=0, method="auto", seconds=0.0)
    reg = regions(feasible, axis, ())
    empty = np.zeros((2, 2), dtype=bool)
    cart = CartesianWorkspace(x=np.zeros(2), y=np.zeros(2), feasible=empty, narrow=empty, reachable=empty,
                              cell_area=1.0)
    d = WorkspaceSummary(grid, reg, cart, 0.0).to_dict()
    narrow = reg.labels == NARROW
    assert narrow.sum() == 7 * n
    assert d["narrow_joint_fraction"] == 7 * n / n**2
    assert d["suspended_joint_area_rad2"] == pytest.approx(n * grid.cell_area, rel=1e-12)
    assert d["narrow_antagonistic_share"] == (narrow & antagonistic).sum() / narrow.sum() == 367 / 1100


def test_the_smallest_grid_is_two_cells() -> None:
    from tdesign.errors import InputError

    d = BUILTIN_DESIGNS["fig5"]
    assert classify_grid(d, 2).feasible.shape == (2, 2)
    assert classify_grid(d, 3).feasible.shape == (3, 3)
    with pytest.raises(InputError, match="must be at least 2, got 1"):
        classify_grid(d, 1)


@pytest.mark.parametrize(
    ("design", "theta", "phi", "antagonistic"),
    [
        (BUILTIN_DESIGNS["fig5"], 2.075, np.pi - (-1.607) - 2 * np.pi, False),  # the mirror of POSE
        (Design(b1=0.5, h0=0.75, h1=0.25, l0=0.5), np.pi / 2, -np.pi / 2, False),  # A1 at y = 0.0
        (Design(b1=0.5, h0=0.75, h1=0.25, l0=0.5), -np.pi / 2, -np.pi / 2, False),  # B1 at y = 0.0
    ],
)
def test_pose_report_antagonistic_needs_both_lateral_attachments_above(
    design: Design, theta: float, phi: float, antagonistic: bool
) -> None:
    from tdesign.geometry import attachment_points
    from tdesign.workspace import pose_report

    y = attachment_points(design, theta, phi)[..., 1]
    assert max(y[1], y[2]) > 0.0 >= min(y[1], y[2])
    assert pose_report(design, theta, phi)["antagonistic"] is antagonistic


def test_an_odd_grid_without_the_mirror_and_its_two_ill_conditioned_cells() -> None:
    # n = 101: no mirror (odd), and exactly two cells whose conditioning sends them to the LP
    from tdesign.workspace import classify_poses

    d = BUILTIN_DESIGNS["fig5"]
    auto = classify_grid(d, 101, "auto")
    closed = classify_grid(d, 101, "closed-form")
    assert auto.lp_poses == 2
    assert closed.lp_poses == 0
    th, ph = np.meshgrid(auto.theta, auto.phi, indexing="ij")
    np.testing.assert_array_equal(auto.feasible, classify_poses(d, th, ph))
    np.testing.assert_array_equal(closed.feasible, classify_poses(d, th, ph, "closed-form"))


def test_an_unknown_method_is_named() -> None:
    from tdesign.errors import InputError

    d = BUILTIN_DESIGNS["fig5"]
    with pytest.raises(InputError) as info:
        classify_grid(d, 10, "fast")
    assert info.value.field == "method"
    assert str(info.value) == "method: unknown method 'fast' (choose auto, closed-form, lp)"
    with pytest.raises(InputError) as info:
        classify_grid(d, 1)
    assert info.value.field == "grid"


def test_a_component_missing_one_cell_of_a_ring_is_an_arc() -> None:
    n = 20
    step = 2 * np.pi / n
    mask = np.zeros((n, n), dtype=bool)
    mask[4:6, :] = True
    mask[4:6, 7] = False  # the band around phi, open at column 7: a gap of one cell
    (comp,) = _torus_components(mask)
    assert comp.phi_range == pytest.approx((-np.pi + 8 * step, -np.pi + 8 * step + 19 * step), abs=1e-12)


def test_cartesian_narrow_cells_follow_the_regions_given(fig5_summary: WorkspaceSummary) -> None:
    from tdesign.workspace import cartesian_workspace

    d = BUILTIN_DESIGNS["fig5"]
    from tdesign.workspace import grid_regions

    fig1a = BUILTIN_DESIGNS["fig1a"]
    other = grid_regions(fig1a, classify_grid(fig1a, 240))  # any Regions decide "narrow"
    window = ((0.015, 0.03), (0.098, 0.112))
    own = cartesian_workspace(d, 40, window=window, region_grid=fig5_summary.resolved)
    foreign = cartesian_workspace(d, 40, window=window, region_grid=other)
    np.testing.assert_array_equal(foreign.feasible, own.feasible)
    assert own.narrow.sum() > 20
    assert not foreign.narrow.any()
