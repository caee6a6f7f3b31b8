"""The ``tdesign`` command line: a thin layer over the library.

Each command lives in its own module with a ``register(app)`` function; heavy
imports (scipy, matplotlib, sympy, cvxpy) happen inside the commands so that
``tdesign --help`` and quick commands start fast.
"""

from __future__ import annotations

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


def main() -> None:
    """Entry point of the ``tdesign`` script."""
    app()
