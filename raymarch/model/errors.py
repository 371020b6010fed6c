"""The errors bad input raises: each becomes one line and exit status 2 on the command line."""

from __future__ import annotations


def install_hint(extra: str, packages: str) -> str:
    """How to add an optional extra: raymarch is installed from a clone, not from a registry."""
    return f"install {packages} (from a clone of raymarch: .venv/bin/pip install -e '.[{extra}]')"


class ParameterError(ValueError):
    """A scene or camera value outside what it may be; ``option`` names it for the CLI."""

    def __init__(self, option: str, message: str) -> None:
        super().__init__(f"{option}: {message}")
        self.option = option
        self.detail = message


class UsageError(Exception):
    """Options that do not fit together, or input that cannot be used: one line, exit status 2."""
