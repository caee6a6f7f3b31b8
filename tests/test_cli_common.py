"""The files of every command: no output, and no sidecar, journal or lock of an output, may
be an input (a design, stack or spec file, or a design file one of them names), through
symbolic links too; two outputs may not collide; typer's own checks are one line.

The walk is over the commands of the typer app itself, so a command added later without a
declaration of its files, or without a way to call it here, fails the first test.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import pytest
import tomli_w
from typer.main import get_command
from typer.testing import CliRunner

from tdesign.cli import app
from tdesign.cli._common import COMMAND_FILES
from tdesign.design import BUILTIN_DESIGNS
from tdesign.io import Kind, companions, input_files

runner = CliRunner()

DESIGN_TOML = tomli_w.dumps({**BUILTIN_DESIGNS["fig5"].to_dict(), "name": "mine"})
SWEEP_SPEC = 'base = "{base}"\ngrid = 20\nmetrics = ["workspace"]\n[params]\nl0 = [0.01, 0.011]\n'
ROBUSTNESS_SPEC = 'samples = 2\ngrid = 20\nmetrics = ["workspace"]\n[tolerance]\nl0 = 1e-4\n'
OPTIMISE_SPEC = """base = "{base}"
grid = 600
objective = "modulation_range"
[params]
l0 = {{ min = 0.009, max = 0.011 }}
[search]
popsize = 2
maxiter = 1
polish = false
"""

# How to call each command quickly: the arguments besides its files, and what each input
# parameter holds (a design file, or a spec that names a base design file).
CALLS: dict[str, list[str]] = {
    "designs": [],
    "pose": ["--theta", "0", "--phi", "-pi/2"],
    "workspace": ["--grid", "20"],
    "capacity": ["--grid", "20"],
    "stiffness": ["--forces", "20,10"],
    "modulation": [],
    "curves": ["--resolution", "16"],
    "polynomial": [],
    "evaluate": ["--grid", "20", "--metrics", "workspace"],
    "sweep": ["--workers", "1", "--quiet"],
    "robustness": ["--tol", "l0=1e-4", "--samples", "2", "--grid", "20", "--metrics", "workspace",
                   "--workers", "1"],
    "optimise": ["--workers", "1", "--quiet"],
}
SPECS = {"sweep": SWEEP_SPEC, "robustness": ROBUSTNESS_SPEC, "optimise": OPTIMISE_SPEC}
SUFFIX = {"sidecar": ".meta.json", "journal": ".journal", "lock": ".lock"}


def _commands() -> dict[str, object]:
    group = get_command(app)
    return dict(group.commands)  # type: ignore[attr-defined]


def _options(name: str) -> dict[str, str]:
    """Parameter name -> its option (``csv_path`` -> ``--csv``), or ``""`` for an argument."""
    cmd = _commands()[name]
    out = {}
    for p in cmd.params:  # type: ignore[attr-defined]
        out[p.name] = p.opts[0] if p.opts[0].startswith("-") else ""
    return out


def test_every_command_declares_its_files_and_is_walked_here() -> None:
    names = set(_commands())
    assert names == set(COMMAND_FILES), "a command registered without tdesign.cli._common.command"
    assert names == set(CALLS), "add the new command to CALLS"
    for name, files in COMMAND_FILES.items():
        options = _options(name)
        for param in (*files.inputs, *files.outputs):
            assert param in options, (name, param)
        for param in files.outputs:
            assert options[param], f"{name}: output {param} should be an option"


class Case:
    """One call of a command: its arguments and the input files it must leave alone."""

    def __init__(self, folder: Path, name: str) -> None:
        self.folder, self.name = folder, name
        self.args: dict[str, str] = {}
        self.inputs: list[Path] = []

    def input(self, param: str, filename: str, base_name: str = "base.toml") -> Path:
        path = self.folder / filename
        if param == "spec_file":
            base = self.folder / base_name
            if not base.exists():
                base.write_text(DESIGN_TOML, encoding="utf-8")
            path.write_text(SPECS[self.name].format(base=base_name), encoding="utf-8")
            self.inputs += [path, base] if "base" in SPECS[self.name] else [path]
        else:
            path.write_text(DESIGN_TOML, encoding="utf-8")
            self.inputs.append(path)
        self.args[param] = str(path)
        return path

    def argv(self, outputs: dict[str, str]) -> list[str]:
        """The command line: its inputs (a built-in design or a spec where none is given),
        the outputs and the quick options of :data:`CALLS`."""
        files, options = COMMAND_FILES[self.name], _options(self.name)
        if "spec_file" in files.inputs and self.name != "robustness" and "spec_file" not in self.args:
            self.input("spec_file", "spec-default.toml")
        if "design" in files.inputs and "design" not in self.args:
            self.args["design"] = "fig5"
        positional = [v for p, v in self.args.items() if not options[p]]
        named = [x for p, v in self.args.items() if options[p] for x in (options[p], v)]
        outs = [x for p, v in outputs.items() for x in (options[p], v)]
        return [self.name, *positional, *named, *outs, *CALLS[self.name]]


def _assert_refused(case: Case, argv: list[str], word: str) -> None:
    before = {p: p.read_bytes() for p in case.inputs}
    listing = {p.name for p in case.folder.iterdir()}
    res = runner.invoke(app, argv)
    assert res.exit_code == 2, (argv, res.output)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, (argv, res.stderr)
    assert lines[0].startswith("error: "), (argv, res.stderr)
    assert word in lines[0], (argv, lines[0])
    for path, data in before.items():
        assert path.read_bytes() == data, f"{path} changed: {argv}"
    left = {p.name for p in case.folder.iterdir()} - listing
    assert not left, f"{argv} left {left}"


def _walk_inputs() -> list[tuple[str, str, str, str, bool]]:
    cases = []
    for name, files in COMMAND_FILES.items():
        for param in files.inputs:
            for out_param, kind in files.outputs.items():
                for role, _ in companions("x.csv", kind):
                    for link in (False, True):
                        cases.append((name, param, out_param, role, link))
    return cases


@pytest.mark.parametrize(("name", "param", "out_param", "role", "link"), _walk_inputs(),
                         ids=lambda v: str(v))
def test_no_output_nor_its_sidecar_journal_or_lock_may_be_an_input(
    tmp_path: Path, name: str, param: str, out_param: str, role: str, link: bool
) -> None:
    kind = COMMAND_FILES[name].outputs[out_param]
    out = "o.png" if kind is Kind.FIGURE else "o.csv"
    case = Case(tmp_path, name)
    target = out if role == "file" else out + SUFFIX[role]
    if link:
        real = case.input(param, "real.toml")
        (tmp_path / target).symlink_to(real.name)
        case.inputs.append(tmp_path / target)
        case.args[param] = str(real)
    else:
        case.input(param, target)
    _assert_refused(case, case.argv({out_param: str(tmp_path / out)}), "input")


def _walk_bases() -> list[tuple[str, str, str]]:
    return [(name, "spec_file", o) for name, files in COMMAND_FILES.items()
            if "spec_file" in files.inputs and "base" in SPECS.get(name, "")
            for o, kind in files.outputs.items() if kind is not Kind.FIGURE]


@pytest.mark.parametrize(("name", "param", "out_param"), _walk_bases())
def test_the_base_design_a_spec_names_is_an_input(tmp_path: Path, name: str, param: str, out_param: str) -> None:
    case = Case(tmp_path, name)
    case.input(param, "spec.toml", base_name="g.toml")
    _assert_refused(case, case.argv({out_param: str(tmp_path / "g.toml")}), "input")


def _walk_pairs() -> list[tuple[str, str, str, str]]:
    cases = []
    for name, files in COMMAND_FILES.items():
        for a, b in itertools.permutations(files.outputs, 2):
            for role, _ in companions("x.csv", files.outputs[b]):
                if files.outputs[a] is Kind.FIGURE and role != "file":
                    continue  # a figure cannot be named like a sidecar: refused for its suffix
                cases.append((name, a, b, role))
    return cases


@pytest.mark.parametrize(("name", "a", "b", "role"), _walk_pairs())
def test_two_outputs_may_not_collide(tmp_path: Path, name: str, a: str, b: str, role: str) -> None:
    files = COMMAND_FILES[name]
    figure = Kind.FIGURE in (files.outputs[a], files.outputs[b])
    out_b = str(tmp_path / ("o.png" if figure else "o.csv"))
    out_a = out_b if role == "file" else out_b + SUFFIX[role]
    case = Case(tmp_path, name)
    _assert_refused(case, case.argv({a: out_a, b: out_b}), "also")


def _walk_streams() -> list[tuple[str, str, str]]:
    return [(name, a, b) for name, files in COMMAND_FILES.items() if files.stdout
            for a, b in itertools.combinations(files.outputs, 2)
            if Kind.FIGURE not in (files.outputs[a], files.outputs[b])]


@pytest.mark.parametrize(("name", "a", "b"), _walk_streams())
def test_two_outputs_to_standard_output_are_refused(tmp_path: Path, name: str, a: str, b: str) -> None:
    case = Case(tmp_path, name)
    _assert_refused(case, case.argv({a: "-", b: "-"}), "standard output")


@pytest.mark.parametrize("name", [n for n, f in COMMAND_FILES.items() if f.outputs])
def test_an_output_that_is_a_folder_or_names_one_is_refused_and_leaves_nothing(
    tmp_path: Path, name: str
) -> None:
    files = COMMAND_FILES[name]
    param, kind = next(iter(files.outputs.items()))
    (tmp_path / "adir").mkdir()
    case = Case(tmp_path, name)
    _assert_refused(case, case.argv({param: str(tmp_path / "adir")}), "directory")
    name_ = "trail.png" if kind is Kind.FIGURE else "trail.json"
    _assert_refused(case, case.argv({param: str(tmp_path / name_) + "/"}), "folder")
    _assert_refused(case, case.argv({param: str(tmp_path / "nodir" / "sub" / name_)}), "no such folder")


def test_input_files_follow_spec_bases_and_stack_modules(tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "m.toml").write_text(DESIGN_TOML, encoding="utf-8")
    (tmp_path / "g.toml").write_text(DESIGN_TOML, encoding="utf-8")
    stack = tmp_path / "sub" / "stack.toml"
    stack.write_text('[[module]]\nbase = "m.toml"\n[[module]]\nbase = "fig5"\n[[module]]\nbase = "stack.toml"\n',
                     encoding="utf-8")
    spec = tmp_path / "sub" / "spec.toml"
    spec.write_text('base = "stack.toml"\n', encoding="utf-8")
    found = {p.resolve() for p in input_files([spec, "fig5", None, tmp_path / "g.toml"])}
    assert found == {spec.resolve(), stack.resolve(), (tmp_path / "sub" / "m.toml").resolve(),
                     (tmp_path / "g.toml").resolve()}
    deep = tmp_path / "deep.toml"
    deep.write_text("x = " + "[" * 5000 + "]" * 5000 + "\n", encoding="utf-8")
    assert input_files([deep]) == [deep]  # unreadable TOML: the command itself says so


def test_a_stack_files_module_base_is_an_input(tmp_path: Path) -> None:
    (tmp_path / "m.toml").write_text(DESIGN_TOML, encoding="utf-8")
    stack = tmp_path / "stack.toml"
    stack.write_text('[[module]]\nbase = "m.toml"\n', encoding="utf-8")
    before = (tmp_path / "m.toml").read_bytes()
    res = runner.invoke(app, ["workspace", str(stack), "--grid", "20", "--json", str(tmp_path / "m.toml")])
    assert res.exit_code == 2
    assert "is an input of this command" in res.stderr
    assert (tmp_path / "m.toml").read_bytes() == before


@pytest.mark.parametrize(
    "argv",
    [
        ["workspace", "fig5", "--grid", "0"],
        ["workspace", "fig5", "--grid", "2.5"],
        ["curves", "fig5", "--resolution", "15"],
        ["evaluate", "fig5", "--ratio", "two"],
        ["modulation", "fig5", "--delta", "x"],
        ["capacity", "fig5", "--grid"],
        ["workspace", "fig5", "--no-such-option"],
        ["workspace"],
        ["pose", "fig5", "--theta", "0"],
        ["no-such-command"],
        ["sweep", "--samples", "many"],
    ],
)
def test_typers_own_checks_are_one_line_and_exit_2(argv: list[str]) -> None:
    res = runner.invoke(app, argv)
    assert res.exit_code == 2, res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert lines[0].startswith("error: "), res.stderr
    assert "Usage:" not in res.output
    assert "Traceback" not in res.output


def test_help_still_shows_the_usage() -> None:
    res = runner.invoke(app, ["workspace", "--help"])
    assert res.exit_code == 0
    assert "Usage:" in res.output


def test_the_walks_specs_are_valid_so_each_refusal_is_the_output_check() -> None:
    from tdesign.optimise import parse_spec as optimise_spec
    from tdesign.robustness import parse_spec as robustness_spec
    from tdesign.sweep import parse_spec as sweep_spec

    assert sweep_spec(SWEEP_SPEC.format(base="fig5")).grid == 20
    assert robustness_spec(ROBUSTNESS_SPEC).samples == 2
    assert optimise_spec(OPTIMISE_SPEC.format(base="fig5")).search.popsize == 2


DEEP = "x = " + "[" * 5000 + "]" * 5000 + "\n"


@pytest.mark.parametrize(
    "argv",
    [
        ["workspace", "{deep}", "--grid", "20"],
        ["sweep", "{deep}", "--out", "{tmp}/s.csv"],
        ["robustness", "fig5", "--spec", "{deep}", "--out", "{tmp}/r.csv"],
        ["optimise", "{deep}", "--out", "{tmp}/b.toml"],
    ],
)
def test_a_toml_nested_5000_deep_is_one_line_and_exit_2(tmp_path: Path, argv: list[str]) -> None:
    deep = tmp_path / "deep.toml"
    deep.write_text(DEEP, encoding="utf-8")
    res = runner.invoke(app, [a.format(deep=deep, tmp=tmp_path) for a in argv])
    assert res.exit_code == 2, res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert lines[0] == f"error: {deep}: bad TOML: nested too deeply"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["deep.toml"]


def test_control_characters_of_a_name_reach_neither_the_terminal_nor_a_file(tmp_path: Path) -> None:
    import json

    name = "red\x1b[31m\x07bell\x00"
    design = tmp_path / "d.toml"
    design.write_text(tomli_w.dumps({**BUILTIN_DESIGNS["fig5"].to_dict(), "name": name}), encoding="utf-8")
    js = tmp_path / "w.json"
    res = runner.invoke(app, ["workspace", str(design), "--grid", "20", "--json", str(js)])
    assert res.exit_code == 0, res.output
    assert "\x1b" not in res.output
    assert "\x07" not in res.output
    assert res.stdout.startswith("red\\x1b[31m\\x07bell\\x00: grid 20x20")
    assert json.loads(js.read_text(encoding="utf-8"))["design"]["name"] == "red\\x1b[31m\\x07bell\\x00"
    res = runner.invoke(app, ["pose", str(design), "--theta", "0", "--phi", "-pi/2", "--set", "name=a\x1bb"])
    assert res.exit_code == 0, res.output
    assert "design a\\x1bb " in res.stdout


def test_a_toml_comment_never_holds_a_control_character() -> None:
    import tomllib

    from tdesign.optimise import design_toml

    d = BUILTIN_DESIGNS["fig5"].replace(name="x\x1b\x00y\u2028z")
    text = design_toml(d, [f"base {d.name}: value 1", "second\x0bline"])
    assert tomllib.loads(text)["name"] == "x\x1b\x00y\u2028z"  # the value itself is escaped by tomli_w
    head = [line for line in text.split("\n") if line.startswith("#")]  # line breaks start new comments
    assert head == ["# base x\\x1b\\x00y", "# z: value 1", "# second", "# line"]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["sweep", "/dev/zero", "--out", "{tmp}/s.csv"],
         "error: /dev/zero: larger than 1 MB: not a specification file"),
        (["robustness", "fig5", "--spec", "{tmp}", "--tol", "l0=1e-4", "--out", "{tmp}/r.csv"],
         "error: {tmp}: is a directory, not a specification file"),
        (["robustness", "fig5", "--tol", "l0=1e-4", "--samples", "2", "--grid", "20", "--out", "/dev/null"],
         "error: --out /dev/null: must be a regular file: a lock (and a journal) is kept beside it"),
    ],
)
def test_specs_that_never_end_and_journals_beside_a_device_are_refused(
    tmp_path: Path, argv: list[str], message: str
) -> None:
    res = runner.invoke(app, [a.format(tmp=tmp_path) for a in argv])
    assert res.exit_code == 2, res.output
    assert res.stderr.strip().splitlines() == [message.format(tmp=tmp_path)]
    assert list(tmp_path.iterdir()) == []
    assert not Path("/dev/null.lock").exists()
