"""``tdesign sweep`` and ``tdesign evaluate`` end to end: agreement, kill and resume, Dask."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from tdesign.cli import app
from tdesign.sweep_run import journal_path, read_journal

runner = CliRunner()
ROOT = Path(__file__).resolve().parents[1]

SMALL = """
base = "fig5"
grid = 60
metrics = ["workspace", "modulation"]

[params]
l0 = [0.01, 0.02]
h1 = [0.05, -0.01]
"""


def _write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def test_sweep_rows_equal_evaluate_of_each_design(tmp_path: Path) -> None:
    spec = _write(tmp_path / "s.toml", SMALL)
    out = tmp_path / "s.csv"
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(out), "--workers", "1"])
    assert res.exit_code == 3, res.output  # completed, with failed rows (h1 < 0)
    assert "2 failed" in res.output
    frame = pd.read_csv(out, keep_default_na=False)
    assert frame["index"].tolist() == [0, 1, 2, 3]
    for _, row in frame.iterrows():
        if row["h1"] < 0:
            assert "h1: must be positive" in row["error"]
            continue
        path = tmp_path / f"e{row['index']}.json"
        args = ["evaluate", "fig5", "--grid", "60", "--json", str(path),
                "--set", f"l0={row['l0']}", "--set", f"h1={row['h1']}"]
        res = runner.invoke(app, args)
        assert res.exit_code == 0, res.output
        expected = json.loads(path.read_text(encoding="utf-8"))
        assert row["error"] == ""
        assert row["modulation_status"] == expected["modulation_status"] == "ok"
        for key, value in expected.items():
            if key in frame.columns and isinstance(value, int | float):
                # the CSV holds 12 significant digits
                assert float(row[key]) == pytest.approx(value, rel=1e-11, abs=1e-300), key


def test_sweep_without_spec_from_base_and_params(tmp_path: Path) -> None:
    out = tmp_path / "s.csv"
    plot = tmp_path / "s.png"
    res = runner.invoke(app, [
        "sweep", "--base", "fig5", "--param", "l0=0.005:0.03:4", "--param", "h1=0.04,0.06",
        "--grid", "40", "--metrics", "workspace", "--out", str(out), "--workers", "1",
        "--plot", str(plot), "--quiet",
    ])
    assert res.exit_code == 0, res.output
    frame = pd.read_csv(out)
    assert list(frame.columns[:3]) == ["index", "l0", "h1"]
    assert len(frame) == 8
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    ("text", "name"),
    [
        ("[params]\nlength = [0.01]\n", "params.length"),
        ("[params]\nl0 = []\n", "params.l0"),
        ("[params]\nl0 = {min = 0.03, max = 0.01, num = 3}\n", "params.l0"),
        ("colour = 1\n[params]\nl0 = [0.01]\n", "colour"),
    ],
)
def test_bad_specs_exit_2_naming_the_key(tmp_path: Path, text: str, name: str) -> None:
    spec = _write(tmp_path / "bad.toml", text)
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(tmp_path / "o.csv")])
    assert res.exit_code == 2
    lines = res.output.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith(f"error: {name}:")
    assert not (tmp_path / "o.csv").exists()


def test_bad_cli_param_exits_2(tmp_path: Path) -> None:
    res = runner.invoke(app, ["sweep", "--base", "fig5", "--param", "l0=0.03:0.01:3",
                              "--out", str(tmp_path / "o.csv")])
    assert res.exit_code == 2
    assert "--param l0" in res.output


def test_service_condition_options_equal_the_spec_keys(tmp_path: Path) -> None:
    """--k-floor and --load set the spec's k_floor and load: the same rows as the spec
    spelling them, and the low end of the reference-like design held by the floor."""
    spec = _write(tmp_path / "s.toml", 'base = "fig5"\ngrid = 60\nmetrics = ["modulation"]\n'
                  "k_floor = 500.0\nload = 0.05\n[params]\nl0 = [0.01, 0.02]\n")
    by_spec, by_options = tmp_path / "spec.csv", tmp_path / "options.csv"
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(by_spec), "--workers", "1"])
    assert res.exit_code == 0, res.output
    res = runner.invoke(app, [
        "sweep", "--base", "fig5", "--param", "l0=0.01,0.02", "--grid", "60",
        "--metrics", "modulation", "--k-floor", "500", "--load", "0.05",
        "--out", str(by_options), "--workers", "1"])
    assert res.exit_code == 0, res.output
    a, b = pd.read_csv(by_spec), pd.read_csv(by_options)
    pd.testing.assert_frame_equal(a, b)
    plain = tmp_path / "plain.csv"
    res = runner.invoke(app, ["sweep", "--base", "fig5", "--param", "l0=0.01,0.02", "--grid",
                              "60", "--metrics", "modulation", "--out", str(plain), "--workers", "1"])
    assert res.exit_code == 0, res.output
    # the load bounds the top end, which t_central sets without it
    assert (b["f_max_limit"] == "load").all()
    assert (pd.read_csv(plain)["f_max_limit"] == "t_central").all()
    assert (b["f_max"] < pd.read_csv(plain)["f_max"]).all()


@pytest.mark.parametrize(("option", "value"), [("--k-floor", "-1"), ("--load", "-0.5")])
def test_negative_service_condition_options_exit_2(tmp_path: Path, option: str, value: str) -> None:
    res = runner.invoke(app, ["sweep", "--base", "fig5", "--param", "l0=0.01,0.02",
                              option, value, "--out", str(tmp_path / "o.csv")])
    assert res.exit_code == 2
    assert len(res.output.strip().splitlines()) == 1
    assert not (tmp_path / "o.csv").exists()


def _cmd(spec: Path, out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "tdesign.cli", "sweep", str(spec), "--out", str(out), *extra]


LONG = """
base = "fig5"
grid = 80
metrics = ["workspace"]

