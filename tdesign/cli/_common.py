"""Shared pieces of the CLI: design arguments, error handling, output paths."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated

import typer

from tdesign.design import Design, load_design
from tdesign.errors import InputError

__all__ = [
    "CableMinOpt",
    "CsvOpt",
    "DesignArg",
    "FMinOpt",
    "ForceDiscOpt",
    "JsonOpt",
    "PlotOpt",
    "SetOpt",
    "WrenchOpt",
    "check_modulation_options",
    "cli_errors",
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
JsonOpt = Annotated[Path | None, typer.Option("--json", help="Write a JSON summary here.")]
CsvOpt = Annotated[Path | None, typer.Option("--csv", help="Write a CSV table here.")]
PlotOpt = Annotated[Path | None, typer.Option("--plot", help="Write a figure here (.png or .pdf).")]
WrenchOpt = Annotated[str | None, typer.Option(
    "--wrench", help="Wrench set at P: the box fx=A:B,fy=C:D[,mz=E:F] [N, N, N m] (left-out components 0).",
    metavar="BOX")]
ForceDiscOpt = Annotated[str | None, typer.Option(
    "--force-disc", help="Wrench set at P: every force up to RHO [N], any direction.", metavar="RHO")]
CableMinOpt = Annotated[
    float,
    typer.Option("--cable-min", help="Shortest lateral cable along the modulation branch (m)."),
]
FMinOpt = Annotated[
    float,
    typer.Option("--f-min", help="Smallest lateral force F = t_left the actuators control (N)."),
]


def check_modulation_options(ratio: float, delta: float, cable_min: float, f_min: float) -> None:
    """:func:`tdesign.modulation.check_options` with the errors naming the CLI flag."""
    from tdesign.modulation import check_options

    try:
        check_options(ratio, delta, cable_min, f_min)
    except InputError as exc:
        message = str(exc).split(": ", 1)[1]
        raise InputError("--" + exc.field.replace("_", "-"), message) from None


def resolve_design(design: str, sets: list[str] | None) -> Design:
    """Design from a built-in name or TOML path, with ``--set`` overrides applied."""
    return load_design(design, sets or ())


def read_spec(path: Path) -> str:
    """Text of a TOML specification file; a missing or binary file is an :class:`InputError`."""
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(str(path), "no such specification file") from None
    except UnicodeDecodeError:
        raise InputError(str(path), "not a text file") from None


def spec_base(base: str, spec_path: Path | None) -> Design:
    """The base design of a specification: a built-in name, or a design file taken relative
    to the specification's folder when it exists there (else as given)."""
    from tdesign.design import BUILTIN_DESIGNS

    if base not in BUILTIN_DESIGNS and spec_path is not None and not Path(base).is_absolute():
        beside = spec_path.parent / base
        if beside.is_file():
            return load_design(beside)
    return load_design(base)


def fail(message: str, code: int = 2) -> typer.Exit:
    """Print ``error: message`` on stderr and return the exit to raise."""
    typer.echo(f"error: {message}", err=True)
    return typer.Exit(code)


@contextmanager
def cli_errors() -> Iterator[None]:
    """Turn expected failures into one line on stderr and a non-zero exit code.

    Bad input (:class:`InputError`) and unwritable files exit with 2, an interrupt
    with 130, anything unexpected with 1; never a traceback.
    """
    try:
        yield
    except typer.Exit:
        raise
    except InputError as exc:
        raise fail(str(exc)) from None
    except OSError as exc:
        raise fail(f"{getattr(exc, 'filename', None) or ''}: {exc.strerror or exc}".lstrip(": ")) from None
    except KeyboardInterrupt:
        typer.echo("interrupted", err=True)
        raise typer.Exit(130) from None
    except Exception as exc:
        if "--traceback" in sys.argv:
            raise
        raise fail(f"internal error: {type(exc).__name__}: {exc}", code=1) from None
