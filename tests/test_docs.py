"""The docs' code runs without Sphinx: gallery scripts, tutorial and files sessions, shell lines."""

from __future__ import annotations

import doctest
import re
import runpy
import shlex
from pathlib import Path

import matplotlib
import pytest
from typer.testing import CliRunner

from tdesign.cli import app

matplotlib.use("Agg")
import matplotlib.pyplot as plt

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
GALLERY = sorted((ROOT / "examples" / "gallery").glob("plot_*.py"))
runner = CliRunner()


def test_the_gallery_has_examples() -> None:
    assert len(GALLERY) >= 4
    assert (ROOT / "examples" / "gallery" / "README.txt").is_file()


@pytest.mark.parametrize("script", GALLERY, ids=lambda p: p.stem)
def test_gallery_script_draws_one_figure(script: Path, examples_folder: Path) -> None:
    text = script.read_text(encoding="utf-8")
    assert text.startswith('"""\n'), "sphinx-gallery needs the docstring title first"
    plt.close("all")
    runpy.run_path(str(script), run_name="__main__")
    try:
        assert len(plt.get_fignums()) == 1
        fig = plt.figure(plt.get_fignums()[0])
        assert any(ax.has_data() for ax in fig.axes)
        assert fig.axes[0].get_xlabel()
        assert fig.axes[0].get_ylabel()
    finally:
        plt.close("all")


@pytest.mark.parametrize("page", ["tutorial.rst", "files.rst"])
def test_docs_python_sessions_run(page: str, examples_folder: Path) -> None:
    result = doctest.testfile(str(DOCS / page), module_relative=False,
                              optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 3
    assert result.failed == 0


def _shell_lines(page: str) -> list[str]:
    text = (DOCS / page).read_text(encoding="utf-8")
    blocks = re.findall(r"\.\. code-block:: sh\n\n((?:   .*\n|\n)+)", text)
    return [line.strip() for block in blocks for line in block.splitlines() if line.strip()]


def test_tutorial_commands_run_as_written_in_order(examples_folder: Path) -> None:
    lines = _shell_lines("tutorial.rst")
    assert len(lines) >= 8
    for line in lines:
        assert line.startswith("tdesign ")
        result = runner.invoke(app, shlex.split(line)[1:])
        assert result.exit_code == 0, f"{line}\n{result.output}"
    assert (examples_folder / "out" / "best.toml").is_file()


def test_docs_point_nowhere_outside_the_repository() -> None:
    for path in [*DOCS.rglob("*.rst"), *DOCS.rglob("*.py"), *GALLERY]:
        if "generated" in path.parts or (path.parent.name in ("modules", "gallery") and path.parent.parent == DOCS):
            continue
        text = path.read_text(encoding="utf-8")
        for word in ("shared/", "MODEL.md", "paper.txt"):
            assert word not in text, path


def test_cli_reference_has_every_command() -> None:
    pytest.importorskip("sphinx")
    import sys

    sys.path.insert(0, str(DOCS / "_ext"))
    try:
        from cli_reference import rst_lines
    finally:
        sys.path.remove(str(DOCS / "_ext"))
    text = "\n".join(rst_lines())
    for name in ("designs", "pose", "workspace", "curves", "polynomial", "stiffness", "modulation",
                 "evaluate", "sweep", "optimise"):
        assert f"``tdesign {name}``" in text
    assert "[rad]" in text
    assert "--version" in text


def test_the_package_points_nowhere_outside_the_repository() -> None:
    for path in (ROOT / "tdesign").rglob("*.py"):
        text = path.read_text(encoding="utf-8")
        for word in ("shared/", "MODEL.md", "paper.txt"):
            assert word not in text, f"{path}: {word}"
