"""Running a sweep: batched tasks on local processes or a Dask cluster, a journal, resume.

Execution
    The designs (or stacks: the plan's base says which) of a :class:`~tdesign.sweep.SweepPlan`
    are cut into chunks (a few to twenty designs) and each chunk is one task,
    :func:`evaluate_chunk`. Tasks run in this process (``workers=1``), on a
    :class:`~concurrent.futures.ProcessPoolExecutor` (``workers > 1``, default all cores)
    or on a Dask ``distributed`` cluster (``scheduler=ADDRESS``). A design that fails, for
    invalid parameters or inside the metrics, becomes a row whose ``error`` column holds
    the message.

Journal
    Every finished row is appended to ``OUT.journal`` (JSON lines, next to the output)
    as soon as its chunk completes, flushed at once and fsynced at least every second
    or every 50 rows. The first line holds the plan's sha256 (:meth:`SweepPlan.digest`);
    every row carries a sha256 of that digest and its own content (``sha``), so a corrupt
    or edited row, or a row of another run, is detected, reported and recomputed; so is a
    row whose content cannot be trusted even with a valid checksum (NaN, an overflow
    such as ``1e400``, a missing or unknown key, a point that is not the plan's). The
    checksum guards against accidents and edits, not against forgery. The journal is created only once the run
    can start (the scheduler reached), and removed again when the run stops before any
    design finished. When every design is done the CSV is written atomically from the
    journal rows, sorted by index, and the journal is removed. Floats go through JSON
    (exact round trip), so a resumed run gives the same bytes as an uninterrupted one.

Resume
    With ``resume=True`` the valid rows of the journal are kept and only the missing
    indices run; a journal written for another plan is refused; a finished output with
    no journal is left alone (nothing to resume). Without it an existing journal is
    refused (nothing is ever overwritten silently): pass ``resume`` or remove the file.
    A torn last line (the process killed mid-write) is dropped.

Exclusion
    A run holds an exclusive lock on its output (``OUT.lock``, see
    :func:`tdesign.io.output_lock`): a second run on the same output is refused with the
    holder's pid.

Workers
    Local workers die with the main process (:mod:`tdesign.workers`). A worker that dies
    (killed, out of memory) is replaced and its chunks run again, up to
    ``MAX_WORKER_LOSSES`` times; then the run stops with :class:`RunAborted`. A Dask
    scheduler that cannot be reached, does not speak Dask, or is lost mid-run stops the
    run with one line (:class:`InputError` before the start, :class:`RunAborted` after).

Nothing here prints: progress goes to an optional callback.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import re
import socket
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from tdesign.design import Design
from tdesign.errors import InputError, RunAborted
from tdesign.io import journal_path
from tdesign.metrics import evaluate, metric_names
from tdesign.stack.model import Stack
from tdesign.sweep import SweepPlan
from tdesign.version import __version__
from tdesign.wrench.sets import WrenchSet

__all__ = [
    "CONNECT_TIMEOUT",
    "JOURNAL_FORMAT",
    "MAX_WORKER_LOSSES",
    "SweepOutcome",
    "SweepRows",
    "evaluate_chunk",
    "journal_path",
    "read_journal",
    "result_columns",
    "row_digest",
    "run_sweep",
    "scheduler_address",
    "write_result",
]

JOURNAL_FORMAT = "tdesign-sweep-journal/3"
#: Seconds to reach a Dask scheduler and hear it answer.
CONNECT_TIMEOUT = 10.0
#: Local worker processes that may die in one run before it stops.
MAX_WORKER_LOSSES = 3
_FSYNC_SECONDS = 1.0
_FSYNC_ROWS = 50

Row = dict[str, Any]
Item = tuple[int, dict[str, float]]
ProgressCallback = Callable[[int, int], None]


def result_columns(plan: SweepPlan) -> list[str]:
    """Columns of the output table: index, parameters, metrics, error."""
    if isinstance(plan.base, Stack):
        from tdesign.stack.metrics import stack_metric_names

        return ["index", *plan.columns, *stack_metric_names(plan.spec.metrics, plan.base.n_modules), "error"]
    return ["index", *plan.columns, *metric_names(plan.spec.metrics), "error"]


def _message(exc: BaseException) -> str:
    text = str(exc) if isinstance(exc, InputError) else f"{type(exc).__name__}: {exc}"
    return " ".join(text.split())


def evaluate_chunk(
    base: Design | Stack,
    items: Sequence[Item],
    grid: int,
    metrics: Sequence[str],
    ratio: float,
    delta: float,
    cable_min: float = 5e-3,
    f_min: float = 1.0,
    wrench: WrenchSet | None = None,
    k_floor: float = 0.0,
    load: float = 0.0,
    stack: Mapping[str, Any] | None = None,
) -> list[Row]:
    """Evaluate designs ``base.replace(**point)`` (or stacks ``base.replace_fields(point)``);
    one row per item, errors caught.

    This is the unit of work sent to a process or a Dask worker. A row holds
    ``index``, the point's fields, the metrics (absent when the design failed) and
    ``error`` (empty on success, the one-line message otherwise). A stack base is
    evaluated by :func:`tdesign.stack.metrics.stack_evaluation` with the keyword arguments
    ``stack`` (:meth:`~tdesign.sweep.SweepPlan.stack_options`).
    """
    rows: list[Row] = []
    for index, point in items:
        row: Row = {"index": int(index), **point}
        try:
            name = f"{base.name}-{index}"
            if isinstance(base, Stack):
                from tdesign.stack.metrics import stack_evaluation

                system = Stack(base.replace_fields(point).modules, name=name)
                row.update(stack_evaluation(system, grid=grid, metrics=metrics, ratio=ratio, delta=delta,
                                            cable_min=cable_min, f_min=f_min, **(stack or {})).record)
            else:
                design = base.replace(name=name, **point)
                row.update(evaluate(design, grid=grid, metrics=metrics, ratio=ratio, delta=delta,
                                    cable_min=cable_min, f_min=f_min, wrench=wrench, k_floor=k_floor,
                                    load=load))
            row["error"] = ""
        except Exception as exc:
            row = {"index": int(index), **point, "error": _message(exc)}
        rows.append(row)
    return rows


@dataclass(frozen=True)
class SweepOutcome:
    """What a run did: designs in total, computed now, taken from the journal, failed.

    ``warnings`` are one-line reports (corrupt journal rows, replaced workers);
    ``finished`` is True when ``resume`` found the output already complete and did
    nothing.
    """

    designs: int
    computed: int
    resumed: int
    errors: int
    seconds: float
    out: Path
    warnings: tuple[str, ...] = ()
    finished: bool = False


@dataclass
class SweepRows:
    """The rows of a journal: header digest, valid rows by index, and the lines rejected.

    ``rejected`` holds the 1-based line numbers of rows that are not valid JSON or fail
    their checksum (a torn last line, the trace of a kill, is dropped silently).
    """

    digest: str
    rows: dict[int, Row]
    rejected: list[int] = field(default_factory=list)


def row_digest(row: Mapping[str, Any], key: str = "") -> str:
    """The checksum of a journal row: sha256 (first 16 hex digits) of the run's ``key`` (the
    plan's digest) and the row's canonical JSON, so that a row of another run does not check."""
    text = json.dumps(dict(row), allow_nan=False, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(f"{key}\n{text}".encode()).hexdigest()[:16]


def _row_line(row: Mapping[str, Any], key: str) -> str:
    return json.dumps({**row, "sha": row_digest(row, key)}, allow_nan=False, separators=(",", ":")) + "\n"


def _plain(value: Any) -> bool:
    """A value a row may hold: a string, a bool, an integer or a finite float."""
    if isinstance(value, float):
        return math.isfinite(value)
    return isinstance(value, str | bool | int)


def _row_ok(record: Mapping[str, Any], columns: Sequence[str], plan: SweepPlan | None) -> bool:
    """Whether a journal row can be trusted as it is: known keys only, plain finite values,
    every column of a design that succeeded, the plan's own point at its index."""
    index = record.get("index")
    if not isinstance(index, int) or isinstance(index, bool) or index < 0:
        return False
    if not isinstance(record.get("error"), str) or not all(_plain(v) for v in record.values()):
        return False
    if columns and (set(record) - set(columns) or (not record["error"] and set(columns) - set(record))):
        return False
    if plan is not None:
        if index >= plan.n:
            return False
        point = plan.points[index]
        if any(record.get(name) != value for name, value in point.items()):
            return False
    return True


