"""Stiffness modulation along a force ratio (the model guide, "Stiffness modulation")."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tdesign.design import Design
from tdesign.kinetostatics import Equilibrium, equilibria
from tdesign.modulation import ModulationResult, modulation
from tdesign.regions import Regions


@pytest.fixture  # per test: mutmut maps each test to the code its own set-up runs
def fig5_result() -> ModulationResult:
    from tdesign.design import BUILTIN_DESIGNS

    return modulation(BUILTIN_DESIGNS["fig5"])


def test_fig5_has_a_modulation_range(fig5_result: ModulationResult) -> None:
    r = fig5_result
    assert r.status == "ok"
    assert 0.0 < r.f_lo < r.f_max
    assert r.modulation_range > 1.0
    assert r.modulation_range == pytest.approx(r.k_perp_max / r.k_perp_lo, rel=1e-12)
    assert r.modulation_range_eig == pytest.approx(r.k2_max / r.k2_lo, rel=1e-12)
    assert r.f_lo_limit == "drift"
    assert r.drift == pytest.approx(1e-3, rel=1e-9, abs=0)
    assert r.reason == ""  # a reason only explains a status without a range


def test_fig5_f_max_puts_the_central_tension_at_its_bound(
    fig5: Design, fig5_result: ModulationResult
) -> None:
    r = fig5_result
    assert r.f_max_limit == "t_central"
    at_max = [e for e in equilibria(fig5, r.f_max, r.f_max / 2.0) if e.antagonistic and e.stable]
    assert len(at_max) == 1
    assert at_max[0].t_central == pytest.approx(fig5.t_max, rel=1e-9)
    np.testing.assert_allclose([at_max[0].x, at_max[0].y], r.p_max, rtol=0, atol=1e-10)
    # the paper's (100, 50) point lies inside the modulation range
    assert r.f_lo < 100.0 < r.f_max


def test_fig5_curve_is_sampled_over_the_admissible_levels(fig5_result: ModulationResult) -> None:
    r = fig5_result
    assert len(r.curve_f) >= 20
    assert (np.diff(r.curve_f) > 0).all()
    assert r.curve_f[-1] == pytest.approx(r.f_max, rel=1e-12)
    assert r.curve_drift[-1] == pytest.approx(0.0, abs=1e-12)
    assert (np.diff(r.curve_k2) > 0).all()  # stiffer with more force
    for arr in (r.curve_x, r.curve_y, r.curve_k2, r.curve_drift, r.curve_t_central):
        assert arr.shape == r.curve_f.shape
        assert np.isfinite(arr).all()
    k2_at_lo = np.interp(r.f_lo, r.curve_f, r.curve_k2)
    assert k2_at_lo == pytest.approx(r.k2_lo, rel=1e-2)


def test_to_dict_is_plain_json(fig5_result: ModulationResult) -> None:
    d = fig5_result.to_dict(curve=True)
    text = json.dumps(d, allow_nan=False)
    assert json.loads(text)["modulation_range"] == pytest.approx(
        fig5_result.modulation_range, rel=1e-15
    )
    assert all(isinstance(v, float | int | str | dict) for v in d.values())


MODULATION_KEYS = [
    "status", "reason", "ratio", "delta", "cable_min", "f_min", "f_lo", "f_max", "f_lo_limit",
    "f_max_limit", "drift", "k_perp_lo", "k_perp_max", "modulation_range", "k2_lo", "k2_max",
    "modulation_range_eig", "x_lo", "y_lo", "x_max", "y_max", "theta_max", "phi_max", "n_branches",
    "k_floor", "load", "kp_max_lo", "kp_min_lo", "kp_max_max", "kp_min_max", "stiffness_ratio_lo",
    "stiffness_ratio_max", "displacement_lo", "displacement_max", "capacity_lo", "capacity_max",
    "cable_length_lo", "cable_length_max", "cable_length_min", "cable_margin",
]


def test_to_dict_has_every_field_under_its_name(fig5_result: ModulationResult) -> None:
    r = fig5_result
    d = r.to_dict()
    assert list(d) == MODULATION_KEYS
    for name in MODULATION_KEYS:
        if name in ("x_lo", "y_lo", "x_max", "y_max"):
            continue
        assert d[name] == getattr(r, name), name
    assert (d["x_lo"], d["y_lo"]) == r.p_lo
    assert (d["x_max"], d["y_max"]) == r.p_max
    assert d["n_branches"] == 1
    curve = r.to_dict(curve=True)["curve"]
    assert list(curve) == ["f", "x", "y", "k_perp", "k2", "drift", "t_central", "stable", "capacity",
                           "cable_length"]
    for name, arr in (("f", r.curve_f), ("x", r.curve_x), ("y", r.curve_y), ("k_perp", r.curve_k_perp),
                      ("k2", r.curve_k2), ("drift", r.curve_drift), ("t_central", r.curve_t_central),
                      ("stable", r.curve_stable), ("capacity", r.curve_capacity),
                      ("cable_length", r.curve_cable_length)):
        assert curve[name] == arr.tolist(), name
    assert {k: v for k, v in r.to_dict(curve=True).items() if k != "curve"} == d


def test_a_tighter_drift_narrows_the_range(fig5: Design, fig5_result: ModulationResult) -> None:
    tight = modulation(fig5, delta=2e-4)
    assert tight.ok
    assert tight.f_max == pytest.approx(fig5_result.f_max, rel=1e-12)
    assert tight.f_lo > fig5_result.f_lo
    assert tight.modulation_range < fig5_result.modulation_range
    assert tight.drift == pytest.approx(2e-4, rel=1e-9, abs=0)


def test_fig1a_is_analysed(fig1a: Design) -> None:
    r = modulation(fig1a)
    assert r.ok
    assert r.n_branches >= 1
    assert 0.0 < r.f_lo < r.f_max <= fig1a.t_max
    assert r.modulation_range > 1.0


def test_a_design_without_narrow_region_reports_it(fig1a: Design) -> None:
    # a central cable longer than the fixed triangle's height: no stable taut
    # antagonistic pose is left
    r = modulation(fig1a.replace(name="long", l0=0.1))
    assert r.status == "no_narrow_equilibrium"
    assert r.reason
    assert math.isnan(r.modulation_range)
    assert json.loads(json.dumps(r.to_dict()).replace("NaN", "null"))["status"] == r.status


def test_a_heavy_platform_has_no_narrow_equilibrium(fig1a: Design) -> None:
    # 50 kg under 100 N cables: no stable equilibrium with a taut central cable lies in the
    # narrow region at any seed level
    r = modulation(fig1a.replace(mass=50.0))
    assert r.status == "no_narrow_equilibrium"
    assert math.isnan(r.f_lo)


def test_bounds_that_exclude_every_level(fig5: Design) -> None:
    r = modulation(fig5.replace(t_min=60.0, t_max=100.0), ratio=2.0)
    assert r.status == "no_admissible_level"


def test_bad_arguments_raise(fig5: Design) -> None:
    with pytest.raises(ValueError, match="ratio"):
        modulation(fig5, ratio=0.0)
    with pytest.raises(ValueError, match="delta"):
        modulation(fig5, delta=float("nan"))


def test_modulation_is_deterministic(fig5: Design, fig5_result: ModulationResult) -> None:
    again = modulation(fig5)
    assert again.to_dict() == fig5_result.to_dict()


# ---- the model guide's definition: limits, reference values, similarity -----------------


def test_fig5_matches_the_model_reference(fig5_result: ModulationResult) -> None:
    from tdesign.reproduction import MODEL_MODULATION_FIG5 as ref

    r = fig5_result.to_dict()
    for key, value in ref.items():
        if isinstance(value, str):
            assert r[key] == value, key
        else:
            # the reference is printed to six significant digits
            assert r[key] == pytest.approx(value, rel=1e-4), key


def test_the_f_max_pose_is_admissible(fig5: Design, fig5_result: ModulationResult) -> None:
    at_max = [e for e in equilibria(fig5, fig5_result.f_max, fig5_result.f_max / 2.0)
              if e.antagonistic and e.stable]
    assert at_max[0].admissible(fig5)
    # within the stated tolerance of the bound, never beyond it
    assert abs(at_max[0].t_central - fig5.t_max) <= 1e-9


def test_a_lateral_cable_shrinking_to_zero_length_sets_f_max(fig5: Design) -> None:
    short = fig5.replace(name="short", b0=0.04, b1=0.04, h0=0.03, h1=0.03, l0=0.05)
    # its left-right asymmetric narrow branch has a lateral cable under 5 mm from F = 1 N
    # up, so at the default f_min = 1 N no level satisfies every condition
    r = modulation(short)
    assert r.status == "no_admissible_narrow_level"
    # with actuators that control 0.05 N, the cable length sets F_max and M is finite
    r = modulation(short, f_min=0.05)
    assert r.ok
    assert r.f_max_limit == "cable_length"
    assert 1.0 < r.modulation_range < 10.0
    # without the cable condition the branch runs on to the fold, where a cable's length
    # goes to zero and its stiffness diverges: the artefact the condition removes
    loose = modulation(short, f_min=0.05, cable_min=0.0)
    assert loose.modulation_range > 100.0 * r.modulation_range or loose.f_max_limit != "cable_length"


def test_f_min_sets_the_low_end_when_it_binds(fig5: Design) -> None:
    r = modulation(fig5, f_min=50.0)
    assert r.ok
    assert r.f_lo_limit == "f_min"
    assert r.f_lo == pytest.approx(50.0, rel=1e-12)
    assert r.drift < 1e-3


@pytest.mark.parametrize("scale", [0.5, 3.0])
@pytest.mark.parametrize("name", ["fig5", "fig1a"])
def test_modulation_range_obeys_the_similarity_law(name: str, scale: float) -> None:
    from tdesign.design import BUILTIN_DESIGNS

    d = BUILTIN_DESIGNS[name]
    s = scale
    scaled = d.replace(b0=d.b0 * s, b1=d.b1 * s, h0=d.h0 * s, h1=d.h1 * s, l0=d.l0 * s,
                       k_central=d.k_central / s, k_lateral=d.k_lateral / s)
    a = modulation(d, delta=1e-3, cable_min=5e-3)
    b = modulation(scaled, delta=1e-3 * s, cable_min=5e-3 * s)
    assert a.ok
    assert b.ok
    assert b.modulation_range == pytest.approx(a.modulation_range, rel=1e-6)
    assert b.f_lo == pytest.approx(a.f_lo, rel=1e-6)
    assert b.f_max == pytest.approx(a.f_max, rel=1e-6)
    assert b.k_perp_max == pytest.approx(a.k_perp_max / s, rel=1e-6)
    assert (b.f_lo_limit, b.f_max_limit) == (a.f_lo_limit, a.f_max_limit)


def test_every_limit_is_a_named_condition(fig1a: Design, fig5: Design) -> None:
    from tdesign.modulation import LIMITS

    for r in (modulation(fig1a), modulation(fig5, delta=1e-2), modulation(fig5, ratio=1.2)):
        if r.ok:
            assert r.f_lo_limit in LIMITS
            assert r.f_max_limit in LIMITS


def test_a_fold_of_the_branch_sets_f_max_by_bisection(fig5: Design) -> None:
    from tdesign.modulation import _Branch

    short = fig5.replace(name="short", b0=0.04, b1=0.04, h0=0.03, h1=0.03, l0=0.05)
    r = modulation(short, f_min=0.05, cable_min=0.0)
    assert r.ok
    assert r.f_max_limit == "branch_end"
    # walk the branch from a curve sample below F_max: it exists just below F_max and not
    # just above (Newton near a fold is erratic, so the bracket is 1e-4 wide)
    k = len(r.curve_f) - 5
    start = min(equilibria(short, r.curve_f[k], r.curve_f[k] / 2.0),
                key=lambda e: float(np.hypot(e.x - r.curve_x[k], e.y - r.curve_y[k])))
    branch = _Branch(short, 2.0)
    at_max = branch.step(start, r.f_max)
    assert at_max is not None
    assert (at_max.theta, at_max.phi) == pytest.approx((r.theta_max, r.phi_max), abs=1e-9)
    assert branch.step(at_max, r.f_max * (1.0 - 1e-4)) is not None
    assert branch.step(at_max, r.f_max * (1.0 + 1e-4)) is None
    assert r.f_max == pytest.approx(28.3382335, rel=1e-6)  # this branch's fold, as bisected here


def test_the_binding_condition_is_the_one_with_the_smallest_margin() -> None:
    from tdesign.modulation import _binding

    margins = {"f_min": 3.0, "t_left": 0.5, "t_right": -2.0, "drift": -9.0}
    assert _binding(margins, ("f_min", "t_left", "t_right")) == "t_right"
    assert _binding(margins, ("f_min", "t_left")) == "t_left"
    assert _binding(margins, ("t_left", "f_min")) == "t_left"


@pytest.fixture  # per test: mutmut maps each test to the code its own set-up runs
def fig1a_upper() -> Equilibrium:
    # the stable equilibrium of fig1a at (10, 5) N near (theta, phi) = (1.716, 1.278) rad
    from tdesign.design import BUILTIN_DESIGNS

    found = [e for e in equilibria(BUILTIN_DESIGNS["fig1a"], 10.0, 5.0) if e.stable and e.theta > 1.0 and e.phi > 0]
    assert len(found) == 1
    return found[0]


def test_a_step_too_long_for_newton_is_subdivided(fig1a: Design, fig1a_upper: Equilibrium) -> None:
    from tdesign.modulation import _Branch

    branch = _Branch(fig1a, 2.0)
    # 10 N -> 0.05 N in one Newton fails, and so do two levels of halving (in log F);
    # the default four levels get there
    assert branch.step(fig1a_upper, 0.05, depth=0) is None
    assert branch.step(fig1a_upper, 0.05, depth=2) is None
    e = branch.step(fig1a_upper, 0.05)
    assert e is not None
    assert (e.t_left, e.t_right) == (0.05, 0.025)
    assert e.residual < 1e-9
    assert e.stable
    same = [x for x in equilibria(fig1a, 0.05, 0.025) if abs(x.theta - e.theta) < 1e-6 and abs(x.phi - e.phi) < 1e-6]
    assert len(same) == 1


def test_track_continues_the_seed_to_every_level(fig1a: Design, fig1a_upper: Equilibrium) -> None:
    from tdesign.modulation import _Branch

    levels = np.geomspace(4.0, 16.0, 7)
    levels[3] = 10.0  # the seed's level
    out = _Branch(fig1a, 2.0).track(fig1a_upper, 3, levels)
    assert out[3] is fig1a_upper
    assert all(e is not None for e in out)
    for level, e in zip(levels, out, strict=True):
        assert e is not None
        assert (e.t_left, e.t_right) == (level, level / 2.0)
    theta = np.array([e.theta for e in out if e is not None])
    assert np.all(np.abs(np.diff(theta)) < 0.2)  # one continuous branch


def test_same_equilibrium_means_both_angles_within_a_microradian_on_the_torus(fig5: Design) -> None:
    import dataclasses

    from tdesign.modulation import _same

    e = next(x for x in equilibria(fig5, 20.0, 10.0) if x.antagonistic and x.stable)

    def moved(dt: float, dp: float) -> Equilibrium:
        return dataclasses.replace(e, theta=e.theta + dt, phi=e.phi + dp)

    assert _same(e, moved(0.0, 0.0))
    assert _same(e, moved(2 * np.pi, -2 * np.pi))  # the same pose one turn away
    assert _same(e, moved(5e-7, -5e-7))
    assert not _same(e, moved(2e-6, 0.0))
    assert not _same(e, moved(0.0, 2e-6))
    assert not _same(e, moved(0.5, 0.0))
    assert not _same(e, moved(0.0, 0.5))
    assert not _same(e, moved(np.pi, 0.0))
    assert not _same(e, moved(0.0, 3 * np.pi))


@pytest.mark.parametrize(("ratio", "top", "limit"), [(2.0, 60.0, "t_right"), (0.5, 30.0, "t_left")])
def test_a_top_level_that_holds_is_f_max_named_by_the_larger_lateral_force(
    fig5: Design, ratio: float, top: float, limit: str
) -> None:
    # levels that stop well below where t_central binds: F_max is the top level itself, named
    # by the lateral force with the smaller margin to a bound (here the smaller force, t_min = 0)
    from tdesign.modulation import CABLE_MIN, F_MIN, _analyse_branch, _Branch, _Conditions, _seeds
    from tdesign.workspace import resolving_regions

    conditions = _Conditions(fig5, resolving_regions(fig5), CABLE_MIN, F_MIN)
    levels = np.geomspace(5.0, top, 12)
    branch = _Branch(fig5, ratio)
    idx, seed = _seeds(conditions, ratio, levels)[0]
    r = _analyse_branch(branch, conditions, branch.track(seed, idx, levels), levels, ratio, 1e-3)
    assert r.ok
    assert r.f_max == top
    assert r.f_max_limit == limit
    assert (r.ratio, r.delta, r.cable_min, r.f_min) == (ratio, 1e-3, CABLE_MIN, F_MIN)
    assert r.p_max == pytest.approx((r.curve_x[-1], r.curve_y[-1]), abs=1e-12)
    assert r.f_lo < r.f_max  # the walk down starts below the top level


def test_no_admissible_narrow_level_says_why(fig5: Design) -> None:
    short = fig5.replace(name="short", b0=0.04, b1=0.04, h0=0.03, h1=0.03, l0=0.05)
    r = modulation(short, ratio=2.0, delta=2e-3, cable_min=6e-3, f_min=1.5)
    assert r.status == "no_admissible_narrow_level"
    assert r.reason == ("the narrow branch has no level where every condition holds (tensions, "
                        "stability, region, cable length)")
    assert (r.ratio, r.delta, r.cable_min, r.f_min) == (2.0, 2e-3, 6e-3, 1.5)
    assert math.isnan(r.f_max)
    # the service conditions, when on (even below 1 N/m and 1 N), are named among them
    served = modulation(short, ratio=2.0, delta=2e-3, cable_min=6e-3, f_min=1.5, k_floor=0.5, load=0.5)
    assert served.status == "no_admissible_narrow_level"
    assert served.reason == ("the narrow branch has no level where every condition holds (tensions, "
                             "stability, region, cable length, k_floor, load)")
    assert (served.k_floor, served.load) == (0.5, 0.5)


def test_statuses_without_a_range_say_why_and_keep_the_options(fig1a: Design, fig5: Design) -> None:
    r = modulation(fig5.replace(t_min=60.0, t_max=100.0), ratio=2.0, delta=3e-3, cable_min=1e-3, f_min=2.0)
    assert r.status == "no_admissible_level"
    assert r.reason == "no level F >= 2 N keeps both lateral forces within [60, 100] N at ratio 2"
    assert (r.ratio, r.delta, r.cable_min, r.f_min) == (2.0, 3e-3, 1e-3, 2.0)
    r = modulation(fig1a.replace(mass=50.0), ratio=1.5, delta=2e-3, cable_min=1e-3, f_min=0.5)
    assert r.status == "no_narrow_equilibrium"
    assert r.reason == ("no stable equilibrium in the narrow region with a taut central cable at any "
                        "seed level")
    assert (r.ratio, r.delta, r.cable_min, r.f_min) == (1.5, 2e-3, 1e-3, 0.5)
    assert r.n_branches == 0
    assert r.curve_f.size == 0


@pytest.mark.parametrize(
    ("option", "value", "message"),
    [("ratio", -1.0, "ratio"), ("ratio", float("inf"), "ratio"), ("delta", 0.0, "delta"),
     ("f_min", float("nan"), "f_min"), ("f_min", "1", "f_min"), ("cable_min", -1e-3, "cable_min"),
     ("cable_min", float("inf"), "cable_min"), ("cable_min", "0", "cable_min"),
     ("k_floor", -1.0, "k_floor"), ("k_floor", float("nan"), "k_floor"), ("load", -0.5, "load"),
     ("load", float("inf"), "load")],
)
def test_every_option_is_checked_by_name(fig5: Design, option: str, value: object, message: str) -> None:
    from tdesign.errors import InputError
    from tdesign.modulation import check_options

    options: dict[str, object] = {"ratio": 2.0, "delta": 1e-3, "cable_min": 5e-3, "f_min": 1.0,
                                  "k_floor": 0.0, "load": 0.0}
    options[option] = value
    with pytest.raises(InputError, match=message) as info:
        check_options(**options)  # type: ignore[arg-type]
    assert info.value.field == option
    kind = "non-negative" if option in ("cable_min", "k_floor", "load") else "positive"
    assert f"must be a {kind} finite number, got {value!r}" in str(info.value)
    check_options(2.0, 1e-3, 0.0, 1.0)  # cable_min may be zero
    check_options(1, 1, 0, 1)  # ints are numbers


def test_modulation_checks_every_option_itself(fig5: Design) -> None:
    from tdesign.errors import InputError

    with pytest.raises(InputError) as info:
        modulation(fig5, cable_min=-1e-3)
    assert info.value.field == "cable_min"
    with pytest.raises(InputError) as info:
        modulation(fig5, f_min=-1.0)
    assert info.value.field == "f_min"
    for name in ("k_floor", "load"):
        with pytest.raises(InputError) as info:
            modulation(fig5, **{name: -1.0})
        assert info.value.field == name


def test_the_result_keeps_the_options_and_the_curve_of_k_perp(fig5: Design) -> None:
    r = modulation(fig5, cable_min=4e-3, f_min=0.8)
    assert r.ok
    assert (r.cable_min, r.f_min) == (4e-3, 0.8)
    assert len(r.curve_f) == 60  # the whole admissible stretch, sampled down from F_max
    assert r.curve_k_perp.shape == r.curve_f.shape == r.curve_stable.shape
    assert r.curve_k_perp[-1] == pytest.approx(r.k_perp_max, rel=1e-12)
    assert r.curve_k2[-1] == pytest.approx(r.k2_max, rel=1e-12)
    assert r.curve_k_perp[-1] != r.curve_k2[-1]
    assert r.curve_stable.dtype == np.bool_
    assert r.curve_stable.all()


def test_the_levels_respect_both_lateral_bounds_and_f_min(fig5: Design) -> None:
    from tdesign.modulation import _levels

    d = fig5.replace(t_min=2.0)
    assert _levels(d, 0.5, 1.0) == (2.0, 100.0)  # t_left >= t_min binds below
    assert _levels(d, 2.0, 1.0) == (4.0, 200.0)  # t_right = F / 2 >= t_min binds
    assert _levels(d, 2.0, 7.0) == (7.0, 200.0)  # f_min binds


def test_small_forces_and_a_single_level_are_still_analysed(fig5: Design) -> None:
    # t_max under 1 N is a valid range of levels; f_min = t_max leaves exactly one level
    assert modulation(fig5.replace(t_max=0.9), f_min=0.05).status == "ok"
    single = modulation(fig5, f_min=fig5.t_max)
    assert single.status == "no_admissible_narrow_level"


def test_margins_of_every_condition(fig5: Design) -> None:
    from tdesign.modulation import CABLE_MIN, _Conditions
    from tdesign.workspace import resolving_regions

    d = fig5.replace(t_min=0.05)
    e = next(x for x in equilibria(d, 20.0, 10.0) if x.antagonistic and x.stable)
    reg = resolving_regions(fig5)
    m = _Conditions(d, reg, CABLE_MIN, 1.5).margins(e)
    assert set(m) == {"t_central", "t_left", "t_right", "stability", "region", "cable_length", "f_min"}
    for name, t in (("t_central", e.t_central), ("t_left", e.t_left), ("t_right", e.t_right)):
        assert m[name] == min(t - 0.05, d.t_max - t)
    assert m["t_right"] == 10.0 - 0.05
    assert m["stability"] == e.k[2] > 0.0
    assert m["cable_length"] == min(e.lateral_lengths) - CABLE_MIN
    assert m["f_min"] == 20.0 - 1.5
    assert m["region"] == reg.eps - float(reg.distance_to_narrow(e.theta, e.phi))


def test_margins_of_the_service_conditions_when_on(fig5: Design) -> None:
    # a floor and a load below 1 (N/m, N) are on: every value > 0 is
    from tdesign.kinetostatics import cable_kinematics
    from tdesign.modulation import CABLE_MIN, _Conditions
    from tdesign.workspace import resolving_regions
    from tdesign.wrench.conic import capacity_margin

    e = next(x for x in equilibria(fig5, 20.0, 10.0) if x.antagonistic and x.stable)
    m = _Conditions(fig5, resolving_regions(fig5), CABLE_MIN, 1.0, k_floor=0.5, load=0.05).margins(e)
    assert {"k_floor", "load"} <= set(m)
    # k_perp from K and the central cable's direction, the capacity by the conic program
    _, grad, _, unit = cable_kinematics(fig5, e.q)
    n = np.array([-unit[0, 1], unit[0, 0]])
    k_perp = 1.0 / float(n @ np.linalg.inv(e.stiffness)[:2, :2] @ n)
    assert m["k_floor"] == pytest.approx(k_perp - 0.5, rel=1e-9)
    capacity = float(capacity_margin(fig5, -grad.T[None]).value[0])
    assert capacity > 0.05
    assert m["load"] == pytest.approx(capacity - 0.05, rel=1e-6)


def test_curve_poses_take_theta_wrapped_onto_the_torus() -> None:
    from tdesign.geometry import wrap_angle
    from tdesign.kernels import equilibrium as ke
    from tdesign.modulation import _poses_of_rows

    rows = np.zeros((6, ke.N_FIELDS))
    rows[:, 0] = [0.01, 0.02, 0.03, 0.04, 0.05, 0.06]  # x
    rows[:, 1] = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]  # y
    rows[:, 2] = [-7.0, -3.5, -0.5, 0.5, 3.5, 9.0]  # theta, as continued (not wrapped)
    rows[:, 3] = 1.25  # phi
    q = _poses_of_rows(rows)
    assert q.shape == (6, 3)
    np.testing.assert_array_equal(q[:, 0], rows[:, 0])
    np.testing.assert_array_equal(q[:, 1], rows[:, 1])
    np.testing.assert_allclose(q[:, 2], wrap_angle(rows[:, 2]), rtol=0, atol=1e-15)
    assert (q[:, 2] >= -np.pi).all()
    assert (q[:, 2] < np.pi).all()


def test_a_condition_holds_down_to_a_zero_margin() -> None:
    # "each a margin that is >= 0 where it holds": t_left = t_max exactly still holds
    from tdesign.modulation import _holds

    assert _holds({"t_left": 0.0, "f_min": 3.0})
    assert not _holds({"t_left": 0.0, "f_min": -1e-300})


def test_a_branch_end_within_its_tolerance_is_the_given_equilibrium(fig5: Design) -> None:
    from tdesign.modulation import _Branch

    e = next(x for x in equilibria(fig5, 20.0, 10.0) if x.antagonistic and x.stable)
    f_end, e_end = _Branch(fig5, 2.0).end(e, 20.0 * (1.0 + 1e-12))  # no bisection step to take
    assert f_end == 20.0
    assert e_end is e


@pytest.mark.parametrize(("status", "error", "message"), [
    (1, None, ""), (2, ValueError, "the margin t_central is NaN along the branch"),
    (3, RuntimeError, "brentq failed to converge after 100 iterations")])
def test_a_root_says_why_the_compiled_search_stopped(
    fig5: Design, monkeypatch: pytest.MonkeyPatch, status: int, error: type[Exception] | None, message: str
) -> None:
    # the compiled Brent search's status codes: 1 no sign change (no root), 2 a NaN margin,
    # 3 no convergence; both failures are said, with the margin's name
    from tdesign.kernels import continuation as kc
    from tdesign.modulation import CABLE_MIN, _Branch, _Conditions, _Margins
    from tdesign.workspace import resolving_regions

    e = next(x for x in equilibria(fig5, 20.0, 10.0) if x.antagonistic and x.stable)
    margins = _Margins(_Conditions(fig5, resolving_regions(fig5), CABLE_MIN, 1.0))
    monkeypatch.setattr(kc, "boundary_root", lambda *args: (status, math.nan))
    branch = _Branch(fig5, 2.0)
    if error is None:
        assert branch.root(e, 300.0, "t_central", margins) is None
    else:
        with pytest.raises(error, match="^" + message):
            branch.root(e, 300.0, "t_central", margins)


def test_seeds_are_the_narrow_stable_equilibria_at_the_top_middle_and_a_sixth_level(fig5: Design) -> None:
    from tdesign.modulation import CABLE_MIN, F_MIN, _Conditions, _seeds
    from tdesign.workspace import resolving_regions

    conditions = _Conditions(fig5, resolving_regions(fig5), CABLE_MIN, F_MIN)
    levels = np.geomspace(5.0, 150.0, 12)
    seeds = _seeds(conditions, 2.0, levels)
    assert [i for i, _ in seeds] == [11, 6, 2]
    for i, e in seeds:
        assert (e.t_left, e.t_right) == (levels[i], levels[i] / 2.0)
        assert e.stable
        assert e.t_central >= fig5.t_min
        assert conditions.margins(e)["region"] >= 0.0
    # soft lateral cables: the narrow equilibrium at the top level is unstable, so no seed there
    soft = fig5.replace(k_lateral=500.0)
    conditions = _Conditions(soft, resolving_regions(soft), CABLE_MIN, F_MIN)
    levels = np.geomspace(1.0, 200.0, 48)
    top = [e for e in equilibria(soft, 200.0, 100.0) if conditions.margins(e)["region"] >= 0.0]
    assert top
    assert not any(e.stable for e in top)
    assert [i for i, _ in _seeds(conditions, 2.0, levels)] == [24, 8]


# fig1a's masses and bounds with three narrow stable branches at ratio 0.5, each with a range
THREE = Design(name="three", b0=0.05114599702430163, b1=0.13960081806044314, h0=0.04542182271316381,
               h1=0.045169915983300446, l0=0.012186722456073521, mass=0.05, t_min=0.0, t_max=100.0,
               k_central=1.26e6, k_lateral=1000.0)


def test_a_design_with_several_narrow_branches_returns_the_widest_range() -> None:
    from tdesign.modulation import CABLE_MIN, F_MIN, _analyse_branch, _Branch, _Conditions, _levels
    from tdesign.workspace import resolving_regions

    r = modulation(THREE, ratio=0.5)
    assert r.ok
    # three distinct narrow, stable, taut equilibria at the top level: three branches
    conditions = _Conditions(THREE, resolving_regions(THREE), CABLE_MIN, F_MIN)
    f_a, f_b = _levels(THREE, 0.5, F_MIN)
    top = [e for e in equilibria(THREE, f_b, f_b / 0.5)
           if e.stable and e.t_central >= THREE.t_min and conditions.margins(e)["region"] >= 0.0]
    assert len(top) == 3
    assert r.n_branches == 3
    # each branch analysed on its own, from its top equilibrium: the result is the widest range
    levels = np.geomspace(f_a, f_b, 48)
    branch = _Branch(THREE, 0.5)
    ranges = [_analyse_branch(branch, conditions, branch.track(e, 47, levels), levels, 0.5, 1e-3)
              for e in top]
    assert all(x.ok for x in ranges)
    widest = max(ranges, key=lambda x: x.modulation_range)
    assert r.modulation_range == widest.modulation_range
    assert (r.f_lo, r.f_max, r.p_max) == (widest.f_lo, widest.f_max, widest.p_max)
    assert sorted(x.modulation_range for x in ranges)[0] < 0.5 * r.modulation_range


def _one_cell_regions(n: int, cells: list[tuple[int, int]]) -> Regions:
    """Regions on an ``n`` grid whose narrow region is the given cells, cut radius of the grid."""
    from tdesign.regions import NARROW, cut_radius

    centres = -np.pi + (np.arange(n) + 0.5) * (2.0 * np.pi / n)
    labels = np.zeros((n, n), dtype=np.int8)
    for i, j in cells:
        labels[i % n, j % n] = NARROW
    return Regions(centres, centres.copy(), labels, np.zeros((n, n), dtype=np.uint16), 0, (), (), cut_radius(n))


def test_a_seed_is_every_stable_taut_equilibrium_in_or_within_eps_of_the_narrow_region(fig5: Design) -> None:
    from tdesign.modulation import CABLE_MIN, F_MIN, _Conditions, _seeds

    levels = np.array([150.0])  # one level: the top, middle and sixth seed levels are all it
    found = equilibria(fig5, 150.0, 75.0)
    # exactly eps (3 cells of a 601 grid) from the only narrow cell: the margin is 0.0, it holds
    first = found[0]
    reg = _one_cell_regions(601, [])
    i, j = (int(k) for k in reg.cell_index(first.theta, first.phi))
    reg = _one_cell_regions(601, [(i + 3, j)])
    assert reg.eps - float(reg.distance_to_narrow(first.theta, first.phi)) == 0.0
    seeds = _seeds(_Conditions(fig5, reg, CABLE_MIN, F_MIN), 2.0, levels)
    assert [(k, e.theta, e.phi) for k, e in seeds] == [(0, first.theta, first.phi)] * 3
    # a stable, taut equilibrium that the multi-start lists after unstable ones is a seed too
    later = [k for k, e in enumerate(found) if k > 0 and e.stable and e.t_central >= fig5.t_min]
    assert later
    assert any(not e.stable for e in found[: later[0]])
    e = found[later[0]]
    i, j = (int(k) for k in reg.cell_index(e.theta, e.phi))
    seeds = _seeds(_Conditions(fig5, _one_cell_regions(601, [(i, j)]), CABLE_MIN, F_MIN), 2.0, levels)
    assert [(k, s.theta, s.phi) for k, s in seeds] == [(0, e.theta, e.phi)] * 3
