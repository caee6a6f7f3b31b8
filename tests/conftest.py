"""Shared fixtures: the built-in designs as named systems; a deterministic hypothesis profile."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

from tdesign.design import BUILTIN_DESIGNS, Design

settings.register_profile(
    "tdesign", deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile("tdesign")


@pytest.fixture
def fig1a() -> Design:
    """The paper's Fig 1a design."""
    return BUILTIN_DESIGNS["fig1a"]


@pytest.fixture
def fig5() -> Design:
    """The paper's congruent §5 design."""
    return BUILTIN_DESIGNS["fig5"]


@pytest.fixture
def examples_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A temporary working folder holding a copy of ``examples/`` (commands run as in the docs)."""
    shutil.copytree(Path(__file__).resolve().parents[1] / "examples", tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    return tmp_path
