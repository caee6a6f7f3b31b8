"""Output files people read with their own tools: plain CSV with a provenance sidecar, TOML.

Every CSV the CLI and the report pipelines write is read back with plain
``pandas.read_csv(path)``, ``polars.read_csv(path)`` and the :mod:`csv` module, to the
columns the producer means; each has ``PATH.meta.json`` beside it.
"""

from __future__ import annotations

import csv
import json
import subprocess
import sys
import tomllib
from pathlib import Path

import pandas as pd
import polars as pl
import pytest
from typer.testing import CliRunner

from tdesign.cli import app
from tdesign.design import BUILTIN_DESIGNS
from tdesign.io import meta_path, provenance, read_meta, read_table, write_csv
from tdesign.optimise import design_toml

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()

SWEEP = """
base = "fig5"
grid = 40
metrics = ["workspace"]
congruent = true
[params]
l0 = [0.01, 0.02]
"""

OPTIMISE = """
base = "fig5"
grid = 600
objective = "joint_fraction"
congruent = true
seed = 3
[params]
l0 = { min = 0.008, max = 0.012 }
[search]
popsize = 2
maxiter = 1
polish = false
"""


def check_plain_csv(path: Path, must_have: set[str], rows: int | None = None) -> pd.DataFrame:
    """Read ``path`` three ways; same header, same number of rows, the expected columns."""
    frame = pd.read_csv(path)
    assert must_have <= set(frame.columns), sorted(must_have - set(frame.columns))
    assert not any(str(c).startswith("Unnamed") for c in frame.columns)
    with path.open(newline="", encoding="utf-8") as fh:
        table = list(csv.reader(fh))
    assert table[0] == list(frame.columns)
    assert all(len(row) == len(table[0]) for row in table)
    polars_frame = pl.read_csv(path)
    assert polars_frame.columns == list(frame.columns)
    assert polars_frame.height == len(frame) == len(table) - 1
    if rows is not None:
        assert len(frame) == rows
    meta = read_meta(path)
    assert meta["tdesign_version"]
    assert "command" in meta
    return frame


def test_write_csv_is_plain_with_a_sidecar(tmp_path: Path) -> None:
    out = tmp_path / "t.csv"
    frame = pd.DataFrame({"name": ["a,b", 'say "hi"', "# not a comment"], "x": [1.5, 2.0, 1e-13],
                          "ok": [True, False, True]})
    write_csv(out, frame, provenance(BUILTIN_DESIGNS["fig5"], "test", grid=3))
    assert out.read_text(encoding="utf-8").splitlines()[0] == "name,x,ok"
    back = check_plain_csv(out, {"name", "x", "ok"}, rows=3)
    assert list(back["name"]) == ["a,b", 'say "hi"', "# not a comment"]
    assert back["ok"].dtype == bool
    assert pl.read_csv(out)["ok"].dtype == pl.Boolean
    meta = json.loads(meta_path(out).read_text(encoding="utf-8"))
    assert meta["design"]["name"] == "fig5"
    assert meta["method"] == "test"
    assert meta["grid"] == 3


def test_an_empty_table_still_has_its_header(tmp_path: Path) -> None:
    out = tmp_path / "empty.csv"
    write_csv(out, pd.DataFrame([]), columns=["a", "b"])
    assert out.read_text(encoding="utf-8") == "a,b\n"
    check_plain_csv(out, {"a", "b"}, rows=0)
    with pytest.raises(ValueError, match="header"):
        write_csv(tmp_path / "none.csv", pd.DataFrame([]))
    assert not (tmp_path / "none.csv").exists()


def test_design_toml_parses_for_any_name(tmp_path: Path) -> None:
    name = 'odd "name" \U0001f600 with\nnewline \\ and # hash'
    design = BUILTIN_DESIGNS["fig5"].replace(name=name, l0=0.1 + 0.2)
    text = design_toml(design, ["first line\nsecond line"])
    assert text.startswith("# first line\n# second line\n")
    assert tomllib.loads(text) == design.to_dict()


