"""``tdesign sweep`` and ``tdesign evaluate``."""

from __future__ import annotations

import typer

__all__ = ["register"]


def register(app: typer.Typer) -> None:
    """Add ``sweep`` and ``evaluate`` to ``app`` (commands follow)."""
