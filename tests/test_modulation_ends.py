"""Every end of the modulation range against an independent solve.

For each condition that can set ``F_lo`` or ``F_max`` a design where it binds; the level
the modulation reports is found again by multi-start equilibria (no continuation) at each
level, margins computed here from the equilibrium's stiffness matrix and cable
kinematics (not the fields the modulation reads), and plain bisection (not brentq).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np
import pytest

from tdesign.design import BUILTIN_DESIGNS, Design
from tdesign.geometry import FloatArray
from tdesign.kinetostatics import Equilibrium, cable_kinematics, equilibria
from tdesign.modulation import ModulationResult, modulation
from tdesign.regions import Regions
from tdesign.workspace import resolving_regions

#: The model guide's k_floor reference design (b0, b1, h0, l0, h1 in mm; 0.05 kg, [0, 200] N).
REFERENCE = BUILTIN_DESIGNS["fig5"].replace(
    name="reference", b0=42.5723e-3, b1=48.9510e-3, h0=59.0509e-3, l0=55.0165e-3, h1=15.9326e-3
)


def _nearest(design: Design, level: float, ratio: float, near: Equilibrium) -> Equilibrium | None:
    """The equilibrium nearest ``near`` on the torus among every one a multi-start finds,
    or None when none is within 0.05 rad (the branch does not exist at this level)."""
    found = equilibria(design, level, level / ratio)

    def gap(e: Equilibrium) -> float:
        return math.hypot(math.remainder(e.theta - near.theta, 2 * math.pi),
                          math.remainder(e.phi - near.phi, 2 * math.pi))

    best = min(found, key=gap, default=None)
    return best if best is not None and gap(best) < 0.05 else None


def _margin(design: Design, result: ModulationResult, name: str, e: Equilibrium,
            p_max: tuple[float, float]) -> float:
    """The margin of one condition, recomputed from the equilibrium's K and cable kinematics."""
    t = {"t_central": e.t_central, "t_left": e.t_left, "t_right": e.t_right}
    if name in t:
        return min(t[name] - design.t_min, design.t_max - t[name])
    if name == "stability":
        return float(np.linalg.eigvalsh(e.stiffness)[0])
    length, grad, _, unit = cable_kinematics(design, e.q)
    if name == "cable_length":
        return float(min(length[1], length[2])) - result.cable_min
    if name == "k_floor":
        n = np.array([-unit[0, 1], unit[0, 0]])
        c_tt = np.linalg.inv(e.stiffness)[:2, :2]
        return 1.0 / float(n @ c_tt @ n) - result.k_floor
    if name == "load":
        s = np.linalg.inv(-grad.T)
        tensions = np.array([e.t_central, e.t_left, e.t_right])
        room = np.minimum(tensions - design.t_min, design.t_max - tensions)
        return float(np.min(room / np.hypot(s[:, 0], s[:, 1]))) - result.load
    if name == "region":
        regions = _regions(design)
        return regions.eps - float(regions.distance_to_narrow(e.theta, e.phi))
    if name == "drift":
        return result.delta - math.hypot(e.x - p_max[0], e.y - p_max[1])
    if name == "f_min":
        return e.t_left - result.f_min
    raise AssertionError(name)


@functools.cache
def _regions(design: Design) -> Regions:
    return resolving_regions(design)


def _bisect(inside: float, outside: float, holds: Callable[[float], bool], rtol: float) -> float:
    """The last level from ``inside`` towards ``outside`` where ``holds`` is true."""
    assert holds(inside)
    assert not holds(outside)
    while abs(outside - inside) > rtol * abs(inside):
        mid = 0.5 * (inside + outside)
        inside, outside = (mid, outside) if holds(mid) else (inside, mid)
    return inside


def _follow(design: Design, start: Equilibrium, f_to: float, n: int = 40) -> Equilibrium | None:
    """The equilibrium at ``f_to`` reached from ``start`` by :func:`_nearest` over ``n``
    geometric levels (a multi-start at each; no Newton from the neighbour)."""
    e: Equilibrium | None = start
    for f in np.geomspace(start.t_left, f_to, n)[1:]:
        e = _nearest(design, float(f), 2.0, e) if e is not None else None
    return e


class _Angles:
    """A pose given by its angles only (what :func:`_nearest` compares)."""

    def __init__(self, theta: float, phi: float) -> None:
        self.theta, self.phi = theta, phi


