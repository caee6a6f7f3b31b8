"""Tests that pin the numerics mutation testing found loose.

Each kills a class of surviving mutants: the Hadamard ratio, the inverse map on the
annulus boundary, at P = C0 and with l0 = h1, the LP with t_min > 0, its status
strings, slack and tolerances, its batch and re-solve paths, and the seam joins of the
workspace components.
"""

from __future__ import annotations

import numpy as np
import pytest

from tdesign.design import Design
from tdesign.geometry import forward, inverse, inverse_trig
from tdesign.lp import DEFAULT_BATCH, feasibility, slack_tolerance
from tdesign.statics import det_w, gravity_wrench, hadamard_ratio, tensions, wrench_matrix

#: A regular pose of fig5 where the closed-form tensions are all positive and below t_max
#: (Hadamard ratio 0.04: well away from the parallel singularities).
POSE = (-2.075, -1.607)


# ---- Hadamard ratio ------------------------------------------------------------------------


def test_hadamard_ratio_is_det_over_the_column_norms(fig1a: Design) -> None:
    rng = np.random.default_rng(11)
    th, ph = rng.uniform(-np.pi, np.pi, (2, 200))
    w = wrench_matrix(fig1a, th, ph)
    expected = np.abs(np.linalg.det(w)) / np.prod(np.linalg.norm(w, axis=-2), axis=-1)
    got = hadamard_ratio(fig1a, th, ph)
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-15)
    assert got.shape == (200,)
    assert np.all((got >= 0.0) & (got <= 1.0))
    assert got.max() > 0.05  # not zero everywhere


def test_hadamard_ratio_vanishes_at_a_singular_pose_only(fig5: Design) -> None:
    assert hadamard_ratio(fig5, 0.0, -np.pi / 2) == pytest.approx(0.0, abs=1e-15)
    assert hadamard_ratio(fig5, *POSE) == pytest.approx(0.040031, abs=2e-5)
    assert det_w(fig5, *POSE) != 0.0


# ---- inverse map: annulus boundary, P = C0, l0 = h1 -------------------------------------------


@pytest.mark.parametrize("radius", ["outer", "inner"])
def test_inverse_on_the_serial_circles_gives_one_double_branch(fig1a: Design, radius: str) -> None:
    r = fig1a.l0 + fig1a.h1 if radius == "outer" else abs(fig1a.l0 - fig1a.h1)
    a = np.linspace(-np.pi, np.pi, 97)
    x, y = r * np.cos(a), fig1a.h0 + r * np.sin(a)
    theta, phi, valid = inverse(fig1a, x, y)
    assert valid.all()
    gap = np.angle(np.exp(1j * (theta[:, 0] - theta[:, 1])))
    np.testing.assert_allclose(gap, 0.0, atol=2e-6)  # the branches meet
    for b in (0, 1):
        np.testing.assert_allclose(forward(fig1a, theta[:, b], phi[:, b]), np.stack([x, y], -1),
                                   rtol=0, atol=1e-12)
    # just outside the annulus: no branch
    out = (1.0 + 1e-9) if radius == "outer" else (1.0 - 1e-9)
    assert not inverse(fig1a, out * r * np.cos(a), fig1a.h0 + out * r * np.sin(a))[2].any()


def test_inverse_at_c0_is_invalid_and_quiet(fig1a: Design) -> None:
    theta, phi, valid = inverse(fig1a, 0.0, fig1a.h0)
    assert not valid.any()
    assert np.isnan(theta).all()
    assert np.isnan(phi).all()


def test_inverse_with_l0_equal_h1_reaches_close_to_c0() -> None:
    d = Design(l0=0.03, h1=0.03)
    rng = np.random.default_rng(5)
    r = rng.uniform(1e-4, 0.06, 50)
    a = rng.uniform(-np.pi, np.pi, 50)
    x, y = r * np.cos(a), d.h0 + r * np.sin(a)
    ct, st, cp, sp, valid = inverse_trig(d, x, y)
    assert valid.all()
    np.testing.assert_allclose(ct**2 + st**2, 1.0, atol=1e-12)
    np.testing.assert_allclose(cp**2 + sp**2, 1.0, atol=1e-12)
    theta, phi, _ = inverse(d, x, y)
    for b in (0, 1):
        np.testing.assert_allclose(forward(d, theta[:, b], phi[:, b]), np.stack([x, y], -1),
                                   rtol=0, atol=1e-12)
    # the branches are mirror images about the line C0-P: left (0) and right (1)
    c1 = np.stack([d.l0 * cp, d.h0 + d.l0 * sp], axis=-1)
    side = (x[:, None] * (c1[..., 1] - d.h0) - (y[:, None] - d.h0) * c1[..., 0])
    assert np.all(side[:, 0] > 0)
    assert np.all(side[:, 1] < 0)


# ---- the LP: t_min > 0, status strings, slack, tolerance --------------------------------------


def test_slack_tolerance_scales_with_the_design(fig5: Design) -> None:
    assert slack_tolerance(fig5) == pytest.approx(1e-10 * 200.0, rel=1e-15)
    assert slack_tolerance(fig5.replace(t_max=0.5)) == pytest.approx(1e-10, rel=1e-15)
    heavy = fig5.replace(mass=100.0, t_max=50.0)
    assert slack_tolerance(heavy) == pytest.approx(1e-10 * 981.0, rel=1e-12)


