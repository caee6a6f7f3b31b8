"""Tolerance model (pure): parsing by name, Sobol samples, deviations, the robust objective, sensitivities."""

from __future__ import annotations

import numpy as np
import pytest

from tdesign.design import Design, DesignError
from tdesign.errors import InputError
from tdesign.metrics import WORKSPACE_KEYS, evaluate
from tdesign.robustness import RobustnessSpec, apply_cli, parse_spec, robustness_plan, summarize_study
from tdesign.sensitivity import first_order_index, most_influential, spearman
from tdesign.sweep_run import evaluate_chunk
from tdesign.tolerance import (
    RobustObjective,
    Tolerance,
    apply_cli_tolerances,
    deviations,
    parse_tolerance_table,
    perturbed_designs,
    perturbed_points,
    unit_samples,
)


def test_table_entries_are_uniform_halfwidths_or_normal_sigmas() -> None:
    table = parse_tolerance_table({"l0": 1e-4, "b0": {"halfwidth": 2e-4}, "mass": {"sigma": 2e-3}})
    assert table == (Tolerance("l0", 1e-4), Tolerance("b0", 2e-4), Tolerance("mass", sigma=2e-3))
    assert [t.distribution for t in table] == ["uniform", "uniform", "normal"]
    cli = apply_cli_tolerances(table, ["l0=5e-4", "h1=sigma:1e-4"])
    assert cli == (Tolerance("l0", 5e-4), table[1], table[2], Tolerance("h1", sigma=1e-4))


@pytest.mark.parametrize(
    ("table", "key", "message"),
    [
        ({"bogus": 1e-4}, "tolerance.bogus", "unknown design field"),
        ({"l0": -1e-4}, "tolerance.l0", "non-negative"),
        ({"l0": {"sigma": -1.0}}, "tolerance.l0.sigma", "non-negative"),
        ({"l0": {"halfwidth": 1e-4, "sigma": 1e-4}}, "tolerance.l0", "exactly one"),
        ({"l0": {"width": 1e-4}}, "tolerance.l0.width", "unknown key"),
        ({"l0": "0.1 kg"}, "tolerance.l0", "expected a length"),  # "0.1 mm" is 1e-4 (tests/test_units.py)
        ({"l0": True}, "tolerance.l0", "expected a halfwidth"),
        ({"l0": float("nan")}, "tolerance.l0", "finite"),
    ],
)
def test_bad_table_entries_are_refused_by_name(table: dict[str, object], key: str, message: str) -> None:
    with pytest.raises(InputError, match=message) as err:
        parse_tolerance_table(table)
    assert err.value.field == key


@pytest.mark.parametrize(
    ("item", "key"),
    [("foo=1e-4", "--tol foo"), ("l0=-1e-4", "--tol l0"), ("l0=abc", "--tol l0"),
     ("l0=mu:1e-4", "--tol l0"), ("l0", "--tol l0")],
)
def test_bad_cli_tolerances_name_the_option(item: str, key: str) -> None:
    with pytest.raises(InputError) as err:
        apply_cli_tolerances((), [item])
    assert err.value.field == key


def test_study_spec_needs_a_tolerance_and_refuses_a_field_twice() -> None:
    with pytest.raises(InputError, match="no tolerance"):
        apply_cli(RobustnessSpec(), [])
    spec = parse_spec("samples = 4\nkeep = 0.8\n[tolerance]\nl0 = 1e-4\n")
    assert (spec.samples, spec.keep, spec.tolerances) == (4, 0.8, (Tolerance("l0", 1e-4),))
    with pytest.raises(InputError, match="keep"):
        parse_spec("keep = 1.5\n")
    with pytest.raises(InputError, match="unknown key"):
        parse_spec("base = 'fig5'\n")
    with pytest.raises(InputError, match="given twice"):
        apply_cli(RobustnessSpec(tolerances=(Tolerance("l0", 1e-4), Tolerance("l0", 2e-4))), [])


def test_the_example_study_parses_to_every_length_and_the_payload() -> None:
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "examples" / "robustness.toml").read_text(encoding="utf-8")
    spec = parse_spec(text)
    assert [t.name for t in spec.tolerances] == ["b0", "b1", "h0", "h1", "l0", "mass"]
    assert {t.halfwidth for t in spec.tolerances} == {1e-4, 5e-3}
    assert (spec.samples, spec.keep) == (256, 0.5)


