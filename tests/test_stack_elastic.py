"""Elastic kinetostatics of a stack (tdesign.stack.elastic and its kernel)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from tdesign.design import BUILTIN_DESIGNS, Design
from tdesign.kinetostatics import equilibria
from tdesign.stack import BUILTIN_STACKS, Stack, scaled, stack_pose
from tdesign.stack import elastic as se

FIG5 = BUILTIN_DESIGNS["fig5"]
PAPER_FORCES = ((20.0, 10.0), (100.0, 50.0))


def _mixed3() -> Stack:
    """Three different modules: fig5, a smaller fig5, and fig1a, with their own masses."""
    return Stack(
        (
            FIG5.replace(name="m1", mass=0.03),
            scaled(FIG5, 0.7, name="m2", mass=0.02, l0=0.009),
            BUILTIN_DESIGNS["fig1a"].replace(name="m3", mass=0.04, t_max=200.0),
        ),
        name="mixed3",
    )


@pytest.fixture(scope="module")
def single_pairs() -> list[tuple[object, se.StackEquilibrium]]:
    """fig5's narrow equilibrium at the paper's two force sets, as a module and as a stack."""
    out = []
    for tl, tr in PAPER_FORCES:
        single = se.module_narrow_equilibria(Stack.of(FIG5), [tl, tr])[0]
        stack_e = se.narrow_equilibrium(Stack.of(FIG5), [tl, tr])
        assert single is not None
        assert stack_e is not None
        out.append((single, stack_e))
    return out


def _rel(a: float, b: float) -> float:
    return abs(a - b) / max(abs(a), abs(b))


# --------------------------------------------------------------------------------------
# N = 1 is the single module


def test_single_module_narrow_equilibrium_is_the_papers():
    e = se.module_narrow_equilibria(Stack.of(FIG5), [20.0, 10.0])[0]
    assert e is not None
    # MODEL.md: the paper's table, reproduced to about 2e-5 m
    assert e.x == pytest.approx(0.02263, abs=2e-5)
    assert e.y == pytest.approx(0.10486, abs=2e-5)


@pytest.mark.parametrize("quantity", ["x", "y", "theta", "phi", "t_central", "central_length",
                                      "length_left", "length_right"])
def test_one_module_stack_reproduces_the_single_equilibrium(single_pairs, quantity):
    for single, e in single_pairs:
        stack_value = {
            "x": e.q[0, 0], "y": e.q[0, 1], "theta": e.theta[0], "phi": e.phi[0],
            "t_central": e.tension[0, 0], "central_length": e.z[0, 2],
            "length_left": e.length[0, 1], "length_right": e.length[0, 2],
        }[quantity]
        single_value = {
            "length_left": single.lateral_lengths[0], "length_right": single.lateral_lengths[1],
        }.get(quantity, getattr(single, quantity, None))
        assert _rel(float(stack_value), float(single_value)) <= 1e-12


def test_one_module_stack_reproduces_the_single_stiffness_matrix(single_pairs):
    for single, e in single_pairs:
        assert np.abs(e.stiffness - single.stiffness).max() <= 1e-12 * np.abs(single.stiffness).max()
        for i in range(3):  # entry by entry, the small rotational ones too
            for j in range(3):
                assert e.stiffness[i, j] == pytest.approx(single.stiffness[i, j], rel=1e-12, abs=1e-9)


@pytest.mark.parametrize("quantity", ["kp_max", "kp_min"])
def test_one_module_stack_reproduces_the_stiffness_at_p(single_pairs, quantity):
    for single, e in single_pairs:
        value = e.k_tip_max if quantity == "kp_max" else e.k_tip_min
        assert _rel(value, getattr(single, quantity)) <= 1e-12


def test_one_module_stack_reproduces_the_cartesian_stiffness_at_p(single_pairs):
    from tdesign.kinetostatics import stiffness_at_p

    for single, e in single_pairs:
        kp = stiffness_at_p(single.stiffness, [0.0, 1.0]).cartesian
        assert np.abs(e.k_tip - kp).max() <= 1e-12 * np.abs(kp).max()


def test_one_module_stack_reproduces_both_stability_flags(single_pairs):
    for single, e in single_pairs:
        assert (e.stable, e.stable_force_control) == (single.stable, single.stable_force_control)
    # MODEL.md: stable with held free lengths, unstable under pure force control
    assert all(e.stable and not e.stable_force_control for _, e in single_pairs)


def test_fig5_reference_stiffness_at_p(single_pairs):
    # MODEL.md: K_P eigenvalues (185838, 2386) at (20, 10) and (321096, 4997) at (100, 50)
    (_, lo), (_, hi) = single_pairs
    assert lo.k_tip_max == pytest.approx(185838, rel=1e-5)
    assert lo.k_tip_min == pytest.approx(2386, rel=2e-4)
    assert hi.k_tip_max == pytest.approx(321096, rel=1e-5)
    assert hi.k_tip_min == pytest.approx(4997, rel=1e-4)


# --------------------------------------------------------------------------------------
# frames, residual and balance


def test_world_poses_compose_as_the_stack_frames():
    stack = _mixed3()
    rng = np.random.default_rng(3)
    theta, phi = rng.uniform(-np.pi, np.pi, (2, 3))
    z = np.stack([theta, phi, [d.l0 for d in stack.modules]], axis=-1)
    q, _ = se.world_poses(stack, z)
    ref = stack_pose(stack, theta, phi)
    np.testing.assert_allclose(q[:, :2], ref.position, rtol=0, atol=1e-15)
    np.testing.assert_allclose(q[:, 2], ref.orientation, rtol=0, atol=1e-15)


def test_pose_jacobian_matches_central_differences():
    stack = _mixed3()
    rng = np.random.default_rng(4)
    z = np.stack([rng.uniform(-3, 3, 3), rng.uniform(-3, 3, 3), [0.011, 0.008, 0.026]], axis=-1)
    _, dqdz = se.world_poses(stack, z)
    h = 1e-6
    fd = np.empty_like(dqdz)
    for c in range(9):
        zp, zm = z.copy().ravel(), z.copy().ravel()
        zp[c] += h
        zm[c] -= h
        fd[:, c] = (se.world_poses(stack, zp.reshape(3, 3))[0].ravel()
                    - se.world_poses(stack, zm.reshape(3, 3))[0].ravel()) / (2 * h)
    np.testing.assert_allclose(dqdz, fd, rtol=0, atol=1e-8)


def _end_points(stack: Stack, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World fixed and moving ends of every cable, shapes (N, 3, 2), from the poses alone."""
    fixed, moving = np.empty((stack.n_modules, 3, 2)), np.empty((stack.n_modules, 3, 2))
    for k, d in enumerate(stack.modules):
        base = np.zeros(3) if k == 0 else q[k - 1]
        f_local = np.array([[0, d.h0], [-d.b0 / 2, 0], [d.b0 / 2, 0]])
        m_local = np.array([[0, -d.h1], [-d.b1 / 2, 0], [d.b1 / 2, 0]])
        for pts, pose, out in ((f_local, base, fixed), (m_local, q[k], moving)):
            c, s = np.cos(pose[2]), np.sin(pose[2])
            out[k] = pose[:2] + pts @ np.array([[c, s], [-s, c]])
    return fixed, moving


