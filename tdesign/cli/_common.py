"""Shared pieces of the CLI: design arguments, error handling, the files of each command.

Every command is registered with :func:`command`, which declares in one call the
parameters that name files it reads and the ones that name files it writes (with their
:class:`~tdesign.io.Kind`). Before the command's body runs, every output, and every file
an output brings with it (sidecar, journal, lock), is checked against every input and
every design file an input names (:func:`tdesign.io.check_outputs`); the declarations
are kept in :data:`COMMAND_FILES`, where the tests find them.
"""

from __future__ import annotations

import ast
import copy
import functools
import inspect
import math
import operator
import os
import sys
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, TypeVar, get_args, get_origin, get_type_hints

import typer
from typer._click.exceptions import NoArgsIsHelpError, UsageError
from typer.core import TyperGroup
from typer.models import OptionInfo

from tdesign.design import Design, load_design
from tdesign.errors import InputError, RunAborted, Terminated
from tdesign.io import Kind
from tdesign.spec import read_spec, spec_base

__all__ = [
    "COMMAND_FILES",
    "EMPTY_EXIT",
    "AllowEmptyOpt",
    "CableMinOpt",
    "CommandFiles",
    "CsvOpt",
    "DesignArg",
    "FMinOpt",
    "ForceDiscOpt",
    "JsonOpt",
    "Kind",
    "OneLineErrors",
    "Outputs",
    "PlotOpt",
    "ResumeOpt",
    "SchedulerOpt",
    "SetOpt",
    "WorkersOpt",
    "WrenchOpt",
    "check_modulation_options",
    "cli_errors",
    "command",
    "empty_workspace_exit",
    "parse_angle",
    "read_spec",
    "resolve_design",
    "spec_base",
]

DesignArg = Annotated[
    str, typer.Argument(help="A built-in design name (see `tdesign designs`) or a TOML design file.")
]
SetOpt = Annotated[
    list[str] | None,
    typer.Option("--set", help="Override a design field, KEY=VALUE (repeatable).", metavar="KEY=VALUE"),
]
JsonOpt = Annotated[
    Path | None, typer.Option("--json", help="Write a JSON summary here (- for standard output).")
]
CsvOpt = Annotated[
    Path | None, typer.Option("--csv", help="Write a CSV table here (- for standard output).")
]
PlotOpt = Annotated[Path | None, typer.Option("--plot", help="Write a figure here (.png or .pdf).")]
WrenchOpt = Annotated[str | None, typer.Option(
    "--wrench", help="Wrench set at P: the box fx=A:B,fy=C:D[,mz=E:F] [N, N, N m] (left-out components 0).",
    metavar="BOX")]
ForceDiscOpt = Annotated[str | None, typer.Option(
    "--force-disc", help="Wrench set at P: every force up to RHO [N], any direction.", metavar="RHO")]
WorkersOpt = Annotated[
    int | None, typer.Option("--workers", help="Local processes (default all cores; 1 = here).")
]
SchedulerOpt = Annotated[
    str | None,
    typer.Option("--scheduler", help="Run on a Dask distributed scheduler at this address."),
]
ResumeOpt = Annotated[
    bool, typer.Option("--resume", help="Continue the unfinished run kept in OUT.journal.")
]
CableMinOpt = Annotated[
    float,
    typer.Option("--cable-min", help="Shortest lateral cable along the modulation branch [m]."),
]
AllowEmptyOpt = Annotated[bool, typer.Option(
    "--allow-empty", help="Report an empty static workspace with exit code 0 instead of 3.")]
#: Exit code of a command whose design has an empty static workspace (without --allow-empty).
EMPTY_EXIT = 3
FMinOpt = Annotated[
    float,
    typer.Option("--f-min", help="Smallest lateral force F = t_left the actuators control [N]."),
]


