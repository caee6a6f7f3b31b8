"""The ``optimise`` command, through typer's CliRunner."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from tdesign.cli import app
from tdesign.sweep_run import JOURNAL_FORMAT

runner = CliRunner()

SMALL = """\
base = "fig5"
grid = 600
congruent = true
seed = 5

[envelope]
height = 0.13

[params]
b0 = { min = 0.06, max = 0.08 }
l0 = { min = 0.008, max = 0.03 }

[constraints]
narrow_theta_span_min = 1.5

[search]
popsize = 2
maxiter = 1
polish_maxfev = 4
"""


def _spec(tmp_path: Path, text: str, name: str = "spec.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_optimum_meets_its_spec_and_beats_fig5_when_re_evaluated(tmp_path: Path) -> None:
    spec = _spec(tmp_path, SMALL)
    best, hist, fig, js = (tmp_path / n for n in ("best.toml", "h.csv", "o.png", "r.json"))
    args = ["optimise", str(spec), "--out", str(best), "--history", str(hist), "--plot", str(fig),
            "--json", str(js), "--workers", "1"]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "modulation_range" in result.output
    assert "active set" in result.output
    assert "sensitivity d ln m / d ln p" in result.output
    assert result.stderr == ""  # no progress when stderr is not a terminal
    history = pd.read_csv(hist)
    assert len(history) >= 8
    assert {"b0", "h0", "l0", "objective", "feasible", "modulation_range"} <= set(history.columns)
    assert fig.stat().st_size > 10_000
    summary = json.loads(js.read_text(encoding="utf-8"))
    assert summary["sensitivity_step"] == 0.01
    assert set(summary["sensitivity"]) == {"b0", "l0"}
    assert isinstance(summary["pinned_to_bounds"], list)
    if summary["pinned_to_bounds"]:
        assert "pinned to bounds" in result.output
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
    d = opt["design"]
    assert d["b1"] == d["b0"]
    assert d["h0"] + d["l0"] + d["h1"] == pytest.approx(0.13, rel=1e-14)
    assert float(history["modulation_range"].max()) == pytest.approx(opt["modulation_range"], rel=1e-10)


def test_no_feasible_design_exits_3_with_the_least_violating_design(tmp_path: Path) -> None:
    text = SMALL.replace("narrow_theta_span_min = 1.5", "narrow_theta_span_min = 6.2").replace(
        "polish_maxfev = 4", "polish = false")
    spec = _spec(tmp_path, text)
    best = tmp_path / "b.toml"
    result = runner.invoke(app, ["optimise", str(spec), "--out", str(best), "--workers", "1",
                                 "--quiet"])
    assert result.exit_code == 3, result.output
    assert "no feasible design found" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert "Traceback" not in result.output
    assert best.is_file()


@pytest.mark.parametrize(
    ("text", "field"),
    [
        (SMALL + "colour = 3\n", "colour"),
        (SMALL.replace("seed = 5", 'objective = "speed"'), "objective"),
        (SMALL.replace("b0 = { min = 0.06, max = 0.08 }", "b0 = { min = 0.2, max = 0.12 }"),
         "params.b0"),
        (SMALL.replace("l0 = {", "mass = {"), "params.mass"),
        (SMALL.replace("narrow_theta_span_min", "stiffness_min"), "constraints.stiffness_min"),
        (SMALL.replace("height = 0.13", "height = 0.005"), "envelope.height"),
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


def test_front_without_pareto_exits_2(tmp_path: Path) -> None:
    spec = _spec(tmp_path, SMALL)
    result = runner.invoke(app, ["optimise", str(spec), "--front", str(tmp_path / "f.csv")])
    assert result.exit_code == 2
    assert "--front" in result.output
    assert not (tmp_path / "f.csv").exists()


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


def test_an_interrupted_run_resumes_from_its_journal_to_the_same_answer(tmp_path: Path) -> None:
    spec = _spec(tmp_path, SMALL.replace("polish_maxfev = 4", "polish_maxfev = 4\nrefine_rounds = 0"))
    full, again = tmp_path / "full.toml", tmp_path / "again.toml"
    args = ["optimise", str(spec), "--workers", "1", "--quiet"]
    first = runner.invoke(app, [*args, "--out", str(full)])
    assert first.exit_code == 0, first.output
    assert not (tmp_path / "full.toml.journal").exists()  # removed once the outputs are written
    # a journal cut after its fifth evaluation, with a torn last line, as a killed run leaves it
    from tdesign.design import BUILTIN_DESIGNS
    from tdesign.optimise import optimise, parse_spec
    from tdesign.optimise.journal import EvaluationJournal, run_digest

    parsed = parse_spec(spec.read_text(encoding="utf-8"))
    base = BUILTIN_DESIGNS["fig5"]
    journal_file = tmp_path / "again.toml.journal"
    journal = EvaluationJournal(journal_file, run_digest(parsed.digest(), parsed.seed, base.to_dict()))
    whole = optimise(parsed, base, journal=journal, sensitivity=False)
    journal.close()
    lines = journal_file.read_text(encoding="utf-8").splitlines(keepends=True)
    journal_file.write_text("".join(lines[:6]) + lines[6][:20], encoding="utf-8")
    refused = runner.invoke(app, [*args, "--out", str(again)])
    assert refused.exit_code == 2
    assert "--resume" in refused.output
    resumed = runner.invoke(app, [*args, "--out", str(again), "--resume"])
    assert resumed.exit_code == 0, resumed.output
    assert "resumed: 5 evaluations taken from the journal" in resumed.output
    assert again.read_text(encoding="utf-8").split("\n", 2)[2] == full.read_text(encoding="utf-8").split("\n", 2)[2]
    assert len(whole.history) > 5


def test_a_journal_of_another_run_is_refused(tmp_path: Path) -> None:
    spec = _spec(tmp_path, SMALL)
    out = tmp_path / "best.toml"
    (tmp_path / "best.toml.journal").write_text(
        json.dumps({"format": JOURNAL_FORMAT, "sha256": "abc"}) + "\n", encoding="utf-8")
    result = runner.invoke(app, ["optimise", str(spec), "--out", str(out), "--resume", "--quiet"])
    assert result.exit_code == 2
    assert "the run changed since this journal was written" in result.output


def test_an_evaluation_journal_reuses_only_whole_rows_signed_for_its_run(tmp_path: Path) -> None:
    from tdesign.optimise.journal import EvaluationJournal, _line
    from tdesign.optimise.problem import Evaluation

    path = tmp_path / "o.toml.journal"
    journal = EvaluationJournal(path, "run-a")
    journal.record(0, Evaluation((0.1, 0.2), 3.5, True, 0.0, {"modulation_range": 3.5, "status": "ok"}))
    journal.close()
    good = {"index": 1, "x": [0.3], "objective": 1.0, "feasible": True, "violation": 0.0, "metrics": {}}
    with path.open("a", encoding="utf-8") as fh:
        fh.write(_line(good, "run-b"))  # signed for another run
        fh.write(_line({**good, "index": 2, "metrics": {"m": None}}, "run-a"))  # not a plain value
        fh.write(_line({**good, "index": 3, "extra": 1}, "run-a"))  # an unknown key
    again = EvaluationJournal(path, "run-a", resume=True)
    again.close()
    assert sorted(again.rows) == [0]
    assert again.lookup(0, (0.1, 0.2)) is not None
    assert again.lookup(0, (0.1, 0.25)) is None  # another point at that index is computed
