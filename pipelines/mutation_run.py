"""Run mutmut on one module and record what the run was: commit, tests, the module's sha256.

    python pipelines/mutation_run.py MODULE [--max-children N] [MUTANT ...]

``MODULE`` is a module of ``tdesign`` (``statics``, ``regions``, ``kernels.grid``; ``kernels``
for ``tdesign/kernels/__init__.py``). Every mutant of the module is run again (mutmut keeps
old results unless a mutant is named), or only the ``MUTANT`` names given (globs allowed).

Groups of modules, each with its own mutants folder:

- *core* (``[tool.mutmut]`` in ``pyproject.toml``): the Python modules, with the numba
  kernels compiled as in use;
- *kernels* (``[tool.tdesign.mutation.kernels]`` on top of it): the numba kernels with
  ``NUMBA_DISABLE_JIT=1``, so that mutmut's Python-level mutants run. mutmut leaves every
  decorated function alone; here a function whose only decorators are the project's
  ``@kernel(...)`` is mutated like an undecorated one (under ``NUMBA_DISABLE_JIT`` that
  decorator returns the function itself, so the trampoline mutmut puts under it is called
  as plain Python);
- a module with a table ``[tool.tdesign.mutation.MODULE]`` of its own (``regions``,
  ``"kernels.cartesian"``), on top of its group's: its own mutants folder and tests.

The run's record goes to ``MUTANTS_DIR/runs.json`` (one entry per module, replaced by the
module's next run): the commit, whether the tree differed from it, the module's sha256, the
pytest selection and the sha256 of those test files, the environment set, the mutants
asked for and the wall time. ``pipelines/mutation.py`` scores from it. A run of named mutants
(survivors re-checked after new tests) is kept beside the module's full run, and its commit
and tests go into the score's row as ``rechecked_*``; the module's next full run drops it.
mutmut resets every result that an edited test file covered, so after new tests a run of
named mutants leaves the other mutants of those functions not checked: run the module in
full after editing its tests (named runs are for survivors with the tests unchanged).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import time
import tomllib
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
KERNELS = "kernels"


def group_config(module: str) -> tuple[str, dict[str, Any]]:
    """The group of ``module`` and its mutmut settings (``[tool.mutmut]`` plus the group's)."""
    tool = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"]
    settings = dict(tool["mutmut"])
    groups = tool.get("tdesign", {}).get("mutation", {})
    group = "core"
    if (module == KERNELS or module.startswith(KERNELS + ".")) and KERNELS in groups:
        group = KERNELS
        settings.update(groups[KERNELS])
    if module in groups:  # a module's own table, on top of its group's
        group = module
        settings.update(groups[module])
    settings.setdefault("mutants_dir", "mutants")
    settings.setdefault("env", {})
    return group, settings


def module_path(module: str) -> Path:
    """Source file of a ``tdesign`` module, relative to the repository."""
    parts = module.split(".")
    package = ROOT / "tdesign" / Path(*parts)
    if package.is_dir():
        return (package / "__init__.py").relative_to(ROOT)
    return Path("tdesign", *parts[:-1], parts[-1] + ".py")


def mutant_prefix(module: str) -> str:
    """mutmut's name prefix of the mutants of ``module`` (``__init__`` is left out).

    A package's own mutants only (``tdesign.kernels.x_...``), not those of its submodules
    (``tdesign.kernels.grid.x_...``) that its group mutates too.
    """
    if module_path(module).name == "__init__.py":
        return f"tdesign.{module}.x"
    return f"tdesign.{module}."


def sha256_file(path: Path) -> str:
    """Hex sha256 of a file's bytes."""
    return hashlib.sha256(path.read_bytes()).hexdigest()


def git(*args: str) -> str:
    """Output of a git command in the repository, stripped ('' when git fails)."""
    try:
        return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True,
                              check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return ""


def test_files(selection: list[str]) -> list[Path]:
    """The test files a pytest selection names (node ids cut to their file)."""
    files = {Path(item.split("::")[0]) for item in selection if not item.startswith("-")}
    return sorted(f for f in files if (ROOT / f).is_file())


def _allow_kernel_decorators() -> None:
    """Let mutmut mutate functions whose only decorators are ``@kernel(...)`` (see the module doc)."""
    import libcst as cst
    from mutmut.mutation import file_mutation

    visitor = file_mutation.MutationVisitor
    skip = visitor._skip_node_and_children

    def is_kernel(decorator: cst.Decorator) -> bool:
        call = decorator.decorator
        return isinstance(call, cst.Call) and isinstance(call.func, cst.Name) and call.func.value == "kernel"

    def patched(self: Any, node: cst.CSTNode) -> bool:
        if isinstance(node, cst.FunctionDef) and node.decorators and all(map(is_kernel, node.decorators)):
            position = self.get_metadata(file_mutation.PositionProvider, node, None)
            if position and position.start.line in self._ignored_node_lines:  # pragma: no mutate
                return bool(skip(self, node))
            return bool(skip(self, node.with_changes(decorators=[])))
        return bool(skip(self, node))

    visitor._skip_node_and_children = patched  # type: ignore[method-assign]


def _use_settings(settings: dict[str, Any]) -> None:
    """Make mutmut read ``settings`` instead of ``[tool.mutmut]`` alone."""
    from mutmut import configuration

    configuration._config_reader = lambda: (lambda key, default: settings.get(key, default))
    configuration.reset_config()


def _save(runs_path: Path, record: dict[str, Any], partial: bool) -> None:
    """Store a module's run record; a partial run (named mutants) goes beside its full run's."""
    runs = json.loads(runs_path.read_text(encoding="utf-8")) if runs_path.exists() else {}
    if partial:
        runs.setdefault("partial", {})[record["module"]] = record
    else:  # a full run re-runs every mutant: an earlier partial run no longer applies
        runs[record["module"]] = record
        runs.get("partial", {}).pop(record["module"], None)
    runs_path.parent.mkdir(parents=True, exist_ok=True)
    runs_path.write_text(json.dumps(runs, indent=1, sort_keys=True) + "\n", encoding="utf-8")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("module")
    parser.add_argument("mutants", nargs="*")
    parser.add_argument("--max-children", type=int, default=1)
    args = parser.parse_args()
    source = module_path(args.module)
    if not (ROOT / source).is_file():
        parser.error(f"no module tdesign.{args.module} ({source})")
    group, settings = group_config(args.module)
    os.chdir(ROOT)
    os.environ.update({str(k): str(v) for k, v in settings["env"].items()})  # before numba loads
    os.environ.setdefault("NUMBA_THREADING_LAYER", "workqueue")  # OpenMP aborts in forked workers
    if settings["env"].get("NUMBA_DISABLE_JIT") == "1":
        _allow_kernel_decorators()
    _use_settings(settings)
    selection = list(settings.get("pytest_add_cli_args_test_selection", []))
    mutants_dir = ROOT / settings["mutants_dir"]
    commit = git("rev-parse", "HEAD")
    record = {
        "module": args.module,
        "group": group,
        "source": source.as_posix(),
        "source_sha256": sha256_file(ROOT / source),
        "commit": commit,
        "tree_differs": bool(git("status", "--porcelain", "--", "tdesign", "tests", "pyproject.toml")),
        "tests": selection,
        "tests_sha256": hashlib.sha256(b"".join(sha256_file(ROOT / f).encode() for f in test_files(selection))
                                       ).hexdigest(),
        "pytest_args": list(settings.get("pytest_add_cli_args", [])),
        "env": {str(k): str(v) for k, v in settings["env"].items()},
        "mutants_asked": args.mutants or [mutant_prefix(args.module) + "*"],
        "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    runs_path = mutants_dir / "runs.json"
    _save(runs_path, record, partial=bool(args.mutants))  # a run stopped half-way is still scored
    start = time.monotonic()
    from mutmut.__main__ import cli

    try:
        cli.main(["run", "--max-children", str(args.max_children), *record["mutants_asked"]],
                 prog_name="mutmut", standalone_mode=False)
    except SystemExit as stop:
        if stop.code not in (0, None):
            raise
    record["wall_s"] = round(time.monotonic() - start, 1)
    _save(runs_path, record, partial=bool(args.mutants))
    print(f"tdesign.{args.module}: {record['wall_s']:.0f} s", file=sys.stderr)


if __name__ == "__main__":
    main()
