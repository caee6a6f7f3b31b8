"""The ``optimise`` command, through typer's CliRunner."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from tdesign.cli import app

runner = CliRunner()

SMALL = """\
base = "fig5"
grid = 600
congruent = true
min_narrow_theta_span = 1.5
seed = 5

[params]
b0 = { min = 0.04, max = 0.12 }
h0 = { min = 0.03, max = 0.09 }
l0 = { min = 0.005, max = 0.03 }

[search]
popsize = 2
maxiter = 2
polish_maxfev = 6
"""


def _spec(tmp_path: Path, text: str, name: str = "spec.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_optimum_beats_fig5_when_re_evaluated(tmp_path: Path) -> None:
    spec = _spec(tmp_path, SMALL)
    best, hist, fig = tmp_path / "best.toml", tmp_path / "h.csv", tmp_path / "o.png"
    args = ["optimise", str(spec), "--out", str(best), "--history", str(hist), "--plot", str(fig),
            "--workers", "1"]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "modulation_range" in result.output
    assert "evals" in result.stderr  # progress, one line per generation
    history = pd.read_csv(hist, comment="#")
    assert len(history) >= 12
    assert {"b0", "h0", "l0", "objective", "feasible", "modulation_range"} <= set(history.columns)
    assert fig.stat().st_size > 10_000
    m = {}
    for design in (str(best), "fig5"):
        out = tmp_path / f"{Path(design).stem}.json"
        ev = runner.invoke(app, ["evaluate", design, "--grid", "600", "--json", str(out)])
        assert ev.exit_code == 0, ev.output
        record = json.loads(out.read_text(encoding="utf-8"))
        assert record["modulation_status"] == "ok"
        m[design] = record
    opt, fig5 = m[str(best)], m["fig5"]
    assert opt["modulation_range"] > fig5["modulation_range"]
    assert opt["narrow_theta_span"] >= 1.5
    assert opt["design"]["b1"] == opt["design"]["b0"]
    assert float(history["modulation_range"].max()) == pytest.approx(opt["modulation_range"], rel=1e-10)


@pytest.mark.parametrize(
    ("text", "field"),
    [
        (SMALL + "colour = 3\n", "colour"),
        (SMALL.replace('min_narrow_theta_span = 1.5', 'objective = "speed"'), "objective"),
        (SMALL.replace("b0 = { min = 0.04, max = 0.12 }", "b0 = { min = 0.2, max = 0.12 }"),
         "params.b0"),
        (SMALL.replace("l0 = {", "mass = {"), "params.mass"),
        (SMALL.replace("grid = 600", "grid = = 600"), "spec.toml"),
        (SMALL.replace("popsize = 2", "popsize = 2\nspeed = 1"), "search.speed"),
    ],
)
def test_bad_spec_exits_2_naming_the_field(tmp_path: Path, text: str, field: str) -> None:
    spec = _spec(tmp_path, text)
    result = runner.invoke(app, ["optimise", str(spec), "--out", str(tmp_path / "b.toml")])
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1
    assert field in lines[0]
    assert "Traceback" not in result.output
    assert not (tmp_path / "b.toml").exists()


def test_missing_spec_file_exits_2(tmp_path: Path) -> None:
    result = runner.invoke(app, ["optimise", str(tmp_path / "none.toml")])
    assert result.exit_code == 2
    assert "none.toml" in result.output


@pytest.mark.parametrize(("option", "value"), [("--workers", "0"), ("--seed", "-1")])
def test_bad_options_exit_2(tmp_path: Path, option: str, value: str) -> None:
    spec = _spec(tmp_path, SMALL)
    result = runner.invoke(app, ["optimise", str(spec), option, value])
    assert result.exit_code == 2
    assert option in result.output
