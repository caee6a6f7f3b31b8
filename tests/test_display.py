"""Every public result type shows itself in a few lines, and as an HTML table in a notebook."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pandas as pd
import pytest

import tdesign
from tdesign.display import MAX_LINES, Plotted, Shown
from tdesign.kinetostatics import equilibria

ROBUSTNESS_SPEC = {"samples": 8, "grid": 40, "metrics": ["workspace", "modulation"],
                   "tolerance": {"l0": 1e-4, "mass": {"sigma": 2e-3}}}
OPTIMISE_SPEC = {
    "base": "fig5", "grid": 600, "objective": "joint_fraction", "seed": 2,
    "params": {"l0": {"min": 0.008, "max": 0.012}}, "search": {"popsize": 2, "maxiter": 1, "polish": False},
}


@pytest.fixture(scope="module")
def results() -> dict[str, Any]:
    """One of each public result type, on small grids."""
    ws = tdesign.static_workspace("fig5", grid=60)
    curves = tdesign.trace_curves("fig5", resolution=90)
    return {
        "WorkspaceSummary": ws,
        "GridClassification": ws.grid,
        "CartesianWorkspace": ws.cartesian,
        "Regions": ws.regions,
        "Component": ws.components[0],
        "CurveSet": curves,
        "Polyline": curves.polylines[0],
        "ImplicitPolynomial": tdesign.implicit_polynomial("fig1a"),
        "ModulationResult": tdesign.modulation_range("fig5"),
        "CapacityMap": tdesign.capacity_map("fig5", grid=30),
        "CertifiedSummary": tdesign.certified_workspace("fig5", precision=0.3),
        "PoseReport": tdesign.pose("fig5", 0.0, -math.pi / 2),
        "Equilibrium": equilibria(tdesign.as_design("fig5"), 20.0, 10.0)[0],
        "OptimiseResult": tdesign.optimise_design(OPTIMISE_SPEC),
        "RobustnessStudy": tdesign.robustness_study("fig5", ROBUSTNESS_SPEC),
        **_stack_results(),
    }


def _stack_results() -> dict[str, Any]:
    """One of each public stack result type."""
    from tdesign.stack import Stack
    from tdesign.stack.elastic import stack_equilibria
    from tdesign.stack.modulation import stack_modulation

    w = tdesign.stack_workspace("s2", grid=16, tip_cells=20, tip_grid=16)
    stack = w.joint.stack
    return {
        "StackWorkspaceSummary": w,
        "StackWorkspace": w.joint,
        "TipWorkspace": w.tip,
        "StackStatics": tdesign.stack_pose_statics(stack, [0.0, 0.0], [-1.5, -1.5]),
        "StackEquilibrium": stack_equilibria(stack, [20.0, 10.0, 20.0, 10.0], grid=8)[0],
        "StackModulationResult": stack_modulation(Stack.of(tdesign.as_design("fig5"))),
    }


#: What each repr must show: the key figures, formatted as they are computed.
def _expected(name: str, r: Any) -> list[str]:
    if name == "WorkspaceSummary":
        d = r.to_dict()
        return ["60 x 60", f"{d['joint_fraction']:.5g}", f"{d['narrow_joint_fraction']:.5g}",
                f"{d['n_components']} ("]
    if name == "ModulationResult":
        return [f"{r.f_max:.5g} N", r.f_max_limit, f"{r.modulation_range:.5g}"]
    if name == "OptimiseResult":
        return ["joint_fraction", f"{r.value:.5g}", f"{len(r.history)} in"]
    if name == "CertifiedSummary":
        return [f"{r.workspace.inner_rad2:.6g}", f"{r.workspace.outer_rad2:.6g}"]
    if name == "PoseReport":
        return ["fig5", "narrow", f"{r['tensions']['t_central']:.5g}"]
    if name == "CurveSet":
        return ["fig5", "90 nodes", "parallel"]
    if name == "ImplicitPolynomial":
        return ["fig1a", "degree 10"]
    if name == "Equilibrium":
        return [f"{r.k_perp:.5g} N/m"]
    if name == "CapacityMap":
        return ["30 x 30"]
    if name == "RobustnessStudy":
        m = r.summary["statistics"]["modulation_range"]
        return ["fig5", "8 (0 failed)", f"p50 {m['p50']:.5g}", "l0 +-0.0001", "mass sigma 0.002"]
    if name == "StackWorkspaceSummary":
        return ["s2, 2 modules", f"{r.joint.joint_fraction:.5g}", f"{r.tip.area:.5g}"]
    if name == "TipWorkspace":
        return ["20 x 20 cells", f"{r.area:.5g}", str(int(r.reached.sum()))]
    if name == "StackStatics":
        return [f"{r.tensions[1, 0]:.5g}", f"module {r.limiting[0]}, {r.limiting[1]}"]
    if name == "StackEquilibrium":
        return [f"{r.k_tip_min:.5g}", f"{r.k_tip_max:.5g} N/m"]
    if name == "StackModulationResult":
        return [r.status] + ([f"{r.f_max:.5g} N", r.f_max_limit] if r.status == "ok" else [])
    return []


@pytest.mark.parametrize("name", [
    "WorkspaceSummary", "GridClassification", "CartesianWorkspace", "Regions", "Component", "CurveSet",
    "Polyline", "ImplicitPolynomial", "ModulationResult", "CapacityMap", "CertifiedSummary", "PoseReport",
    "Equilibrium", "OptimiseResult", "RobustnessStudy", "StackWorkspaceSummary", "StackWorkspace",
    "TipWorkspace", "StackStatics", "StackEquilibrium", "StackModulationResult",
])
def test_repr_is_short_and_shows_the_key_figures(results: dict[str, Any], name: str) -> None:
    r = results[name]
    assert type(r).__name__ == name
    assert isinstance(r, Shown)
    text = repr(r)
    lines = text.splitlines()
    assert 2 <= len(lines) <= MAX_LINES, text
    assert max(len(line) for line in lines) <= 120, text
    assert lines[0].startswith(f"<{name}")
    for part in _expected(name, r):
        assert part in text, (part, text)
    page = r._repr_html_()
    assert page.startswith("<table>")
    assert page.count("<tr>") == len(lines) - 1


def test_the_results_with_a_figure_are_the_plotted_ones(results: dict[str, Any]) -> None:
    plotted = {n for n, r in results.items() if isinstance(r, Plotted)}
    assert plotted == {"WorkspaceSummary", "CurveSet", "ModulationResult", "CapacityMap", "CertifiedSummary",
                       "OptimiseResult", "RobustnessStudy", "StackWorkspaceSummary"}


def test_every_plotted_type_has_a_registered_drawer_and_a_test_of_it(results: dict[str, Any]) -> None:
    """Each ``.plot`` is exercised in tests/test_plots_results.py (the issue's target)."""
    from tdesign.display import drawer

    source = (Path(__file__).parent / "test_plots_results.py").read_text(encoding="utf-8")
    for name, r in results.items():
        if isinstance(r, Plotted):
            assert callable(drawer(name))
            assert f"{_fixture_name(name)}.plot(" in source, name


def _fixture_name(name: str) -> str:
    return {"WorkspaceSummary": "workspace", "CurveSet": "curves", "ModulationResult": "m",
            "CapacityMap": "cmap", "CertifiedSummary": "cert", "OptimiseResult": "result",
            "RobustnessStudy": "study", "StackWorkspaceSummary": "w"}[name]


def test_the_old_repr_was_the_problem(results: dict[str, Any]) -> None:
    """The dataclass repr printed every array (33,908 characters for a workspace); not any more."""
    assert len(repr(results["WorkspaceSummary"])) < 1000
    assert len(repr(results["OptimiseResult"])) < 1000


def test_tables_come_back_as_pandas(results: dict[str, Any]) -> None:
    pose = results["PoseReport"]
    assert isinstance(pose, dict)
    assert pose["feasible"]
    table = pose.tension_table
    assert list(table.index) == ["central", "left", "right"]
    assert table.loc["left", "tension"] == pytest.approx(pose["tensions"]["t_left"])
    assert table["within_bounds"].all()
    opt = results["OptimiseResult"]
    history = opt.history_frame()
    assert isinstance(history, pd.DataFrame)
    assert len(history) == len(opt.history)
    assert history["objective"].tolist() == [h["objective"] for h in opt.history]
    comparison = opt.comparison()
    assert list(comparison.columns) == ["metric", "base", "best"]
    row = comparison.set_index("metric").loc["l0"]
    assert (row["base"], row["best"]) == (opt.base_design.l0, opt.best_design.l0)
    assert comparison.iloc[-1].tolist() == ["feasible", opt.base_feasible, opt.best_feasible]


def test_evaluate_returns_a_series_that_reads_like_the_record() -> None:
    from tdesign.metrics import evaluate

    record = tdesign.evaluate("fig5", grid=40, metrics=("workspace",))
    assert isinstance(record, pd.Series)
    assert record.name == "fig5"
    assert record.to_dict() == evaluate(tdesign.as_design("fig5"), grid=40, metrics=("workspace",))
    assert isinstance(record["n_components"], int)  # each value keeps its type


def test_sweep_designs_without_a_path_writes_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    spec = {"base": "fig5", "grid": 30, "metrics": ["workspace"], "params": {"l0": [0.01, 0.02]}}
    frame = tdesign.sweep_designs(spec)
    assert frame["l0"].tolist() == [0.01, 0.02]
    assert frame["joint_fraction"].gt(0).all()
    assert list(tmp_path.iterdir()) == []
