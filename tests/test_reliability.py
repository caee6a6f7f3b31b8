"""Sweeps that survive crashes and each other; bounded sizes; exit codes; schedulers at fault.

Each test asserts the exit code, the one-line message and that nothing was lost: the
resumed or finished CSV is byte for byte the uninterrupted reference.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from test_cli_sweep import LONG, _default_sigint  # the same long sweep as the kill/resume tests
from typer.testing import CliRunner

from tdesign.cli import app
from tdesign.sweep import parse_spec, plan
from tdesign.sweep_run import journal_path, read_journal, row_digest, run_sweep

runner = CliRunner()
ROOT = Path(__file__).resolve().parents[1]



@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, bytes]:
    """The spec and the bytes of its uninterrupted sweep."""
    folder = tmp_path_factory.mktemp("reference")
    spec = folder / "long.toml"
    spec.write_text(LONG, encoding="utf-8")
    out = folder / "ref.csv"
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(out), "--workers", "1", "--quiet"])
    assert res.exit_code == 0, res.output
    return spec, out.read_bytes()


def _start(spec: Path, out: Path, *extra: str) -> subprocess.Popen[str]:
    cmd = [sys.executable, "-m", "tdesign.cli", "sweep", str(spec), "--out", str(out), *extra]
    return subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, preexec_fn=_default_sigint)


def _wait_for_rows(journal: Path, proc: subprocess.Popen[str], rows: int) -> None:
    deadline = time.monotonic() + 120.0
    while time.monotonic() < deadline:
        if journal.exists() and len(read_journal(journal).rows) >= rows:
            return
        assert proc.poll() is None, "the sweep finished before it could be interrupted"
        time.sleep(0.02)
    raise AssertionError("the journal never filled")


def _children() -> dict[int, list[int]]:
    tree: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        tree.setdefault(ppid, []).append(int(entry.name))
    return tree


def _descendants(pid: int) -> list[int]:
    tree, out, todo = _children(), [], [pid]
    while todo:
        for child in tree.get(todo.pop(), []):
            out.append(child)
            todo.append(child)
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _wait_gone(pids: list[int], seconds: float = 30.0) -> list[int]:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        left = [p for p in pids if _alive(p)]
        if not left:
            return []
        time.sleep(0.1)
    return [p for p in pids if _alive(p)]


def _resume(spec: Path, out: Path) -> None:
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(out), "--workers", "1", "--resume",
                              "--quiet"])
    assert res.exit_code == 0, res.output


# ---- crashes ---------------------------------------------------------------------------


def test_kill_9_leaves_no_process_behind_and_the_sweep_resumes(
    tmp_path: Path, reference: tuple[Path, bytes]
) -> None:
    spec, expected = reference
    out = tmp_path / "s.csv"
    proc = _start(spec, out, "--workers", "2")
    _wait_for_rows(journal_path(out), proc, 10)
    family = _descendants(proc.pid)
    assert len(family) >= 3  # fork server, resource tracker, two workers
    proc.kill()
    proc.wait(timeout=60)  # not communicate(): an orphan would hold the pipes open
    left = _wait_gone(family)
    for stream in (proc.stdout, proc.stderr):
        assert stream is not None
        stream.close()
    assert left == []
    assert not out.exists()
    _resume(spec, out)
    assert out.read_bytes() == expected
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.csv", "s.csv.meta.json"]  # no journal, no lock


def test_sigterm_is_handled_like_ctrl_c(tmp_path: Path, reference: tuple[Path, bytes]) -> None:
    spec, expected = reference
    out = tmp_path / "s.csv"
    proc = _start(spec, out, "--workers", "2")
    _wait_for_rows(journal_path(out), proc, 10)
    family = _descendants(proc.pid)
    proc.terminate()
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143
    lines = err.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("terminated: ")
    assert "designs are saved in" in lines[0]
    assert "--resume" in lines[0]
    assert _wait_gone(family) == []
    assert len(read_journal(journal_path(out)).rows) >= 10
    _resume(spec, out)
    assert out.read_bytes() == expected


def test_a_killed_worker_is_replaced_and_the_run_goes_on(
    tmp_path: Path, reference: tuple[Path, bytes]
) -> None:
    spec, expected = reference
    out = tmp_path / "s.csv"
    proc = _start(spec, out, "--workers", "2", "--quiet")
    _wait_for_rows(journal_path(out), proc, 10)
    children = set(_children().get(proc.pid, []))
    workers = [p for p in _descendants(proc.pid) if p not in children]  # forked by the server
    assert workers
    os.kill(workers[0], signal.SIGKILL)
    stdout, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert err.strip().splitlines() == [
        "warning: a worker process died; started a new one and ran its "
        + err.split("ran its ", 1)[1].split()[0] + " task(s) again"
    ]
    assert "160 designs" in stdout
    assert out.read_bytes() == expected


def test_two_sweeps_on_one_output_the_second_is_refused(
    tmp_path: Path, reference: tuple[Path, bytes]
) -> None:
    spec, expected = reference
    out = tmp_path / "s.csv"
    first = _start(spec, out, "--workers", "1", "--quiet")
    _wait_for_rows(journal_path(out), first, 5)
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(out), "--workers", "1", "--resume"])
    assert res.exit_code == 2
    assert res.output.strip().splitlines() == [
        f"error: {out}: another tdesign run (pid {first.pid}) is writing this output; "
        "wait for it to finish or choose another output"
    ]
    _, err = first.communicate(timeout=120)
    assert first.returncode == 0, err
    assert out.read_bytes() == expected
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.csv", "s.csv.meta.json"]


# ---- the journal -------------------------------------------------------------------------


def _partial_journal(spec: Path, out: Path, rows: int) -> Path:
    """A journal of ``rows`` or more designs, left by an interrupted run."""
    the_plan = plan(parse_spec(spec.read_text(encoding="utf-8")), _base())

    def stop(done: int, total: int) -> None:
        if done >= rows:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(the_plan, out, workers=1, progress=stop)
    return journal_path(out)


def _base() -> object:
    from tdesign.design import load_design

    return load_design("fig5")


def test_corrupt_and_edited_rows_are_reported_and_computed_again(
    tmp_path: Path, reference: tuple[Path, bytes]
) -> None:
    spec, expected = reference
    out = tmp_path / "s.csv"
    journal = _partial_journal(spec, out, 40)
    lines = journal.read_text(encoding="utf-8").splitlines(keepends=True)
    edited = json.loads(lines[2])
    edited["joint_fraction"] = 0.5  # an altered value, checksum kept as it was
    lines[2] = json.dumps(edited, separators=(",", ":")) + "\n"
    lines[5] = '{"index": 4, "l0": 0.0' + "\n"  # a corrupt middle line
    journal.write_text("".join(lines), encoding="utf-8")
    found = read_journal(journal)
    assert found.rejected == [3, 6]
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(out), "--workers", "1", "--resume",
                              "--quiet"])
    assert res.exit_code == 0, res.output
    assert f"warning: {journal}: 2 row(s) corrupt or edited (line 3, 6); they are computed again" in res.output
    assert out.read_bytes() == expected


def test_row_digest_covers_every_field() -> None:
    row = {"index": 3, "l0": 0.01, "joint_fraction": 0.25, "error": ""}
    assert row_digest(row) == row_digest(dict(reversed(list(row.items()))))
    for key, value in (("index", 4), ("l0", 0.010000000000000002), ("error", "x")):
        assert row_digest({**row, key: value}) != row_digest(row)


def test_resume_of_a_finished_output_does_nothing(tmp_path: Path, reference: tuple[Path, bytes]) -> None:
    spec, expected = reference
    out = tmp_path / "s.csv"
    out.write_bytes(expected)
    before = out.stat().st_mtime_ns
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(out), "--resume"])
    assert res.exit_code == 0
    assert res.output.strip().splitlines() == [
        f"sweep: {out} is complete and has no journal: nothing to resume "
        "(remove it to run the sweep again)"
    ]
    assert out.stat().st_mtime_ns == before


# ---- schedulers at fault -----------------------------------------------------------------


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture
def silent_server() -> Iterator[int]:
    """A TCP server on a free port that accepts and never says a word (not Dask)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen(8)
        yield int(s.getsockname()[1])


