"""The report's reproduction table: every checked claim of the paper passes (coarser grids)."""

from __future__ import annotations

import pytest

from tdesign.reproduction import Claim, polynomial_rows, reproduction_rows, section5_rows


@pytest.fixture(scope="module")
def rows() -> list[dict[str, object]]:
    """The reproduction rows on coarser grids than the report's (same logic)."""
    return reproduction_rows(grid=400, resolution=360)


def test_every_paper_claim_is_reproduced(rows: list[dict[str, object]]) -> None:
    failed = [f"§{r['section']} {r['quantity']}: paper {r['paper']}, ours {r['ours']}"
              for r in rows if not r["pass"]]
    assert not failed, "\n".join(failed)


def test_reproduction_covers_every_section(rows: list[dict[str, object]]) -> None:
    assert {r["section"] for r in rows} == {"3", "4", "5"}
    assert len(rows) >= 25


def test_section5_rows_pass_with_explicit_tolerances() -> None:
    rows = section5_rows()
    # the paper's five quantities and the four of the stiffness at P, at both force sets
    assert len(rows) == 18
    assert {r["source"] for r in rows} == {"paper", "model"}
    assert all(r["pass"] for r in rows)
    assert all(r["tolerance"].split()[0] in {"abs", "rel"} for r in rows)


def test_parallel_singularity_factors_match_the_paper() -> None:
    by_key = {(r["design"], r["curve"]): r for r in polynomial_rows()}
    assert by_key[("fig1a", "parallel")]["factor_degrees"] == "10"
    assert by_key[("fig5", "parallel")]["factor_degrees"] == "4+6"


def test_a_failed_claim_is_reported_as_failed() -> None:
    claim = Claim("5", "q", "1", "2", "abs 0", passed=False)
    assert claim.to_dict()["pass"] is False