def _body_balance(stack: Stack, e: se.StackEquilibrium) -> np.ndarray:
    """Net force and moment about P_k on every body (its own cables, the cables of the
    module above, its weight), shape (N, 3), built from the cable end points."""
    fixed, moving = _end_points(stack, e.q)
    out = np.zeros((stack.n_modules, 3))
    for k, d in enumerate(stack.modules):
        out[k, 1] -= d.mass * d.g
        for i in range(3):
            span = fixed[k, i] - moving[k, i]
            length = np.hypot(*span)
            t = d.k_central * (length - d.l0) if i == 0 else e.forces[k, i - 1]
            force = t * span / length  # on body k at its moving end
            for body, point, sign in ((k, moving[k, i], 1.0), (k - 1, fixed[k, i], -1.0)):
                if body < 0:
                    continue
                arm = point - e.q[body, :2]
                out[body, :2] += sign * force
                out[body, 2] += sign * (arm[0] * force[1] - arm[1] * force[0])
    return out


@pytest.mark.parametrize("name", ["s2", "fig5-3", "mixed3"])
def test_every_body_is_in_balance_at_the_narrow_equilibrium(name):
    stack = _mixed3() if name == "mixed3" else BUILTIN_STACKS[name]
    forces = np.tile([30.0, 15.0], stack.n_modules)
    e = se.narrow_equilibrium(stack, forces)
    assert e is not None
    assert e.residual <= se.TOL
    assert np.abs(se.equilibrium_residual(stack, e.q, forces)).max() <= se.TOL
    assert np.abs(_body_balance(stack, e)).max() <= 1e-9  # N, N m


