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

__all__ = ["CsvOpt", "DesignArg", "JsonOpt", "PlotOpt", "SetOpt", "cli_errors", "resolve_design"]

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


def resolve_design(design: str, sets: list[str] | None) -> Design:
    """Design from a built-in name or TOML path, with ``--set`` overrides applied."""
    return load_design(design, sets or ())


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