def table_cell(value: Any) -> str:
    """A value as a cell of a terminal table: yes/no, floats to 6 significant digits."""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def table_lines(columns: Sequence[str], rows: Iterable[Mapping[Any, Any]]) -> list[str]:
    """A terminal table: a header of ``columns`` and one line per row, right-aligned cells
    (:func:`table_cell`) padded to each column's widest."""
    cells = [[table_cell(row[c]) for c in columns] for row in rows]
    widths = [max([len(c)] + [len(line[j]) for line in cells]) for j, c in enumerate(columns)]
    return ["  ".join(v.rjust(w) for v, w in zip(line, widths, strict=True)) for line in [list(columns), *cells]]


def check_modulation_options(
    ratio: float, delta: float, cable_min: float, f_min: float, k_floor: float = 0.0, load: float = 0.0
) -> None:
    """:func:`tdesign.modulation.check_options` with the errors naming the CLI flag."""
    from tdesign.modulation import check_options

    try:
        check_options(ratio, delta, cable_min, f_min, k_floor, load)
    except InputError as exc:
        message = str(exc).split(": ", 1)[1]
        raise InputError("--" + exc.field.replace("_", "-"), message) from None


_BINARY: dict[type[ast.operator], Callable[[float, float], float]] = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
}


def _angle_value(node: ast.AST) -> float:
    if isinstance(node, ast.Constant) and isinstance(node.value, int | float) and not isinstance(node.value, bool):
        return float(node.value)
    if isinstance(node, ast.Name) and node.id == "pi":
        return math.pi
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.UAdd | ast.USub):
        value = _angle_value(node.operand)
        return -value if isinstance(node.op, ast.USub) else value
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        return _BINARY[type(node.op)](_angle_value(node.left), _angle_value(node.right))
    raise ValueError("unsupported expression")


def parse_angle(text: str, option: str = "angle") -> float:
    """An angle [rad] from a number or a small expression in ``pi``.

    Accepts numbers, ``pi``, parentheses, unary ``+``/``-`` and ``+ - * /``: ``-pi/2``,
    ``3*pi/4``, ``0.5``. Nothing is evaluated as Python: the expression is parsed and
    only those nodes are computed. A bad or non-finite value is an :class:`InputError`.

    >>> parse_angle("-pi/2")
    -1.5707963267948966
    >>> parse_angle("2*(pi - 1)")
    4.283185307179586
    """
    source = text.strip()
    try:
        if not source or len(source) > 100:
            raise ValueError("empty or too long")
        value = _angle_value(ast.parse(source, mode="eval").body)
    except (SyntaxError, ValueError, ZeroDivisionError, OverflowError):
        raise InputError(
            option, f"expected an angle in rad, a number or an expression in pi such as -pi/2, got {text!r}"
        ) from None
    if not (math.isfinite(value) and abs(value) < 1e6):
        raise InputError(option, f"must be a finite angle in rad, got {text!r}")
    return value


def resolve_design(design: str, sets: list[str] | None) -> Design:
    """Design from a built-in name or TOML path, with ``--set`` overrides applied.

    A name holding control characters is kept with them escaped (:func:`tdesign.io.printable`),
    so that neither the terminal nor an output file receives them raw. A size that is
    implausible in SI (:func:`tdesign.units.implausible_sizes`) gets a one-line warning on
    stderr naming the field and the unit it was probably written in.
    """
    from tdesign.io import printable
    from tdesign.units import implausible_sizes

    d = load_design(design, sets or ())
    if not d.name.isprintable():
        d = d.replace(name=printable(d.name))
    for message in implausible_sizes(d.to_dict()):
        typer.echo(f"warning: {message}", err=True)
    return d


def empty_workspace_exit(design: Design, grid: int) -> typer.Exit:
    """The one-line error of an empty static workspace, with its likely cause, and exit code 3."""
    from tdesign.units import implausible_sizes

    sizes = implausible_sizes(design.to_dict())
    if sizes:
        cause = f"the sizes look wrong ({sizes[0]})"
    elif 3.0 * design.t_max < design.weight:
        cause = f"three cables at t_max = {design.t_max:g} N cannot hold the weight m g = {design.weight:g} N"
    else:
        cause = (f"no pose of the {grid} x {grid} grid balances the weight with tensions in "
                 f"[{design.t_min:g}, {design.t_max:g}] N: check the units of the sizes and the "
                 "tension bounds, or try a finer --grid")
    return fail(f"{design.name}: the static workspace is empty: {cause} (--allow-empty to accept it)",
                code=EMPTY_EXIT)


