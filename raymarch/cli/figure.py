"""``raymarch figure N`` and ``raymarch gallery FOLDER``: the paper's figures from the command line."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any, Callable

from ..figures.base import BASE_DPI, DPIS, FONT_SIZES, FigureOptions, check_options, figure_name
from ..figures.gallery import write_figure, write_gallery
from ..figures.paper import FIGURES, get_figure
from ..gl.context import BACKENDS
from ..gl.renderer import MAX_SSAA
from ..model.errors import ParameterError, UsageError
from ..model.planes import Plane, parse_angle
from . import animate
from .options import parse_name, parse_real
from .rules import check_requirements


def _list(kind: str) -> Callable[[str], tuple[float, ...]]:
    def parse(text: str) -> tuple[float, ...]:
        parts = [t for t in text.split(",") if t.strip()]
        if not parts:
            raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of numbers")
        try:
            if kind == "angle":
                return tuple(parse_angle(t, "z") for t in parts)
            return tuple(float(t) for t in parts)
        except (ValueError, ParameterError):
            raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of numbers") from None
    return parse


def _figures(text: str) -> tuple[int, ...]:
    """``--figures``: figures as ``raymarch figure N`` names them (``5,7,sham``), each drawn once."""
    parts = [t.strip() for t in text.split(",") if t.strip()]
    if not parts:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of figures")
    numbers = []
    for part in parts:
        try:
            numbers.append(get_figure(part).number)
        except UsageError as error:
            try:  # 5.0 names figure 5, as it always did; nan, inf and 1e300 name none
                value = float(part)
                numbers.append(get_figure(str(int(value))).number if value.is_integer() else -1)
            except (ValueError, OverflowError, UsageError):
                raise argparse.ArgumentTypeError(str(error)) from None
            if numbers[-1] < 0:
                raise argparse.ArgumentTypeError(str(error)) from None
    return tuple(dict.fromkeys(numbers))


def _plane(text: str) -> Plane:
    try:
        return Plane.parse(text)
    except ParameterError as error:
        raise argparse.ArgumentTypeError(error.detail) from None


#: Supersampling of the figures' panels; ``figure 9 --animate`` takes the animator's unless told.
FIGURE_SSAA = 2


def _common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--panel-size", type=int, metavar="PX", help="pixels per panel side (default: the figure's own)")
    parser.add_argument("--ssaa", type=int, default=None, metavar="N",
                        help=f"N x N samples per pixel, 1..{MAX_SSAA} (default {FIGURE_SSAA}; figure 9 --animate: "
                             f"{animate.DEFAULT_SSAA}, as raymarch animate)")
    parser.add_argument("--ao-radius", type=parse_real, metavar="R",
                        help="ambient occlusion of the 3D panels: geometry within R of a point darkens its fill light "
                             "(default a quarter of the period, or r)")
    parser.add_argument("--backend", choices=list(BACKENDS), default="auto", help="headless GL: egl, osmesa, or auto")
    parser.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    prints = parser.add_argument_group("print options (every figure takes them)")
    prints.add_argument("--no-title", dest="title", action="store_false",
                        help="leave out the figure's title row (it stays in the file's metadata)")
    prints.add_argument("--no-caption", dest="caption", action="store_false",
                        help="leave out the caption rows (the caption stays in the file's metadata)")
    prints.add_argument("--font-size", type=float, metavar="PT",
                        help=f"body text in points at the figure's dpi ({FONT_SIZES[0]:g} to {FONT_SIZES[1]:g}; panel "
                             "titles 1.25 PT, the figure title 1.5 PT; default: sized from the panels)")
    prints.add_argument("--dpi", type=float, metavar="D",
                        help=f"dots per inch ({DPIS[0]:g} to {DPIS[1]:g}, default {BASE_DPI:g}): the figure keeps its "
                             f"size on paper (--panel-size counts 1/{BASE_DPI:g} inch) and has D/{BASE_DPI:g} times the "
                             "pixels a side; stored in the PNG's pHYs chunk")


def register_command(commands: Any) -> None:
    """Add ``raymarch figure`` and ``raymarch gallery`` to the subcommands."""
    numbers = FIGURES.known()
    parser = commands.add_parser("figure", help="make one of the paper's figures",
                                   description=f"Make figure N of the paper ({numbers}) as a PNG laid out like it.")
    parser.add_argument("number", metavar="N", help=f"figure number: {numbers}")
    parser.add_argument("-o", "--output", type=parse_name, metavar="PNG|SVG|PDF",
                        help="output file (default figure_N.png); a .svg or .pdf is the figure as vector graphics only")
    parser.add_argument("--vector", type=parse_name, metavar="SVG|PDF",
                        help="also write the figure as vector graphics (.svg or .pdf): its 2D curve panels as paths "
                             "from their equations, its 3D panels as embedded pictures, its words as text")
    group = parser.add_argument_group("figure options (each figure takes some)")
    group.add_argument("--p", type=_list("number"), metavar="LIST", help="Lamé powers, e.g. 1,1.5,2,inf (figures 5, 8)")
    group.add_argument("--s", type=_list("number"), metavar="LIST", help="squarenesses in [0, 1] (figures 6, 8)")
    group.add_argument("--h", type=_list("number"), metavar="LIST", help="overshoots: [0, 2] in figure 7, [0, 4] in figure 9")
    group.add_argument("--r", type=float, metavar="R", help="size r > 0 (figures 5 to 8, default 1)")
    group.add_argument("--z", type=_list("angle"), metavar="LIST", help="section heights z0, pi allowed: pi,2pi/3,0 (figure 10)")
    group.add_argument("--plane", type=_plane, action="append", default=[], metavar="SPEC",
                       help="extra section plane, AXIS=VALUE or NX,NY,NZ@D; repeatable (figure 10)")
    group.add_argument("--extent", type=float, metavar="E",
                       help="half-width of the 2D panels: E r in figures 5 to 7, E pi in figure 10")
    group.add_argument("--no-squircle", dest="squircle", action="store_false",
                       help="figure 10: do not draw the matching oblique squircle")
    parser.add_argument("--animate", action="store_true",
                        help="figure 9 only: its animated form, the overshoot sweep h = 0..3 of `raymarch animate` "
                             "with no options, the same frames (-o takes .gif, .webp, .png, .mp4 or a folder; "
                             "default figure_9.gif)")
    group.add_argument("--texture", metavar="NAME|PATH",
                       help="figures 1, 4: a built-in pattern (tiling46, triangles246, pinwheel), an image, or 'none'")
    group.add_argument("--texture-kind", choices=["tile", "disk"], help="figures 1, 4: how the image is read")
    group.add_argument("--texture-mode", choices=["kaleidoscope", "chiral"], help="figures 1, 4: mirrored or chiral")
    _common(parser)
    parser.set_defaults(run=cmd_figure)

    gallery = commands.add_parser("gallery", help="write every figure and an index.html",
                                    description="Write figure_N.png for every figure and an index.html that shows "
                                                "them with their captions and the commands that make them.")
    gallery.add_argument("folder", type=parse_name, metavar="FOLDER", help="where to write (made if missing)")
    gallery.add_argument("--figures", type=_figures, metavar="LIST", help=f"only these figures (default all: {numbers})")
    gallery.add_argument("--overwrite", action="store_true",
                         help="replace the figures and index.html an earlier gallery wrote in FOLDER (never any "
                              "other file: one of those names that raymarch did not write is refused)")
    gallery.add_argument("--svg", action="store_true",
                         help="also write figure_N.svg beside each figure_N.png (as figure N --vector)")
    _common(gallery)
    gallery.set_defaults(run=cmd_gallery)


def options_from(args: argparse.Namespace) -> FigureOptions:
    """The figure options the command line gives (``gallery`` has only the common ones)."""
    ssaa = FIGURE_SSAA if args.ssaa is None else args.ssaa
    return FigureOptions(panel_size=getattr(args, "panel_size", None), ssaa=ssaa,
                         extent=getattr(args, "extent", None), p=getattr(args, "p", None), s=getattr(args, "s", None),
                         h=getattr(args, "h", None), r=getattr(args, "r", None), z=getattr(args, "z", None),
                         planes=tuple(getattr(args, "plane", []) or ()), squircle=getattr(args, "squircle", True),
                         texture=getattr(args, "texture", None), texture_kind=getattr(args, "texture_kind", None),
                         texture_mode=getattr(args, "texture_mode", None), title=getattr(args, "title", True),
                         caption=getattr(args, "caption", True), font_size=getattr(args, "font_size", None),
                         dpi=getattr(args, "dpi", None), ao_radius=getattr(args, "ao_radius", None))


#: The print options, which only the still figures read: (option, whether the command line gave it).
PRINT_OPTIONS: tuple[tuple[str, Callable[[argparse.Namespace], bool]], ...] = (
    ("--no-title", lambda args: not args.title), ("--no-caption", lambda args: not args.caption),
    ("--font-size", lambda args: args.font_size is not None), ("--dpi", lambda args: args.dpi is not None),
    ("--vector", lambda args: args.vector is not None))


def cmd_figure(args: argparse.Namespace) -> int:
    """Run ``raymarch figure N``: write the figure, or with ``--animate`` figure 9's sweep."""
    spec = get_figure(args.number)
    if args.animate:
        if spec.number != 9:
            raise UsageError(f"--animate: only figure 9 has an animated form (figure {spec.number} has none)")
        check_requirements(args)  # the still figure's options do not shape the sweep
        for option, given in PRINT_OPTIONS:
            if given(args):
                raise UsageError(f"{option} is a print option of the still figure, so it is read only without "
                                 "--animate (the animated figure 9 is the animator's fixed sweep)")
        check_options(spec, options_from(args))  # --panel-size and --ssaa in range, as for the still figure
        # The animator's default is exactly Figure 9's sweep (triple cos, s = 1, r = pi, h from 0 to 3,
        # as its caption says), drawn as the animator draws it: 2 x 2 samples per pixel unless --ssaa.
        size = (args.panel_size, args.panel_size) if args.panel_size else None
        return animate.run_default_sweep(args.output or "figure_9.gif", backend=args.backend,
                                         ssaa=args.ssaa, size=size, quiet=args.quiet)
    out = Path(args.output) if args.output else Path(f"figure_{figure_name(spec.number)}.png")
    write_figure(spec.number, out, options_from(args), args.backend, args.quiet,
                 vector=Path(args.vector) if args.vector else None)
    return 0


def cmd_gallery(args: argparse.Namespace) -> int:
    """Run ``raymarch gallery FOLDER``: every figure (or those of ``--figures``) and an index.html."""
    numbers = list(args.figures) if args.figures else None
    write_gallery(Path(args.folder), numbers, options_from(args), args.backend, args.quiet, overwrite=args.overwrite,
                  svg=args.svg)
    return 0
