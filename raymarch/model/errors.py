"""The errors bad input raises: each becomes one line and exit status 2 on the command line."""

from __future__ import annotations


class ParameterError(ValueError):
    """A scene or camera value outside what it may be; ``option`` names it for the CLI."""

    def __init__(self, option: str, message: str) -> None:
        super().__init__(f"{option}: {message}")
        self.option = option
        self.detail = message


class UsageError(Exception):
    """Options that do not fit together, or input that cannot be used: one line, exit status 2."""
