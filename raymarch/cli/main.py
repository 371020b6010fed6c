"""Where a command starts: the ``raymarch`` parser, its subcommands, and one-line errors."""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

from ..gl.context import ContextError
from ..io.output import OutputError
from ..model.errors import ParameterError, UsageError
from ..version import __version__
from . import animate, bench, figure, info, render, view
from .options import EXIT_ENVIRONMENT, EXIT_USAGE, Parser, join_negative_vectors

#: The subcommand modules, in the order ``--help`` lists them; each has ``register_command``.
COMMANDS = (render, info, view, animate, bench, figure)


def build_parser() -> argparse.ArgumentParser:
    """The ``raymarch`` parser with every subcommand registered."""
    parser = Parser(prog="raymarch", description="Sphere-traced pictures of the sham Schwarz surface and its relatives.")
    parser.add_argument("--version", action="version", version=f"raymarch {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    for module in COMMANDS:
        module.register_command(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``raymarch ARGV``; bad input is one line on stderr and exit status 2."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    command = next((a for a in argv if not a.startswith("-")), "")
    known = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices
    prefix = f"raymarch {command}" if command in known else "raymarch"
    try:
        args = parser.parse_args(join_negative_vectors(argv))
        if not getattr(args, "run", None):
            parser.print_help()
            return EXIT_USAGE
        return int(args.run(args))
    except ParameterError as error:
        print(f"{prefix}: error: --{error.option}: {error.detail}", file=sys.stderr)
        return EXIT_USAGE
    except (UsageError, OutputError) as error:
        print(f"{prefix}: error: {error}", file=sys.stderr)
        return EXIT_USAGE
    except ContextError as error:
        print(f"{prefix}: error: {error}", file=sys.stderr)
        return EXIT_ENVIRONMENT
    except KeyboardInterrupt:
        print(f"{prefix}: interrupted", file=sys.stderr)
        return 130
