"""Shared fixtures: the built-in designs as named systems; a deterministic hypothesis profile."""

from __future__ import annotations

import os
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


def _clear_caches() -> None:
    """Empty every ``functools`` cache of the loaded ``tdesign`` modules.

    mutmut forks each mutant's pytest run from the process that ran the whole suite once;
    a cached result (``design_regions``, ``classify_grid`` of a design) computed there by the
    original code would hide the mutant from every test that reuses it.
    """
    import sys

    for name, module in list(sys.modules.items()):
        if name == "tdesign" or name.startswith("tdesign."):
            for value in list(vars(module).values()):
                if callable(getattr(value, "cache_clear", None)) and hasattr(value, "cache_info"):
                    value.cache_clear()


def pytest_sessionstart(session: pytest.Session) -> None:
    """Compile (or load from numba's cache) every kernel once, before xdist starts its workers.

    On a fresh clone this compiles each kernel in one process instead of once per worker.
    Skipped under mutation testing (mutmut sets ``MUTANT_UNDER_TEST`` in every run it
    starts): a mutant that broke a kernel's caller here would stop pytest before any test
    runs and be counted as killed by no test at all. Skipped too with
    ``NUMBA_DISABLE_JIT=1``: nothing to compile, and the warm-up's grids in plain Python
    would take minutes.
    """
    _clear_caches()
    if hasattr(session.config, "workerinput"):  # an xdist worker: the controller warmed up
        return
    if os.environ.get("MUTANT_UNDER_TEST") or os.environ.get("NUMBA_DISABLE_JIT", "0") != "0":
        return
    import numpy as np

    from tdesign.kinetostatics import cable_kinematics, stiffness_matrix, stiffness_modes
    from tdesign.modulation import modulation
    from tdesign.workspace import cartesian_workspace, classify_poses, summarize

    design = BUILTIN_DESIGNS["fig5"]
    for n in (1100, 40):  # the parallel and the serial kernels
        summarize(design, n)
    classify_poses(design, np.zeros(2), np.zeros(2))
    cartesian_workspace(design, 40, "lp")
    modulation(design)
    q, t = np.zeros((2, 3)), np.ones(3)
    stiffness_modes(design, q, t)
    stiffness_matrix(design, q, t)
    cable_kinematics(design, q)


@pytest.fixture
def examples_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A temporary working folder holding a copy of ``examples/`` (commands run as in the docs)."""
    shutil.copytree(Path(__file__).resolve().parents[1] / "examples", tmp_path / "examples")
    (tmp_path / "out").mkdir()  # the docs' `mkdir -p out`: outputs need an existing folder
    monkeypatch.chdir(tmp_path)
    return tmp_path
