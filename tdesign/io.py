"""Files: one output layer for every file tdesign writes, with provenance.

Every file tdesign writes goes through :func:`atomic_open` (or the writers built on
it), and every output path is checked by :func:`check_outputs` before any work starts.

* A regular file (or a new one) is written to a temporary sibling and renamed over the
  target, so a reader never sees half a file and an interrupted run leaves the previous
  file (or none) in place. A new file gets the mode the umask gives; an existing file
  keeps its mode.
* A symbolic link is followed: its target is replaced, the link stays a link.
* A special file (a device such as ``/dev/null``, a FIFO, ``/dev/stdout``) is written
  in place; ``-`` means standard output where a command allows it.
* Errors name the user's path, never the temporary file.

NaN and infinities are refused: they never reach an output file.

A CSV is plain (one header line, then the rows) so that any reader takes it as it
is; what made it (version, command, design, method) goes to a JSON sidecar,
``PATH.meta.json`` (not for standard output or a special file). JSON outputs carry the
same provenance keys inline.
"""

from __future__ import annotations

import enum
import errno
import fcntl
import json
import math
import os
import shlex
import stat
import sys
import tempfile
from collections.abc import Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np

from tdesign.digits import stable_frame
from tdesign.errors import InputError
from tdesign.version import __version__

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

__all__ = [
    "FIGURE_FORMATS",
    "STDOUT",
    "Kind",
    "NonFiniteOutputError",
    "atomic_open",
    "check_outputs",
    "command_line",
    "companions",
    "input_files",
    "journal_path",
    "lock_path",
    "meta_path",
    "output_lock",
    "printable",
    "provenance",
    "read_meta",
    "read_table",
    "write_csv",
    "write_figure",
    "write_json",
]

#: The path that means standard output.
STDOUT = "-"
#: Figure formats tdesign writes (file suffixes).
FIGURE_FORMATS = ("png", "pdf", "svg")


class NonFiniteOutputError(ValueError):
    """An output held NaN or infinity; nothing was written."""


def command_line(argv: Sequence[str] | None = None) -> str:
    """The command that is running, as a shell line (``tdesign workspace fig5 ...``)."""
    args = list(sys.argv if argv is None else argv)
    if not args:
        return ""
    first = Path(args[0])
    if first.name == "__main__.py" and first.parent.name == "tdesign":
        head = ["python", "-m", "tdesign"]
    elif first.is_absolute():
        head = [first.name]
    else:
        head = [args[0]]
    return shlex.join(head + args[1:])


def printable(text: str) -> str:
    """``text`` with every character that is not printable escaped as Python writes it.

    A design name or file name holding control characters (a terminal escape sequence, a
    NUL, a line break) would otherwise reach the terminal raw or break a TOML comment:
    ``"a\x1b[31m"`` becomes ``"a\\x1b[31m"``. Printable text is returned as it is.
    """
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def provenance(design: Any = None, method: str | None = None, **extra: Any) -> dict[str, Any]:
    """What made an output: package version, command line, design fields and method."""
    out: dict[str, Any] = {"tdesign_version": __version__, "command": command_line()}
    if design is not None:
        out["design"] = design.to_dict() if hasattr(design, "to_dict") else design
    if method is not None:
        out["method"] = method
    out.update(extra)
    return out