def _sweep_small(tmp_path: Path, *extra: str) -> list[str]:
    return ["sweep", "--base", "fig5", "--param", "l0=0.01,0.02", "--grid", "20",
            "--out", str(tmp_path / "o.csv"), *extra]


@pytest.mark.parametrize(
    ("address", "message"),
    [
        ("tcp://127.0.0.1:{free}", "error: --scheduler: cannot reach tcp://127.0.0.1:{free}: Connection refused"),
        ("tcp://127.0.0.1:99999", "error: --scheduler: port must be 1 to 65535, got 99999"),
        ("localhost", "error: --scheduler: expected an address tcp://HOST:PORT, got 'localhost'"),
        ("tcp://a b:1", "error: --scheduler: expected an address tcp://HOST:PORT, got 'tcp://a b:1'"),
    ],
)
def test_bad_or_unreachable_scheduler_is_one_line_and_leaves_nothing(
    tmp_path: Path, address: str, message: str
) -> None:
    pytest.importorskip("distributed")
    free = str(_free_port())
    res = runner.invoke(app, _sweep_small(tmp_path, "--scheduler", address.replace("{free}", free)))
    assert res.exit_code == 2
    assert res.output.strip().splitlines() == [message.replace("{free}", free)]
    assert list(tmp_path.iterdir()) == []  # no journal, no lock: the next plain run is not refused
    res = runner.invoke(app, _sweep_small(tmp_path, "--workers", "1", "--quiet"))
    assert res.exit_code == 0, res.output


