"""CLI: designs, pose and workspace through CliRunner, bad input included."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from tdesign.cli import app

runner = CliRunner()


def test_designs_lists_both_builtins() -> None:
    result = runner.invoke(app, ["designs"])
    assert result.exit_code == 0
    assert "fig1a" in result.output
    assert "fig5" in result.output


def test_pose_at_the_singular_pose_reports_the_lp_witness(tmp_path: Path) -> None:
    out = tmp_path / "pose.json"
    result = runner.invoke(
        app, ["pose", "fig5", "--theta", "0", "--phi", str(-np.pi / 2), "--json", str(out)]
    )
    assert result.exit_code == 0, result.output
    data = json.loads(out.read_text())
    assert data["feasible"] is True
    assert data["singular"] is True
    assert data["region"] == "narrow"
    t = data["tensions"]
    np.testing.assert_allclose(t["t_left"], t["t_right"], rtol=0, atol=1e-6)
    np.testing.assert_allclose(t["t_left"], (t["t_central"] - 0.05 * 9.81) / 2, rtol=0, atol=1e-6)


def test_workspace_json_csv_and_plot(tmp_path: Path) -> None:
    js, csv, png = tmp_path / "s.json", tmp_path / "w.csv", tmp_path / "w.png"
    result = runner.invoke(
        app, ["workspace", "fig1a", "--grid", "80", "--json", str(js), "--csv", str(csv),
              "--plot", str(png)],
    )
    assert result.exit_code == 0, result.output
    data = json.loads(js.read_text())
    for key in ("design", "grid", "method", "joint_fraction", "joint_area_rad2",
                "narrow_joint_fraction", "cartesian_area_m2", "narrow_cartesian_area_m2",
                "components", "classify_seconds", "seconds"):
        assert key in data
    assert data["design"]["b0"] == 0.078
    assert data["grid"] == 80
    assert len(data["indeterminate_poses"]) == 8
    assert {"theta", "phi", "x", "y"} <= set(data["indeterminate_poses"][0])
    assert 0.0 <= data["narrow_antagonistic_share"] <= 1.0
    assert all(c["region"] in ("narrow", "suspended") for c in data["components"])
    comp = data["components"][0]
    assert {"area_rad2", "region", "theta_range", "phi_range"} <= set(comp)
    frame = pd.read_csv(csv, comment="#")
    assert list(frame.columns) == ["theta", "phi", "x", "y", "t_central", "t_left", "t_right",
                                   "feasible", "region", "antagonistic"]
    assert len(frame) == 80 * 80
    assert np.isfinite(frame[["t_central", "t_left", "t_right"]].to_numpy()).all()
    np.testing.assert_allclose(frame["feasible"].mean(), data["joint_fraction"], rtol=0, atol=1e-12)
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize(
    ("args", "field"),
    [
        (["workspace", "fig1a", "--set", "l0=-0.01"], "l0"),
        (["workspace", "fig1a", "--set", "t_min=5", "--set", "t_max=1"], "t_max"),
        (["workspace", "fig1a", "--set", "mass=-1"], "mass"),
        (["workspace", "fig1a", "--set", "width=3"], "width"),
        (["workspace", "fig1a", "--method", "magic"], "method"),
        (["pose", "nonexistent", "--theta", "0", "--phi", "0"], "design"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args: list[str], field: str) -> None:
    result = runner.invoke(app, args)
    assert result.exit_code == 2
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1
    assert field in lines[0]
    assert "Traceback" not in result.output


def test_bad_toml_is_refused(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("b0 = [\n")
    result = runner.invoke(app, ["workspace", str(bad)])
    assert result.exit_code == 2
    assert "bad TOML" in result.output


def test_failed_run_leaves_no_half_written_file(tmp_path: Path) -> None:
    target = tmp_path / "out.json"
    result = runner.invoke(app, ["workspace", "fig1a", "--set", "b0=0", "--json", str(target)])
    assert result.exit_code == 2
    assert not target.exists()
    assert list(tmp_path.iterdir()) == []
