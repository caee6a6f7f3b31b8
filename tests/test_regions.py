"""Indeterminate poses and the regions cut at them (the model guide, "Regions")."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tdesign.design import BUILTIN_DESIGNS, Design
from tdesign.geometry import wrap_angle
from tdesign.regions import (
    NARROW,
    NARROW_RADIUS,
    NONE,
    Q_STAR,
    SUSPENDED,
    IndeterminatePose,
    Regions,
    cut_radius,
    indeterminate_poses,
    label_torus,
    narrow_extent,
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


# Small grids and synthetic masks: these run uncompiled under `make mutation` (NUMBA_DISABLE_JIT).
def _pose(theta: float, phi: float) -> IndeterminatePose:
    """A point of Z given by its angles only (regions() reads nothing else)."""
    return IndeterminatePose(theta, phi, 0.0, 0.0, (1.0, 0.0, 0.0))


def _cut_and_label_by_brute_force(feasible: np.ndarray, axis: np.ndarray,
                                  poses: tuple[IndeterminatePose, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Components and region codes from the definition, every cell against every pose."""
    th, ph = np.meshgrid(axis, axis, indexing="ij")
    eps = cut_radius(axis.size)
    cut = np.zeros(feasible.shape, dtype=bool)
    q_disc = np.zeros(feasible.shape, dtype=bool)
    for z in poses:
        disc = torus_distance(th, ph, z.theta, z.phi) <= eps
        cut |= disc
        if float(torus_distance(z.theta, z.phi, *Q_STAR)) < 1e-6:
            q_disc |= disc
    comps, _ = label_torus(feasible & ~cut)
    near_q = torus_distance(th, ph, *Q_STAR) <= NARROW_RADIUS
    narrow_ids = np.unique(comps[near_q & (comps > 0)])
    labels = np.where(feasible, SUSPENDED, NONE)
    labels[np.isin(comps, narrow_ids[narrow_ids > 0])] = NARROW
    labels[feasible & q_disc] = NARROW
    return comps, labels


@pytest.mark.parametrize("n", [400, 333])  # NARROW_RADIUS must exceed eps by a cell or two
def test_the_cut_discs_and_labels_are_those_of_the_definition(n: int) -> None:
    axis = -np.pi + (np.arange(n) + 0.5) * (2.0 * np.pi / n)
    th, ph = np.meshgrid(axis, axis, indexing="ij")
    rng = np.random.default_rng(n)
    # two bands through Q* that touch only there, a blob elsewhere, random dust
    bands = (np.abs(ph + np.pi / 2 - 0.8 * th) < 0.06) | (np.abs(ph + np.pi / 2 + 0.8 * th) < 0.06)
    feasible = bands | (torus_distance(th, ph, 2.0, 1.0) < 0.5) | (rng.random((n, n)) < 0.02 * (n % 2 == 0))
    poses = (_pose(*Q_STAR), _pose(2.0, 1.0), _pose(-np.pi, 3.1), _pose(0.3, -np.pi / 2))
    reg = regions(feasible, axis, poses)
    comps, labels = _cut_and_label_by_brute_force(feasible, axis, poses)
    assert reg.eps == cut_radius(n)
    assert reg.poses == poses
    assert np.array_equal(reg.components, comps)
    assert reg.n_components == int(comps.max())
    assert np.array_equal(reg.labels, labels)
    assert reg.components.dtype == np.uint16
    assert reg.labels.dtype == np.int8
    assert reg.n == n
    assert np.array_equal(reg.narrow, labels == NARROW)
    assert np.array_equal(reg.suspended, labels == SUSPENDED)
    assert set(reg.narrow_components) == set(np.unique(comps[labels == NARROW]).tolist()) - {0}
    assert (labels == NARROW).any()
    assert (labels == SUSPENDED).any()
    assert reg.narrow_components  # components reaching into the disc about Q*, not only its cut disc
    assert (reg.narrow & (reg.components > 0)).any()
    if n % 2:  # no dust: the bands are the first component
        assert reg.narrow_components == (1,)