def test_sobol_samples_are_seeded_stratified_and_extend_as_a_prefix() -> None:
    a = unit_samples(2, 16, seed=3)
    assert a.shape == (16, 2)
    np.testing.assert_array_equal(a, unit_samples(2, 16, seed=3))
    assert not np.array_equal(a, unit_samples(2, 16, seed=4))
    # a (0, m, 2)-net in base 2: one point in every sixteenth of each axis
    for j in range(2):
        assert sorted((a[:, j] * 16).astype(int).tolist()) == list(range(16))
    np.testing.assert_array_equal(unit_samples(2, 11, seed=3), a[:11])
    np.testing.assert_array_equal(unit_samples(2, 32, seed=3)[:16], a)


def test_deviations_follow_the_distributions_and_zero_width_is_exactly_zero() -> None:
    table = (Tolerance("l0", 1e-4), Tolerance("mass", sigma=2e-3), Tolerance("b0", 0.0),
             Tolerance("h0", sigma=0.0))
    dev = deviations(table, unit_samples(len(table), 1024, seed=0))
    assert np.abs(dev[:, 0]).max() <= 1e-4
    assert dev[:, 0].min() < -0.99e-4
    assert dev[:, 0].max() > 0.99e-4
    # uniform variance h^2 / 3; Sobol points integrate it far better than 1/sqrt(N)
    assert dev[:, 0].std() == pytest.approx(1e-4 / np.sqrt(3.0), rel=1e-2)
    assert dev[:, 1].mean() == pytest.approx(0.0, abs=2e-3 * 0.01)
    assert dev[:, 1].std() == pytest.approx(2e-3, rel=0.02)
    assert np.all(dev[:, 2:] == 0.0)


def test_an_invalid_sample_is_a_design_error_in_its_place(fig5: Design) -> None:
    points = perturbed_points(fig5, (Tolerance("l0", 0.02),), np.array([[-0.015], [0.005]]))
    designs = perturbed_designs(fig5, points)
    assert isinstance(designs[0], DesignError)
    assert designs[0].field == "l0"
    assert isinstance(designs[1], Design)
    assert designs[1].l0 == pytest.approx(0.015, rel=0, abs=1e-17)
    assert designs[1].name == "fig5-1"


def test_zero_tolerances_give_the_nominal_metrics_exactly(fig5: Design) -> None:
    spec = apply_cli(RobustnessSpec(grid=40, metrics=("workspace",), samples=4),
                     ["l0=0", "b1=0", "mass=sigma:0"])
    plan = robustness_plan(spec, fig5)
    assert plan.n == 4
    assert all(p == {"l0": fig5.l0, "b1": fig5.b1, "mass": fig5.mass} for p in plan.points)
    nominal = evaluate(fig5, grid=40, metrics=("workspace",))
    rows = evaluate_chunk(fig5, list(enumerate(plan.points)), 40, ("workspace",), 2.0, 1e-3)
    for row in rows:
        assert row["error"] == ""
        assert {k: row[k] for k in nominal} == nominal  # exact, every key


def test_summary_counts_failures_as_losses_and_reports_quantiles() -> None:
    spec = RobustnessSpec(tolerances=(Tolerance("l0", 1.0), Tolerance("b0", 1.0)),
                          metrics=("workspace",))
    record: dict[str, float] = dict.fromkeys(WORKSPACE_KEYS, 0.1)
    record["narrow_joint_fraction"] = 0.5
    x = np.linspace(0.0, 1.0, 9)
    table: dict[str, list[object]] = {k: [0.1] * 9 + [""] for k in WORKSPACE_KEYS}
    table.update({
        "l0": [*x.tolist(), 9.0],
        "b0": [0.3] * 10,
        "narrow_joint_fraction": [0.0] * 2 + (x[2:] * 2).tolist() + [""],
        "error": [""] * 9 + ["l0: must be positive"],
    })
    out = summarize_study(spec, record, table)
    assert (out["samples"], out["failed"]) == (10, 1)
    assert out["probabilities"]["narrow_region"] == pytest.approx(0.7, abs=1e-15)
    stats = out["statistics"]["narrow_joint_fraction"]
    assert stats["p50"] == pytest.approx(np.median(x * 2), abs=1e-15)  # x[4] * 2
    assert stats["nominal"] == 0.5
    assert stats["first_order"]["b0"] == 0.0  # constant input explains nothing
    assert stats["spearman"]["l0"] > 0.9
    assert stats["most_influential"] == "l0"
    assert out["statistics"]["joint_fraction"]["most_influential"] is None


