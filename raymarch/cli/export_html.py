"""``raymarch export-html``: the explorer as one self-contained HTML file (WebGL2)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from ..gl.renderer import MAX_SSAA, check_ssaa
from ..io.files import OutputError, check_writable
from ..model.budget import check_budget
from ..model.errors import ParameterError
from ..web.page import DEFAULT_SSAA, MAX_PAGE_SIDE, render_html, write_html
from .options import SCENE_PARTS, add_scene_options, inputs_of, parse_name, scene_and_camera, tracing_from


def run(args: argparse.Namespace) -> int:
    """Write the explorer page for the view the options describe."""
    scene, camera = scene_and_camera(args)
    tracing = tracing_from(args)
    fit = args.size is None  # no --size (nor a --from-png picture's): the canvas fills the window
    args.size = args.size or (800, 600)
    check_ssaa(args.ssaa)
    check_budget(args.size, args.ssaa)
    if not all(1 <= side <= MAX_PAGE_SIDE for side in args.size):
        raise ParameterError("size", f"{args.size[0]}x{args.size[1]} is outside 1..{MAX_PAGE_SIDE} pixels per side "
                                     "(WebGL2 on SwiftShader draws at most 8192)")
    out = Path(args.output)
    if out.suffix.lower() not in (".html", ".htm"):
        raise OutputError("-o", f"{out}: the page is written as an .html file")
    inputs = inputs_of(args, scene)
    check_writable(out, inputs=inputs)
    text = render_html(scene, camera, args.size, args.ssaa, tracing, fit=fit)
    write_html(out, text)
    if not args.quiet:
        canvas = "the canvas fits the window" if fit else f"{args.size[0]}x{args.size[1]}"
        print(f"wrote {out.resolve()} ({canvas}, {args.ssaa}x{args.ssaa} samples when still, "
              f"{len(text.encode('utf-8')) / 1e6:.1f} MB)")
    return 0


def register_command(commands: Any) -> None:
    """Add ``raymarch export-html`` to the subcommands."""
    parser = commands.add_parser(
        "export-html", help="write the explorer as one self-contained HTML page (WebGL2)",
        description="Write one HTML file that draws the same shaders with WebGL2: orbit, pan, zoom and fly, a slider "
                    "for every parameter, screenshots that carry raymarch's PNG metadata, the view in the URL "
                    "fragment. Nothing outside the file is loaded. The scene options set the first view.")
    add_scene_options(parser, [part for part in SCENE_PARTS if part != "backend"])  # the browser draws it
    for action in parser._actions:
        if "--size" in action.option_strings:
            action.help = ("the canvas's drawing buffer, WxH, shown smaller in a narrower window (default: the canvas "
                           "fills the window's free area at its device pixels, within the sample budget)")
    parser.add_argument("-o", "--output", type=parse_name, metavar="OUT", default="raymarch.html",
                        help="the page (default raymarch.html)")
    parser.add_argument("--ssaa", type=int, default=DEFAULT_SSAA, metavar="N",
                        help=f"N x N samples per pixel once the view is still, 1..{MAX_SSAA} (default {DEFAULT_SSAA})")
    parser.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    parser.set_defaults(run=run)
