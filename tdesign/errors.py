"""Exceptions for bad input; each names the field, key or file at fault."""

from __future__ import annotations

__all__ = ["InputError"]


class InputError(ValueError):
    """Invalid user input (design, spec, option); ``field`` names the culprit.

    The CLI turns it into a one-line message and exit code 2.
    """

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}")
        self.field = field
