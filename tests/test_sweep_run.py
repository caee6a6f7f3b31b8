"""The sweep journal on resume: a row it cannot trust (NaN, an overflow such as 1e400, a
missing or unknown key, a point that is not the plan's, a row of another run, a row re-signed
by hand) is reported and computed again, and the resumed CSV is the uninterrupted one."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tdesign.cli import app
from tdesign.design import load_design
from tdesign.sweep import parse_spec, plan
from tdesign.sweep_run import journal_path, read_journal, row_digest, run_sweep

runner = CliRunner()
SPEC = 'base = "fig5"\ngrid = 24\nmetrics = ["workspace"]\n[params]\nl0 = {min = 0.008, max = 0.014, num = 8}\n'
OTHER = SPEC.replace("num = 8", "num = 9")


def _plan(text: str = SPEC) -> object:
    return plan(parse_spec(text), load_design("fig5"))


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> bytes:
    out = tmp_path_factory.mktemp("ref") / "ref.csv"
    run_sweep(_plan(), out, workers=1)  # type: ignore[arg-type]
    return out.read_bytes()


def _journal(out: Path, text: str = SPEC, rows: int = 6) -> Path:
    """A journal of the first ``rows`` designs, as an interrupted run leaves it."""

    def stop(done: int, total: int) -> None:
        if done >= rows:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(_plan(text), out, workers=1, progress=stop)  # type: ignore[arg-type]
    return journal_path(out)


def _resume(spec: Path, out: Path) -> str:
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(out), "--workers", "1", "--resume", "--quiet"])
    assert res.exit_code == 0, res.output
    assert "internal error" not in res.output
    return res.stderr


def _edit(journal: Path, line: int, text: str) -> None:
    lines = journal.read_text(encoding="utf-8").splitlines(keepends=True)
    lines[line - 1] = text + "\n"
    journal.write_text("".join(lines), encoding="utf-8")


def _key(journal: Path) -> str:
    return str(json.loads(journal.read_text(encoding="utf-8").splitlines()[0])["sha256"])


def _signed(row: dict[str, object], key: str = "") -> str:
    return json.dumps({**row, "sha": row_digest(row, key)}, separators=(",", ":"))


@pytest.mark.parametrize("value", ["NaN", "Infinity", "1e400", "-1e400"])
def test_a_row_edited_to_a_non_finite_value_is_computed_again(
    tmp_path: Path, reference: bytes, value: str
) -> None:
    spec, out = tmp_path / "s.toml", tmp_path / "s.csv"
    spec.write_text(SPEC, encoding="utf-8")
    journal = _journal(out)
    line = journal.read_text(encoding="utf-8").splitlines()[2]
    edited = re.sub(r'"joint_fraction":[-+0-9.eE]+', f'"joint_fraction":{value}', line)
    assert edited != line
    _edit(journal, 3, edited)
    assert read_journal(journal).rejected == [3]
    err = _resume(spec, out)
    assert "1 row(s) corrupt or edited (line 3)" in err
    assert out.read_bytes() == reference


@pytest.mark.parametrize("keyed", [False, True])
def test_a_re_signed_row_that_misses_its_metrics_is_computed_again(
    tmp_path: Path, reference: bytes, keyed: bool
) -> None:
    spec, out = tmp_path / "s.toml", tmp_path / "s.csv"
    spec.write_text(SPEC, encoding="utf-8")
    journal = _journal(out)
    key = _key(journal) if keyed else ""
    _edit(journal, 2, _signed({"index": 0}, key))
    _edit(journal, 4, _signed({"index": 2, "l0": 0.5, "error": ""}, key))
    assert read_journal(journal).rejected == [2, 4]
    _resume(spec, out)
    assert out.read_bytes() == reference


def test_a_whole_row_re_signed_without_the_runs_key_is_computed_again(tmp_path: Path, reference: bytes) -> None:
    spec, out = tmp_path / "s.toml", tmp_path / "s.csv"
    spec.write_text(SPEC, encoding="utf-8")
    journal = _journal(out)
    row = json.loads(journal.read_text(encoding="utf-8").splitlines()[1])
    row.pop("sha")
    row["joint_fraction"] = 0.5  # a hand edit, signed with the plain (unkeyed) checksum
    _edit(journal, 2, _signed(row))
    assert read_journal(journal).rejected == [2]
    _resume(spec, out)
    assert out.read_bytes() == reference


def test_a_row_of_another_run_is_computed_again(tmp_path: Path, reference: bytes) -> None:
    spec, out = tmp_path / "s.toml", tmp_path / "s.csv"
    spec.write_text(SPEC, encoding="utf-8")
    journal = _journal(out)
    other = _journal(tmp_path / "o.csv", OTHER)
    foreign = other.read_text(encoding="utf-8").splitlines()[3]  # index 2 of a 9-point plan
    assert json.loads(foreign)["index"] == 2
    _edit(journal, 4, foreign)
    assert read_journal(journal).rejected == [4]
    _resume(spec, out)
    assert out.read_bytes() == reference


def test_a_signed_row_whose_point_is_not_the_plans_is_rejected_with_the_plan(tmp_path: Path) -> None:
    out = tmp_path / "s.csv"
    journal = _journal(out)
    row = json.loads(journal.read_text(encoding="utf-8").splitlines()[1])
    row.pop("sha")
    row["l0"] = 0.0125
    _edit(journal, 2, _signed(row, _key(journal)))
    assert read_journal(journal).rejected == []  # content whole, signature right ...
    assert read_journal(journal, _plan()).rejected == [2]  # ... but not this plan's point  # type: ignore[arg-type]


def test_row_digest_is_keyed_to_the_run() -> None:
    row = {"index": 3, "l0": 0.01, "joint_fraction": 0.25, "error": ""}
    assert row_digest(row, "a") == row_digest(dict(reversed(list(row.items()))), "a")
    assert row_digest(row, "a") != row_digest(row, "b")
    assert row_digest(row, "a") != row_digest(row)
