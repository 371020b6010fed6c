"""The ``raymarch`` command: argument parsing, one-line errors, and the subcommands."""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import math
import re
import sys
import time
from pathlib import Path
from typing import Any, Sequence

from . import __version__
from .camera import Camera
from .context import BACKENDS, ContextError
from .output import OutputError, check_writable, read_png_metadata, write_npy, write_picture
from . import textures
from .renderer import AOVS, MAX_SSAA, Renderer, check_ssaa
from .scene import Scene
from .surfaces import PARAMETERS, SURFACES, ParameterError
from .uniforms import TRACERS, Tracing

EXIT_USAGE = 2
EXIT_ENVIRONMENT = 1
VECTOR_OPTIONS = ("--eye", "--target", "--up")
_VECTOR = re.compile(r"^[-+.\d]")


class UsageError(Exception):
    """Bad input: reported as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, no usage dump
        raise UsageError(message)


# -- value parsers ------------------------------------------------------------------------------
def parse_vector(text: str) -> tuple[float, float, float]:
    parts = text.split(",")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not X,Y,Z") from None
    if len(values) != 3:
        raise argparse.ArgumentTypeError(f"{text!r} must have three components X,Y,Z")
    if not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"{text!r} must be finite numbers")
    return values  # type: ignore[return-value]


def parse_size(text: str) -> tuple[int, int]:
    match = re.fullmatch(r"\s*(\d+)\s*(?:[xX]\s*(\d+))?\s*", text)
    if not match:
        raise argparse.ArgumentTypeError(f"{text!r} is not WIDTHxHEIGHT (e.g. 800x600)")
    width = int(match.group(1))
    height = int(match.group(2) or width)
    if width < 1 or height < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: width and height must be at least 1")
    return width, height


def parse_real(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None


def _join_negative_vectors(argv: Sequence[str]) -> list[str]:
    """Let ``--eye -3,2,1`` mean ``--eye=-3,2,1``: argparse would take -3,2,1 for an option."""
    joined: list[str] = []
    items = list(argv)
    i = 0
    while i < len(items):
        if items[i] in VECTOR_OPTIONS and i + 1 < len(items) and items[i + 1].startswith("-") and _VECTOR.match(items[i + 1]):
            joined.append(f"{items[i]}={items[i + 1]}")
            i += 2
            continue
        joined.append(items[i])
        i += 1
    return joined


# -- shared options -----------------------------------------------------------------------------
def add_scene_options(parser: argparse.ArgumentParser) -> None:
    """Options that describe the picture; every subcommand that draws takes them."""
    scene = parser.add_argument_group("scene")
    scene.add_argument("--surface", choices=list(SURFACES), help="surface family (default schwarz)")
    for name, parameter in PARAMETERS.items():
        scene.add_argument(f"--{name}", type=parse_real, metavar=name.upper(),
                           help=f"{parameter.meaning}, in {parameter.describe_range()}")
    scene.add_argument("--bounds", metavar="B|cell|none",
                       help="clip to [-B, B]^3; 'cell' (default) is one period cell, 'none' the unbounded lattice")
    scene.add_argument("--fog", type=parse_real, help="fog density per unit distance (default 0)")
    scene.add_argument("--shadows", action=argparse.BooleanOptionalAction, default=None,
                       help="soft shadows from the key light (default on)")
    pattern = parser.add_argument_group("pattern (the {4,6} tiling of schwarz, triple-cos, mucube)")
    pattern.add_argument("--texture", metavar="NAME|PATH",
                         help="a built-in pattern (tiling46, triangles246, pinwheel) or an image; 'none' for plain sides")
    pattern.add_argument("--texture-kind", choices=["tile", "disk"],
                         help="tile: the Klein picture of one square (default); disk: a Poincare-disk picture")
    pattern.add_argument("--texture-mode", choices=["kaleidoscope", "chiral"],
                         help="chiral keeps the pattern's handedness (default); kaleidoscope mirrors it")
    pattern.add_argument("--colors", type=int, metavar="N",
                         help="recolour the squares in N classes (3 follows each square's plane); 0 for none")
    camera = parser.add_argument_group("camera")
    camera.add_argument("--eye", type=parse_vector, metavar="X,Y,Z", help="camera position")
    camera.add_argument("--target", type=parse_vector, metavar="X,Y,Z", help="point looked at")
    camera.add_argument("--up", type=parse_vector, metavar="X,Y,Z", help="vertical direction (default 0,0,1)")
    camera.add_argument("--fov", type=parse_real, metavar="DEG", help="vertical field of view (default 45)")
    camera.add_argument("--far", type=parse_real, help="distance where rays end (default 100)")
    parser.add_argument("--size", type=parse_size, default=(800, 600), metavar="WxH", help="picture size (default 800x600)")
    parser.add_argument("--from-png", type=Path, metavar="PNG", help="start from the scene and camera stored in a raymarch PNG")
    tracing = parser.add_argument_group("tracing")
    tracing.add_argument("--tracer", choices=list(TRACERS), default=Tracing.tracer, help=f"step rule (default {Tracing.tracer})")
    tracing.add_argument("--max-steps", type=int, default=Tracing.max_steps, help="cap on field evaluations per ray")
    tracing.add_argument("--tolerance", type=parse_real, default=None,
                         help="hit tolerance relative to distance (default: a quarter of a pixel's footprint)")
    parser.add_argument("--backend", choices=list(BACKENDS), default="auto", help="headless GL: egl, osmesa, or auto (EGL, then OSMesa)")


def scene_and_camera(args: argparse.Namespace) -> tuple[Scene, Camera]:
    scene, camera = Scene(), Camera()
    if args.from_png is not None:
        try:
            scene, camera, _ = read_png_metadata(args.from_png)
        except (OSError, ValueError) as error:
            raise UsageError(f"--from-png: {error}") from None
    names = ("surface", *PARAMETERS, "bounds", "fog", "shadows", "texture_kind", "texture_mode", "colors")
    scene_changes: dict[str, Any] = {name: getattr(args, name) for name in names if getattr(args, name) is not None}
    if args.texture is not None:
        scene_changes["texture"] = None if args.texture.lower() == "none" else args.texture
    camera_changes: dict[str, Any] = {
        name: getattr(args, name) for name in ("eye", "target", "up", "fov", "far") if getattr(args, name) is not None
    }
    return scene.replace(**scene_changes), camera.replace(**camera_changes)


def tracing_from(args: argparse.Namespace) -> Tracing:
    return Tracing(tracer=args.tracer, max_steps=args.max_steps, tolerance=args.tolerance)


# -- subcommands --------------------------------------------------------------------------------
def default_output(aov: str) -> Path:
    return Path("raymarch.png" if aov == "color" else f"raymarch-{aov}.npy")


def cmd_render(args: argparse.Namespace) -> int:
    scene, camera = scene_and_camera(args)
    tracing = tracing_from(args)
    check_ssaa(args.ssaa)
    out = Path(args.output) if args.output else default_output(args.aov)
    wanted = ".png" if args.aov == "color" else ".npy"
    if out.suffix.lower() != wanted:
        raise OutputError("-o", f"{out}: the {args.aov} AOV is written as a {wanted} file")
    check_writable(out)
    if scene.texture is not None:
        textures.resolve(scene.texture, scene.texture_kind)  # a bad image fails before any work
    started = time.perf_counter()
    with Renderer(backend=args.backend, tracing=tracing) as renderer:
        size = renderer.check_size(args.size)
        image = renderer.render(scene, camera, size, args.aov, args.ssaa)
        gl_name = renderer.renderer_name
    if args.aov == "color":
        write_picture(out, image, scene, camera, ssaa=args.ssaa, tracing=tracing, renderer_name=gl_name)
    else:
        write_npy(out, image)
    elapsed = time.perf_counter() - started
    if not args.quiet:
        print(f"wrote {out.resolve()} ({size[0]}x{size[1]} {args.aov}, {elapsed:.2f} s on {gl_name})")
    return 0


def cmd_info(args: argparse.Namespace) -> int:
    print(f"raymarch {__version__}")
    for backend in ("egl", "osmesa"):
        try:
            with Renderer(backend=backend) as renderer:
                print(f"{backend}: {renderer.renderer_name}, up to {renderer.max_size} px per side")
        except ContextError as error:
            print(f"{backend}: unavailable: {error}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="raymarch", description="Sphere-traced pictures of the sham Schwarz surface and its relatives.")
    parser.add_argument("--version", action="version", version=f"raymarch {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    render = commands.add_parser("render", help="render one picture or AOV headless")
    add_scene_options(render)
    render.add_argument("-o", "--output", metavar="OUT", help="output file: .png for color, .npy for the other AOVs")
    render.add_argument("--aov", choices=[a for a in AOVS], default="color", help="what to write (default color)")
    render.add_argument("--ssaa", type=int, default=1, metavar="N", help=f"N x N samples per pixel, 1..{MAX_SSAA}")
    render.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    render.set_defaults(run=cmd_render)
    info = commands.add_parser("info", help="show the OpenGL backends that work here")
    info.set_defaults(run=cmd_info)
    for module in _command_modules():
        module.register_command(commands)
    return parser


#: Modules that each add one subcommand through ``register_command(subparsers)``. They build
#: their options with :func:`add_scene_options` and raise UsageError, ParameterError or
#: OutputError for bad input, which :func:`main` reports in one line with exit status 2.
COMMAND_MODULES = ("window", "animation", "bench", "figures")


def _command_modules() -> list[Any]:
    found = []
    for name in COMMAND_MODULES:
        qualified = f"{__package__}.{name}"
        if importlib.util.find_spec(qualified) is not None:
            found.append(importlib.import_module(qualified))
    return found


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    command = next((a for a in argv if not a.startswith("-")), "")
    known = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices
    prefix = f"raymarch {command}" if command in known else "raymarch"
    try:
        args = parser.parse_args(_join_negative_vectors(argv))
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


if __name__ == "__main__":
    # Run the package's module, not this file's __main__ copy, so subcommand modules and this
    # one share their exception classes.
    from raymarch.cli import main as _main

    sys.exit(_main())
