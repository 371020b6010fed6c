"""``raymarch view``: the scene in a window (:mod:`raymarch.window`), explored with the mouse and keys."""

from __future__ import annotations

import argparse
import math
import time
from typing import Any

from ..gl.renderer import MAX_SSAA
from ..io.files import OutputError, check_writable
from ..model.errors import ParameterError, UsageError
from ..window.display import NoDisplayError
from ..window.scheduler import MIN_PREVIEW_SCALE, PREVIEW_BUDGET_S
from ..window.viewer import SCREENSHOT_SSAA, Viewer
from .limits import MAX_FRAMES, whole
from .options import SCENE_PARTS, add_scene_options, inputs_of, parse_path, parse_section, scene_and_camera, tracing_from


def _preview_scale(text: str) -> float | None:
    """``--preview-scale``: a fraction in [MIN_PREVIEW_SCALE, 1], or None for 'auto'."""
    if text.strip().lower() == "auto":
        return None
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number or 'auto'") from None
    if not (math.isfinite(value) and MIN_PREVIEW_SCALE <= value <= 1.0):
        raise argparse.ArgumentTypeError(f"{text!r} is outside [{MIN_PREVIEW_SCALE:g}, 1] (or 'auto')")
    return value


def register_command(commands: Any) -> None:
    """Add ``raymarch view`` to the subcommands ``commands`` (called by :func:`raymarch.cli.main.build_parser`)."""
    parser = commands.add_parser(
        "view", help="explore the scene in a window (mouse and keys; H shows them)",
        description="Open a window on the scene. Left drag orbits, right drag (or shift+left) pans, the wheel "
                    "zooms towards the point under the cursor, a double-click makes that point the orbit centre, "
                    "F frames the whole box, G flies (WASD), Up/Down step the current parameter, N and B cycle "
                    "surfaces and bounds, X shows a section plane ([ and ] move it), P saves a screenshot, F11 "
                    "toggles fullscreen, H shows the overlay with the full key list.",
    )
    add_scene_options(parser, [part for part in SCENE_PARTS if part != "backend"])  # the window has its own GL
    view = parser.add_argument_group("window")
    view.add_argument("--frames", type=whole(1, MAX_FRAMES), metavar="N",
                      help=f"draw N full-resolution frames (1..{MAX_FRAMES}), then exit")
    view.add_argument("--screenshot", type=parse_path, metavar="PNG",
                      help="write the last frame here (full resolution, as `raymarch render` writes it) when the view ends")
    view.add_argument("--ssaa", type=whole(1, MAX_SSAA), default=SCREENSHOT_SSAA, metavar="N",
                      help=f"N x N samples per pixel of screenshots (--screenshot and the P key), 1..{MAX_SSAA} "
                           f"(default {SCREENSHOT_SSAA}; 1: the frame on the window as it is)")
    view.add_argument("--vsync", action=argparse.BooleanOptionalAction, default=True,
                      help="wait for the display's refresh on swap (default on; --no-vsync to measure)")
    view.add_argument("--overlay", action=argparse.BooleanOptionalAction, default=False,
                      help="start with the overlay (scene, timings, keys) shown; by default it is hidden and a hint "
                           "'H: keys' shows for a few seconds (H toggles)")
    view.add_argument("--preview-scale", type=_preview_scale, default=None, metavar="S|auto",
                      help=f"resolution of frames while moving, as a fraction in [{MIN_PREVIEW_SCALE:g}, 1]; "
                           f"auto (default) keeps them near {1e3 * PREVIEW_BUDGET_S:.0f} ms")
    view.add_argument("--section", metavar="PLANE",
                      help="start with the scene cut by this plane: AXIS=VALUE (z=pi/2) or NX,NY,NZ@D (1,1,1@0); "
                           "X cycles planes, [ and ] move it")
    view.add_argument("-q", "--quiet", action="store_true", help="print nothing but screenshot paths")
    parser.set_defaults(run=cmd_view)



#: Largest window side: beyond any display, and beyond what X servers take for one image.
MAX_WINDOW_SIDE = 8192


def cmd_view(args: argparse.Namespace) -> int:
    """Open the window the options describe and run it until it is closed (or for ``--frames``)."""
    scene, camera = scene_and_camera(args)
    tracing = tracing_from(args)
    if args.frames is not None and not 1 <= args.frames <= MAX_FRAMES:
        raise ParameterError("frames", f"{args.frames} is outside 1..{MAX_FRAMES}")
    section = parse_section(args.section)
    size = args.size or (800, 600)
    if not all(1 <= side <= MAX_WINDOW_SIDE for side in size):
        raise ParameterError("size", f"{size[0]}x{size[1]} is outside 1..{MAX_WINDOW_SIDE} pixels per side for a window "
                                     "(raymarch render draws bigger pictures, in tiles)")
    if args.screenshot is not None:
        if args.screenshot.suffix.lower() != ".png":
            raise OutputError("--screenshot", f"{args.screenshot}: screenshots are written as .png files")
        check_writable(args.screenshot, "--screenshot", inputs=inputs_of(args, scene))  # never a file it reads
    try:
        viewer = Viewer(scene, camera, size, tracing, vsync=args.vsync, overlay=args.overlay,
                        preview_scale=args.preview_scale, section=section, screenshot_ssaa=args.ssaa)
    except NoDisplayError as error:
        raise UsageError(f"no display to open a window on ({error}); `raymarch render` draws pictures without one") from None
    with viewer:
        started = time.perf_counter()
        shown = viewer.run(frames=args.frames, screenshot=args.screenshot)
        elapsed = time.perf_counter() - started
        if args.frames is not None and not args.quiet:
            mean = 1e3 * elapsed / max(shown, 1)
            name = viewer.renderer.renderer_name if viewer.renderer is not None else "?"
            print(f"drew {shown} frames of {viewer.fb_size[0]}x{viewer.fb_size[1]} on {name}, {mean:.1f} ms per frame")
    return 0
