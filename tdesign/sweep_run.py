"""Running a sweep: batched tasks on local processes or a Dask cluster, a journal, resume.

Execution
    The designs of a :class:`~tdesign.sweep.SweepPlan` are cut into chunks (a few to
    twenty designs) and each chunk is one task, :func:`evaluate_chunk`. Tasks run in
    this process (``workers=1``), on a :class:`~concurrent.futures.ProcessPoolExecutor`
    (``workers > 1``, default all cores) or on a Dask ``distributed`` cluster
    (``scheduler=ADDRESS``). A design that fails, for invalid parameters or inside the
    metrics, becomes a row whose ``error`` column holds the message.

Journal
    Every finished row is appended to ``OUT.journal`` (JSON lines, next to the output)
    as soon as its chunk completes, flushed at once and fsynced at least every second
    or every 50 rows. The first line holds the plan's sha256 (:meth:`SweepPlan.digest`).
    When every design is done the CSV is written atomically from the journal rows,
    sorted by index, and the journal is removed. Floats go through JSON (exact
    round trip), so a resumed run gives the same bytes as an uninterrupted one.

Resume
    With ``resume=True`` the rows already in the journal are kept and only the missing
    indices run; a journal written for another plan is refused. Without it an existing
    journal is refused (nothing is ever overwritten silently): pass ``resume`` or
    remove the file. A torn last line (the process killed mid-write) is dropped.

Nothing here prints: progress goes to an optional callback.
"""

from __future__ import annotations

import json
import math
import os
import signal
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from tdesign import __version__
from tdesign.design import Design
from tdesign.errors import InputError
from tdesign.metrics import evaluate, metric_names
from tdesign.sweep import SweepPlan
from tdesign.wrench.sets import WrenchSet

__all__ = [
    "JOURNAL_FORMAT",
    "SweepOutcome",
    "SweepRows",
    "evaluate_chunk",
    "journal_path",
    "read_journal",
    "result_columns",
    "run_sweep",
    "write_result",
]

JOURNAL_FORMAT = "tdesign-sweep-journal/1"
_FSYNC_SECONDS = 1.0
_FSYNC_ROWS = 50

Row = dict[str, Any]
Item = tuple[int, dict[str, float]]
ProgressCallback = Callable[[int, int], None]


def journal_path(out: str | Path) -> Path:
    """The journal next to the output file: ``OUT.journal``."""
    target = Path(out)
    return target.with_name(target.name + ".journal")


def result_columns(plan: SweepPlan) -> list[str]:
    """Columns of the output table: index, parameters, metrics, error."""
    return ["index", *plan.columns, *metric_names(plan.spec.metrics), "error"]


def _message(exc: BaseException) -> str:
    text = str(exc) if isinstance(exc, InputError) else f"{type(exc).__name__}: {exc}"
    return " ".join(text.split())


def evaluate_chunk(
    base: Design,
    items: Sequence[Item],
    grid: int,
    metrics: Sequence[str],
    ratio: float,
    delta: float,
    cable_min: float = 5e-3,
    f_min: float = 1.0,
    wrench: WrenchSet | None = None,
) -> list[Row]:
    """Evaluate designs ``base.replace(**point)``; one row per item, errors caught.

    This is the unit of work sent to a process or a Dask worker. A row holds
    ``index``, the point's fields, the metrics (absent when the design failed) and
    ``error`` (empty on success, the one-line message otherwise).
    """
    rows: list[Row] = []
    for index, point in items:
        row: Row = {"index": int(index), **point}
        try:
            design = base.replace(name=f"{base.name}-{index}", **point)
            row.update(evaluate(design, grid=grid, metrics=metrics, ratio=ratio, delta=delta,
                                cable_min=cable_min, f_min=f_min, wrench=wrench))
            row["error"] = ""
        except Exception as exc:
            row = {"index": int(index), **point, "error": _message(exc)}
        rows.append(row)
    return rows


@dataclass(frozen=True)
class SweepOutcome:
    """What a run did: designs in total, computed now, taken from the journal, failed."""

    designs: int
    computed: int
    resumed: int
    errors: int
    seconds: float
    out: Path


@dataclass
class SweepRows:
    """The rows of a journal and where its valid part ends."""

    digest: str
    rows: dict[int, Row]
    valid_bytes: int


