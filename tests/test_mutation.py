"""pipelines/mutation.py: scores from a mutmut run, freshness, and the equivalents re-check."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
SOURCE = "tdesign/kernels/labels.py"
MUTANT = "tdesign.kernels.labels.x__find__mutmut_"


def _run(tmp_path: Path, *extra: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, str(ROOT / "pipelines" / "mutation.py"), "--mutants-dir", str(tmp_path / "m"),
         "--equivalent", str(tmp_path / "eq.toml"), "--out", str(tmp_path / "s.csv"),
         "--survivors", str(tmp_path / "v.csv"), *extra],
        cwd=tmp_path, capture_output=True, text=True, check=False)


def test_scores_count_crashes_apart_recheck_equivalents_and_mark_staleness(tmp_path: Path) -> None:
    sha = hashlib.sha256((ROOT / SOURCE).read_bytes()).hexdigest()
    folder = tmp_path / "m"
    (folder / SOURCE).parent.mkdir(parents=True)
    # killed 1, 2; survived 3 (listed), 4 (not listed); crashed in a session hook 5; listed 6 killed;
    # not reached 7; listed 9 no longer exists
    codes = {f"{MUTANT}{k}": c for k, c in [(1, 1), (2, 36), (3, 0), (4, 0), (5, 3), (6, 1), (7, None)]}
    (folder / (SOURCE + ".meta")).write_text(json.dumps({"exit_code_by_key": codes}))
    (folder / SOURCE).write_text("def x__find__mutmut_orig(a):\n    return a + 1\n\n"
                                 "def x__find__mutmut_4(a):\n    return a - 1\n")
    record = {"module": "kernels.labels", "source": SOURCE, "source_sha256": sha, "commit": "abc",
              "tree_differs": False, "tests": ["tests/test_kernels_plain.py"], "tests_sha256": "t",
              "env": {"NUMBA_DISABLE_JIT": "1"}, "started": "now", "wall_s": 1.0}
    (folder / "runs.json").write_text(json.dumps({"kernels.labels": record}))
    (tmp_path / "eq.toml").write_text(f'# kept\n[equivalent]\n"{MUTANT}3" = "same"\n"{MUTANT}6" = "wrong"\n'
                                      f'"{MUTANT}9" = "gone"\n')
    proc = _run(tmp_path)
    assert proc.returncode == 0, proc.stderr
    row = pd.read_csv(tmp_path / "s.csv").iloc[0]
    assert (row["mutants"], row["not_checked"], row["killed"], row["survived"], row["equivalent"],
            row["crashed"]) == (7, 1, 3, 1, 1, 1)
    assert row["score"] == round(3 / 5, 4)  # 6 checked, 1 equivalent; the crash is no kill
    assert bool(row["fresh"])
    assert row["commit"] == "abc"
    assert row["tests"] == "tests/test_kernels_plain.py"
    assert f"{MUTANT}6 is killed now" in proc.stdout
    assert f"{MUTANT}9 is no mutant" in proc.stdout
    listed = (tmp_path / "eq.toml").read_text()
    assert f"{MUTANT}6" not in listed
    assert f"{MUTANT}3" in listed
    assert listed.startswith("# kept")
    survivors = pd.read_csv(tmp_path / "v.csv", keep_default_na=False)
    assert survivors["mutant"].tolist() == [f"{MUTANT}3", f"{MUTANT}4"]
    assert survivors["change"].tolist()[1] == "- return a + 1 | + return a - 1"
    assert _run(tmp_path, "--check").returncode == 0
    table = pd.read_csv(tmp_path / "s.csv")
    table["source_sha256"] = "0" * 64  # as if the module changed since it was scored
    table.to_csv(tmp_path / "s.csv", index=False)
    check = _run(tmp_path, "--check")
    assert check.returncode == 1
    assert "STALE" in check.stdout


def test_a_package_run_asks_for_its_own_mutants_only() -> None:
    # `kernels` (tdesign/kernels/__init__.py) shares its group's mutants folder with the kernel
    # modules: its run must not run theirs
    import fnmatch
    import importlib.util

    spec = importlib.util.spec_from_file_location("mutation_run", ROOT / "pipelines" / "mutation_run.py")
    assert spec is not None
    assert spec.loader is not None
    run = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(run)
    own = run.mutant_prefix("kernels") + "*"
    assert fnmatch.fnmatchcase("tdesign.kernels.x_design_params__mutmut_3", own)
    assert not fnmatch.fnmatchcase("tdesign.kernels.grid.x_pose_state__mutmut_3", own)
    assert run.mutant_prefix("kernels.grid") == "tdesign.kernels.grid."
    assert run.mutant_prefix("statics") == "tdesign.statics."
