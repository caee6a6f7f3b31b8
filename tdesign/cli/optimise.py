"""``tdesign optimise``: geometry that maximises the stiffness modulation range."""

from __future__ import annotations

import typer

__all__ = ["register"]


def register(app: typer.Typer) -> None:
    """Add ``optimise`` to ``app`` (the command follows)."""
