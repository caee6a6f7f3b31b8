"""Mutation scores per module from the mutmut runs: reports/mutation.csv and the survivors.

    python pipelines/mutation.py [--out reports/mutation.csv]
        [--survivors reports/mutation_survivors.csv] [--keep-killed]
    python pipelines/mutation.py --check [--out reports/mutation.csv]

Reads what ``pipelines/mutation_run.py`` records (``MUTANTS_DIR/runs.json``: commit, test
selection, the module's sha256) and the results mutmut leaves beside the mutated sources
(``MUTANTS_DIR/tdesign/.../MODULE.py.meta``), for both groups of modules (the core ones in
``mutants/``, the kernels, run without numba, in ``mutants-kernels/``).

One row per module: mutants, killed (a timeout counts as killed), survived, equivalent
(survivors listed in ``pipelines/mutation_equivalent.toml`` with the reason no test can
kill them), crashed (pytest's internal error, exit 3: counted apart, *not* as a kill),
no_tests and other (segfault, suspicious), and the score ``killed / (checked - equivalent)``;
``not_checked`` counts the mutants a run stopped before (the score is then over fewer).
Each row records the commit and test selection it was measured with and the module's
sha256 (and, when survivors were re-run by name after new tests, that run's commit and tests
as ``rechecked_*``); ``fresh`` says whether the module's source is still that one (a module changed
since makes only its own row stale). Rows of modules not run again are kept as they were.

The listed equivalents are checked in the same run: one that a test now kills leaves the
list (the file is rewritten without it, unless ``--keep-killed``), and one whose mutant no
longer exists is reported. The survivors table lists every surviving mutant of the scored
modules with its change (the line before and after) and, when equivalent, the reason.

``--check`` only compares the table's sha256s with the tree and prints which rows are
stale, and exits 1 if any is.
"""

from __future__ import annotations

import argparse
import ast
import difflib
import fnmatch
import hashlib
import json
import sys
import tomllib
from pathlib import Path
from typing import Any

import pandas as pd

from tdesign.io import provenance, write_csv

ROOT = Path(__file__).resolve().parents[1]
EQUIVALENT = Path(__file__).with_name("mutation_equivalent.toml")
KILLED = {1, 24, -24, 36, 152, 255}  # mutmut: a test failed; a timeout (SIGXCPU / over time)
SURVIVED = {0}
CRASHED = {3}  # pytest internal error: e.g. a session hook broken by the mutant, before any test
NO_TESTS = {5, 33}
COLUMNS = [
    "module", "mutants", "not_checked", "killed", "survived", "equivalent", "crashed", "no_tests", "other",
    "score", "fresh", "source", "source_sha256", "commit", "tree_differs", "tests", "tests_sha256",
    "env", "started", "wall_s", "rechecked", "rechecked_commit", "rechecked_tests_sha256", "rechecked_started",
]


def _group_dirs() -> dict[str, Path]:
    """The mutants folder of every group: ``core`` (``[tool.mutmut]``) and each
    ``[tool.tdesign.mutation.*]`` table (a module's own table inherits its group's folder)."""
    tool = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"]
    core = tool["mutmut"].get("mutants_dir", "mutants")
    groups = tool.get("tdesign", {}).get("mutation", {})
    kernels = groups.get("kernels", {}).get("mutants_dir", core)
    out = {"core": ROOT / core}
    for name, table in groups.items():
        inherited = kernels if name.startswith("kernels.") else core
        out[name] = ROOT / table.get("mutants_dir", inherited)
    return out


def _mutants_dirs() -> list[Path]:
    """The mutants folder of every group (``[tool.mutmut]`` and ``[tool.tdesign.mutation.*]``)."""
    return list(dict.fromkeys(_group_dirs().values()))


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else ""


def _functions(source: str) -> dict[str, list[str]]:
    """Lines of every function of a module and of its classes, by name."""
    lines = source.splitlines()
    out: dict[str, list[str]] = {}
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and node.end_lineno is not None:
            out[node.name] = lines[node.lineno - 1 : node.end_lineno]
    return out


def _change(functions: dict[str, list[str]], mutant: str) -> str:
    """The lines a mutant changes, ``- before`` then ``+ after``, from the mutated source."""
    name = mutant.rsplit(".", 1)[-1]
    original = name.rsplit("_", 1)[0] + "_orig"
    if name not in functions or original not in functions:
        return ""
    before = functions[original][1:]  # the def line holds the name
    after = functions[name][1:]
    lines = [line for line in difflib.unified_diff(before, after, lineterm="", n=0)
             if line[:1] in "+-" and not line.startswith(("---", "+++"))]
    return " | ".join(f"{line[0]} {line[1:].strip()}" for line in lines)


def _prune(keys: set[str], path: Path = EQUIVALENT) -> None:
    """Rewrite the equivalents list without the entries ``keys`` (one entry a line)."""
    kept = []
    for line in path.read_text(encoding="utf-8").splitlines(keepends=True):
        stripped = line.strip()
        if stripped and not stripped.startswith(("#", "[")):
            key = next(iter(tomllib.loads(stripped)))
            if key in keys:
                continue
        kept.append(line)
    path.write_text("".join(kept), encoding="utf-8")


