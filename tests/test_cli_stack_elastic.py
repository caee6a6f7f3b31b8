"""``tdesign stiffness STACK`` and ``tdesign modulation STACK`` through typer's CliRunner."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from tdesign.cli import app
from tdesign.digits import PRINTED_RTOL
from tdesign.stack import BUILTIN_STACKS
from tdesign.stack import elastic as se

runner = CliRunner()


def test_stiffness_of_a_stack_writes_one_row_per_case(tmp_path: Path) -> None:
    out = tmp_path / "k.csv"
    result = runner.invoke(app, ["stiffness", "s2", "--forces", "20,10,20,10", "--forces", "100,50,100,50",
                                 "--csv", str(out)])
    assert result.exit_code == 0, result.output
    table = pd.read_csv(out)
    assert len(table) == 2
    for col in ("tip_x", "tip_y", "tip_theta", "k_tip_max", "k_tip_min", "stable", "stable_force_control",
                "t_left_1", "t_right_1", "t_central_1", "t_left_2", "t_right_2", "t_central_2"):
        assert col in table.columns
    e = se.narrow_equilibrium(BUILTIN_STACKS["s2"], [100.0, 50.0, 100.0, 50.0])
    assert e is not None
    row = table.iloc[1]
    assert row["tip_x"] == pytest.approx(e.tip[0], rel=PRINTED_RTOL)
    assert row["k_tip_min"] == pytest.approx(e.k_tip_min, rel=PRINTED_RTOL)
    assert row["t_central_1"] == pytest.approx(e.tension[0, 0], rel=PRINTED_RTOL)
    assert bool(row["stable"])
    assert not bool(row["stable_force_control"])
    assert (table["k_tip_max"] >= table["k_tip_min"]).all()


def test_stiffness_of_a_stack_file_with_overrides(tmp_path: Path) -> None:
    spec = tmp_path / "arm.toml"
    spec.write_text('[[module]]\nbase = "fig5"\nmass = 0.02\n[[module]]\nbase = "fig5"\nmass = 0.05\n')
    out = tmp_path / "k.csv"
    result = runner.invoke(app, ["stiffness", str(spec), "--forces", "30,15,30,15", "--set", "module.2.mass=0.03",
                                 "--csv", str(out)])
    assert result.exit_code == 0, result.output
    plain = runner.invoke(app, ["stiffness", "s2", "--forces", "30,15,30,15", "--csv", str(tmp_path / "s2.csv")])
    assert plain.exit_code == 0
    # a lighter tip: another equilibrium than s2's
    assert pd.read_csv(out)["tip_y"][0] != pd.read_csv(tmp_path / "s2.csv")["tip_y"][0]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--forces", "20,10"], "needs 4 forces"),
        (["--forces", "20,10,-5,10"], "never negative"),
        (["--forces", "20,10,x,10"], "expected numbers"),
        (["--forces", "20,10,nan,10"], "finite"),
        ([], "at least one case"),
        (["--forces", "20,10,20,10", "--rigid"], "--rigid"),
        (["--forces", "20,10,20,10", "--set", "module.3.l0=0.01"], "module.3.l0"),
        (["--forces", "20,10,20,10", "--set", "module.2.l0=-1"], "module.2.l0"),
    ],
)
def test_bad_stack_input_is_one_line_and_exit_2(tmp_path: Path, args: list[str], message: str) -> None:
    out = tmp_path / "k.csv"
    result = runner.invoke(app, ["stiffness", "s2", *args, "--csv", str(out)])
    assert result.exit_code == 2
    assert message in result.output
    assert "Traceback" not in result.output
    assert len(result.output.strip().splitlines()) == 1
    assert not out.exists()


def test_a_case_without_a_narrow_equilibrium_names_the_module(tmp_path: Path) -> None:
    out = tmp_path / "k.csv"
    result = runner.invoke(app, ["stiffness", "s2", "--forces", "20,10,200,0", "--csv", str(out)])
    assert result.exit_code == 2
    assert "case 1: module 2" in result.output
    assert not out.exists()


def test_modulation_of_a_stack(tmp_path: Path) -> None:
    js, png = tmp_path / "m.json", tmp_path / "m.png"
    result = runner.invoke(app, ["modulation", "s2", "--json", str(js), "--plot", str(png)])
    assert result.exit_code == 0, result.output
    data = json.loads(js.read_text())
    assert data["status"] == "ok"
    assert data["n_modules"] == 2
    assert data["f_lo"] < data["f_max"]
    assert data["tip_range"] == pytest.approx(data["k_tip_min_max"] / data["k_tip_min_lo"], rel=1e-12)
    assert np.all(np.diff(data["curve"]["f"]) > 0)
    assert png.stat().st_size > 1000
    assert "limit: t_central of module 1" in result.output


def test_modulation_of_a_stack_checks_options_first(tmp_path: Path) -> None:
    result = runner.invoke(app, ["modulation", "s2", "--delta", "-1"])
    assert result.exit_code == 2
    assert "--delta" in result.output


def test_a_bad_stack_file_names_the_module_and_field(tmp_path: Path) -> None:
    spec = tmp_path / "arm.toml"
    spec.write_text('[[module]]\nbase = "fig5"\nmass = 0.02\n[[module]]\nbase = "fig5"\nl0 = -0.01\n')
    for command in (["stiffness", str(spec), "--forces", "20,10,20,10"], ["modulation", str(spec)]):
        result = runner.invoke(app, command)
        assert result.exit_code == 2
        assert "module.2.l0" in result.output
        assert len(result.output.strip().splitlines()) == 1
