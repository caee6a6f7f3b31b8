"""A journal of the search's evaluations, so that an interrupted ``tdesign optimise`` resumes.

The search is deterministic for a seed: the same spec asks for the same points in the
same order. Every evaluation is appended to ``OUT.journal`` in the sweep's journal format
(:mod:`tdesign.sweep_run`: a header with the run's sha256, one JSON line per row with
its checksum, a torn last line ignored); on ``--resume`` the search replays, taking each
evaluation whose index and point match a journal row instead of computing it, and
computes the rest. A journal of another run (spec, seed or base design) is refused.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import IO, Any

from tdesign.errors import InputError
from tdesign.optimise.problem import Evaluation
from tdesign.version import __version__

__all__ = ["EvaluationJournal", "run_digest"]


def run_digest(spec_digest: str, seed: int, base: Mapping[str, Any]) -> str:
    """sha256 of what determines the evaluations: the spec, the seed and the base design."""
    text = json.dumps({"spec": spec_digest, "seed": seed, "base": dict(base)}, sort_keys=True,
                      separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


class EvaluationJournal:
    """Append-only journal of evaluations (index, point, score, feasibility, metrics).

    Parameters
    ----------
    path : Path
        ``OUT.journal``.
    digest : str
        :func:`run_digest` of this run.
    resume : bool
        Keep the rows of an existing journal of the same run; without it an existing
        journal is an :class:`~tdesign.errors.InputError` (nothing is overwritten).
    """

    def __init__(self, path: Path, digest: str, resume: bool = False) -> None:
        from tdesign.io import atomic_open
        from tdesign.sweep_run import JOURNAL_FORMAT, read_journal

        self.path = path
        self.digest = digest
        self.rows: dict[int, dict[str, Any]] = {}
        self.reused = 0
        if path.exists():
            if not resume:
                raise InputError(str(path), "a journal of an unfinished optimisation exists: pass "
                                 "--resume to continue it or remove the file to start again")
            found = read_journal(path, row_ok=_row_ok)
            if found.digest != digest:
                raise InputError(str(path), f"the run changed since this journal was written (hash "
                                 f"{found.digest[:12]}, now {digest[:12]}): remove it to start again")
            self.rows = dict(found.rows)
        header = {"format": JOURNAL_FORMAT, "sha256": digest, "designs": 0,
                  "tdesign_version": __version__, "columns": ["x", "objective", "feasible",
                                                              "violation", "metrics"]}
        with atomic_open(path) as fh:  # header and kept rows at once: never a headless journal
            fh.write(json.dumps(header, sort_keys=True) + "\n")
            for row in self.rows.values():
                fh.write(_line(row, digest))
        self._fh: IO[str] = path.open("a", encoding="utf-8", newline="\n")

    def lookup(self, index: int, x: tuple[float, ...]) -> Evaluation | None:
        """The journalled evaluation ``index`` when it is of the point ``x``."""
        row = self.rows.get(index)
        if row is None or tuple(float(v) for v in row["x"]) != x:
            return None
        self.reused += 1
        return Evaluation(x, float(row["objective"]), bool(row["feasible"]), float(row["violation"]),
                          dict(row["metrics"]))

    def record(self, index: int, ev: Evaluation) -> None:
        """Append evaluation ``index`` (flushed; fsynced by :meth:`close`)."""
        row = {"index": index, "x": list(ev.x), "objective": ev.objective, "feasible": ev.feasible,
               "violation": ev.violation, "metrics": ev.metrics}
        self.rows[index] = row
        self._fh.write(_line(row, self.digest))
        self._fh.flush()

    def close(self) -> None:
        """Flush to disk and close (the journal stays until :meth:`remove`)."""
        if not self._fh.closed:
            self._fh.flush()
            os.fsync(self._fh.fileno())
            self._fh.close()

    def remove(self) -> None:
        """Close and delete the journal (the run finished and its outputs are written)."""
        self.close()
        self.path.unlink(missing_ok=True)


def _line(row: Mapping[str, Any], digest: str) -> str:
    """A journal line, its checksum keyed to the run (a row of another run does not check)."""
    from tdesign.sweep_run import row_digest

    return json.dumps({**row, "sha": row_digest(row, digest)}, allow_nan=False, separators=(",", ":")) + "\n"


def _finite(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _row_ok(row: Mapping[str, Any]) -> bool:
    """Whether a journal row is whole: its keys, an index, finite numbers, plain metrics."""
    if set(row) != {"index", "x", "objective", "feasible", "violation", "metrics"}:
        return False
    index, x, metrics = row["index"], row["x"], row["metrics"]
    if not isinstance(index, int) or isinstance(index, bool) or index < 0:
        return False
    if not isinstance(x, list) or not x or not all(_finite(v) for v in x):
        return False
    if not (_finite(row["objective"]) and _finite(row["violation"]) and isinstance(row["feasible"], bool)):
        return False
    return isinstance(metrics, dict) and all(
        isinstance(v, str | bool) or _finite(v) for v in metrics.values())
