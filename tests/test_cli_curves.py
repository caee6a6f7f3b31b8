"""CLI: tdesign curves and tdesign polynomial through typer's CliRunner."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from tdesign.cli import app

runner = CliRunner()

KIND_VOCABULARY = {
    "parallel",
    "serial",
    "t_central_min",
    "t_central_max",
    "t_left_min",
    "t_left_max",
    "t_right_min",
    "t_right_max",
}


def test_curves_writes_csv_and_plot(tmp_path: Path) -> None:
    csv = tmp_path / "curves.csv"
    png = tmp_path / "curves.png"
    result = runner.invoke(app, ["curves", "fig1a", "--resolution", "120", "--csv", str(csv), "--plot", str(png)])
    assert result.exit_code == 0, result.output
    frame = pd.read_csv(csv)
    assert {"kind", "curve", "bounds_workspace", "theta", "phi", "x", "y"} <= set(frame.columns)
    assert set(frame["kind"]) == KIND_VOCABULARY
    assert frame["bounds_workspace"].dtype == bool
    assert np.isfinite(frame[["theta", "phi", "x", "y"]].to_numpy()).all()
    assert png.stat().st_size > 10_000


def test_curves_cartesian_plot(tmp_path: Path) -> None:
    png = tmp_path / "xy.png"
    result = runner.invoke(app, ["curves", "fig5", "--space", "cartesian", "--resolution", "90", "--plot", str(png)])
    assert result.exit_code == 0, result.output
    assert png.exists()


def test_polynomial_json_for_congruent_design(tmp_path: Path) -> None:
    out = tmp_path / "poly.json"
    result = runner.invoke(app, ["polynomial", "fig5", "--json", str(out)])
    assert result.exit_code == 0, result.output
    data = json.loads(out.read_text())
    assert [(f["degree"], f["multiplicity"]) for f in data["factors"]] == [(4, 1), (6, 1)]
    assert data["seconds"] >= 0.0
    assert data["squared"] is False
    import sympy as sp

    x, y = sp.symbols("x y")
    assert sp.Poly(sp.sympify(data["factors"][0]["expr"]), x, y).total_degree() == 4


@pytest.mark.parametrize(
    "args",
    [
        ["polynomial", "fig1a", "--curve", "nonsense"],
        ["polynomial", "no_such_design"],
        ["curves", "no_such_design"],
        ["curves", "fig1a", "--space", "polar"],
        ["curves", "fig1a", "--set", "l0=-1"],
    ],
)
def test_bad_input_is_one_line_and_exit_code_2(args: list[str]) -> None:
    result = runner.invoke(app, args)
    assert result.exit_code == 2
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1
    assert lines[0].startswith("error:")
