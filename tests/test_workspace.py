"""Static workspace: the three methods agree; components wrap; monotone in the bounds."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tdesign.design import BUILTIN_DESIGNS, Design
from tdesign.errors import InputError
from tdesign.lp import feasibility
from tdesign.statics import tensions
from tdesign.workspace import (
    cartesian_workspace,
    classify_grid,
    classify_poses,
    components,
    grid_axis,
    grid_regions,
    summarize,
)


@pytest.mark.parametrize("name", ["fig1a", "fig5"])
def test_three_methods_agree_on_a_400_grid(name: str) -> None:
    design = BUILTIN_DESIGNS[name]
    n = 400
    auto = classify_grid(design, n, "auto")
    closed = classify_grid(design, n, "closed-form")
    lp = classify_grid(design, n, "lp")
    assert lp.lp_poses == n * n
    th, ph = np.meshgrid(grid_axis(n), grid_axis(n), indexing="ij")
    t = tensions(design, th, ph)
    with np.errstate(invalid="ignore"):
        near = np.any(
            (np.abs(t - design.t_min) < 1e-9) | (np.abs(t - design.t_max) < 1e-9), axis=-1
        )
    for other in (closed, lp):
        disagree = (auto.feasible != other.feasible) & ~near
        assert not disagree.any(), f"{other.method}: {int(disagree.sum())} poses disagree"
    assert 0.05 < auto.feasible.mean() < 0.3


def test_auto_is_right_at_exactly_singular_poses(fig5: Design) -> None:
    # The congruent design's singular pose (feasible) and points on det W = 0.
    from scipy.optimize import brentq

    from tdesign.statics import det_w

    thetas, phis = [0.0], [-np.pi / 2]
    for theta in np.linspace(-2.5, 2.5, 11):
        grid = np.linspace(-np.pi, np.pi, 361)
        d = det_w(fig5, theta, grid)
        for k in np.nonzero(np.sign(d[:-1]) != np.sign(d[1:]))[0]:
            root = brentq(lambda p, th=theta: float(det_w(fig5, th, p)), grid[k], grid[k + 1], xtol=1e-15)
            thetas.append(theta)
            phis.append(root)
    th, ph = np.array(thetas), np.array(phis)
    auto = classify_poses(fig5, th, ph, "auto")
    lp = feasibility(fig5, th, ph).feasible
    np.testing.assert_array_equal(auto, lp)
    assert auto[0]


@settings(max_examples=15)
@given(st.floats(0.0, 5.0), st.floats(20.0, 200.0), st.floats(0.0, 5.0), st.floats(0.0, 50.0))
def test_tighter_bounds_never_enlarge_the_workspace(
    t_min: float, t_max: float, raise_min: float, lower_max: float
) -> None:
    loose = Design(t_min=t_min, t_max=t_max)
    tight = loose.replace(t_min=t_min + raise_min, t_max=max(t_min + raise_min, t_max - lower_max))
    a = classify_grid(loose, 120).feasible
    b = classify_grid(tight, 120).feasible
    assert not (b & ~a).any()


def test_components_join_across_both_seams(fig1a: Design) -> None:
    grid = classify_grid(fig1a, 300)
    comps = components(grid, grid_regions(fig1a, grid))
    big = comps[0]
    # fig1a's large region touches theta = +-pi: its two mirror halves (they touch only at
    # the indeterminate pose (pi, -pi/2)) each cross a seam, so their arcs wrap past pi.
    assert grid.feasible[0].any()
    assert grid.feasible[-1].any()
    assert big.theta_range[1] > np.pi or big.phi_range[1] > np.pi
    # Cutting the seams apart would split it: labels without wrapping give more pieces.
    from scipy import ndimage

    _, plain = ndimage.label(grid.feasible)
    assert plain > len(comps)


def test_fig5_splits_into_two_narrow_components_and_a_large_suspended_one(fig5: Design) -> None:
    summary = summarize(fig5, 600)
    comps = summary.components
    assert comps[0].region == comps[1].region == "suspended"
    narrow = summary.narrow_components
    assert len(narrow) == 2
    # The two narrow components are mirror images and meet at theta = 0.
    np.testing.assert_allclose(narrow[0].area_rad2, narrow[1].area_rad2, rtol=1e-12)
    assert min(abs(narrow[0].theta_range[1]), abs(narrow[1].theta_range[0])) < 0.05
    data = summary.to_dict()
    assert data["narrow_joint_fraction"] > 0
    assert data["narrow_cartesian_area_m2"] < data["cartesian_area_m2"]


def test_cartesian_area_is_consistent_with_the_annulus(fig1a: Design) -> None:
    cart = cartesian_workspace(fig1a, 300)
    annulus = np.pi * ((fig1a.l0 + fig1a.h1) ** 2 - (fig1a.l0 - fig1a.h1) ** 2)
    np.testing.assert_allclose(cart.reachable.sum() * cart.cell_area, annulus, rtol=0.02)
    assert 0 < cart.area < annulus
    assert not (cart.feasible & ~cart.reachable).any()


def test_bad_method_and_grid_are_refused(fig1a: Design) -> None:
    with pytest.raises(InputError, match="method"):
        classify_grid(fig1a, 10, "fast")
    with pytest.raises(InputError, match="grid"):
        classify_grid(fig1a, 1)


# ---- regions at any grid --------------------------------------------------------------------
# MODEL.md's reference (independent implementation) of the narrow share at a 1200 grid, and
# three designs no other test uses (each keeps a narrow region), whose reference is this
# package's narrow share on a 2000 grid taken directly (regions cut on that grid itself).
_NARROW_REFERENCE = {"fig1a": 0.00303, "fig5": 0.00448}
_UNSEEN = {
    "fig5 l0=15mm b1=75mm": ("fig5", {"l0": 0.015, "b1": 0.075}),
    "fig1a h1=28mm mass=80g": ("fig1a", {"h1": 0.028, "mass": 0.08}),
    "fig5 h0=55mm t_max=150N": ("fig5", {"h0": 0.055, "t_max": 150.0}),
}
_USER_GRIDS = (60, 100, 150, 200, 300, 600, 1200)


def _design_and_reference(name: str) -> tuple[Design, float]:
    from tdesign.workspace import grid_regions

    if name in _NARROW_REFERENCE:
        return BUILTIN_DESIGNS[name], _NARROW_REFERENCE[name]
    base, changes = _UNSEEN[name]
    d = BUILTIN_DESIGNS[base].replace(**changes)
    g = classify_grid(d, 2000)
    return d, float(grid_regions(d, g).narrow.mean())


@pytest.mark.parametrize("name", [*_NARROW_REFERENCE, *_UNSEEN])
def test_narrow_share_is_right_at_every_user_grid(name: str) -> None:
    from tdesign.workspace import region_grid, summarize

    d, reference = _design_and_reference(name)
    assert reference > 1e-3  # the design keeps a narrow region
    for n in _USER_GRIDS:
        data = summarize(d, n).to_dict()
        assert data["narrow_joint_fraction"] == pytest.approx(reference, rel=0.03), n
        assert data["region_grid"] == max(n, region_grid(d))
        assert data["region_source"] == ("grid" if n >= region_grid(d) else "resolving grid")
        assert data["n_narrow_components"] >= 1


def test_a_coarse_grid_keeps_its_own_joint_fraction_and_takes_the_regions_of_the_fine_one(fig5: Design) -> None:
    from tdesign.regions import NARROW
    from tdesign.workspace import design_regions, region_grid, summarize

    coarse = summarize(fig5, 100)
    fine_grid, fine = design_regions(fig5, region_grid(fig5))
    data = coarse.to_dict()
    assert data["joint_fraction"] == coarse.grid.feasible.mean()  # the user's grid
    assert data["narrow_joint_fraction"] == fine.narrow.mean()
    assert coarse.resolved is fine
    assert coarse.region_classification is fine_grid
    assert coarse.regions.labels.shape == (100, 100)
    th, ph = np.meshgrid(coarse.grid.theta, coarse.grid.phi, indexing="ij")
    expected = fine.region_of(th, ph, coarse.grid.feasible)
    assert np.array_equal(coarse.regions.labels, expected)
    assert ((coarse.regions.labels == NARROW) <= coarse.grid.feasible).all()
    # the narrow Cartesian area is that of the fine box, the total that of the user's
    assert data["narrow_cartesian_area_m2"] == coarse.region_cartesian.narrow_area > 0
    assert data["cartesian_area_m2"] == coarse.cartesian.area


def test_figures_are_the_numbers_of_the_summary_and_need_no_user_grid_regions(fig5: Design) -> None:
    # what an optimiser records comes from the resolving grid: the user grid's own regions
    # and the component list are built only when asked for, and then equal the eager ones
    from tdesign.workspace import components, design_regions, grid_regions, region_grid, summarize

    coarse = summarize(fig5, 120)
    figures = coarse.figures()
    assert "regions" not in coarse.__dict__
    assert "components" not in coarse.__dict__
    fine_grid, fine = design_regions(fig5, region_grid(fig5))
    assert figures["n_components"] == fine.n_components == len(components(fine_grid, fine))
    assert figures["n_narrow_components"] == len(fine.narrow_components) >= 1
    assert figures["n_indeterminate_poses"] == len(fine.poses) == 8
    data = coarse.to_dict()
    assert data["indeterminate_poses"] == fine.summary_poses()
    assert {k: v for k, v in figures.items() if k != "n_indeterminate_poses"} == {
        k: v for k, v in data.items() if k in figures}
    assert [c.to_dict() for c in coarse.components] == data["components"]
    own = grid_regions(fig5, coarse.grid)  # the cut of the user's grid, at the design's Z
    assert np.array_equal(coarse.regions.components, own.components)
    assert coarse.regions.n_components == own.n_components
    assert coarse.regions.eps == own.eps


def test_a_summary_needs_some_regions(fig5: Design) -> None:
    from tdesign.workspace import WorkspaceSummary, summarize

    s = summarize(fig5, 60)
    with pytest.raises(ValueError, match=r"^a summary needs the regions of its grid or of a resolving grid$"):
        WorkspaceSummary(s.grid, None, s.cartesian, 0.0)


@pytest.mark.parametrize("n", [90, 600])
def test_a_summary_reports_the_time_it_took(fig5: Design, n: int) -> None:
    import time

    from tdesign.workspace import summarize

    start = time.perf_counter()
    s = summarize(fig5, n)
    elapsed = time.perf_counter() - start
    assert 0.0 < s.seconds <= elapsed
    assert s.to_dict()["seconds"] == s.seconds


def test_region_grid_refines_until_the_bands_span_enough_cells() -> None:
    from tdesign.regions import narrow_extent
    from tdesign.workspace import BAND_CELLS, MIN_REGION_GRID, design_regions, region_grid

    for d in (BUILTIN_DESIGNS["fig1a"], BUILTIN_DESIGNS["fig5"]):
        n = region_grid(d)
        assert n == MIN_REGION_GRID
        width = narrow_extent(design_regions(d, n)[1].narrow)[1]
        assert width * n / (2 * np.pi) >= BAND_CELLS
    # fig5 at 6 kg: a band of 3.6 cells at 600, so its regions are taken at 1200
    thin = BUILTIN_DESIGNS["fig5"].replace(mass=6.0)
    width = narrow_extent(design_regions(thin, MIN_REGION_GRID)[1].narrow)[1]
    assert 0 < width * MIN_REGION_GRID / (2 * np.pi) < BAND_CELLS
    assert region_grid(thin) == 2 * MIN_REGION_GRID


def test_the_closed_form_is_trusted_exactly_above_the_documented_conditioning_proxy() -> None:
    """A pose goes to the LP exactly when ``|det W| / (1 + arm^2)^(3/2) < CONDITION_THRESHOLD``
    (``arm = max(h1, b1 / 2)``), tested on poses packed within 1 % of that threshold on both
    sides of singular poses of a design whose arm is b1 / 2 (not h1, not b1 / 3)."""
    from scipy.optimize import brentq

    from tdesign.kernels import design_params
    from tdesign.kernels import grid as kg
    from tdesign.statics import det_w
    from tdesign.workspace import CONDITION_THRESHOLD, _condition_scale

    d = Design(name="wide", b0=0.3, b1=0.5, h0=0.3, h1=0.2, l0=0.25, mass=1.0, t_min=0.0, t_max=100.0)
    arm = max(d.h1, d.b1 / 2)
    threshold = CONDITION_THRESHOLD * (1.0 + arm * arm) ** 1.5
    phi = np.linspace(-np.pi, np.pi, 721)
    th_all, ph_all = [], []
    targets = threshold * np.geomspace(0.99, 1.01, 101)
    for theta in (-2.0, -0.7, 0.4, 1.9):
        det = det_w(d, theta, phi)
        for k in np.flatnonzero(np.sign(det[:-1]) != np.sign(det[1:]))[:2]:
            root = brentq(lambda f, t=theta: float(det_w(d, t, f)), phi[k], phi[k + 1], xtol=1e-15)
            slope = float(det_w(d, theta, root + 1e-7) - det_w(d, theta, root - 1e-7)) / 2e-7
            for side in (-1.0, 1.0):
                ph_all.append(root + side * targets / abs(slope))
                th_all.append(np.full(targets.size, theta))
    th, ph = np.concatenate(th_all), np.concatenate(ph_all)
    proxy = np.abs(det_w(d, th, ph))
    state = np.empty(th.size, dtype=np.uint8)
    kg.flat_states(design_params(d), _condition_scale(d), np.cos(th), np.sin(th), np.cos(ph), np.sin(ph),
                   False, state)
    clear = np.abs(proxy / threshold - 1.0) > 1e-6
    assert clear.sum() > 1000
    assert ((proxy < threshold * 0.9995) & clear).sum() > 100  # both sides, within 0.05 %
    assert ((proxy > threshold * 1.0005) & clear).sum() > 100
    assert np.array_equal((state == kg.UNDECIDED)[clear], (proxy < threshold)[clear])


@pytest.mark.parametrize("n", [27, 45])
def test_odd_grids_divisible_by_three_are_classified_whole(fig1a: Design, n: int) -> None:
    """Odd grids have no mirror half (the mirror maps cell centres onto cell centres only when
    n is even); n divisible by 3 as fig1a's n = 201 is."""
    from legacy import classify_grid_numpy

    for method in ("auto", "closed-form"):
        assert np.array_equal(classify_grid(fig1a, n, method).feasible, classify_grid_numpy(fig1a, n, method))
