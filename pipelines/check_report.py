"""Does the committed report reproduce? Regenerate it in a fresh clone and compare (``make check-report``).

    python pipelines/check_report.py [--keep] [--threads N] [--cpu NAME]

Clones the repository's committed state (``HEAD``) into a temporary folder, deletes every
file ``make report`` generates there (the tables, figures, design files and the report;
``bench*`` and ``mutation*`` are made by other targets and kept), runs ``make report`` in
the clone with this checkout's virtualenv, a fresh numba cache and the chosen thread count
and code-generation target, and then asks git what changed: ``git status`` must be clean.
Every changed file is listed; a changed text file's lines are shown (the first 20 per
file). Exit status 0 when nothing changed, 1 otherwise.

The options make the clone's run unlike this machine's on purpose, so that a pass means
more than "the same machine gives the same bytes":

* ``--threads N``: ``NUMBA_NUM_THREADS`` (and the BLAS thread counts) of the clone's run.
* ``--cpu NAME``: numba's code-generation target (``NUMBA_CPU_NAME``; ``generic`` is
  plain x86-64, no AVX), as on an older machine.

numpy does without its AVX-512 loops in every report recipe (the Makefile sets
``NPY_DISABLE_CPU_FEATURES``), here as in the committed run.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: Files in reports/ that ``make report`` does not make (other targets do).
KEPT = ("bench", "mutation")


def _git(*args: str, cwd: Path) -> str:
    return subprocess.run(["git", *args], cwd=cwd, check=True, capture_output=True, text=True).stdout


def _generated(clone: Path) -> list[Path]:
    """The committed files under reports/ that ``make report`` regenerates."""
    names = _git("ls-files", "reports", cwd=clone).split()
    return [clone / n for n in names if not Path(n).name.startswith(KEPT)]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--python", default=str(ROOT / ".venv" / "bin" / "python"))
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--cpu", default="generic", help="NUMBA_CPU_NAME of the clone's run ('host': this CPU)")
    parser.add_argument("--keep", action="store_true", help="keep the clone (its path is printed)")
    args = parser.parse_args()

    work = Path(tempfile.mkdtemp(prefix="tdesign-check-report-"))
    clone = work / "clone"
    status = 1
    try:
        subprocess.run(["git", "clone", "--quiet", "--no-hardlinks", str(ROOT), str(clone)], check=True)
        head = _git("rev-parse", "--short", "HEAD", cwd=clone).strip()
        removed = _generated(clone)
        for path in removed:
            path.unlink()
        env = dict(os.environ)
        env.update({
            "PYTHONPATH": str(clone),  # the clone's package, ahead of this checkout's editable install
            "NUMBA_CACHE_DIR": str(work / "numba-cache"),
            "NUMBA_NUM_THREADS": str(args.threads),
            "OMP_NUM_THREADS": str(args.threads),
            "OPENBLAS_NUM_THREADS": str(args.threads),
            "MKL_NUM_THREADS": str(args.threads),
        })
        if args.cpu != "host":
            env["NUMBA_CPU_NAME"] = args.cpu
        settings = {k: env[k] for k in ("NUMBA_NUM_THREADS", "NUMBA_CPU_NAME") if k in env}
        print(f"check-report: clone of {head} in {clone}; {len(removed)} generated files removed; "
              f"make report with {settings or 'this machine settings'}", flush=True)
        stamp = work / "venv.installed"  # newer than the clone's pyproject.toml: its venv rule is satisfied
        stamp.touch()
        make = ["make", "--no-print-directory", "-C", str(clone), "report", f"PY={args.python}",
                f"VENV_STAMP={stamp}"]
        done = subprocess.run(make, env=env)
        if done.returncode != 0:
            print(f"check-report: make report failed in the clone (exit {done.returncode})", file=sys.stderr)
            return 1
        changed = _git("status", "--porcelain", "--untracked-files=all", cwd=clone).splitlines()
        if not changed:
            print(f"check-report: {len(removed)} files regenerated, git status clean: the committed report reproduces")
            status = 0
            return 0
        print(f"check-report: {len(changed)} files differ from the committed ones:")
        for line in changed:
            print("  " + line)
        for line in changed:
            name = line[3:]
            if name.endswith((".png", ".pdf")) or line.startswith("??"):
                continue
            diff = _git("diff", "--unified=0", "--no-color", "--", name, cwd=clone).splitlines()
            body = [d for d in diff if d[:1] in "+-" and not d.startswith(("+++", "---"))]
            print(f"--- {name}: {len(body)} changed lines" + (" (first 20)" if len(body) > 20 else ""))
            for d in body[:20]:
                print("    " + d[:200])
        return 1
    finally:
        if args.keep or status != 0:
            print(f"check-report: the clone is kept in {clone}")
        else:
            shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
