"""CLI polish: units in the help, flags without a value, --version, python -m, pi angles, progress."""

from __future__ import annotations

import io
import re
import subprocess
import sys
from pathlib import Path

import pytest
from rich.console import Console
from typer.main import get_command
from typer.testing import CliRunner

from tdesign import __version__
from tdesign.cli import app
from tdesign.cli._common import parse_angle
from tdesign.cli._progress import Reporter, enabled, spinner
from tdesign.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()
COMMANDS = sorted(get_command(app).commands)  # type: ignore[attr-defined]


@pytest.mark.parametrize("command", COMMANDS)
def test_help_shows_units_and_flags_take_no_value(command: str) -> None:
    result = runner.invoke(app, [command, "--help"])
    assert result.exit_code == 0
    text = result.output
    assert "<bool>" not in text
    assert "BOOLEAN" not in text
    cmd = get_command(app).commands[command]  # type: ignore[attr-defined]
    for param in cmd.params:
        if param.param_type_name == "option" and getattr(param, "is_flag", False):
            assert re.search(rf"{re.escape(max(param.opts, key=len))}\s{{2,}}\S", text), param.opts
    if command in ("pose",):
        assert text.count("[rad]") == 2
    if command in ("modulation", "evaluate"):
        assert "[m]" in text
        assert "[1]" in text
    if command == "stiffness":
        assert "[N]" in text


def test_top_level_help_points_nowhere_outside() -> None:
    result = runner.invoke(app, ["--help"])
    assert result.exit_code == 0
    assert "MODEL" not in result.output
    assert "shared" not in result.output
    assert "rad" in result.output


def test_version_flag_and_python_dash_m() -> None:
    result = runner.invoke(app, ["--version"])
    assert result.exit_code == 0
    assert result.output.strip() == f"tdesign {__version__}"
    proc = subprocess.run([sys.executable, "-m", "tdesign", "--version"], capture_output=True, text=True,
                          cwd=ROOT, timeout=60, check=False)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == f"tdesign {__version__}"


@pytest.mark.parametrize(
    ("text", "value"),
    [("-pi/2", -1.5707963267948966), ("pi", 3.141592653589793), ("0.25", 0.25), ("3*pi/4", 2.356194490192345),
     ("-(pi - 1)", 1 - 3.141592653589793), ("+2", 2.0), ("1e-3", 1e-3)],
)
def test_angles_accept_pi_expressions(text: str, value: float) -> None:
    assert parse_angle(text) == pytest.approx(value, rel=1e-15, abs=0)


@pytest.mark.parametrize("text", ["", "pi**2", "__import__('os')", "tau", "1/0", "nan", "inf", "1e400",
                                  "x", "pi pi", "[1]", "2**1000", "1" * 101])
def test_bad_angles_are_one_line_errors(text: str) -> None:
    with pytest.raises(InputError, match="angle"):
        parse_angle(text, "--phi")


def test_pose_with_pi_over_two_is_the_singular_narrow_pose() -> None:
    result = runner.invoke(app, ["pose", "fig5", "--theta", "0", "--phi", "-pi/2"])
    assert result.exit_code == 0, result.output
    assert "feasible: True" in result.output
    assert "singular: True" in result.output
    bad = runner.invoke(app, ["pose", "fig5", "--theta", "0", "--phi", "-pi/zero"])
    assert bad.exit_code == 2
    assert len(bad.output.strip().splitlines()) == 1


def test_progress_is_drawn_on_a_terminal_only() -> None:
    tty = Console(file=io.StringIO(), force_terminal=True, width=100)
    with Reporter("sweep", "designs", console=tty) as bar:
        bar.update(3, 10)
        bar.update(10, 10)
    drawn = tty.file.getvalue()  # type: ignore[attr-defined]
    assert "sweep" in drawn
    assert "10/10" in drawn
    pipe = Console(file=io.StringIO(), force_terminal=False)
    with Reporter("sweep", "designs", console=pipe) as bar:
        bar.update(3, 10)
    assert pipe.file.getvalue() == ""  # type: ignore[attr-defined]
    quiet = Console(file=io.StringIO(), force_terminal=True)
    assert not enabled(True, quiet)
    with Reporter("sweep", quiet=True, console=quiet) as bar, spinner("x", quiet=True, console=quiet):
        bar.update(1, 2)
    assert quiet.file.getvalue() == ""  # type: ignore[attr-defined]


def test_long_runs_are_silent_when_stderr_is_not_a_terminal(tmp_path: Path) -> None:
    result = runner.invoke(app, ["workspace", "fig5", "--grid", "30"])
    assert result.exit_code == 0
    assert result.stderr == ""


def test_gitignore_lists_no_tracked_file_and_covers_the_quickstart_folder() -> None:
    if not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    proc = subprocess.run(["git", "ls-files", "-ci", "--exclude-standard"], cwd=ROOT, capture_output=True,
                          text=True, timeout=60, check=False)
    if proc.returncode != 0:
        pytest.skip("git unavailable")
    assert proc.stdout == ""
    check = subprocess.run(["git", "check-ignore", "-q", "out/workspace.json"], cwd=ROOT, timeout=60, check=False)
    assert check.returncode == 0


def test_the_first_spinner_says_once_that_the_kernels_compile(monkeypatch: pytest.MonkeyPatch) -> None:
    import tdesign.kernels
    from tdesign.cli import _progress

    monkeypatch.setattr(_progress, "_told_compiling", False)
    monkeypatch.setattr(tdesign.kernels, "kernels_cached", lambda: False)
    assert "compiling the numba kernels, about a minute, once" in _progress._compiling_note()
    assert _progress._compiling_note() == ""  # once a process
    monkeypatch.setattr(_progress, "_told_compiling", False)
    monkeypatch.setattr(tdesign.kernels, "kernels_cached", lambda: True)
    assert _progress._compiling_note() == ""


def test_kernels_cached_reads_numba_s_index_file(tmp_path: Path) -> None:
    import os

    code = "from tdesign.kernels import kernels_cached; print(kernels_cached())"
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "empty")}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env)
    assert out.stdout.strip() == "False"