def _is_special(path: Path) -> bool:
    """True for an existing file that is not a regular file or a directory (device, FIFO, socket)."""
    try:
        mode = path.stat().st_mode
    except OSError:
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode))


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.samefile(b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


class Kind(enum.Enum):
    """What an output file brings with it (the files written or created beside it).

    ``FILE``: the file alone (a JSON summary, a TOML design). ``FIGURE``: the file alone,
    with a figure suffix. ``CSV``: the file and its provenance sidecar ``PATH.meta.json``.
    ``LOCKED``: the file and its lock ``PATH.lock`` (held while a run writes it).
    ``JOURNALED``: a CSV written from a journal: the file, its sidecar, ``PATH.journal``
    and ``PATH.lock``.
    """

    FILE = "file"
    FIGURE = "figure"
    CSV = "csv"
    LOCKED = "locked"
    JOURNALED = "journaled"


def journal_path(path: str | Path) -> Path:
    """The journal of an output: ``OUT.journal`` beside ``OUT``."""
    target = Path(path)
    return target.with_name(target.name + ".journal")


def companions(path: str | Path, kind: Kind) -> list[tuple[str, Path]]:
    """Every file an output of ``kind`` writes, creates or removes: ``(role, path)``.

    The first is ``("file", path)``; then the sidecar, the journal and the lock, as
    ``kind`` brings them. Standard output and special files (a device, a FIFO) have none
    (nothing is written beside them).
    """
    out: list[tuple[str, Path]] = [("file", Path(path))]
    if str(path) == STDOUT or _is_special(Path(os.path.realpath(path))):
        return out
    if kind in (Kind.CSV, Kind.JOURNALED):
        out.append(("sidecar", meta_path(path)))
    if kind is Kind.JOURNALED:
        out.append(("journal", journal_path(path)))
    if kind in (Kind.LOCKED, Kind.JOURNALED):
        out.append(("lock", lock_path(path)))
    return out


def _toml_table(path: Path) -> dict[str, Any]:
    import tomllib

    try:
        if not path.is_file() or path.stat().st_size > (1 << 20):
            return {}
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):  # unreadable or bad TOML: the command says so
        return {}
    return data


def input_files(paths: Iterable[str | Path | None]) -> list[Path]:
    """The files a command reads: ``paths`` and every design file they name, as it resolves them.

    A specification's ``base`` is taken beside the specification when it exists there,
    else as given; a stack file's ``[[module]]`` tables name their ``base`` relative to
    the stack file's folder. References are followed to any depth (each file once).
    Names that are not existing files (built-in designs, ``-``) are left out.
    """
    out: list[Path] = []
    todo = [Path(p) for p in paths if p is not None and str(p) != STDOUT]
    while todo:
        path = todo.pop()
        if not path.is_file() or any(_same_file(path, seen) for seen in out):
            continue
        out.append(path)
        data = _toml_table(path)
        base = data.get("base")
        if isinstance(base, str) and base:
            beside = path.parent / base
            todo.append(beside if not Path(base).is_absolute() and beside.is_file() else Path(base))
        modules = data.get("module")
        if isinstance(modules, list):
            for table in modules:
                ref = table.get("base") if isinstance(table, Mapping) else None
                if isinstance(ref, str) and ref:
                    todo.append(Path(ref) if Path(ref).is_absolute() else path.parent / ref)
    return out


def _kind_of(option: str) -> Kind:
    """The kind an output option has when the caller names none (``--csv``: CSV, ...)."""
    if option.startswith("--plot"):
        return Kind.FIGURE
    if option in ("--csv", "--history", "--front"):
        return Kind.CSV
    return Kind.FILE