def read_journal(
    path: str | Path,
    plan: SweepPlan | None = None,
    row_ok: Callable[[Mapping[str, Any]], bool] | None = None,
) -> SweepRows:
    """Read a journal: header digest and the rows that can be trusted (first wins).

    A row is kept when it is valid JSON, its checksum (keyed to the header's plan
    digest) holds and its content is whole (:func:`_row_ok`: no NaN or overflow, no
    missing or unknown key, with ``plan`` the plan's own point at its index; or
    ``row_ok``, for a journal whose rows are not a sweep's); any other row is listed in
    ``rejected`` and computed again on resume.
    """
    data = Path(path).read_bytes()
    lines = data.splitlines(keepends=True)
    if not lines or not lines[0].endswith(b"\n"):
        raise InputError(str(path), "empty or unreadable sweep journal: remove it")
    try:
        header = json.loads(lines[0])
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError):
        header = None
    if not isinstance(header, dict) or header.get("format") != JOURNAL_FORMAT:
        raise InputError(str(path), "not a tdesign sweep journal of this version: remove it")
    key = str(header.get("sha256", ""))
    columns = header.get("columns")
    columns = [str(c) for c in columns] if isinstance(columns, list) else []
    rows: dict[int, Row] = {}
    rejected: list[int] = []
    for n, line in enumerate(lines[1:], start=2):
        if not line.endswith(b"\n") and n == len(lines):
            break  # torn tail of a killed run
        try:
            record = json.loads(line)
        except (json.JSONDecodeError, UnicodeDecodeError, RecursionError):
            rejected.append(n)
            continue
        if not isinstance(record, dict):
            rejected.append(n)
            continue
        sha = record.pop("sha", None)
        whole = row_ok(record) if row_ok is not None else _row_ok(record, columns, plan)
        if not whole or sha != row_digest(record, key):
            rejected.append(n)
            continue
        rows.setdefault(record["index"], record)
    return SweepRows(digest=key, rows=rows, rejected=rejected)


