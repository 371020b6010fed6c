"""``raymarch animate``: parameter sweeps, camera orbits and keyframes, as PNG frames or a video.

This module reads the command line: it checks the options, builds the
:class:`~raymarch.model.animation.Animation` they describe, and hands it to
:mod:`raymarch.animate.runner` (or to :mod:`raymarch.animate.bench` for ``--bench``).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from typing import Any, Sequence

from ..animate.bench import BENCH_FRAMES, BENCH_SIZE, run_bench
from ..animate.runner import DEFAULT_COMPRESS_LEVEL, Encoding, render_animation
from ..animate.stitch import stitch
from ..gl.renderer import MAX_SSAA, check_ssaa
from ..io.encoders import DEFAULT_WEBP_QUALITY, FOLDER, output_kind
from ..io.keyframes import load as load_keyframes
from ..io.pipeline import default_threads
from ..io.video import DEFAULT_CRF
from ..model.animation import (
    DEFAULT_FPS,
    DEFAULT_FRAMES,
    DEFAULT_SIZE,
    DEFAULT_SURFACE,
    DEFAULT_SWEEP,
    MAX_FPS,
    SECTION,
    SWEEPABLE,
    Animation,
    Sweep,
    parse_range,
)
from ..model.camera import Camera
from ..model.errors import ParameterError, UsageError
from ..model.framing import frame_animation
from ..model.keyframes import EASINGS, ORBIT, Keyframes
from ..model.scene import Scene
from ..model.surfaces import PARAMETERS
from .cluster import add_chunk_options, add_device_option, chunk_from
from .limits import MAX_BENCH_ROUNDS, MAX_FRAMES, whole
from .options import (
    Parser,
    add_scene_options,
    inputs_of,
    join_negative_vectors,
    kept_far,
    parse_name,
    parse_path,
    parse_real,
    parse_section,
    scene_and_camera,
    tracing_from,
)
from .rules import BENCH, GIVEN, check_requirements, given

DEFAULT_OUTPUT = "raymarch.gif"
#: Supersampling of animation frames: at 2 x 2 the clip box's rims and thin features do not
#: crawl from frame to frame.
DEFAULT_SSAA = 2


def register_command(commands: Any) -> None:
    """Add ``raymarch animate`` to the subcommands."""
    parser = commands.add_parser(
        "animate", help="render a parameter sweep, orbit or keyframes as PNG frames, GIF, WebP, APNG or MP4",
        description="With no options: the overshoot sweep of the paper's Figure 9 (triple-cos, s = 1, r = pi, "
                    f"h from 0 to 3, one cell), {DEFAULT_FRAMES} frames at {DEFAULT_SIZE[0]}x{DEFAULT_SIZE[1]}, "
                    f"written to {DEFAULT_OUTPUT}.")
    add_scene_options(parser)
    parser.set_defaults(size=None)  # None: the animation's own default size
    for action in parser._actions:  # say animate's own defaults
        if action.dest == "size":
            action.help = f"picture size (default {DEFAULT_SIZE[0]}x{DEFAULT_SIZE[1]})"
        elif action.dest == "surface":
            action.help = f"surface family (default {DEFAULT_SURFACE})"
    sweep = parser.add_argument_group("animation")
    sweep.add_argument("--param", action="append", metavar="NAME",
                       help=f"parameter to sweep, one of {', '.join(SWEEPABLE)}; "
                            "repeat for several, each with its --from and --to")
    sweep.add_argument("--from", dest="sweep_from", action="append", type=parse_real, metavar="A",
                       help="value of the --param at the first frame")
    sweep.add_argument("--to", dest="sweep_to", action="append", type=parse_real, metavar="B",
                       help="value of the --param at the last frame")
    sweep.add_argument("--ease", choices=list(EASINGS), help="easing of sweeps, orbits and keys (default linear)")
    sweep.add_argument("--pingpong", action="store_true", help="go there and back, as a seamless loop")
    sweep.add_argument("--orbit", type=parse_real, metavar="DEG",
                       help="turn the camera by DEG degrees around the target over the animation")
    sweep.add_argument("--keyframes", type=parse_path, metavar="FILE.toml", help="scene, camera and keys from a TOML file")
    sweep.add_argument("--section", metavar="PLANE",
                       help="draw every frame cut by this plane, as `raymarch view --section` does: AXIS=VALUE (z=pi/2) "
                            "or NX,NY,NZ@D; --param section --from A --to B moves it (its offset n.p)")
    sweep.add_argument("--frames", type=whole(1, MAX_FRAMES), metavar="N",
                       help=f"number of frames N, 1..{MAX_FRAMES} (default {DEFAULT_FRAMES})")
    sweep.add_argument("--range", metavar="START:STOP", help="render only frames START..STOP-1 of the N")
    add_chunk_options(sweep)
    sweep.add_argument("--fps", type=parse_real, help=f"frames per second (default {DEFAULT_FPS:g})")
    sweep.add_argument("--ssaa", type=int, default=DEFAULT_SSAA, metavar="N",
                       help=f"N x N samples per pixel, 1..{MAX_SSAA} (default {DEFAULT_SSAA}: edges do not crawl as they move)")
    out = parser.add_argument_group("output")
    out.add_argument("-o", "--output", type=parse_name, metavar="OUT",
                     help=f"a folder of PNG frames, or FILE.gif, .webp, .png (APNG), .mp4 (default {DEFAULT_OUTPUT})")
    out.add_argument("--overwrite", action="store_true", help="re-render frames already in the output folder")
    out.add_argument("--stitch", type=parse_path, metavar="FOLDER",
                     help="join the PNG frames in FOLDER into -o FILE; renders nothing")
    out.add_argument("--compress-level", type=int, default=DEFAULT_COMPRESS_LEVEL, metavar="0-9",
                     help=f"zlib level of PNG frames and APNG (default {DEFAULT_COMPRESS_LEVEL})")
    out.add_argument("--quality", type=int, default=DEFAULT_WEBP_QUALITY, metavar="1-100",
                     help=f"WebP quality (default {DEFAULT_WEBP_QUALITY})")
    out.add_argument("--crf", type=int, default=DEFAULT_CRF, metavar="0-51",
                     help=f"MP4 (libx264) constant rate factor, lower is better (default {DEFAULT_CRF})")
    out.add_argument("--threads", type=int, metavar="N", help=f"encoder threads (default {default_threads()} here)")
    out.add_argument("--queue", type=int, metavar="N", help="frames waiting to be written at most (default 2 x threads + 2)")
    out.add_argument("--bench", action="store_true",
                     help=f"time {BENCH_FRAMES} frames at {BENCH_SIZE[0]}x{BENCH_SIZE[1]}: "
                          "render only, with PNG frames, with GIF")
    out.add_argument("--repeat", type=whole(1, MAX_BENCH_ROUNDS), default=2, metavar="N",
                     help="--bench: rounds of each mode, the best reported (default 2)")
    out.add_argument("-q", "--quiet", action="store_true", help="no progress bar, print nothing on success")
    add_device_option(parser)
    parser.set_defaults(run=run)


def parse_args(argv: Sequence[str]) -> argparse.Namespace:
    """``raymarch animate ARGV`` parsed on its own, as the ``raymarch`` parser would."""
    commands = Parser(prog="raymarch").add_subparsers(dest="command", parser_class=Parser)
    register_command(commands)
    return commands.choices["animate"].parse_args(join_negative_vectors(argv))


def run_default_sweep(output: str, *, backend: str = "auto", ssaa: int | None = None, size: tuple[int, int] | None = None,
                      quiet: bool = False) -> int:
    """``raymarch animate -o OUTPUT``: the default sweep, which is the paper's Figure 9 (triple cos,
    s = 1, r = pi, h from 0 to 3), at ``size`` (the animator's default size when None) and ``ssaa``
    (the animator's default when None)."""
    args = parse_args([])
    args.output, args.backend, args.size, args.quiet = output, backend, size, quiet
    args.ssaa = DEFAULT_SSAA if ssaa is None else ssaa
    return run(args)


def check_settings(args: argparse.Namespace) -> None:
    """Refuse out-of-range output, thread and timing options before any work."""
    check_ssaa(args.ssaa)
    if not 0 <= args.compress_level <= 9:
        raise ParameterError("compress-level", f"{args.compress_level} is outside 0..9")
    if not 1 <= args.quality <= 100:
        raise ParameterError("quality", f"{args.quality} is outside 1..100")
    if not 0 <= args.crf <= 51:
        raise ParameterError("crf", f"{args.crf} is outside 0..51")
    if args.threads is not None and not 1 <= args.threads <= 64:
        raise ParameterError("threads", f"{args.threads} is outside 1..64")
    if args.queue is not None and not 1 <= args.queue <= 1024:
        raise ParameterError("queue", f"{args.queue} is outside 1..1024")
    if not 1 <= args.repeat <= MAX_BENCH_ROUNDS:
        raise ParameterError("repeat", f"{args.repeat} is outside 1..{MAX_BENCH_ROUNDS}")
    if args.frames is not None and not 1 <= args.frames <= MAX_FRAMES:
        raise ParameterError("frames", f"{args.frames} is outside 1..{MAX_FRAMES}")
    if args.fps is not None and not (math.isfinite(args.fps) and 0 < args.fps <= MAX_FPS):
        raise ParameterError("fps", f"{args.fps:g} is outside (0, {MAX_FPS:g}]")


def encoding_from(args: argparse.Namespace) -> Encoding:
    """The encoder settings the options give."""
    return Encoding(compress_level=args.compress_level, quality=args.quality, crf=args.crf,
                    threads=args.threads, queue=args.queue)


def _sweeps(args: argparse.Namespace, scene: Scene | None = None) -> tuple[Sweep, ...]:
    """The sweeps of --param/--from/--to; a parameter's ends are checked as the ``scene``'s own
    (its surface's levels, a formula's reach), or by the parameter's range where keys change
    the surface (``scene`` None)."""
    names = args.param or []
    starts, stops = args.sweep_from or [], args.sweep_to or []
    if not names and (starts or stops):
        raise UsageError("--from/--to: give the parameter to sweep with --param NAME")
    if not (len(names) == len(starts) == len(stops)):
        raise UsageError(f"--param: {len(names)} parameter(s) but {len(starts)} --from and {len(stops)} --to; "
                         "give each --param its own --from and --to")
    sweeps: list[Sweep] = []
    for name, start, stop in zip(names, starts, stops):
        if name not in SWEEPABLE:
            raise UsageError(f"--param: unknown parameter {name!r}; choose one of {', '.join(SWEEPABLE)}")
        if any(s.name == name for s in sweeps):
            raise UsageError(f"--param: {name} is given twice")
        for option, value in (("from", start), ("to", stop)):
            if not math.isfinite(value):
                raise ParameterError(option, f"{name} = {value} cannot be swept; give a finite value")
            if name in PARAMETERS:
                try:
                    PARAMETERS[name].check(value) if scene is None else scene.replace(**{name: value})
                except ParameterError as error:
                    raise ParameterError(option, error.detail) from None
        sweeps.append(Sweep(name, start, stop))
    return tuple(sweeps)


def _base(args: argparse.Namespace, keyframes: Keyframes | None) -> tuple[Scene, Camera]:
    """Scene and camera before animation: --from-png, under the keyframe file's [scene] and
    [camera], under the options given; the triple cos surface when nothing names one."""
    options = argparse.Namespace(**vars(args))
    rest_scene: dict[str, Any] = {}
    rest_camera: dict[str, Any] = {}
    if keyframes is not None:
        for table, rest in ((keyframes.scene, rest_scene), (keyframes.camera, rest_camera)):
            for name, value in table.items():
                if not hasattr(options, name):  # no option of that name (the colours): set afterwards
                    rest[name] = value
                elif getattr(options, name) is None:  # an option not given: the file's value
                    setattr(options, name, value)
    if keyframes is not None and any(track.name == "surface" for track in keyframes.tracks):
        # keys change the surface: a parameter the first frame's surface does not read may be read later
        setattr(options, GIVEN, {k: v for k, v in given(options).items() if k not in PARAMETERS})
    if options.surface is None and options.formula is None and options.from_png is None:
        options.surface = DEFAULT_SURFACE  # (--formula names its own surface)
    scene, camera = scene_and_camera(options)
    return scene.replace(**rest_scene), camera.replace(**rest_camera)


def build_animation(args: argparse.Namespace, default_frames: int = DEFAULT_FRAMES) -> tuple[Animation, float]:
    """The animation and its frame rate from the command line; raises on any bad input."""
    keyframes = load_keyframes(args.keyframes) if args.keyframes is not None else None
    scene, camera = _base(args, keyframes)
    surface_keyed = keyframes is not None and any(track.name == "surface" for track in keyframes.tracks)
    sweeps = _sweeps(args, None if surface_keyed else scene)
    orbit = 0.0 if args.orbit is None else float(args.orbit)
    if not math.isfinite(orbit):
        raise ParameterError("orbit", f"{args.orbit} is not a finite number of degrees")
    tracks = keyframes.tracks if keyframes is not None else ()
    keyed = {track.name for track in tracks}
    for sweep in sweeps:
        if sweep.name in keyed:
            raise UsageError(f"--param: {sweep.name} is animated both by --param and by the keys of {args.keyframes}")
    if orbit and ORBIT in keyed:
        raise UsageError(f"--orbit: the keys of {args.keyframes} already set orbit")
    if "surface" not in keyed:
        for sweep in sweeps:
            if sweep.name in PARAMETERS and sweep.name not in scene.family.parameters:
                raise UsageError(f"--param: the {scene.surface} surface does not read {sweep.name}; "
                                 f"it reads {', '.join(scene.family.parameters)}")
    if not sweeps and not orbit and not tracks:
        if keyframes is not None:  # the default sweep is for a command line that names nothing to animate
            raise UsageError(f"--keyframes: {args.keyframes} has no keys, so nothing is animated; give [[key]] tables "
                             "with frame numbers, or --param NAME --from A --to B, or --orbit DEGREES")
        name, start, stop = DEFAULT_SWEEP
        if scene.surface != DEFAULT_SURFACE:
            raise UsageError(f"nothing to animate on the {scene.surface} surface: give --param NAME --from A --to B, "
                             "--orbit DEGREES or --keyframes FILE (the default sweep is the overshoot h of triple-cos)")
        if args.h is not None:
            raise UsageError(f"--h: the default sweep moves h from {start:g} to {stop:g}; "
                             "to choose, give --param h --from A --to B")
        sweeps = (Sweep(name, start, stop),)
    frames = args.frames or (keyframes.frames if keyframes else None)
    if frames is None:
        frames = keyframes.last_frame + 1 if keyframes is not None and tracks else default_frames
    fps = args.fps or (keyframes.fps if keyframes else None) or DEFAULT_FPS
    if not (math.isfinite(fps) and 0 < fps <= MAX_FPS):
        raise ParameterError("fps", f"{fps:g} is outside (0, {MAX_FPS:g}]")
    easing = args.ease or (keyframes.ease if keyframes else None) or "linear"
    section = parse_section(args.section)
    if section is None and any(sweep.name == SECTION for sweep in sweeps):
        raise UsageError("--param section: give the plane to move with --section PLANE (e.g. z=0 or 1,1,1@0)")
    animation = Animation(scene, camera, frames, sweeps, orbit, tracks, easing, args.pingpong, section)
    keyed_view = keyframes is not None and bool({"eye", "target"} & (set(keyframes.camera) | keyed))
    if args.from_png is None and args.eye is None and args.target is None and not keyed_view:
        # No viewpoint given: the default direction, framed to what every frame draws.
        width, height = args.size or DEFAULT_SIZE
        animation = dataclasses.replace(animation, camera=kept_far(args, frame_animation(animation, width / height)))
    return animation, fps



def check_frames(animation: Animation, span: tuple[int, int]) -> None:
    """Every frame of ``span`` must be drawable before anything is drawn; frames outside it are
    not built at all (a piece of a long sweep costs only its own frames)."""
    for index in range(*span):
        animation.frame(index)


def run(args: argparse.Namespace) -> int:
    """Run ``raymarch animate`` with parsed options."""
    if args.stitch is not None:
        return run_stitch(args)
    check_settings(args)
    if args.egl_device is not None and args.backend == "osmesa":
        raise UsageError(f"--egl-device {args.egl_device} picks an EGL device; it does not go with --backend osmesa")
    check_requirements(args, output=BENCH if args.bench else output_kind(args.output or DEFAULT_OUTPUT))
    if args.bench:
        animation, fps = build_animation(args, default_frames=BENCH_FRAMES)
        return run_bench(animation, fps, args.size, tracing=tracing_from(args), backend=args.backend, ssaa=args.ssaa,
                         encoding=encoding_from(args), repeat=args.repeat, device=args.egl_device)
    chunk = chunk_from(args)
    animation, fps = build_animation(args)
    tracing = tracing_from(args)
    span = chunk.span(animation.frames) if chunk is not None else parse_range(args.range, animation.frames)
    if span[0] >= span[1]:  # more chunks than frames: this one has none
        if not args.quiet:
            print(f"chunk {chunk.index} of {chunk.count} has no frames of the {animation.frames}; nothing to do")  # type: ignore[union-attr]
        return 0
    if chunk is not None and span != (0, animation.frames) and output_kind(args.output or DEFAULT_OUTPUT) != FOLDER:
        raise UsageError(f"chunk {chunk.index} of {chunk.count} (from {chunk.source}) renders frames {span[0]}..{span[1] - 1} "
                         f"of {animation.frames}, which one file cannot hold alone; give -o FOLDER for PNG frames "
                         "(every chunk the same folder), then --stitch FOLDER -o FILE")
    check_frames(animation, span)
    width, height = args.size or DEFAULT_SIZE
    return render_animation(animation, fps, args.output or DEFAULT_OUTPUT, (width, height),
                            tracing=tracing, backend=args.backend, ssaa=args.ssaa, span=span,
                            overwrite=args.overwrite, encoding=encoding_from(args), quiet=args.quiet,
                            inputs=inputs_of(args, animation.scene),
                            device=args.egl_device)


#: The options ``--stitch`` reads; any other given beside it is refused (the frames are drawn).
STITCH_READS = frozenset({"stitch", "output", "fps", "range", "compress_level", "quality", "crf", "threads", "queue",
                          "quiet"})


def run_stitch(args: argparse.Namespace) -> int:
    """``--stitch FOLDER -o FILE``: join complete PNG frames into one GIF, WebP, APNG or MP4."""
    extra = [option for dest, option in given(args).items() if dest not in STITCH_READS]
    if extra:
        raise UsageError(f"--stitch joins frames already drawn; {extra[0]} does not apply to it")
    check_settings(args)
    check_requirements(args, output=output_kind(args.output) if args.output else None)
    return stitch(args.stitch, args.output, fps=args.fps, frame_range=args.range, encoding=encoding_from(args),
                  quiet=args.quiet)