def check_outputs(
    outputs: Iterable[tuple[str, str | Path | None] | tuple[str, str | Path | None, Kind]],
    inputs: Iterable[str | Path | None] = (),
    stdout: bool = False,
) -> None:
    """Check output paths before any work starts; raise :class:`InputError` naming the option.

    Parameters
    ----------
    outputs : iterable of (option, path) or (option, path, kind)
        The option that names the file (``--csv``), its path (``None``: not asked for)
        and its :class:`Kind` (by default from the option: ``--plot*`` a figure, ``--csv``,
        ``--history`` and ``--front`` a CSV, anything else a plain file).
    inputs : iterable of path
        Files the command reads (specification, design or stack file), with the design
        files they name (:func:`input_files`): no output, and no file an output brings
        with it (:func:`companions`), may be one of them. Symbolic links are followed on
        both sides.
    stdout : bool
        Whether ``-`` (standard output) is allowed; at most one output may use it.

    Each path must be ``-`` (when allowed), a special file that can be opened for
    writing, or a regular file (existing or new) in an existing folder where a file can
    be created; not a directory (nor written as one, ``out.json/``), not an input, not
    the same file as another output or as a file another output brings with it. A
    figure must have a known suffix.
    """
    ins = input_files(inputs)
    seen: list[tuple[str, Path]] = []  # (what, real path) of every file claimed so far
    to_stdout: str | None = None
    for item in outputs:
        option, raw = item[0], item[1]
        if raw is None:
            continue
        kind = item[2] if len(item) == 3 else _kind_of(option)
        text = str(raw)
        key = f"{option} {text}"
        if text == STDOUT:
            if not stdout:
                raise InputError(key, "standard output is not available for this file")
            if to_stdout is not None:
                raise InputError(key, f"{to_stdout} already goes to standard output: one output a stream")
            to_stdout = option
            continue
        if text.endswith(("/", os.sep)):
            raise InputError(key, "names a folder (ends in /): give a file name")
        path = Path(text)
        if kind is Kind.FIGURE or option.startswith("--plot"):
            fmt = path.suffix.lstrip(".").lower()
            if fmt not in FIGURE_FORMATS:
                raise InputError(key, f"a figure must end in {', '.join('.' + f for f in FIGURE_FORMATS)}")
        for role, member in companions(path, kind):
            what = option if role == "file" else f"the {role} {member} of {option}"
            real = Path(os.path.realpath(member))
            if real.is_dir():
                raise InputError(key, "is a directory" if role == "file" else f"its {role} {member} is a directory")
            for other in ins:
                if _same_file(real, other):
                    subject = "is" if role == "file" else f"its {role} {member} is"
                    raise InputError(key, f"{subject} an input of this command ({other}): refusing to overwrite it")
            for other_what, other in seen:
                if str(other) == str(real):
                    subject = "is" if role == "file" else f"its {role} {member} is"
                    raise InputError(key, f"{subject} also {other_what}")
            seen.append((what if role != "file" else f"the {option} output", real))
        real = Path(os.path.realpath(path))
        if _is_special(real):
            if kind in (Kind.LOCKED, Kind.JOURNALED):
                raise InputError(key, "must be a regular file: a lock (and a journal) is kept beside it")
            if not os.access(real, os.W_OK):
                raise InputError(key, "cannot be written (permission denied)")
            continue
        parent = real.parent
        if not parent.is_dir():
            raise InputError(key, f"no such folder: {path.parent}")
        try:
            fd, probe = tempfile.mkstemp(prefix=f".{real.name}.", suffix=".probe", dir=parent)
        except OSError as exc:
            raise InputError(key, f"cannot create a file in {path.parent}: {exc.strerror or exc}") from None
        os.close(fd)
        Path(probe).unlink(missing_ok=True)


def _umask_mode() -> int:
    """The mode a new regular file gets: 0o666 less the umask."""
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


def _named(exc: OSError, path: Path | str) -> OSError:
    """The same error, naming the user's path instead of a temporary file."""
    out = OSError(exc.errno or errno.EIO, exc.strerror or str(exc), str(path))
    return out