def test_every_cli_csv_reads_with_plain_pandas(tmp_path: Path) -> None:
    (tmp_path / "s.toml").write_text(SWEEP, encoding="utf-8")
    (tmp_path / "o.toml").write_text(OPTIMISE, encoding="utf-8")
    runs = {
        "workspace.csv": (["workspace", "fig5", "--grid", "20"],
                          {"theta", "phi", "x", "y", "t_central", "t_left", "t_right", "feasible", "region"}),
        "curves.csv": (["curves", "fig5", "--resolution", "64"],
                       {"kind", "curve", "bounds_workspace", "point", "theta", "phi", "x", "y"}),
        "stiffness.csv": (["stiffness", "fig5", "--forces", "20,10"],
                          {"t_left", "t_right", "region", "stable", "x", "y", "k1", "k2", "k3", "admissible"}),
    }
    for name, (args, columns) in runs.items():
        out = tmp_path / name
        result = runner.invoke(app, [*args, "--csv", str(out)])
        assert result.exit_code == 0, result.output
        frame = check_plain_csv(out, columns)
        assert len(frame) > 0
    sweep = tmp_path / "sweep.csv"
    result = runner.invoke(app, ["sweep", str(tmp_path / "s.toml"), "--out", str(sweep), "--workers", "1"])
    assert result.exit_code == 0, result.output
    frame = check_plain_csv(sweep, {"index", "l0", "b1", "joint_fraction", "error"}, rows=2)
    assert frame["l0"].tolist() == [0.01, 0.02]
    history = tmp_path / "history.csv"
    result = runner.invoke(app, ["optimise", str(tmp_path / "o.toml"), "--out", str(tmp_path / "best.toml"),
                                 "--history", str(history), "--workers", "1"])
    assert result.exit_code == 0, result.output
    check_plain_csv(history, {"l0", "objective", "feasible", "joint_fraction"})
    assert tomllib.loads((tmp_path / "best.toml").read_text(encoding="utf-8"))["b0"] == 0.08


PIPELINES = {
    "section5_stiffness": (["--out", "{d}/t.csv"], "t.csv",
                           {"t_left", "t_right", "source", "quantity", "reference", "computed", "pass"}),
    "workspace_metrics": (["--grid", "60", "--out", "{d}/t.csv"], "t.csv",
                          {"design", "grid", "joint_fraction", "narrow_joint_fraction"}),
    "polynomials": (["--out", "{d}/t.csv"], "t.csv", {"design", "curve", "factor_degrees", "degree"}),
    "reproduction": (["--grid", "400", "--resolution", "360", "--out", "{d}/t.csv"], "t.csv",
                     {"section", "quantity", "paper", "ours", "tolerance", "pass"}),
    "modulation": (["--grid", "40", "--out-dir", "{d}", "--table", "{d}/t.csv"], "t.csv",
                   {"design", "status", "f_lo", "f_max", "modulation_range"}),
    "optimise": (["--spec", "{d}/o.toml", "--workers", "1", "--best", "{d}/t.csv", "--design", "{d}/o_best.toml",
                  "--history", "{d}/h.csv", "--front", "{d}/f.csv", "--analysis", "{d}/a.csv",
                  "--out-dir", "{d}"], "t.csv", {"metric", "fig5", "optimum"}),
    "bench": (["--poses", "20", "--fast-poses", "2000", "--grid", "40", "--capacity-grid", "60",
               "--robustness-samples", "0", "--memory-grids", "200", "--no-optimise", "--cli-repeat", "1",
               "--eval-turns", "0", "--stack-work", "3e7", "--out", "{d}/t.csv"],
              "t.csv",
              {"case", "poses", "seconds", "poses_per_second", "note"}),
}


@pytest.mark.parametrize("script", sorted(PIPELINES))
def test_every_report_csv_reads_with_plain_pandas(script: str, tmp_path: Path) -> None:
    args, name, columns = PIPELINES[script]
    (tmp_path / "o.toml").write_text(OPTIMISE, encoding="utf-8")
    argv = [a.format(d=tmp_path) for a in args]
    proc = subprocess.run([sys.executable, str(ROOT / "pipelines" / f"{script}.py"), *argv], cwd=ROOT,
                          capture_output=True, text=True, timeout=600, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    frame = check_plain_csv(tmp_path / name, columns)
    assert len(frame) > 0
    if script == "optimise":
        check_plain_csv(tmp_path / "h.csv", {"l0", "objective", "feasible"})
    assert read_meta(tmp_path / name)["command"].startswith(f"{script}.py ")


def test_read_table_takes_both_the_plain_and_the_older_commented_format(tmp_path: Path) -> None:
    new = tmp_path / "new.csv"
    write_csv(new, pd.DataFrame({"a": [1, 2], "b": ["x", "y"]}), {"method": "m", "grid": 4})
    frame, meta = read_table(new)
    assert list(frame.columns) == ["a", "b"]
    assert meta["method"] == "m"
    assert meta["grid"] == 4
    old = tmp_path / "old.csv"
    old.write_text('# tdesign_version: 0.1.0\n# spec: {"seed": 1}\n# method: by hand\na,b\n1,x\n2,y\n',
                   encoding="utf-8")
    frame, meta = read_table(old)
    assert list(frame.columns) == ["a", "b"]
    assert len(frame) == 2
    assert meta == {"tdesign_version": "0.1.0", "spec": {"seed": 1}, "method": "by hand"}
