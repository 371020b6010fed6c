"""``raymarch info``: the version and the OpenGL backends that work on this machine."""

from __future__ import annotations

import argparse
from typing import Any

from ..gl.context import ContextError
from ..gl.renderer import Renderer
from ..version import __version__


def run(args: argparse.Namespace) -> int:
    """Print the version and, for each headless backend, its renderer or why it fails."""
    print(f"raymarch {__version__}")
    for backend in ("egl", "osmesa"):
        try:
            with Renderer(backend=backend) as renderer:
                print(f"{backend}: {renderer.renderer_name}, up to {renderer.max_size} px per side")
        except ContextError as error:
            print(f"{backend}: unavailable: {error}")
    return 0


def register_command(commands: Any) -> None:
    """Add ``raymarch info`` to the subcommands."""
    info = commands.add_parser("info", help="show the OpenGL backends that work here")
    info.set_defaults(run=run)
