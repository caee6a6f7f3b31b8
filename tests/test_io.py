"""The output layer: atomic regular files, modes, symlinks, special files, path checks."""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from tdesign.cli import app
from tdesign.errors import InputError
from tdesign.io import (
    NonFiniteOutputError,
    atomic_open,
    check_outputs,
    output_lock,
    write_csv,
    write_json,
)

runner = CliRunner()
ROOT = Path(__file__).resolve().parents[1]


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def test_new_file_gets_the_umask_mode_and_an_existing_file_keeps_its_own(tmp_path: Path) -> None:
    old = os.umask(0o027)
    try:
        write_json(tmp_path / "a.json", {"x": 1})
        assert _mode(tmp_path / "a.json") == 0o640
    finally:
        os.umask(old)
    b = tmp_path / "b.json"
    b.write_text("{}", encoding="utf-8")
    b.chmod(0o644)
    write_json(b, {"x": 2})
    assert _mode(b) == 0o644
    assert json.loads(b.read_text(encoding="utf-8")) == {"x": 2}
    b.chmod(0o600)
    write_json(b, {"x": 3})
    assert _mode(b) == 0o600
    assert _leftovers(tmp_path) == []


def test_a_symlink_is_followed_and_stays_a_link(tmp_path: Path) -> None:
    target = tmp_path / "real" / "t.json"
    target.parent.mkdir()
    target.write_text("old", encoding="utf-8")
    target.chmod(0o640)
    link = tmp_path / "link.json"
    link.symlink_to(target)
    write_json(link, {"x": 1})
    assert link.is_symlink()
    assert json.loads(target.read_text(encoding="utf-8")) == {"x": 1}
    assert _mode(target) == 0o640
    assert _leftovers(tmp_path) == []
    assert _leftovers(target.parent) == []


def test_a_fifo_is_written_in_place(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    reader = subprocess.Popen(["cat", str(fifo)], stdout=subprocess.PIPE)
    write_json(fifo, {"x": 1})
    out, _ = reader.communicate(timeout=30)
    assert json.loads(out) == {"x": 1}
    assert stat.S_ISFIFO(fifo.stat().st_mode)  # still a FIFO, not replaced by a file
    assert _leftovers(tmp_path) == []


def test_dev_null_stays_a_device() -> None:
    write_json("/dev/null", {"x": 1})
    assert stat.S_ISCHR(Path("/dev/null").stat().st_mode)


def test_dash_is_standard_output(capsys: pytest.CaptureFixture[str]) -> None:
    write_csv("-", pd.DataFrame({"a": [1, 2]}))
    assert capsys.readouterr().out == "a\n1\n2\n"


def test_an_error_midway_leaves_the_old_file_and_no_temp_file(tmp_path: Path) -> None:
    path = tmp_path / "keep.txt"
    path.write_text("precious", encoding="utf-8")
    def write_half() -> None:
        with atomic_open(path) as fh:
            fh.write("half")
            raise RuntimeError("midway")

    with pytest.raises(RuntimeError, match="midway"):
        write_half()
    assert path.read_text(encoding="utf-8") == "precious"
    assert _leftovers(tmp_path) == []


def test_non_finite_output_is_refused_and_nothing_written(tmp_path: Path) -> None:
    with pytest.raises(NonFiniteOutputError, match=r"\$\.a\[1\]"):
        write_json(tmp_path / "n.json", {"a": [1.0, float("nan")]})
    with pytest.raises(NonFiniteOutputError, match="column"):
        write_csv(tmp_path / "n.csv", pd.DataFrame({"column": [1.0, float("inf")]}))
    # rows of dicts where one row lacks a key: a NaN among text cells, not written as 'nan'
    with pytest.raises(NonFiniteOutputError, match="note"):
        write_csv(tmp_path / "n.csv", pd.DataFrame([{"case": "a", "note": ""}, {"case": "b"}]))
    assert list(tmp_path.iterdir()) == []


def test_os_errors_name_the_users_path_not_the_temp_file(tmp_path: Path) -> None:
    # ENOSPC while writing, as on a full disk: the error names the user's path
    def fill_up() -> None:
        with atomic_open(tmp_path / "x.txt") as fh:
            fh.write("a")
            raise OSError(28, "No space left on device", str(tmp_path / ".x.txt.abc.partial"))

    with pytest.raises(OSError, match="No space left") as info:
        fill_up()
    assert info.value.filename == str(tmp_path / "x.txt")
    assert _leftovers(tmp_path) == []
    # a folder where no file can be created
    with pytest.raises(OSError, match=r"\S") as info:
        write_json("/proc/self/x.json", {"a": 1})
    assert info.value.filename == "/proc/self/x.json"


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda d: d, "is a directory"),
        (lambda d: d / "missing" / "o.json", "no such folder"),
    ],
)
def test_check_outputs_refuses_bad_paths(tmp_path: Path, make: object, message: str) -> None:
    path = make(tmp_path)  # type: ignore[operator]
    with pytest.raises(InputError, match=message):
        check_outputs([("--json", path)])


