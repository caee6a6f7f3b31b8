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
from tdesign.geometry import attachment_points, forward, inverse, inverse_trig, is_antagonistic, wrap_angle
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


#: A pose of fig5 where det W is exactly 0.0 in floating point (not merely tiny).
EXACT_SINGULAR = (np.pi / 10, -0.45 * np.pi)


def test_tensions_at_an_exactly_singular_pose_are_infinite_and_quiet(fig5: Design) -> None:
    # filterwarnings = error: a division by det W = 0.0 must not warn (divide="ignore")
    assert det_w(fig5, *EXACT_SINGULAR) == 0.0
    assert np.isposinf(tensions(fig5, *EXACT_SINGULAR)).all()
    assert hadamard_ratio(fig5, *EXACT_SINGULAR) == 0.0


def test_weightless_tensions_at_an_exactly_singular_pose_are_nan_and_quiet(fig5: Design) -> None:
    # no weight: N = 0 and det W = 0.0, a 0/0 that must not warn either (invalid="ignore")
    assert np.isnan(tensions(fig5.replace(mass=0.0), *EXACT_SINGULAR)).all()
    np.testing.assert_array_equal(tensions(fig5.replace(mass=0.0), *POSE), 0.0)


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


def test_inverse_exactly_on_the_tolerant_annulus_edges_is_valid(fig1a: Design) -> None:
    # the annulus test is inclusive (>= and <=) at both relative tolerances; on the x axis
    # through C0, d = sqrt(x^2) is x exactly, so P sits on each edge to the last bit
    inner = abs(fig1a.l0 - fig1a.h1) * (1 - 1e-12)
    outer = (fig1a.l0 + fig1a.h1) * (1 + 1e-12)
    for r, cos_phi in ((inner, -1.0), (outer, 1.0)):
        ct, st, cp, _, valid = inverse_trig(fig1a, r, fig1a.h0)
        assert valid.all()
        np.testing.assert_allclose(cp, cos_phi, atol=1e-6)  # C1 on the line C0-P
        np.testing.assert_allclose(ct**2 + st**2, 1.0, atol=1e-9)
    assert not inverse_trig(fig1a, np.nextafter(outer, 1.0), fig1a.h0)[4].any()
    assert not inverse_trig(fig1a, np.nextafter(inner, 0.0), fig1a.h0)[4].any()


def test_inverse_at_c0_with_l0_equal_h1_is_invalid() -> None:
    # l0 = h1: the inner radius is 0, so only d > 0 keeps P = C0 (no direction C0-P) out
    d = Design(l0=0.03, h1=0.03)
    ct, *_, valid = inverse_trig(d, 0.0, d.h0)
    assert not valid.any()
    assert np.isnan(ct).all()


def test_inverse_and_wrap_compute_in_double_precision(fig1a: Design) -> None:
    rng = np.random.default_rng(4)
    x = rng.uniform(-0.05, 0.05, 40).astype(np.float32)
    y = rng.uniform(-0.01, 0.09, 40).astype(np.float32)
    for single, double in zip(inverse_trig(fig1a, x, y), inverse_trig(fig1a, x.astype(float), y.astype(float)),
                              strict=True):
        np.testing.assert_array_equal(single, double)
    a = np.linspace(-3, 3, 7, dtype=np.float32)
    b = np.linspace(-2, 2, 7, dtype=np.float32)
    pts = attachment_points(fig1a, a, b)
    assert pts.dtype == np.float64
    np.testing.assert_array_equal(pts, attachment_points(fig1a, a.astype(float), b))
    np.testing.assert_array_equal(pts, attachment_points(fig1a, a, b.astype(float)))
    p = forward(fig1a, a, b)
    assert p.dtype == np.float64
    np.testing.assert_array_equal(p, forward(fig1a, a.astype(float), b))
    np.testing.assert_array_equal(p, forward(fig1a, a, b.astype(float)))
    wrapped = wrap_angle(a)
    assert wrapped.dtype == np.float64
    np.testing.assert_array_equal(wrapped, wrap_angle(a.astype(float)))


@pytest.mark.parametrize(("theta", "zero"), [(np.pi / 2, 1), (-np.pi / 2, 2)])
def test_antagonistic_needs_both_lateral_attachments_strictly_above_the_base(theta: float, zero: int) -> None:
    # b1/2 = h0 - l0 = 0.25 and phi = -pi/2: at theta = +-pi/2 one lateral attachment sits
    # exactly on the base line (y = 0.0), the other above it; "above" is strict
    d = Design(b1=0.5, h0=0.75, h1=0.25, l0=0.5)
    y = attachment_points(d, theta, -np.pi / 2)[..., 1]
    assert y[zero] == 0.0
    assert y[3 - zero] > 0.0
    assert not is_antagonistic(d, theta, -np.pi / 2)
    assert is_antagonistic(d, 0.0, 0.0)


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
    assert shaped.slack.shape == (7, 1)
    assert shaped.status.shape == (7, 1)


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