[params]
l0 = {min = 0.005, max = 0.03, num = 20}
h1 = {min = 0.03, max = 0.07, num = 8}
"""


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _wait_for_rows(journal: Path, proc: subprocess.Popen[bytes], rows: int) -> None:
    deadline = time.monotonic() + 60.0
    while time.monotonic() < deadline:
        if journal.exists() and len(read_journal(journal).rows) >= rows:
            return  # the header is written atomically, so a journal is always readable
        assert proc.poll() is None, "the sweep finished before it could be interrupted"
        time.sleep(0.02)
    raise AssertionError("the journal never filled")


def test_kill_9_then_resume_gives_the_uninterrupted_file(tmp_path: Path) -> None:
    spec = _write(tmp_path / "long.toml", LONG)
    reference = tmp_path / "ref.csv"
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(reference), "--workers", "1"])
    assert res.exit_code == 0, res.output

    out = tmp_path / "s.csv"
    journal = journal_path(out)
    proc = subprocess.Popen(_cmd(spec, out, "--workers", "1"), cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _wait_for_rows(journal, proc, 20)
    proc.kill()
    proc.wait()
    assert proc.returncode == -signal.SIGKILL
    done = len(read_journal(journal).rows)
    assert 20 <= done < 160
    assert not out.exists()

    # without --resume the journal is refused; with a changed spec too
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(out), "--workers", "1"])
    assert res.exit_code == 2
    assert "--resume" in res.output
    changed = _write(tmp_path / "changed.toml", LONG.replace("grid = 80", "grid = 81"))
    res = runner.invoke(app, ["sweep", str(changed), "--out", str(out), "--resume"])
    assert res.exit_code == 2
    assert "changed" in res.output
    assert journal.exists()

    res = runner.invoke(app, ["sweep", str(spec), "--out", str(out), "--workers", "2", "--resume"])
    assert res.exit_code == 0, res.output
    assert f"{done} from the journal" in res.output
    assert out.read_bytes() == reference.read_bytes()
    assert not journal.exists()


def test_ctrl_c_exits_130_keeps_the_journal_and_says_how_to_resume(tmp_path: Path) -> None:
    spec = _write(tmp_path / "long.toml", LONG)
    out = tmp_path / "s.csv"
    journal = journal_path(out)
    # a background pytest inherits SIGINT ignored; the sweep must get Python's default
    proc = subprocess.Popen(_cmd(spec, out, "--workers", "2"), cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=_default_sigint)
    _wait_for_rows(journal, proc, 10)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130
    assert "--resume" in err.decode()
    assert "Traceback" not in err.decode()
    assert len(read_journal(journal).rows) >= 10
    assert not out.exists()


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
@pytest.mark.filterwarnings("ignore::ResourceWarning")
@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_dask_local_cluster_gives_the_same_file(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    spec = _write(tmp_path / "s.toml", SMALL.replace(
        'metrics = ["workspace", "modulation"]', 'metrics = ["workspace"]'
    ).replace("l0 = [0.01, 0.02]", "l0 = [0.005, 0.01, 0.015, 0.02, 0.025]"))
    local = tmp_path / "local.csv"
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(local), "--workers", "1"])
    assert res.exit_code == 3, res.output  # h1 < 0 fails: done, with failed rows
    remote = tmp_path / "dask.csv"
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", scheduler_port=0,
        dashboard_address=None, worker_dashboard_address=None,  # every port free, no dashboard
    ) as cluster:
        res = runner.invoke(app, ["sweep", str(spec), "--out", str(remote),
                                  "--scheduler", cluster.scheduler_address])
    assert res.exit_code == 3, res.output
    assert remote.read_bytes() == local.read_bytes()


def test_unreachable_scheduler_is_one_line(tmp_path: Path) -> None:
    pytest.importorskip("distributed")
    import dask

    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}):
        res = runner.invoke(app, ["sweep", "--base", "fig5", "--param", "l0=0.01",
                                  "--out", str(tmp_path / "o.csv"), "--grid", "20",
                                  "--scheduler", "tcp://127.0.0.1:9"])
    assert res.exit_code == 2
    assert res.output.strip().startswith("error: --scheduler")


def test_evaluate_prints_and_writes_json(tmp_path: Path) -> None:
    path = tmp_path / "e.json"
    res = runner.invoke(app, ["evaluate", "fig1a", "--grid", "50", "--metrics", "workspace",
                              "--json", str(path)])
    assert res.exit_code == 0, res.output
    data = json.loads(path.read_text(encoding="utf-8"))
    assert data["grid"] == 50
    assert data["design"]["name"] == "fig1a"
    assert "joint_fraction" in res.output
    assert "f_lo" not in data
    res = runner.invoke(app, ["evaluate", "fig1a", "--set", "l0=-1"])
    assert res.exit_code == 2
    assert "l0" in res.output


def test_summary_plot_layout_follows_the_number_of_parameters() -> None:
    from tdesign.plots.sweep import plot_sweep

    grid = [(a, b) for a in (1.0, 2.0, 3.0) for b in (10.0, 20.0)]
    frame = pd.DataFrame({
        "index": range(6), "l0": [a for a, _ in grid], "h1": [b for _, b in grid],
        "mass": [0.1, 0.2, 0.3, 0.4, 0.5, 0.6],
        "joint_fraction": [0.1, 0.2, 0.3, 0.4, 0.5, 0.6], "n_components": [1] * 6,
        "error": [""] * 6,
    })
    one = plot_sweep(frame.iloc[::2], ["l0"])
    assert sum(ax.get_visible() for ax in one.axes) == 1  # n_components is constant
    assert "constant: n_components = 1" in one._suptitle.get_text()
    two = plot_sweep(frame, ["l0", "h1"])
    assert len(two.axes[0].collections) == 1  # a heat map (pcolormesh) and its colour bar
    assert len(two.axes) == 2
    three = plot_sweep(frame, ["l0", "h1", "mass"])
    assert len(three.axes) == 3  # one metric row x three parameter columns


STACK_SMALL = """
base = "s2"
grid = 10
tip_cells = 24
tip_grid = 12
metrics = ["workspace", "modulation", "stiffness"]
forces = [20, 10, 20, 10]

