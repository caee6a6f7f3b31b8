"""The ``stiffness`` and ``modulation`` commands, through typer's CliRunner."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from tdesign.cli import app

runner = CliRunner()


def test_stiffness_reproduces_the_paper_in_the_narrow_region(tmp_path: Path) -> None:
    out = tmp_path / "k.csv"
    result = runner.invoke(
        app, ["stiffness", "fig5", "--forces", "20,10", "--forces", "100,50", "--csv", str(out)]
    )
    assert result.exit_code == 0, result.output
    assert "narrow" in result.output
    table = pd.read_csv(out)
    for col in ("t_left", "t_right", "region", "stable", "x", "y", "theta", "phi", "t_central",
                "k1", "k2", "k3", "v1_x", "v1_y", "v1_theta", "v3_theta"):
        assert col in table.columns
    assert (table["k1"] >= table["k2"]).all()
    assert (table["k2"] >= table["k3"]).all()
    paper = {20.0: (0.02263, 0.10486, 1.27567e6, 3323.0, 25.0),
             100.0: (0.02309, 0.10454, 1.27567e6, 16279.0, 21.0)}
    narrow = table[(table["region"] == "narrow") & table["stable"]]
    assert sorted(narrow["t_left"]) == [20.0, 100.0]
    for _, row in narrow.iterrows():
        x, y, k1, k2, k3 = paper[row["t_left"]]
        assert row["x"] == pytest.approx(x, abs=3e-5)
        assert row["y"] == pytest.approx(y, abs=3e-5)
        assert row["k1"] == pytest.approx(k1, rel=5e-3)
        assert row["k2"] == pytest.approx(k2, rel=5e-3)
        assert row["k3"] == pytest.approx(k3, abs=1.0)
        # beside the paper's eigenvalues: the stiffness felt at P, and both stability flags
        assert row["kp_max"] >= row["k_perp"] >= row["kp_min"] > 0
        assert row["k_theta"] > 0
        assert bool(row["stable"])
        assert not bool(row["stable_force_control"])
    k_perp = narrow.set_index("t_left")["k_perp"]
    assert k_perp[100.0] / k_perp[20.0] == pytest.approx(2.1423, rel=1e-3)


def test_stiffness_rigid_mode_keeps_the_central_length(tmp_path: Path) -> None:
    out = tmp_path / "r.csv"
    args = ["stiffness", "fig5", "--forces", "20,10", "--rigid", "--csv", str(out)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    table = pd.read_csv(out)
    assert table["central_length"].to_numpy() == pytest.approx(0.010, rel=0, abs=1e-15)


@pytest.mark.parametrize("bad", ["20", "20,x", "1,2,3", "nan,1"])
def test_malformed_forces_exit_2_with_one_line(bad: str) -> None:
    result = runner.invoke(app, ["stiffness", "fig5", "--forces", bad])
    assert result.exit_code == 2
    assert "--forces" in result.output
    assert "Traceback" not in result.output
    assert len(result.output.strip().splitlines()) == 1


def test_missing_forces_exit_2() -> None:
    result = runner.invoke(app, ["stiffness", "fig5"])
    assert result.exit_code == 2
    assert "--forces" in result.output


def test_modulation_writes_json_and_plot(tmp_path: Path) -> None:
    js, png = tmp_path / "m.json", tmp_path / "m.png"
    result = runner.invoke(app, ["modulation", "fig5", "--json", str(js), "--plot", str(png)])
    assert result.exit_code == 0, result.output
    assert "M =" in result.output
    data = json.loads(js.read_text())
    assert data["status"] == "ok"
    assert data["f_lo"] < data["f_max"]
    assert data["drift"] == pytest.approx(1e-3, rel=1e-9)
    assert data["modulation_range"] == pytest.approx(data["k_perp_max"] / data["k_perp_lo"], rel=1e-12)
    assert data["modulation_range_eig"] == pytest.approx(data["k2_max"] / data["k2_lo"], rel=1e-12)
    assert data["f_max_limit"] == "t_central"
    assert data["f_lo_limit"] == "drift"
    assert data["design"]["name"] == "fig5"
    assert len(data["curve"]["f"]) == len(data["curve"]["k2"])
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_modulation_of_a_design_without_narrow_region(tmp_path: Path) -> None:
    js = tmp_path / "m.json"
    result = runner.invoke(app, ["modulation", "fig1a", "--set", "l0=0.1", "--json", str(js)])
    assert result.exit_code == 0, result.output
    data = json.loads(js.read_text())
    assert data["status"] == "no_narrow_equilibrium"
    assert data["f_lo"] is None


@pytest.mark.parametrize(("opt", "value"), [("--ratio", "0"), ("--delta", "-1e-3"),
                                            ("--f-min", "0"), ("--cable-min", "-1"),
                                            ("--delta", "nan")])
def test_modulation_bad_options_exit_2(opt: str, value: str) -> None:
    result = runner.invoke(app, ["modulation", "fig5", opt, value])
    assert result.exit_code == 2
    assert opt in result.output
    assert "Traceback" not in result.output


@pytest.mark.parametrize("forces", ["-20,10", "20,-0.5"])
def test_a_negative_cable_force_is_refused(forces: str) -> None:
    result = runner.invoke(app, ["stiffness", "fig5", "--forces", forces])
    assert result.exit_code == 2
    assert result.stderr.strip().splitlines() == [
        f"error: --forces: cable forces pull: they must be >= 0 N, got {forces!r}"
    ]
