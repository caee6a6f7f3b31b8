"""``tdesign robustness`` end to end: zero tolerances, agreement with a plain sweep, kill -9 and
resume, failed samples, refusals before any work, the figure."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from tdesign.cli import app
from tdesign.design import BUILTIN_DESIGNS
from tdesign.robustness import RobustnessSpec, apply_cli, robustness_plan, summarize_study
from tdesign.sweep_run import journal_path, read_journal

runner = CliRunner()
ROOT = Path(__file__).resolve().parents[1]


def _run(*args: str) -> tuple[int, str]:
    res = runner.invoke(app, ["robustness", *args])
    return res.exit_code, res.output


def test_zero_tolerances_give_the_nominal_metrics_in_every_row(tmp_path: Path) -> None:
    out, js = tmp_path / "r.csv", tmp_path / "r.json"
    code, text = _run("fig5", "--tol", "l0=0", "--tol", "b1=0", "--tol", "mass=sigma:0",
                      "--samples", "3", "--grid", "40", "--workers", "1", "--quiet",
                      "--out", str(out), "--json", str(js))
    assert code == 0, text
    summary = json.loads(js.read_text(encoding="utf-8"))
    nominal = summary["nominal_record"]
    assert nominal["modulation_status"] == "ok"
    frame = pd.read_csv(out, keep_default_na=False, dtype=str)
    assert len(frame) == 3
    for _, row in frame.iterrows():
        assert row["error"] == ""
        for key, value in nominal.items():
            # the CSV holds 12 significant digits of the very same number
            expected = f"{value:.12g}" if isinstance(value, float) else str(value)
            assert row[key] == expected, key
    m = summary["statistics"]["modulation_range"]
    assert m["p5"] == m["p50"] == m["p95"] == float(f"{nominal['modulation_range']:.12g}")
    assert summary["probabilities"] == {"narrow_region": 1.0, "modulation_ok": 1.0, "keep": 1.0}
    assert summary["most_influential"] == {"narrow_region": None, "modulation_range": None}


def test_p50_agrees_with_a_plain_sweep_of_the_same_designs(tmp_path: Path) -> None:
    args = ["--samples", "8", "--grid", "60", "--metrics", "workspace", "--seed", "5"]
    out, js = tmp_path / "r.csv", tmp_path / "r.json"
    code, text = _run("fig5", "--tol", "l0=2e-3", *args, "--workers", "1", "--quiet",
                      "--out", str(out), "--json", str(js))
    assert code == 0, text
    spec = apply_cli(RobustnessSpec(), ["l0=2e-3"], samples=8, grid=60, metrics=("workspace",), seed=5)
    values = ",".join(repr(p["l0"]) for p in robustness_plan(spec, BUILTIN_DESIGNS["fig5"]).points)
    swept = tmp_path / "s.csv"
    res = runner.invoke(app, ["sweep", "--base", "fig5", "--param", f"l0={values}", "--grid", "60",
                              "--metrics", "workspace", "--workers", "1", "--quiet", "--out", str(swept)])
    assert res.exit_code == 0, res.output
    sweep = pd.read_csv(swept)
    summary = json.loads(js.read_text(encoding="utf-8"))["statistics"]
    varying = [k for k in summary if sweep[k].nunique() > 1]
    assert "joint_fraction" in varying
    for key, stats in summary.items():
        assert stats["p50"] == pytest.approx(float(np.median(sweep[key])), rel=1e-12, abs=0.0), key
        assert stats["p95"] == pytest.approx(float(np.percentile(sweep[key], 95)), rel=1e-12, abs=0.0)
    # the same designs: the same plan digest, hence the same table
    assert out.read_bytes() == swept.read_bytes()


def test_a_sample_that_is_an_invalid_design_is_a_failed_row(tmp_path: Path) -> None:
    out, js = tmp_path / "r.csv", tmp_path / "r.json"
    # a normal tolerance reaches past l0 = 0 (one sigma below: 16 %, at least one of 8 Sobol points)
    code, text = _run("fig5", "--tol", "l0=sigma:0.01", "--samples", "8", "--grid", "40", "--metrics",
                      "workspace", "--workers", "1", "--quiet", "--out", str(out), "--json", str(js))
    assert code == 0, text
    frame = pd.read_csv(out, keep_default_na=False)
    bad = frame["l0"] <= 0.0
    assert 0 < bad.sum() < 8
    assert (frame.loc[bad, "error"].str.contains("l0: must be positive")).all()
    assert (frame.loc[~bad, "error"] == "").all()
    summary = json.loads(js.read_text(encoding="utf-8"))
    assert summary["failed"] == int(bad.sum())
    narrow = frame.loc[~bad, "narrow_joint_fraction"].astype(float) > 0
    assert summary["probabilities"]["narrow_region"] == pytest.approx(narrow.sum() / 8, abs=1e-15)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--tol", "foo=1e-4"], "--tol foo: unknown design field"),
        (["--tol", "l0=-1e-4"], "--tol l0: must be non-negative"),
        ([], "tolerance: no tolerance given"),
        (["--tol", "l0=1e-4", "--samples", "0"], "--samples: must be at least 1"),
        (["--tol", "l0=1e-4", "--keep", "2"], "--keep: must be in (0, 1]"),
        (["--tol", "l0=1e-4", "--metrics", "speed"], "unknown metric group"),
        (["--tol", "l0=1e-4", "--plot", "x.svg"], "--plot: must end in .png or .pdf"),
        (["--spec", "missing.toml"], "no such specification file"),
    ],
)
def test_bad_input_is_one_line_and_exit_2_before_any_work(
    tmp_path: Path, args: list[str], needle: str
) -> None:
    out = tmp_path / "r.csv"
    code, text = _run("fig5", *args, "--out", str(out))
    assert code == 2
    assert needle in text
    assert len(text.strip().splitlines()) == 1
    assert not out.exists()
    assert not journal_path(out).exists()


def test_spec_file_tolerance_table_and_cli_replacement(tmp_path: Path) -> None:
    spec = tmp_path / "t.toml"
    spec.write_text('samples = 2\ngrid = 40\nmetrics = ["workspace"]\n[tolerance]\n'
                    'l0 = 1e-4\nmass = {sigma = 2e-3}\n', encoding="utf-8")
    out, js = tmp_path / "r.csv", tmp_path / "r.json"
    code, text = _run("fig5", "--spec", str(spec), "--tol", "l0=0", "--workers", "1", "--quiet",
                      "--out", str(out), "--json", str(js))
    assert code == 0, text
    summary = json.loads(js.read_text(encoding="utf-8"))
    assert summary["tolerance"] == {"l0": {"distribution": "uniform", "halfwidth": 0.0},
                                    "mass": {"distribution": "normal", "sigma": 0.002}}
    frame = pd.read_csv(out)
    assert list(frame.columns[:3]) == ["index", "l0", "mass"]
    assert (frame["l0"] == 0.01).all()
    assert frame["mass"].nunique() == 2


def test_figure_histograms_hold_every_sample_that_did_not_fail() -> None:
    from tdesign.plots.robustness import plot_robustness

    spec = RobustnessSpec(tolerances=apply_cli(RobustnessSpec(), ["l0=1e-3", "b0=1e-3"]).tolerances,
                          metrics=("workspace",))
    rng = np.random.default_rng(0)
    frame = pd.DataFrame({"index": range(20), "l0": rng.uniform(size=20), "b0": rng.uniform(size=20),
                          "error": [""] * 19 + ["l0: must be positive"]})
    from tdesign.metrics import WORKSPACE_KEYS

    for key in WORKSPACE_KEYS:
        frame[key] = [*rng.uniform(size=19).tolist(), ""]
    frame["narrow_joint_fraction"] = [*(frame["l0"][:19] * 3).tolist(), ""]
    nominal = dict.fromkeys(WORKSPACE_KEYS, 0.5)
    summary = summarize_study(spec, nominal, {c: frame[c].tolist() for c in frame.columns})
    fig = plot_robustness(frame, summary, ("l0", "b0"))
    hist_axes = fig.axes[:-1]
    assert len(hist_axes) == 3  # narrow_joint_fraction, joint_fraction, cartesian_area_m2
    for ax in hist_axes:
        assert sum(p.get_height() for p in ax.patches) == 19
    bars = fig.axes[-1].patches
    heights = [b.get_height() for b in bars]
    first = summary["statistics"]["narrow_joint_fraction"]["first_order"]
    assert heights[:2] == [first["l0"], first["b0"]]
    assert first["l0"] > 0.9


def _cmd(out: Path, *extra: str, samples: int = 32) -> list[str]:
    return [sys.executable, "-m", "tdesign.cli", "robustness", "fig5", "--tol", "l0=1e-3",
            "--tol", "h1=1e-3", "--samples", str(samples), "--grid", "40", "--metrics", "workspace",
            "--out", str(out), "--quiet", *extra]


def test_kill_9_then_resume_gives_the_uninterrupted_file(tmp_path: Path) -> None:
    reference, ref_json = tmp_path / "ref.csv", tmp_path / "ref.json"
    res = runner.invoke(app, _cmd(reference, "--workers", "1", "--json", str(ref_json))[3:])
    assert res.exit_code == 0, res.output

    out, js = tmp_path / "r.csv", tmp_path / "r.json"
    journal = journal_path(out)
    proc = subprocess.Popen(_cmd(out, "--workers", "1"), cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120.0
    while not (journal.exists() and len(read_journal(journal).rows) >= 8):
        assert proc.poll() is None, "the study finished before it could be interrupted"
        assert time.monotonic() < deadline, "the journal never filled"
        time.sleep(0.01)
    proc.kill()
    proc.wait()
    assert proc.returncode == -signal.SIGKILL
    done = len(read_journal(journal).rows)
    assert 8 <= done < 32
    assert not out.exists()

    res = runner.invoke(app, _cmd(out, "--workers", "2", "--resume", "--json", str(js))[3:])
    assert res.exit_code == 0, res.output
    assert f"{done} from the journal" in res.output
    assert out.read_bytes() == reference.read_bytes()
    assert js.read_bytes() == ref_json.read_bytes()
    assert not journal.exists()


def test_sigterm_exits_143_and_the_study_resumes(tmp_path: Path) -> None:
    # 96 samples: on a quiet machine 32 could all be done between the 4th journal row and the signal
    reference = tmp_path / "ref.csv"
    res = runner.invoke(app, _cmd(reference, "--workers", "1", samples=96)[3:])
    assert res.exit_code == 0, res.output
    out = tmp_path / "r.csv"
    journal = journal_path(out)
    proc = subprocess.Popen(_cmd(out, "--workers", "1", samples=96), cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120.0
    while not (journal.exists() and len(read_journal(journal).rows) >= 4):
        assert proc.poll() is None, "the study finished before it could be interrupted"
        assert time.monotonic() < deadline, "the journal never filled"
        time.sleep(0.01)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    lines = err.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("terminated: "), err
    assert "--resume" in lines[0]
    res = runner.invoke(app, _cmd(out, "--workers", "1", "--resume", samples=96)[3:])
    assert res.exit_code == 0, res.output
    assert out.read_bytes() == reference.read_bytes()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--tol", "l0=1"], "--tol l0: the tolerance range +- 1 about 0.01 leaves the valid designs"),
        (["--tol", "t_min=150", "--tol", "t_max=60"], "--tol t_min: the tolerance range +- 150 about 0"),
        (["--tol", "l0=1e-4", "--samples", "10000000"], "--samples: 1e+07 samples exceed the limit of 1000000"),
        (["--tol", "l0=1e-4", "--workers", "0"], "--workers: must be at least 1"),
    ],
)
def test_tolerances_that_leave_the_valid_designs_and_oversized_studies_are_refused(
    tmp_path: Path, args: list[str], message: str
) -> None:
    out = tmp_path / "r.csv"
    res = runner.invoke(app, ["robustness", "fig5", *args, "--out", str(out), "--quiet"])
    assert res.exit_code == 2, res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert lines[0].startswith(f"error: {message}"), res.stderr
    assert list(tmp_path.iterdir()) == []