def read_journal(path: str | Path) -> SweepRows:
    """Read a journal: its header digest and rows by index (first wins, torn tail dropped)."""
    data = Path(path).read_bytes()
    rows: dict[int, Row] = {}
    digest = ""
    offset = 0
    for n, line in enumerate(data.splitlines(keepends=True)):
        if not line.endswith(b"\n"):
            break
        try:
            record = json.loads(line)
        except (json.JSONDecodeError, UnicodeDecodeError):
            break
        if n == 0:
            if not isinstance(record, dict) or record.get("format") != JOURNAL_FORMAT:
                raise InputError(str(path), "not a tdesign sweep journal")
            digest = str(record.get("sha256", ""))
        elif isinstance(record, dict) and isinstance(record.get("index"), int):
            rows.setdefault(record["index"], record)
        offset += len(line)
    if offset == 0:
        raise InputError(str(path), "empty or unreadable sweep journal: remove it")
    return SweepRows(digest=digest, rows=rows, valid_bytes=offset)


class _Journal:
    """Append-only JSON-lines file, flushed per batch and fsynced every second or 50 rows."""

    def __init__(self, path: Path, fh: IO[str]) -> None:
        self.path = path
        self._fh = fh
        self._unsynced = 0
        self._last_sync = time.monotonic()

    @classmethod
    def open(cls, path: Path, plan: SweepPlan, resume: bool) -> tuple[_Journal, dict[int, Row]]:
        digest = plan.digest()
        if path.exists():
            if not resume:
                raise InputError(
                    str(path),
                    "a journal of an unfinished sweep exists: pass --resume to continue it "
                    "or remove the file to start again",
                )
            found = read_journal(path)
            if found.digest != digest:
                raise InputError(
                    str(path),
                    f"the sweep changed since this journal was written (spec hash "
                    f"{found.digest[:12]}, now {digest[:12]}): remove the journal to start again",
                )
            with path.open("r+b") as raw:
                raw.truncate(found.valid_bytes)
            rows = {i: r for i, r in found.rows.items() if 0 <= i < plan.n}
            return cls(path, path.open("a", encoding="utf-8", newline="\n")), rows
        header = {
            "format": JOURNAL_FORMAT,
            "sha256": digest,
            "designs": plan.n,
            "tdesign_version": __version__,
            "columns": result_columns(plan),
        }
        # The header lands atomically: a journal never exists without it.
        from tdesign.io import atomic_open

        with atomic_open(path) as fh:
            fh.write(json.dumps(header, sort_keys=True) + "\n")
        return cls(path, path.open("a", encoding="utf-8", newline="\n")), {}

    def append(self, rows: Iterable[Row]) -> None:
        for row in rows:
            self._fh.write(json.dumps(row, allow_nan=False, separators=(",", ":")) + "\n")
            self._unsynced += 1
        self._fh.flush()
        if self._unsynced >= _FSYNC_ROWS or time.monotonic() - self._last_sync >= _FSYNC_SECONDS:
            self.sync()

    def sync(self) -> None:
        self._fh.flush()
        os.fsync(self._fh.fileno())
        self._unsynced = 0
        self._last_sync = time.monotonic()

    def close(self) -> None:
        if not self._fh.closed:
            self.sync()
            self._fh.close()


def _format(value: Any) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return f"{value:.12g}"
    return str(value)


def write_result(out: str | Path, plan: SweepPlan, rows: Mapping[int, Row]) -> None:
    """Write the sweep table atomically: one row per design, sorted by index.

    Numbers are written with 12 significant digits; the metrics of a failed design are
    left empty (no NaN in the file) and its ``error`` column holds the message.
    """
    import pandas as pd

    from tdesign.io import provenance, write_csv

    columns = result_columns(plan)
    table = [[_format(rows[i].get(c, "")) for c in columns] for i in sorted(rows)]
    frame = pd.DataFrame(table, columns=columns, dtype=object)
    meta = provenance(
        plan.base,
        None,
        spec_sha256=plan.digest(),
        grid=plan.spec.grid,
        metrics=list(plan.spec.metrics),
        designs=plan.n,
    )
    write_csv(out, frame, meta)


def _chunk_size(plan: SweepPlan, workers: int) -> int:
    cap = 4 if "modulation" in plan.spec.metrics else 20
    return max(1, min(cap, math.ceil(plan.n / (4 * max(1, workers)))))


def _chunks(items: Sequence[Item], size: int) -> Iterator[list[Item]]:
    for start in range(0, len(items), size):
        yield list(items[start : start + size])


def _ignore_sigint() -> None:
    """Worker set-up: the parent handles Ctrl-C; one kernel thread each (the processes share the cores)."""
    from tdesign.kernels import limit_threads

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    limit_threads(1)


def _evaluate_single_threaded(*args: Any) -> list[Row]:
    """:func:`evaluate_chunk` on one kernel thread (a Dask worker thread shares its cores)."""
    from tdesign.kernels import limit_threads

    limit_threads(1)  # per calling thread, so set it in the task
    return evaluate_chunk(*args)


