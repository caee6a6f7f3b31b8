"""The optimiser: spec validation, the envelope's search space, scoring, a small seeded search,
its reproducibility and what its answer says (active set, sensitivities, pinned bounds, front)."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

import pytest

from tdesign.design import BUILTIN_DESIGNS, DESIGN_FIELDS, design_from_mapping
from tdesign.digits import PRINTED_RTOL
from tdesign.errors import InputError
from tdesign.metrics import evaluate, metric_names
from tdesign.optimise import (
    EXTRA_KEYS,
    INFEASIBLE_OFFSET,
    SENSITIVITY_STEP,
    Constraint,
    OptimiseResult,
    Problem,
    Space,
    design_toml,
    front,
    optimise,
    parse_spec,
    score,
    spec_from_mapping,
)

ROOT = Path(__file__).resolve().parents[1]

#: fig5's envelope with all five lengths free (h1 computed).
ENVELOPE: dict[str, Any] = {
    "base": "fig5",
    "grid": 600,
    "seed": 3,
    "envelope": {"height": 0.13, "width_max": 0.08},
    "params": {
        "b0": {"min": 0.04, "max": 0.08},
        "b1": {"min": 0.04, "max": 0.08},
        "h0": {"min": 0.03, "max": 0.09},
        "l0": {"min": 0.005, "max": 0.04},
        "h1": {"min": 0.03, "max": 0.09},
    },
    "constraints": {"k_perp_max_min": 5272.0, "narrow_theta_span_min": 1.5},
}

#: A tiny budget with a two-level Pareto sweep: 8 designs per generation, 1 generation,
#: a 4-step polish, per level.
SMALL: dict[str, Any] = {
    **ENVELOPE,
    "search": {"popsize": 2, "maxiter": 1, "polish_maxfev": 3},
    "seed": 4,  # a trade-off within the tiny budget (the second run does not dominate the first)
    "pareto": {"objective": "k_perp_max", "levels": [5272.0, 7000.0]},
}

#: Congruent at the same height: b0 and l0 searched, h0 = h1 = (0.13 - l0) / 2.
CONGRUENT: dict[str, Any] = {
    "base": "fig5",
    "grid": 600,
    "seed": 2,
    "congruent": True,
    "envelope": {"height": 0.13},
    "params": {"b0": {"min": 0.06, "max": 0.08}, "l0": {"min": 0.008, "max": 0.03}},
    "search": {"popsize": 2, "maxiter": 1, "polish": False},
}


@pytest.fixture(scope="module")
def small() -> OptimiseResult:
    """The small Pareto search, evaluated in this process."""
    return optimise(spec_from_mapping(SMALL), BUILTIN_DESIGNS["fig5"], workers=1)


# ---- spec ---------------------------------------------------------------------------


def test_default_spec_fixes_fig5s_envelope_and_searches_all_five_lengths() -> None:
    spec = parse_spec((ROOT / "examples" / "optimise.toml").read_text(encoding="utf-8"))
    assert spec.base == "fig5"
    assert not spec.congruent
    assert spec.envelope.height == pytest.approx(0.13, abs=0)
    assert spec.envelope.width_max == pytest.approx(0.08, abs=0)
    assert spec.param_names() == ("b0", "b1", "h0", "l0")
    assert [b.name for b in spec.derived] == ["h1"]
    assert spec.objective == "modulation_range"
    assert spec.pareto is not None
    assert spec.pareto.objective == "k_perp_max"
    assert {c.key for c in spec.constraints} >= {"k_perp_max_min", "narrow_theta_span_min"}
    assert dict(spec.payload) == {"mass": 0.05, "t_min": 0.0, "t_max": 200.0}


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
        ({"params": {}}, "params"),
        ({"grid": 1}, "grid"),
        ({"grid": 300}, "grid"),
        ({"cable_min": -1.0}, "cable_min"),
        ({"f_min": 0.0}, "f_min"),
        ({"mass": 0.0}, "mass"),
        ({"search": {"popsize": 1}}, "search.popsize"),
        ({"search": {"speed": 1}}, "search.speed"),
        ({"search": {"polish_step": 0.0}}, "search.polish_step"),
        ({"search": {"polish_step": 0.6}}, "search.polish_step"),
        ({"constraints": {"stiffness_min": 1.0}}, "constraints.stiffness_min"),
        ({"constraints": {"k_perp_max": 1.0}}, "constraints.k_perp_max"),
        ({"constraints": {"f_lo_limit_min": 1.0}}, "constraints.f_lo_limit_min"),
        ({"constraints": {"f_lo_min": 5.0, "f_lo_max": 2.0}}, "constraints.f_lo_min"),
        ({"envelope": {"depth": 0.1}}, "envelope.depth"),
        ({"envelope": {"height": -0.1}}, "envelope.height"),
        ({"envelope": {"height": 0.13, "width_max": 0.03}}, "envelope.width_max"),
        ({"pareto": {"objective": "modulation_range", "levels": [1.0]}}, "pareto.objective"),
        ({"pareto": {"objective": "k_perp_max", "levels": []}}, "pareto.levels"),
    ],
)
def test_bad_spec_is_refused_by_name(change: dict[str, Any], field: str) -> None:
    with pytest.raises(InputError) as info:
        spec_from_mapping({**ENVELOPE, **change})
    assert info.value.field == field


def test_congruent_spec_refuses_a_tied_parameter() -> None:
    with pytest.raises(InputError) as info:
        spec_from_mapping({**CONGRUENT, "params": {"b1": {"min": 0.05, "max": 0.1}}})
    assert info.value.field == "params.b1"


def test_an_envelope_no_design_fits_is_refused_by_name(fig5: Any) -> None:
    spec = spec_from_mapping({**ENVELOPE, "envelope": {"height": 0.05}})
    with pytest.raises(InputError) as info:
        optimise(spec, fig5)
    assert info.value.field == "envelope.height"


def test_bad_toml_is_refused_by_source() -> None:
    with pytest.raises(InputError) as info:
        parse_spec("grid = = 3", source="x.toml")
    assert info.value.field == "x.toml"


# ---- the search space at a fixed envelope ---------------------------------------------


def test_height_holds_by_construction(fig5: Any) -> None:
    space = Space.from_spec(spec_from_mapping(ENVELOPE), fig5)
    for x in [(0.05, 0.07, 0.04, 0.03), (0.08, 0.04, 0.09, 0.005), (0.06, 0.06, 0.06, 0.01)]:
        g = space.geometry(x)
        assert g["h0"] + g["l0"] + g["h1"] == pytest.approx(0.13, rel=1e-15)
        assert (g["b0"], g["b1"], g["h0"], g["l0"]) == x


def test_congruent_height_splits_the_rest_equally(fig5: Any) -> None:
    space = Space.from_spec(spec_from_mapping(CONGRUENT), fig5)
    g = space.geometry((0.07, 0.02))
    assert g["b1"] == g["b0"] == 0.07
    assert g["h0"] == g["h1"] == pytest.approx(0.055, rel=1e-15)


def test_width_max_caps_the_base_bounds() -> None:
    spec = spec_from_mapping({**ENVELOPE, "params": {"b0": {"min": 0.04, "max": 0.12}}})
    (b0,) = spec.params
    assert b0.high == 0.08
    assert b0.high_key == "envelope.width_max"


def test_point_outside_the_derived_bounds_is_not_evaluated(fig5: Any) -> None:
    problem = Problem.from_spec(spec_from_mapping(ENVELOPE), fig5)
    r = problem.evaluate((0.06, 0.06, 0.09, 0.03))  # h1 = 0.01 < 0.03
    assert r.metrics["modulation_status"] == "outside_envelope"
    assert not r.feasible
    assert r.objective > INFEASIBLE_OFFSET + 5.0


# ---- scoring ------------------------------------------------------------------------


def _record(**changes: Any) -> dict[str, Any]:
    rec: dict[str, Any] = {
        "narrow_theta_span": 2.0, "narrow_joint_area_rad2": 0.2, "modulation_status": "ok",
        "modulation_range": 12.0, "k_perp_max": 6000.0, "k_perp_lo": 500.0,
        "joint_fraction": 0.1, "cable_length_min": 0.05,
    }
    rec.update(changes)
    return rec


SPAN = Constraint("narrow_theta_span", "min", 1.5)
STIFF = Constraint("k_perp_max", "min", 5000.0)


def test_feasible_score_is_the_negated_objective() -> None:
    assert score(_record(), "modulation_range", (SPAN, STIFF)) == (-12.0, True, 0.0)
    assert score(_record(), "k_perp_max", (SPAN,)) == (-6000.0, True, 0.0)


def test_infeasible_score_grows_continuously_with_the_shortfall() -> None:
    a = score(_record(k_perp_max=4900.0), "modulation_range", (STIFF,))
    b = score(_record(k_perp_max=4000.0), "modulation_range", (STIFF,))
    assert not a[1]
    assert INFEASIBLE_OFFSET < a[0] < b[0]
    assert a[2] == pytest.approx(100.0 / 5000.0, rel=1e-12)


def test_max_constraint_is_violated_above_its_level() -> None:
    soft = Constraint("k_perp_lo", "max", 400.0)
    ok, bad = score(_record(k_perp_lo=300.0), "modulation_range", (soft,)), score(
        _record(), "modulation_range", (soft,))
    assert ok[1]
    assert not bad[1]
    assert bad[2] == pytest.approx(0.25, rel=1e-12)


def test_failed_modulation_scores_better_with_a_larger_narrow_region() -> None:
    small = score(_record(modulation_status="no_admissible_narrow_level",
                          narrow_joint_area_rad2=0.01), "modulation_range", (STIFF,))
    large = score(_record(modulation_status="no_admissible_narrow_level",
                          narrow_joint_area_rad2=0.5), "modulation_range", (STIFF,))
    assert INFEASIBLE_OFFSET < large[0] < small[0]


def test_problem_record_matches_metrics_evaluate(fig5: Any) -> None:
    problem = Problem.from_spec(spec_from_mapping(ENVELOPE), fig5)
    result = problem.evaluate_design(fig5)
    expected = evaluate(fig5, grid=600)
    assert set(result.metrics) == set(metric_names(("workspace", "modulation"))) | set(EXTRA_KEYS)
    for key, value in expected.items():
        assert result.metrics[key] == value, key
    assert result.feasible
    assert result.objective == -expected["modulation_range"]


# ---- search -------------------------------------------------------------------------


def test_small_search_beats_fig5_and_meets_its_constraints(small: OptimiseResult) -> None:
    r = small
    assert r.base_feasible
    assert r.best_feasible
    m = r.best_metrics
    assert m["modulation_status"] == "ok"
    assert m["narrow_theta_span"] >= 1.5
    assert m["k_perp_max"] >= r.base_metrics["k_perp_max"]
    assert r.value > r.base_value
    d = r.best_design
    assert d.h0 + d.l0 + d.h1 == pytest.approx(0.13, rel=1e-14)
    assert max(d.b0, d.b1) <= 0.08
    assert 0.03 <= d.h1 <= 0.09
    for field in ("mass", "t_min", "t_max", "k_central", "k_lateral", "g"):
        assert getattr(d, field) == getattr(BUILTIN_DESIGNS["fig5"], field)


def test_history_records_every_evaluation_in_order(small: OptimiseResult) -> None:
    h = small.history
    assert [r["evaluation"] for r in h] == list(range(len(h)))
    assert {r["run"] for r in h} == {0, 1}
    stages = [r["stage"] for r in h if r["run"] == 0]
    assert stages[:8] == ["de"] * 8
    assert "polish" in stages
    for row in h:
        if row["feasible"] and row["run"] == 1:
            assert row["k_perp_max"] >= 7000.0


def test_history_objective_is_the_maximised_value_and_score_the_searched_number(
    small: OptimiseResult,
) -> None:
    for row in small.history:
        assert row["objective"] == row[row["maximise"]]  # M itself, not negated
        if row["feasible"]:
            assert row["score"] == -row["objective"]
        else:
            assert row["score"] >= INFEASIBLE_OFFSET


def test_the_answer_says_whether_it_is_a_maximum(small: OptimiseResult) -> None:
    fo = small.first_order
    assert fo is not None
    d = small.to_dict()
    assert d["converged"] is fo.converged
    assert d["first_order"]["residual"] == fo.residual
    assert fo.converged == (fo.residual <= 0.05)
    assert set(fo.params) == set(small.spec.param_names())
    if not fo.converged:
        assert any(v != 0.0 for v in fo.direction.values())


def test_polish_starts_from_a_simplex_of_the_stated_step() -> None:
    # Nelder-Mead evaluates its start, then one vertex per parameter moved by
    # polish_step x (that parameter's range)
    spec = spec_from_mapping({**CONGRUENT, "search": {"popsize": 2, "maxiter": 1, "polish_maxfev": 3,
                                                      "polish_step": 0.01}})
    r = optimise(spec, BUILTIN_DESIGNS["fig5"], workers=1, sensitivity=False)
    polish = [row for row in r.history if row["stage"] == "polish"][:3]
    assert len(polish) == 3
    start = polish[0]
    for vertex, name in zip(polish[1:], ("b0", "l0"), strict=True):
        span = CONGRUENT["params"][name]["max"] - CONGRUENT["params"][name]["min"]
        assert abs(vertex[name] - start[name]) == pytest.approx(0.01 * span, rel=1e-9)
        other = "l0" if name == "b0" else "b0"
        assert vertex[other] == start[other]


def test_front_is_non_dominated_among_feasible_evaluations(small: OptimiseResult) -> None:
    r = small
    assert len(r.front) >= 2
    ms = [row["modulation_range"] for row in r.front]
    ks = [row["k_perp_max"] for row in r.front]
    assert ks == sorted(ks)
    assert ms == sorted(ms, reverse=True)
    feasible = [row for row in r.history if row["feasible"] and row["k_perp_max"] >= 5272.0]
    for f in r.front:
        dominated = [o for o in feasible if o["modulation_range"] > f["modulation_range"]
                     and o["k_perp_max"] > f["k_perp_max"]]
        assert not dominated


def test_front_keeps_only_non_dominated_rows() -> None:
    rows = [{"evaluation": i, "feasible": True, "a": a, "b": b}
            for i, (a, b) in enumerate([(1, 5), (2, 4), (1.5, 3), (3, 1), (0, 0)])]
    rows.append({"evaluation": 9, "feasible": False, "a": 10, "b": 10})
    assert [r["evaluation"] for r in front(rows, "a", "b")] == [3, 1, 0]


def test_front_keeps_one_of_a_design_evaluated_twice() -> None:
    # a run's seed is an earlier run's point up to the rounding of DE's unit scaling
    rows = [{"evaluation": 0, "feasible": True, "a": 3.0, "b": 1.0},
            {"evaluation": 1, "feasible": True, "a": 3.0 * (1 + 1e-13), "b": 1.0 * (1 - 1e-13)},
            {"evaluation": 2, "feasible": True, "a": 2.0, "b": 2.0}]
    assert [r["evaluation"] for r in front(rows, "a", "b")] == [0, 2]


#: fig5's envelope at a tiny budget with eight spread levels: 8 designs per generation, two
#: generations and a 3-step polish per run, ten runs (about 190 evaluations).
SPREAD: dict[str, Any] = {
    **ENVELOPE,
    "search": {"popsize": 2, "maxiter": 1, "polish_maxfev": 3},
    "pareto": {"objective": "k_perp_max", "levels": 8},
}


@pytest.fixture(scope="module")
def spread() -> OptimiseResult:
    return optimise(spec_from_mapping(SPREAD), BUILTIN_DESIGNS["fig5"], workers=1, sensitivity=False)


def test_spread_levels_give_eight_non_dominated_designs_that_meet_the_spec(spread: OptimiseResult) -> None:
    r = spread
    assert len(r.front) >= 8
    problem = Problem.from_spec(r.spec, BUILTIN_DESIGNS["fig5"])
    feasible = [h for h in r.history if problem.score(h)[1] and h["modulation_status"] == "ok"]
    pts = [(f["modulation_range"], f["k_perp_max"]) for f in r.front]
    assert len(set(pts)) == len(pts)
    for a, b in pts:
        assert not [o for o in feasible if o["modulation_range"] >= a and o["k_perp_max"] >= b
                    and (o["modulation_range"], o["k_perp_max"]) != (a, b)
                    and (o["modulation_range"] > a * (1 + 1e-9) or o["k_perp_max"] > b * (1 + 1e-9))]
    for f in r.front:  # each front design, re-evaluated from its lengths, meets every constraint
        design = BUILTIN_DESIGNS["fig5"].replace(**{n: f[n] for n in ("b0", "b1", "h0", "l0", "h1")})
        again = problem.evaluate_design(design)
        assert again.feasible, f["evaluation"]
        for key in ("modulation_range", "k_perp_max", "narrow_theta_span"):
            assert again.metrics[key] == pytest.approx(f[key], rel=1e-9), key
        assert again.metrics["narrow_theta_span"] >= 1.5
        assert again.metrics["k_perp_max"] >= 5272.0


def test_spread_runs_are_the_two_anchors_then_levels_inside_the_front(spread: OptimiseResult) -> None:
    runs = spread.runs
    assert spread.spec.pareto is not None
    assert len(runs) <= spread.spec.pareto.runs
    assert [r["maximise"] for r in runs[:2]] == ["modulation_range", "k_perp_max"]
    assert {r["maximise"] for r in runs[2:]} == {"modulation_range"}
    levels = [r["epsilon"] for r in runs[2:]]
    assert len(set(levels)) == len(levels)  # a gap searched in vain is not searched again
    ks = [f["k_perp_max"] for f in spread.front]
    for level in levels:
        assert runs[0]["k_perp_max"] < level < max(ks)
    for row in spread.history:  # a run's feasible points meet its level
        if row["run"] >= 2 and row["feasible"]:
            assert row["k_perp_max"] >= row["epsilon"]


def test_active_set_gives_every_bound_and_constraint_a_margin(small: OptimiseResult) -> None:
    act = small.active
    keys = {d["key"] for d in act["details"]}
    assert {"envelope.height", "envelope.width_max", "constraints.k_perp_max_min",
            "constraints.narrow_theta_span_min"} <= keys
    for d in act["details"]:
        assert math.isfinite(d["margin"])
        if d["kind"] in ("constraint", "envelope") and d["key"] != "envelope.height":
            assert d["margin"] >= 0.0
    stiff = next(d for d in act["details"] if d["key"] == "constraints.k_perp_max_min")
    assert stiff["margin"] == pytest.approx(small.best_metrics["k_perp_max"] - 5272.0, rel=1e-12)
    assert act["f_max_limit"]


def test_pinned_to_bounds_are_the_binding_box_bounds(small: OptimiseResult) -> None:
    for p in small.pinned_to_bounds:
        d = next(x for x in small.active["details"] if x["name"] == p["name"] and x["key"] == p["key"])
        assert abs(d["value"] - d["limit"]) <= 0.01 * 0.1  # within 1 % of a range below 0.1 m
        assert d["binding"]


def test_sensitivities_are_central_differences_of_ln_m(small: OptimiseResult, fig5: Any) -> None:
    r = small
    assert r.sensitivity_step == SENSITIVITY_STEP
    assert set(r.sensitivity) == set(r.spec.param_names())
    name = "l0"
    value = r.sensitivity[name]["modulation_range"]
    assert value is not None
    # M = k_perp_max / k_perp_lo, so its log-derivative is the difference of theirs
    kmax, klo = r.sensitivity[name]["k_perp_max"], r.sensitivity[name]["k_perp_lo"]
    assert kmax is not None
    assert klo is not None
    assert value == pytest.approx(kmax - klo, rel=1e-9, abs=1e-9)


def test_best_design_file_round_trips_to_the_same_metrics(small: OptimiseResult, tmp_path: Path) -> None:
    path = tmp_path / "best.toml"
    path.write_text(design_toml(small.best_design, ["a comment"]), encoding="utf-8")
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    assert tuple(data) == DESIGN_FIELDS
    design = design_from_mapping(data)
    assert design == small.best_design
    again = evaluate(design, grid=600)
    for key, value in again.items():
        assert small.best_metrics[key] == value, key


def test_result_to_dict_is_finite(small: OptimiseResult) -> None:
    d = small.to_dict()
    for key in ("best_design", "best_metrics", "active", "pinned_to_bounds", "sensitivity", "front"):
        assert key in d
    assert "history" not in d

    def finite(obj: Any) -> bool:
        if isinstance(obj, float):
            return math.isfinite(obj)
        if isinstance(obj, dict):
            return all(finite(v) for v in obj.values())
        if isinstance(obj, list):
            return all(finite(v) for v in obj)
        return True

    assert finite(d)


def test_same_seed_gives_the_same_design_on_one_or_two_workers(fig5: Any) -> None:
    spec = spec_from_mapping(CONGRUENT)
    one = optimise(spec, fig5, workers=1, sensitivity=False)
    two = optimise(spec, fig5, workers=2, sensitivity=False)
    assert one.best_design == two.best_design
    assert [r["objective"] for r in one.history] == [r["objective"] for r in two.history]
    d = one.best_design
    assert d.h0 == d.h1
    assert d.b0 == d.b1


def test_a_constraint_no_design_meets_gives_the_least_violating_design(fig5: Any) -> None:
    # no narrow region spans 6.2 rad: every modulation is skipped, so this is cheap
    spec = spec_from_mapping({**CONGRUENT, "constraints": {"narrow_theta_span_min": 6.2}})
    r = optimise(spec, fig5, workers=1)
    assert not r.best_feasible
    assert r.best_violation > 0.0
    assert r.best_objective == pytest.approx(INFEASIBLE_OFFSET + r.best_violation, rel=1e-12)
    violations = [row["violation"] for row in r.history]
    assert r.best_violation == min(violations)
    assert r.sensitivity == {}
    assert {row["modulation_status"] for row in r.history} == {"skipped"}
    margin = r.active["margins"]["constraints.narrow_theta_span_min"]
    assert margin < 0.0


def _pipeline(name: str) -> Any:
    import importlib.util

    spec = importlib.util.spec_from_file_location(f"pipeline_{name}", ROOT / "pipelines" / f"{name}.py")
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_report_words_come_from_the_numbers(small: OptimiseResult, tmp_path: Path) -> None:
    from tdesign.io import write_csv

    pipe, report = _pipeline("optimise"), _pipeline("report")
    meta = {"spec": small.spec.to_dict()}
    write_csv(tmp_path / "best.csv", pipe.best_table(small), meta)
    write_csv(tmp_path / "analysis.csv", pipe.analysis_table({"optimum": small}), meta)
    write_csv(tmp_path / "front.csv", __import__("pandas").DataFrame(small.front), meta)
    frame, best_meta = report._read(tmp_path / "best.csv")
    analysis = report._read(tmp_path / "analysis.csv")[0]
    fr = report._read(tmp_path / "front.csv")[0]
    text = "\n".join(report._optimisation_account(frame, best_meta, analysis, fr))
    assert f"M = {small.value:.4g} against {small.base_value:.4g}" in text
    assert f"front of {len(small.front)}" in text
    assert small.first_order is not None
    assert f"residual of the first-order conditions is {small.first_order.residual:.3g}" in text
    assert ("Yes to first order" in text) == small.first_order.converged
    for name, values in small.sensitivity.items():
        v = values["modulation_range"]
        d = small.sensitivity_detail[name]
        if v is not None:
            assert f"{name} {v:+.2f} ({d['scheme']}, h = {d['step']:g};" in text
        for sw in d["switches"]:
            assert f"{name} switches {sw['limit']} from {sw['from']}" in text
    if small.pinned_to_bounds:
        assert "*Pinned to bounds*" in text
        assert small.pinned_to_bounds[0]["key"] in text
    # every constraint met is listed once, as nearly binding (margin < 5 % of the limit) or not
    binds = text.split("*What binds.*", 1)[1].split("\n", 1)[0]
    near, spare = binds.split("Met within 5 % of the limit: ", 1)[1].split(". Met with room to spare: ")
    for d in small.active["details"]:
        if d["binding"] or d["kind"] not in ("constraint", "modulation", "envelope"):
            continue
        entry = f"{d['key']} by {d['margin']:.3g}"
        assert entry in (near if abs(d["margin"]) < 0.05 * abs(d["limit"]) else spare)


def test_robust_pipeline_starts_from_the_nominal_optimum_and_words_the_gain(tmp_path: Path) -> None:
    import pandas as pd
    import tomli_w

    pipe, report = _pipeline("robust_optimise"), _pipeline("report")
    nominal = optimise(spec_from_mapping(CONGRUENT), BUILTIN_DESIGNS["fig5"], workers=1, sensitivity=False)
    start = tmp_path / "optimum.toml"
    start.write_text(design_toml(nominal.best_design), encoding="utf-8")
    robust = {**CONGRUENT, "robust": {"quantile": 0.1, "samples": 4, "seed": 0},
              "tolerance": {"l0": 1e-4, "mass": 5e-3}}
    spec_file = tmp_path / "robust.toml"
    spec_file.write_text(tomli_w.dumps(robust), encoding="utf-8")
    tables = tmp_path / "tables"
    tables.mkdir()
    out = tmp_path / "robust_optimum.toml"
    assert pipe.main(["--spec", str(spec_file), "--start", str(start), "--workers", "1",
                      "--design", str(out), "--table", str(tables / "optimise_robust.csv")]) == 0
    table, _ = report._read(tables / "optimise_robust.csv")
    row = table.set_index("metric")
    p10_start, p10_best = (float(row.loc["robust_value", c]) for c in ("nominal_optimum", "robust_optimum"))
    # the start is in the first generation, so the robust optimum never loses on these samples
    assert p10_best >= p10_start > 0.0
    # the table prints the stable digits (tdesign.digits); the design files hold every digit
    assert float(row.loc["l0", "nominal_optimum"]) == pytest.approx(nominal.best_design.l0, rel=PRINTED_RTOL)
    best = tomllib.loads(out.read_text(encoding="utf-8"))
    assert best["name"] == "robust-optimum"
    assert float(row.loc["l0", "robust_optimum"]) == pytest.approx(best["l0"], rel=PRINTED_RTOL)
    text = "\n".join(report._robust_optimum_account(tmp_path, pd.DataFrame({"design": []})))
    assert f"from {p10_start:.4g} (nominal optimum) to {p10_best:.4g}" in text
    assert f"{100 * (p10_best / p10_start - 1):+.1f} %" in text


def test_robustness_pipeline_reuses_a_finished_study_of_the_same_plan_only(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from tdesign.robustness import RobustnessSpec
    from tdesign.tolerance import Tolerance

    pipe = _pipeline("robustness")
    fig5 = BUILTIN_DESIGNS["fig5"]
    spec = RobustnessSpec(tolerances=(Tolerance("l0", 1e-4),), samples=2, grid=60, metrics=("workspace",))
    out = tmp_path / "samples.csv"
    first, _ = pipe.study(fig5, spec, out, 1)
    runs: list[Any] = []
    real = pipe.run_sweep
    monkeypatch.setattr(pipe, "run_sweep", lambda *a, **k: runs.append(a) or real(*a, **k))
    again, _ = pipe.study(fig5, spec, out, 1)
    assert runs == []  # its sidecar names this plan: the table is read, not recomputed
    assert again.equals(first)
    pipe.study(fig5, RobustnessSpec(tolerances=spec.tolerances, samples=3, grid=60, metrics=("workspace",)),
               out, 1)
    assert len(runs) == 1  # another plan is run again


def test_robustness_pipeline_recomputes_a_finished_study_whose_table_lacks_a_record_column(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from tdesign.robustness import RobustnessSpec
    from tdesign.tolerance import Tolerance

    pipe = _pipeline("robustness")
    fig5 = BUILTIN_DESIGNS["fig5"]
    spec = RobustnessSpec(tolerances=(Tolerance("l0", 1e-4),), samples=2, grid=60, metrics=("workspace",))
    out = tmp_path / "samples.csv"
    first, _ = pipe.study(fig5, spec, out, 1)
    meta = out.with_name(out.name + ".meta.json").read_text(encoding="utf-8")
    out.write_text(first.drop(columns=["region_grid"]).to_csv(index=False), encoding="utf-8")
    out.with_name(out.name + ".meta.json").write_text(meta, encoding="utf-8")  # same plan, older columns
    runs: list[Any] = []
    real = pipe.run_sweep
    monkeypatch.setattr(pipe, "run_sweep", lambda *a, **k: runs.append(a) or real(*a, **k))
    again, _ = pipe.study(fig5, spec, out, 1)
    assert len(runs) == 1
    assert "region_grid" in again.columns


def test_the_service_account_words_the_range_and_what_holds_it(small: OptimiseResult, tmp_path: Path) -> None:
    from dataclasses import replace

    from tdesign.io import write_csv
    from tdesign.modulation import modulation

    pipe, report = _pipeline("optimise_service"), _pipeline("report")
    result = replace(small, spec=replace(small.spec, k_floor=500.0, load=0.05))
    base = modulation(result.base_design, k_floor=500.0, load=0.05)
    best = modulation(result.best_design, k_floor=500.0, load=0.05)
    assert base.ok
    assert best.ok
    meta = {"spec": result.spec.to_dict()}
    (tmp_path / "tables").mkdir()
    write_csv(tmp_path / "tables" / "optimise_service.csv", pipe.service_table(result, base, best), meta)
    branch = pipe.branch_table({"fig5": base, "optimum": best})
    assert set(branch["design"]) == {"fig5", "optimum"}
    assert (branch["k_perp"] >= 500.0 * (1 - 1e-9)).all()
    assert (branch["capacity"] >= 0.05 * (1 - 1e-9)).all()
    text = "\n".join(report._service_section(tmp_path))
    assert "k_floor = 500 N/m" in text
    assert f"k_perp from {best.k_perp_lo:.4g} N/m at F_lo = {best.f_lo:.4g} N" in text
    assert f"to {best.k_perp_max:.4g} N/m at F_max = {best.f_max:.4g} N" in text
    assert f"M = {base.modulation_range:.4g}" in text
    assert f"{1e3 * best.cable_length_min:.4g} mm" in text
    assert ("The first-order check holds" in text) == bool(small.converged)
