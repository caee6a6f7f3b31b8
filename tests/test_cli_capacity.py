"""CLI: ``tdesign capacity`` and ``tdesign workspace --wrench/--force-disc``, bad wrench sets included."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from tdesign.cli import app
from tdesign.digits import PRINTED_RTOL

runner = CliRunner()


def test_capacity_json_csv_and_plot(tmp_path: Path) -> None:
    js, csv, png = tmp_path / "c.json", tmp_path / "c.csv", tmp_path / "c.png"
    result = runner.invoke(app, ["capacity", "fig1a", "--grid", "120", "--json", str(js), "--csv", str(csv),
                                 "--plot", str(png)])
    assert result.exit_code == 0, result.output
    data = json.loads(js.read_text())
    assert data["grid"] == 120
    assert 0.0 < data["capacity_narrow_median"] <= data["capacity_narrow_max"] <= data["capacity_max"]
    assert data["capacity_median"] <= data["capacity_max"]
    frame = pd.read_csv(csv)
    assert list(frame.columns) == ["theta", "phi", "x", "y", "feasible", "narrow", "capacity"]
    assert len(frame) == 120 * 120
    assert (frame.loc[~frame["feasible"], "capacity"] == 0.0).all()
    inside = frame.loc[frame["feasible"], "capacity"]
    # the CSV prints the stable digits (tdesign.digits), the JSON every digit
    assert np.median(inside) == pytest.approx(data["capacity_median"], rel=PRINTED_RTOL)
    assert png.stat().st_size > 10_000


def test_workspace_with_a_zero_wrench_set_is_the_static_workspace(tmp_path: Path) -> None:
    for option in (["--wrench", "fx=0:0"], ["--force-disc", "0"]):
        js = tmp_path / "w.json"
        result = runner.invoke(app, ["workspace", "fig5", "--grid", "100", "--json", str(js), *option])
        assert result.exit_code == 0, result.output
        data = json.loads(js.read_text())
        assert data["wrench_feasible_fraction"] == data["joint_fraction"]
        assert data["wrench_cartesian_area_m2"] == pytest.approx(data["cartesian_area_m2"], rel=1e-12)


def test_the_wrench_narrow_fraction_is_counted_where_the_bands_are_resolved(tmp_path: Path) -> None:
    """On a coarse grid the narrow band has almost no cells of its own: the wrench-feasible
    narrow share is counted on the region grid, as the static narrow share is."""
    shares = {}
    for grid in ("60", "150"):
        js = tmp_path / f"w{grid}.json"
        result = runner.invoke(app, ["workspace", "fig5", "--grid", grid, "--json", str(js), "--force-disc", "0"])
        assert result.exit_code == 0, result.output
        data = json.loads(js.read_text())
        assert data["region_grid"] > int(grid)
        assert data["wrench_narrow_fraction"] == data["narrow_joint_fraction"]  # the zero set: the static one
        js = tmp_path / f"b{grid}.json"
        result = runner.invoke(app, ["workspace", "fig5", "--grid", grid, "--json", str(js),
                                     "--force-disc", "0.05"])
        assert result.exit_code == 0, result.output
        loaded = json.loads(js.read_text())
        assert 0.0 < loaded["wrench_narrow_fraction"] < loaded["narrow_joint_fraction"]
        shares[grid] = (loaded["region_grid"], loaded["wrench_narrow_fraction"])
    assert shares["60"] == shares["150"]  # the same region grid, the same share, whatever --grid


def test_workspace_with_a_box_shrinks_and_adds_a_csv_column(tmp_path: Path) -> None:
    js, csv, png = tmp_path / "w.json", tmp_path / "w.csv", tmp_path / "w.png"
    result = runner.invoke(app, ["workspace", "fig1a", "--grid", "100", "--wrench", "fx=-0.2:0.2,fy=-0.2:0.2",
                                 "--json", str(js), "--csv", str(csv), "--plot", str(png)])
    assert result.exit_code == 0, result.output
    data = json.loads(js.read_text())
    assert data["wrench_set"] == "fx=-0.2:0.2,fy=-0.2:0.2,mz=0:0"
    assert 0.0 < data["wrench_feasible_fraction"] < data["joint_fraction"]
    frame = pd.read_csv(csv)
    assert frame["wrench_feasible"].mean() == pytest.approx(data["wrench_feasible_fraction"], rel=1e-12)
    assert not (frame["wrench_feasible"] & ~frame["feasible"]).any()
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize(
    ("option", "named"),
    [(["--wrench", "fx=1:-1"], "fx"), (["--wrench", "fz=0:1"], "fz"), (["--force-disc", "-0.5"], "force-disc"),
     (["--force-disc", "abc"], "force-disc"), (["--wrench", "fx=0:1", "--force-disc", "1"], "wrench")],
)
def test_bad_wrench_sets_fail_in_one_line_before_any_work(tmp_path: Path, option: list[str], named: str) -> None:
    js = tmp_path / "w.json"
    result = runner.invoke(app, ["workspace", "fig1a", "--grid", "20000", "--json", str(js), *option])
    assert result.exit_code == 2
    lines = result.output.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith(f"error: {named}:")
    assert not js.exists()


def test_capacity_refuses_a_bad_method_before_work() -> None:
    result = runner.invoke(app, ["capacity", "fig1a", "--grid", "20000", "--method", "magic"])
    assert result.exit_code == 2
    assert result.output.strip().startswith("error: method:")