def test_the_pose_record_is_plain_python() -> None:
    z = IndeterminatePose(0.25, -1.5, 0.01, 0.03, (0.9, 0.3, 0.1))
    d = z.to_dict()
    assert d == {"theta": 0.25, "phi": -1.5, "x": 0.01, "y": 0.03, "self_stress": [0.9, 0.3, 0.1]}
    assert type(d["self_stress"]) is list
    assert json.loads(json.dumps(d)) == d
    reg = regions(np.ones((20, 20), dtype=bool), -np.pi + (np.arange(20) + 0.5) * np.pi / 10, (z,))
    assert reg.summary_poses() == [d]


def _small_regions(design: Design, n: int) -> Regions:
    grid = classify_grid(design, n)
    return regions(grid.feasible, grid.theta, indeterminate_poses(design, 48))


def test_cells_of_scalars_and_arrays_agree_on_the_seams() -> None:
    reg = _small_regions(BUILTIN_DESIGNS["fig5"], 36)
    step = 2.0 * np.pi / 36
    special = [-np.pi, np.pi, np.nextafter(np.pi, 0.0), np.nextafter(-np.pi, 0.0), 0.0, -1e-300,
               2.0 * np.pi, -7.0, 11.0, 3 * step, -3 * step, step * 0.5, 17.5 * step - np.pi]
    rng = np.random.default_rng(2)
    values = special + rng.uniform(-10.0, 10.0, 40).tolist()
    for t in values:
        for p in values[::3]:
            i, j = reg.cell_index(t, p)
            assert reg._cell_of(t, p) == (int(i), int(j)), (t, p)
            # the cell holds the pose: its centre is within half a cell on each axis
            assert abs(float(wrap_angle(reg.theta[i] - t))) <= 0.5 * step + 1e-12
            assert abs(float(wrap_angle(reg.phi[j] - p))) <= 0.5 * step + 1e-12
    # the edges of the cells, over three turns, and the floats either side of them
    edges = -np.pi + np.arange(-36, 72) * step
    for t in np.concatenate([edges, np.nextafter(edges, np.inf), np.nextafter(edges, -np.inf)]):
        i, j = reg.cell_index(t, -t)
        assert reg._cell_of(float(t), float(-t)) == (int(i), int(j)), t
    i, j = reg.cell_index(np.array([[-np.pi, 0.0], [3.0, -3.0]]), np.array([[0.0, np.pi], [0.0, np.pi]]))
    assert i.shape == j.shape == (2, 2)
    assert i.tolist() == [[0, 18], [35, 0]]
    assert j.tolist() == [[18, 0], [18, 0]]


