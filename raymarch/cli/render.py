"""``raymarch render``: one picture or AOV, headless."""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from ..figures.colorbar import COLORBAR_CHOICES, QUANTITIES, colorbar_place, with_colorbar
from ..gl.renderer import AOVS, MAX_SSAA, Renderer, check_ssaa
from ..gl.sections import SectionRenderer
from ..io import textures
from ..io.exr import EXR_EXTRA, check_exr_support, write_exr
from ..io.files import OutputError, check_writable
from ..io.metadata import reproduce_command, write_npy, write_picture
from ..model.budget import MAX_SAMPLES, check_budget
from ..model.errors import UsageError
from ..model.planes import describe_curve, matching_curve
from ..model.polys import default_color_range
from .cluster import add_device_option
from .options import (
    add_scene_options,
    inputs_of,
    parse_name,
    parse_section,
    scene_and_camera,
    tracing_from,
)
from .pathtrace import add_path_options, draw_paths, paths_from, picture_record
from .rules import given

#: Supersampling of stills: at 3 x 3 the clip box's rims show no staircase.
DEFAULT_SSAA = 3
#: The picture's size when neither --size nor a --from-png picture gives one.
DEFAULT_SIZE = (800, 600)


def parse_aovs(text: str) -> list[str]:
    """The AOVs named by ``--aov`` (comma-separated), each once, each one the renderer makes."""
    names = [name.strip() for name in str(text).split(",") if name.strip()]
    unknown = [name for name in names if name not in AOVS]
    if not names or unknown:
        raise UsageError(f"--aov: {', '.join(unknown) or repr(text)} is not an AOV; choose from {', '.join(AOVS)}")
    return list(dict.fromkeys(names))


def default_output(aov: str) -> Path:
    """Where ``render`` writes when no ``-o`` is given."""
    return Path("raymarch.png" if aov == "color" else f"raymarch-{aov}.npy")


def run(args: argparse.Namespace) -> int:
    """Render the picture or AOV the options describe and write it."""
    scene, camera = scene_and_camera(args)
    tracing = tracing_from(args)
    paths = paths_from(args)  # None unless --path-samples (which takes --ssaa 1)
    args.size = args.size or DEFAULT_SIZE
    args.ssaa = DEFAULT_SSAA if args.ssaa is None else args.ssaa
    check_ssaa(args.ssaa)
    check_budget(args.size, args.ssaa)
    aovs = parse_aovs(args.aov)
    out = Path(args.output) if args.output else default_output(aovs[0])
    exr = out.suffix.lower() == ".exr"
    if exr:
        check_exr_support()
    elif len(aovs) > 1:
        raise OutputError("-o", f"{out}: several AOVs ({args.aov}) go into one .exr file; give -o NAME.exr")
    inputs = inputs_of(args, scene)
    check_writable(out, inputs=inputs)  # never an input, a device, a FIFO or a folder
    wanted = ".png" if aovs == ["color"] else ".npy"
    if not exr and out.suffix.lower() != wanted:
        raise OutputError("-o", f"{out}: the {args.aov} AOV is written as a {wanted} file (or any AOVs as .exr)")
    if scene.texture is not None:
        textures.resolve(scene.texture, scene.texture_kind)  # a bad image fails before any work
    if args.egl_device is not None and args.backend == "osmesa":
        raise UsageError(f"--egl-device {args.egl_device} picks an EGL device; it does not go with --backend osmesa")
    plane = parse_section(args.section)  # a bad plane fails before any work
    if plane is not None and aovs != ["color"]:
        raise UsageError("--section draws the cut view's colour picture; AOVs are of the whole surface")
    # a bar restored from --from-png is not one given: it goes where its scalar colouring went
    typed = "colorbar" in given(args)
    place = colorbar_place(args.colorbar if typed or scene.color_by != "side" else None, scene.color_by)
    if place is not None and (aovs != ["color"] or exr or plane is not None):
        if typed and args.colorbar != "auto":
            raise UsageError(f"--colorbar {args.colorbar}: a colour bar goes beside a PNG picture of the surface "
                             "coloured by a scalar, not " + ("the cut view" if plane is not None else "AOVs"))
        place = None
    started = time.perf_counter()
    with Renderer(backend=args.backend, tracing=tracing, device=args.egl_device) as renderer:
        size = renderer.check_size(args.size)
        if plane is not None:
            match = matching_curve(scene, plane)
            with SectionRenderer(renderer.ctx) as sections:
                image = sections.cut(scene, camera, plane, size, match, ssaa=args.ssaa, tracing=tracing)
        elif exr:
            layers = {aov: (renderer.linear_color(scene, camera, size, args.ssaa)[..., : 4 if scene.transparent else 3]
                            if aov == "color" else renderer.render(scene, camera, size, aov)) for aov in aovs}
        elif paths is not None:
            image = draw_paths(renderer, scene, camera, size, paths, aovs[0], args.quiet)
        else:
            image = renderer.render(scene, camera, size, aovs[0], args.ssaa)
        gl_name = renderer.renderer_name
    if exr:
        write_exr(out, layers)
    elif plane is not None:
        spec = plane.spec()
        command = reproduce_command(scene, camera, size, "color", args.ssaa, tracing) + f" --section={spec}"
        write_picture(out, image, scene, camera, ssaa=args.ssaa, tracing=tracing, renderer_name=gl_name, command=command,
                      extra={"section": spec, "section_curve": describe_curve(match) if match is not None else None})
    elif aovs == ["color"]:
        if place is not None:
            low, high = scene.color_range or default_color_range(scene)
            image = with_colorbar(image, place, scene.colormap, low, high, QUANTITIES[scene.color_by])
        write_picture(out, image, scene, camera, ssaa=args.ssaa, tracing=tracing, renderer_name=gl_name, size=size,
                      colorbar=place, **picture_record(scene, camera, size, tracing, paths, place))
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
    add_device_option(render)
    render.add_argument("-o", "--output", type=parse_name, metavar="OUT",
                        help="output file: .png for color, .npy for the other AOVs, or .exr for any AOVs as named "
                             f"channels ({EXR_EXTRA})")
    render.add_argument("--aov", default="color", metavar="AOV[,AOV...]",
                        help=f"what to write (default color): {', '.join(AOVS)}; several, comma-separated, into one .exr")
    render.add_argument("--ssaa", type=int, default=None, metavar="N",
                        help=f"N x N samples per pixel of the colour picture, 1..{MAX_SSAA} (default {DEFAULT_SSAA}: "
                             "clean clip rims; AOVs take one sample at each pixel centre); width x height x N^2 may be "
                             f"at most {MAX_SAMPLES:,} (2^28), and the picture must fit in the free memory")
    render.add_argument("--colorbar", choices=COLORBAR_CHOICES, default=None,
                        help="a bar of the colormap with the quantity's name and range beside the picture (right) or "
                             "below it (bottom), appended to the PNG; auto (default): right with --color-by, else none")
    render.add_argument("--section", metavar="PLANE",
                        help="the cut view: the surface beyond the plane removed, the section drawn on the plane with "
                             "its matching squircle where there is one (PLANE as for view: z=pi/2, 1,1,1@0.5)")
    add_path_options(render)
    render.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    render.set_defaults(run=run)
