"""CLI with a stack: designs, workspace, pose and evaluate; bad stack files and options."""

from __future__ import annotations

import doctest
import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

import tdesign.stack.jobs
from tdesign.cli import app
from tdesign.design import BUILTIN_DESIGNS
from tdesign.stack import BUILTIN_STACKS, Stack
from tdesign.stack.statics import stack_statics
from tdesign.stack.workspace import joint_workspace

runner = CliRunner()


def _error_line(result: object) -> str:
    text = result.output  # type: ignore[attr-defined]
    lines = [line for line in text.splitlines() if line.strip()]
    assert len(lines) == 1, text
    return lines[0]


def test_designs_lists_the_builtin_stacks_beside_the_designs() -> None:
    result = runner.invoke(app, ["designs"])
    assert result.exit_code == 0
    for name in [*BUILTIN_DESIGNS, *BUILTIN_STACKS]:
        assert name in result.output
    assert "N=3" in result.output


def test_workspace_of_a_stack_writes_the_documented_keys(tmp_path: Path) -> None:
    out = tmp_path / "w.json"
    plot = tmp_path / "w.png"
    result = runner.invoke(app, ["workspace", "s2", "--grid", "12", "--tip-cells", "30", "--tip-grid", "16",
                                 "--json", str(out), "--plot", str(plot)])
    assert result.exit_code == 0, result.output
    data = json.loads(out.read_text())
    assert data["n_modules"] == 2
    assert data["joint_fraction"] == joint_workspace(BUILTIN_STACKS["s2"], 12).joint_fraction
    assert data["tip_area_m2"] > 0
    assert [m["module"] for m in data["modules"]] == [1, 2]
    assert all(0 <= m["limited_fraction"] <= 1 for m in data["modules"])
    assert plot.stat().st_size > 1000


def test_workspace_of_a_one_module_stack_file_is_the_design(tmp_path: Path) -> None:
    path = tmp_path / "one.toml"
    path.write_text('[[module]]\nbase = "fig5"\n', encoding="utf-8")
    out = tmp_path / "w.json"
    result = runner.invoke(app, ["workspace", str(path), "--grid", "60", "--json", str(out)])
    assert result.exit_code == 0, result.output
    single = tmp_path / "d.json"
    assert runner.invoke(app, ["workspace", "fig5", "--grid", "60", "--json", str(single)]).exit_code == 0
    a, b = json.loads(out.read_text()), json.loads(single.read_text())
    assert a["joint_fraction"] == pytest.approx(b["joint_fraction"], rel=1e-12)
    assert a["tip_area_m2"] == pytest.approx(b["cartesian_area_m2"], rel=1e-12)


def test_pose_of_a_stack_takes_one_angle_per_module(tmp_path: Path) -> None:
    out = tmp_path / "p.json"
    result = runner.invoke(app, ["pose", "s2", "--theta", "0.1,0.2", "--phi", "-1.6,-pi/2", "--json", str(out)])
    assert result.exit_code == 0, result.output
    data = json.loads(out.read_text())
    expected = stack_statics(BUILTIN_STACKS["s2"], [0.1, 0.2], [-1.6, -1.5707963267948966])
    assert data["feasible"] == expected.feasible
    assert [m["tensions"]["t_left"] for m in data["modules"]] == pytest.approx(expected.tensions[:, 1], rel=1e-12)
    assert data["limiting_module"] == expected.limiting[0]
    bad = runner.invoke(app, ["pose", "s2", "--theta", "0.1", "--phi", "-1.6,-1.5"])
    assert bad.exit_code == 2
    assert "--theta" in _error_line(bad)


def test_evaluate_of_a_three_module_stack(tmp_path: Path) -> None:
    out = tmp_path / "e.json"
    result = runner.invoke(app, ["evaluate", "fig5-3", "--samples", "1024", "--scrambles", "3", "--json", str(out)])
    assert result.exit_code == 0, result.output
    data = json.loads(out.read_text())
    assert data["joint_method"] == "sobol"
    assert data["joint_fraction_ci_low"] <= data["joint_fraction"] <= data["joint_fraction_ci_high"]
    assert data["n_modules"] == 3
    assert data["height_m"] == pytest.approx(BUILTIN_STACKS["fig5-3"].height)


@pytest.mark.parametrize(("text", "field"), [
    ('[[module]]\nbase = "fig5"\n[[module]]\nbase = "fig5"\nl0 = -0.01\n', "module.2.l0"),
    ('[[module]]\nbase = "nope"\n', "module.1.base"),
    ('[[module]]\nbase = "fig5"\nmass = "heavy"\n', "module.1.mass"),
])
@pytest.mark.parametrize("command", [["workspace"], ["pose", "--theta", "0", "--phi", "0"], ["evaluate"]])
def test_bad_stack_file_is_one_line_naming_module_and_field(tmp_path: Path, text: str, field: str,
                                                            command: list[str]) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    result = runner.invoke(app, [command[0], str(path), *command[1:]])
    assert result.exit_code == 2, result.output
    line = _error_line(result)
    assert line.startswith("error:")
    assert field in line


def test_bad_override_and_sizes_are_refused_before_work(tmp_path: Path) -> None:
    result = runner.invoke(app, ["workspace", "s2", "--set", "module.3.l0=0.02"])
    assert result.exit_code == 2
    assert "module.3" in _error_line(result)
    result = runner.invoke(app, ["workspace", "s2", "--grid", "5000"])
    assert result.exit_code == 2
    assert "--grid" in _error_line(result)
    result = runner.invoke(app, ["workspace", "fig5-3", "--samples", "1000"])
    assert result.exit_code == 2
    assert "--samples" in _error_line(result)
    result = runner.invoke(app, ["workspace", "s2", "--wrench", "fx=0:1"])
    assert result.exit_code == 2
    assert "--wrench" in _error_line(result)
    result = runner.invoke(app, ["workspace", "fig5", "--samples", "1024"])
    assert result.exit_code == 2
    assert "only for a stack" in _error_line(result)
    out = tmp_path / "never.json"
    result = runner.invoke(app, ["workspace", "s2", "--grid", "5000", "--json", str(out)])
    assert not out.exists()


def test_api_examples_of_the_stack_jobs_run() -> None:
    failures, tried = doctest.testmod(tdesign.stack.jobs)
    assert tried > 0
    assert failures == 0
    assert isinstance(tdesign.stack.jobs.as_stack("s2"), Stack)