class Outputs:
    """The output files of one command, checked before any work starts.

    Parameters
    ----------
    files : iterable of (option, path)
        Each output option and its path (``None`` when not asked for).
    inputs : iterable of str or path
        What the command reads (specification, design file, built-in name): no output
        may be one of them.
    stdout : bool
        Whether ``-`` (standard output) may be given; the printed summary then goes to
        standard error, so the file stays clean.
    """

    def __init__(
        self,
        files: Iterable[tuple[str, Path | None]],
        inputs: Iterable[str | Path | None] = (),
        stdout: bool = True,
    ) -> None:
        from tdesign.io import STDOUT, check_outputs

        pairs = list(files)
        check_outputs(pairs, inputs, stdout=stdout)
        self.to_stdout = any(p is not None and str(p) == STDOUT for _, p in pairs)

    def echo(self, text: str) -> None:
        """Print a line of the summary (on stderr when a file goes to standard output), escaped
        where it holds control characters."""
        from tdesign.io import printable

        typer.echo(printable(text), err=self.to_stdout)


def _quiet_stdout() -> None:
    """After a closed stdout (``| head``): send what is left to /dev/null, quietly."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):  # no real stdout (a test runner)
        pass


def fail(message: str, code: int = 2) -> typer.Exit:
    """Print ``error: message`` on stderr and return the exit to raise."""
    from tdesign.io import printable

    typer.echo(f"error: {printable(message)}", err=True)
    return typer.Exit(code)


@contextmanager
def cli_errors() -> Iterator[None]:
    """Turn expected failures into one line on stderr and a non-zero exit code.

    Bad input (:class:`InputError`) and unwritable files exit with 2, a run stopped by
    a lost worker or scheduler (:class:`RunAborted`) with 1, Ctrl-C with 130, SIGTERM
    with 143, anything unexpected with 1; never a traceback. A closed standard output
    (``| head -1``) ends the command quietly (the files are written before anything is
    printed).
    """
    try:
        yield
    except typer.Exit:
        raise
    except InputError as exc:
        raise fail(str(exc)) from None
    except BrokenPipeError:
        _quiet_stdout()
        raise typer.Exit(0) from None
    except OSError as exc:
        raise fail(f"{getattr(exc, 'filename', None) or ''}: {exc.strerror or exc}".lstrip(": ")) from None
    except RunAborted as exc:
        raise fail(str(exc), code=1) from None
    except Terminated:
        typer.echo("terminated", err=True)
        raise typer.Exit(143) from None
    except KeyboardInterrupt:
        typer.echo("interrupted", err=True)
        raise typer.Exit(130) from None
    except Exception as exc:
        if "--traceback" in sys.argv:
            raise
        raise fail(f"internal error: {type(exc).__name__}: {exc}", code=1) from None


def _output_path(text: str | Path) -> Path:
    """An output path as typed: a trailing ``/`` (a folder) is refused, since ``Path`` drops it."""
    text = str(text)
    if text.endswith(("/", os.sep)) and text != "/":
        raise ValueError(f"{text!r} names a folder (ends in /): give a file name")
    return Path(text)


@dataclass(frozen=True)
class CommandFiles:
    """The files of one command, by parameter name.

    ``inputs`` name files the command reads (a design or stack file, a specification, a
    base design; a value may be a list); ``outputs`` map each file it writes to its
    :class:`~tdesign.io.Kind`; ``stdout``: whether ``-`` may be given for one output.
    """

    inputs: tuple[str, ...] = ()
    outputs: Mapping[str, Kind] = field(default_factory=dict)
    stdout: bool = True


#: The declared files of every command, by command name.
COMMAND_FILES: dict[str, CommandFiles] = {}

F = TypeVar("F", bound=Callable[..., Any])


def _option_names() -> dict[str, str]:
    """Parameter name -> the option a user typed for it (``csv_path`` -> ``--csv``)."""
    from typer._click.globals import get_current_context

    ctx = get_current_context(silent=True)
    if ctx is None:
        return {}
    return {str(p.name): (p.opts[0] if p.opts else str(p.name)) for p in ctx.command.params}


def _values(value: Any) -> list[Any]:
    if value is None:
        return []
    if isinstance(value, str | Path):
        return [value]
    if isinstance(value, Sequence):
        return list(value)
    return [value]


def check_command_files(files: CommandFiles, arguments: Mapping[str, Any]) -> None:
    """Check the outputs of a call (``arguments`` by parameter name) against its inputs."""
    from tdesign.io import check_outputs

    names = _option_names()
    option = {name: names.get(name, "--" + name.removesuffix("_path").replace("_", "-"))
              for name in files.outputs}
    inputs = [v for name in files.inputs for v in _values(arguments.get(name))]
    outputs = [(option[name], arguments.get(name), kind) for name, kind in files.outputs.items()]
    check_outputs(outputs, inputs, stdout=files.stdout)


def _with_output_parser(annotation: Any) -> Any:
    """``Annotated[T, Option(...)]`` with a copy of the option that parses :func:`_output_path`."""
    if get_origin(annotation) is not Annotated:
        return annotation
    base, *extras = get_args(annotation)
    marked = []
    for meta in extras:
        if isinstance(meta, OptionInfo) and meta.parser is None:
            meta = copy.copy(meta)
            meta.parser = _output_path
        marked.append(meta)
    return Annotated[(base, *marked)]


def command(
    app: typer.Typer,
    func: F,
    inputs: Iterable[str] = (),
    outputs: Mapping[str, Kind] | None = None,
    stdout: bool = True,
) -> F:
    """Add ``func`` to ``app`` as a command whose files are declared and checked before it runs.

    Parameters
    ----------
    app : typer.Typer
    func : callable
        The command (its name is the command's name).
    inputs : iterable of str
        Parameters that name files the command reads.
    outputs : mapping of str to Kind
        Parameters that name files it writes, with what each brings along.
    stdout : bool
        Whether an output may be ``-``.

    An output path typed with a trailing ``/`` is refused as a usage error (exit 2).
    """
    files = CommandFiles(tuple(inputs), dict(outputs or {}), stdout)
    params = inspect.signature(func).parameters
    for name in (*files.inputs, *files.outputs):
        if name not in params:
            raise TypeError(f"{func.__name__}: no parameter {name!r} to declare")
    hints = get_type_hints(func, include_extras=True)

    @functools.wraps(func)
    def checked(**kwargs: Any) -> Any:
        with cli_errors():
            check_command_files(files, kwargs)
        return func(**kwargs)

    checked.__annotations__ = {
        name: _with_output_parser(hint) if name in files.outputs else hint for name, hint in hints.items()
    }

    COMMAND_FILES[func.__name__] = files
    app.command()(checked)
    return func


class _UsageLine(UsageError):
    """A usage error of the command line shown as one line (the usage block is for --help)."""

    def __init__(self, error: UsageError) -> None:
        super().__init__(error.format_message(), ctx=None)
        self.command = error.ctx.command_path if error.ctx is not None else "tdesign"

    def show(self, file: Any = None) -> None:
        from tdesign.io import printable

        text = printable(" ".join(self.message.split()))
        typer.echo(f"error: {text} (see {self.command} --help)", err=True)


class OneLineErrors(TyperGroup):
    """The command group: typer's own checks (a bad number, a value out of range, an
    unknown option) print one line ``error: ...`` and exit 2, like every other error."""

    def make_context(self, *args: Any, **kwargs: Any) -> Any:
        try:
            return super().make_context(*args, **kwargs)
        except NoArgsIsHelpError:
            raise
        except UsageError as exc:
            raise _UsageLine(exc) from None

    def invoke(self, ctx: Any) -> Any:
        try:
            return super().invoke(ctx)
        except NoArgsIsHelpError:
            raise
        except _UsageLine:
            raise
        except UsageError as exc:
            raise _UsageLine(exc) from None