def test_a_server_that_is_not_dask_is_refused_within_the_timeout(
    tmp_path: Path, silent_server: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    pytest.importorskip("distributed")
    import tdesign.sweep_run

    monkeypatch.setattr(tdesign.sweep_run, "CONNECT_TIMEOUT", 1.0)
    address = f"tcp://127.0.0.1:{silent_server}"
    res = runner.invoke(app, _sweep_small(tmp_path, "--scheduler", address))
    assert res.exit_code == 2
    assert res.output.strip().splitlines() == [
        f"error: --scheduler: {address} is not a Dask scheduler (heard nothing within 1 s)"
    ]
    assert list(tmp_path.iterdir()) == []


CLUSTER = """
import sys, time
if __name__ == "__main__":
    from distributed import LocalCluster
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                      scheduler_port=0, dashboard_address=None, worker_dashboard_address=None) as c:
        print(c.scheduler_address, flush=True)
        time.sleep(300)
"""


def test_a_scheduler_killed_mid_run_is_one_line_and_the_sweep_resumes(
    tmp_path: Path, reference: tuple[Path, bytes]
) -> None:
    pytest.importorskip("distributed")
    spec, expected = reference
    script = tmp_path / "cluster.py"
    script.write_text(CLUSTER, encoding="utf-8")
    cluster = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE,
                               stderr=subprocess.DEVNULL, text=True, start_new_session=True)
    try:
        assert cluster.stdout is not None
        address = cluster.stdout.readline().strip()
        out = tmp_path / "s.csv"
        proc = _start(spec, out, "--scheduler", address, "--quiet")
        _wait_for_rows(journal_path(out), proc, 10)
        os.killpg(cluster.pid, signal.SIGKILL)
        _, err = proc.communicate(timeout=120)
    finally:
        if cluster.poll() is None:
            os.killpg(cluster.pid, signal.SIGKILL)
        cluster.communicate()
    assert proc.returncode == 1
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"error: lost the Dask scheduler {address} (")
    assert "--resume" in lines[0]
    _resume(spec, out)
    assert out.read_bytes() == expected


# ---- sizes and bad input: refused before any work ------------------------------------------


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["workspace", "fig1a", "--grid", "1000000"], "error: --grid: grid 1000000 would take about 278 h"),
        (["evaluate", "fig1a", "--grid", "1000000"], "error: --grid: grid 1000000 would take about 278 h"),
        (["workspace", "fig1a", "--grid", "200000"],
         "error: --grid: needs about 400 GB of memory (grid 200000, 10 bytes a cell), more than the"),
        (["curves", "fig1a", "--resolution", "1000000"], "error: --resolution: needs about 270 TB of memory"),
        (["sweep", "--base", "fig5", "--param", "l0=0.01:0.02:1000000000", "--out", "{d}/o.csv"],
         "error: --param l0: 1000000000 designs exceed the limit of 1000000 a sweep"),
        (["sweep", "--base", "fig5", "--param", "l0=0.01:0.02:2000", "--param", "h1=0.02:0.04:2000",
          "--out", "{d}/o.csv"], "error: params: 4000000 designs exceed the limit"),
        (["sweep", "--base", "fig5", "--param", "l0=0.01:0.02", "--samples", "2000000",
          "--out", "{d}/o.csv"], "error: samples: 2000000 designs exceed the limit"),
        (["sweep", "--base", "fig5", "--param", "l0=0.01", "--grid", "1000000", "--out", "{d}/o.csv"],
         "error: grid: grid 1000000 would take about 278 h"),
        (["evaluate", "fig5", "--ratio", "-1"], "error: --ratio: must be a positive finite number, got -1.0"),
        (["evaluate", "fig5", "--delta", "nan"], "error: --delta: must be a positive finite number, got nan"),
        (["sweep", "--base", "fig5", "--param", "l0=0.01:0.02:inf", "--out", "{d}/o.csv"],
         "error: --param l0: num must be an integer, got 'inf'"),
        (["workspace", "fig5", "--grid", "20", "--plot", "{d}/out.txt"],
         "error: --plot {d}/out.txt: a figure must end in .png, .pdf, .svg"),
        (["sweep", "--base", "fig5", "--param", "l0=0.01", "--workers", "0", "--out", "{d}/o.csv"],
         "error: --workers: must be at least 1, got 0"),
    ],
)
def test_oversized_and_bad_input_exit_2_with_one_line_and_no_file(
    tmp_path: Path, args: list[str], needle: str
) -> None:
    argv = [a.replace("{d}", str(tmp_path)) for a in args]
    res = runner.invoke(app, argv)
    assert res.exit_code == 2, res.output
    lines = res.output.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith(needle.replace("{d}", str(tmp_path))), lines[0]
    assert list(tmp_path.iterdir()) == []


def test_a_sweep_where_every_design_failed_exits_3_and_writes_the_table(tmp_path: Path) -> None:
    out = tmp_path / "o.csv"
    res = runner.invoke(app, ["sweep", "--base", "fig5", "--param", "h1=-0.01,-0.02", "--grid", "20",
                              "--out", str(out), "--workers", "1", "--quiet"])
    assert res.exit_code == 3
    assert "2 failed" in res.output
    import pandas as pd

    frame = pd.read_csv(out, keep_default_na=False)
    assert frame["error"].str.contains("h1: must be positive").all()


def test_a_workspace_of_the_limit_size_is_accepted_by_the_estimate() -> None:
    from tdesign.limits import available_memory, check_grid

    assert available_memory() > 0
    assert check_grid("--grid", 2000) == 2000  # 320 MB: every machine that runs the tests
