"""Files: atomic writes of JSON, CSV, TOML and figures, with provenance.

Every file tdesign writes goes through this module. A file is written to a
temporary sibling and renamed over the target, so a reader never sees half a file
and an interrupted run leaves the previous file (or none) in place. NaN and
infinities are refused: they never reach an output file.

A CSV is plain (one header line, then the rows) so that any reader takes it as it
is; what made it (version, command, design, method) goes to a JSON sidecar,
``PATH.meta.json``. JSON outputs carry the same provenance keys inline.
"""

from __future__ import annotations

import json
import math
import os
import shlex
import sys
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np

from tdesign import __version__

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

__all__ = [
    "NonFiniteOutputError",
    "atomic_open",
    "command_line",
    "meta_path",
    "provenance",
    "read_meta",
    "read_table",
    "write_csv",
    "write_figure",
    "write_json",
]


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


def provenance(design: Any = None, method: str | None = None, **extra: Any) -> dict[str, Any]:
    """What made an output: package version, command line, design fields and method."""
    out: dict[str, Any] = {"tdesign_version": __version__, "command": command_line()}
    if design is not None:
        out["design"] = design.to_dict() if hasattr(design, "to_dict") else design
    if method is not None:
        out["method"] = method
    out.update(extra)
    return out


@contextmanager
def atomic_open(path: str | Path, mode: str = "w") -> Iterator[IO[Any]]:
    """Open a temporary sibling of ``path``; rename it over ``path`` on success only."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".partial", dir=target.parent)
    tmp_path = Path(tmp)
    try:
        opened: IO[Any] = (
            os.fdopen(fd, mode) if "b" in mode else os.fdopen(fd, mode, encoding="utf-8", newline="")
        )
        with opened as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        tmp_path.replace(target)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise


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
    ``PATH.meta.json`` (:func:`meta_path`). Floats are written with 12 significant
    digits so that the same inputs give the same bytes.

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
    side = {**provenance(), **dict(meta or {})}
    clean = _jsonable(side)
    _check_finite(clean)
    with atomic_open(path) as fh:
        frame.to_csv(fh, index=False, float_format="%.12g", lineterminator="\n")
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
