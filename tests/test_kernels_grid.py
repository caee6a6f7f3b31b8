"""The compiled grid kernels give exactly the feasible sets of the numpy kernel they replaced."""

from __future__ import annotations

import numpy as np
import pytest
from legacy import (
    cartesian_numpy,
    classify_grid_numpy,
    classify_trig_numpy,
    components_numpy,
    label_torus_numpy,
)

from tdesign.design import BUILTIN_DESIGNS, Design
from tdesign.kernels import limit_threads
from tdesign.regions import label_torus
from tdesign.statics import gravity_wrench, wrench_matrix
from tdesign.workspace import (
    CONDITION_THRESHOLD,
    cartesian_workspace,
    classify_grid,
    classify_poses,
    components,
    grid_regions,
)


def random_designs(count: int, seed: int) -> list[Design]:
    """Designs around the built-in ones (sizes 0.3x to 3x, bounds and mass varied)."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(count):
        size = rng.uniform(0.01, 0.09, 5)
        out.append(Design(name=f"random{k}", b0=size[0], b1=size[1], h0=size[2], h1=size[3],
                          l0=size[4], mass=rng.uniform(0.01, 0.5), t_min=rng.choice([0.0, 1.0]),
                          t_max=rng.uniform(20.0, 300.0)))
    return out


DESIGNS = [BUILTIN_DESIGNS["fig1a"], BUILTIN_DESIGNS["fig5"], *random_designs(6, 12)]


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: d.name)
@pytest.mark.parametrize("n", [240, 301])
def test_grid_feasible_set_is_that_of_the_numpy_kernel(design: Design, n: int) -> None:
    for method in ("auto", "closed-form"):
        new = classify_grid(design, n, method)
        old = classify_grid_numpy(design, n, method)
        assert np.array_equal(new.feasible, old), f"{method}: {int((new.feasible != old).sum())} poses differ"


def test_serial_and_parallel_kernels_agree(fig1a: Design) -> None:
    n = 1100  # above the size where the parallel kernels take over
    runs = []
    for threads in (64, 1):
        limit_threads(threads)
        try:
            grid = classify_grid(fig1a, n)
            runs.append((grid, components(grid, grid_regions(fig1a, grid)), cartesian_workspace(fig1a, n)))
        finally:
            limit_threads(64)
    (g_par, c_par, x_par), (g_ser, c_ser, x_ser) = runs
    assert np.array_equal(g_par.feasible, g_ser.feasible)
    assert np.array_equal(g_par.antagonistic, g_ser.antagonistic)
    assert c_par == c_ser
    for key in ("feasible", "narrow", "reachable"):
        assert np.array_equal(getattr(x_par, key), getattr(x_ser, key))


@pytest.mark.parametrize("design", DESIGNS[:4], ids=lambda d: d.name)
def test_random_poses_match_the_numpy_kernel(design: Design) -> None:
    rng = np.random.default_rng(5)
    th, ph = rng.uniform(-np.pi, np.pi, (2, 150_000))
    th[:10] = np.nan
    for method in ("auto", "closed-form"):
        new = classify_poses(design, th, ph, method)
        old = classify_trig_numpy(design, np.cos(th), np.sin(th), np.cos(ph), np.sin(ph), method)
        assert np.array_equal(new, old)
    assert not new[:10].any()


@pytest.mark.parametrize("design", DESIGNS[:4], ids=lambda d: d.name)
@pytest.mark.parametrize("method", ["auto", "closed-form"])
def test_cartesian_grids_match_the_numpy_path(design: Design, method: str) -> None:
    new = cartesian_workspace(design, 250, method)
    old = cartesian_numpy(design, 250, method)
    for key, ref in old.items():
        assert np.array_equal(getattr(new, key), ref), key


def test_lp_method_gives_the_lp_verdict_everywhere(fig5: Design) -> None:
    auto = cartesian_workspace(fig5, 60, "auto")
    lp = cartesian_workspace(fig5, 60, "lp")
    assert lp.feasible.sum() > 0
    assert np.array_equal(lp.reachable, auto.reachable)
    assert (lp.feasible != auto.feasible).mean() < 0.01


def test_kernel_agrees_with_a_per_pose_linear_solve(fig1a: Design) -> None:
    # The slow, obvious version: solve W t = -w_p pose by pose and check the bounds.
    rng = np.random.default_rng(3)
    th, ph = rng.uniform(-np.pi, np.pi, (2, 3000))
    fast = classify_poses(fig1a, th, ph, "closed-form")
    w_all = wrench_matrix(fig1a, th, ph)
    slow = np.zeros(th.size, dtype=bool)
    margin = np.zeros(th.size)
    for k in range(th.size):
        w = w_all[k]
        if abs(np.linalg.det(w)) < CONDITION_THRESHOLD:
            margin[k] = 0.0
            continue
        t = np.linalg.solve(w, -gravity_wrench(fig1a))
        slow[k] = bool(np.all(t >= fig1a.t_min) and np.all(t <= fig1a.t_max))
        margin[k] = np.abs(np.concatenate([t - fig1a.t_min, fig1a.t_max - t])).min()
    clear = np.abs(margin) > 1e-6
    assert clear.sum() > 2900
    assert np.array_equal(fast[clear], slow[clear])
    assert 0.05 < slow.mean() < 0.5


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: d.name)
def test_components_are_those_of_the_label_image_path(design: Design) -> None:
    grid = classify_grid(design, 300)
    reg = grid_regions(design, grid)
    assert components(grid, reg) == components_numpy(grid, reg)


def _flood_fill_sizes(mask: np.ndarray) -> list[int]:
    """The slow, obvious version: breadth-first search on the torus."""
    n, m = mask.shape
    seen = np.zeros_like(mask)
    sizes = []
    for i in range(n):
        for j in range(m):
            if not mask[i, j] or seen[i, j]:
                continue
            seen[i, j] = True
            todo, size = [(i, j)], 0
            while todo:
                a, b = todo.pop()
                size += 1
                for da, db in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                    c, d = (a + da) % n, (b + db) % m
                    if mask[c, d] and not seen[c, d]:
                        seen[c, d] = True
                        todo.append((c, d))
            sizes.append(size)
    return sorted(sizes, reverse=True)


@pytest.mark.parametrize("density", [0.3, 0.5, 0.6])
def test_torus_labels_of_random_masks_match_scipy_and_a_flood_fill(density: float) -> None:
    rng = np.random.default_rng(int(density * 10))
    for shape in ((40, 40), (17, 31), (1, 9)):
        mask = rng.random(shape) < density
        labels, count = label_torus(mask)
        ref, ref_count = label_torus_numpy(mask)
        assert count == ref_count
        assert np.array_equal(labels, ref)
        sizes = sorted(np.bincount(labels.ravel(), minlength=count + 1)[1:].tolist(), reverse=True)
        assert sizes == _flood_fill_sizes(mask)


@pytest.mark.parametrize("design", DESIGNS[:4], ids=lambda d: d.name)
@pytest.mark.parametrize("n", [300, 601])
def test_regions_cut_in_place_are_those_of_the_full_grid_path(design: Design, n: int) -> None:
    from legacy import regions_numpy

    from tdesign.regions import indeterminate_poses, regions

    grid = classify_grid(design, n)
    poses = indeterminate_poses(design)
    new, old = regions(grid.feasible, grid.theta, poses), regions_numpy(grid.feasible, grid.theta, poses)
    assert np.array_equal(new.labels, old.labels)
    assert np.array_equal(new.components, old.components)
    assert (new.n_components, new.narrow_components) == (old.n_components, old.narrow_components)


@pytest.mark.parametrize("design", DESIGNS[:3], ids=lambda d: d.name)
def test_region_of_boundary_poses_is_that_of_the_distance_transform(design: Design) -> None:
    from scipy import ndimage

    from tdesign.regions import CUT_CELLS, NARROW, NONE, SUSPENDED, torus_distance

    grid = classify_grid(design, 400)
    reg = grid_regions(design, grid)
    pad = CUT_CELLS + 2  # the old lookup: a distance transform of the whole padded grid
    padded = np.pad(reg.labels, pad, mode="wrap")
    _, (ii, jj) = ndimage.distance_transform_edt(padded == NONE, return_indices=True)
    dist = np.hypot(ii - np.arange(padded.shape[0])[:, None], jj - np.arange(padded.shape[1])[None, :])
    near = np.where(dist <= pad, padded[ii, jj], SUSPENDED).astype(np.int8)[pad:-pad, pad:-pad]
    rng = np.random.default_rng(8)
    th, ph = rng.uniform(-np.pi, np.pi, (2, 200_000))
    i, j = reg.cell_index(th, ph)
    assert np.array_equal(reg._nearest_labels(i, j), near[i, j])
    assert (reg.labels[i, j] == NONE).sum() > 1000  # the window search itself ran
    # and the discs about Z, as the old per-pose loop decided them
    k = len(reg.poses)
    th[:k] = [z.theta + 0.5 * reg.eps for z in reg.poses]
    ph[:k] = [z.phi for z in reg.poses]
    ok = rng.random(th.size) < 0.7
    expected = np.where(ok, near[reg.cell_index(th, ph)], NONE).astype(np.int8)
    for z in reg.poses:
        inside = ok & (torus_distance(th, ph, z.theta, z.phi) <= reg.eps)
        code = NARROW if float(torus_distance(z.theta, z.phi, 0.0, -np.pi / 2)) < 1e-6 else SUSPENDED
        expected = np.where(inside, code, expected).astype(np.int8)
    assert np.array_equal(reg.region_of(th, ph, ok), expected)


def test_distance_to_narrow_is_that_of_the_distance_transform(fig5: Design) -> None:
    import math

    from scipy import ndimage

    grid = classify_grid(fig5, 600)
    reg = grid_regions(fig5, grid)
    step = 2.0 * np.pi / reg.n  # the old lookup: a distance transform of the padded grid
    pad = math.ceil(2.0 * reg.eps / step) + 2
    dist = ndimage.distance_transform_edt(~np.pad(reg.narrow, pad, mode="wrap")) * step
    ref = np.where(dist <= (pad - 1) * step, dist, np.inf)[pad:-pad, pad:-pad]
    rng = np.random.default_rng(9)
    th = rng.normal(0.0, 0.4, 50_000)
    ph = rng.normal(-np.pi / 2, 0.4, 50_000)
    got = reg.distance_to_narrow(th, ph)
    assert np.array_equal(got, ref[reg.cell_index(th, ph)])
    assert np.isfinite(got).mean() > 0.05
    assert (got > 0).mean() > 0.05


def test_distance_of_one_pose_is_that_of_the_array_path(fig5: Design) -> None:
    reg = grid_regions(fig5, classify_grid(fig5, 600))
    rng = np.random.default_rng(10)
    th = np.concatenate([rng.normal(0.0, 0.4, 2000), rng.uniform(-12.0, 12.0, 200), [np.pi, -np.pi, 0.0]])
    ph = np.concatenate([rng.normal(-np.pi / 2, 0.4, 2000), rng.uniform(-12.0, 12.0, 200), [np.pi, -np.pi, -np.pi]])
    batch = reg.distance_to_narrow(th, ph)
    one = np.array([float(reg.distance_to_narrow(float(t), float(p))) for t, p in zip(th, ph, strict=True)])
    again = np.array([float(reg.distance_to_narrow(float(t), float(p))) for t, p in zip(th, ph, strict=True)])
    assert np.array_equal(one, batch)
    assert np.array_equal(again, batch)  # remembered per cell
    assert np.isfinite(batch).mean() > 0.05


def test_a_grid_without_lp_poses_loads_neither_scipy_linalg_nor_the_lp() -> None:
    import subprocess
    import sys

    code = (
        "import sys; from tdesign.design import BUILTIN_DESIGNS; from tdesign.workspace import classify_grid; "
        "g = classify_grid(BUILTIN_DESIGNS['fig5'], 60); import numba.np.arraymath as a, numba.np.linalg as l; "
        "print(g.lp_poses, 'scipy.linalg' in sys.modules, 'tdesign.lp' in sys.modules, a._HAVE_BLAS, "
        "a.ensure_blas is l.ensure_blas, l.ensure_blas.__module__)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=300)
    assert out.stdout.split() == ["0", "False", "False", "True", "True", "numba.np.linalg"]
