"""Indeterminate poses and the regions cut at them (the model guide, "Regions")."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tdesign.design import BUILTIN_DESIGNS, Design
from tdesign.regions import (
    NARROW,
    Q_STAR,
    SUSPENDED,
    cut_radius,
    indeterminate_poses,
    label_torus,
    regions,
    torus_distance,
)
from tdesign.reproduction import MODEL_NARROW_SHARE
from tdesign.statics import cramer_numerators, wrench_matrix
from tdesign.workspace import classify_grid, design_regions, pose_report


def _random_designs(count: int, seed: int) -> list[Design]:
    """Designs near fig5's proportions that have a narrow region (never seen by the model guide)."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(count):
        b, h, l0 = rng.uniform(0.05, 0.1), rng.uniform(0.03, 0.08), rng.uniform(0.005, 0.03)
        out.append(BUILTIN_DESIGNS["fig5"].replace(
            name=f"random{k}", b0=b, b1=b * rng.uniform(0.8, 1.1), h0=h,
            h1=h * rng.uniform(0.8, 1.1), l0=l0,
        ))
    return out


def test_fig1a_has_the_eight_indeterminate_poses_of_the_model(fig1a: Design) -> None:
    z = indeterminate_poses(fig1a)
    assert len(z) == 8
    angles = [(p.theta, p.phi) for p in z]

    def has(theta: float, phi: float) -> bool:
        return any(float(torus_distance(t, p, theta, phi)) < 1e-6 for t, p in angles)

    for theta, phi in ((0.0, -math.pi / 2), (0.0, math.pi / 2), (math.pi, math.pi / 2),
                       (math.pi, -math.pi / 2), (-0.940058, -1.858102), (0.940058, -1.283490)):
        assert has(theta, phi), (theta, phi)
    band_end = min(z, key=lambda p: float(torus_distance(p.theta, p.phi, -0.940058, -1.858102)))
    # P = (+-17.144, 33.717) mm; the self-stress (1, 0.72, 0.34) is all tension
    assert abs(band_end.x) == pytest.approx(17.144e-3, abs=1e-6)
    assert band_end.y == pytest.approx(33.717e-3, abs=1e-6)
    s = np.array(band_end.self_stress) / band_end.self_stress[0]
    np.testing.assert_allclose(s, [1.0, 0.72, 0.34], atol=6e-3)


@pytest.mark.parametrize("name", ["fig1a", "fig5"])
def test_indeterminate_poses_are_singular_with_zero_numerators(name: str) -> None:
    d = BUILTIN_DESIGNS[name]
    z = indeterminate_poses(d)
    assert len(z) == 8
    th = np.array([p.theta for p in z])
    ph = np.array([p.phi for p in z])
    num, det = cramer_numerators(d, th, ph)
    size = max(d.b0, d.b1, d.h0, d.h1, d.l0)
    assert np.abs(det).max() <= 1e-10 * size
    assert np.abs(num).max() <= 1e-10 * size * d.weight
    # the self-stress spans the null space of W
    for p in z:
        w = wrench_matrix(d, p.theta, p.phi)
        np.testing.assert_allclose(w @ np.array(p.self_stress), 0.0, atol=1e-12)
        assert np.linalg.norm(p.self_stress) == pytest.approx(1.0, rel=1e-12)


@pytest.mark.parametrize("design", _random_designs(4, seed=7), ids=lambda d: d.name)
def test_a_finer_start_grid_finds_no_further_indeterminate_pose(design: Design) -> None:
    coarse = indeterminate_poses(design)
    fine = indeterminate_poses(design, start_grid=384)
    assert len(coarse) == len(fine)
    for a in coarse:
        assert min(float(torus_distance(a.theta, a.phi, b.theta, b.phi)) for b in fine) < 1e-8
    assert any(float(torus_distance(p.theta, p.phi, *Q_STAR)) < 1e-9 for p in coarse)


@pytest.mark.parametrize("name", ["fig1a", "fig5"])
def test_narrow_share_matches_the_reference_at_three_grids(name: str) -> None:
    for n, ref in MODEL_NARROW_SHARE[name].items():
        share = float(design_regions(BUILTIN_DESIGNS[name], n)[1].narrow.mean())
        # the reference is given to three significant digits
        assert share == pytest.approx(ref, rel=3e-3), n


