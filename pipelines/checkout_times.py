"""Make's timestamps on a fresh checkout: committed outputs made from the committed inputs count as up to date.

    python3 pipelines/checkout_times.py record --out reports/made_from.txt
    python3 pipelines/checkout_times.py restore --record reports/made_from.txt --stamp build/checkout-times.mk

git writes the files of a checkout in path order, at checkout time, so the sources under
``tdesign/`` come out a little newer than the ``reports/`` made from them, and ``make
report`` in a fresh clone would recompute every step although nothing changed (a full
regeneration is the job of ``make check-report``). Timestamps cannot say what the
content of the files can, so:

* ``record`` (the last step of ``make report``, after the report is written): one line
  per file, ``<git blob id> <path>``, of every tracked input (``tdesign/``,
  ``pipelines/``, ``examples/``, ``reports/bench*``) and every output (the rest of
  ``reports/``, untracked ones too, ignored ones not), sorted by path. The record is the
  same bytes wherever the same files are made.
* ``restore`` (once per checkout: its stamp lives in ``build/``, which no clone has):
  an input whose content is the recorded one is dated two days back, an output whose
  content is the recorded one a day back; an output that differs from the record is
  dated 1970 (make remakes it), and an input that differs keeps its time (make remakes
  what depends on it). Without a record, or outside a git checkout, nothing is touched.

Standard library and git only: it runs before the virtualenv exists.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import subprocess
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: Folders whose tracked files are inputs of the report steps.
INPUTS = ("tdesign/", "pipelines/", "examples/")
#: Files of reports/ made by other targets (``make bench``, ``make mutation``): inputs too.
KEPT = ("bench", "mutation")
DAY = 86400.0


def _git_paths(root: Path, *args: str) -> set[str]:
    out = subprocess.run(["git", "ls-files", "-z", *args], cwd=root, check=True, capture_output=True).stdout
    return {p for p in out.decode("utf-8", "surrogateescape").split("\0") if p}


def _tracked(root: Path) -> list[str] | None:
    """The paths of the checkout at ``root`` the record covers: the tracked inputs and every
    file of reports/ but the ignored ones (an output made but not yet added to git is in the
    record it will be committed with); ``None`` outside a git checkout."""
    try:
        paths = _git_paths(root, "--", *INPUTS) | _git_paths(root, "--cached", "--others",
                                                             "--exclude-standard", "--", "reports/")
    except (OSError, subprocess.CalledProcessError):
        return None
    return sorted(paths)


def blob_id(path: Path) -> str:
    """git's object id of a file's content (``git hash-object``), without running git per file."""
    data = path.read_bytes()
    return hashlib.sha1(b"blob %d\0" % len(data) + data).hexdigest()


def is_output(path: str, record: str) -> bool:
    """A file that ``make report`` makes (under reports/, not made by another target)."""
    return path.startswith("reports/") and path != record and not Path(path).name.startswith(KEPT)


def record_text(root: Path, record: str) -> str:
    """The record of the checkout at ``root`` (``record``: its own path, left out)."""
    paths = _tracked(root) or []
    lines = [f"{blob_id(root / p)} {p}" for p in paths if p != record and (root / p).is_file()]
    return "\n".join(lines) + "\n"


def restore(root: Path, record: str) -> dict[str, int]:
    """Date the files of ``root`` as the module docstring says; counts per kind."""
    counts = {"inputs as recorded": 0, "inputs changed": 0, "outputs as recorded": 0, "outputs remade": 0}
    paths = _tracked(root)
    record_path = root / record
    if paths is None or not record_path.is_file():
        return counts
    recorded: dict[str, str] = {}
    for line in record_path.read_text(encoding="utf-8").splitlines():
        blob, _, name = line.partition(" ")
        recorded[name] = blob
    now = time.time()
    for p in paths:
        path = root / p
        if p == record or not path.is_file() or path.is_symlink():
            continue
        same = recorded.get(p) == blob_id(path)
        if is_output(p, record):
            stamp = now - DAY if same else 0.0
            counts["outputs as recorded" if same else "outputs remade"] += 1
        elif same:
            stamp = now - 2 * DAY
            counts["inputs as recorded"] += 1
        else:
            counts["inputs changed"] += 1
            continue
        os.utime(path, (stamp, stamp))
    return counts


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    rec = sub.add_parser("record", help="write the record of this checkout")
    rec.add_argument("--out", type=Path, required=True)
    res = sub.add_parser("restore", help="date a fresh checkout's files by the record")
    res.add_argument("--record", type=Path, required=True)
    res.add_argument("--stamp", type=Path, required=True, help="written when done (a makefile comment)")
    args = parser.parse_args(argv)
    if args.command == "record":
        name = args.out.resolve().relative_to(ROOT).as_posix()
        text = record_text(ROOT, name)
        if not args.out.is_file() or args.out.read_text(encoding="utf-8") != text:
            tmp = args.out.with_name(args.out.name + ".tmp")
            tmp.write_text(text, encoding="utf-8")
            tmp.replace(args.out)
        return 0
    counts = restore(ROOT, args.record.resolve().relative_to(ROOT).as_posix())
    summary = ", ".join(f"{v} {k}" for k, v in counts.items())
    print(f"checkout times: {summary}", flush=True)
    args.stamp.parent.mkdir(parents=True, exist_ok=True)
    args.stamp.write_text(f"# pipelines/checkout_times.py restore ran in this checkout: {summary}\n",
                          encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