def _independent_end(design: Design, r: ModulationResult, end: str, ratio: float = 2.0,
                     rtol: float = 1e-9, span: float = 1e-3) -> float:
    """The level of ``r``'s end ``"lo"`` or ``"max"`` where its named condition crosses zero
    (``branch_end``: where the equilibrium near the branch stops existing)."""
    name = r.f_lo_limit if end == "lo" else r.f_max_limit
    level = r.f_lo if end == "lo" else r.f_max
    reported = _Angles(r.theta_max, r.phi_max)
    at_max = _nearest(design, r.f_max, ratio, reported)  # type: ignore[arg-type]
    p_max = (at_max.x, at_max.y) if at_max is not None else r.p_max
    step = span * level
    inside, outside = (level - step, level + step) if end == "max" else (level + step, level - step)
    near = [_nearest(design, inside, ratio, reported)]  # type: ignore[arg-type]
    assert near[0] is not None

    def holds(f: float) -> bool:
        e = _nearest(design, f, ratio, near[0])  # type: ignore[arg-type]
        if e is None:
            return False
        ok = name == "branch_end" or _margin(design, r, name, e, p_max) >= 0.0
        if ok:
            near[0] = e
        return ok

    return _bisect(inside, outside, holds, rtol)


FIG5 = BUILTIN_DESIGNS["fig5"]
SHORT = FIG5.replace(name="short", b0=0.04, b1=0.04, h0=0.03, h1=0.03, l0=0.05)
# designs of the default search's history whose branch ends at the region's edge, at a
# fold, and at the top level (t_left = t_max)
EDGE = FIG5.replace(name="edge", b0=0.0455681948415, b1=0.0476802303789, h0=0.0823636663716,
                    h1=0.0100277410313, l0=0.037608592597)
FOLD = FIG5.replace(name="fold", b0=0.0547085508027, b1=0.0798723148417, h0=0.0791264751876,
                    h1=0.011241803929, l0=0.0396317208834)
TOP = FIG5.replace(name="top", b0=0.0753694627354, b1=0.0574470453689, h0=0.0351101335049,
                   h1=0.0258007885897, l0=0.0690890779054)

# (id, design, modulation options, end, limit, tolerance of the independent level)
CASES = [
    ("drift", FIG5, {}, "lo", "drift", 1e-7),
    ("t_central", FIG5, {}, "max", "t_central", 1e-7),
    ("k_floor", REFERENCE, {"k_floor": 500.0}, "lo", "k_floor", 1e-7),
    ("load", FIG5, {"load": 0.05}, "max", "load", 1e-7),
    ("cable_length", SHORT, {"f_min": 0.05}, "max", "cable_length", 1e-7),
    # multi-start Newton stops finding a branch shortly before its fold (the basins of
    # both merging equilibria shrink to nothing there): the fold agrees to 1e-3
    ("fold", FOLD, {}, "max", "branch_end", 1e-3),
    ("region", EDGE, {}, "max", "region", 1e-7),
    ("t_left", TOP, {}, "max", "t_left", 1e-7),
    ("stability", FIG5.replace(k_lateral=500.0), {}, "max", "stability", 1e-7),
]