@pytest.mark.parametrize("design", _random_designs(3, seed=1), ids=lambda d: d.name)
def test_narrow_share_of_unseen_designs_is_stable_across_grids(design: Design) -> None:
    z = indeterminate_poses(design)
    shares = []
    for n in (600, 1200, 2000):
        g = classify_grid(design, n)
        shares.append(float(regions(g.feasible, g.theta, z).narrow.mean()))
    assert min(shares) > 0.0
    assert max(shares) / min(shares) - 1.0 <= 0.03


def test_fig1a_narrow_region_is_two_bands_reaching_q_star(fig1a: Design) -> None:
    g, reg = design_regions(fig1a, 1200)
    assert len(reg.narrow_components) == 2
    th, ph = np.meshgrid(g.theta, g.phi, indexing="ij")
    dist = torus_distance(th, ph, *Q_STAR)
    for k in reg.narrow_components:
        assert float(dist[reg.components == k].min()) <= reg.eps + 2 * 2 * math.pi / 1200
    # the narrow region is neither the antagonistic set nor disjoint from it
    antag_share = float((reg.narrow & g.antagonistic).sum() / reg.narrow.sum())
    assert antag_share == pytest.approx(1.0, abs=1e-12)
    pockets = g.feasible & g.antagonistic & (reg.labels == SUSPENDED)
    assert pockets.sum() > 0  # the antagonistic pockets of the large region stay suspended


def test_cut_radius_is_three_cells_or_a_hundredth_of_a_radian() -> None:
    assert cut_radius(600) == pytest.approx(3 * 2 * math.pi / 600, rel=1e-15)
    assert cut_radius(4000) == pytest.approx(0.01, rel=1e-15)


def test_label_torus_joins_both_seams_and_numbers_by_first_cell() -> None:
    mask = np.zeros((6, 6), dtype=bool)
    mask[0, 2] = mask[5, 2] = True  # across the theta seam
    mask[3, 0] = mask[3, 5] = True  # across the phi seam
    mask[1, 4] = True  # alone
    labels, count = label_torus(mask)
    assert count == 3
    assert labels[0, 2] == labels[5, 2] == 1
    assert labels[1, 4] == 2
    assert labels[3, 0] == labels[3, 5] == 3
    assert (labels[~mask] == 0).all()


def test_cut_separates_components_that_touch_only_at_a_point_of_z(fig1a: Design) -> None:
    # fig1a's two narrow bands touch at Q*: without the cut the grid joins them (or not)
    # by chance; with it they are always two components
    for n in (600, 1200, 2000):
        assert len(design_regions(fig1a, n)[1].narrow_components) == 2


def test_the_exact_q_star_pose_is_feasible_and_narrow(fig5: Design) -> None:
    report = pose_report(fig5, 0.0, -math.pi / 2)
    assert report["feasible"]
    assert report["region"] == "narrow"
    assert report["region_grid"] == 1200


def test_region_of_follows_the_component_and_the_q_star_disc(fig5: Design) -> None:
    g, reg = design_regions(fig5, 1200)
    i, j = np.nonzero(reg.labels == NARROW)
    codes = reg.region_of(g.theta[i], g.phi[j], True)
    assert (codes == NARROW).all()
    i, j = np.nonzero(reg.labels == SUSPENDED)
    assert (reg.region_of(g.theta[i], g.phi[j], True) == SUSPENDED).all()
    assert (reg.region_of(g.theta[i], g.phi[j], False) == 0).all()
    assert float(reg.distance_to_narrow(*Q_STAR)) <= reg.eps


def test_the_compiled_residual_is_the_scaled_cramer_numerators_and_det() -> None:
    from tdesign.kernels import design_params
    from tdesign.kernels.indeterminate import z_residual

    rng = np.random.default_rng(5)
    for d in (BUILTIN_DESIGNS["fig1a"], *_random_designs(2, seed=3)):
        p = design_params(d)
        th, ph = rng.uniform(-np.pi, np.pi, 50), rng.uniform(-np.pi, np.pi, 50)
        num, det = cramer_numerators(d, th, ph)
        out = np.empty(4)
        for k in range(50):
            z_residual(p, th[k], ph[k], out)
            np.testing.assert_allclose(out[:3], num[k] / d.weight, rtol=1e-12, atol=1e-15)
            assert out[3] == pytest.approx(det[k], rel=1e-12, abs=1e-15)
