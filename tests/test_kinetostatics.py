"""Elastic kinetostatics and stiffness: the paper's §5 table and the analytic derivatives."""

from __future__ import annotations

import numpy as np
import pytest

from tdesign.design import Design
from tdesign.geometry import is_antagonistic, wrap_angle
from tdesign.kinetostatics import (
    TENSION_TOL,
    Equilibrium,
    cable_kinematics,
    equilibria,
    equilibrium_residual,
    refine_equilibrium,
    stiffness_matrix,
    stiffness_modes,
)
from tdesign.statics import gravity_wrench, wrench_matrix

# Paper §5: forces (left, right) -> x [m], y [m], k1 [N/m], k2 [N/m], k3
PAPER = {
    (20.0, 10.0): (0.02263, 0.10486, 1.27567e6, 3323.0, 25.0),
    (100.0, 50.0): (0.02309, 0.10454, 1.27567e6, 16279.0, 21.0),
}


def _narrow_stable(design: Design, t_left: float, t_right: float) -> Equilibrium:
    found = [e for e in equilibria(design, t_left, t_right) if e.antagonistic and e.stable]
    assert len(found) == 1
    return found[0]


@pytest.mark.parametrize("forces", list(PAPER))
def test_fig5_reproduces_paper_table(fig5: Design, forces: tuple[float, float]) -> None:
    x, y, k1, k2, k3 = PAPER[forces]
    eq = _narrow_stable(fig5, *forces)
    np.testing.assert_allclose([eq.x, eq.y], [x, y], rtol=0, atol=3e-5)
    np.testing.assert_allclose(eq.k[:2], [k1, k2], rtol=5e-3)
    np.testing.assert_allclose(eq.k[2], k3, rtol=0, atol=1.0)
    assert eq.kind == ("along", "perpendicular", "rotational")
    assert eq.residual < 1e-9


def test_scaling_up_forces_stiffens_k2_about_fivefold(fig5: Design) -> None:
    low = _narrow_stable(fig5, 20.0, 10.0)
    high = _narrow_stable(fig5, 100.0, 50.0)
    assert high.k[1] / low.k[1] == pytest.approx(16279.0 / 3323.0, rel=5e-3)
    assert np.hypot(high.x - low.x, high.y - low.y) < 1e-3


@pytest.mark.parametrize("rigid", [False, True])
@pytest.mark.parametrize("design_name", ["fig5", "fig1a"])
def test_every_equilibrium_balances_the_platform(
    request: pytest.FixtureRequest, design_name: str, rigid: bool
) -> None:
    design: Design = request.getfixturevalue(design_name)
    eqs = equilibria(design, 30.0, 12.0, rigid=rigid)
    assert len(eqs) >= 2
    for eq in eqs:
        # independent check through the statics module, at the equilibrium's cable length
        geometry = design.replace(l0=eq.central_length)
        w = wrench_matrix(geometry, eq.theta, eq.phi)
        net = w @ np.array([eq.t_central, eq.t_left, eq.t_right]) + gravity_wrench(design)
        np.testing.assert_allclose(net, 0.0, rtol=0, atol=1e-9)
        assert eq.residual < 1e-9
        assert eq.antagonistic == bool(is_antagonistic(geometry, eq.theta, eq.phi))
        if rigid:
            assert eq.central_length == design.l0
        else:
            stretch = eq.central_length - design.l0
            assert eq.t_central == pytest.approx(design.k_central * stretch, rel=1e-12, abs=1e-9)


def test_equilibria_are_distinct_and_sorted(fig5: Design) -> None:
    eqs = equilibria(fig5, 20.0, 10.0)
    angles = np.array([[e.theta, e.phi] for e in eqs])
    gaps = np.abs(np.angle(np.exp(1j * (angles[:, None, :] - angles[None, :, :])))).max(axis=-1)
    assert (gaps + np.eye(len(eqs)) > 1e-6).all()
    assert eqs[0].antagonistic
    assert eqs[0].stable