def score(mutants_dir: Path, record: dict[str, Any], equivalent: dict[str, str],
          partial: dict[str, Any] | None = None) -> tuple[
        dict[str, Any], list[dict[str, Any]], set[str], list[str]]:
    """Row, survivors, killed equivalents and missing equivalents of one module's run.

    ``partial`` is a later run of named mutants of the module (survivors re-checked after new
    tests): mutmut keeps its results in the same place, so they are in the score already; the
    row says how many mutants it re-ran, at which commit and with which tests.
    """
    meta = mutants_dir / (record["source"] + ".meta")
    codes: dict[str, int | None] = json.loads(meta.read_text(encoding="utf-8"))["exit_code_by_key"]
    mutated = mutants_dir / record["source"]
    functions = _functions(mutated.read_text(encoding="utf-8")) if mutated.is_file() else {}
    prefix = f"tdesign.{record['module']}."
    listed = {k for k in equivalent if k.startswith(prefix) and "." not in k[len(prefix):]}
    alive = sorted(k for k, c in codes.items() if c in SURVIVED)
    eq = [k for k in alive if k in listed]
    killed = sum(c in KILLED for c in codes.values())
    crashed = sum(c in CRASHED for c in codes.values())
    no_tests = sum(c in NO_TESTS for c in codes.values())
    unchecked = sum(c is None for c in codes.values())  # a run stopped before it reached them
    checked = len(codes) - unchecked
    row = {
        "module": record["module"],
        "mutants": len(codes),
        "not_checked": unchecked,
        "killed": killed,
        "survived": len(alive) - len(eq),
        "equivalent": len(eq),
        "crashed": crashed,
        "no_tests": no_tests,
        "other": checked - killed - len(alive) - crashed - no_tests,
        "score": round(killed / (checked - len(eq)), 4) if checked > len(eq) else "",
        "source": record["source"],
        "source_sha256": record["source_sha256"],
        "commit": record["commit"],
        "tree_differs": record["tree_differs"],
        "tests": " ".join(record["tests"]),
        "tests_sha256": record["tests_sha256"],
        "env": " ".join(f"{k}={v}" for k, v in sorted(record["env"].items())),
        "started": record["started"],
        "wall_s": record.get("wall_s", ""),  # none while the run goes on
        "rechecked": "", "rechecked_commit": "", "rechecked_tests_sha256": "", "rechecked_started": "",
    }
    if partial is not None:
        asked = [k for k in codes if any(fnmatch.fnmatchcase(k, p) for p in partial["mutants_asked"])]
        row.update(rechecked=len(asked), rechecked_commit=partial["commit"],
                   rechecked_tests_sha256=partial["tests_sha256"], rechecked_started=partial["started"])
    survivors = [{"module": record["module"], "mutant": k, "equivalent": k in listed,
                  "change": _change(functions, k), "reason": equivalent.get(k, "")} for k in alive]
    killed_listed = {k for k in listed if codes.get(k, 0) in KILLED}
    missing = sorted(k for k in listed if k not in codes)
    return row, survivors, killed_listed, missing


def recheck(mutants_dir: Path, record: dict[str, Any], equivalent: dict[str, str],
            survivors: list[dict[str, Any]]) -> set[str]:
    """Apply a partial run (named mutants only) of a module whose score is not re-run.

    Survivors it kills leave the survivors table (in place); returns the listed equivalents
    it killed. The module's row is left as it was: stale unless its source is unchanged.
    """
    meta = mutants_dir / (record["source"] + ".meta")
    codes: dict[str, int | None] = json.loads(meta.read_text(encoding="utf-8"))["exit_code_by_key"]
    asked = {k for k in codes if any(fnmatch.fnmatchcase(k, pattern) for pattern in record["mutants_asked"])}
    gone = {k for k in asked if codes[k] in KILLED}
    survivors[:] = [s for s in survivors if s["mutant"] not in gone]
    for key in sorted(gone - set(equivalent)):
        print(f"survivor {key} is killed now: removed from the survivors")
    return {k for k in gone if k in equivalent}


