"""Units of design values: strings with a unit become SI, plain numbers stay SI, the wrong
dimension is refused naming the field; implausible SI sizes are named with the likely unit."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from tdesign.design import BUILTIN_DESIGNS, DesignError, design_from_mapping, load_design, parse_overrides
from tdesign.errors import InputError
from tdesign.units import implausible_sizes, to_si


@pytest.mark.parametrize(
    ("field", "text", "si"),
    [
        ("l0", "10 mm", 0.010),
        ("l0", "10mm", 0.010),
        ("b0", "8 cm", 0.08),
        ("mass", "50 g", 0.05),
        ("k_lateral", "7.7 kN/m", 7700.0),
        ("k_central", "1.26 N/um", 1.26e6),
        ("t_max", "0.2 kN", 200.0),
        ("g", "9.81 m/s^2", 9.81),
        ("h0", "0.06", 0.06),  # a bare number in a string is SI
    ],
)
def test_a_value_with_a_unit_becomes_si(field: str, text: str, si: float) -> None:
    assert to_si(field, text) == pytest.approx(si, rel=1e-12)


def test_numbers_are_returned_untouched_and_pint_is_not_imported_for_them() -> None:
    code = (
        "import sys; from tdesign.design import load_design; "
        "d = load_design('fig5', ['l0=0.02']); "
        "assert d.l0 == 0.02; print('pint' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
    assert to_si("l0", 0.02) == 0.02


@pytest.mark.parametrize(
    ("field", "text", "message"),
    [
        ("b0", "5 kg", "b0: expected a length (e.g. m), got '5 kg'"),
        ("mass", "3 mm", "mass: expected a mass (e.g. kg), got '3 mm'"),
        ("k_lateral", "7 N", "k_lateral: expected a stiffness (e.g. N/m), got '7 N'"),
        ("l0", "ten mm", "l0: expected a number with a unit such as '10 mm', got 'ten mm'"),
        ("l0", "10 furlongz", "l0: expected a number with a unit such as '10 mm', got '10 furlongz'"),
    ],
)
def test_a_wrong_unit_is_one_line_naming_the_field(field: str, text: str, message: str) -> None:
    with pytest.raises(InputError) as info:
        to_si(field, text)
    assert str(info.value) == message
    assert info.value.field == field


def test_overrides_and_mappings_take_units() -> None:
    assert parse_overrides(["l0=10 mm", "mass=50g", "k_lateral=7.735 kN/m"]) == pytest.approx(
        {"l0": 0.01, "mass": 0.05, "k_lateral": 7735.0}
    )
    d = design_from_mapping({"b0": "80 mm", "b1": "80 mm", "h0": "60 mm", "h1": "60 mm", "l0": "10 mm",
                             "t_max": "200 N", "name": "fig5"})
    ref = BUILTIN_DESIGNS["fig5"]
    assert (d.b0, d.b1, d.h0, d.h1, d.l0, d.t_max) == pytest.approx((ref.b0, ref.b1, ref.h0, ref.h1, ref.l0, 200.0))
    with pytest.raises(DesignError, match=r"^b0: expected a length"):
        design_from_mapping({"b0": "5 kg"})
    with pytest.raises(DesignError, match=r"^l0: expected a number with a unit"):
        parse_overrides(["l0=abc"])


def test_implausible_sizes_name_the_field_and_the_likely_unit() -> None:
    assert implausible_sizes(BUILTIN_DESIGNS["fig5"].to_dict()) == []
    values = {**BUILTIN_DESIGNS["fig5"].to_dict(), "b0": 80.0, "mass": 500.0, "l0": 5e-5}
    messages = implausible_sizes(values)
    assert [m.split(" ", 1)[0] for m in messages] == ["b0", "l0", "mass"]
    assert "'80 mm'" in messages[0]
    assert "'500 g'" in messages[2]
    # the limits themselves are plausible
    assert implausible_sizes({"b0": 2.0, "l0": 1e-4, "mass": 100.0}) == []


def test_a_design_file_in_mm_is_the_design_in_m(tmp_path: Path) -> None:
    mm = tmp_path / "mm.toml"
    mm.write_text('name = "d"\nb0 = "80 mm"\nb1 = "80 mm"\nh0 = "60 mm"\nh1 = "60 mm"\nl0 = "10 mm"\n'
                  'mass = "50 g"\nt_max = "200 N"\nk_lateral = "7.735 kN/m"\n', encoding="utf-8")
    m = tmp_path / "m.toml"
    m.write_text('name = "d"\nb0 = 0.08\nb1 = 0.08\nh0 = 0.06\nh1 = 0.06\nl0 = 0.01\n'
                 "mass = 0.05\nt_max = 200.0\nk_lateral = 7735.0\n", encoding="utf-8")
    a, b = load_design(mm), load_design(m)
    assert a == b  # exactly: a converted value is rounded to 15 significant digits


def test_sweep_params_and_tolerances_take_units() -> None:
    from tdesign.certified.robust import parse_tolerances
    from tdesign.sweep import parse_param, spec_from_mapping
    from tdesign.tolerance import apply_cli_tolerances, parse_tolerance

    p = parse_param("l0=5mm:20mm:4")
    assert (p.low, p.high, p.num) == (0.005, 0.02, 4)
    assert parse_param("mass=50g,0.1").values == (0.05, 0.1)
    spec = spec_from_mapping({"params": {"l0": {"min": "5 mm", "max": "2 cm", "num": 3}, "mass": ["50 g"]}})
    assert [(q.low, q.high, q.values) for q in spec.params] == [(0.005, 0.02, None), (0.0, 0.0, (0.05,))]
    with pytest.raises(InputError, match=r"^params.l0.max: expected a length \(e.g. m\), got '2 kg'$"):
        spec_from_mapping({"params": {"l0": {"min": "5 mm", "max": "2 kg"}}})
    with pytest.raises(InputError, match=r"^--param l0: expected a length"):
        parse_param("l0=5mm:2kg")
    (tol,) = apply_cli_tolerances((), ["l0=0.1mm"])
    assert tol.halfwidth == pytest.approx(1e-4, rel=1e-15)
    (tol,) = apply_cli_tolerances((), ["mass=sigma:5 g"])
    assert tol.sigma == pytest.approx(0.005, rel=1e-15)
    assert parse_tolerance("l0", {"sigma": "0.05 mm"}).sigma == pytest.approx(5e-5, rel=1e-15)
    with pytest.raises(InputError, match=r"^--tol l0: expected a length"):
        apply_cli_tolerances((), ["l0=1 N"])
    assert parse_tolerances(["l0=0.1 mm"]) == {"l0": pytest.approx(1e-4, rel=1e-15)}


_FIG5_MM = ('name = "d"\nb0 = "80 mm"\nb1 = "80 mm"\nh0 = "60 mm"\nh1 = "60 mm"\nl0 = "10 mm"\n'
            'mass = "50 g"\nt_max = "0.2 kN"\nk_central = "1.26 kN/mm"\nk_lateral = "7.735 kN/m"\n')
_FIG5_M = ('name = "d"\nb0 = 0.08\nb1 = 0.08\nh0 = 0.06\nh1 = 0.06\nl0 = 0.01\n'
           "mass = 0.05\nt_max = 200.0\nk_central = 1.26e6\nk_lateral = 7735.0\n")


def test_cli_workspace_of_a_design_in_mm_prints_what_the_design_in_m_prints(tmp_path: Path) -> None:
    import re

    from typer.testing import CliRunner

    from tdesign.cli import app

    runner = CliRunner()
    (tmp_path / "mm.toml").write_text(_FIG5_MM, encoding="utf-8")
    (tmp_path / "m.toml").write_text(_FIG5_M, encoding="utf-8")
    out = [runner.invoke(app, ["workspace", str(tmp_path / f), "--grid", "60"]) for f in ("mm.toml", "m.toml")]
    assert [r.exit_code for r in out] == [0, 0]
    assert out[0].stderr == out[1].stderr == ""  # nothing implausible
    printed = [re.sub(r"classified in [0-9.]+ s", "", r.stdout) for r in out]
    assert printed[0] == printed[1]
    assert "Cartesian area 1.6" in printed[0]  # about 1.67e-3 m^2, not 1.67e3


def test_cli_warns_of_a_bare_80_for_b0_and_names_it(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from tdesign.cli import app

    (tmp_path / "bad.toml").write_text(_FIG5_M.replace("b0 = 0.08", "b0 = 80"), encoding="utf-8")
    result = CliRunner().invoke(app, ["workspace", str(tmp_path / "bad.toml"), "--grid", "40", "--allow-empty"])
    assert result.exit_code == 0
    assert result.stderr == "warning: b0 = 80 m is implausible, a length above 2 m (in mm? write '80 mm')\n"


def test_cli_an_empty_workspace_exits_3_with_its_cause_unless_allowed() -> None:
    from typer.testing import CliRunner

    from tdesign.cli import app

    runner = CliRunner()
    empty = ["fig5", "--set", "t_max=0.1", "--grid", "40"]
    for command in (["workspace", *empty], ["evaluate", *empty, "--metrics", "workspace"]):
        result = runner.invoke(app, command)
        assert result.exit_code == 3, command
        assert result.stderr == ("error: fig5: the static workspace is empty: three cables at t_max = 0.1 N "
                                 "cannot hold the weight m g = 0.4905 N (--allow-empty to accept it)\n")
        assert result.stdout == ""
        assert runner.invoke(app, [*command, "--allow-empty"]).exit_code == 0


def test_stack_files_and_overrides_take_units(tmp_path: Path) -> None:
    from tdesign.stack.files import load_stack

    path = tmp_path / "s.toml"
    path.write_text('[[module]]\nbase = "fig5"\nmass = "20 g"\n[[module]]\nbase = "fig5"\nl0 = "12 mm"\n',
                    encoding="utf-8")
    stack = load_stack(path, ["module.1.h1=55 mm"])
    assert [m.mass for m in stack.modules] == [0.02, 0.05]
    assert (stack.modules[1].l0, stack.modules[0].h1) == (0.012, 0.055)