def test_an_unbalanced_pose_is_seen_by_the_balance():
    stack = BUILTIN_STACKS["s2"]
    forces = [30.0, 15.0, 30.0, 15.0]
    e = se.narrow_equilibrium(stack, forces)
    assert e is not None
    moved = se.solve_from(stack, [31.0, 15.0, 30.0, 15.0], e.z)
    assert moved is not None
    shifted = se.StackEquilibrium(**{**e.__dict__, "q": moved.q})
    assert np.abs(_body_balance(stack, shifted)).max() > 1e-3


def test_the_decoupled_seed_solves_the_coupling_zero_problem():
    stack = _mixed3()
    forces = np.tile([30.0, 15.0], 3)
    seeds = se.module_narrow_equilibria(stack, forces)
    assert all(s is not None for s in seeds)
    z = np.array([[s.theta, s.phi, s.central_length] for s in seeds if s is not None])
    q, _ = se.world_poses(stack, z)
    assert np.abs(se.equilibrium_residual(stack, q, forces, coupling=0.0)).max() <= 1e-9
    assert np.abs(se.equilibrium_residual(stack, q, forces, coupling=1.0)).max() > 1e-3


# --------------------------------------------------------------------------------------
# K analytic against central differences of the analytic gradient


def _random_stable(stack: Stack, rng: np.random.Generator) -> tuple[se.StackEquilibrium, np.ndarray]:
    for _ in range(20):
        left = rng.uniform(15.0, 90.0, stack.n_modules)
        forces = np.stack([left, left / rng.uniform(1.5, 3.0, stack.n_modules)], axis=-1)
        e = se.narrow_equilibrium(stack, forces)
        if e is not None and e.stable:
            return e, forces
    raise AssertionError("no stable equilibrium found")


def _fd_hessian(stack: Stack, q: np.ndarray, forces: np.ndarray, held: bool) -> np.ndarray:
    """Central differences of the analytic gradient; with ``held`` the lateral tensions follow
    their springs, ``t + k_lateral (L - L(q))``."""
    q0 = q.ravel()
    l0 = se.cable_lengths(stack, q)
    k_lat = np.array([d.k_lateral for d in stack.modules])

    def grad(x: np.ndarray) -> np.ndarray:
        f = forces
        if held:
            f = forces + k_lat[:, None] * (se.cable_lengths(stack, x)[:, 1:] - l0[:, 1:])
        return se.equilibrium_residual(stack, x, f)

    n = q0.size
    out = np.empty((n, n))
    for c in range(n):
        h = 1e-7 if c % 3 != 2 else 1e-6
        xp, xm = q0.copy(), q0.copy()
        xp[c] += h
        xm[c] -= h
        out[:, c] = (grad(xp) - grad(xm)) / (2 * h)
    return out


@pytest.mark.parametrize(("name", "seed"), [("s2", 1), ("fig5-2", 2), ("fig5-3", 3), ("mixed3", 4)])
@pytest.mark.parametrize("held", [True, False])
def test_analytic_stiffness_matches_central_differences(name, seed, held):
    stack = _mixed3() if name == "mixed3" else BUILTIN_STACKS[name]
    e, forces = _random_stable(stack, np.random.default_rng(seed))
    k = e.stiffness if held else e.stiffness_force_control
    np.testing.assert_allclose(k, se.stiffness_matrix(stack, e.q, forces, held=held), rtol=0, atol=0)
    fd = _fd_hessian(stack, e.q, forces, held)
    scale = np.sqrt(np.outer(np.abs(np.diag(k)), np.abs(np.diag(k))))
    assert np.abs(fd - k).max() > 0.0  # two computations, not one
    assert (np.abs(fd - k) <= 1e-6 * scale).all()