class _Journal:
    """Append-only JSON-lines file, flushed per batch and fsynced every second or 50 rows."""

    def __init__(self, path: Path, fh: IO[str], created: bool, key: str) -> None:
        self.path = path
        self.key = key  # the plan's digest: every row's checksum is keyed to it
        self.created = created
        self.written = 0  # rows handed to the file by this run (counted before writing)
        self._fh = fh
        self._unsynced = 0
        self._last_sync = time.monotonic()

    @staticmethod
    def load(path: Path, plan: SweepPlan, resume: bool) -> SweepRows | None:
        """The rows to keep from an existing journal (``None``: there is none)."""
        if not path.exists():
            return None
        if not resume:
            raise InputError(
                str(path),
                "a journal of an unfinished sweep exists: pass --resume to continue it "
                "or remove the file to start again",
            )
        found = read_journal(path, plan)
        digest = plan.digest()
        if found.digest != digest:
            raise InputError(
                str(path),
                f"the sweep changed since this journal was written (spec hash "
                f"{found.digest[:12]}, now {digest[:12]}): remove the journal to start again",
            )
        return found

    @classmethod
    def open(cls, path: Path, plan: SweepPlan, rows: Mapping[int, Row] | None) -> _Journal:
        """Write the header and the kept ``rows`` atomically, then open for appending."""
        from tdesign.io import atomic_open

        key = plan.digest()
        header = {
            "format": JOURNAL_FORMAT,
            "sha256": key,
            "designs": plan.n,
            "tdesign_version": __version__,
            "columns": result_columns(plan),
        }
        # header and kept rows land atomically: a journal is never without its header
        with atomic_open(path) as fh:
            fh.write(json.dumps(header, sort_keys=True) + "\n")
            for row in (rows or {}).values():
                fh.write(_row_line(row, key))
        return cls(path, path.open("a", encoding="utf-8", newline="\n"), created=rows is None, key=key)

    def append(self, rows: Iterable[Row]) -> None:
        for row in rows:
            self.written += 1
            self._fh.write(_row_line(row, self.key))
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


def _evaluate_single_threaded(*args: Any) -> list[Row]:
    """:func:`evaluate_chunk` on one kernel thread (a Dask worker thread shares its cores)."""
    from tdesign.kernels import limit_threads

    limit_threads(1)  # per calling thread, so set it in the task
    return evaluate_chunk(*args)


