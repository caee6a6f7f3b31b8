"""Per-design metrics: the flat record of sweeps, the optimiser and ``tdesign evaluate``."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tdesign.design import Design
from tdesign.errors import InputError
from tdesign.metrics import (
    MODULATION_KEYS,
    WORKSPACE_KEYS,
    check_metrics,
    evaluate,
    metric_names,
)
from tdesign.regions import narrow_extent
from tdesign.workspace import summarize


def test_workspace_record_has_every_key_finite_and_matches_summarize(fig5: Design) -> None:
    record = evaluate(fig5, grid=80, metrics=["workspace"])
    assert tuple(record) == WORKSPACE_KEYS
    assert all(math.isfinite(v) for v in record.values() if not isinstance(v, str))
    summary = summarize(fig5, 80).to_dict()
    for key in WORKSPACE_KEYS:
        if key in summary:
            assert record[key] == pytest.approx(summary[key], rel=0.0, abs=0.0)
    assert isinstance(record["n_components"], int)


def test_evaluate_is_deterministic(fig1a: Design) -> None:
    assert evaluate(fig1a, grid=60, metrics=["workspace"]) == evaluate(
        fig1a, grid=60, metrics=["workspace"]
    )


def test_narrow_extent_counts_theta_columns_across_the_seam() -> None:
    n = 40
    step = 2.0 * np.pi / n
    mask = np.zeros((n, n), dtype=bool)
    mask[0, 5:8] = True  # 3 cells
    mask[n - 1, 5:6] = True  # 1 cell, the other side of the theta seam
    mask[n - 1, 30] = True  # a second piece in the same column: 2 cells there
    span, width = narrow_extent(mask)
    assert span == pytest.approx(2 * step, rel=1e-14)
    assert width == pytest.approx((3 + 2) / 2 * step, rel=1e-14)
    assert narrow_extent(np.zeros((n, n), dtype=bool)) == (0.0, 0.0)


def test_narrow_extent_of_fig5_is_within_its_components(fig5: Design) -> None:
    record = evaluate(fig5, grid=600, metrics=["workspace"])
    comps = summarize(fig5, 600).narrow_components
    assert len(comps) == 2
    spans = [c.theta_range[1] - c.theta_range[0] for c in comps]
    # the narrow region is the two components plus the feasible cells of Q*'s cut disc
    disc = 2.0 * summarize(fig5, 600).regions.eps + 2.0 * np.pi / 600
    assert max(spans) - 1e-12 <= record["narrow_theta_span"] <= sum(spans) + disc + 1e-12
    assert 0.0 < record["narrow_mean_width"] <= 2.0 * np.pi


def test_modulation_record_ok_for_fig5(fig5: Design) -> None:
    record = evaluate(fig5, grid=60, metrics=["modulation"])
    assert tuple(record) == MODULATION_KEYS
    assert record["modulation_status"] == "ok"
    assert 0.0 < record["f_lo"] < record["f_max"] <= fig5.t_max
    assert record["modulation_range"] == pytest.approx(
        record["k_perp_max"] / record["k_perp_lo"], rel=1e-12
    )
    assert record["modulation_range_eig"] == pytest.approx(
        record["k2_max"] / record["k2_lo"], rel=1e-12
    )
    assert (record["f_lo_limit"], record["f_max_limit"]) == ("drift", "t_central")
    assert record["drift"] <= 1e-3 + 1e-12


def test_modulation_failure_is_a_status_with_zero_numbers(fig5: Design) -> None:
    record = evaluate(fig5.replace(t_max=0.3), grid=60, metrics=["modulation"])
    assert record["modulation_status"] not in ("", "ok")
    assert all(record[k] == 0.0 for k in MODULATION_KEYS[:-3])
    assert record["f_lo_limit"] == record["f_max_limit"] == ""


def test_metric_groups_are_checked_and_ordered() -> None:
    assert check_metrics(["modulation", "workspace"]) == ("workspace", "modulation")
    assert metric_names(["modulation"]) == MODULATION_KEYS
    with pytest.raises(InputError, match="metrics"):
        check_metrics(["stiffness"])
    with pytest.raises(InputError, match="metrics"):
        check_metrics([])