def test_distance_to_narrow_is_that_of_the_nearest_narrow_cell_centre() -> None:
    n = 60
    axis = -np.pi + (np.arange(n) + 0.5) * (2.0 * np.pi / n)
    th, ph = np.meshgrid(axis, axis, indexing="ij")
    feasible = np.abs(ph + np.pi / 2 - 0.8 * th) < 0.12
    reg = regions(feasible, axis, (_pose(*Q_STAR),))
    assert reg.narrow.any()
    ci, cj = np.nonzero(reg.narrow)
    rng = np.random.default_rng(9)
    t = rng.uniform(-4.0, 4.0, 300)
    p = -np.pi / 2 + 0.8 * t + rng.uniform(-0.6, 0.6, 300)
    got = reg.distance_to_narrow(t, p)
    i, j = reg.cell_index(t, p)
    want = np.array([float(torus_distance(reg.theta[a], reg.phi[b], axis[ci], axis[cj]).min())
                     for a, b in zip(i, j, strict=True)])
    exact = want <= 2.0 * reg.eps
    assert exact.sum() > 30
    assert (~exact).sum() > 30
    np.testing.assert_allclose(got[exact], want[exact], rtol=1e-12, atol=1e-15)
    assert (np.isinf(got[~exact]) | np.isclose(got[~exact], want[~exact], rtol=1e-12)).all()
    step = 2.0 * np.pi / n
    assert np.isinf(got[want > 2.0 * reg.eps + 2.0 * step]).all()  # the search reaches no further
    assert (got[reg.narrow[i, j]] == 0.0).all()
    # the scalar path (cached per cell) gives the same numbers, in any order of calls
    for k in list(range(40)) + list(range(40))[::-1]:
        assert float(reg.distance_to_narrow(float(t[k]), float(p[k]))) == got[k]
    assert np.isinf(reg.distance_to_narrow(float(np.pi / 2), 0.0))
    # one float and one array broadcast (they once gave one number, for the first pose only)
    mixed = reg.distance_to_narrow(float(t[0]), p[:3])
    assert mixed.shape == (3,)
    assert np.array_equal(mixed, reg.distance_to_narrow(np.full(3, t[0]), p[:3]))
    assert mixed[0] == got[0]
    assert reg.cell_index(0.0, np.zeros((2, 3)))[0].shape == (2, 3)
    huge = float(reg.distance_to_narrow(1e308, 1e308))  # theta + phi overflows: the array path
    assert huge == float(reg.distance_to_narrow(np.array(1e308), np.array(1e308)))
    assert reg.distance_to_narrow(np.array([[0.0]]), np.array([[-np.pi / 2]])).shape == (1, 1)


def test_region_of_small_grid_poses(fig5: Design) -> None:
    reg = _small_regions(fig5, 72)
    i, j = np.nonzero(reg.labels != NONE)
    ones = np.ones(i.size, dtype=int)  # feasibility given as numbers is read as truth values
    assert np.array_equal(reg.region_of(reg.theta[i], reg.phi[j], ones), reg.region_of(reg.theta[i], reg.phi[j], True))
    assert (reg.region_of(reg.theta[i], reg.phi[j], 0 * ones) == NONE).all()
    for feasible in (True, False):
        codes = reg.region_of(reg.theta[i], reg.phi[j], feasible)
        q = np.array([any(float(torus_distance(reg.theta[a], reg.phi[b], z.theta, z.phi)) <= reg.eps
                          for z in reg.poses) for a, b in zip(i, j, strict=True)])
        assert codes.dtype == np.int8
        if feasible:
            assert np.array_equal(codes[~q], reg.labels[i, j][~q])
        else:
            assert (codes == NONE).all()
    # in the cut discs: narrow at Q*, suspended at the other points of Z, whatever the cell says
    for z in reg.poses:
        code = reg.region_of(z.theta + 0.5 * reg.eps, z.phi, True)
        assert int(code) == (NARROW if float(torus_distance(z.theta, z.phi, *Q_STAR)) < 1e-6 else SUSPENDED)
    # an infeasible cell takes the code of the nearest labelled one, suspended far from any
    empty = np.argwhere(reg.labels == NONE)
    far = [tuple(c) for c in empty
           if not (reg.labels[max(c[0] - 5, 0):c[0] + 6, max(c[1] - 5, 0):c[1] + 6] != NONE).any()]
    assert far
    a, b = far[0]
    assert int(reg.region_of(reg.theta[a], reg.phi[b], True)) == SUSPENDED
    k = np.argwhere(reg.labels == NARROW)[0]
    a, b = k[0], (k[1] + 1) % reg.n
    while reg.labels[a, b] != NONE:
        b = (b + 1) % reg.n
    assert int(reg.region_of(reg.theta[a], reg.phi[b], True)) == reg.labels[a, (b - 1) % reg.n]