def test_stiffness_matrix_is_symmetric_and_held_adds_the_lateral_springs():
    stack = BUILTIN_STACKS["s2"]
    e, _forces = _random_stable(stack, np.random.default_rng(7))
    np.testing.assert_array_equal(e.stiffness, e.stiffness.T)
    assert np.linalg.eigvalsh(e.stiffness - e.stiffness_force_control).min() >= -1e-9
    assert e.stable
    assert e.lowest_eigenvalue > 0


# --------------------------------------------------------------------------------------
# series structure


def test_stiff_upper_module_leaves_the_lower_compliance_through_the_lever():
    # s2 with an upper central cable 10 times softer, so that 1e6 times it is a valid design
    base = BUILTIN_STACKS["s2"].replace_module(2, k_central=1.26e5)
    forces = [30.0, 15.0, 30.0, 15.0]
    gaps = []
    for factor in (1.0, 1e3, 1e5, 1e6):
        top = base.modules[1]
        stack = base.replace_module(2, k_central=top.k_central * factor, k_lateral=top.k_lateral * factor)
        e = se.narrow_equilibrium(stack, forces)
        assert e is not None
        assert e.stable
        c = e.compliance
        lever = e.q[1, :2] - e.q[0, :2]
        jac = np.array([[1.0, 0.0, -lever[1]], [0.0, 1.0, lever[0]]])
        series = jac @ c[:3, :3] @ jac.T
        c_tip = np.linalg.inv(e.k_tip)
        gaps.append(np.abs(c_tip - series).max() / np.abs(c_tip).max())
    # The upper module's own compliance matters at factor 1; it vanishes as 1 / factor once
    # k g g^T dominates in every direction. Near the parallel singularity (the narrow
    # region hugs it) the three cable directions are nearly dependent, so one direction of
    # the upper module stays soft until factor ~1e4 (measured: gaps 0.17, 0.11, 0.013, 0.0014).
    assert gaps[0] > 0.1
    assert all(b < a for a, b in itertools.pairwise(gaps))
    assert gaps[3] < 2e-3
    assert 0.05 < gaps[3] / gaps[2] < 0.2  # 1 / factor: ten times smaller per decade


def test_series_compliance_is_larger_than_either_module_alone():
    stack = BUILTIN_STACKS["s2"]
    e = se.narrow_equilibrium(stack, [30.0, 15.0, 30.0, 15.0])
    one = se.narrow_equilibrium(Stack.of(stack.modules[1]), [30.0, 15.0])
    assert e is not None
    assert one is not None
    assert e.k_tip_min < one.k_tip_min


# --------------------------------------------------------------------------------------
# multi-start, continuation, input checks


def test_multistart_finds_the_narrow_equilibrium_among_others():
    stack = BUILTIN_STACKS["s2"]
    forces = [20.0, 10.0, 20.0, 10.0]
    found = se.stack_equilibria(stack, forces, grid=8)
    narrow = se.narrow_equilibrium(stack, forces)
    assert narrow is not None
    assert len(found) > 1
    assert any(np.abs(e.q - narrow.q).max() < 1e-9 for e in found)
    assert all(e.residual <= se.TOL for e in found)
    for i, a in enumerate(found):
        for b in found[i + 1:]:
            assert np.abs(np.remainder(a.z[:, :2] - b.z[:, :2] + np.pi, 2 * np.pi) - np.pi).max() > 1e-7


def test_refine_follows_the_branch_in_the_forces():
    stack = BUILTIN_STACKS["fig5-3"]
    e = se.narrow_equilibrium(stack, np.tile([40.0, 20.0], 3))
    assert e is not None
    near = se.refine_stack_equilibrium(stack, np.tile([42.0, 21.0], 3), e)
    direct = se.narrow_equilibrium(stack, np.tile([42.0, 21.0], 3))
    assert near is not None
    assert direct is not None
    np.testing.assert_allclose(near.q, direct.q, rtol=0, atol=1e-12)


def test_wrong_number_of_forces_is_an_error():
    with pytest.raises(ValueError, match="needs 4 lateral forces"):
        se.narrow_equilibrium(BUILTIN_STACKS["s2"], [20.0, 10.0])


