"""The compiled continuation (tdesign.kernels.continuation) against the Python one, on branches
short enough to run uncompiled.

The reference is :class:`legacy.PythonBranch` (:class:`tdesign.continuation.Branch` with one
:func:`~tdesign.kinetostatics.refine_equilibrium` call per step, the documented subdivision,
bisection and :func:`tdesign.continuation.python_root`) and the margins of
:class:`tdesign.modulation._Margins` on a small hand-made region grid. Levels and seeds were
picked so that each path is taken: steps that need 0 to 4 splits (and one that would need 5),
geometric and arithmetic means, a Newton step that needs its 15th iteration, one that jumps by
more than 0.5 rad, branch ends, and every status of the root search. ``make mutation`` runs
this file with ``NUMBA_DISABLE_JIT=1`` (a few seconds).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from legacy import PythonBranch
from test_modulation_ends import CASES

import tdesign.continuation as tc
import tdesign.modulation as mod
from tdesign.design import BUILTIN_DESIGNS, Design
from tdesign.geometry import wrap_angle
from tdesign.kernels import continuation as kc
from tdesign.kernels import design_params
from tdesign.kernels import equilibrium as ke
from tdesign.kinetostatics import Equilibrium, _from_row, equilibria
from tdesign.regions import NARROW, Regions
from tdesign.roots import brentq
from tdesign.workspace import grid_axis

DESIGNS: dict[str, Design] = {c[0]: c[1] for c in CASES} | {"fig5": BUILTIN_DESIGNS["fig5"]}
RATIO = 2.0
#: refine_equilibrium's Newton settings and the Branch's splits, as documented
#: (kernels.continuation.STEP_ITER, STEP_TOL, MAX_JUMP, STEP_DEPTH).
DEPTH = 4


@functools.cache
def seed(name: str, level: float) -> Equilibrium:
    """The first stable equilibrium at ``level`` (``t_right = level / 2``) of a design."""
    return next(e for e in equilibria(DESIGNS[name], level, level / RATIO) if e.stable)


def z_of(e: Equilibrium) -> np.ndarray:
    return np.array([e.theta, e.phi, e.central_length])


def fields(e: Equilibrium) -> tuple[object, ...]:
    """What an equilibrium of the branch is (the fields the modulation reads)."""
    return (e.x, e.y, e.theta, e.phi, e.t_central, e.t_left, e.t_right, e.central_length,
            e.lateral_lengths, e.stable, tuple(e.k.tolist()), e.k_perp, e.kind)


# (design, seed level, levels): levels that need 0..4 splits, one that needs 5 and some that
# no split reaches; means of both kinds (positive levels, and a level <= 0 on either side)
STEPS = [
    ("fig5", 20.0, (25.0, 5000.0, 1e5, -0.1, -0.5)),  # -0.1: Newton jumps by more than 0.5 rad
    ("fig5", 2.0, (300.0, 71356.36332335735, -1.0)),  # 71356.4: converges in exactly 16 iterations
    ("fig5", -5.0, (-1.0, -0.5)),
    ("k_floor", 20.0, (-3.0, 0.0, 300.0, 8000.0)),
    ("k_floor", 2.0, (-30.0, 3000.0, -0.19487678426697488, -2.0)),  # -0.1949: 5 splits
    ("fold", 20.0, (0.2,)),
    ("t_left", 2.0, (0.0, 0.2)),
]


@pytest.mark.parametrize(("name", "f0", "levels"), STEPS, ids=[f"{s[0]}-{s[1]}" for s in STEPS])
def test_a_step_at_each_depth_is_the_python_recursion(name: str, f0: float, levels: tuple[float, ...]) -> None:
    e = seed(name, f0)
    p = design_params(DESIGNS[name])
    python = PythonBranch(DESIGNS[name], RATIO)
    for level in levels:
        for depth in range(DEPTH + 2):
            row = np.full(ke.N_FIELDS, np.nan)
            z0 = z_of(e)
            ok = kc.step(p, z0, e.t_left, level, RATIO, depth, row)  # type: ignore[attr-defined]
            assert np.array_equal(z0, z_of(e))  # the start is left as it was
            want = python.step(e, level, depth)
            assert ok == (want is not None), (level, depth)
            if want is not None:
                assert fields(_from_row(row, False)) == fields(want), (level, depth)


@pytest.mark.parametrize(("start", "level"), [(0.0, 5.0), (0.5, 2000.0), (0.25, 5.0)])
def test_a_step_from_a_low_level_splits_at_the_right_mean(start: float, level: float) -> None:
    # from 0 N the arithmetic mean (the geometric one would be 0 itself); from 0.5 N and 0.25 N
    # (below 1 N) still the geometric one
    name = "k_floor"
    python = PythonBranch(DESIGNS[name], RATIO)
    e0 = python.step(seed(name, 20.0), start)
    assert e0 is not None
    assert e0.t_left == start
    p = design_params(DESIGNS[name])
    for depth in range(4):
        row = np.full(ke.N_FIELDS, np.nan)
        ok = kc.step(p, z_of(e0), e0.t_left, level, RATIO, depth, row)  # type: ignore[attr-defined]
        want = python.step(e0, level, depth)
        assert ok == (want is not None), depth
        if want is not None:
            assert fields(_from_row(row, False)) == fields(want)
    assert python.step(e0, level, 0) is None  # guard: the step is split
    assert python.step(e0, level, 3) is not None


def test_the_steps_above_take_every_path() -> None:
    # guard: the cases above need 0, 1, 2, 3, 4 and 5 splits, and some level none reaches
    python = {name: PythonBranch(DESIGNS[name], RATIO) for name in DESIGNS}
    need = set()
    for name, f0, levels in STEPS:
        for level in levels:
            reached = [python[name].step(seed(name, f0), level, d) is not None for d in range(DEPTH + 2)]
            need.add(reached.index(True) if any(reached) else None)
    assert need == {0, 1, 2, 3, 4, 5, None}


def test_start_of_wraps_the_angles_and_keeps_the_length() -> None:
    rng = np.random.default_rng(5)
    for _ in range(200):
        row = rng.uniform(-20.0, 20.0, ke.N_FIELDS)
        z = np.full(3, np.nan)
        kc.start_of(row, z)  # type: ignore[attr-defined]
        assert z.tolist() == [float(wrap_angle(row[2])), float(wrap_angle(row[3])), row[7]]
    row = np.zeros(ke.N_FIELDS)
    row[2], row[3], row[7] = np.pi, -np.pi, 0.04
    z = np.empty(3)
    kc.start_of(row, z)  # type: ignore[attr-defined]
    assert z.tolist() == [-np.pi, -np.pi, 0.04]


# (design, seed level, seed index, levels): a branch tracked both ways, ending on either side
TRACKS = [
    ("fig5", 20.0, 3, (-0.5, 1.0, 5.0, 20.0, 80.0, 300.0, 1200.0, 5000.0, 1e5, 2e5)),
    ("k_floor", 2.0, 2, (-0.19487678426697488, -0.1, 2.0, 40.0, 600.0, 3000.0, 8000.0)),
    ("fig5", 2.0, 0, (2.0, 50.0, 71356.36332335735)),
    ("fig5", 20.0, 1, (1.0, 20.0, 5000.0, 1e5)),  # the first step up is split
    ("k_floor", 20.0, 0, (20.0, 40.0, 2000.0)),  # the second step is split: from 40 N, not 20 N
]


@pytest.mark.parametrize(("name", "f0", "index", "levels"), TRACKS, ids=[f"{t[0]}-{t[1]}" for t in TRACKS])
def test_track_is_the_python_track(name: str, f0: float, index: int, levels: tuple[float, ...]) -> None:
    e = seed(name, f0)
    at = np.array(levels)
    assert at[index] == f0
    rows = np.full((at.size, ke.N_FIELDS), np.nan)
    found = np.ones(at.size, dtype=np.bool_)  # every entry must be written
    kc.track(design_params(DESIGNS[name]), z_of(e), e.t_left, index, at, RATIO, rows, found)  # type: ignore[attr-defined]
    want = PythonBranch(DESIGNS[name], RATIO).track(e, index, at)
    assert not found[index]
    assert np.isnan(rows[index]).all()  # the seed's own row is not written
    for i, w in enumerate(want):
        if i == index:
            continue
        assert found[i] == (w is not None), i
        if w is not None:
            assert fields(_from_row(rows[i], False)) == fields(w), i
    assert not found.all()
    assert found.sum() >= 1


@pytest.mark.parametrize(("name", "f0", "levels"), [
    ("fig5", 20.0, (30.0, 300.0, 5000.0, 1e5, 300.0)),  # stops at 1e5
    ("fig5", 20.0, (10.0, 5.0, 1.0)),  # reaches every level
    ("k_floor", 2.0, (-0.19487678426697488,)),  # stops at once
    ("k_floor", 20.0, (40.0, 2000.0)),  # the second step is split: from 40 N, not 20 N
])
def test_follow_is_the_python_follow(name: str, f0: float, levels: tuple[float, ...]) -> None:
    e = seed(name, f0)
    at = np.array(levels)
    rows = np.full((at.size, ke.N_FIELDS), np.nan)
    count = kc.follow(design_params(DESIGNS[name]), z_of(e), e.t_left, at, RATIO, rows)  # type: ignore[attr-defined]
    want = PythonBranch(DESIGNS[name], RATIO).follow(e, at)
    assert count == len(want)
    assert [fields(_from_row(r, False)) for r in rows[:count]] == [fields(_from_row(w, False)) for w in want]
    assert np.isnan(rows[count + 1:]).all()  # (the failed step's row is undefined)


@pytest.mark.parametrize("rtol", [tc.FOLD_RTOL, 1e-3])
@pytest.mark.parametrize(("name", "f0", "f_bad"), [("fig5", 20.0, 1e5), ("k_floor", 20.0, 8000.0),
                                                   ("k_floor", 2.0, -2.0)])
def test_branch_end_is_the_python_bisection(name: str, f0: float, f_bad: float, rtol: float,
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    e = seed(name, f0)
    p = design_params(DESIGNS[name])
    monkeypatch.setattr(tc, "FOLD_RTOL", rtol)
    f_want, e_want = PythonBranch(DESIGNS[name], RATIO).end(e, f_bad)
    row = np.full(ke.N_FIELDS, np.nan)
    f_end, moved = kc.branch_end(p, z_of(e), e.t_left, f_bad, RATIO, rtol, row)  # type: ignore[attr-defined]
    assert moved
    assert f_end == f_want
    assert fields(_from_row(row, False)) == fields(e_want)
    assert abs(f_bad - f_end) > rtol * max(1.0, abs(f_end))  # f_bad itself is not reached
    # from the end the branch goes no further: no trial is reached, the end is the start
    e_end = _from_row(row, False)
    again = np.full(ke.N_FIELDS, np.nan)
    f_again, moved = kc.branch_end(p, z_of(e_end), e_end.t_left, f_bad, RATIO, rtol, again)  # type: ignore[attr-defined]
    f_python, e_python = PythonBranch(DESIGNS[name], RATIO).end(e_end, f_bad)
    assert f_again == f_python
    assert moved == (e_python is not e_end)
    if not moved:
        assert f_again == e_end.t_left
        assert np.isnan(again).all()


def test_branch_end_within_the_tolerance_is_the_start(monkeypatch: pytest.MonkeyPatch) -> None:
    # a bracket of exactly rtol max(1, |F|) (dyadic numbers): done before any trial
    e = seed("fig5", 20.0)
    assert e.t_left == 20.0
    rtol = 2.0**-20
    monkeypatch.setattr(tc, "FOLD_RTOL", rtol)
    for f_bad in (20.0 + 20.0 * rtol, 20.0 - 20.0 * rtol):
        row = np.full(ke.N_FIELDS, np.nan)
        f_end, moved = kc.branch_end(design_params(DESIGNS["fig5"]), z_of(e), e.t_left, f_bad, RATIO, rtol, row)  # type: ignore[attr-defined]
        assert (f_end, moved) == (e.t_left, False)
        assert np.isnan(row).all()
        assert PythonBranch(DESIGNS["fig5"], RATIO).end(e, f_bad) == (e.t_left, e)


def test_branch_end_without_a_tolerance_halves_sixty_times(monkeypatch: pytest.MonkeyPatch) -> None:
    # rtol = 0 on a bracket 2000 times the end's level: the sixty halvings all count (the
    # bracket is still wider than a float's spacing at the end after them)
    name = "k_floor"
    e = seed(name, 20.0)
    monkeypatch.setattr(tc, "FOLD_RTOL", 0.0)
    f_want, e_want = PythonBranch(DESIGNS[name], RATIO).end(e, 1e7)
    row = np.full(ke.N_FIELDS, np.nan)
    f_end, moved = kc.branch_end(design_params(DESIGNS[name]), z_of(e), e.t_left, 1e7, RATIO, 0.0, row)  # type: ignore[attr-defined]
    assert moved
    assert f_end == f_want
    assert fields(_from_row(row, False)) == fields(e_want)
    assert 3000.0 < f_end < 8000.0


# ---- the margins ---------------------------------------------------------------------------

N = 24  #: cells a side of the hand-made region grid


def regions(narrow: list[tuple[int, int]], eps: float, n: int = N) -> Regions:
    labels = np.zeros((n, n), dtype=np.int8)
    for i, j in narrow:
        labels[i, j] = NARROW
    axis = grid_axis(n)
    return Regions(theta=axis, phi=axis, labels=labels, components=np.zeros((n, n), dtype=np.uint16),
                   n_components=0, narrow_components=(), poses=(), eps=eps)


def cell_of(e: Equilibrium, n: int = N) -> tuple[int, int]:
    step = 2.0 * np.pi / n
    return int(np.floor((e.theta + np.pi) / step)) % n, int(np.floor((e.phi + np.pi) / step)) % n


def conditions(design: Design, narrow: list[tuple[int, int]], eps: float = 0.4, n: int = N,
               **options: float) -> mod._Conditions:
    values = {"cable_min": 0.01, "f_min": 1.0} | options
    return mod._Conditions(design, regions(narrow, eps, n), **values)


def margin_cases() -> list[tuple[Equilibrium, mod._Margins]]:
    out = []
    for name, f0, level in (("fig5", 20.0, 150.0), ("fig5", 2.0, 300.0), ("k_floor", 20.0, -3.0),
                            ("t_left", 2.0, 0.2), ("stability", 20.0, 60.0)):
        e = PythonBranch(DESIGNS[name], RATIO).step(seed(name, f0), level)
        assert e is not None
        i, j = cell_of(e)
        for narrow, eps in (([(i, j)], 0.4), ([((i + 3) % N, (j - 2) % N)], 0.2), ([((i + 1) % N, j)], 0.01),
                            ([], 0.3), ([((i + 9) % N, (j + 9) % N)], 0.5)):
            for side in (1.0, -1.0):  # the options that make each margin hold, then fail
                floor = max(0.0, min(e.t_central, e.t_left, e.t_right) - side * 0.25)  # t_min binds too
                design = DESIGNS[name].replace(t_min=floor, t_max=max(floor + 1.0, 200.0))
                c = conditions(design, narrow, eps, cable_min=min(e.lateral_lengths) - side * 1e-3,
                               f_min=level - side * 0.5, k_floor=max(e.k_perp - side * 3.0, 1.0))
                out.append((e, mod._Margins(c)))
                out.append((e, c.with_drift(np.array([e.x + 1e-3, e.y - 2e-3]), 2.2e-3 + side * 1e-3)))
    return out


def test_each_margin_is_that_of_the_modulation() -> None:
    seen = set()
    for e, margins in margin_cases():
        row = np.full(ke.N_FIELDS, np.nan)
        assert kc.step(design_params(margins.conditions.design), z_of(e), e.t_left, e.t_left, RATIO, 0, row)  # type: ignore[attr-defined]
        e_row = _from_row(row, False)
        want = margins(e_row)
        c = margins.conditions
        for name, value in want.items():
            got = kc.margin(kc.CONDITIONS.index(name), row, margins.options(), c.region.labels, c.reach())  # type: ignore[attr-defined]
            assert got == value, name
            seen.add((name, value >= 0.0))
        assert math.isnan(kc.margin(kc.CONDITIONS.index("load"), row, margins.options(), c.region.labels, 1))  # type: ignore[attr-defined]
        assert math.isnan(kc.margin(len(kc.CONDITIONS), row, margins.options(), c.region.labels, 1))  # type: ignore[attr-defined]
    # guard: each margin is met holding and failing (region: inside, near and far from narrow cells)
    assert seen == {(n, s) for n in set(kc.CONDITIONS) - {"load"} for s in (True, False)}


def test_the_region_margin_wraps_the_angles_of_the_row() -> None:
    # the row's angles are not wrapped (the continuation's are not): the cell is that of the wrapped pose
    e = PythonBranch(DESIGNS["fig5"], RATIO).step(seed("fig5", 20.0), 30.0)
    assert e is not None
    c = conditions(DESIGNS["fig5"], [cell_of(e)], 0.3)
    row = np.full(ke.N_FIELDS, np.nan)
    kc.step(design_params(DESIGNS["fig5"]), z_of(e), e.t_left, e.t_left, RATIO, 0, row)  # type: ignore[attr-defined]
    for turns in (-2, 1, 3):
        shifted = row.copy()
        shifted[2] += 2.0 * np.pi * turns
        shifted[3] -= 2.0 * np.pi * turns
        got = kc.margin(kc.CONDITIONS.index("region"), shifted, c.options(), c.region.labels, c.reach())  # type: ignore[attr-defined]
        assert got == pytest.approx(0.3, abs=1e-12)  # on the narrow cell
    assert c.options()[9] == 2.0 * np.pi / N


#: Row angles a few ulps from a cell's edge (of the 24-cell grid) where wrapping them another
#: way (a turn added before or after the modulo) rounds them into the next cell.
EDGE_ANGLES = (19.896753472735355, -4.4505895925855405, -5.235987755982989, -1.3089969389957472)


def test_the_region_margin_of_angles_on_a_cell_edge_is_that_of_the_regions() -> None:
    e = PythonBranch(DESIGNS["fig5"], RATIO).step(seed("fig5", 20.0), 30.0)
    assert e is not None
    row = np.full(ke.N_FIELDS, np.nan)
    kc.step(design_params(DESIGNS["fig5"]), z_of(e), e.t_left, e.t_left, RATIO, 0, row)  # type: ignore[attr-defined]
    for k, angle in enumerate(EDGE_ANGLES):
        for axis in (2, 3):  # theta, then phi
            edge = row.copy()
            edge[axis] = angle
            edge[5 - axis] = grid_axis(N)[(3 * k + axis) % N]  # the other angle on a cell centre
            e_edge = _from_row(edge, False)
            c = conditions(DESIGNS["fig5"], [cell_of(e_edge)], 0.2)
            want = mod._Margins(c)(e_edge)["region"]
            got = kc.margin(kc.CONDITIONS.index("region"), edge, c.options(), c.region.labels, c.reach())  # type: ignore[attr-defined]
            assert got == want == 0.2, (angle, axis)


# ---- the root of a margin ------------------------------------------------------------------

# (design, seed level, start level, f_bad, condition, options of _Conditions, drift)
ROOTS = [
    ("fig5", 20.0, 30.0, 20.0, "f_min", {"f_min": 25.0}, None),
    ("fig5", 20.0, 20.0, 30.0, "f_min", {"f_min": 25.0}, None),  # fails at the start: no root
    ("fig5", 20.0, 20.0, 300.0, "t_left", {"t_max": 100.0}, None),
    ("fig5", 20.0, 20.0, 150.0, "drift", {}, 2e-4),
    ("fig5", 20.0, 20.0, 150.0, "cable_length", {}, None),
    ("fig5", 20.0, 20.0, 150.0, "t_central", {"t_max": 60.0}, None),
    ("k_floor", 20.0, 150.0, 2.0, "k_floor", {"k_floor": 500.0}, None),
    ("stability", 20.0, 20.0, 200.0, "stability", {}, None),
    ("fig5", 20.0, 20.0, 1e5, "t_central", {"t_max": 1e7}, None),  # the root is past the branch end
    ("k_floor", 2.0, 2.0, -0.19487678426697488, "f_min", {"f_min": -1.0}, None),  # f_bad needs 5 splits
    ("fig5", 20.0, 30.0, 20.0, "f_min", {"f_min": 30.0}, None),  # the margin is 0 at the start: the root
    ("fig5", 20.0, 30.0, 20.0, "f_min", {"f_min": 20.0}, None),  # 0 at f_bad: no sign change
    ("fig5", 2.0, 2.0, 1200.0, "region", {}, None),  # the branch leaves the narrow cell's disc
]


def _root_case(case: tuple) -> tuple[Equilibrium, float, str, mod._Margins, Design]:  # type: ignore[type-arg]
    name, f0, start, f_bad, condition, options, drift = case
    design = DESIGNS[name]
    design = design.replace(**{k: v for k, v in options.items() if k in ("t_max",)})
    e = PythonBranch(design, RATIO).step(seed(name, f0), start)
    assert e is not None
    extra = {k: v for k, v in options.items() if k not in ("t_max",)}
    if condition == "cable_length":
        far = PythonBranch(design, RATIO).step(e, f_bad)
        assert far is not None
        extra["cable_min"] = 0.5 * (min(e.lateral_lengths) + min(far.lateral_lengths))
    eps, n = 3.0, N
    if condition == "region":  # a disc about the start's cell that the branch leaves before f_bad
        far = PythonBranch(design, RATIO).step(e, f_bad)
        assert far is not None
        n = 2000  # cells of 3 mrad: the branch crosses a few
        i, j = cell_of(e, n)
        narrow = [((i + 1) % n, j)]  # next to the start's cell: its distance is searched too
        eps = 0.6 * float(regions(narrow, 1.0, n).distance_to_narrow(far.theta, far.phi))
        assert 2.0 * np.pi / n < eps < 0.5
    else:
        narrow = [cell_of(e, n)]
    c = conditions(design, narrow, eps, n, **extra)
    margins = c.with_drift(np.array([e.x, e.y]), drift) if drift is not None else mod._Margins(c)
    return e, f_bad, condition, margins, design


@pytest.mark.parametrize("case", ROOTS, ids=[f"{r[0]}-{r[4]}-{r[3]}" for r in ROOTS])
def test_boundary_root_is_the_python_root(case: tuple) -> None:  # type: ignore[type-arg]
    e, f_bad, condition, margins, design = _root_case(case)
    c = margins.conditions
    xtol = tc.XTOL * max(1.0, abs(e.t_left))
    out = np.full(ke.N_FIELDS, np.nan)
    status, root = kc.boundary_root(design_params(design), z_of(e), e.t_left, f_bad, RATIO,  # type: ignore[attr-defined]
                                    kc.CONDITIONS.index(condition), margins.options(), c.region.labels, c.reach(),
                                    xtol, 1e-15, out)
    branch = PythonBranch(design, RATIO)

    def g(level: float) -> float:
        reached = branch.step(e, level)
        return -1.0 if reached is None else margins(reached)[condition]

    if not (g(e.t_left) >= 0.0 > g(f_bad)):
        assert (status, math.isnan(root)) == (1, True)
        return
    want = brentq(g, e.t_left, f_bad, xtol=xtol, rtol=1e-15)
    e_want = branch.step(e, want)
    if e_want is None:  # brentq ended on the far side of the branch's end
        assert (status, math.isnan(root)) == (4, True)
        return
    assert (status, root) == (0, want)
    assert fields(_from_row(out, False)) == fields(e_want)
    assert python_root_agrees(branch, e, f_bad, condition, margins, want)


def python_root_agrees(branch: PythonBranch, e: Equilibrium, f_bad: float, name: str, margins: mod._Margins,
                       root: float) -> bool:
    found = tc.python_root(branch, e, f_bad, name, margins)
    return found is not None and found[0] == root


def test_the_roots_above_meet_every_status_but_the_nan_one() -> None:
    statuses = []
    for case in ROOTS:
        e, f_bad, condition, margins, design = _root_case(case)
        c = margins.conditions
        out = np.empty(ke.N_FIELDS)
        statuses.append(kc.boundary_root(design_params(design), z_of(e), e.t_left, f_bad, RATIO,  # type: ignore[attr-defined]
                                         kc.CONDITIONS.index(condition), margins.options(), c.region.labels,
                                         c.reach(), tc.XTOL * max(1.0, abs(e.t_left)), 1e-15, out)[0])
    assert set(statuses) == {0, 1, 4}
    assert statuses.count(0) >= 6


def test_a_nan_margin_and_no_convergence_have_their_statuses() -> None:
    e, f_bad, condition, margins, design = _root_case(ROOTS[3])  # the drift reaches 0.2 mm
    c = margins.conditions
    p, z0, code = design_params(design), z_of(e), kc.CONDITIONS.index(condition)
    out = np.full(ke.N_FIELDS, np.nan)
    args = (p, z0, e.t_left, f_bad, RATIO, code, margins.options(), c.region.labels, c.reach())
    assert kc.boundary_root(*args, 1e-12, 1e-15, out)[0] == 0  # type: ignore[attr-defined]
    # no tolerance at all: Brent never stops within its 100 iterations
    status, root = kc.boundary_root(*args, 0.0, 0.0, out)  # type: ignore[attr-defined]
    assert status == 3
    assert math.isnan(root)
    # the region margin with eps = inf and a search reach of one cell: inf on the narrow cell of
    # the start and the four next to it, inf - inf = NaN on the cells beyond, -1 past the branch's end;
    # brentq (the reference) stops at the NaN with its ValueError
    e = seed("k_floor", 20.0)
    design, n = DESIGNS["k_floor"], 200
    step = 2.0 * np.pi / n
    start_cell = (int(np.floor((e.theta + np.pi) / step)) % n, int(np.floor((e.phi + np.pi) / step)) % n)
    labels = np.zeros((n, n), dtype=np.int8)
    labels[start_cell] = NARROW
    options = np.array([0.0, 200.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, np.inf, step])
    branch = PythonBranch(design, RATIO)

    def g(level: float) -> float:
        reached = branch.step(e, level)
        if reached is None:
            return -1.0
        i, j = (int(np.floor((a + np.pi) / step)) % n for a in (reached.theta, reached.phi))
        di, dj = ((a - b + n // 2) % n - n // 2 for a, b in ((i, start_cell[0]), (j, start_cell[1])))
        return math.inf if di * di + dj * dj <= 1 else math.nan  # within one cell, between centres

    with pytest.raises(ValueError, match="NaN"):
        brentq(g, e.t_left, 8000.0, xtol=1e-12, rtol=1e-15)
    with np.errstate(invalid="ignore"):  # inf - inf in plain Python (NUMBA_DISABLE_JIT)
        status, root = kc.boundary_root(design_params(design), z_of(e), e.t_left, 8000.0, RATIO,  # type: ignore[attr-defined]
                                        kc.CONDITIONS.index("region"), options, labels, 1, 1e-12, 1e-15, out)
    assert status == 2
    assert math.isnan(root)