def _run_local(
    plan: SweepPlan, chunks: list[list[Item]], workers: int, sink: Callable[[list[Row]], None]
) -> None:
    args = (plan.spec.grid, plan.spec.metrics, plan.spec.ratio, plan.spec.delta,
            plan.spec.cable_min, plan.spec.f_min, plan.spec.wrench)
    if workers == 1:
        for chunk in chunks:
            sink(evaluate_chunk(plan.base, chunk, *args))
        return
    import multiprocessing

    context = multiprocessing.get_context("forkserver")
    pool = ProcessPoolExecutor(workers, mp_context=context, initializer=_ignore_sigint)
    try:
        pending: set[Future[list[Row]]] = set()
        queue = iter(chunks)
        for chunk in queue:
            pending.add(pool.submit(evaluate_chunk, plan.base, chunk, *args))
            if len(pending) >= 2 * workers:
                break
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                sink(future.result())
            for chunk in queue:
                pending.add(pool.submit(evaluate_chunk, plan.base, chunk, *args))
                if len(pending) >= 2 * workers:
                    break
    except BaseException:
        # Interrupted or failed: stop now rather than finish the running chunks.
        for process in list(getattr(pool, "_processes", {}).values()):
            process.terminate()
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()


def _run_dask(
    plan: SweepPlan, chunks: list[list[Item]], scheduler: str, sink: Callable[[list[Row]], None]
) -> None:
    import importlib

    try:
        dist: Any = importlib.import_module("distributed")  # untyped: keep it Any
    except ImportError:
        raise InputError(
            "--scheduler", "needs the distributed extra: pip install 'tdesign[distributed]'"
        ) from None
    try:
        client = dist.Client(scheduler)  # timeout: dask's distributed.comm.timeouts.connect
    except (OSError, TimeoutError) as exc:
        raise InputError("--scheduler", f"cannot reach {scheduler}: {exc}") from None
    try:
        args = (plan.spec.grid, list(plan.spec.metrics), plan.spec.ratio, plan.spec.delta,
                plan.spec.cable_min, plan.spec.f_min, plan.spec.wrench)
        base = client.scatter(plan.base, broadcast=True)
        futures = [
            client.submit(_evaluate_single_threaded, base, chunk, *args, pure=False)
            for chunk in chunks
        ]
        try:
            for future in dist.as_completed(futures):
                sink(future.result())
        except BaseException:
            client.cancel(futures)
            raise
    finally:
        client.close()


def run_sweep(
    plan: SweepPlan,
    out: str | Path,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    progress: ProgressCallback | None = None,
) -> SweepOutcome:
    """Run every design of ``plan`` not yet in the journal; write ``out`` when all are done.

    Parameters
    ----------
    plan : SweepPlan
    out : path
        The CSV to write; the journal is ``OUT.journal``.
    workers : int, optional
        Local processes (default: all cores); ``1`` runs in this process. Ignored with
        ``scheduler``.
    scheduler : str, optional
        Address of a Dask ``distributed`` scheduler to run the tasks on.
    resume : bool
        Continue an existing journal of the same plan (see the module docstring).
    progress : callable, optional
        ``progress(done, total)`` after every finished chunk (and once at the start).

    Raises
    ------
    InputError
        A journal exists without ``resume``, or belongs to another plan; bad workers;
        the Dask extra missing or the scheduler unreachable.
    KeyboardInterrupt
        Passed on after the journal has been synced and closed.
    """
    start = time.perf_counter()
    out = Path(out)
    n_workers = (os.cpu_count() or 1) if workers is None else int(workers)
    if n_workers < 1:
        raise InputError("--workers", f"must be at least 1, got {n_workers}")
    journal, rows = _Journal.open(journal_path(out), plan, resume)
    resumed = len(rows)
    todo = [(i, plan.points[i]) for i in range(plan.n) if i not in rows]
    errors = sum(1 for r in rows.values() if r.get("error"))
    computed = 0

    def sink(batch: list[Row]) -> None:
        nonlocal computed, errors
        journal.append(batch)
        for row in batch:
            rows[int(row["index"])] = row
            errors += bool(row.get("error"))
        computed += len(batch)
        if progress is not None:
            progress(len(rows), plan.n)

    try:
        if progress is not None:
            progress(len(rows), plan.n)
        if todo:
            size = _chunk_size(plan, 1 if scheduler else n_workers)
            chunks = list(_chunks(todo, size))
            if scheduler is not None:
                _run_dask(plan, chunks, scheduler, sink)
            else:
                _run_local(plan, chunks, min(n_workers, len(chunks)), sink)
    finally:
        journal.close()
    final = read_journal(journal.path).rows
    write_result(out, plan, {i: final[i] for i in range(plan.n)})
    journal.path.unlink()
    return SweepOutcome(plan.n, computed, resumed, errors, time.perf_counter() - start, out)
