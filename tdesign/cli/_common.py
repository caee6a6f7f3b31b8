"""Shared pieces of the CLI: design arguments, error handling, output paths."""

from __future__ import annotations

import ast
import math
import operator
import os
import sys
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated

import typer

from tdesign.design import Design, load_design
from tdesign.errors import InputError, RunAborted, Terminated
from tdesign.spec import read_spec, spec_base

__all__ = [
    "CableMinOpt",
    "CsvOpt",
    "DesignArg",
    "FMinOpt",
    "ForceDiscOpt",
    "JsonOpt",
    "Outputs",
    "PlotOpt",
    "ResumeOpt",
    "SchedulerOpt",
    "SetOpt",
    "WorkersOpt",
    "WrenchOpt",
    "check_modulation_options",
    "cli_errors",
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
FMinOpt = Annotated[
    float,
    typer.Option("--f-min", help="Smallest lateral force F = t_left the actuators control [N]."),
]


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
    """Design from a built-in name or TOML path, with ``--set`` overrides applied."""
    return load_design(design, sets or ())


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
        """Print a line of the summary (on stderr when a file goes to standard output)."""
        typer.echo(text, err=self.to_stdout)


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
    typer.echo(f"error: {message}", err=True)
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
