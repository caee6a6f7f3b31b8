"""Progress of long CLI runs (rich), on stderr, only when stderr is a terminal.

The library never prints: it calls back (``progress(done, total)``, an optimiser
event, ...) and the CLI draws. A :class:`Reporter` is silent with ``--quiet`` or when
stderr is not a terminal (a pipe, a file, a test runner), so logs and captured output
stay clean. Work without a callback (one workspace classification, one LP batch, a
symbolic elimination) gets a spinner with the elapsed time.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from types import TracebackType
from typing import TYPE_CHECKING, Annotated

import typer

if TYPE_CHECKING:
    from rich.console import Console
    from rich.progress import Progress, TaskID

__all__ = ["QuietOpt", "Reporter", "enabled", "spinner"]

QuietOpt = Annotated[
    bool, typer.Option("--quiet", "-q", help="No progress display on stderr.")
]


def enabled(quiet: bool, console: Console | None = None) -> bool:
    """True when progress should be drawn: not ``quiet`` and stderr (or ``console``) a terminal."""
    if quiet:
        return False
    if console is not None:
        return bool(console.is_terminal)
    return bool(getattr(sys.stderr, "isatty", lambda: False)())


def _console(console: Console | None) -> Console:
    from rich.console import Console

    return console if console is not None else Console(stderr=True)


class Reporter:
    """A rich progress bar with count, rate, elapsed time and ETA (a no-op when disabled).

    Use as a context manager; call :meth:`update` with ``(done, total)``. ``unit`` names
    what is counted (``designs``, ``generations``).
    """

    def __init__(
        self, description: str, unit: str = "", quiet: bool = False, console: Console | None = None
    ) -> None:
        self.description = description
        self.unit = unit
        self.active = enabled(quiet, console)
        self._console = console
        self._progress: Progress | None = None
        self._task: TaskID | None = None

    def __enter__(self) -> Reporter:
        if self.active:
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TaskProgressColumn,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )

            columns = [
                TextColumn("[progress.description]{task.description}"),
                BarColumn(),
                MofNCompleteColumn(),
                TaskProgressColumn(),
                TextColumn(self.unit),
                TimeElapsedColumn(),
                TextColumn("ETA"),
                TimeRemainingColumn(),
            ]
            self._progress = Progress(*columns, console=_console(self._console))
            self._progress.start()
            self._task = self._progress.add_task(self.description, total=None)
        return self

    def update(self, done: int, total: int | None, note: str | None = None) -> None:
        """Show ``done`` of ``total`` (``None``: unknown total); ``note`` replaces the description."""
        if self._progress is None or self._task is None:
            return
        description = self.description if note is None else f"{self.description} {note}"
        self._progress.update(self._task, completed=done, total=total, description=description)

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self._progress is not None:
            self._progress.stop()
            self._progress = None


_told_compiling = False


def _compiling_note() -> str:
    """``"first run: compiling ..."`` once a process when the kernels are not cached on disk yet, else ``""``."""
    global _told_compiling
    if _told_compiling:
        return ""
    _told_compiling = True
    from tdesign.kernels import kernels_cached

    if kernels_cached():
        return ""
    return "first run: compiling the numba kernels (about a minute, once; later runs load them from disk)"


@contextmanager
def spinner(description: str, quiet: bool = False, console: Console | None = None) -> Iterator[None]:
    """A spinner with the elapsed time while a step without progress callback runs.

    The first spinner of a process says so when the compiled kernels are not cached on
    disk yet (a fresh install: that step compiles them first).
    """
    if not enabled(quiet, console):
        yield
        return
    from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    note = _compiling_note()
    if note:  # a line of its own, before the spinner: a long description would be cut
        _console(console).print(note, highlight=False)

    with Progress(
        SpinnerColumn(), TextColumn("{task.description}"), TimeElapsedColumn(),
        console=_console(console), transient=True,
    ) as bar:
        bar.add_task(description, total=None)
        yield
