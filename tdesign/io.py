"""Files: atomic writes of JSON, CSV and figures, with provenance.

Every file tdesign writes goes through this module. A file is written to a
temporary sibling and renamed over the target, so a reader never sees half a file
and an interrupted run leaves the previous file (or none) in place. NaN and
infinities are refused: they never reach an output file.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Iterator, Mapping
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
    "provenance",
    "write_csv",
    "write_figure",
    "write_json",
]


class NonFiniteOutputError(ValueError):
    """An output held NaN or infinity; nothing was written."""


def provenance(design: Any = None, method: str | None = None, **extra: Any) -> dict[str, Any]:
    """What made an output: package version, design fields and method."""
    out: dict[str, Any] = {"tdesign_version": __version__}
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


def write_csv(
    path: str | Path, frame: pd.DataFrame, meta: Mapping[str, Any] | None = None
) -> None:
    """Write a table as CSV, atomically; refuses NaN and infinities.

    ``meta`` becomes leading ``# key: value`` lines (read back with
    ``pandas.read_csv(path, comment="#")``). Floats are written with 12 significant
    digits so that the same inputs give the same bytes.
    """
    numeric = frame.select_dtypes(include=[np.number])
    if numeric.size and not np.isfinite(numeric.to_numpy(dtype=float)).all():
        bad = numeric.columns[~np.isfinite(numeric.to_numpy(dtype=float)).all(axis=0)]
        raise NonFiniteOutputError(f"non-finite values in column(s) {', '.join(map(str, bad))}")
    with atomic_open(path) as fh:
        for key, value in (meta or {}).items():
            text = json.dumps(_jsonable(value)) if not isinstance(value, str) else value
            fh.write(f"# {key}: {text}\n")
        frame.to_csv(fh, index=False, float_format="%.12g", lineterminator="\n")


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
