"""pipelines/stack_stiffness.py and its report paragraphs."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parent.parent
COLUMNS = {"stack", "n_modules", "height_m", "total_mass_kg", "status", "f_lo", "f_max", "f_lo_limit",
           "f_max_limit", "limiting_module", "k_tip_min_lo", "k_tip_min_max", "tip_range",
           "k_tip_max_at_f_max", "tip_x_at_f_max", "tip_y_at_f_max", "payload_at_f_lo_kg"}


@pytest.fixture(scope="module")
def reports(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("reports")
    (out / "tables").mkdir()
    (out / "figures").mkdir()
    proc = subprocess.run([sys.executable, str(ROOT / "pipelines" / "stack_stiffness.py"),
                           "--out", str(out / "tables" / "stack_stiffness.csv"), "--out-dir", str(out / "figures")],
                          cwd=ROOT, capture_output=True, text=True, timeout=600, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return out


def test_table_has_one_row_per_stack_and_the_columns(reports: Path) -> None:
    table = pd.read_csv(reports / "tables" / "stack_stiffness.csv")
    assert set(table.columns) >= COLUMNS
    assert list(table["stack"]) == ["fig5", "fig5-2", "fig5-3", "s2"]
    assert list(table["n_modules"]) == [1, 2, 3, 2]
    assert (table["status"] == "ok").all()
    # fig5, fig5-2 and fig5-3 share one height; cable_min scaled with the module: 5 mm / N
    assert table["height_m"][:3].tolist() == pytest.approx([0.13] * 3, rel=1e-12)
    assert table["cable_min_m"][:3].tolist() == pytest.approx([5e-3, 2.5e-3, 5e-3 / 3], rel=1e-12)
    assert table["tip_range"].tolist() == pytest.approx((table["k_tip_min_max"] / table["k_tip_min_lo"]).tolist(),
                                                        rel=1e-9)
    for name in ("stack_tip_stiffness", "stack_arms"):
        for ext in ("png", "pdf"):
            assert (reports / "figures" / f"{name}.{ext}").stat().st_size > 1000


def _report_module():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location("report_pipeline", ROOT / "pipelines" / "report.py")
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_report_paragraphs_quote_the_table(reports: Path) -> None:
    text = "\n".join(_report_module()._stack_stiffness_section(reports))
    table = pd.read_csv(reports / "tables" / "stack_stiffness.csv").set_index("stack")
    assert "### The stiffness at the tip" in text
    s2 = table.loc["s2"]
    for value in (s2["k_tip_min_lo"], s2["k_tip_min_max"], s2["k_tip_min_peak"], s2["f_lo"]):
        assert f"{value:.4g}" in text
    assert f"{s2['tip_range']:.3g}" in text
    for name in ("fig5", "fig5-2", "fig5-3"):
        assert f"{table.loc[name, 'payload_at_f_lo_kg']:.3g}" in text


def test_no_table_no_section(tmp_path: Path) -> None:
    assert _report_module()._stack_stiffness_section(tmp_path) == []