[params]
"module.2.l0" = [0.008, 0.012]
mass = [0.03]
"""


def test_stack_sweep_rows_equal_evaluate_of_each_stack(tmp_path: Path) -> None:
    spec = _write(tmp_path / "s.toml", STACK_SMALL)
    out = tmp_path / "s.csv"
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(out), "--workers", "1", "--quiet"])
    assert res.exit_code == 0, res.output
    frame = pd.read_csv(out, keep_default_na=False)
    assert list(frame.columns[:3]) == ["index", "module.2.l0", "mass"]
    assert {"joint_fraction", "module_2_limited_fraction", "tip_area_m2", "k_tip_min_lo"} <= set(frame.columns)
    assert "cartesian_area_m2" not in frame.columns  # a single module's column
    for _, row in frame.iterrows():
        path = tmp_path / f"e{row['index']}.json"
        res = runner.invoke(app, ["evaluate", "s2", "--grid", "10", "--tip-cells", "24", "--tip-grid", "12",
                                  "--set", f"module.2.l0={row['module.2.l0']}", "--set", f"mass={row['mass']}",
                                  "--forces", "20,10,20,10", "--json", str(path), "--quiet"])
        assert res.exit_code == 0, res.output
        expected = json.loads(path.read_text(encoding="utf-8"))
        assert row["error"] == ""
        assert row["tip_modulation_status"] == expected["tip_modulation_status"] == "ok"
        assert row["joint_method"] == expected["joint_method"] == "grid"
        assert row["stiffness_status"] == expected["stiffness_status"] == "ok"
        compared = 0
        for key in frame.columns:
            value = expected.get(key)
            if isinstance(value, bool):
                assert bool(row[key]) is value, key
                compared += 1
            elif isinstance(value, int | float) and key != "index":
                # the CSV holds 12 significant digits
                assert float(row[key]) == pytest.approx(value, rel=1e-11, abs=1e-300), key
                compared += 1
        assert compared == len(frame.columns) - 9  # all but index, the 2 parameters and 6 strings
    # the stiffness columns are tdesign stiffness STACK's row of the same forces
    table = tmp_path / "k.csv"
    res = runner.invoke(app, ["stiffness", "s2", "--set", "module.2.l0=0.012", "--set", "mass=0.03",
                              "--forces", "20,10,20,10", "--csv", str(table)])
    assert res.exit_code == 0, res.output
    k = pd.read_csv(table).iloc[0]
    for key in ("tip_x", "tip_y", "tip_theta", "k_tip_max", "k_tip_min", "stable", "t_central_2"):
        assert float(frame[key].iloc[1]) == pytest.approx(float(k[key]), rel=1e-9), key  # its 10 digits


def test_one_module_stack_sweep_equals_the_design_sweep_on_shared_columns(tmp_path: Path) -> None:
    stack = _write(tmp_path / "one.toml", '[[module]]\nbase = "fig5"\n')
    tables = {}
    for kind, base in (("design", "fig5"), ("stack", str(stack))):
        out = tmp_path / f"{kind}.csv"
        res = runner.invoke(app, ["sweep", "--base", base, "--param", "l0=0.008,0.012", "--param", "h1=0.05",
                                  "--grid", "48", "--metrics", "workspace", "--out", str(out),
                                  "--workers", "1", "--quiet"])
        assert res.exit_code == 0, res.output
        tables[kind] = pd.read_csv(out, dtype=str, keep_default_na=False)
    shared = [c for c in tables["design"].columns if c in tables["stack"].columns]
    assert shared == ["index", "l0", "h1", "joint_fraction", "lp_poses", "error"]
    assert tables["design"][shared].equals(tables["stack"][shared])  # the same text, digit for digit


STACK_LONG = """
base = "s2"
grid = 8
tip_cells = 16
tip_grid = 8
metrics = ["workspace"]