def test_first_order_index_sees_a_non_monotone_effect_that_rank_correlation_misses() -> None:
    u = unit_samples(3, 512, seed=1)
    y = (u[:, 0] - 0.5) ** 2 + 0.1 * u[:, 1]
    s = [first_order_index(u[:, j], y) for j in range(3)]
    rho = [spearman(u[:, j], y) for j in range(3)]
    # analytic indices: Var((x - 1/2)^2) = 1/180, Var(0.1 x) = 1/1200
    total = 1.0 / 180.0 + 1.0 / 1200.0
    assert s[0] == pytest.approx((1.0 / 180.0) / total, abs=0.05)
    assert s[1] == pytest.approx((1.0 / 1200.0) / total, abs=0.05)
    assert s[2] < 0.03
    assert abs(rho[0]) < 0.1
    assert rho[1] > 0.2
    assert most_influential(dict(zip("abc", s, strict=True))) == "a"
    assert most_influential({"a": 0.0, "b": 0.0}) is None
    assert first_order_index(u[:, 0], np.ones(512)) == 0.0


def test_robust_objective_applies_the_same_deviations_to_every_candidate(fig5: Design) -> None:
    objective = RobustObjective((Tolerance("l0", 2e-3), Tolerance("h1", 2e-3)),
                                metric="joint_fraction", quantile=0.25, samples=6, seed=2)
    dev = objective.deviations()
    for candidate in (fig5, fig5.replace(l0=0.015)):
        result = objective.evaluate(candidate, grid=40)
        expected = [
            evaluate(candidate.replace(l0=candidate.l0 + a, h1=candidate.h1 + b), grid=40,
                     metrics=("workspace",))["joint_fraction"]
            for a, b in dev
        ]
        assert list(result.values) == expected
        assert result.value == float(np.quantile(expected, 0.25))
        assert result.failed == 0
    # a study with the same table, samples and seed runs the very same perturbed designs
    study = robustness_plan(RobustnessSpec(tolerances=objective.table, samples=6, seed=2), fig5)
    assert study.points == perturbed_points(fig5, objective.table, dev)
    zero = RobustObjective((Tolerance("l0", 0.0),), metric="joint_fraction", samples=3)
    assert zero.evaluate(fig5, grid=40).value == evaluate(fig5, grid=40, metrics=("workspace",))["joint_fraction"]


def test_robust_objective_counts_an_invalid_sample_as_the_failed_value(fig5: Design) -> None:
    objective = RobustObjective((Tolerance("l0", 0.05),), metric="joint_fraction", quantile=0.5,
                                samples=8, failed_value=-1.0)
    result = objective.evaluate(fig5, grid=40)
    n_bad = int(np.count_nonzero(fig5.l0 + objective.deviations()[:, 0] <= 0.0))
    assert 0 < n_bad < 8
    assert result.failed == n_bad
    assert result.values.count(-1.0) == n_bad
    with pytest.raises(InputError, match="quantile"):
        RobustObjective((Tolerance("l0", 0.0),), quantile=1.0)
    with pytest.raises(InputError, match="metric"):
        RobustObjective((Tolerance("l0", 0.0),), metric="modulation_status_x")


def test_robust_optimisation_never_loses_to_the_nominal_optimum_on_the_same_samples() -> None:
    from tdesign.design import BUILTIN_DESIGNS
    from tdesign.optimise import optimise, spec_from_mapping
    from tdesign.tolerance import RobustObjective, parse_tolerance_table

    # one generation: both searches see the same candidates, so the robust best is the
    # candidate with the highest p10 over the common samples
    base = {"base": "fig5", "grid": 600, "congruent": True, "seed": 3,
            "params": {"l0": {"min": 0.008, "max": 0.03}},
            "search": {"popsize": 3, "maxiter": 1, "polish": False}}
    tol = {"l0": 1e-4, "mass": 0.005}
    robust = {"quantile": 0.1, "samples": 4, "seed": 0}
    fig5 = BUILTIN_DESIGNS["fig5"]
    nominal = optimise(spec_from_mapping(base), fig5, workers=1, sensitivity=False)
    robust_run = optimise(spec_from_mapping({**base, "robust": robust, "tolerance": tol}), fig5,
                          workers=1, sensitivity=False)
    p10 = RobustObjective(parse_tolerance_table(tol), quantile=0.1, samples=4, seed=0)
    assert robust_run.value == pytest.approx(p10.evaluate(robust_run.best_design, grid=600).value,
                                             rel=1e-12)
    assert robust_run.value >= p10.evaluate(nominal.best_design, grid=600).value - 1e-12
    assert {"robust_value", "robust_failed"} <= set(robust_run.history[0])


def test_a_robust_objective_needs_a_tolerance_table() -> None:
    from tdesign.optimise import spec_from_mapping

    spec = {"base": "fig5", "params": {"l0": {"min": 0.008, "max": 0.03}}, "robust": {}}
    with pytest.raises(InputError) as info:
        spec_from_mapping(spec)
    assert info.value.field == "tolerance"
    with pytest.raises(InputError) as info:
        spec_from_mapping({**spec, "robust": {"quantiel": 0.1}, "tolerance": {"l0": 1e-4}})
    assert info.value.field == "robust.quantiel"
