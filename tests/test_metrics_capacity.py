"""The ``capacity`` metric group of :func:`tdesign.metrics.evaluate`."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from tdesign.cli import app
from tdesign.design import BUILTIN_DESIGNS, Design
from tdesign.metrics import CAPACITY_KEYS, evaluate, metric_names
from tdesign.wrench.maps import capacity_grid, narrow_mask
from tdesign.wrench.sets import ForceDisc, WrenchBox


def test_capacity_group_keys_and_the_zero_set(fig5: Design) -> None:
    assert metric_names(["capacity"]) == CAPACITY_KEYS
    record = evaluate(fig5, grid=120, metrics=["workspace", "capacity"])
    assert tuple(record)[-3:] == CAPACITY_KEYS
    assert record["wrench_feasible_fraction"] == record["joint_fraction"]
    assert 0.0 < record["capacity_narrow_median"] <= record["capacity_narrow_max"] < fig5.weight


def test_capacity_figures_come_from_the_capacity_map_over_the_resolved_narrow_region(fig1a: Design) -> None:
    from tdesign.workspace import MIN_REGION_GRID, resolving_regions

    # grid 150 does not resolve the narrow bands: the figures use the 600 grid's regions
    record = evaluate(fig1a, grid=150, metrics=["capacity"])
    reg = resolving_regions(fig1a)
    assert reg.n == MIN_REGION_GRID
    margin = capacity_grid(fig1a, reg.n).values[reg.narrow]
    assert record["capacity_narrow_median"] == pytest.approx(float(np.median(margin)), rel=1e-12)
    assert record["capacity_narrow_max"] == pytest.approx(float(margin.max()), rel=1e-12)


def test_narrow_mask_of_a_coarse_grid_takes_the_resolved_regions(fig1a: Design) -> None:
    from tdesign.workspace import classify_grid, grid_regions

    fine = classify_grid(fig1a, 600)
    np.testing.assert_array_equal(narrow_mask(fig1a, fine), grid_regions(fig1a, fine).narrow)
    coarse = classify_grid(fig1a, 300)
    mask = narrow_mask(fig1a, coarse)
    assert not np.any(mask & ~coarse.feasible)
    assert mask.mean() == pytest.approx(grid_regions(fig1a, fine).narrow.mean(), rel=0.15)


def test_a_larger_wrench_set_never_enlarges_the_fraction(fig1a: Design) -> None:
    fractions = [evaluate(fig1a, grid=100, metrics=["capacity"], wrench=s)["wrench_feasible_fraction"]
                 for s in (None, ForceDisc(0.05), ForceDisc(0.2), WrenchBox(fx=(-0.2, 0.2), fy=(-0.2, 0.2)))]
    assert fractions == sorted(fractions, reverse=True)
    assert fractions[-1] < fractions[0]


def test_evaluate_cli_takes_the_wrench_set(tmp_path: Path) -> None:
    out = tmp_path / "e.json"
    res = CliRunner().invoke(app, ["evaluate", "fig1a", "--grid", "100", "--metrics", "capacity",
                                   "--force-disc", "0.2", "--json", str(out)])
    assert res.exit_code == 0, res.output
    data = json.loads(out.read_text())
    assert data["wrench_set"] == "|f|<=0.2"
    expected = evaluate(BUILTIN_DESIGNS["fig1a"], grid=100, metrics=["capacity"], wrench=ForceDisc(0.2))
    for key in CAPACITY_KEYS:
        assert data[key] == expected[key]


def test_sweep_spec_takes_a_wrench_set_and_refuses_bad_ones() -> None:
    from tdesign.errors import InputError
    from tdesign.sweep import plan, spec_from_mapping

    base = {"base": "fig5", "metrics": ["capacity"], "params": {"l0": [0.01]}}
    spec = spec_from_mapping({**base, "force_disc": 0.1})
    assert spec.wrench == ForceDisc(0.1)
    assert spec_from_mapping({**base, "wrench": "fy=-1:1"}).wrench == WrenchBox(fy=(-1.0, 1.0))
    plain = plan(spec_from_mapping(base), BUILTIN_DESIGNS["fig5"])
    loaded = plan(spec, BUILTIN_DESIGNS["fig5"])
    assert "wrench" not in plain.canonical()
    assert plain.digest() != loaded.digest()
    for bad, field in (({"wrench": "fy=1:0"}, "fy"), ({"force_disc": -1.0}, "force-disc"),
                       ({"wrench": 3}, "wrench"), ({"wrench": "fx=0:1", "force_disc": 1.0}, "wrench")):
        with pytest.raises(InputError) as info:
            spec_from_mapping({**base, **bad})
        assert info.value.field == field


def test_optimiser_uses_the_capacity_group_only_when_asked(fig5: Design) -> None:
    from tdesign.optimise import Constraint, Problem, Space, score, spec_from_mapping

    params = {"params": {"l0": {"min": 0.008, "max": 0.012}}}
    assert not spec_from_mapping(params).uses_capacity
    spec = spec_from_mapping({**params, "objective": "capacity_narrow_median", "force_disc": 0.05,
                              "min_capacity_narrow_median": 0.5})
    assert spec.uses_capacity
    problem = Problem(Space(fig5, spec.params), objective=spec.objective, constraints=spec.constraints,
                      grid=80, wrench=spec.wrench, capacity=True)
    result = problem.evaluate_design(fig5)
    expected = evaluate(fig5, grid=80, metrics=["capacity"], wrench=ForceDisc(0.05))
    for key in CAPACITY_KEYS:
        assert result.metrics[key] == expected[key]
    # the narrow median (about 0.07 N) falls short of 0.5 N: infeasible, by the shortfall
    assert not result.feasible
    relaxed = score({**result.metrics, "narrow_joint_area_rad2": 1.0, "modulation_status": "ok"},
                    spec.objective)
    assert relaxed == (-expected["capacity_narrow_median"], True, 0.0)
    short = (0.5 - expected["capacity_narrow_median"]) / 0.5
    floor = Constraint("capacity_narrow_median", "min", 0.5)
    ok_record = {**result.metrics, "narrow_joint_area_rad2": 1.0, "modulation_status": "ok"}
    assert score(ok_record, spec.objective, (floor,))[2] == pytest.approx(short, rel=1e-12)
