"""Where a command starts: the ``raymarch`` parser, its subcommands, and one-line errors."""

from __future__ import annotations

import argparse
import errno
import io
import os
import sys
from typing import Any, Sequence

from ..gl.context import ContextError
from ..io.files import OutputError
from ..io.interrupts import exit_status, signals_interrupt
from ..model.errors import ParameterError, UsageError
from ..version import __version__
from . import animate, bench, export_html, export_mesh, figure, formula, info, render, sham, view
from .options import EXIT_ENVIRONMENT, EXIT_USAGE, Parser, join_negative_vectors

#: The subcommand modules, in the order ``--help`` lists them; each has ``register_command``.
COMMANDS = (render, info, view, animate, bench, figure, formula, sham, export_html, export_mesh)

#: The subcommands whose standard output is what they make (a table, a report on the machine):
#: for them a standard output that cannot be written is a failure, exit status 1. Every other
#: command makes files and only says so on standard output: a closed or full one loses those
#: lines, never the work or its exit status.
PRINTING = frozenset({"info", "formula", "sham", "bench"})


def build_parser() -> argparse.ArgumentParser:
    """The ``raymarch`` parser with every subcommand registered."""
    parser = Parser(prog="raymarch", description="Sphere-traced pictures of the sham Schwarz surface and its relatives.")
    parser.add_argument("--version", action="version", version=f"raymarch {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    for module in COMMANDS:
        module.register_command(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``raymarch ARGV``; bad input is one line on stderr and exit status 2.

    Standard streams that are closed (``>&-``, ``2>&-``) or cannot be written (a closed pipe,
    ``> /dev/full``) never give a traceback nor change what the command does. A command that
    writes files (:data:`PRINTING` lists the others) keeps its exit status, saying in one line on
    stderr (if it can) that its report was lost, except to a closed pipe; one whose output is
    standard output ends quietly there, one line for anything but a closed pipe, exit status 1."""
    _open_closed_descriptors()
    words = list(sys.argv[1:] if argv is None else argv)
    command = next((a for a in words if not a.startswith("-")), "")
    lenient = bool(command) and command not in PRINTING and not {"-h", "--help"} & set(words)
    stream = sys.stdout
    watched = _WatchedStream(_ClosedStream() if stream is None else stream, lenient)
    sys.stdout = watched  # type: ignore[assignment]
    try:
        try:
            status = _main(argv)
        finally:
            sys.stdout.flush()  # here, where a failure can be caught, not at interpreter exit
    except OSError as error:
        if watched.failed is None:
            raise
        _silence_stdout(stream)
        if error.errno != errno.EPIPE:
            _say(f"raymarch: error: cannot write to standard output ({error.strerror or error})")
        return EXIT_ENVIRONMENT
    finally:
        if sys.stdout is watched:
            sys.stdout = stream
    if watched.failed is not None:
        _silence_stdout(stream)
        if watched.failed.errno not in (errno.EPIPE, errno.EBADF):
            _say(f"raymarch {command}: warning: cannot write to standard output "
                 f"({watched.failed.strerror or watched.failed}); its report is lost")
    return status


def _open_closed_descriptors() -> None:
    """Open /dev/null on each of descriptors 0, 1 and 2 that is closed, so that no file raymarch
    opens takes its number: what a library writes to a closed stderr must not land in an output."""
    for descriptor in (0, 1, 2):
        try:
            os.fstat(descriptor)
        except OSError:
            try:
                null = os.open(os.devnull, os.O_RDWR)
                if null != descriptor:
                    os.dup2(null, descriptor)
                    os.close(null)
            except OSError:
                pass


class _ClosedStream(io.TextIOBase):
    """What standard output is when the process started with it closed: every write fails."""

    def write(self, text: str) -> int:
        """Fail, as a write to a closed descriptor does."""
        raise OSError(errno.EBADF, "standard output is closed")

    def flush(self) -> None:
        """Nothing to flush."""


class _WatchedStream:
    """Standard output as the command writes it, remembering whether a write or flush failed;
    ``lenient``, a failure is not raised, and nothing more is written once one happened."""

    def __init__(self, stream: Any, lenient: bool = False) -> None:
        self._stream = stream
        self.lenient = lenient
        self.failed: OSError | None = None

    def write(self, text: str) -> int:
        """Write through, noting a failure."""
        if self.failed is not None and self.lenient:
            return len(text)
        try:
            return int(self._stream.write(text))
        except OSError as error:
            self.failed = error
            if self.lenient:
                return len(text)
            raise

    def flush(self) -> None:
        """Flush through, noting a failure."""
        if self.failed is not None and self.lenient:
            return
        try:
            self._stream.flush()
        except OSError as error:
            self.failed = error
            if not self.lenient:
                raise

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


def _main(argv: Sequence[str] | None) -> int:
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
        with signals_interrupt():  # SIGINT, SIGTERM and SIGHUP alike: clean up, exit 128 + signal
            return int(args.run(args))
    except ParameterError as error:
        _say(f"{prefix}: error: --{error.option}: {error.detail}")
        return EXIT_USAGE
    except (UsageError, OutputError) as error:
        _say(f"{prefix}: error: {error}")
        return EXIT_USAGE
    except ContextError as error:
        _say(f"{prefix}: error: {error}")
        return EXIT_ENVIRONMENT
    except MemoryError:
        _say(f"{prefix}: error: out of memory; lower --size or --ssaa")
        return EXIT_ENVIRONMENT
    except KeyboardInterrupt as error:
        name = getattr(error, "name", "SIGINT")
        _say(f"{prefix}: interrupted" + ("" if name == "SIGINT" else f" ({name})"))
        return exit_status(error)


def _say(line: str) -> None:
    """One line on stderr, flattened; a stderr that is closed or cannot be written is not an error more."""
    if sys.stderr is None:  # print(file=None) would write to standard output
        return
    try:
        print(" ".join(line.split()), file=sys.stderr)
    except (OSError, ValueError):
        pass


def _silence_stdout(stream: Any) -> None:
    """Point standard output at /dev/null, so that the interpreter's last flush does not fail."""
    try:
        descriptor = stream.fileno()
    except (OSError, ValueError, AttributeError, io.UnsupportedOperation):
        return
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, descriptor)
        os.close(null)
    except OSError:
        pass