def check(table: Path) -> int:
    """Print the rows whose module changed since it was scored; 1 if any did."""
    rows = pd.read_csv(table, keep_default_na=False)
    stale = 0
    for row in rows.to_dict("records"):
        now = _sha256(ROOT / str(row.get("source") or f"tdesign/{row['module']}.py"))
        fresh = bool(row.get("source_sha256")) and now == row["source_sha256"]
        stale += not fresh
        scored = row.get("commit") or "an unknown commit"
        print(f"{row['module']:22s} {'fresh' if fresh else 'STALE'} (scored at {scored})")
    return 1 if stale else 0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "reports/mutation.csv")
    parser.add_argument("--survivors", type=Path, default=ROOT / "reports/mutation_survivors.csv")
    parser.add_argument("--keep-killed", action="store_true", help="leave killed equivalents on the list")
    parser.add_argument("--check", action="store_true", help="only say which rows are stale")
    parser.add_argument("--equivalent", type=Path, default=EQUIVALENT, help="the equivalents list")
    parser.add_argument("--mutants-dir", type=Path, action="append",
                        help="a mutants folder (default: every group's of pyproject.toml)")
    args = parser.parse_args()
    if args.check:
        sys.exit(check(args.out))
    equivalent: dict[str, str] = tomllib.loads(args.equivalent.read_text(encoding="utf-8")).get("equivalent", {})
    rows: dict[str, dict[str, Any]] = {}
    survivors: dict[str, list[dict[str, Any]]] = {}
    if args.out.exists():  # rows of modules not run again stay, marked by their own sha256
        for row in pd.read_csv(args.out, keep_default_na=False).to_dict("records"):
            rows[str(row["module"])] = {c: row.get(c, "") for c in COLUMNS}
    if args.survivors.exists():
        for row in pd.read_csv(args.survivors, keep_default_na=False).to_dict("records"):
            module = str(row.get("module") or ".".join(str(row["mutant"]).split(".")[1:-1]))
            survivors.setdefault(module, []).append({**row, "module": module})
    killed_listed: set[str] = set()
    scored: set[str] = set()
    group_dirs = _group_dirs()
    for mutants_dir in args.mutants_dir or _mutants_dirs():
        runs_path = mutants_dir / "runs.json"
        if not runs_path.exists():
            continue
        runs = json.loads(runs_path.read_text(encoding="utf-8"))
        for module in [m for m, r in runs.items() if m != "partial" and "group" in r]:
            if group_dirs.get(runs[module]["group"], mutants_dir).resolve() != mutants_dir.resolve():
                del runs[module]  # a run of before the module had a folder of its own
        for module, record in sorted(runs.get("partial", {}).items()):
            if module in runs:
                continue  # a full run of the module is scored below
            killed = recheck(mutants_dir, record, equivalent, survivors.setdefault(module, []))
            killed_listed |= killed
            for key in sorted(killed):
                print(f"equivalent {key} is killed now: {'kept on' if args.keep_killed else 'removed from'} the list")
        for module, record in sorted(runs.items()):
            if module == "partial":
                continue
            if not (mutants_dir / (record["source"] + ".meta")).exists():
                print(f"tdesign.{module}: no mutants generated yet in {mutants_dir.name}/, not scored")
                continue
            later = runs.get("partial", {}).get(module)
            if later is not None and later["started"] < record["started"]:
                later = None  # (a launcher of before this rule left it there)
            row, alive, killed, missing = score(mutants_dir, record, equivalent, later)
            rows[module], survivors[module] = row, alive
            scored.add(module)
            killed_listed |= killed
            for key in sorted(killed):
                print(f"equivalent {key} is killed now: {'kept on' if args.keep_killed else 'removed from'} the list")
            for key in missing:
                print(f"equivalent {key} is no mutant of tdesign.{module} any more (renumbered or gone): review it")
    for module in set(rows) - scored:  # the last results of a module not run again, against today's list
        row, alive = rows[module], survivors.get(module, [])
        eq = sum(a["mutant"] in equivalent for a in alive)
        checked = int(row["mutants"]) - int(row.get("not_checked") or 0)
        row["equivalent"], row["survived"] = eq, len(alive) - eq
        row["score"] = round(int(row["killed"]) / (checked - eq), 4) if checked > eq else ""
    for row in rows.values():
        row["fresh"] = bool(row.get("source_sha256")) and _sha256(
            ROOT / str(row.get("source") or f"tdesign/{row['module']}.py")) == row["source_sha256"]
    table = pd.DataFrame([rows[m] for m in sorted(rows)], columns=COLUMNS)
    alive_table = pd.DataFrame(  # equivalent and reason from the list as it is now
        [{"module": m, "mutant": s["mutant"], "equivalent": s["mutant"] in equivalent,
          "change": s.get("change") or "", "reason": equivalent.get(s["mutant"], "")}
         for m in sorted(survivors) for s in survivors[m]],
        columns=["module", "mutant", "equivalent", "change", "reason"])
    write_csv(args.out, table, provenance(None, "mutmut via pipelines/mutation_run.py"))
    write_csv(args.survivors, alive_table, provenance(None, "mutmut via pipelines/mutation_run.py"))
    if killed_listed and not args.keep_killed:
        _prune(killed_listed, args.equivalent)
    for row in table.to_dict("records"):
        pct = f"{100 * float(row['score']):.1f} %" if row["score"] != "" else "no score"
        print(f"{row['module']:22s} {row['killed']} killed ({pct}), {row['survived']} survived, "
              f"{row['equivalent']} equivalent, {row['crashed']} crashed, {row['not_checked'] or 0} not checked"
              f"{'' if row['fresh'] else ', STALE'}")


if __name__ == "__main__":
    main()