def test_lp_with_a_positive_t_min(fig5: Design) -> None:
    t = tensions(fig5, *POSE)
    low = float(t.min())  # about 0.112 N, the central cable
    below = fig5.replace(t_min=low - 0.01)
    res = feasibility(below, np.array([POSE[0]]), np.array([POSE[1]]))
    assert res.status.tolist() == ["feasible"]
    np.testing.assert_allclose(res.witness[0], t, rtol=1e-8, atol=1e-9)
    above = fig5.replace(t_min=low + 0.01)
    res = feasibility(above, np.array([POSE[0]]), np.array([POSE[1]]))
    assert res.status.tolist() == ["infeasible"]
    assert not res.feasible[0]
    # the slack is nearly the bound violation (0.01 N) of the balancing tensions: a bit
    # less, as the weight rho lets the balance give way a little; linear in the violation
    assert 0.95 * 0.01 < res.slack[0] <= 0.01
    twice = feasibility(fig5.replace(t_min=low + 0.02), np.array([POSE[0]]), np.array([POSE[1]]))
    assert twice.slack[0] == pytest.approx(2.0 * res.slack[0], rel=1e-5)


def test_lp_slack_is_the_violation_of_t_max(fig5: Design) -> None:
    t = tensions(fig5, *POSE)
    tight = fig5.replace(t_max=float(t.max()) - 0.05)
    res = feasibility(tight, np.array([POSE[0]]), np.array([POSE[1]]))
    assert res.status[0] == "infeasible"
    assert 0.95 * 0.05 < res.slack[0] <= 0.05
    # the least-violating witness still (nearly) balances the platform
    residual = wrench_matrix(tight, *POSE) @ res.witness[0] + gravity_wrench(tight)
    assert np.abs(residual).max() < 1e-3 * res.slack[0] * 1.0001


def test_lp_witness_is_accurate(fig5: Design) -> None:
    res = feasibility(fig5, np.array([POSE[0]]), np.array([POSE[1]]))
    assert res.feasible[0]
    assert 0.0 <= res.slack[0] <= slack_tolerance(fig5)
    residual = wrench_matrix(fig5, *POSE) @ res.witness[0] + gravity_wrench(fig5)
    np.testing.assert_allclose(residual, 0.0, atol=1e-9)
    np.testing.assert_allclose(res.witness[0], tensions(fig5, *POSE), rtol=1e-8)


# ---- the LP: batches and the re-solve of ambiguous poses -------------------------------------


def _near_boundary(design: Design, margin: float) -> Design:
    return design.replace(t_max=float(tensions(design, *POSE).max()) + margin)


def test_batches_of_any_size_agree_with_the_per_pose_solve(fig5: Design) -> None:
    rng = np.random.default_rng(8)
    th, ph = rng.uniform(-np.pi, np.pi, (2, 7))
    one = feasibility(fig5, th, ph, batch=1)
    for batch in (3, 7, 50):
        many = feasibility(fig5, th, ph, batch=batch)
        np.testing.assert_array_equal(many.status, one.status)
        np.testing.assert_allclose(many.slack, one.slack, rtol=1e-5, atol=1e-8)
    assert DEFAULT_BATCH == 100
    shaped = feasibility(fig5, th.reshape(7, 1), ph.reshape(7, 1))
    assert shaped.feasible.shape == (7, 1)
    assert shaped.witness.shape == (7, 1, 3)


@pytest.mark.parametrize(("margin", "status"), [(-1e-7, "infeasible"), (1e-7, "feasible")])
def test_a_pose_a_tenth_of_a_micronewton_from_the_bound_is_decided_inside_a_big_batch(
    fig5: Design, margin: float, status: str
) -> None:
    # one delicate pose among 99 grossly infeasible ones: the block's objective is large,
    # so only the re-solve on its own decides the delicate pose right
    design = _near_boundary(fig5, margin)
    rng = np.random.default_rng(2)
    th = np.concatenate([[POSE[0]], rng.uniform(-0.3, 0.3, 99)])
    ph = np.concatenate([[POSE[1]], rng.uniform(0.5, 2.5, 99)])
    alone = feasibility(design, th[:1], ph[:1], batch=1)
    together = feasibility(design, th, ph)
    assert alone.status[0] == status
    assert together.status[0] == status
    if status == "infeasible":
        assert 0.95e-7 < together.slack[0] <= 1e-7
        # decided on its own: the block's answer is 2.4e-3 off
        assert together.slack[0] == pytest.approx(alone.slack[0], rel=1e-6)
    assert not together.feasible[1:].any()


# ---- components: joined across both seams ----------------------------------------------------


@pytest.mark.parametrize("axis", ["phi", "theta"])
def test_components_join_across_each_seam(axis: str) -> None:
    from tdesign.regions import label_torus

    mask = np.zeros((20, 20), dtype=bool)
    if axis == "phi":
        mask[5:9, :3] = True  # touches phi = -pi
        mask[5:9, -3:] = True  # and phi = +pi: one band across the seam
    else:
        mask[:3, 5:9] = True
        mask[-3:, 5:9] = True
    mask[14:16, 12:14] = True  # an island that touches no seam
    labels, count = label_torus(mask)
    assert count == 2
    assert np.bincount(labels.ravel()).tolist() == [400 - 28, 24, 4]
    assert labels[14, 12] == 2  # numbered by first cell in row-major order


def test_eq2_computes_in_double_precision_whatever_the_input(fig1a: Design) -> None:
    from tdesign.statics import eq2

    th, ph = np.linspace(-3, 3, 7, dtype=np.float32), np.linspace(-2, 2, 7, dtype=np.float32)
    single = eq2(fig1a, th, ph)
    assert single.dtype == np.float64
    np.testing.assert_array_equal(single, eq2(fig1a, th.astype(float), ph.astype(float)))
    assert eq2(fig1a, np.arange(3), np.arange(3)).dtype == np.float64
