"""Size limits per command, from what each really costs: refused before any work with the
estimate and the limit, one line, exit 2; a certified run short of its precision exits 3."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from tdesign import limits
from tdesign.cli import app
from tdesign.errors import InputError

runner = CliRunner()
GB = 1_000_000_000


@pytest.fixture
def four_gb(monkeypatch: pytest.MonkeyPatch) -> None:
    """A machine with 4 GB available, whatever this one has."""
    monkeypatch.setattr(limits, "available_memory", lambda: 4 * GB)


def _refused(argv: list[str], *words: str) -> str:
    res = runner.invoke(app, argv)
    assert res.exit_code == 2, res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert lines[0].startswith("error: "), res.stderr
    for word in words:
        assert word in lines[0], lines[0]
    return lines[0]


def test_each_computation_has_its_own_cost_a_cell() -> None:
    assert limits.bytes_per_cell() == limits.WORKSPACE_BYTES_PER_CELL == 10
    assert limits.bytes_per_cell(capacity=True) == limits.CAPACITY_BYTES_PER_CELL == 90
    assert limits.bytes_per_cell(wrench=True) == limits.WRENCH_BYTES_PER_CELL == 170
    assert limits.bytes_per_cell(csv=True) == 10 + limits.CSV_BYTES_PER_CELL
    assert limits.metrics_bytes_per_cell(("workspace", "modulation")) == 10
    assert limits.metrics_bytes_per_cell(("workspace", "capacity")) == 90
    assert limits.metrics_bytes_per_cell(("capacity",), wrench=object()) == 170


def test_a_grid_plain_workspace_can_afford_is_refused_where_it_costs_more(four_gb: None) -> None:
    grid = 6000  # 36 million cells: 360 MB plain, 3.2 GB for capacity, 11.9 GB with a CSV
    assert limits.check_grid("--grid", grid) == grid
    assert limits.check_grid("--grid", grid, per_cell=limits.bytes_per_cell(capacity=True)) == grid
    with pytest.raises(InputError, match=r"needs about 11.9 GB of memory \(grid 6000, 330 bytes a cell\), "
                                         r"more than the 4 GB available"):
        limits.check_grid("--grid", grid, per_cell=limits.bytes_per_cell(csv=True))
    with pytest.raises(InputError, match=r"6.12 GB .*170 bytes a cell"):
        limits.check_grid("--grid", grid, per_cell=limits.bytes_per_cell(wrench=True))
    with pytest.raises(InputError, match=r"6.48 GB .*90 bytes a cell, 2 workers"):
        limits.check_grid("--grid", grid, copies=2, per_cell=limits.bytes_per_cell(capacity=True))


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["capacity", "fig5", "--grid", "8000"], ("--grid", "5.76 GB", "90 bytes a cell", "4 GB available")),
        (["workspace", "fig5", "--grid", "4000", "--csv", "{tmp}/w.csv"], ("5.28 GB", "330 bytes a cell")),
        (["workspace", "fig5", "--grid", "6000", "--force-disc", "1"], ("6.12 GB", "170 bytes a cell")),
        (["evaluate", "fig5", "--grid", "8000", "--metrics", "capacity"], ("5.76 GB", "90 bytes a cell")),
        (["capacity", "fig5", "--grid", "48000"], ("207 GB",)),
    ],
)
def test_the_cli_refuses_a_grid_by_what_that_command_costs(
    four_gb: None, tmp_path: Path, argv: list[str], words: tuple[str, ...]
) -> None:
    _refused([a.format(tmp=tmp_path) for a in argv], *words)
    assert list(tmp_path.iterdir()) == []


def test_a_sweep_counts_the_capacity_group_and_its_workers(four_gb: None, tmp_path: Path) -> None:
    spec = tmp_path / "s.toml"
    spec.write_text('base = "fig5"\ngrid = 5000\nmetrics = ["capacity"]\n[params]\nl0 = [0.01, 0.011]\n',
                    encoding="utf-8")
    _refused(["sweep", str(spec), "--out", str(tmp_path / "s.csv"), "--workers", "2"],
             "grid:", "4.5 GB", "90 bytes a cell, 2 workers")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]


def test_a_csv_the_disk_cannot_hold_is_refused(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    import shutil
    from collections import namedtuple

    usage = namedtuple("usage", "total used free")
    monkeypatch.setattr(shutil, "disk_usage", lambda path: usage(10**9, 10**9 - 10**6, 10**6))
    _refused(["workspace", "fig5", "--grid", "200", "--csv", str(tmp_path / "w.csv")],
             "--csv", "would be about 5 MB, more than the 1 MB free")
    assert list(tmp_path.iterdir()) == []


def test_an_optimisation_population_is_bounded_like_sweep_samples(tmp_path: Path) -> None:
    spec = tmp_path / "o.toml"
    spec.write_text('base = "fig5"\ngrid = 600\n[params]\nl0 = { min = 0.009, max = 0.011 }\n'
                    "[search]\npopsize = 100000000\nmaxiter = 2\n", encoding="utf-8")
    _refused(["optimise", str(spec), "--out", str(tmp_path / "b.toml")],
             "search.popsize", "3e+08 evaluations", "limit of 1000000")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o.toml"]


def test_a_precision_below_what_the_certifier_can_reach_is_refused() -> None:
    _refused(["workspace", "fig5", "--grid", "20", "--certified", "--precision", "1e-300"],
             "--precision", "must be in [1e-12, 1)")


def test_a_certified_run_short_of_its_precision_says_so_and_exits_3(monkeypatch: pytest.MonkeyPatch) -> None:
    import tdesign.certified as certified

    monkeypatch.setattr(certified, "MAX_LEVEL", 3)  # the subdivision stops long before 1e-6
    res = runner.invoke(app, ["workspace", "fig1a", "--grid", "40", "--certified", "--precision", "1e-6"])
    assert res.exit_code == 3, res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("certified: stopped short of --precision 1e-06 at a gap of ")
    assert "certified: joint area in [" in res.stdout  # the bounds that hold are still reported
