"""What the optimiser's answer says beyond the optimum: the sensitivities (a step that stays
on one side of every limit of the modulation, kinks named) and the spread Pareto front."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest

from tdesign.design import BUILTIN_DESIGNS
from tdesign.errors import InputError
from tdesign.optimise import (
    SENSITIVITY_STEPS,
    Problem,
    difference_scheme,
    parse_spec,
    sensitivity_analysis,
    spec_from_mapping,
    widest_gap,
)
from tdesign.optimise.analysis import measure_point

ROOT = Path(__file__).resolve().parents[1]
METRICS = ("modulation_range", "k_perp_max")


def _record(p: float, a: float = 2.0, limit: str = "t_central", c: float = 0.0) -> dict[str, Any]:
    """A record whose metrics follow ``m = p**a exp(c (ln p)**2)`` with ``F_max`` set by ``limit``."""
    lp = math.log(p)
    return {"modulation_status": "ok", "f_max_limit": limit, "f_lo_limit": "drift",
            "modulation_range": math.exp(a * lp + c * lp * lp), "k_perp_max": math.exp(0.5 * lp)}


def _ladder(record: Any, p: float = 1.0) -> list[tuple[float, dict[str, Any], dict[str, Any]]]:
    return [(h, record(p * (1 + h)), record(p * (1 - h))) for h in SENSITIVITY_STEPS]


# ---- the difference scheme (pure) ----------------------------------------------------


def test_smooth_point_gives_central_and_agreeing_one_sided_estimates() -> None:
    curved = lambda p: _record(p, a=2.0, c=3.0)  # noqa: E731 - d ln m / d ln p = 2 + 6 ln p
    d = difference_scheme(curved(1.0), _ladder(curved), METRICS)
    assert d["scheme"] == "central"
    assert d["step"] == max(SENSITIVITY_STEPS)
    assert d["smooth"]
    assert d["switches"] == []
    assert d["value"]["modulation_range"] == pytest.approx(2.0, rel=1e-3)
    assert d["value"]["k_perp_max"] == pytest.approx(0.5, rel=1e-9)
    # one-sided at the smallest step: within O(h) of the central estimate
    for side in ("left", "right"):
        assert d[side]["modulation_range"] == pytest.approx(d["value"]["modulation_range"], rel=1e-3)


def test_a_limit_switching_within_the_large_step_gives_a_smaller_central_step() -> None:
    def rec(p: float) -> dict[str, Any]:  # F_max switches to cable_length at p > 1.005
        return _record(p, 3.0) if p <= 1.005 else _record(p, -300.0, "cable_length")

    d = difference_scheme(rec(1.0), _ladder(rec), METRICS)
    assert d["scheme"] == "central"
    assert d["step"] == 1e-3
    assert d["smooth"]
    assert d["value"]["modulation_range"] == pytest.approx(3.0, rel=1e-9)
    assert d["switches"] == [{"side": "up", "step": 1e-2, "limit": "f_max_limit",
                              "from": "t_central", "to": "cable_length", "slope": None}]


def test_at_a_kink_the_estimate_is_one_sided_and_names_the_side_and_the_limit() -> None:
    def rec(p: float) -> dict[str, Any]:  # the point sits on the switch: every step up crosses
        return _record(p, 9.0) if p <= 1.0 else _record(p, -400.0, "cable_length")

    d = difference_scheme(rec(1.0), _ladder(rec), METRICS)
    assert d["scheme"] == "backward"
    assert d["step"] == max(SENSITIVITY_STEPS)
    assert not d["smooth"]
    assert d["value"]["modulation_range"] == pytest.approx(9.0, rel=1e-9)
    assert d["left"]["modulation_range"] == pytest.approx(9.0, rel=1e-9)
    assert d["right"]["modulation_range"] is None
    [sw] = d["switches"]
    assert (sw["side"], sw["step"], sw["limit"], sw["from"], sw["to"]) == (
        "up", min(SENSITIVITY_STEPS), "f_max_limit", "t_central", "cable_length")
    assert sw["slope"]["modulation_range"] == pytest.approx(-400.0, rel=1e-9)  # beyond the kink


def test_a_kink_without_a_switch_shows_as_left_and_right_disagreeing() -> None:
    def rec(p: float) -> dict[str, Any]:
        return _record(p, 2.0 if p <= 1.0 else 5.0)

    d = difference_scheme(rec(1.0), _ladder(rec), METRICS)
    assert d["scheme"] == "central"
    assert not d["smooth"]
    assert d["left"]["modulation_range"] == pytest.approx(2.0, rel=1e-9)
    assert d["right"]["modulation_range"] == pytest.approx(5.0, rel=1e-9)


def test_a_failed_modulation_gives_no_value() -> None:
    failed = {"modulation_status": "no_admissible_narrow_level", "f_max_limit": "", "f_lo_limit": ""}
    d = difference_scheme(failed, [(1e-2, failed, failed)], METRICS)
    assert d["scheme"] == "none"
    assert d["value"] == {m: None for m in METRICS}


# ---- the sensitivities on the model ---------------------------------------------------

#: A design of the default problem 0.28 mm of cable from cable_min: F_max is set by
#: t_central, and a slightly longer l0 hands it to cable_length (M then collapses).
NEAR_RIDGE = {"b0": 0.04264812197898447, "b1": 0.05891544684514534, "h0": 0.06659927473452289,
              "l0": 0.05262731396566889}


def test_on_the_model_a_smooth_point_agrees_and_at_the_cable_kink_the_limit_is_named() -> None:
    spec = parse_spec((ROOT / "examples" / "optimise.toml").read_text(encoding="utf-8"))
    problem = Problem.from_spec(spec, BUILTIN_DESIGNS[spec.base])
    names = problem.names
    keys = ("modulation_range", "k_perp_max", "k_perp_lo")
    x = [NEAR_RIDGE[n] for n in names]
    near = sensitivity_analysis(problem, x, keys)
    # b1 is smooth here at every step: central and one-sided agree
    b1 = near["b1"]
    assert (b1["scheme"], b1["step"], b1["smooth"], b1["switches"]) == (
        "central", max(SENSITIVITY_STEPS), True, [])
    assert b1["left"]["modulation_range"] == pytest.approx(b1["right"]["modulation_range"], rel=0.05)
    assert b1["value"]["modulation_range"] == pytest.approx(b1["left"]["modulation_range"], rel=0.05)
    v = b1["value"]  # M = k_perp_max / k_perp_lo: its log-derivative is the difference of theirs
    assert v["modulation_range"] == pytest.approx(v["k_perp_max"] - v["k_perp_lo"], rel=1e-9, abs=1e-9)
    # l0: 1e-3 longer already hands F_max to cable_length, so the step is 1e-4, still central
    l0 = near["l0"]
    assert (l0["scheme"], l0["step"]) == ("central", min(SENSITIVITY_STEPS))
    assert [(s["side"], s["step"], s["to"]) for s in l0["switches"]] == [("up", 1e-3, "cable_length")]

    i = names.index("l0")

    def limit(l0: float) -> str:
        return str(measure_point(problem, [*x[:i], l0, *x[i + 1:]])["f_max_limit"])

    lo, hi = x[i], x[i] * (1 + 1e-3)
    assert (limit(lo), limit(hi)) == ("t_central", "cable_length")
    while hi - lo > 1e-6 * x[i]:  # the switch, to well within the smallest step
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if limit(mid) == "t_central" else (lo, mid)
    x[i] = lo
    at = sensitivity_analysis(problem, x, keys)["l0"]
    assert at["scheme"] == "backward"
    assert not at["smooth"]
    ups = [s for s in at["switches"] if s["side"] == "up"]
    assert [(s["step"], s["limit"], s["from"], s["to"]) for s in ups] == [
        (min(SENSITIVITY_STEPS), "f_max_limit", "t_central", "cable_length")]
    left = at["left"]["modulation_range"]
    assert left is not None
    assert left > 0.0  # M rises with l0 up to the switch ...
    beyond = ups[0]["slope"]
    assert beyond is not None
    assert beyond["modulation_range"] < -10.0 * left  # ... and collapses


# ---- the spread Pareto front -----------------------------------------------------------


def test_widest_gap_splits_the_largest_normalised_distance_and_skips_closed_ones() -> None:
    pts = [{"evaluation": i, "a": a, "b": b}
           for i, (a, b) in enumerate([(10.0, 0.0), (9.0, 1.0), (2.0, 2.0), (1.0, 10.0)])]
    pair, level = widest_gap(pts, "a", "b")
    assert pair == (2, 3)  # (1/9, 8/10) is wider than (7/9, 1/10)
    assert level == pytest.approx(6.0, abs=1e-12)
    pair, level = widest_gap(pts, "a", "b", closed={(2, 3)})
    assert pair == (1, 2)
    assert level == pytest.approx(1.5, abs=1e-12)
    assert widest_gap(pts, "a", "b", closed={(0, 1), (1, 2), (2, 3)}) is None
    assert widest_gap(pts[:1], "a", "b") is None


@pytest.mark.parametrize(("levels", "message"), [(0, "at least 1"), (True, "count"), (2.5, "count")])
def test_bad_level_counts_are_refused_by_name(levels: Any, message: str) -> None:
    with pytest.raises(InputError) as info:
        spec_from_mapping({"params": {"b0": {"min": 0.05, "max": 0.08}},
                           "pareto": {"objective": "k_perp_max", "levels": levels}})
    assert info.value.field == "pareto.levels"
    assert message in str(info.value)


def test_a_level_count_is_parsed_and_the_default_spec_spreads_its_levels() -> None:
    spec = parse_spec((ROOT / "examples" / "optimise.toml").read_text(encoding="utf-8"))
    assert spec.pareto is not None
    assert spec.pareto.count >= 6
    assert spec.pareto.levels == ()
    assert spec.pareto.runs == spec.pareto.count + 2
    assert spec.to_dict()["pareto"]["levels"] == spec.pareto.count