@pytest.mark.parametrize(("design", "options", "end", "limit", "tol"),
                         [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_each_end_is_the_level_an_independent_solve_finds(
    design: Design, options: dict[str, float], end: str, limit: str, tol: float
) -> None:
    r = modulation(design, **options)
    assert r.f_lo_limit == limit if end == "lo" else r.f_max_limit == limit
    level = r.f_lo if end == "lo" else r.f_max
    assert _independent_end(design, r, end) == pytest.approx(level, rel=tol)


def _k_perp(design: Design, e: Equilibrium) -> float:
    """Stiffness felt at P perpendicular to the central cable, from K and the cable's unit vector."""
    _, _, _, unit = cable_kinematics(design, e.q)
    n = np.array([-unit[0, 1], unit[0, 0]])
    return 1.0 / float(n @ np.linalg.inv(e.stiffness)[:2, :2] @ n)


SOFT = BUILTIN_DESIGNS["fig1a"].replace(name="soft", k_lateral=100.0, k_central=1e4)


@pytest.mark.parametrize(("design", "options"), [(FIG5, {}), (REFERENCE, {"k_floor": 500.0}),
                                                 (SOFT, {}), (EDGE, {}), (FIG5.replace(k_lateral=2000.0), {})],
                         ids=["fig5", "k_floor", "soft", "region", "falling"])
def test_the_range_is_the_ratio_of_k_perp_at_the_independent_ends(
    design: Design, options: dict[str, float]
) -> None:
    r = modulation(design, **options)
    assert r.ok
    reported = _Angles(r.theta_max, r.phi_max)
    top = _nearest(design, r.f_max, 2.0, reported)  # type: ignore[arg-type]
    assert top is not None
    low = _follow(design, top, r.f_lo)
    assert low is not None
    m = _k_perp(design, top) / _k_perp(design, low)
    assert m > 0.0
    assert r.modulation_range == pytest.approx(m, rel=1e-6)
    assert (r.k_perp_lo, r.k_perp_max) == pytest.approx((_k_perp(design, low), _k_perp(design, top)),
                                                        rel=1e-6)


def test_the_soft_fig1a_keeps_its_range() -> None:
    # fig1a with soft cables: the drift sets F_lo and the branch's fold F_max
    r = modulation(SOFT)
    assert (r.status, r.f_lo_limit, r.f_max_limit) == ("ok", "drift", "branch_end")
    assert r.modulation_range == pytest.approx(5.33217, rel=1e-5)
    assert _independent_end(SOFT, r, "lo") == pytest.approx(r.f_lo, rel=1e-7)


def test_f_min_sets_the_low_end_where_the_drift_allows() -> None:
    r = modulation(REFERENCE)  # the drift stays within delta down to f_min
    assert (r.f_lo_limit, r.f_lo) == ("f_min", 1.0)
    top = _nearest(REFERENCE, r.f_max, 2.0, _Angles(r.theta_max, r.phi_max))  # type: ignore[arg-type]
    low = _follow(REFERENCE, top, 1.0)  # type: ignore[arg-type]
    assert top is not None
    assert low is not None
    assert math.hypot(low.x - top.x, low.y - top.y) < r.delta


def test_a_stability_limited_end_is_never_an_ok_range() -> None:
    # fig5 with soft lateral cables loses stability at F_max: k_perp vanishes there
    r = modulation(FIG5.replace(k_lateral=500.0))
    assert r.f_max_limit == "stability"
    assert r.status == "no_positive_range"
    assert "F_max (stability)" in r.reason
    # the top curve sample is F_max's equilibrium, its lowest eigenvalue a hair below zero
    top = _at(FIG5.replace(k_lateral=500.0), r.f_max, (r.curve_x[-1], r.curve_y[-1]))
    assert bool(r.curve_stable[-1]) == bool(np.linalg.eigvalsh(top.stiffness)[0] > 0.0)
    assert r.curve_stable[:-1].all()
    from tdesign.metrics import modulation_record

    record = modulation_record(r)
    assert record["modulation_status"] == "no_positive_range"
    assert record["modulation_range"] == 0.0


# the design the default search returned (reports/optimum.toml when this was written)
OPTIMUM = FIG5.replace(name="fig5-optimum", b0=0.04257231770925718, b1=0.048950999002133615,
                       h0=0.059050872065858434, h1=0.015932626430730873, l0=0.0550165015034107)


def test_the_shortest_lateral_cable_is_that_of_the_elastic_equilibria() -> None:
    r = modulation(OPTIMUM)
    assert r.cable_length_min == pytest.approx(5.0124e-3, abs=1e-6)
    # every equilibrium along the branch, found by multi-start, has no shorter lateral cable;
    # the shortest is at F_max, where the stretched central cable pulls the platform furthest
    top = _nearest(OPTIMUM, r.f_max, 2.0, _Angles(r.theta_max, r.phi_max))  # type: ignore[arg-type]
    assert top is not None
    lengths = []
    near = top
    for f in np.geomspace(r.f_max, r.f_lo, 40):
        e = _nearest(OPTIMUM, float(f), 2.0, near)
        assert e is not None
        near = e
        length, _, _, _ = cable_kinematics(OPTIMUM, e.q)
        lengths.append(float(min(length[1:])))
    assert r.cable_length_min == pytest.approx(min(lengths), abs=1e-12)
    assert r.cable_length_max == pytest.approx(lengths[0], abs=1e-12)
    assert r.cable_margin == pytest.approx(r.cable_length_min - 5e-3, abs=1e-15)
    # the rigid geometry at the same angles (unstretched l0) would say 5.17 mm
    from tdesign.geometry import cable_vectors

    rigid, _ = cable_vectors(OPTIMUM, r.theta_max, r.phi_max)
    assert float(np.linalg.norm(rigid[1:], axis=-1).min()) > r.cable_length_min + 1e-4


def test_the_model_reference_with_a_stiffness_floor() -> None:
    r = modulation(REFERENCE, k_floor=500.0)
    assert (r.f_lo_limit, r.f_max_limit) == ("k_floor", "t_central")
    assert r.f_lo == pytest.approx(3.74996, rel=1e-4)
    assert r.f_max == pytest.approx(133.387, rel=1e-4)
    assert r.modulation_range == pytest.approx(37.3606, rel=1e-4)
    assert r.k_perp_lo == pytest.approx(500.0, rel=1e-9)
    # without the floor F_lo is f_min and M the cap; fig5 is unchanged by the floor
    free = modulation(REFERENCE)
    assert free.modulation_range == pytest.approx(133.852, rel=1e-4)
    assert modulation(FIG5, k_floor=500.0).modulation_range == pytest.approx(3.1608, rel=1e-4)


def test_the_service_figures_at_both_ends() -> None:
    r = modulation(REFERENCE, k_floor=500.0)
    top = _nearest(REFERENCE, r.f_max, 2.0, _Angles(r.theta_max, r.phi_max))  # type: ignore[arg-type]
    assert top is not None
    for end, level in (("lo", r.f_lo), ("max", r.f_max)):
        e = top if end == "max" else _follow(REFERENCE, top, level)
        assert e is not None
        c = np.linalg.inv(e.stiffness)[:2, :2]
        kp = np.sort(np.linalg.eigvalsh(np.linalg.inv(c)))
        assert (getattr(r, f"kp_min_{end}"), getattr(r, f"kp_max_{end}")) == pytest.approx(tuple(kp), rel=1e-6)
        assert getattr(r, f"displacement_{end}") == pytest.approx(1.0 / kp[0], rel=1e-6)
        assert getattr(r, f"stiffness_ratio_{end}") == pytest.approx(kp[1] / kp[0], rel=1e-6)
        # capacity margin of the equilibrium's own geometry, by the conic program
        from tdesign.wrench.conic import capacity_margin

        _, grad, _, _ = cable_kinematics(REFERENCE, e.q)
        exact = float(capacity_margin(REFERENCE, -grad.T[None]).value[0])
        assert getattr(r, f"capacity_{end}") == pytest.approx(exact, rel=1e-5, abs=1e-9)
    # at F_max the central tension is at its bound: nothing is left to carry a load
    assert r.capacity_max == pytest.approx(0.0, abs=1e-9)
    assert r.capacity_lo > 0.0
    d = r.to_dict()
    for key in ("kp_min_lo", "stiffness_ratio_max", "displacement_lo", "capacity_lo", "cable_margin"):
        assert d[key] == getattr(r, key)


# a design (fig1a's masses and bounds) whose shortest lateral cable along the branch is at an
# inner level, between two curve samples, at a drift allowance of 5 cm and f_min 0.1 N
INNER = BUILTIN_DESIGNS["fig1a"].replace(name="inner", b0=0.0984, b1=0.0290, h0=0.0201, h1=0.0320,
                                         l0=0.0439)


def _at(design: Design, level: float, p: tuple[float, float], ratio: float = 2.0) -> Equilibrium:
    """The equilibrium a multi-start finds at ``level`` nearest the point ``p``."""
    return min(equilibria(design, level, level / ratio), key=lambda e: math.hypot(e.x - p[0], e.y - p[1]))


def test_every_curve_sample_is_the_equilibrium_an_independent_solve_finds() -> None:
    from tdesign.wrench.conic import capacity_margin

    r = modulation(INNER, f_min=0.1, delta=0.05)
    assert (r.status, r.f_lo_limit, r.f_max_limit) == ("ok", "f_min", "t_left")
    n = len(r.curve_f)
    for arr in (r.curve_x, r.curve_y, r.curve_t_central, r.curve_stable, r.curve_capacity,
                r.curve_cable_length):
        assert arr.shape == (n,)
    for k in range(0, n, 3):
        e = _at(INNER, float(r.curve_f[k]), (r.curve_x[k], r.curve_y[k]))
        assert math.hypot(e.x - r.curve_x[k], e.y - r.curve_y[k]) < 1e-9
        length, grad, _, _ = cable_kinematics(INNER, e.q)
        assert r.curve_t_central[k] == pytest.approx(e.t_central, rel=1e-9)
        assert r.curve_stable[k] == bool(np.linalg.eigvalsh(e.stiffness)[0] > 0.0)
        assert r.curve_cable_length[k] == pytest.approx(float(min(length[1:])), abs=1e-12)
        exact = float(capacity_margin(INNER, -grad.T[None]).value[0])
        assert r.curve_capacity[k] == pytest.approx(exact, rel=1e-5, abs=1e-9)


@pytest.mark.parametrize(("ratio", "f_min", "cable"), [(2.0, 0.1, 2), (0.5, 0.05, 1), (2.0, 0.3, 2), (2.0, 0.33, 2)],
                         ids=["right", "left-mirrored", "near-f_lo", "first-inner"])
def test_the_shortest_lateral_cable_between_two_samples_is_found_between_them(
    ratio: float, f_min: float, cable: int
) -> None:
    # ratio 0.5 is the mirror image (the design is symmetric about x = 0): the other cable is
    # the shorter; with f_min 0.3 N the shortest sample is the third, below 2 F_lo; with 0.33 N
    # the second, next to F_lo
    from scipy.optimize import minimize_scalar

    r = modulation(INNER, ratio=ratio, f_min=f_min, delta=0.05)
    assert (r.status, r.f_lo) == ("ok", f_min)
    i = int(np.argmin(r.curve_cable_length))
    assert 0 < i < len(r.curve_f) - 1  # an inner sample is the shortest
    # the refined minimum lies below every sample, by far more than the tolerance
    assert r.cable_length_min < r.curve_cable_length[i] - 1e-6
    assert r.cable_length_min < min(r.cable_length_lo, r.cable_length_max)
    near = (r.curve_x[i], r.curve_y[i])

    def lengths(level: float) -> FloatArray:
        length, _, _, _ = cable_kinematics(INNER, _at(INNER, level, near, ratio).q)
        return np.asarray(length[1:])

    assert int(np.argmin(lengths(float(r.curve_f[i])))) + 1 == cable
    found = minimize_scalar(lambda f: float(lengths(f).min()), bounds=(r.curve_f[i - 1], r.curve_f[i + 1]),
                            method="bounded", options={"xatol": 1e-10})
    assert r.cable_length_min == pytest.approx(float(found.fun), abs=1e-12)
    assert r.cable_margin == pytest.approx(float(found.fun) - 5e-3, abs=1e-12)


def test_the_shortest_lateral_cable_next_to_f_max_is_found_below_it(monkeypatch: pytest.MonkeyPatch) -> None:
    # the mirrored branch cut just above its shortest sample: the minimum is then between the
    # last inner sample's neighbours, F_max one of them
    from tdesign.modulation import _Branch, _shortest_lateral

    r = modulation(INNER, ratio=0.5, f_min=0.05, delta=0.05)
    i = int(np.argmin(r.curve_cable_length))
    branch = _Branch(INNER, 0.5)
    e_max = _at(INNER, float(r.curve_f[i + 1]), (r.curve_x[i + 1], r.curve_y[i + 1]), 0.5)
    e_lo = _at(INNER, float(r.curve_f[0]), (r.curve_x[0], r.curve_y[0]), 0.5)
    chain = branch.follow(e_max, r.curve_f[: i + 2][::-1])[::-1]  # by rising level
    assert len(chain) == i + 2
    assert r.curve_f[i] > 0.5 * e_max.t_left  # the shortest sample is in the upper half
    shortest = _shortest_lateral(branch, e_lo, e_max, chain)
    assert shortest == pytest.approx(r.cable_length_min, abs=1e-12)
    assert shortest < r.curve_cable_length[i] - 1e-6
    # a level the branch does not reach counts as no shorter cable: the search keeps the sample
    monkeypatch.setattr(_Branch, "step", lambda self, e, level, depth=4: None)
    assert _shortest_lateral(branch, e_lo, e_max, chain) == pytest.approx(r.curve_cable_length[i], abs=1e-12)


@pytest.mark.parametrize(("k_lateral", "sign"), [(300.0, 1.0), (500.0, -1.0)])
def test_a_vanishing_k_perp_at_a_stability_limited_f_max_gives_no_range(k_lateral: float, sign: float) -> None:
    # softer lateral cables: F_max where K turns singular, k_perp there a rounding error of
    # either sign (a tiny positive M is no range either)
    r = modulation(FIG5.replace(k_lateral=k_lateral))
    assert (r.f_lo_limit, r.f_max_limit) == ("drift", "stability")
    assert 0.0 < sign * r.k_perp_max < 1e-6 * r.k_perp_lo
    assert r.status == "no_positive_range"
    assert r.reason == (f"k_perp is {r.k_perp_lo:.6g} N/m at F_lo (drift) and {r.k_perp_max:.6g} N/m at "
                        "F_max (stability): no positive, finite range (a stability-limited end has "
                        "lost its stiffness)")


def test_a_range_below_one_is_still_a_range() -> None:
    # stiffer lateral cables (2000 N/m): k_perp falls as the force rises, M < 1 is a valid answer
    r = modulation(FIG5.replace(k_lateral=2000.0))
    assert (r.status, r.reason, r.f_lo_limit, r.f_max_limit) == ("ok", "", "drift", "t_central")
    assert 0.0 < r.modulation_range < 1.0  # its value: test_the_range_is_the_ratio_of_k_perp_...
