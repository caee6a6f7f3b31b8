"""The ``tdesign`` command line: a thin layer over the library.

Each command lives in its own module with a ``register(app)`` function; heavy
imports (scipy, matplotlib, sympy, cvxpy) happen inside the commands so that
``tdesign --help`` and quick commands start fast.
"""

from __future__ import annotations

import signal
import sys
import warnings
from types import FrameType

import typer

from tdesign.cli import basic, capacity, curves, optimise, stiffness, sweep, workspace

app = typer.Typer(
    name="tdesign",
    help="Kinetostatic design of planar 2-DOF tensegrity manipulators (see MODEL.md).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

for _module in (basic, workspace, capacity, stiffness, curves, sweep, optimise):
    _module.register(app)


def _terminate(signum: int, frame: FrameType | None) -> None:
    from tdesign.errors import Terminated

    raise Terminated


def main() -> None:
    """Entry point of the ``tdesign`` script.

    SIGTERM is raised as :class:`~tdesign.errors.Terminated` (handled like Ctrl-C, exit
    143); no Python warning reaches the terminal (the checks that matter are errors);
    a closed standard output ends quietly.
    """
    signal.signal(signal.SIGTERM, _terminate)
    warnings.simplefilter("ignore")
    try:
        app()
    except BrokenPipeError:  # pragma: no cover - printed outside a command's error handler
        from tdesign.cli._common import _quiet_stdout

        _quiet_stdout()
        sys.exit(0)