def test_a_module_without_a_narrow_equilibrium_gives_none():
    weak: Design = FIG5.replace(name="weak", t_max=200.0)
    stack = Stack((weak, weak.replace(name="weak2")), name="w")
    # negative lateral forces push the modules out of any taut narrow pose
    assert se.narrow_equilibrium(stack, [-5.0, -5.0, 20.0, 10.0]) is None


def test_tip_stiffness_of_a_singular_matrix_is_nan():
    k_tip, kmax, kmin = se.tip_stiffness(np.zeros((6, 6)))
    assert np.isnan(k_tip).all()
    assert np.isnan(kmax)
    assert np.isnan(kmin)


def test_equilibria_of_module_seeds_use_the_module_mass():
    stack = BUILTIN_STACKS["s2"]
    seeds = se.module_narrow_equilibria(stack, [20.0, 10.0, 20.0, 10.0])
    lower = [e for e in equilibria(stack.modules[0], 20.0, 10.0) if e.stable]
    assert seeds[0] is not None
    assert any(abs(seeds[0].x - e.x) < 1e-15 for e in lower)
    assert seeds[0].x != seeds[1].x  # 0.02 kg and 0.05 kg


def test_stiffness_table_flags_every_module_in_its_narrow_region():
    table = se.stiffness_table(BUILTIN_STACKS["fig5-3"], [np.tile([30.0, 15.0], 3), np.tile([90.0, 45.0], 3)])
    assert list(table["case"]) == [1, 2]
    assert table[["narrow_1", "narrow_2", "narrow_3"]].to_numpy().all()
    with pytest.raises(se.NoNarrowEquilibrium, match="case 2: module 2"):
        se.stiffness_table(BUILTIN_STACKS["s2"], [[20, 10, 20, 10], [20, 10, 200, 0]])


@pytest.mark.parametrize("coupling", [0.0, 0.4])
def test_coupling_hessian_matches_central_differences(coupling):
    """The Jacobian Newton uses along the coupling continuation (gravity through yhat_k)."""
    stack = _mixed3()
    rng = np.random.default_rng(11)
    z = np.stack([rng.uniform(-1, 1, 3), rng.uniform(-2.5, -0.5, 3), [0.0101, 0.0072, 0.0252]], axis=-1)
    q, _ = se.world_poses(stack, z)
    forces = np.tile([30.0, 15.0], 3)
    hess = se._derivatives(stack, q, forces, False, coupling)[1]
    fd = np.empty_like(hess)
    for c in range(9):
        h = 1e-7
        xp, xm = q.ravel().copy(), q.ravel().copy()
        xp[c] += h
        xm[c] -= h
        fd[:, c] = (se.equilibrium_residual(stack, xp, forces, coupling=coupling)
                    - se.equilibrium_residual(stack, xm, forces, coupling=coupling)) / (2 * h)
    scale = np.sqrt(np.outer(np.abs(np.diag(hess)), np.abs(np.diag(hess))))
    assert (np.abs(fd - hess) <= 1e-6 * scale).all()


def test_one_module_multistart_finds_every_single_equilibrium():
    for tl, tr in PAPER_FORCES:
        single = equilibria(FIG5, tl, tr)
        found = se.stack_equilibria(Stack.of(FIG5), [tl, tr])
        assert len(found) == len(single)
        for e in single:
            match = [f for f in found if abs(f.q[0, 0] - e.x) <= 1e-12 * abs(e.x) + 1e-15
                     and abs(f.q[0, 1] - e.y) <= 1e-12 * abs(e.y) + 1e-15]
            assert len(match) == 1
            assert match[0].stable == e.stable
            assert match[0].stable_force_control == e.stable_force_control


def test_the_stack_package_exports_the_elastic_names_on_first_use():
    import tdesign.stack
    from tdesign.stack import modulation as sm

    assert tdesign.stack.narrow_equilibrium is se.narrow_equilibrium
    assert tdesign.stack.stack_modulation is sm.stack_modulation
    assert set(tdesign.stack._LAZY) <= set(tdesign.stack.__all__)
    with pytest.raises(AttributeError, match="no_such_name"):
        _ = tdesign.stack.no_such_name