def _task_args(plan: SweepPlan) -> tuple[Any, ...]:
    """The arguments of :func:`evaluate_chunk` after ``base`` and ``items``, the plan's options."""
    s = plan.spec
    return (s.grid, list(s.metrics), s.ratio, s.delta, s.cable_min, s.f_min, s.wrench, s.k_floor, s.load,
            plan.stack_options() if plan.is_stack else None)


def _run_local(
    plan: SweepPlan,
    chunks: list[list[Item]],
    workers: int,
    sink: Callable[[list[Row]], None],
    warn: Callable[[str], None],
) -> None:
    """Run the chunks here (``workers=1``) or on a pool that replaces a lost worker."""
    args = _task_args(plan)
    if workers == 1:
        for chunk in chunks:
            sink(evaluate_chunk(plan.base, chunk, *args))
        return
    from tdesign.workers import process_pool, stop_pool

    queue: list[list[Item]] = list(reversed(chunks))  # pop() takes the next chunk
    losses = 0
    while queue:
        pool = process_pool(workers)
        pending: dict[Future[list[Row]], list[Item]] = {}
        try:
            while queue or pending:
                while queue and len(pending) < 2 * workers:
                    future = pool.submit(evaluate_chunk, plan.base, queue[-1], *args)
                    pending[future] = queue.pop()
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    batch = future.result()  # raises when the worker died: chunk stays pending
                    del pending[future]
                    sink(batch)
        except BrokenProcessPool:
            # a worker died (killed, out of memory): the pool is unusable; start a new one
            # and run again every chunk that did not come back
            losses += 1
            ok = [f for f in pending if f.done() and not f.cancelled() and f.exception() is None]
            lost = [c for f, c in pending.items() if f not in ok]
            stop_pool(pool)
            for future in ok:
                sink(future.result())
            queue.extend(reversed(lost))
            if losses > MAX_WORKER_LOSSES:
                raise RunAborted(
                    f"a worker process died {losses} times (killed or out of memory)"
                ) from None
            warn(f"a worker process died; started a new one and ran its {len(lost)} task(s) again")
            continue
        except BaseException:
            # interrupted or failed: stop now rather than finish the running chunks
            stop_pool(pool)
            raise
        pool.shutdown()


_ADDRESS = re.compile(r"(?:(?P<scheme>tcp|tls)://)?(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9._-]+):(?P<port>[0-9]{1,5})/?")


def scheduler_address(text: str) -> tuple[str, str, int]:
    """Validate a Dask scheduler address: ``(address, host, port)``, e.g. ``tcp://host:8786``.

    Raises
    ------
    InputError
        Not ``[tcp://|tls://]HOST:PORT`` with a port in 1..65535.
    """
    m = _ADDRESS.fullmatch(text.strip())
    if m is None:
        raise InputError("--scheduler", f"expected an address tcp://HOST:PORT, got {text!r}")
    port = int(m["port"])
    if not 1 <= port <= 65535:
        raise InputError("--scheduler", f"port must be 1 to 65535, got {port}")
    host = m["host"].strip("[]")
    return f"{m['scheme'] or 'tcp'}://{m['host']}:{port}", host, port


def _probe(address: str, host: str, port: int, timeout: float) -> None:
    """Refuse an address where nothing listens, or where the server does not greet as Dask.

    A Dask scheduler speaks first: its handshake (msgpack, with ``pickle-protocol``)
    arrives as soon as the connection is open. Another server says nothing or something
    else; waiting for it is bounded by ``timeout``. (TLS is not probed.)
    """
    try:
        conn = socket.create_connection((host, port), timeout=timeout)
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise InputError("--scheduler", f"cannot reach {address}: {reason}") from None
    if address.startswith("tls://"):
        conn.close()
        return
    greeting = b""
    deadline = time.monotonic() + timeout
    with conn:
        while b"pickle-protocol" not in greeting and len(greeting) < 65536:
            left = deadline - time.monotonic()
            if left <= 0:
                break
            conn.settimeout(left)
            try:
                data = conn.recv(4096)
            except OSError:  # timed out or reset
                break
            if not data:
                break
            greeting += data
    if b"pickle-protocol" not in greeting:
        heard = "nothing" if not greeting else f"{len(greeting)} bytes of something else"
        raise InputError(
            "--scheduler",
            f"{address} is not a Dask scheduler (heard {heard} within {timeout:g} s)",
        )


