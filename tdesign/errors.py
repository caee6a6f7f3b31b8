"""Exceptions for bad input and for runs that stop; each names the field, key or file at fault."""

from __future__ import annotations

__all__ = ["InputError", "RunAborted", "Terminated"]


class InputError(ValueError):
    """Invalid user input (design, spec, option); ``field`` names the culprit.

    The CLI turns it into a one-line message and exit code 2.
    """

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}")
        self.field = field


class RunAborted(RuntimeError):
    """A long run stopped for a cause outside the input (a lost worker or scheduler).

    What it finished is kept (the sweep journal); the CLI prints the one-line message
    and exits with 1.
    """


class Terminated(KeyboardInterrupt):
    """SIGTERM (``timeout``, Slurm, ``docker stop``): handled like Ctrl-C, exit code 143."""