def test_contacts_are_the_components_near_each_point_of_z() -> None:
    n = 80
    axis = -np.pi + (np.arange(n) + 0.5) * (2.0 * np.pi / n)
    th, ph = np.meshgrid(axis, axis, indexing="ij")
    feasible = (np.abs(ph + np.pi / 2 - 0.8 * th) < 0.1) | (np.abs(ph + np.pi / 2 + 0.8 * th) < 0.1)
    feasible |= torus_distance(th, ph, 2.0, 1.0) < 0.4
    poses = (_pose(*Q_STAR), _pose(2.0, 1.0), _pose(-2.0, 2.0))
    reg = regions(feasible, axis, poses)
    reach = reg.eps + 2.0 * 2.0 * np.pi / n
    out = reg.contacts()
    assert [z for z, _ in out] == list(poses)
    for z, labels in out:
        near = (torus_distance(th, ph, z.theta, z.phi) <= reach) & (reg.components > 0)
        assert labels == tuple(sorted(set(reg.components[near].tolist())))
    assert len(out[0][1]) >= 2  # the arms of the two bands touch at Q*
    assert len(out[1][1]) == 1
    assert out[2][1] == ()
    # the rim: a lone cell 1.5 cells beyond the cut disc touches, one 2.5 cells beyond does not
    lone = np.zeros((n, n), dtype=bool)
    lone[10, 30] = lone[50, 60] = True
    step = 2.0 * np.pi / n
    eps = cut_radius(n)
    near, far = _pose(axis[10] + eps + 1.5 * step, axis[30]), _pose(axis[50], axis[60] - eps - 2.5 * step)
    rim = regions(lone, axis, (near, far)).contacts()
    assert rim == [(near, (1,)), (far, ())]


def test_narrow_extent_counts_columns_and_their_mean_width() -> None:
    narrow = np.zeros((8, 8), dtype=bool)
    assert narrow_extent(narrow) == (0.0, 0.0)
    narrow[0, [0, 7]] = True  # two cells across the phi seam in column 0
    narrow[7, 3] = True  # a column across the theta seam from it
    narrow[4, 2:5] = True
    step = 2.0 * math.pi / 8
    span, width = narrow_extent(narrow)
    assert span == pytest.approx(3 * step, rel=1e-15)
    assert width == pytest.approx((2 + 1 + 3) / 3 * step, rel=1e-15)
    assert narrow_extent(narrow.T) == pytest.approx((5 * step, 1.2 * step), rel=1e-15)


def test_region_of_looks_five_cells_around_an_infeasible_cell() -> None:
    n = 40
    axis = -np.pi + (np.arange(n) + 0.5) * (2.0 * np.pi / n)
    feasible = np.zeros((n, n), dtype=bool)
    feasible[20, 20] = True
    reg = regions(feasible, axis, ())
    labels = np.zeros((n, n), dtype=np.int8)
    labels[20, 20] = NARROW
    reg = Regions(theta=reg.theta, phi=reg.phi, labels=labels, components=reg.components,
                  n_components=reg.n_components, narrow_components=(1,), poses=(), eps=reg.eps)
    for cells, code in ((1, NARROW), (3, NARROW), (5, NARROW), (6, SUSPENDED), (9, SUSPENDED)):
        assert int(reg.region_of(axis[20 + cells], axis[20], True)) == code, cells
        assert int(reg.region_of(axis[20], axis[20 - cells], True)) == code, cells
    codes = reg.region_of(axis[[21, 30]], axis[[20, 20]], True)
    assert codes.tolist() == [NARROW, SUSPENDED]


@pytest.mark.parametrize("name", ["fig1a", "fig5"])
def test_the_self_stress_is_signed_by_its_largest_component(name: str) -> None:
    z = indeterminate_poses(BUILTIN_DESIGNS[name], 48)
    assert len(z) == 8
    for p in z:
        s = np.array(p.self_stress)
        assert s[int(np.argmax(np.abs(s)))] > 0.0
    assert any(p.self_stress[0] < 0.0 for p in z)  # so the sign is not that of the first cable
    keys = [(round(p.theta, 9), round(p.phi, 9)) for p in z]  # sorted by theta, then phi
    assert keys == sorted(keys)
    assert len({k[0] for k in keys}) < len(keys)  # (some share a theta: phi decides)