def _highs_slack(w: np.ndarray, w_p: np.ndarray, t_min: float, t_max: float) -> float:
    """The optimal slack of the module docstring's LP, built row by row and solved by HiGHS."""
    from scipy.optimize import linprog

    rho = 1e-3
    rows, rhs = [], []
    for i in range(3):
        rows += [[*w[i], -rho], [*(-w[i]), -rho]]
        rhs += [-w_p[i], w_p[i]]
        upper, lower = np.zeros(4), np.zeros(4)
        upper[i], upper[3], lower[i], lower[3] = 1.0, -1.0, -1.0, -1.0
        rows += [upper, lower]
        rhs += [t_max, -t_min]
    res = linprog([0.0, 0.0, 0.0, 1.0], A_ub=np.array(rows), b_ub=np.array(rhs),
                  bounds=[(None, None)] * 3 + [(0.0, None)], method="highs",
                  options={"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10})
    assert res.status == 0
    return float(res.x[3])


@pytest.mark.parametrize(("t_min", "t_max"), [(0.0, 200.0), (0.5, 200.0), (0.0, 0.3)])
def test_lp_slack_matches_an_independent_highs_solve(fig5: Design, t_min: float, t_max: float) -> None:
    design = fig5.replace(t_min=t_min, t_max=t_max)
    rng = np.random.default_rng(3)
    th, ph = rng.uniform(-np.pi, np.pi, (2, 30))
    res = feasibility(design, th, ph)
    w = wrench_matrix(design, th, ph)
    ref = np.array([_highs_slack(w[k], gravity_wrench(design), design.t_min, design.t_max) for k in range(30)])
    assert (ref > 1e-3).sum() >= 10  # mostly infeasible poses: the slack is a real number
    # 1e-9 N; relative 1e-9 for the slacks of tens of N that t_max = 0.3 N gives
    np.testing.assert_allclose(res.slack, ref, rtol=0.0 if t_max > 1.0 else 1e-9, atol=1e-9)
    np.testing.assert_array_equal(res.feasible, ref <= slack_tolerance(design))


def test_the_solver_is_quiet(fig5: Design, capfd: pytest.CaptureFixture[str]) -> None:
    feasibility(fig5, np.array([POSE[0], 0.0]), np.array([POSE[1], 0.0]))
    out, err = capfd.readouterr()
    assert out == ""
    assert err == ""


def test_solver_settings_are_the_documented_tight_ones() -> None:
    from tdesign.lp import solver_settings

    s = solver_settings()
    assert (s.tol_gap_abs, s.tol_gap_rel, s.tol_feas) == (1e-11, 1e-11, 1e-11)
    assert s.verbose is False
    assert s.presolve_enable is False


def test_block_diagonal_keeps_trailing_zero_rows_and_columns() -> None:
    from tdesign.lp import block_diagonal

    block = np.zeros((3, 4, 5))
    block[:, 0, 0] = [1.0, 2.0, 3.0]
    block[:, 1, 2] = -1.0
    a = block_diagonal(block)
    assert a.shape == (12, 15)
    expected = np.zeros((12, 15))
    for k in range(3):
        expected[4 * k : 4 * k + 4, 5 * k : 5 * k + 5] = block[k]
    np.testing.assert_array_equal(a.toarray(), expected)


def test_a_failed_solve_reports_the_solver_status() -> None:
    from tdesign.lp import feasibility_from_wrench

    w = np.stack([np.full((3, 3), np.nan), np.eye(3)])
    res = feasibility_from_wrench(w, np.array([0.0, -0.49, 0.0]), 0.0, 20.0, 1e-9, batch=1)
    assert res.status.tolist() == ["NumericalError", "feasible"]
    assert res.feasible.tolist() == [False, True]
    assert res.slack[0] == np.inf


def test_a_slack_equal_to_the_tolerance_is_feasible(fig5: Design) -> None:
    from tdesign.lp import feasibility_from_wrench

    w = wrench_matrix(fig5, np.array([0.3]), np.array([0.4]))
    args = (gravity_wrench(fig5), fig5.t_min, fig5.t_max)
    slack = float(feasibility_from_wrench(w, *args, 1e-9, batch=1).slack[0])
    assert slack > 0.1
    assert feasibility_from_wrench(w, *args, slack, batch=1).status.tolist() == ["feasible"]
    assert feasibility_from_wrench(w, *args, np.nextafter(slack, 0.0), batch=1).status.tolist() == ["infeasible"]


def test_batch_one_solves_every_pose_on_its_own(fig5: Design) -> None:
    rng = np.random.default_rng(9)
    th, ph = rng.uniform(-np.pi, np.pi, (2, 6))
    together = feasibility(fig5, th, ph, batch=1)
    for k in range(6):
        alone = feasibility(fig5, th[k : k + 1], ph[k : k + 1], batch=1)
        assert together.slack[k] == alone.slack[0]
        np.testing.assert_array_equal(together.witness[k], alone.witness[0])


@pytest.mark.parametrize(("batch", "solves"), [(1, 3), (2, 3), (3, 2), (100, 2)])
def test_only_the_ambiguous_pose_of_a_block_is_solved_again(
    fig5: Design, monkeypatch: pytest.MonkeyPatch, batch: int, solves: int
) -> None:
    # a pose 1e-7 N outside the bound (slack between the tolerance and 1e6 times it) and two
    # grossly infeasible ones: one Clarabel solve per block, plus one for the delicate pose
    # when it shared a block; batch=1 never re-solves
    import clarabel

    calls = []
    real = clarabel.DefaultSolver

    def counting(*args: object) -> object:
        calls.append(1)
        return real(*args)

    monkeypatch.setattr(clarabel, "DefaultSolver", counting)
    design = _near_boundary(fig5, -1e-7)
    th = np.array([POSE[0], 0.1, -0.2])
    ph = np.array([POSE[1], 1.0, 2.0])
    res = feasibility(design, th, ph, batch=batch)
    assert res.status.tolist() == ["infeasible"] * 3
    assert slack_tolerance(design) < res.slack[0] < 1e6 * slack_tolerance(design) < res.slack[1:].min()
    assert len(calls) == solves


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
