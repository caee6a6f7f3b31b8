"""The ``tdesign`` command line: a thin layer over the library.

Each command lives in its own module with a ``register(app)`` function; heavy
imports (scipy, matplotlib, sympy, cvxpy) happen inside the commands so that
``tdesign --help`` and quick commands start fast. Help is plain text
(``rich_markup_mode=None``) so that units in brackets, ``[rad]`` or ``[m]``, stay
visible.
"""

from __future__ import annotations

import signal
import sys
import warnings
from types import FrameType
from typing import Annotated

import typer

from tdesign.cli import basic, capacity, curves, optimise, robustness, stiffness, sweep, workspace
from tdesign.cli._common import OneLineErrors

__all__ = ["app", "main"]

app = typer.Typer(
    name="tdesign",
    help=(
        "Kinetostatic design of planar 2-DOF tensegrity manipulators: singularities, static "
        "workspace, stiffness, sweeps and optimisation. Lengths in m, angles in rad, forces in N, "
        "stiffness in N/m. DESIGN is a built-in name (tdesign designs) or a TOML design file."
    ),
    cls=OneLineErrors,
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)


def _version(value: bool) -> None:
    if value:
        from tdesign import __version__

        typer.echo(f"tdesign {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_version, is_eager=True, help="Print the version and exit."
        ),
    ] = False,
) -> None:
    """Kinetostatic design of planar 2-DOF tensegrity manipulators."""


for _module in (basic, workspace, capacity, stiffness, curves, sweep, robustness, optimise):
    _module.register(app)


def _terminate(signum: int, frame: FrameType | None) -> None:
    from tdesign.errors import Terminated

    raise Terminated


def main() -> None:
    """Entry point of the ``tdesign`` script and of ``python -m tdesign``.

    SIGTERM is raised as :class:`~tdesign.errors.Terminated` (handled like Ctrl-C, exit
    143); no Python warning reaches the terminal (the checks that matter are errors);
    a closed standard output ends quietly.
    """
    signal.signal(signal.SIGTERM, _terminate)
    warnings.simplefilter("ignore")
    try:
        app(prog_name="tdesign")
    except BrokenPipeError:  # pragma: no cover - printed outside a command's error handler
        from tdesign.cli._common import _quiet_stdout

        _quiet_stdout()
        sys.exit(0)
