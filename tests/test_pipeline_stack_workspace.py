"""The stack workspace pipeline writes plain CSV tables and both figures (small sizes)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]


def test_stack_workspace_pipeline_writes_its_tables_and_figures(tmp_path: Path) -> None:
    table, reference = tmp_path / "s.csv", tmp_path / "r.csv"
    proc = subprocess.run(
        [sys.executable, str(ROOT / "pipelines" / "stack_workspace.py"), "--table", str(table), "--reference",
         str(reference), "--out-dir", str(tmp_path), "--grid-one", "40", "--grid-two", "10", "--tip-grid", "16",
         "--samples", "1024"], cwd=ROOT, capture_output=True, text=True, timeout=600, check=False)
    assert proc.returncode == 0, proc.stderr
    frame = pd.read_csv(table)
    assert list(frame["stack"]) == ["fig5", "fig5-2", "fig5-3", "s2"]
    for column in ("n_modules", "height_m", "total_mass_kg", "joint_fraction", "joint_fraction_ci_low",
                   "joint_fraction_ci_high", "method", "tip_area_m2", "tip_area_error_m2",
                   "median_orientation_range_rad"):
        assert frame[column].notna().all(), column
    assert (frame["joint_fraction_ci_low"] <= frame["joint_fraction"]).all()
    assert (frame["joint_fraction"] <= frame["joint_fraction_ci_high"]).all()
    ref = pd.read_csv(reference)
    assert list(ref["grid"]) == [32, 40]
    assert ref["reference_in_band"].all()
    for name in ("stack_tip_s2", "stack_tip_fig5-3"):
        for ext in ("png", "pdf"):
            assert (tmp_path / f"{name}.{ext}").stat().st_size > 1000
