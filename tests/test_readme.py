"""Every command of the README runs as written, in a temporary folder with the examples."""

from __future__ import annotations

import contextlib
import io
import re
import shlex
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tdesign.cli import app

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
runner = CliRunner()


def _section(title: str) -> str:
    match = re.search(rf"^## {re.escape(title)}\n(.*?)(?=^## |\Z)", README, flags=re.M | re.S)
    assert match, title
    return match.group(1)


def _blocks(text: str, lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", text, flags=re.S)


def _quickstart() -> list[str]:
    (block,) = _blocks(_section("Quickstart"), "sh")
    lines = [line.split(" #")[0].strip() for line in block.splitlines()]
    return [line for line in lines if line]


def test_quickstart_holds_only_tdesign_commands() -> None:
    lines = _quickstart()
    assert lines[0] == ". .venv/bin/activate"
    assert lines[1] == "mkdir -p out"  # outputs go into one folder, which must exist
    assert all(line.startswith("tdesign ") for line in lines[2:])
    assert "--phi -pi/2" in README


@pytest.mark.parametrize("line", _quickstart()[2:])
def test_quickstart_command_runs_as_written(line: str, examples_folder: Path) -> None:
    result = runner.invoke(app, shlex.split(line)[1:])
    assert result.exit_code == 0, f"{line}\n{result.output}"
    for word in shlex.split(line):
        if word.startswith("out/"):
            assert (examples_folder / word).is_file(), word
    outside = [p for p in examples_folder.iterdir() if p.name not in ("examples", "out")]
    assert not outside, f"{line} wrote {outside} outside out/"


def test_python_example_runs_as_written(examples_folder: Path) -> None:
    (code,) = _blocks(_section("Python"), "python")
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        exec(compile(code, "README.md", "exec"), {})
    lines = printed.getvalue().splitlines()
    assert len(lines) == 3
    # fig5's narrow share (the model guide's reference at a 1200 grid, 0.00448) within 3 %,
    # although the example's grid of 200 is far too coarse to resolve the narrow bands
    assert float(lines[0]) == pytest.approx(0.00448, rel=0.03)
    assert lines[2] == "ok"


def test_readme_points_nowhere_outside_the_repository() -> None:
    assert "shared/" not in README
    assert "../" not in README
    assert "MODEL.md" not in README
    for target in re.findall(r"\]\(([^)#]+)\)", README):
        if "://" not in target:
            assert (ROOT / target).exists(), target