@contextmanager
def atomic_open(path: str | Path, mode: str = "w") -> Iterator[IO[Any]]:
    """Open ``path`` for writing: atomically for a regular file, in place for a special one.

    A regular file is written to a temporary sibling (of the symlink's target, when
    ``path`` is a link) and renamed over it on success only; a new file gets the mode
    the umask gives, an existing one keeps its mode. A device, FIFO or ``-``
    (standard output) is written in place. ``mode`` is ``"w"`` (text, UTF-8) or
    ``"wb"``. A missing folder is created (the CLI refuses one before any work, see
    :func:`check_outputs`; the pipelines rely on it). An :class:`OSError` names ``path``.
    """
    binary = "b" in mode
    if str(path) == STDOUT:
        stream: IO[Any] = sys.stdout.buffer if binary else sys.stdout
        yield stream
        stream.flush()
        return
    target = Path(os.path.realpath(path))
    if _is_special(target):
        try:
            special: IO[Any] = (
                target.open("wb") if binary else target.open("w", encoding="utf-8", newline="")
            )
        except OSError as exc:
            raise _named(exc, path) from None
        with special as fh:
            yield fh
        return
    try:
        existing: int | None = stat.S_IMODE(target.stat().st_mode)
    except FileNotFoundError:
        existing = None
    except OSError as exc:
        raise _named(exc, path) from None
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".partial", dir=target.parent)
    except OSError as exc:
        raise _named(exc, path) from None
    tmp_path = Path(tmp)
    try:
        os.fchmod(fd, _umask_mode() if existing is None else existing)
        opened: IO[Any] = (
            os.fdopen(fd, mode) if binary else os.fdopen(fd, mode, encoding="utf-8", newline="")
        )
        with opened as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        tmp_path.replace(target)
    except OSError as exc:
        tmp_path.unlink(missing_ok=True)
        raise _named(exc, path) from None
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise


def lock_path(path: str | Path) -> Path:
    """The lock file of an output: ``OUT.lock`` beside the real file (symlinks followed)."""
    real = Path(os.path.realpath(path))
    return real.with_name(real.name + ".lock")


@contextmanager
def output_lock(path: str | Path) -> Iterator[None]:
    """Hold an exclusive lock on the output ``path`` for the duration of a run.

    The lock is an ``flock`` on ``OUT.lock``, which holds the owner's pid and is removed
    on exit; the kernel drops the lock when its process dies (``kill -9`` included), so a
    stale file never blocks a later run.

    Raises
    ------
    InputError
        Another process holds the lock; the message names its pid.
    """
    lock = lock_path(path)
    while True:
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT, _umask_mode())
        except OSError as exc:
            raise _named(exc, path) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip() or "unknown"
            os.close(fd)
            raise InputError(
                str(path),
                f"another tdesign run (pid {holder}) is writing this output; "
                "wait for it to finish or choose another output",
            ) from None
        try:
            same = lock.stat().st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)  # the previous holder removed the file meanwhile: lock the new one
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode("ascii"), 0)
        yield
    finally:
        lock.unlink(missing_ok=True)
        os.close(fd)


def _check_finite(obj: Any, where: str = "$") -> None:
    if isinstance(obj, float) and not math.isfinite(obj):
        raise NonFiniteOutputError(f"non-finite value {obj!r} at {where}")
    if isinstance(obj, Mapping):
        for k, v in obj.items():
            _check_finite(v, f"{where}.{k}")
    elif isinstance(obj, list | tuple):
        for i, v in enumerate(obj):
            _check_finite(v, f"{where}[{i}]")


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        return float(obj)
    return obj


def write_json(path: str | Path, data: Mapping[str, Any]) -> None:
    """Write ``data`` as indented JSON, atomically; refuses NaN and infinities."""
    clean = _jsonable(data)
    _check_finite(clean)
    text = json.dumps(clean, indent=2, allow_nan=False) + "\n"
    with atomic_open(path) as fh:
        fh.write(text)


def meta_path(path: str | Path) -> Path:
    """The provenance sidecar of an output file: ``PATH.meta.json`` beside ``PATH``."""
    target = Path(path)
    return target.with_name(target.name + ".meta.json")


def read_meta(path: str | Path) -> dict[str, Any]:
    """The provenance of an output file, from its sidecar (empty when it has none)."""
    side = meta_path(path)
    if not side.is_file():
        return {}
    data = json.loads(side.read_text(encoding="utf-8"))
    return dict(data) if isinstance(data, Mapping) else {}


