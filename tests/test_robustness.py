"""The result of a tolerance study (tdesign.robustness.RobustnessStudy, ``tdesign.robustness_study``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest

import tdesign
from tdesign.errors import InputError
from tdesign.robustness import PERCENTILES, RobustnessStudy, parse_spec, spec_from_mapping, summarize_study

SPEC = {"samples": 8, "grid": 40, "metrics": ["workspace", "modulation"],
        "tolerance": {"l0": 1e-4, "mass": {"sigma": 2e-3}}}


@pytest.fixture(scope="module")
def study() -> RobustnessStudy:
    return tdesign.robustness_study("fig5", SPEC)


def test_the_study_is_the_summary_of_its_own_rows(study: RobustnessStudy) -> None:
    assert isinstance(study, RobustnessStudy)
    assert study.design.name == "fig5"
    assert (study.samples, study.failed) == (8, 0)
    assert len(study.table) == 8
    assert study.parameters == ("l0", "mass")
    again = summarize_study(study.spec, study.nominal_record, {c: study.table[c].tolist() for c in study.table})
    assert study.summary == again
    # the sampled fields are the nominal one plus a deviation within the tolerance
    assert np.all(np.abs(study.table["l0"].astype(float) - 0.01) <= 1e-4 + 1e-15)
    assert study.table["mass"].astype(float).std() > 0.0


def test_the_tables_are_dataframes_of_the_summary(study: RobustnessStudy) -> None:
    stats = study.statistics_frame()
    assert isinstance(stats, pd.DataFrame)
    assert list(stats.columns) == ["nominal", "mean", *(f"p{p}" for p in PERCENTILES), "most_influential"]
    m = study.table["modulation_range"].astype(float)
    row = stats.loc["modulation_range"]
    assert row["mean"] == pytest.approx(m.mean(), rel=1e-12)
    assert row["p50"] == pytest.approx(np.percentile(m, 50), rel=1e-12)
    assert row["nominal"] == study.nominal_record["modulation_range"]
    sens = study.sensitivity_frame()
    assert list(sens.columns) == ["l0", "mass"]
    stats_of = study.summary["statistics"]
    assert sens.loc["modulation_range", "mass"] == stats_of["modulation_range"]["first_order"]["mass"]
    rho = study.sensitivity_frame("spearman")
    assert rho.loc["k_perp_max", "l0"] == stats_of["k_perp_max"]["spearman"]["l0"]
    with pytest.raises(InputError, match="first_order"):
        study.sensitivity_frame("sobol")


def test_probabilities_count_the_samples(study: RobustnessStudy) -> None:
    p = study.probabilities
    ok = (study.table["modulation_status"] == "ok").sum()
    assert p["modulation_ok"] == ok / 8
    narrow = (study.table["narrow_joint_fraction"].astype(float) > 0).sum()
    assert p["narrow_region"] == narrow / 8
    assert study.to_dict()["probabilities"] == p


def test_a_study_with_a_path_keeps_its_rows(tmp_path: Path, study: RobustnessStudy) -> None:
    out = tmp_path / "new" / "rows.csv"
    again = tdesign.robustness_study("fig5", {**SPEC, "metrics": ["workspace"], "samples": 4}, out=out)
    assert out.is_file()
    assert pd.read_csv(out, keep_default_na=False)["l0"].tolist() == again.table["l0"].tolist()
    # the same Sobol points as the larger study: its first rows
    assert again.table["l0"].tolist() == study.table["l0"].tolist()[:4]


def test_a_spec_file_and_a_mapping_give_the_same_study(tmp_path: Path) -> None:
    text = 'samples = 4\ngrid = 40\nmetrics = ["workspace"]\n[tolerance]\nl0 = 1e-4\n'
    (tmp_path / "study.toml").write_text(text)
    assert parse_spec(text) == spec_from_mapping({"samples": 4, "grid": 40, "metrics": ["workspace"],
                                                  "tolerance": {"l0": 1e-4}})
    from_file = tdesign.robustness_study("fig5", tmp_path / "study.toml")
    assert from_file.samples == 4


def test_a_study_without_tolerances_is_refused_before_work() -> None:
    with pytest.raises(InputError, match="no tolerance"):
        tdesign.robustness_study("fig5", {"samples": 4, "grid": 40})
    with pytest.raises(InputError, match="samples"):
        tdesign.robustness_study("fig5", {"samples": 0, "tolerance": {"l0": 1e-4}})


def _keys(study: Any) -> list[str]:
    return [k for k in study.summary["statistics"] if study.summary["statistics"][k]["p50"] is not None]


def test_every_numeric_metric_has_statistics(study: RobustnessStudy) -> None:
    assert {"narrow_joint_fraction", "modulation_range", "k_perp_max"} <= set(_keys(study))
