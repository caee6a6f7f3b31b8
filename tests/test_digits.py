"""The digit policy of every table: stable significant digits, round-off as 0, one place for all."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tdesign import digits
from tdesign.digits import PRINTED_RTOL, ZERO_RELATIVE, format_number, format_residual, stable_frame
from tdesign.io import write_csv


def test_floats_get_the_stable_digits_and_round_off_prints_zero() -> None:
    frame = pd.DataFrame({"capacity": [0.0980118045564, 3.02671615228e-15, 0.105, -0.0]})
    out = stable_frame(frame)["capacity"].tolist()
    assert out == ["0.09801180456", "0", "0.105", "0"]  # 10 significant digits


def test_two_machines_last_digits_give_the_same_text() -> None:
    """The committed report's instabilities: the objective in its 12th digit, a zero capacity."""
    assert format_number(-65.6628204202) == format_number(-65.6628204201)
    assert format_number(3.0267e-15, scale=0.105) == format_number(3.0117e-15, scale=0.105) == "0"
    # a value that is small but not round-off at its column's scale keeps its digits
    assert format_number(2.5e-9, scale=0.1) == "2.5e-09"
    assert float(format_number(np.pi)) == pytest.approx(np.pi, rel=PRINTED_RTOL)
    assert float(format_number(np.pi)) != pytest.approx(np.pi, rel=PRINTED_RTOL / 100)


def test_zero_rule_is_relative_to_the_column() -> None:
    frame = pd.DataFrame({"a": [1.0, 0.5 * ZERO_RELATIVE], "b": [1e-20, 0.5 * ZERO_RELATIVE * 1e-20]})
    out = stable_frame(frame)
    assert out["a"].tolist() == ["1", "0"]
    assert out["b"].tolist() == ["1e-20", "0"]  # a column of tiny values keeps them


def test_mixed_columns_use_the_row_scale_and_keep_text_and_flags() -> None:
    """A table with one metric per row (the optimum beside the base): each row its own scale."""
    frame = pd.DataFrame({
        "metric": ["k_perp_max", "narrow_cartesian_area_m2", "drift", "feasible", "status"],
        "base": [20717.1555708, 2.2596e-05, 1e-3, True, "ok"],
        "best": [5272.7201656123, 3.4e-05, 1e-19, False, "ok"],
    }, dtype=object)
    out = stable_frame(frame)
    assert out["best"].tolist() == ["5272.720166", "3.4e-05", "0", False, "ok"]
    assert out["base"].tolist() == ["20717.15557", "2.2596e-05", "0.001", True, "ok"]


def test_integers_and_text_columns_are_untouched() -> None:
    frame = pd.DataFrame({"n": [12, 3], "name": ["fig5", "fig1a"], "ok": [True, False]})
    assert stable_frame(frame).equals(frame)


def test_a_column_named_in_the_policy_gets_its_digits(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(digits.COLUMN_DIGITS, "loose", (4, "a solver with a 1e-6 tolerance"))
    out = stable_frame(pd.DataFrame({"loose": [1.23456789], "other": [1.23456789]}))
    assert out.iloc[0].tolist() == ["1.235", "1.23456789"]


def test_the_csv_writer_applies_the_policy_and_pandas_reads_numbers(tmp_path: Path) -> None:
    """Every table goes through io.write_csv: the policy holds by construction."""
    path = tmp_path / "t.csv"
    frame = pd.DataFrame({"t_left": [133.014036069123, 12.3578397427], "capacity": [3.0267e-15, 0.098],
                          "n": [1, 2], "limit": ["t_central", "drift"]})
    write_csv(path, frame, {"design": "fig5"})
    lines = path.read_text(encoding="utf-8").splitlines()
    assert lines == ["t_left,capacity,n,limit", "133.0140361,0,1,t_central", "12.35783974,0.098,2,drift"]
    back = pd.read_csv(path)
    assert back["capacity"].dtype == float
    assert back["capacity"].iloc[0] == 0.0
    assert json.loads((tmp_path / "t.csv.meta.json").read_text())["design"] == "fig5"


def test_residuals_print_as_the_bound_they_are_under() -> None:
    assert format_residual(1.387779e-17, 1e-12) == format_residual(2.1e-17, 1e-12) == "< 1e-15"
    assert format_residual(4.890762e-18, 1e-7) == "< 1e-10"
    assert format_residual(3.2e-10, 1e-9) == "3.2e-10"