def _connect(scheduler: str, timeout: float) -> tuple[Any, Any]:
    """``(distributed module, Client)`` for a reachable Dask scheduler, within ``timeout`` s."""
    import importlib

    address, host, port = scheduler_address(scheduler)
    try:
        dist: Any = importlib.import_module("distributed")  # untyped: keep it Any
    except ImportError:
        raise InputError(
            "--scheduler", "needs the distributed extra: pip install 'tdesign[distributed]'"
        ) from None
    _probe(address, host, port, timeout)
    import dask

    seconds = f"{max(1, math.ceil(timeout))}s"
    try:
        with dask.config.set({"distributed.comm.timeouts.connect": seconds}):
            client = dist.Client(address, timeout=seconds)
    except Exception as exc:
        raise InputError(
            "--scheduler",
            f"{address} did not answer as a Dask scheduler within {seconds} ({type(exc).__name__})",
        ) from None
    return dist, client


def _run_dask(
    plan: SweepPlan,
    chunks: list[list[Item]],
    dist: Any,
    client: Any,
    sink: Callable[[list[Row]], None],
) -> None:
    try:
        args = _task_args(plan)
        base = client.scatter(plan.base, broadcast=True)
        futures = [
            client.submit(_evaluate_single_threaded, base, chunk, *args, pure=False)
            for chunk in chunks
        ]
        try:
            for future in dist.as_completed(futures):
                sink(future.result())
        except Exception as exc:
            # evaluate_chunk catches every design's error: what reaches here is the cluster's
            raise RunAborted(
                f"lost the Dask scheduler {client.scheduler.address} ({type(exc).__name__})"
            ) from None
        except BaseException:
            client.cancel(futures)
            raise
    finally:
        with contextlib.suppress(Exception):  # the scheduler may be gone already
            client.close(timeout=CONNECT_TIMEOUT)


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
        The CSV to write; the journal is ``OUT.journal``, the lock ``OUT.lock``.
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
        A journal exists without ``resume``, or belongs to another plan; another run
        holds the output; bad workers; the Dask extra missing, a bad scheduler address,
        the scheduler unreachable or not a Dask scheduler.
    RunAborted
        Workers kept dying or the scheduler was lost; the journal keeps what finished.
    KeyboardInterrupt
        Passed on after the journal has been synced and closed (also
        :class:`~tdesign.errors.Terminated`, for SIGTERM).
    """
    from tdesign.io import output_lock

    start = time.perf_counter()
    out = Path(out)
    n_workers = (os.cpu_count() or 1) if workers is None else int(workers)
    if n_workers < 1:
        raise InputError("--workers", f"must be at least 1, got {n_workers}")
    if scheduler is not None:
        scheduler_address(scheduler)
    with output_lock(out):
        path = journal_path(out)
        found = _Journal.load(path, plan, resume)
        if resume and found is None and out.exists():
            return SweepOutcome(plan.n, 0, 0, 0, time.perf_counter() - start, out, finished=True)
        warnings: list[str] = []
        if found is not None and found.rejected:
            lines = ", ".join(map(str, found.rejected[:5])) + (" ..." if len(found.rejected) > 5 else "")
            warnings.append(
                f"{path}: {len(found.rejected)} row(s) corrupt or edited (line {lines}); "
                "they are computed again"
            )
        dask = _connect(scheduler, CONNECT_TIMEOUT) if scheduler is not None else None
        journal = _Journal.open(path, plan, None if found is None else found.rows)
        rows: dict[int, Row] = dict(found.rows) if found is not None else {}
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
                size = _chunk_size(plan, 1 if dask else n_workers)
                chunks = list(_chunks(todo, size))
                if dask is not None:
                    _run_dask(plan, chunks, *dask, sink)
                else:
                    _run_local(plan, chunks, min(n_workers, len(chunks)), sink, warnings.append)
        except BaseException:
            journal.close()
            if journal.created and not journal.written:
                path.unlink(missing_ok=True)  # nothing finished: leave no journal behind
            raise
        journal.close()
        final = read_journal(path, plan).rows
        missing = [i for i in range(plan.n) if i not in final]
        if missing:  # a row that does not read back as it was written: keep the journal
            raise RunAborted(f"{path}: {len(missing)} row(s) did not read back; run again with --resume")
        write_result(out, plan, {i: final[i] for i in range(plan.n)})
        path.unlink()
    return SweepOutcome(
        plan.n, computed, resumed, errors, time.perf_counter() - start, out, tuple(warnings)
    )