def read_table(path: str | Path, **options: Any) -> tuple[pd.DataFrame, dict[str, Any]]:
    """A CSV written by tdesign and its provenance: ``(frame, meta)``.

    Reads the plain format (provenance in ``PATH.meta.json``) and the older one whose
    provenance sat in leading ``# key: value`` lines, so that files made before the change
    still read. ``options`` go to :func:`pandas.read_csv`.
    """
    import pandas as pd

    target = Path(path)
    head: list[str] = []
    with target.open(encoding="utf-8") as fh:
        for line in fh:
            if not line.startswith("# "):
                break
            head.append(line[2:].rstrip("\n"))
    if not head:
        return pd.read_csv(target, **options), read_meta(target)
    meta: dict[str, Any] = {}
    for line in head:
        key, _, text = line.partition(": ")
        try:
            meta[key] = json.loads(text)
        except ValueError:
            meta[key] = text
    return pd.read_csv(target, skiprows=len(head), **options), meta


def write_csv(
    path: str | Path,
    frame: pd.DataFrame,
    meta: Mapping[str, Any] | None = None,
    columns: Sequence[str] | None = None,
) -> None:
    """Write a table as a plain CSV, atomically; refuses NaN and infinities.

    The file is a header line and one line per row, nothing else, so that
    ``pandas.read_csv(path)``, ``polars.read_csv(path)`` and the :mod:`csv` module
    read it as it is; a table without rows still has its header. The provenance
    ``meta`` (with the package version and the command line) goes to the sidecar
    ``PATH.meta.json`` (:func:`meta_path`). Floats are written with the digits that
    are stable across machines, and round-off as 0 (:mod:`tdesign.digits`, one
    policy for every table), so that the same inputs give the same bytes.

    Parameters
    ----------
    path : str or Path
        The CSV file.
    frame : pandas.DataFrame
        The table; its columns are the header.
    meta : mapping, optional
        Provenance (see :func:`provenance`).
    columns : sequence of str, optional
        The header to use when ``frame`` has no columns (a result with no rows).
    """
    if len(frame.columns) == 0:
        if not columns:
            raise ValueError(f"{path}: a CSV needs a header: give the columns of an empty table")
        frame = frame.reindex(columns=list(columns))
    numeric = frame.select_dtypes(include=[np.number])
    if numeric.size and not np.isfinite(numeric.to_numpy(dtype=float)).all():
        bad = numeric.columns[~np.isfinite(numeric.to_numpy(dtype=float)).all(axis=0)]
        raise NonFiniteOutputError(f"non-finite values in column(s) {', '.join(map(str, bad))}")
    mixed = [name for name in frame.select_dtypes(exclude=[np.number]).columns
             if any(isinstance(v, float) and not math.isfinite(v) for v in frame[name])]
    if mixed:  # a float NaN among text cells (a row without that key) would be written 'nan'
        raise NonFiniteOutputError(f"non-finite values in column(s) {', '.join(map(str, mixed))}")
    side = {**provenance(), **dict(meta or {})}
    clean = _jsonable(side)
    _check_finite(clean)
    with atomic_open(path) as fh:
        stable_frame(frame).to_csv(fh, index=False, lineterminator="\n")
    if str(path) == STDOUT or _is_special(Path(path)):
        return  # a stream or a device has no sidecar
    with atomic_open(meta_path(path)) as fh:
        fh.write(json.dumps(clean, indent=2, allow_nan=False) + "\n")


def write_figure(path: str | Path, figure: Figure, meta: Mapping[str, Any] | None = None) -> None:
    """Save a matplotlib figure atomically, reproducibly (no timestamps), with provenance."""
    target = Path(path)
    fmt = target.suffix.lstrip(".").lower() or "png"
    description = json.dumps(_jsonable(dict(meta or {})), sort_keys=True)
    if fmt == "pdf":
        metadata: dict[str, Any] = {"Subject": description, "CreationDate": None, "ModDate": None}
    elif fmt == "png":
        metadata = {"Description": description}
    else:
        metadata = {}
    with atomic_open(target, "wb") as fh:
        figure.savefig(fh, format=fmt, metadata=metadata, dpi=150, bbox_inches="tight")
