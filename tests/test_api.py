"""The top-level Python API: lazy, documented, one function per job, same numbers as the CLI."""

from __future__ import annotations

import doctest
import inspect
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

import tdesign
import tdesign.api
import tdesign.cli._common
from tdesign.cli import app

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()


def test_import_tdesign_is_lazy() -> None:
    code = ("import sys, tdesign; heavy = [m for m in ('numpy', 'scipy', 'pandas', 'sympy', 'matplotlib') "
            "if m in sys.modules]; print(heavy)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=False)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"


def test_every_public_name_resolves_and_is_documented() -> None:
    for name in tdesign.__all__:
        value = getattr(tdesign, name)
        if callable(value):
            doc = inspect.getdoc(value) or ""
            assert doc, name
            if inspect.isfunction(value) and name not in ("load_design",):
                assert "Returns" in doc or name == "as_design", name
    assert set(tdesign.__all__) <= set(dir(tdesign))
    with pytest.raises(AttributeError):
        _ = tdesign.no_such_thing  # type: ignore[attr-defined]


def test_submodules_do_not_shadow_the_api() -> None:
    import tdesign.curves
    import tdesign.modulation
    import tdesign.optimise
    import tdesign.sweep
    import tdesign.workspace

    assert inspect.isfunction(tdesign.static_workspace)
    assert inspect.isfunction(tdesign.trace_curves)
    assert inspect.isfunction(tdesign.modulation_range)
    assert inspect.isfunction(tdesign.sweep_designs)
    assert inspect.isfunction(tdesign.optimise_design)


@pytest.mark.parametrize("module", [tdesign, tdesign.api, tdesign.cli._common])
def test_docstring_examples_run(module: object) -> None:
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)  # type: ignore[arg-type]
    assert result.attempted > 0
    assert result.failed == 0


def test_api_and_cli_give_the_same_workspace(tmp_path: Path) -> None:
    out = tmp_path / "w.json"
    result = runner.invoke(app, ["workspace", str(ROOT / "examples" / "design.toml"), "--grid", "80",
                                 "--json", str(out)])
    assert result.exit_code == 0, result.output
    cli = json.loads(out.read_text(encoding="utf-8"))
    api = tdesign.static_workspace(ROOT / "examples" / "design.toml", grid=80).to_dict()
    assert api["joint_fraction"] == cli["joint_fraction"]
    assert api["n_components"] == cli["n_components"]


def test_stiffness_reproduces_the_paper_position_and_the_cli_table(tmp_path: Path) -> None:
    table = tdesign.stiffness("fig5", [(20.0, 10.0), (100.0, 50.0)])
    narrow = table[(table["region"] == "narrow") & table["stable"]]
    assert list(narrow["t_left"]) == [20.0, 100.0]
    assert narrow["x"].tolist() == pytest.approx([0.02263, 0.02309], abs=2e-5)
    assert narrow["y"].tolist() == pytest.approx([0.10486, 0.10454], abs=2e-5)
    assert narrow["k_perp"].tolist() == pytest.approx([2396.2, 5133.4], rel=5e-4)
    out = tmp_path / "k.csv"
    result = runner.invoke(app, ["stiffness", "fig5", "--forces", "20,10", "--forces", "100,50", "--csv", str(out)])
    assert result.exit_code == 0, result.output
    import pandas as pd

    from tdesign.digits import PRINTED_RTOL

    # the CSV prints the stable digits (tdesign.digits): equal to half a unit in its last place
    pd.testing.assert_frame_equal(pd.read_csv(out), table, check_exact=False, rtol=PRINTED_RTOL, check_dtype=False)


def test_pose_takes_a_design_object() -> None:
    design = tdesign.Design(name="mine", b0=0.08, b1=0.08, h0=0.06, h1=0.06, l0=0.01, t_max=200.0)
    report = tdesign.pose(design, 0.0, -math.pi / 2)
    assert report["feasible"] is True
    assert report["P"][1] == pytest.approx(0.06 + 0.06 - 0.01, abs=1e-12)


def test_sweep_and_optimise_from_mappings(tmp_path: Path) -> None:
    spec = {"base": "fig5", "grid": 30, "metrics": ["workspace"], "params": {"l0": [0.01, 0.02]}}
    frame = tdesign.sweep_designs(spec, tmp_path / "s.csv")
    assert list(frame["l0"]) == [0.01, 0.02]
    assert (tmp_path / "s.csv.meta.json").is_file()
    result = tdesign.optimise_design({
        "base": "fig5", "grid": 600, "objective": "joint_fraction", "seed": 2,
        "params": {"l0": {"min": 0.008, "max": 0.012}}, "search": {"popsize": 2, "maxiter": 1, "polish": False},
    })
    assert 0.008 <= result.best_design.l0 <= 0.012
    assert result.value >= result.base_value - 1e-12 or not result.base_feasible


def test_sweep_of_a_stack_file_beside_its_spec(tmp_path: Path) -> None:
    (tmp_path / "arm.toml").write_text('[[module]]\nbase = "fig5"\nmass = 0.02\n[[module]]\nbase = "fig5"\n',
                                       encoding="utf-8")
    spec = tmp_path / "s.toml"
    spec.write_text('base = "arm.toml"\ngrid = 8\ntip_cells = 16\ntip_grid = 8\nmetrics = ["workspace"]\n'
                    '[params]\n"module.2.l0" = [0.01]\n', encoding="utf-8")
    frame = tdesign.sweep_designs(spec)
    from tdesign.stack import BUILTIN_STACKS, joint_workspace

    # arm.toml is s2 (fig5 on fig5, masses 0.02 and fig5's 0.05 kg), its module 2 l0 fig5's own
    expected = joint_workspace(BUILTIN_STACKS["s2"], 8).joint_fraction
    assert frame["joint_fraction"].tolist() == [pytest.approx(expected, rel=1e-11)]  # 12 digits in the CSV
    assert frame["module.2.l0"].tolist() == [0.01]


def test_every_public_name_is_on_the_api_page() -> None:
    page = (ROOT / "docs" / "api.rst").read_text(encoding="utf-8")
    missing = [name for name in tdesign.__all__ if name != "__version__" and name not in page]
    assert not missing, f"add {missing} to docs/api.rst"
