"""Mutation scores of the core modules from a mutmut run: reports/mutation.csv.

    python pipelines/mutation.py [--mutants mutants] [--out reports/mutation.csv]
        [--survivors reports/mutation_survivors.csv]

Reads the results mutmut leaves in ``mutants/tdesign/MODULE.py.meta`` (run by
``make mutation``). One row per module: mutants, killed (a timeout counts as killed),
survived, equivalent (survivors listed in ``pipelines/mutation_equivalent.toml`` with
the reason they cannot be killed), not checked, and the score
``killed / (checked - equivalent)``. The survivors table lists every surviving
mutant with its reason when it is equivalent, so each one is either killed by a new
test or explained.
"""

from __future__ import annotations

import argparse
import json
import tomllib
from pathlib import Path

import pandas as pd

from tdesign.io import provenance, write_csv

KILLED = {1, 3, 24, -24, 36, 152, 255}  # mutmut: killed, pytest internal error, timeouts
SURVIVED = {0}
CORE = ("statics", "geometry", "lp", "workspace", "kinetostatics", "modulation")
EQUIVALENT = Path(__file__).with_name("mutation_equivalent.toml")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mutants", type=Path, default=Path("mutants"))
    parser.add_argument("--out", type=Path, default=Path("reports/mutation.csv"))
    parser.add_argument("--survivors", type=Path, default=Path("reports/mutation_survivors.csv"))
    args = parser.parse_args()
    equivalent: dict[str, str] = tomllib.loads(EQUIVALENT.read_text(encoding="utf-8")).get("equivalent", {})
    rows, survivors = [], []
    for module in CORE:
        meta = args.mutants / "tdesign" / f"{module}.py.meta"
        if not meta.exists():
            continue
        codes: dict[str, int | None] = json.loads(meta.read_text(encoding="utf-8"))["exit_code_by_key"]
        checked = {k: c for k, c in codes.items() if c is not None}
        if not checked:
            continue
        killed = sum(c in KILLED for c in checked.values())
        alive = sorted(k for k, c in checked.items() if c in SURVIVED)
        eq = [k for k in alive if k in equivalent]
        other = len(checked) - killed - len(alive)  # no tests, skipped, suspicious, segfault
        denominator = len(checked) - len(eq)
        rows.append({
            "module": module,
            "mutants": len(codes),
            "checked": len(checked),
            "killed": killed,
            "survived": len(alive) - len(eq),
            "equivalent": len(eq),
            "other": other,
            "score": killed / denominator if denominator else 1.0,
        })
        survivors += [{"mutant": k, "equivalent": k in equivalent, "reason": equivalent.get(k, "")}
                      for k in alive]
    write_csv(args.out, pd.DataFrame(rows), provenance(None, "mutmut (pyproject [tool.mutmut])"))
    write_csv(args.survivors, pd.DataFrame(survivors, columns=["mutant", "equivalent", "reason"]),
              provenance(None, "mutmut"))
    for row in rows:
        print(f"{row['module']:14s} {row['killed']:4d}/{row['checked'] - row['equivalent']:4d} killed "
              f"({100 * row['score']:.1f} %), {row['survived']} survived, {row['equivalent']} equivalent")


if __name__ == "__main__":
    main()
