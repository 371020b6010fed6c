"""The ``raymarch`` command line: one module per subcommand and the shared option parsing.

:func:`main` is where every command starts (see :mod:`raymarch.cli.main`).
"""

from .main import build_parser, main
from .options import UsageError

__all__ = ["UsageError", "build_parser", "main"]
