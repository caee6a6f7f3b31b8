"""The optimiser: spec validation, scoring, a small seeded search and its reproducibility."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

import pytest

from tdesign.design import BUILTIN_DESIGNS, DESIGN_FIELDS, design_from_mapping
from tdesign.errors import InputError
from tdesign.metrics import evaluate, metric_names
from tdesign.optimise import (
    EXTRA_KEYS,
    INFEASIBLE_OFFSET,
    OptimiseResult,
    Problem,
    design_toml,
    optimise,
    parse_spec,
    score,
    spec_from_mapping,
)

ROOT = Path(__file__).resolve().parents[1]

#: A small budget: 9 designs per generation, 2 generations, a short polish.
SMALL: dict[str, Any] = {
    "base": "fig5",
    "grid": 600,
    "congruent": True,
    "min_narrow_theta_span": 1.5,
    "seed": 3,
    "params": {
        "b0": {"min": 0.04, "max": 0.12},
        "h0": {"min": 0.03, "max": 0.09},
        "l0": {"min": 0.005, "max": 0.03},
    },
    "search": {"popsize": 3, "maxiter": 2, "polish_maxfev": 8},
}


@pytest.fixture(scope="module")
def small_serial() -> OptimiseResult:
    """The small search, evaluated in this process."""
    return optimise(spec_from_mapping(SMALL), BUILTIN_DESIGNS["fig5"], workers=1)


@pytest.fixture(scope="module")
def small_parallel() -> OptimiseResult:
    """The same search on two worker processes."""
    return optimise(spec_from_mapping(SMALL), BUILTIN_DESIGNS["fig5"], workers=2)


# ---- spec ---------------------------------------------------------------------------


def test_default_spec_parses_with_a_congruent_fig5_base() -> None:
    spec = parse_spec((ROOT / "examples" / "optimise.toml").read_text(encoding="utf-8"))
    assert spec.base == "fig5"
    assert spec.congruent
    assert spec.param_names() == ("b0", "h0", "l0")
    assert spec.objective == "modulation_range"
    assert spec.min_narrow_theta_span == pytest.approx(1.5, abs=0)


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"colour": 1}, "colour"),
        ({"objective": "stiffness"}, "objective"),
        ({"params": {"mass": {"min": 0.01, "max": 0.1}}}, "params.mass"),
        ({"params": {"b0": {"min": 0.1, "max": 0.05}}}, "params.b0"),
        ({"params": {"b0": {"min": 0.05}}}, "params.b0"),
        ({"params": {"b0": {"min": 0.05, "max": 0.1, "num": 3}}}, "params.b0.num"),
        ({"params": {"b0": {"min": -0.05, "max": 0.1}}}, "params.b0.min"),
        ({"params": {"b1": {"min": 0.05, "max": 0.1}}}, "params.b1"),
        ({"params": {}}, "params"),
        ({"grid": 1}, "grid"),
        ({"grid": 300}, "grid"),
        ({"cable_min": -1.0}, "cable_min"),
        ({"f_min": 0.0}, "f_min"),
        ({"search": {"popsize": 1}}, "search.popsize"),
        ({"search": {"speed": 1}}, "search.speed"),
        ({"min_narrow_theta_span": 7.0}, "min_narrow_theta_span"),
        ({"pareto": {"objective": "modulation_range", "levels": [1.0]}}, "pareto.objective"),
        ({"pareto": {"objective": "narrow_theta_span", "levels": []}}, "pareto.levels"),
    ],
)
def test_bad_spec_is_refused_by_name(change: dict[str, Any], field: str) -> None:
    with pytest.raises(InputError) as info:
        spec_from_mapping({**SMALL, **change})
    assert info.value.field == field


def test_bad_toml_is_refused_by_source() -> None:
    with pytest.raises(InputError) as info:
        parse_spec("grid = = 3", source="x.toml")
    assert info.value.field == "x.toml"


# ---- scoring ------------------------------------------------------------------------


def _record(**changes: Any) -> dict[str, Any]:
    rec: dict[str, Any] = {
        "narrow_theta_span": 2.0, "narrow_joint_area_rad2": 0.2, "modulation_status": "ok",
        "modulation_range": 12.0, "joint_fraction": 0.1, "cable_length_min": 0.05,
    }
    rec.update(changes)
    return rec


def test_feasible_score_is_the_negated_objective() -> None:
    assert score(_record(), "modulation_range", 1.5) == (-12.0, True, 0.0)


def test_infeasible_score_grows_continuously_with_the_span_shortfall() -> None:
    a = score(_record(narrow_theta_span=1.4), "modulation_range", 1.5)
    b = score(_record(narrow_theta_span=1.0), "modulation_range", 1.5)
    assert not a[1]
    assert not b[1]
    assert INFEASIBLE_OFFSET < a[0] < b[0]
    assert a[2] == pytest.approx(2 * 0.1 / 1.5, rel=1e-12)


def test_failed_modulation_scores_better_with_a_larger_narrow_region() -> None:
    small = score(_record(modulation_status="no_admissible_narrow_level",
                          narrow_joint_area_rad2=0.01), "modulation_range", 1.5)
    large = score(_record(modulation_status="no_admissible_narrow_level",
                          narrow_joint_area_rad2=0.5),
                  "modulation_range", 1.5)
    assert INFEASIBLE_OFFSET < large[0] < small[0]


def test_problem_record_matches_metrics_evaluate(fig5: Any) -> None:
    spec = spec_from_mapping(SMALL)
    problem = Problem(base=fig5, bounds=spec.params, congruent=True, min_span=1.5, grid=600)
    result = problem.evaluate(problem.point(fig5))
    expected = evaluate(fig5, grid=600)
    assert set(result.metrics) == set(metric_names(("workspace", "modulation"))) | set(EXTRA_KEYS)
    for key, value in expected.items():
        assert result.metrics[key] == value, key
    assert result.feasible
    assert result.objective == -expected["modulation_range"]


def test_short_span_skips_the_modulation(fig5: Any) -> None:
    spec = spec_from_mapping(SMALL)
    problem = Problem(base=fig5, bounds=spec.params, congruent=True, min_span=6.0, grid=600)
    result = problem.evaluate(problem.point(fig5))
    assert result.metrics["modulation_status"] == "skipped"
    assert not result.feasible


# ---- search -------------------------------------------------------------------------


def test_small_search_beats_fig5_and_is_feasible(small_serial: OptimiseResult) -> None:
    r = small_serial
    assert r.base_feasible
    assert r.best_feasible
    assert r.best_metrics["modulation_status"] == "ok"
    assert r.best_metrics["narrow_theta_span"] >= 1.5
    assert r.value > 1.2 * r.base_value
    assert r.base_value == pytest.approx(evaluate(BUILTIN_DESIGNS["fig5"], grid=600)[
        "modulation_range"], rel=0, abs=0)


def test_best_design_is_congruent_and_within_bounds(small_serial: OptimiseResult) -> None:
    d = small_serial.best_design
    assert d.b1 == d.b0
    assert d.h1 == d.h0
    for b in small_serial.spec.params:
        assert b.low <= getattr(d, b.name) <= b.high
    for field in ("mass", "t_min", "t_max", "k_central", "k_lateral", "g"):
        assert getattr(d, field) == getattr(BUILTIN_DESIGNS["fig5"], field)


def test_same_seed_gives_the_same_design_on_one_or_two_workers(
    small_serial: OptimiseResult, small_parallel: OptimiseResult
) -> None:
    assert small_parallel.best_design == small_serial.best_design
    assert [r["objective"] for r in small_parallel.history] == [
        r["objective"] for r in small_serial.history
    ]


def test_history_records_every_evaluation_in_order(small_serial: OptimiseResult) -> None:
    h = small_serial.history
    # initial population 9 and up to 2 generations of 9, then the polish
    assert [r["evaluation"] for r in h] == list(range(len(h)))
    stages = [r["stage"] for r in h]
    assert stages[:9] == ["de"] * 9
    assert "polish" in stages
    assert stages.index("polish") == stages.count("de")
    best = min(h, key=lambda r: r["objective"])
    assert best["objective"] == pytest.approx(-small_serial.value, rel=0, abs=0)
    for key in ("b0", "b1", "h0", "h1", "l0", "objective", "feasible", "violation",
                *metric_names(("workspace", "modulation"))):
        assert key in h[0]


def test_best_design_file_round_trips_to_the_same_metrics(
    small_serial: OptimiseResult, tmp_path: Path
) -> None:
    path = tmp_path / "best.toml"
    path.write_text(design_toml(small_serial.best_design, ["a comment"]), encoding="utf-8")
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    assert tuple(data) == DESIGN_FIELDS
    design = design_from_mapping(data)
    assert design == small_serial.best_design
    again = evaluate(design, grid=600)
    for key, value in again.items():
        assert small_serial.best_metrics[key] == value, key


def test_active_set_names_bounds_near_their_limits(small_serial: OptimiseResult) -> None:
    r = small_serial
    for name, side in r.active["bounds"].items():
        b = next(p for p in r.spec.params if p.name == name)
        v = getattr(r.best_design, name)
        limit = b.low if side == "min" else b.high
        assert abs(v - limit) <= 0.01 * b.width
    assert r.active["f_max_limit"]
    assert r.active["margins"]["min_narrow_theta_span"] >= 0.0


def test_result_to_dict_is_finite(small_serial: OptimiseResult) -> None:
    d = small_serial.to_dict()
    for key in ("best_design", "best_metrics", "base_metrics", "active", "seconds"):
        assert key in d
    assert "history" not in d
    assert len(small_serial.to_dict(history=True)["history"]) == len(small_serial.history)

    def finite(obj: Any) -> bool:
        if isinstance(obj, float):
            return math.isfinite(obj)
        if isinstance(obj, dict):
            return all(finite(v) for v in obj.values())
        if isinstance(obj, list):
            return all(finite(v) for v in obj)
        return True

    assert finite(d)


def test_pareto_mode_gives_a_nondominated_front() -> None:
    spec = spec_from_mapping({
        **SMALL,
        "search": {"popsize": 2, "maxiter": 1, "polish": False},
        "pareto": {"objective": "narrow_theta_span", "levels": [1.5, 2.5]},
    })
    r = optimise(spec, BUILTIN_DESIGNS["fig5"], workers=1)
    assert len(r.runs) == 2
    assert {row["run"] for row in r.history} == {0, 1}
    assert r.front
    ms = [row["modulation_range"] for row in r.front]
    spans = [row["narrow_theta_span"] for row in r.front]
    assert spans == sorted(spans)
    assert ms == sorted(ms, reverse=True)
    for row in r.history:
        if row["feasible"] and row["run"] == 1:
            assert row["narrow_theta_span"] >= 2.5
