"""``raymarch render``: one picture or AOV, headless."""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from ..gl.renderer import AOVS, MAX_SSAA, Renderer, check_ssaa
from ..io import textures
from ..io.files import OutputError, check_writable
from ..io.metadata import write_npy, write_picture
from ..model.budget import MAX_SAMPLES, check_budget
from .options import add_scene_options, scene_and_camera, tracing_from

#: Supersampling of stills: at 3 x 3 the clip box's rims show no staircase.
DEFAULT_SSAA = 3


def default_output(aov: str) -> Path:
    """Where ``render`` writes when no ``-o`` is given."""
    return Path("raymarch.png" if aov == "color" else f"raymarch-{aov}.npy")


def run(args: argparse.Namespace) -> int:
    """Render the picture or AOV the options describe and write it."""
    scene, camera = scene_and_camera(args)
    tracing = tracing_from(args)
    check_ssaa(args.ssaa)
    check_budget(args.size, args.ssaa)
    out = Path(args.output) if args.output else default_output(args.aov)
    inputs: list[tuple[str, Any]] = [("--from-png", args.from_png)] if args.from_png is not None else []
    if scene.texture is not None and scene.texture not in textures.BUILTIN:
        inputs.append(("--texture", scene.texture))
    check_writable(out, inputs=inputs)  # never an input, a device, a FIFO or a folder
    wanted = ".png" if args.aov == "color" else ".npy"
    if out.suffix.lower() != wanted:
        raise OutputError("-o", f"{out}: the {args.aov} AOV is written as a {wanted} file")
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


def register_command(commands: Any) -> None:
    """Add ``raymarch render`` to the subcommands."""
    render = commands.add_parser("render", help="render one picture or AOV headless",
                                 description="Render one picture or AOV headless. Inputs (--texture, --from-png) must be "
                                             "regular files; the output is never one of them, nor a device, FIFO or folder.")
    add_scene_options(render)
    render.add_argument("-o", "--output", metavar="OUT", help="output file: .png for color, .npy for the other AOVs")
    render.add_argument("--aov", choices=list(AOVS), default="color", help="what to write (default color)")
    render.add_argument("--ssaa", type=int, default=DEFAULT_SSAA, metavar="N",
                        help=f"N x N samples per pixel of the colour picture, 1..{MAX_SSAA} (default {DEFAULT_SSAA}: "
                             "clean clip rims; AOVs take one sample at each pixel centre); width x height x N^2 may be "
                             f"at most {MAX_SAMPLES:,} (2^28), and the picture must fit in the free memory")
    render.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    render.set_defaults(run=run)
