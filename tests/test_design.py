"""Designs: validation names the offending field; TOML loading and overrides."""

from __future__ import annotations

from pathlib import Path

import pytest

from tdesign.design import BUILTIN_DESIGNS, Design, DesignError, load_design, parse_overrides


def test_builtins_match_model_table() -> None:
    fig5 = BUILTIN_DESIGNS["fig5"]
    assert (fig5.b0, fig5.b1, fig5.h0, fig5.h1, fig5.l0) == (0.08, 0.08, 0.06, 0.06, 0.01)
    assert fig5.t_max == 200.0
    assert fig5.congruent
    fig1a = BUILTIN_DESIGNS["fig1a"]
    assert (fig1a.b0, fig1a.b1, fig1a.h0, fig1a.h1, fig1a.l0) == (0.078, 0.07, 0.04, 0.03, 0.025)
    assert not fig1a.congruent


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"b0": 0.0}, "b0"),
        ({"l0": -0.01}, "l0"),
        ({"h1": float("nan")}, "h1"),
        ({"b1": float("inf")}, "b1"),
        ({"mass": -1.0}, "mass"),
        ({"t_min": 5.0, "t_max": 1.0}, "t_max"),
        ({"k_central": 0.0}, "k_central"),
        ({"h0": "abc"}, "h0"),
    ],
)
def test_invalid_design_is_refused_naming_the_field(changes: dict, field: str) -> None:
    with pytest.raises(DesignError) as info:
        Design(**changes)
    assert info.value.field == field
    assert str(info.value).startswith(field)


def test_toml_file_takes_defaults_and_refuses_unknown_keys(tmp_path: Path) -> None:
    good = tmp_path / "mine.toml"
    good.write_text("b0 = 0.09\nl0 = 0.02\n")
    d = load_design(good)
    assert d.name == "mine"
    assert d.b0 == pytest.approx(0.09, rel=0, abs=0)
    assert d.h1 == Design().h1
    bad = tmp_path / "bad.toml"
    bad.write_text("b0 = 0.09\nwidth = 3\n")
    with pytest.raises(DesignError, match="width"):
        load_design(bad)
    broken = tmp_path / "broken.toml"
    broken.write_text("b0 = = 0.09\n")
    with pytest.raises(DesignError, match="bad TOML"):
        load_design(broken)


def test_overrides_apply_and_validate() -> None:
    d = load_design("fig5", ["l0=0.02", "t_max=150"])
    assert (d.l0, d.t_max, d.b0) == (0.02, 150.0, 0.08)
    with pytest.raises(DesignError, match="l0"):
        load_design("fig5", ["l0=abc"])
    with pytest.raises(DesignError, match="colour"):
        parse_overrides(["colour=red"])
    with pytest.raises(DesignError, match="design"):
        load_design("no-such-design")
