"""A fresh clone's `make report` remakes what changed since the committed report, and nothing else
(pipelines/checkout_times.py): checked on a small git repository with a one-rule Makefile."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]
RECORD = "reports/made_from.txt"
MAKEFILE = "reports/x.csv: tdesign/a.py pipelines/p.py\n\tcp tdesign/a.py $@\n"


def _module() -> ModuleType:
    spec = importlib.util.spec_from_file_location("checkout_times", ROOT / "pipelines" / "checkout_times.py")
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["checkout_times"] = module
    spec.loader.exec_module(module)
    return module


ct = _module()


def _git(cwd: Path, *args: str) -> str:
    env = {**os.environ, "GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@t", "GIT_COMMITTER_NAME": "t",
           "GIT_COMMITTER_EMAIL": "t@t"}
    return subprocess.run(["git", *args], cwd=cwd, check=True, capture_output=True, text=True, env=env).stdout


@pytest.fixture
def origin(tmp_path: Path) -> Path:
    repo = tmp_path / "origin"
    for name, text in {"tdesign/a.py": "x = 1\n", "pipelines/p.py": "p = 1\n", "reports/bench.csv": "a\n1\n",
                       "Makefile": MAKEFILE}.items():
        (repo / name).parent.mkdir(parents=True, exist_ok=True)
        (repo / name).write_text(text)
    _git(repo, "init", "-q")
    subprocess.run(["make", "-s", "reports/x.csv"], cwd=repo, check=True)
    _git(repo, "add", ".")
    (repo / RECORD).write_text(ct.record_text(repo, RECORD))
    _git(repo, "add", ".")
    _git(repo, "commit", "-q", "-m", "made")
    return repo


def _clone(origin: Path, name: str) -> Path:
    clone = origin.parent / name
    _git(origin.parent, "clone", "-q", str(origin), str(clone))
    later = (clone / "reports/x.csv").stat().st_mtime + 5.0  # as git writes tdesign/ after reports/
    os.utime(clone / "tdesign/a.py", (later, later))
    return clone


def _up_to_date(clone: Path) -> bool:
    return subprocess.run(["make", "-q", "reports/x.csv"], cwd=clone, check=False).returncode == 0


def test_the_record_lists_every_input_and_output_by_content(origin: Path) -> None:
    lines = (origin / RECORD).read_text().splitlines()
    assert [line.split(" ", 1)[1] for line in lines] == ["pipelines/p.py", "reports/bench.csv",
                                                        "reports/x.csv", "tdesign/a.py"]
    blob = _git(origin, "hash-object", "tdesign/a.py").strip()
    assert f"{blob} tdesign/a.py" in lines
    assert ct.record_text(_clone(origin, "again"), RECORD) == (origin / RECORD).read_text()  # same bytes


def test_an_output_not_yet_added_is_in_the_record_it_is_committed_with(origin: Path) -> None:
    (origin / "reports" / "new.csv").write_text("a\n2\n")
    (origin / "scratch.txt").write_text("not an input\n")
    (origin / ".gitignore").write_text("*.journal\n")
    (origin / "reports" / "x.csv.journal").write_text("ignored\n")
    names = [line.split(" ", 1)[1] for line in ct.record_text(origin, RECORD).splitlines()]
    assert "reports/new.csv" in names
    assert "scratch.txt" not in names
    assert "reports/x.csv.journal" not in names


def test_a_fresh_clone_of_an_unchanged_report_is_up_to_date(origin: Path) -> None:
    clone = _clone(origin, "c1")
    assert not _up_to_date(clone)  # what plain checkout times say
    counts = ct.restore(clone, RECORD)
    assert counts == {"inputs as recorded": 3, "inputs changed": 0, "outputs as recorded": 1, "outputs remade": 0}
    assert _up_to_date(clone)


def test_an_input_changed_since_the_report_remakes_what_depends_on_it(origin: Path) -> None:
    clone = _clone(origin, "c2")
    (clone / "tdesign/a.py").write_text("x = 2\n")
    counts = ct.restore(clone, RECORD)
    assert counts["inputs changed"] == 1
    assert not _up_to_date(clone)


def test_an_output_unlike_the_record_is_remade(origin: Path) -> None:
    clone = _clone(origin, "c3")
    (clone / "reports/x.csv").write_text("edited by hand\n")
    counts = ct.restore(clone, RECORD)
    assert counts["outputs remade"] == 1
    assert (clone / "reports/x.csv").stat().st_mtime == 0.0
    assert not _up_to_date(clone)


def test_without_a_record_nothing_is_touched(origin: Path) -> None:
    clone = _clone(origin, "c4")
    (clone / RECORD).unlink()
    before = (clone / "tdesign/a.py").stat().st_mtime
    assert set(ct.restore(clone, RECORD).values()) == {0}
    assert (clone / "tdesign/a.py").stat().st_mtime == before
    assert not _up_to_date(clone)