[params]
"module.2.l0" = {min = 0.008, max = 0.012, num = 6}
"module.1.mass" = [0.01, 0.02, 0.03, 0.04]
"""


def test_stack_sweep_killed_then_resumed_gives_the_uninterrupted_file(tmp_path: Path) -> None:
    spec = _write(tmp_path / "long.toml", STACK_LONG)
    reference = tmp_path / "ref.csv"
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(reference), "--workers", "1", "--quiet"])
    assert res.exit_code == 0, res.output
    out = tmp_path / "s.csv"
    journal = journal_path(out)
    proc = subprocess.Popen(_cmd(spec, out, "--workers", "1"), cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _wait_for_rows(journal, proc, 4)
    proc.kill()
    proc.wait()
    assert proc.returncode == -signal.SIGKILL
    done = len(read_journal(journal).rows)
    assert 4 <= done < 24
    assert not out.exists()
    changed = _write(tmp_path / "changed.toml", STACK_LONG.replace("tip_cells = 16", "tip_cells = 18"))
    res = runner.invoke(app, ["sweep", str(changed), "--out", str(out), "--resume"])
    assert res.exit_code == 2  # the tip map is part of the plan
    assert "changed" in res.output
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(out), "--workers", "1", "--resume", "--quiet"])
    assert res.exit_code == 0, res.output
    assert f"{done} from the journal" in res.output
    assert out.read_bytes() == reference.read_bytes()
    assert not journal.exists()


@pytest.mark.parametrize(("args", "name"), [
    (["--base", "s2", "--param", "module.3.l0=0.01,0.02"], "params.module.3.l0: module index must be in 1..2"),
    (["--base", "s2", "--param", "module.0.l0=0.01"], "--param module.0.l0: module index must be at least 1"),
    (["--base", "s2", "--param", "module.2.colour=1,2"], "--param module.2.colour: unknown parameter"),
    (["--base", "s2", "--param", "module.x.l0=0.01"], "--param module.x.l0: module index must be an integer"),
    (["--base", "fig5", "--param", "module.1.l0=0.01"], "params.module.1.l0: module.K.FIELD needs a stack base"),
    (["--base", "s2", "--param", "l0=0.01", "--metrics", "capacity"], "metrics: 'capacity' is not a metric group"),
    (["--base", "s2", "--param", "l0=0.01", "--grid", "5000"], "grid: grid 5000 of the 4-torus exceeds"),
])
def test_bad_stack_sweeps_exit_2_in_one_line_before_any_work(tmp_path: Path, args: list[str], name: str) -> None:
    out = tmp_path / "o.csv"
    res = runner.invoke(app, ["sweep", *args, "--out", str(out), "--workers", "1"])
    assert res.exit_code == 2, res.output
    lines = res.output.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith(f"error: {name}"), lines[0]
    assert not out.exists()
    assert not journal_path(out).exists()


def test_bad_stack_spec_keys_exit_2(tmp_path: Path) -> None:
    spec = _write(tmp_path / "bad.toml", STACK_SMALL.replace('base = "s2"', 'base = "fig5"'))
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(tmp_path / "o.csv")])
    assert res.exit_code == 2
    assert res.output.strip().splitlines()[-1].startswith("error: params.module.2.l0: module.K.FIELD needs a stack")
    spec = _write(tmp_path / "bad2.toml", STACK_LONG.replace('"module.2.l0"', "l0").replace('"module.1.mass"', "h1"))
    res = runner.invoke(app, ["sweep", str(spec), "--base", "fig5", "--out", str(tmp_path / "o.csv")])
    assert res.exit_code == 2
    assert res.output.strip() == "error: tip_cells: only for a stack base"
    res = runner.invoke(app, ["sweep", "--base", "fig5", "--param", "l0=0.01", "--metrics", "stiffness",
                              "--out", str(tmp_path / "o.csv")])
    assert res.exit_code == 2
    assert res.output.strip().startswith("error: metrics: stiffness is a stack's metric group")
    cases = (
        (["--metrics", "stiffness"], "error: forces: the stiffness group needs 4 lateral forces"),
        (["--forces", "1,2,3,4"], "error: forces: only with the stiffness metric group"),
        (["--metrics", "stiffness", "--forces", "1,2"], "error: forces: a stack of 2 modules needs 4"),
        (["--metrics", "stiffness", "--forces", "1,2,3,-4"], "error: forces: lateral forces are"),
        (["--metrics", "stiffness", "--forces", "1,2,3,x"], "error: --forces: expected numbers"),
    )
    for extra, message in cases:
        res = runner.invoke(app, ["sweep", "--base", "s2", "--param", "l0=0.01", *extra,
                                  "--out", str(tmp_path / "o.csv")])
        assert res.exit_code == 2, extra
        assert res.output.strip().startswith(message), res.output