def test_the_search_starts_at_the_local_minima_of_the_residual_grid(monkeypatch: pytest.MonkeyPatch) -> None:
    """As documented: the cells of the start grid whose residual is no larger than any of its
    eight neighbours' (on the torus) start the Gauss-Newton, and Q* does too."""
    from tdesign.kernels import design_params
    from tdesign.kernels import indeterminate as ki

    starts: list[np.ndarray] = []
    real = ki.gauss_newton

    def spy(params: np.ndarray, z0: np.ndarray, iters: int, z: np.ndarray, r: np.ndarray) -> None:
        starts.append(np.array(z0))
        real(params, z0, iters, z, r)

    monkeypatch.setattr(ki, "gauss_newton", spy)
    design, n = BUILTIN_DESIGNS["fig1a"], 30
    found = indeterminate_poses(design, n)
    p = design_params(design)
    axis = -np.pi + (np.arange(n) + 0.5) * (2.0 * np.pi / n)
    out = np.empty(4)
    f = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            ki.z_residual(p, axis[i], axis[j], out)
            f[i, j] = np.abs(out).sum()
    want = [(axis[i], axis[j]) for i in range(n) for j in range(n)
            if all(f[i, j] <= f[(i + di) % n, (j + dj) % n] for di in (-1, 0, 1) for dj in (-1, 0, 1))]
    want.append(Q_STAR)
    assert len(starts) == 1
    got = sorted((round(float(wrap_angle(t)), 9), round(float(wrap_angle(q)), 9)) for t, q in starts[0])
    assert got == sorted((round(float(wrap_angle(t)), 9), round(float(wrap_angle(q)), 9)) for t, q in want)
    assert 10 < len(want) < n * n / 4
    assert any(float(torus_distance(z.theta, z.phi, *Q_STAR)) < 1e-9 for z in found)


def test_region_of_in_a_cut_disc_is_narrow_at_q_star_and_suspended_elsewhere() -> None:
    n = 40
    axis = -np.pi + (np.arange(n) + 0.5) * (2.0 * np.pi / n)
    z_other = _pose(2.0, 1.0)
    base = regions(np.ones((n, n), dtype=bool), axis, (_pose(*Q_STAR), z_other))
    for fill, inside in ((SUSPENDED, (0.1, Q_STAR)), (NARROW, (0.1, (2.0, 1.0)))):
        labels = np.full((n, n), fill, dtype=np.int8)
        reg = Regions(theta=axis, phi=axis.copy(), labels=labels, components=base.components,
                      n_components=base.n_components, narrow_components=(), poses=base.poses, eps=0.2)
        offset, (t, p) = inside
        codes = reg.region_of(np.array([t + offset, t - 0.5 * offset, t + 0.3, t]),
                              np.array([p, p + offset, p, p - 0.25]), np.array([True, True, True, False]))
        disc = NARROW if fill == SUSPENDED else SUSPENDED
        assert codes.tolist() == [disc, disc, fill, NONE]