def test_cable_gradient_and_hessian_match_finite_differences(fig1a: Design) -> None:
    rng = np.random.default_rng(7)
    q = np.column_stack(
        [rng.uniform(-0.03, 0.03, 5), rng.uniform(0.02, 0.09, 5), rng.uniform(-np.pi, np.pi, 5)]
    )
    _, grad, hess, _ = cable_kinematics(fig1a, q)
    h = 1e-6
    for j in range(3):
        dq = np.zeros(3)
        dq[j] = h
        lp, gp, _, _ = cable_kinematics(fig1a, q + dq)
        lm, gm, _, _ = cable_kinematics(fig1a, q - dq)
        np.testing.assert_allclose(grad[..., j], (lp - lm) / (2 * h), rtol=1e-6, atol=1e-8)
        np.testing.assert_allclose(hess[..., j, :], (gp - gm) / (2 * h), rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("design_name", ["fig5", "fig1a"])
def test_stiffness_matches_finite_differences_of_the_energy_gradient(
    request: pytest.FixtureRequest, design_name: str
) -> None:
    design: Design = request.getfixturevalue(design_name)
    eq = equilibria(design, 40.0, 25.0)[0]
    q0 = eq.q
    length0, _, _, _ = cable_kinematics(design, q0)
    k = np.array([design.k_central, design.k_lateral, design.k_lateral])
    free = length0 - np.array([eq.t_central, eq.t_left, eq.t_right]) / k

    def energy_gradient(q: np.ndarray) -> np.ndarray:
        length, _, _, _ = cable_kinematics(design, q)
        return equilibrium_residual(design, q, k * (length - free))

    np.testing.assert_allclose(energy_gradient(q0), 0.0, rtol=0, atol=1e-9)
    kmat = stiffness_matrix(design, q0, [eq.t_central, eq.t_left, eq.t_right])
    fd = np.empty((3, 3))
    for j, h in enumerate((1e-8, 1e-8, 1e-7)):
        dq = np.zeros(3)
        dq[j] = h
        fd[:, j] = (energy_gradient(q0 + dq) - energy_gradient(q0 - dq)) / (2 * h)
    np.testing.assert_allclose(kmat, kmat.T, rtol=0, atol=1e-9)
    np.testing.assert_allclose(kmat, fd, rtol=1e-5, atol=1e-8 * np.abs(kmat).max())
    np.testing.assert_allclose(eq.stiffness, kmat, rtol=1e-12, atol=1e-9)


def test_modes_are_descending_eigenpairs(fig5: Design) -> None:
    eq = _narrow_stable(fig5, 20.0, 10.0)
    modes = stiffness_modes(fig5, eq.q, [eq.t_central, eq.t_left, eq.t_right])
    assert (np.diff(modes.values) <= 0).all()
    np.testing.assert_allclose(
        eq.stiffness @ modes.vectors, modes.vectors * modes.values, rtol=0, atol=1e-6
    )
    np.testing.assert_allclose(modes.vectors.T @ modes.vectors, np.eye(3), rtol=0, atol=1e-12)
    assert modes.by_kind("perpendicular") == pytest.approx(eq.k[1], rel=1e-12)


def test_scaling_forces_without_mass_keeps_the_rigid_pose(fig1a: Design) -> None:
    massless = fig1a.replace(mass=0.0)
    base = equilibria(massless, 12.0, 7.0, rigid=True)
    scaled = equilibria(massless, 12.0 * 6.5, 7.0 * 6.5, rigid=True)
    assert len(base) == len(scaled)
    for a, b in zip(base, scaled, strict=True):
        np.testing.assert_allclose([b.theta, b.phi], [a.theta, a.phi], rtol=0, atol=1e-9)
        assert b.t_central == pytest.approx(6.5 * a.t_central, rel=1e-9)


def test_singular_pose_balances_any_equal_split(fig5: Design) -> None:
    w = wrench_matrix(fig5, 0.0, -np.pi / 2)
    q = np.array([0.0, fig5.h0 - fig5.l0 + fig5.h1, 0.0])
    for t_central in (fig5.weight, 10.0, 150.0):
        lateral = (t_central - fig5.weight) / 2.0
        t = np.array([t_central, lateral, lateral])
        np.testing.assert_allclose(w @ t + gravity_wrench(fig5), 0.0, rtol=0, atol=1e-12)
        np.testing.assert_allclose(equilibrium_residual(fig5, q, t), 0.0, rtol=0, atol=1e-12)


def test_refine_follows_the_branch(fig5: Design) -> None:
    start = _narrow_stable(fig5, 20.0, 10.0)
    moved = refine_equilibrium(fig5, 22.0, 11.0, start)
    assert moved is not None
    direct = _narrow_stable(fig5, 22.0, 11.0)
    np.testing.assert_allclose(moved.q, direct.q, rtol=0, atol=1e-10)


def test_non_finite_forces_are_refused(fig5: Design) -> None:
    with pytest.raises(ValueError, match="finite"):
        equilibria(fig5, float("nan"), 1.0)


# ---- stiffness felt at P (the model guide's reference) ----------------------------------

#: forces -> (kp_max, kp_min [N/m], k_perp [N/m], k_theta [N m/rad]), printed to 4-6 digits
MODEL_AT_P = {
    (20.0, 10.0): (185838.0, 2386.0, 2396.2, 25.149),
    (100.0, 50.0): (321096.0, 4997.0, 5133.4, 21.524),
}


@pytest.mark.parametrize("forces", list(MODEL_AT_P))
def test_fig5_stiffness_at_p_matches_the_reference(fig5: Design, forces: tuple[float, float]) -> None:
    eq = _narrow_stable(fig5, *forces)
    # half a unit of the last printed digit of 2386 is 2e-4 relative
    np.testing.assert_allclose([eq.kp_max, eq.kp_min, eq.k_perp, eq.k_theta], MODEL_AT_P[forces],
                               rtol=2.5e-4)
    # held free lengths: stable; pure force sources: unstable (K without the k_lateral terms)
    assert eq.stable
    assert not eq.stable_force_control


def test_perpendicular_stiffness_at_p_rises_2_14_fold_not_4_9(fig5: Design) -> None:
    lo, hi = _narrow_stable(fig5, 20.0, 10.0), _narrow_stable(fig5, 100.0, 50.0)
    assert hi.k_perp / lo.k_perp == pytest.approx(5133.4 / 2396.2, rel=2e-4)
    assert hi.k[1] / lo.k[1] == pytest.approx(16279.0 / 3323.0, rel=2e-3)


def test_stiffness_at_p_is_the_inverse_of_the_compliance_block(fig5: Design) -> None:
    from tdesign.kinetostatics import stiffness_at_p

    rng = np.random.default_rng(3)
    eq = _narrow_stable(fig5, 20.0, 10.0)
    ks, units = [], []
    for _ in range(20):
        a = rng.normal(size=(3, 3))
        ks.append(a @ a.T + 3.0 * np.eye(3) + np.diag([1e5, 1e3, 0.0]))
        angle = rng.uniform(-np.pi, np.pi)
        units.append([np.cos(angle), np.sin(angle)])
    ks.append(eq.stiffness)
    units.append(cable_kinematics(fig5, eq.q)[3][0])
    k, u = np.array(ks), np.array(units)
    at_p = stiffness_at_p(k, u)
    c = np.linalg.inv(k)
    kp = np.linalg.inv(c[:, :2, :2])
    np.testing.assert_allclose(at_p.cartesian, kp, rtol=1e-9)
    w = np.linalg.eigvalsh(kp)
    np.testing.assert_allclose(at_p.kp_max, w[:, 1], rtol=1e-9)
    np.testing.assert_allclose(at_p.kp_min, w[:, 0], rtol=1e-9)
    n = np.stack([-u[:, 1], u[:, 0]], axis=-1)
    np.testing.assert_allclose(at_p.k_perp, 1.0 / np.einsum("ni,nij,nj->n", n, c[:, :2, :2], n),
                               rtol=1e-9)
    np.testing.assert_allclose(at_p.k_theta, 1.0 / c[:, 2, 2], rtol=1e-9)


def test_stiffness_at_p_does_not_depend_on_the_length_unit(fig5: Design) -> None:
    # in mm every length is 1000 x larger and stiffness at P 1000 x smaller (N/mm); the
    # paper's eigenvalue k2 changes by another factor (mixed units)
    scale = 1e3
    mm = fig5.replace(b0=fig5.b0 * scale, b1=fig5.b1 * scale, h0=fig5.h0 * scale,
                      h1=fig5.h1 * scale, l0=fig5.l0 * scale, k_central=fig5.k_central / scale,
                      k_lateral=fig5.k_lateral / scale)
    lo_m, hi_m = _narrow_stable(fig5, 20.0, 10.0), _narrow_stable(fig5, 100.0, 50.0)
    lo_mm, hi_mm = _narrow_stable(mm, 20.0, 10.0), _narrow_stable(mm, 100.0, 50.0)
    assert hi_mm.k_perp / lo_mm.k_perp == pytest.approx(hi_m.k_perp / lo_m.k_perp, rel=1e-6)
    assert lo_mm.k_theta == pytest.approx(lo_m.k_theta * scale, rel=1e-6)
    assert hi_mm.k[1] / lo_mm.k[1] < 0.5 * (hi_m.k[1] / lo_m.k[1])


def test_equilibria_from_kernel_rows_are_those_of_the_dataclass_constructor(fig5: Design) -> None:
    import dataclasses

    found = equilibria(fig5, 20.0, 10.0)
    assert found
    for e in found:
        built = Equilibrium(**{f.name: getattr(e, f.name) for f in dataclasses.fields(Equilibrium)})
        assert set(vars(e)) == {f.name for f in dataclasses.fields(Equilibrium)}
        assert repr(built) == repr(e)
        with pytest.raises(dataclasses.FrozenInstanceError):
            e.x = 0.0  # type: ignore[misc]


# ---- the equilibrium's record, pose vector and admissibility (pinned by mutation testing) ----

KEYS = [
    "t_left", "t_right", "antagonistic", "stable", "stable_force_control", "x", "y", "theta",
    "phi", "t_central", "central_length", "residual", "k1", "k2", "k3", "k1_kind", "k2_kind",
    "k3_kind", "v1_x", "v1_y", "v1_theta", "v2_x", "v2_y", "v2_theta", "v3_x", "v3_y",
    "v3_theta", "kp_max", "kp_min", "k_perp", "k_theta",
]


@pytest.fixture
def narrow(fig5: Design) -> Equilibrium:
    return next(e for e in equilibria(fig5, 20.0, 10.0) if e.antagonistic and e.stable)


def test_equilibrium_record_has_every_field_under_its_name(narrow: Equilibrium) -> None:
    d = narrow.to_dict()
    assert list(d) == KEYS
    for name in ("t_left", "t_right", "antagonistic", "stable", "stable_force_control", "x", "y",
                 "theta", "phi", "t_central", "central_length", "residual", "kp_max", "kp_min",
                 "k_perp", "k_theta"):
        assert d[name] == getattr(narrow, name), name
    for j in range(3):
        assert d[f"k{j + 1}"] == narrow.k[j]
        assert d[f"k{j + 1}_kind"] == narrow.kind[j]
        for c, axis in enumerate(("x", "y", "theta")):
            assert d[f"v{j + 1}_{axis}"] == narrow.vectors[c, j]
    assert (d["k1_kind"], d["k2_kind"], d["k3_kind"]) == ("along", "perpendicular", "rotational")
    assert all(type(d[f"k{j}"]) is float for j in (1, 2, 3))


def test_equilibrium_pose_vector_and_mode_lookup(narrow: Equilibrium) -> None:
    np.testing.assert_array_equal(narrow.q, [narrow.x, narrow.y, narrow.theta])
    assert narrow.k_of("perpendicular") == narrow.k[1]
    assert narrow.k_of("rotational") == narrow.k[2]


def test_admissible_holds_within_the_tolerance_of_each_bound(fig5: Design, narrow: Equilibrium) -> None:
    assert TENSION_TOL == 1e-9
    t = max(narrow.t_central, narrow.t_left, narrow.t_right)
    assert narrow.admissible(fig5.replace(t_max=t + 1.0))
    on_max = fig5.replace(t_max=t)
    assert narrow.admissible(on_max)
    assert narrow.admissible(fig5.replace(t_max=t - 0.5e-9))  # within the default 1e-9
    assert not narrow.admissible(fig5.replace(t_max=t - 2e-9))
    assert not narrow.admissible(fig5.replace(t_max=t - 0.5e-9), tol=0.0)
    low = min(narrow.t_central, narrow.t_left, narrow.t_right)
    assert narrow.admissible(fig5.replace(t_min=low + 0.5e-9))
    assert not narrow.admissible(fig5.replace(t_min=low + 2e-9))
    assert narrow.admissible(fig5.replace(t_min=low + 0.05), tol=0.1)


def test_admissible_bounds_are_inclusive(fig5: Design, narrow: Equilibrium) -> None:
    top = max(narrow.t_central, narrow.t_left, narrow.t_right)
    low = min(narrow.t_central, narrow.t_left, narrow.t_right)
    assert narrow.admissible(fig5.replace(t_max=top), tol=0.0)
    assert narrow.admissible(fig5.replace(t_min=low, t_max=top), tol=0.0)
    assert not narrow.admissible(fig5.replace(t_max=float(np.nextafter(top, 0.0))), tol=0.0)


def _some_stiffness(n: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(12)
    a = rng.normal(size=(n, 3, 3))
    k = a @ np.swapaxes(a, -1, -2) + 3.0 * np.eye(3) + np.diag([1e5, 1e3, 0.0])
    angle = rng.uniform(-np.pi, np.pi, n)
    return k, np.stack([np.cos(angle), np.sin(angle)], axis=-1)


def test_stiffness_at_p_broadcasts_its_two_arguments() -> None:
    from tdesign.kinetostatics import stiffness_at_p

    k, u = _some_stiffness(6)
    full = stiffness_at_p(k, u)
    # one K against many directions, many K against one direction, and a 2-D batch
    many_u = stiffness_at_p(k[0], u)
    assert many_u.k_perp.shape == (6,)
    np.testing.assert_array_equal(many_u.k_perp[0], full.k_perp[0])
    np.testing.assert_array_equal(many_u.kp_max, np.full(6, full.kp_max[0]))
    many_k = stiffness_at_p(k, u[0])
    assert many_k.k_perp.shape == (6,)
    assert many_k.k_perp[0] == full.k_perp[0]
    grid = stiffness_at_p(k.reshape(2, 3, 3, 3), u.reshape(2, 3, 2))
    assert grid.cartesian.shape == (2, 3, 2, 2)
    np.testing.assert_array_equal(grid.cartesian.reshape(6, 2, 2), full.cartesian)
    np.testing.assert_array_equal(grid.k_theta.reshape(6), full.k_theta)
    cross = stiffness_at_p(k[:2, None], u[None, :3])
    assert cross.k_perp.shape == (2, 3)
    assert cross.k_perp[1, 2] == stiffness_at_p(k[1], u[2]).k_perp
    one = stiffness_at_p(k[4], u[4])
    assert one.cartesian.shape == (2, 2)
    np.testing.assert_array_equal(one.cartesian, full.cartesian[4])


def test_stiffness_at_p_computes_in_double_precision() -> None:
    from tdesign.kinetostatics import stiffness_at_p

    k, u = _some_stiffness(4)
    k32, u32 = k.astype(np.float32), u.astype(np.float32)
    single = stiffness_at_p(k32, u32)
    double = stiffness_at_p(k32.astype(float), u32.astype(float))
    assert single.k_perp.dtype == np.float64
    np.testing.assert_array_equal(single.cartesian, double.cartesian)
    np.testing.assert_array_equal(single.k_perp, double.k_perp)


def test_mode_lookup_by_kind_over_a_batch(fig5: Design) -> None:
    eqs = equilibria(fig5, 30.0, 12.0)
    q = np.array([e.q for e in eqs])
    t = np.array([[e.t_central, e.t_left, e.t_right] for e in eqs])
    modes = stiffness_modes(fig5, q, t)
    assert len(eqs) >= 2
    for kind in ("along", "perpendicular", "rotational"):
        got = modes.by_kind(kind)
        assert got.shape == (len(eqs),)
        index = ("along", "perpendicular", "rotational").index(kind)
        for i in range(len(eqs)):
            assert got[i] == modes.values[i][list(modes.kind[i]).index(index)]
    from tdesign.kinetostatics import MODE_KINDS

    names = np.array(MODE_KINDS)[modes.kind]  # integer indices into MODE_KINDS
    assert names.tolist() == [list(e.kind) for e in eqs]
    grid = stiffness_modes(fig5, q[None], t[None])
    np.testing.assert_array_equal(grid.by_kind("rotational"), modes.by_kind("rotational")[None])


def test_body_points_are_the_moving_attachments_at_theta_zero(fig5: Design, fig1a: Design) -> None:
    from tdesign.geometry import attachment_points, forward
    from tdesign.kinetostatics import body_points

    for d in (fig5, fig1a):
        body = body_points(d)
        np.testing.assert_array_equal(body, [[0.0, -d.h1], [-d.b1 / 2, 0.0], [d.b1 / 2, 0.0]])
        assert body.dtype == np.float64
        phi = 0.7
        np.testing.assert_allclose(attachment_points(d, 0.0, phi) - forward(d, 0.0, phi), body, atol=1e-15)


def test_cable_kinematics_refuses_a_pose_without_three_coordinates(fig5: Design) -> None:
    with pytest.raises(ValueError, match=r"trailing axis of length 3, got shape \(4, 2\)"):
        cable_kinematics(fig5, np.zeros((4, 2)))


def test_cable_kinematics_computes_in_double_precision(fig5: Design, narrow: Equilibrium) -> None:
    q = np.array([narrow.q, narrow.q + 0.01], dtype=np.float32)
    for single, double in zip(cable_kinematics(fig5, q), cable_kinematics(fig5, q.astype(float)), strict=True):
        assert single.dtype == np.float64
        np.testing.assert_array_equal(single, double)


def test_refine_keeps_the_model_it_is_asked_for(fig5: Design) -> None:
    rigid = next(e for e in equilibria(fig5, 20.0, 10.0, rigid=True) if e.antagonistic and e.stable)
    moved = refine_equilibrium(fig5, 22.0, 11.0, rigid, rigid=True)
    assert moved is not None
    assert moved.rigid is True
    assert moved.central_length == pytest.approx(fig5.l0, rel=1e-12)  # |C0 C1| = l0 held
    again = next(e for e in equilibria(fig5, 22.0, 11.0, rigid=True) if e.antagonistic and e.stable)
    np.testing.assert_allclose([moved.theta, moved.phi, moved.t_central],
                               [again.theta, again.phi, again.t_central], rtol=1e-9, atol=1e-12)
    elastic = _narrow_stable(fig5, 20.0, 10.0)
    step = refine_equilibrium(fig5, 22.0, 11.0, elastic)
    assert step is not None
    assert step.rigid is False
    assert step.central_length > fig5.l0  # the central cable stretches


def test_refine_refuses_a_jump_of_the_angles(fig5: Design) -> None:
    import dataclasses

    eq = _narrow_stable(fig5, 20.0, 10.0)
    # Newton from 0.3 rad off comes back (a step below the 0.5 rad limit); from 0.8 rad
    # off it also comes back, but the jump says it left its branch
    near = refine_equilibrium(fig5, 20.0, 10.0, dataclasses.replace(eq, theta=eq.theta + 0.3))
    assert near is not None
    assert near.theta == pytest.approx(eq.theta, abs=1e-9)
    assert refine_equilibrium(fig5, 20.0, 10.0, dataclasses.replace(eq, theta=eq.theta + 0.8)) is None


@pytest.mark.parametrize("rigid", [False, True])
def test_every_field_of_an_equilibrium_is_consistent_with_its_pose(fig1a: Design, rigid: bool) -> None:
    eqs = equilibria(fig1a, 20.0, 10.0, rigid=rigid)
    assert len(eqs) >= 2
    assert [e.stable_force_control for e in eqs].count(True) == 1  # the narrow stable one
    for e in eqs:
        assert -np.pi <= e.theta < np.pi
        assert -np.pi <= e.phi < np.pi
        assert e.rigid is rigid
        assert e.k.shape == (3,)
        assert e.stiffness.shape == e.vectors.shape == (3, 3)
        for flag in (e.antagonistic, e.stable, e.stable_force_control):
            assert flag is True or flag is False
        length = cable_kinematics(fig1a, e.q)[0]
        assert e.central_length == pytest.approx(length[0], rel=1e-12)
        assert e.lateral_lengths == pytest.approx(tuple(length[1:]), rel=1e-12)
        assert e.lateral_lengths[0] != e.lateral_lengths[1]
        # P from the angles and the central length
        x = e.central_length * np.cos(e.phi) - fig1a.h1 * np.sin(e.theta)
        y = fig1a.h0 + e.central_length * np.sin(e.phi) + fig1a.h1 * np.cos(e.theta)
        np.testing.assert_allclose([x, y], [e.x, e.y], rtol=0, atol=1e-12)


def test_starts_are_the_cell_centres_of_the_torus() -> None:
    from tdesign.kinetostatics import _angle_starts
    from tdesign.workspace import grid_axis

    starts = _angle_starts(4)
    centres = grid_axis(4)  # -3pi/4, -pi/4, pi/4, 3pi/4
    np.testing.assert_allclose(centres, [-0.75 * np.pi, -0.25 * np.pi, 0.25 * np.pi, 0.75 * np.pi], rtol=1e-15)
    assert starts.shape == (16, 2)
    np.testing.assert_array_equal(starts[:, 0], np.repeat(centres, 4))  # theta slowest
    np.testing.assert_array_equal(starts[:, 1], np.tile(centres, 4))


def test_a_soft_central_cable_is_also_started_from_the_grid(fig5: Design) -> None:
    # stretch above 5 % of l0: the elastic Newton starts from the whole grid as well
    soft = fig5.replace(k_central=200.0)
    eqs = equilibria(soft, 20.0, 10.0)
    assert eqs
    assert max(e.central_length for e in eqs) > 1.05 * soft.l0
    for e in eqs:
        assert e.residual <= 1e-9
        t = np.array([e.t_central, e.t_left, e.t_right])
        np.testing.assert_allclose(equilibrium_residual(soft, e.q, t), 0.0, atol=1e-9)
        assert e.t_central == pytest.approx(soft.k_central * (e.central_length - soft.l0), rel=1e-9)


@pytest.mark.parametrize(("k_central", "count"), [(2000.0, 5), (3500.0, 6)])
def test_soft_central_cables_find_the_equilibria_far_from_the_rigid_ones(
    fig5: Design, k_central: float, count: int
) -> None:
    # stretch 1.5 and 0.87 times l0 at (20, 10) N: the rigid solutions alone start Newton
    # near only 3 and 5 of the equilibria; the grid of starts finds the others
    eqs = equilibria(fig5.replace(k_central=k_central), 20.0, 10.0)
    assert len(eqs) == count
    assert all(e.residual <= 1e-9 for e in eqs)


@pytest.mark.parametrize("rigid", [False, True])
def test_distinct_equilibria_sharing_an_angle_are_all_kept(fig5: Design, rigid: bool) -> None:
    # weightless, equal forces: ten equilibria, several sharing theta = -pi or phi = pi/2
    # (and two at theta = -pi with the same slack central cable): kept apart by both angles
    eqs = equilibria(fig5.replace(mass=0.0), 10.0, 10.0, rigid=rigid)
    assert len(eqs) == 10
    angles = np.array([[e.theta, e.phi] for e in eqs])
    assert (np.abs(angles[:, 1] - np.pi / 2) < 1e-9).sum() >= 4
    assert (np.abs(np.abs(angles[:, 0]) - np.pi) < 1e-9).sum() >= 4
    gap = np.abs(np.angle(np.exp(1j * (angles[:, None, :] - angles[None, :, :])))).max(axis=-1)
    assert gap[~np.eye(10, dtype=bool)].min() > 1e-3


@pytest.mark.parametrize(("forces", "mass"), [((20.0, 10.0), None), ((150.0, 40.0), None), ((10.0, 10.0), 0.0)])
def test_the_elastic_newton_from_one_start_per_rigid_pose_finds_the_full_run_s_equilibria(
    fig5: Design, forces: tuple[float, float], mass: float | None
) -> None:
    # the elastic Newton runs from the first rigid solution of each pose only: the same
    # equilibria, bit for bit, as running it from every converged rigid start
    from tdesign.kernels import design_params
    from tdesign.kernels import equilibrium as ke
    from tdesign.kinetostatics import _angle_starts, _elastic_from_rigid, _newton

    d = fig5 if mass is None else fig5.replace(mass=mass)
    tl, tr = forces
    angles = _angle_starts(16)
    tc0 = ke.rigid_tension_guesses(design_params(d), angles, tl, tr)
    z, res, _ = _newton(d, np.concatenate([angles, tc0[:, None]], axis=-1), tl, tr, rigid=True)
    rigid = z[np.abs(res).max(axis=-1) <= 1e-9]
    starts = np.stack([rigid[:, 0], rigid[:, 1], d.l0 + rigid[:, 2] / d.k_central], axis=-1)
    full_z, full_res, _ = _newton(d, starts, tl, tr, rigid=False)
    ok = (np.abs(full_res).max(axis=-1) <= 1e-9) & (full_z[:, 2] > 0.0)
    full = full_z[ok][ke.distinct(wrap_angle(full_z[ok, 0]), wrap_angle(full_z[ok, 1]), 1e-7)]
    few_z, few_res, _ = _elastic_from_rigid(d, starts, tl, tr, 1e-9)
    assert len(few_z) < len(starts) // 10  # about 160 starts on 5 to 10 poses
    few_ok = (np.abs(few_res).max(axis=-1) <= 1e-9) & (few_z[:, 2] > 0.0)
    few = few_z[few_ok][ke.distinct(wrap_angle(few_z[few_ok, 0]), wrap_angle(few_z[few_ok, 1]), 1e-7)]
    assert np.array_equal(few, full)
    eqs = equilibria(d, tl, tr)
    expected = zip(wrap_angle(full[:, 0]), wrap_angle(full[:, 1]), strict=True)
    assert sorted((e.theta, e.phi) for e in eqs) == sorted(expected)


@pytest.mark.parametrize("failing", [(0.1, 1.2, -5.0), (0.86055566, 2.99884538, None)])
def test_the_elastic_newton_falls_back_to_every_start_when_a_representative_fails(
    fig5: Design, failing: tuple[float, float, float | None]
) -> None:
    # a representative that does not converge (a negative central length; or a start far
    # from any equilibrium whose Newton stalls with the residual at 26 N and rho > 0)
    # sends the run back to every start
    from tdesign.kinetostatics import _elastic_from_rigid, _newton

    theta, phi, rho = failing
    bad = np.array([[theta, phi, fig5.l0 if rho is None else rho]])
    good = np.array([[0.3, 1.5, fig5.l0]])
    starts = np.concatenate([bad, good, bad + np.array([[1e-9, 0.0, 0.0]])])
    first = _newton(fig5, bad, 20.0, 10.0, rigid=False)
    assert np.abs(first[1]).max() > 1e-9 or first[0][0, 2] <= 0.0  # it does fail
    z, _, _ = _elastic_from_rigid(fig5, starts, 20.0, 10.0, 1e-9)
    full = _newton(fig5, starts, 20.0, 10.0, rigid=False)
    assert len(z) == len(starts)
    np.testing.assert_array_equal(z, full[0])


def test_a_stiff_central_cable_starts_the_elastic_newton_once_per_rigid_pose(
    fig5: Design, monkeypatch: pytest.MonkeyPatch
) -> None:
    # the central cable stretches by t / k_central, far below 5 % of l0: no grid starts
    import tdesign.kinetostatics as kin

    sizes: list[tuple[int, bool]] = []
    newton = kin._newton

    def counting(design: Design, z0: np.ndarray, *args: object, **kwargs: object):  # type: ignore[no-untyped-def]
        sizes.append((len(z0), bool(kwargs["rigid"])))
        return newton(design, z0, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(kin, "_newton", counting)
    eqs = kin.equilibria(fig5, 20.0, 10.0)
    assert sizes[0] == (256, True)
    assert [rigid for _, rigid in sizes[1:]] == [False]
    assert sizes[1][0] == len(eqs) < 16


def test_refine_returns_none_rather_than_a_pose_off_the_default_tolerance(fig5: Design) -> None:
    # from the equilibrium at 5 N, Newton at 5/3 N stalls with a residual of 0.04: the
    # default tolerance (1e-9) refuses it
    start = next(e for e in equilibria(fig5, 5.0, 2.5) if abs(e.theta + 2.0705566) < 1e-6)
    assert refine_equilibrium(fig5, 5.0 / 3.0, 5.0 / 6.0, start) is None
    loose = refine_equilibrium(fig5, 5.0 / 3.0, 5.0 / 6.0, start, tol=1.0)
    assert loose is not None
    assert loose.residual > 1e-3


@pytest.mark.parametrize("rigid", [False, True])
def test_refining_an_equilibrium_at_its_own_forces_returns_it_bit_for_bit(fig5: Design, rigid: bool) -> None:
    # the start is already converged: no Newton step, the same pose and central tension
    # (the rigid model starts from the central tension, the elastic one from the length)
    for e in equilibria(fig5, 20.0, 10.0, rigid=rigid):
        again = refine_equilibrium(fig5, 20.0, 10.0, e, rigid=rigid)
        assert again is not None
        assert (again.theta, again.phi, again.t_central, again.central_length) == (
            e.theta, e.phi, e.t_central, e.central_length)


def test_the_stiffness_matrix_keeps_the_batch_shape(fig5: Design) -> None:
    eqs = equilibria(fig5, 20.0, 10.0)[:2]
    q = np.array([e.q for e in eqs])
    t = np.array([[e.t_central, e.t_left, e.t_right] for e in eqs])
    k = stiffness_matrix(fig5, q, t)
    assert k.shape == (2, 3, 3)
    for i in range(2):
        np.testing.assert_array_equal(k[i], stiffness_matrix(fig5, q[i], t[i]))


def test_one_converged_rigid_start_is_enough_to_skip_the_grid_starts(
    fig5: Design, monkeypatch: pytest.MonkeyPatch
) -> None:
    # the grid of elastic starts is for a soft cable or no rigid solution at all: a rigid
    # multi-start that converged from a single start still starts the elastic Newton there
    import tdesign.kinetostatics as kin

    sizes: list[int] = []
    newton = kin._newton

    def one_converged(design: Design, z0: np.ndarray, *args: object, **kwargs: object):  # type: ignore[no-untyped-def]
        z, res, t = newton(design, z0, *args, **kwargs)  # type: ignore[arg-type]
        if kwargs["rigid"]:
            first = int(np.argmax(np.abs(res).max(axis=-1) <= 1e-9))
            res = np.where(np.arange(len(res))[:, None] == first, res, 1.0)
        else:
            sizes.append(len(z0))
        return z, res, t

    monkeypatch.setattr(kin, "_newton", one_converged)
    eqs = kin.equilibria(fig5, 20.0, 10.0)
    assert sizes == [1]
    assert len(eqs) == 1