def test_check_outputs_refuses_an_input_a_duplicate_and_a_bad_figure_suffix(tmp_path: Path) -> None:
    spec = tmp_path / "s.toml"
    spec.write_text("x = 1\n", encoding="utf-8")
    link = tmp_path / "l.toml"
    link.symlink_to(spec)
    with pytest.raises(InputError, match="is an input"):
        check_outputs([("--out", link)], [spec])
    with pytest.raises(InputError, match="also the --csv output"):
        check_outputs([("--csv", tmp_path / "a"), ("--json", tmp_path / "a")])
    with pytest.raises(InputError, match="a figure must end in"):
        check_outputs([("--plot", tmp_path / "out.txt")])
    with pytest.raises(InputError, match="standard output is not available"):
        check_outputs([("--out", "-")], stdout=False)
    check_outputs([("--json", "-"), ("--plot", tmp_path / "f.pdf")], stdout=True)
    assert _leftovers(tmp_path) == []  # the writability probe leaves nothing


def test_unwritable_folder_is_refused(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="cannot create a file in /proc"):
        check_outputs([("--json", Path("/proc/x.json"))])


def test_output_lock_refuses_a_second_holder_and_names_the_pid(tmp_path: Path) -> None:
    out = tmp_path / "o.csv"
    code = (
        "import sys, time\nfrom tdesign.io import output_lock\n"
        f"with output_lock({str(out)!r}):\n    print('locked', flush=True)\n    time.sleep(60)\n"
    )
    holder = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE)
    try:
        assert holder.stdout is not None
        assert holder.stdout.readline().strip() == b"locked"
        with pytest.raises(InputError, match=f"pid {holder.pid}"), output_lock(out):
            pass
    finally:
        holder.kill()
        holder.communicate()
    with output_lock(out):  # the dead holder's lock is gone with it
        pass
    assert not (tmp_path / "o.csv.lock").exists()


# ---- the CLI: every command checks its outputs before any work ----------------------


def test_cli_output_equal_to_the_design_file_is_refused(tmp_path: Path) -> None:
    design = tmp_path / "d.toml"
    design.write_text('name = "mine"\nb0 = 0.078\n', encoding="utf-8")
    before = design.read_bytes()
    res = runner.invoke(app, ["pose", str(design), "--theta", "0", "--phi", "-1.5",
                              "--json", str(design)])
    assert res.exit_code == 2
    assert res.output.strip().splitlines() == [
        f"error: --json {design}: is an input of this command ({design}): refusing to overwrite it"
    ]
    assert design.read_bytes() == before


def test_cli_sweep_out_equal_to_the_spec_is_refused(tmp_path: Path) -> None:
    spec = tmp_path / "s.toml"
    spec.write_text('base = "fig5"\ngrid = 20\n[params]\nl0 = [0.01]\n', encoding="utf-8")
    before = spec.read_bytes()
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(spec)])
    assert res.exit_code == 2
    assert "is an input of this command" in res.output
    assert len(res.output.strip().splitlines()) == 1
    assert spec.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]


@pytest.mark.parametrize(
    "args",
    [
        ["workspace", "fig1a", "--grid", "20", "--csv", "{d}"],
        ["curves", "fig1a", "--resolution", "16", "--plot", "{d}/out.txt"],
        ["evaluate", "fig1a", "--grid", "20", "--json", "/proc/e.json"],
        ["optimise", "{d}/missing.toml", "--out", "{d}"],
        ["sweep", "--base", "fig5", "--param", "l0=0.01", "--out", "{d}/no/o.csv"],
    ],
)
def test_cli_bad_outputs_exit_2_with_one_line_before_any_work(tmp_path: Path, args: list[str]) -> None:
    argv = [a.replace("{d}", str(tmp_path)) for a in args]
    res = runner.invoke(app, argv)
    assert res.exit_code == 2, res.output
    lines = res.output.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("error: --"), lines
    assert list(tmp_path.iterdir()) == []


def test_cli_json_to_stdout_keeps_the_summary_off_it(tmp_path: Path) -> None:
    res = subprocess.run(
        [sys.executable, "-m", "tdesign.cli", "pose", "fig5", "--theta", "0", "--phi", "-1.2",
         "--json", "-"], cwd=tmp_path, capture_output=True, timeout=120, check=False,
    )
    assert res.returncode == 0, res.stderr
    data = json.loads(res.stdout)
    assert data["design"]["name"] == "fig5"
    assert b"feasible:" in res.stderr


def test_closed_stdout_ends_quietly_and_the_file_is_written(tmp_path: Path) -> None:
    csv = tmp_path / "c.csv"
    # `true` exits at once: the first line printed meets a closed pipe (EPIPE)
    cmd = (f"{sys.executable} -m tdesign.cli stiffness fig5 --forces 20,10 --forces 100,50 "
           f"--forces 30,15 --csv {csv} | true")
    res = subprocess.run(["bash", "-o", "pipefail", "-c", cmd], cwd=tmp_path, capture_output=True,
                         timeout=120, check=False)
    assert res.returncode == 0, res.stderr
    assert res.stderr == b""
    assert len(pd.read_csv(csv)) >= 3


def test_no_python_warning_reaches_the_terminal() -> None:
    res = subprocess.run(
        [sys.executable, "-m", "tdesign.cli", "workspace", "fig1a", "--grid", "20", "--set", "b0=1e300"],
        capture_output=True, timeout=120, check=False, text=True,
    )
    assert res.returncode == 2
    assert res.stderr.strip().splitlines() == [
        "error: b0: must be between 1e-09 and 1e+06 in SI units, got 1e+300"
    ]
    assert "Warning" not in res.stdout + res.stderr