@pytest.mark.parametrize("largest", ["b0", "b1", "h0", "h1", "l0"])
def test_a_start_is_kept_when_its_residuals_are_within_1e_10_of_the_largest_length(
        largest: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """The Gauss-Newton's verdict, replaced by residuals just below, at and just above
    1e-10 * max(b0, b1, h0, h1, l0): the first two starts are kept, the third is not."""
    from tdesign.kernels import indeterminate as ki

    sizes = dict(b0=0.05, b1=0.04, h0=0.045, h1=0.035, l0=0.03)
    sizes[largest] = 0.2
    design = BUILTIN_DESIGNS["fig5"].replace(name=f"large_{largest}", **sizes)
    tol = 1e-10 * 0.2
    angles = np.array([[0.5, 1.0], [-1.0, 2.0], [2.5, -2.0]])

    def verdict(params: np.ndarray, z0: np.ndarray, iters: int, z: np.ndarray, r: np.ndarray) -> None:
        z[:] = 0.0
        r[:] = 1.0  # every other start: not converged
        z[:3] = angles
        r[:3] = 0.0
        r[0, 1], r[1, 3], r[2, 2] = 0.5 * tol, tol, np.nextafter(tol, 1.0)

    monkeypatch.setattr(ki, "gauss_newton", verdict)
    found = indeterminate_poses(design, 16)
    assert [(round(p.theta, 12), round(p.phi, 12)) for p in found] == [(-1.0, 2.0), (0.5, 1.0)]


def test_the_poses_are_sorted_by_theta_then_phi_to_nine_digits(monkeypatch: pytest.MonkeyPatch) -> None:
    from tdesign.kernels import indeterminate as ki

    # theta equal to nine digits decides by phi; otherwise theta decides, however close
    angles = np.array([[0.4, -2.0], [0.2, -1.0], [0.5 + 4e-10, 1.0], [0.5, 2.0], [0.5 - 2e-9, 2.5],
                       [-0.3, -0.2], [-0.3, -0.4], [1.7, -1.3]])  # the tied pair not in order

    def verdict(params: np.ndarray, z0: np.ndarray, iters: int, z: np.ndarray, r: np.ndarray) -> None:
        z[:] = 0.0
        r[:] = 1.0
        z[:len(angles)] = angles
        r[:len(angles)] = 0.0

    monkeypatch.setattr(ki, "gauss_newton", verdict)
    found = [(round(p.theta, 12), round(p.phi, 12)) for p in indeterminate_poses(BUILTIN_DESIGNS["fig5"], 16)]
    assert found == [(-0.3, -0.4), (-0.3, -0.2), (0.2, -1.0), (0.4, -2.0), (0.5 - 2e-9, 2.5),
                     (0.5 + 4e-10, 1.0), (0.5, 2.0), (1.7, -1.3)]


def test_components_are_uint16_up_to_65535_and_int32_past_it() -> None:
    """The component image of regions() (``_labels(mask, uint16)``) falls back to int32 past
    65535 components, and reads any mask for truth."""
    from tdesign.regions import _labels

    n = 512
    mask = np.zeros((n, n), dtype=bool)
    mask[::2, ::2] = True  # 256 x 256 lone cells: 65536 components
    many, count = _labels(mask, np.uint16)
    assert count == 65536
    assert many.dtype == np.int32
    assert int(many.max()) == 65536
    mask[0, 0] = False
    fewer, count = _labels(mask, np.uint16)
    assert count == 65535
    assert fewer.dtype == np.uint16
    assert int(fewer[0, 2]) == 1
    assert int(fewer[-2, -2]) == 65535


def test_distance_to_narrow_is_inf_past_two_cut_radii_and_two_cells() -> None:
    n = 60
    axis = -np.pi + (np.arange(n) + 0.5) * (2.0 * np.pi / n)
    labels = np.zeros((n, n), dtype=np.int8)
    labels[30, 30] = NARROW
    base = regions(labels > 0, axis, ())
    step = 2.0 * np.pi / n
    for eps in (0.5 * step, 3 * step, cut_radius(n)):
        reg = Regions(theta=axis, phi=axis.copy(), labels=labels, components=base.components,
                      n_components=base.n_components, narrow_components=(1,), poses=(), eps=eps)
        far = math.ceil(2.0 * eps / step) + 2  # cells: beyond the search window
        for k in range(far + 3):
            d = reg.distance_to_narrow(axis[30], axis[(30 + k) % n])
            e = reg.distance_to_narrow(np.array([axis[(30 - k) % n]]), np.array([axis[30]]))[0]
            if k * step <= 2.0 * eps:
                assert float(d) == pytest.approx(k * step, rel=1e-12), (eps, k)
            if k >= far:
                assert np.isinf(d), (eps, k)
            assert float(d) == float(e)
