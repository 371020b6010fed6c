"""``raymarch animate``: parameter sweeps, camera orbits and keyframes, as PNG frames or a video.

Frame k of an animation of N frames is a pure function of k and N (:meth:`Animation.frame`),
so any piece of a sweep (``--range START:STOP``) renders the same pixels as the whole run, a
folder of frames can be filled by several processes or machines, and an interrupted run can be
finished by running it again.

Frames are rendered on the main thread (the GL context is not thread-safe); PNG compression,
GIF quantisation and video encoding run in worker threads behind a bounded queue, so the next
frame renders while the last ones are written and memory stays flat however long the run.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import queue
import re
import signal
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Iterator, Sequence

import numpy as np

from ..gl.renderer import MAX_SSAA, Renderer, check_ssaa
from ..io.encoders import (
    APNG,
    DEFAULT_CRF,
    DEFAULT_WEBP_QUALITY,
    FOLDER,
    FRAME_PATTERN,
    GIF,
    MP4,
    TICKS,
    WEBP,
    ApngSink,
    FolderSink,
    GifSink,
    Mp4Sink,
    Sink,
    WebpSink,
    check_video_support,
    frame_name,
    frame_record,
    output_kind,
    read_frame_text,
    stored_settings,
)
from ..io.output import OutputError, check_writable
from ..model.camera import Camera
from ..model.errors import ParameterError
from ..model.keyframes import CAMERA_NAMES, EASINGS, ORBIT, SCENE_NAMES, Keyframes, KeyTrack, ease, lerp
from ..model.keyframes import load as load_keyframes
from ..model.scene import Scene
from ..model.surfaces import PARAMETERS
from ..model.tracing import Tracing

#: The paper's Figure 9: the overshoot h of the triple cos surface (s = 1, r = pi) from 0 to 4.
DEFAULT_SWEEP = ("h", 0.0, 4.0)
DEFAULT_SURFACE = "triple-cos"
DEFAULT_FRAMES = 101           # h in steps of 0.04; frame 25 is h = 1, the sham Schwarz surface
DEFAULT_FPS = 25.0             # 4 s; GIF delays are whole 1/100 s, so 25 fps is exact there
DEFAULT_SIZE = (512, 512)
DEFAULT_OUTPUT = "raymarch.gif"
DEFAULT_COMPRESS_LEVEL = 1     # PNG frames: zlib level 1 takes a third of the time of 6, for ~40% more bytes
BENCH_FRAMES = 120
BENCH_SIZE = (512, 512)
MAX_FPS = 1000.0

#: Names ``--param`` can sweep: the surface parameters, the fog, and the camera's fov and far.
SWEEPABLE = (*PARAMETERS, "fog", "fov", "far")


def default_threads() -> int:
    """Encoder threads: the renderer (llvmpipe, or the GPU's driver) keeps a core busy."""
    return max(1, min(4, (os.cpu_count() or 2) - 1))


# -- what each frame shows ----------------------------------------------------------------------
@dataclass(frozen=True)
class Frame:
    index: int
    scene: Scene | None
    camera: Camera | None


@dataclass(frozen=True)
class Sweep:
    """``--param NAME --from START --to STOP``."""

    name: str
    start: float
    stop: float

    def value(self, t: float) -> float:
        return lerp(self.start, self.stop, t)


def orbit_camera(camera: Camera, degrees: float) -> Camera:
    """The camera turned by ``degrees`` around its target, about its up direction (right-handed:
    positive is anticlockwise seen from above)."""
    if degrees == 0.0:
        return camera
    axis = np.asarray(camera.up, dtype=np.float64)
    axis /= np.linalg.norm(axis)
    target = np.asarray(camera.target, dtype=np.float64)
    offset = np.asarray(camera.eye, dtype=np.float64) - target
    angle = math.radians(degrees)
    cos, sin = math.cos(angle), math.sin(angle)
    turned = offset * cos + np.cross(axis, offset) * sin + axis * float(axis @ offset) * (1.0 - cos)
    return camera.replace(eye=tuple(float(x) for x in target + turned))


@dataclass(frozen=True)
class Animation:
    """N frames from a base scene and camera, with sweeps, an orbit and keyframe tracks.

    The sweeps and a partial orbit follow ``ease(phase)``, where the phase of frame k is
    k/(N-1) (so the first and last frames are the ends of the sweep), or with ``pingpong``
    1 - |1 - 2k/N| (there and back, looping with no frame repeated). A whole number of turns
    of orbit is spread evenly, frame k at ``orbit * k / N``, so the loop is seamless. Keyframe
    tracks are read at the time ``phase * (N - 1)``, in frames.
    """

    scene: Scene
    camera: Camera
    frames: int
    sweeps: tuple[Sweep, ...] = ()
    orbit: float = 0.0
    keys: tuple[KeyTrack, ...] = ()
    ease: str = "linear"
    pingpong: bool = False

    def phase(self, index: int) -> float:
        n = self.frames
        if n <= 1:
            return 0.0
        if self.pingpong:
            return 1.0 - abs(1.0 - 2.0 * index / n)
        return index / (n - 1)

    def orbit_angle(self, index: int) -> float:
        if self.orbit == 0.0:
            return 0.0
        if self.orbit % 360.0 == 0.0:
            return self.orbit * index / self.frames
        return self.orbit * ease(self.ease, self.phase(index))

    def values(self, index: int) -> dict[str, Any]:
        """What the animation sets in frame ``index``, by name (``orbit`` in degrees)."""
        if not 0 <= index < self.frames:
            raise IndexError(f"frame {index} is outside 0..{self.frames - 1}")
        phase = self.phase(index)
        time_ = phase * (self.frames - 1)
        values: dict[str, Any] = {}
        for track in self.keys:
            values[track.name] = track.value(time_, self.ease)
        t = ease(self.ease, phase)
        for sweep in self.sweeps:
            values[sweep.name] = sweep.value(t)
        if self.orbit:
            values[ORBIT] = values.get(ORBIT, 0.0) + self.orbit_angle(index)
        return values

    def frame(self, index: int) -> Frame:
        values = self.values(index)
        try:
            scene = self.scene.replace(**{k: v for k, v in values.items() if k in SCENE_NAMES})
            camera = self.camera.replace(**{k: v for k, v in values.items() if k in CAMERA_NAMES})
            camera = orbit_camera(camera, values.get(ORBIT, 0.0))
        except ParameterError as error:
            raise ParameterError(error.option, f"{error.detail} at frame {index} of {self.frames}") from None
        return Frame(index, scene, camera)

    def describe(self) -> str:
        parts = [f"{s.name} {s.start:g} -> {s.stop:g}" for s in self.sweeps]
        if self.orbit:
            parts.append(f"orbit {self.orbit:g} deg")
        parts += [f"{t.name} keyed" for t in self.keys]
        if self.pingpong:
            parts.append("ping-pong")
        if self.ease != "linear":
            parts.append(f"{self.ease} easing")
        return f"{self.scene.surface}: " + ", ".join(parts)


def parse_range(text: str | None, frames: int) -> tuple[int, int]:
    """``START:STOP`` (either may be left out) as 0 <= START < STOP <= frames."""
    if text is None:
        return 0, frames
    match = re.fullmatch(r"\s*(\d*)\s*:\s*(\d*)\s*", text)
    if match:
        start = int(match.group(1)) if match.group(1) else 0
        stop = int(match.group(2)) if match.group(2) else frames
        if 0 <= start < stop <= frames:
            return start, stop
    from ..model.errors import UsageError

    raise UsageError(f"--range: {text!r} is not START:STOP with 0 <= START < STOP <= {frames} (the number of frames)")


# -- the pipeline -------------------------------------------------------------------------------
class Pipeline:
    """Hands frames to a sink: ``prepare`` in a pool of worker threads, ``write`` in frame order
    on one writer thread. At most ``depth`` frames wait between the renderer and the writer."""

    def __init__(self, sink: Sink, threads: int, depth: int, progress: Any = None) -> None:
        self.sink = sink
        self.progress = progress
        self.pool = ThreadPoolExecutor(max_workers=max(1, threads), thread_name_prefix="raymarch-encode")
        self.pending: queue.Queue = queue.Queue(maxsize=max(1, depth))
        self.failure: BaseException | None = None
        self.stopping = threading.Event()
        self.written = 0
        self.writer = threading.Thread(target=self._drain, name="raymarch-writer", daemon=True)
        self.writer.start()

    def submit(self, frame: Frame, rgb: np.ndarray) -> None:
        self._check()
        self._put((frame.index, self.pool.submit(self.sink.prepare, frame, rgb)))

    def _put(self, item: Any) -> None:
        while True:
            self._check()
            try:
                self.pending.put(item, timeout=0.05)
                return
            except queue.Full:
                continue

    def _check(self) -> None:
        if self.failure is not None:
            raise self.failure

    def _drain(self) -> None:
        while True:
            item = self.pending.get()
            if item is None:
                return
            index, future = item
            if self.failure is not None or self.stopping.is_set():
                future.cancel()
                continue
            try:
                self.sink.write(index, future.result())
            except BaseException as error:  # handed to the main thread
                self.failure = error
                continue
            self.written += 1
            if self.progress is not None:
                self.progress.update(1)

    def close(self) -> None:
        """Every frame has been submitted: wait until the last one is written."""
        self._put(None)
        self.writer.join()
        self.pool.shutdown(wait=True)
        self._check()

    def abort(self, flush: bool = False) -> None:
        """Stop. With ``flush`` the frames already rendered are still written (a folder keeps
        them on Ctrl-C); otherwise what has not been written yet is dropped."""
        if not flush:
            self.stopping.set()
        while self.writer.is_alive():  # the writer cancels what is left, making room
            try:
                self.pending.put(None, timeout=0.05)
                break
            except queue.Full:
                continue
        self.writer.join(timeout=60)
        self.pool.shutdown(wait=True, cancel_futures=True)


def deliver(sink: Sink, size: tuple[int, int], indices: Sequence[int], frames: Iterable[tuple[Frame, np.ndarray]], *,
            threads: int | None = None, depth: int | None = None, progress: Any = None) -> Path:
    """Feed ``frames`` (made lazily, on this thread) through a :class:`Pipeline` into ``sink``."""
    threads = threads or default_threads()
    depth = depth or 2 * threads + 2
    try:
        sink.open(size, indices)
    except BaseException:
        sink.abort()
        raise
    pipeline = Pipeline(sink, threads, depth, progress)
    try:
        for frame, rgb in frames:
            pipeline.submit(frame, rgb)
        pipeline.close()
        return sink.finish()
    except BaseException as error:
        pipeline.abort(flush=isinstance(error, KeyboardInterrupt) and sink.kind == FOLDER)
        sink.abort()
        raise


def rendered(renderer: Renderer, animation: Animation, indices: Iterable[int], size: tuple[int, int],
             ssaa: int = 1) -> Iterator[tuple[Frame, np.ndarray]]:
    for index in indices:
        frame = animation.frame(index)
        yield frame, renderer.render(frame.scene, frame.camera, size, "color", ssaa)  # type: ignore[arg-type]


def make_sink(kind: str, path: Path, fps: float, frames: int, args: argparse.Namespace, *,
              tracing: Tracing | None = None, renderer_name: str = "", text: dict[str, str] | None = None) -> Sink:
    if kind == FOLDER:
        return FolderSink(path, fps, frames, ssaa=args.ssaa, tracing=tracing, renderer_name=renderer_name,
                          compress_level=args.compress_level)
    if kind == GIF:
        return GifSink(path, fps)
    if kind == WEBP:
        return WebpSink(path, fps, quality=args.quality)
    if kind == APNG:
        return ApngSink(path, fps, compress_level=args.compress_level, text=text)
    return Mp4Sink(path, fps, crf=args.crf)


@contextmanager
def terminate_as_interrupt() -> Iterator[None]:
    """Treat SIGTERM (a batch system cancelling the job, ``kill``) as Ctrl-C while frames are
    written, so that temporaries are removed and finished frames kept."""
    def interrupt(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    try:
        previous = signal.signal(signal.SIGTERM, interrupt)
    except (ValueError, OSError):  # not the main thread: leave signals alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def progress_bar(total: int, quiet: bool, description: str) -> Any:
    from tqdm import tqdm

    disable = quiet or not (hasattr(sys.stderr, "isatty") and sys.stderr.isatty())
    return tqdm(total=total, unit="frame", desc=description, disable=disable, file=sys.stderr, dynamic_ncols=True)


# -- the command --------------------------------------------------------------------------------
def register_command(subparsers: Any) -> None:
    from ..cli import options as cli

    parser = subparsers.add_parser(
        "animate", help="render a parameter sweep, orbit or keyframes as PNG frames, GIF, WebP, APNG or MP4",
        description="With no options: the overshoot sweep of the paper's Figure 9 (triple-cos, s = 1, r = pi, "
                    f"h from 0 to 4, one cell), {DEFAULT_FRAMES} frames at {DEFAULT_SIZE[0]}x{DEFAULT_SIZE[1]}, "
                    f"written to {DEFAULT_OUTPUT}.")
    cli.add_scene_options(parser)
    parser.set_defaults(size=None)  # None: the animation's own default size
    for action in parser._actions:  # say animate's own defaults
        if action.dest == "size":
            action.help = f"picture size (default {DEFAULT_SIZE[0]}x{DEFAULT_SIZE[1]})"
        elif action.dest == "surface":
            action.help = f"surface family (default {DEFAULT_SURFACE})"
    sweep = parser.add_argument_group("animation")
    sweep.add_argument("--param", action="append", metavar="NAME",
                       help=f"parameter to sweep, one of {', '.join(SWEEPABLE)}; repeat for several, each with its --from and --to")
    sweep.add_argument("--from", dest="sweep_from", action="append", type=cli.parse_real, metavar="A",
                       help="value of the --param at the first frame")
    sweep.add_argument("--to", dest="sweep_to", action="append", type=cli.parse_real, metavar="B",
                       help="value of the --param at the last frame")
    sweep.add_argument("--ease", choices=list(EASINGS), help="easing of sweeps, orbits and keys (default linear)")
    sweep.add_argument("--pingpong", action="store_true", help="go there and back, as a seamless loop")
    sweep.add_argument("--orbit", type=cli.parse_real, metavar="DEG",
                       help="turn the camera by DEG degrees around the target over the animation")
    sweep.add_argument("--keyframes", type=Path, metavar="FILE.toml", help="scene, camera and keys from a TOML file")
    sweep.add_argument("--frames", type=int, metavar="N", help=f"number of frames N (default {DEFAULT_FRAMES})")
    sweep.add_argument("--range", metavar="START:STOP", help="render only frames START..STOP-1 of the N")
    sweep.add_argument("--fps", type=cli.parse_real, help=f"frames per second (default {DEFAULT_FPS:g})")
    sweep.add_argument("--ssaa", type=int, default=1, metavar="N", help=f"N x N samples per pixel, 1..{MAX_SSAA}")
    out = parser.add_argument_group("output")
    out.add_argument("-o", "--output", metavar="OUT",
                     help=f"a folder of PNG frames, or FILE.gif, .webp, .png (APNG), .mp4 (default {DEFAULT_OUTPUT})")
    out.add_argument("--overwrite", action="store_true", help="re-render frames already in the output folder")
    out.add_argument("--stitch", type=Path, metavar="FOLDER", help="join the PNG frames in FOLDER into -o FILE; renders nothing")
    out.add_argument("--compress-level", type=int, default=DEFAULT_COMPRESS_LEVEL, metavar="0-9",
                     help=f"zlib level of PNG frames and APNG (default {DEFAULT_COMPRESS_LEVEL})")
    out.add_argument("--quality", type=int, default=DEFAULT_WEBP_QUALITY, metavar="1-100",
                     help=f"WebP quality (default {DEFAULT_WEBP_QUALITY})")
    out.add_argument("--crf", type=int, default=DEFAULT_CRF, metavar="0-51",
                     help=f"MP4 (libx264) constant rate factor, lower is better (default {DEFAULT_CRF})")
    out.add_argument("--threads", type=int, metavar="N", help=f"encoder threads (default {default_threads()} here)")
    out.add_argument("--queue", type=int, metavar="N", help="frames waiting to be written at most (default 2 x threads + 2)")
    out.add_argument("--bench", action="store_true",
                     help=f"time {BENCH_FRAMES} frames at {BENCH_SIZE[0]}x{BENCH_SIZE[1]}: render only, with PNG frames, with GIF")
    out.add_argument("--repeat", type=int, default=2, metavar="N", help="--bench: rounds of each mode, the best reported (default 2)")
    out.add_argument("-q", "--quiet", action="store_true", help="no progress bar, print nothing on success")
    parser.set_defaults(run=run)


def _check_settings(args: argparse.Namespace) -> None:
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
    if not 1 <= args.repeat <= 100:
        raise ParameterError("repeat", f"{args.repeat} is outside 1..100")
    if args.frames is not None and args.frames < 1:
        raise ParameterError("frames", f"{args.frames} is not at least 1")
    if args.fps is not None and not (math.isfinite(args.fps) and 0 < args.fps <= MAX_FPS):
        raise ParameterError("fps", f"{args.fps:g} is outside (0, {MAX_FPS:g}]")


def _sweeps(args: argparse.Namespace) -> tuple[Sweep, ...]:
    from ..model.errors import UsageError

    names = args.param or []
    starts, stops = args.sweep_from or [], args.sweep_to or []
    if not names and (starts or stops):
        raise UsageError("--from/--to: give the parameter to sweep with --param NAME")
    if not (len(names) == len(starts) == len(stops)):
        raise UsageError(f"--param: {len(names)} parameter(s) but {len(starts)} --from and {len(stops)} --to; "
                         "give each --param its own --from and --to")
    sweeps = []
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
                    PARAMETERS[name].check(value)
                except ParameterError as error:
                    raise ParameterError(option, error.detail) from None
        sweeps.append(Sweep(name, start, stop))
    return tuple(sweeps)


def _base(args: argparse.Namespace, keyframes: Keyframes | None) -> tuple[Scene, Camera]:
    """Scene and camera before animation: --from-png, under the keyframe file's [scene] and
    [camera], under the options given; the triple cos surface when nothing names one."""
    from ..cli import options as cli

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
    if options.surface is None and options.from_png is None:
        options.surface = DEFAULT_SURFACE
    scene, camera = cli.scene_and_camera(options)
    return scene.replace(**rest_scene), camera.replace(**rest_camera)


def build_animation(args: argparse.Namespace, default_frames: int = DEFAULT_FRAMES) -> tuple[Animation, float]:
    """The animation and its frame rate from the command line; raises on any bad input."""
    from ..model.errors import UsageError

    keyframes = load_keyframes(args.keyframes) if args.keyframes is not None else None
    scene, camera = _base(args, keyframes)
    sweeps = _sweeps(args)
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
        frames = keyframes.last_frame + 1 if tracks else default_frames
    fps = args.fps or (keyframes.fps if keyframes else None) or DEFAULT_FPS
    if not (math.isfinite(fps) and 0 < fps <= MAX_FPS):
        raise ParameterError("fps", f"{fps:g} is outside (0, {MAX_FPS:g}]")
    easing = args.ease or (keyframes.ease if keyframes else None) or "linear"
    animation = Animation(scene, camera, frames, sweeps, orbit, tracks, easing, args.pingpong)
    for index in range(frames):  # every frame must be drawable before anything is drawn
        animation.frame(index)
    return animation, fps


def _check_output(kind: str, out: Path, fps: float) -> None:
    if kind == FOLDER:
        if out.exists() and not out.is_dir():
            raise OutputError("-o", f"{out} is a file, not a folder (give FILE.gif, .webp, .png or .mp4 for a file)")
        if out.is_dir():
            try:
                with tempfile.TemporaryFile(dir=out):
                    pass
            except OSError as error:
                raise OutputError("-o", f"folder {out} is not writable ({error.strerror or error})") from None
        else:
            check_writable(out)  # its parent exists and takes files
        return
    check_writable(out)
    if kind == MP4:
        check_video_support()
    if kind == GIF and fps > TICKS[GIF]:
        raise ParameterError("fps", f"{fps:g} is too fast for GIF, whose delays are whole 1/100 s; at most 100")


def _expected(frame: Frame, total: int, size: tuple[int, int], ssaa: int, tracing: Tracing) -> dict[str, Any]:
    expected = {"scene": frame.scene.to_dict(), "camera": frame.camera.to_dict(),  # type: ignore[union-attr]
                "animation": frame_record(frame.index, total, size, ssaa, tracing)}
    return json.loads(json.dumps(expected, sort_keys=True))  # as stored: lists, not tuples


def _difference(stored: dict[str, Any], expected: dict[str, Any]) -> str | None:
    for part in ("scene", "camera", "animation"):
        have, want = stored.get(part) or {}, expected[part]
        for key, value in want.items():
            if have.get(key) != value:
                return f"{key} {have.get(key)!r} there, {value!r} here"
    return None


def scan_folder(folder: Path, animation: Animation, indices: Iterable[int], size: tuple[int, int], ssaa: int,
                tracing: Tracing, overwrite: bool) -> tuple[set[int], int]:
    """Frames of ``indices`` already complete in ``folder`` (resume), and how many damaged ones
    will be drawn again. A complete frame of some other animation is an error."""
    done: set[int] = set()
    damaged = 0
    if not folder.is_dir() or overwrite:
        return done, damaged
    for index in indices:
        path = folder / frame_name(index, animation.frames)
        if not path.exists():
            continue
        text = read_frame_text(path)
        stored = stored_settings(text) if text is not None else {}
        if not stored:
            damaged += 1
            continue
        difference = _difference(stored, _expected(animation.frame(index), animation.frames, size, ssaa, tracing))
        if difference:
            raise OutputError("-o", f"{path} belongs to another animation ({difference}); "
                                    "use another folder, or --overwrite to draw its frames again")
        done.add(index)
    return done, damaged


def remove_stale_temporaries(folder: Path, indices: Iterable[int], total: int) -> None:
    """Temporaries a killed run left for the frames of this run's range; those of other frames
    may belong to a process working on another range beside this one, and are left alone."""
    if not folder.is_dir():
        return
    mine = {frame_name(index, total) for index in indices}
    for path in folder.glob(".frame_*.png.*.tmp"):
        name = path.name[1:].split(".png.")[0] + ".png"
        if name in mine:
            try:
                path.unlink()
            except FileNotFoundError:
                pass


def run(args: argparse.Namespace) -> int:
    if args.stitch is not None:
        return run_stitch(args)
    _check_settings(args)
    if args.bench:
        return run_bench(args)
    animation, fps = build_animation(args)
    tracing = _tracing(args)
    start, stop = parse_range(args.range, animation.frames)
    target = args.output or DEFAULT_OUTPUT
    kind = output_kind(target)
    out = Path(target)
    _check_output(kind, out, fps)
    size = tuple(args.size or DEFAULT_SIZE)
    wanted = range(start, stop)
    done, damaged = scan_folder(out, animation, wanted, size, args.ssaa, tracing, args.overwrite) if kind == FOLDER else (set(), 0)
    todo = [k for k in wanted if k not in done]
    started = time.perf_counter()
    with Renderer(backend=args.backend, tracing=tracing) as renderer:
        size = renderer.check_size(size)
        if kind == FOLDER:
            remove_stale_temporaries(out, wanted, animation.frames)
        if not todo:
            if not args.quiet:
                print(f"{out.resolve()}: all {len(wanted)} frames ({start}..{stop - 1} of {animation.frames}) are there already")
            return 0
        if kind == FOLDER:
            out.mkdir(exist_ok=True)
        text = {"Software": "raymarch", "raymarch:animation": animation.describe()}
        sink = make_sink(kind, out, fps, animation.frames, args, tracing=tracing,
                         renderer_name=renderer.renderer_name, text=text)
        bar = progress_bar(len(todo), args.quiet, out.name)
        try:
            with terminate_as_interrupt():
                deliver(sink, size, todo, rendered(renderer, animation, todo, size, args.ssaa),
                        threads=args.threads, depth=args.queue, progress=bar)
        finally:
            bar.close()
        name = renderer.renderer_name
    elapsed = time.perf_counter() - started
    if not args.quiet:
        rate = len(todo) / elapsed if elapsed > 0 else float("inf")
        piece = "" if (start, stop) == (0, animation.frames) else f", frames {start}..{stop - 1} of {animation.frames}"
        kept = f", {len(done)} already there" if done else ""
        redone = f", {damaged} damaged drawn again" if damaged else ""
        what = f"{len(todo)} frames to {out.resolve()} (" if kind == FOLDER else f"{out.resolve()} ({len(todo)} frames "
        print(f"wrote {what}{size[0]}x{size[1]} at {fps:g} fps{piece}{kept}{redone}; "
              f"{elapsed:.1f} s, {rate:.1f} frames/s on {name})")
    return 0


def _tracing(args: argparse.Namespace) -> Tracing:
    from ..cli import options as cli

    return cli.tracing_from(args)


# -- stitch -------------------------------------------------------------------------------------
def _spans(indices: Sequence[int]) -> str:
    spans, first = [], None
    for i, k in enumerate(indices):
        if first is None:
            first = k
        if i + 1 == len(indices) or indices[i + 1] != k + 1:
            spans.append(f"{first}" if first == k else f"{first}..{k}")
            first = None
    return ", ".join(spans[:6]) + (", ..." if len(spans) > 6 else "")


def run_stitch(args: argparse.Namespace) -> int:
    """``--stitch FOLDER -o FILE``: join complete PNG frames into one GIF, WebP, APNG or MP4."""
    from PIL import Image

    from ..model.errors import UsageError

    given = [option for option, value in (("--param", args.param), ("--orbit", args.orbit), ("--keyframes", args.keyframes),
                                          ("--frames", args.frames), ("--pingpong", args.pingpong), ("--ease", args.ease),
                                          ("--bench", args.bench), ("--overwrite", args.overwrite)) if value]
    if given:
        raise UsageError(f"--stitch joins frames already drawn; {given[0]} does not apply to it")
    _check_settings(args)
    folder = args.stitch
    if not folder.is_dir():
        raise UsageError(f"--stitch: {folder} is not a folder")
    if not args.output:
        raise UsageError("--stitch: give the file to write with -o FILE.gif, .webp, .png (APNG) or .mp4")
    kind = output_kind(args.output)
    out = Path(args.output)
    if kind == FOLDER:
        raise UsageError(f"--stitch: -o {args.output} is a folder; give FILE.gif, .webp, .png (APNG) or .mp4")
    found = {int(m.group(1)): folder / m.group(0) for m in map(FRAME_PATTERN.match, os.listdir(folder)) if m}
    if not found:
        raise UsageError(f"--stitch: {folder} holds no frame_NNNNN.png frames")
    first_text = read_frame_text(found[min(found)]) or {}
    settings = stored_settings(first_text).get("render", {}) if first_text else {}
    total = int(settings.get("frames", max(found) + 1))
    start, stop = parse_range(args.range, total)
    indices = list(range(start, stop))
    missing = [k for k in indices if k not in found]
    if missing:
        raise UsageError(f"--stitch: {folder} lacks frame(s) {_spans(missing)} of {total}; "
                         f"draw them with the same raymarch animate command and --range, then stitch again")
    sizes: dict[tuple[int, int], int] = {}
    damaged = []
    for k in indices:
        if read_frame_text(found[k]) is None:
            damaged.append(k)
            continue
        with Image.open(found[k]) as image:
            sizes.setdefault(image.size, k)
    if damaged:
        raise UsageError(f"--stitch: frame(s) {_spans(damaged)} in {folder} are damaged; draw them again "
                         "(run the same raymarch animate command: it finishes what is missing)")
    if len(sizes) > 1:
        (a, ka), (b, kb) = list(sizes.items())[:2]
        raise UsageError(f"--stitch: frames differ in size ({found[ka].name} is {a[0]}x{a[1]}, {found[kb].name} is {b[0]}x{b[1]})")
    size = next(iter(sizes))
    fps = args.fps or float(settings.get("fps", DEFAULT_FPS))
    _check_output(kind, out, fps)

    def frames() -> Iterator[tuple[Frame, np.ndarray]]:
        for k in indices:
            with Image.open(found[k]) as image:
                yield Frame(k, None, None), np.asarray(image.convert("RGB"))

    started = time.perf_counter()
    text = {"Software": "raymarch", "raymarch:animation": f"stitched from {folder.name}"}
    sink = make_sink(kind, out, fps, total, args, text=text)
    bar = progress_bar(len(indices), args.quiet, out.name)
    try:
        with terminate_as_interrupt():
            deliver(sink, size, indices, frames(), threads=args.threads, depth=args.queue, progress=bar)
    finally:
        bar.close()
    if not args.quiet:
        print(f"wrote {out.resolve()} ({len(indices)} frames {size[0]}x{size[1]} at {fps:g} fps from {folder}; "
              f"{time.perf_counter() - started:.1f} s)")
    return 0


# -- bench --------------------------------------------------------------------------------------
def run_bench(args: argparse.Namespace) -> int:
    """Render-only time of a sweep, and its total time with PNG frames, with GIF (and MP4).

    The modes take turns, ``--repeat`` rounds of them, and each is reported by its fastest
    round: on a shared machine the slow rounds measure the neighbours, not raymarch."""
    animation, fps = build_animation(args, default_frames=BENCH_FRAMES)
    tracing = _tracing(args)
    indices = list(range(animation.frames))
    threads = args.threads or default_threads()
    depth = args.queue or 2 * threads + 2
    modes = [("render only", None), ("PNG frames", FOLDER), ("GIF", GIF)]
    try:
        check_video_support()
        modes.append(("MP4", MP4))
    except OutputError:
        pass
    times: dict[str, list[float]] = {label: [] for label, _ in modes}
    cpu: dict[str, list[float]] = {label: [] for label, _ in modes}
    written: dict[str, int] = {}
    with Renderer(backend=args.backend, tracing=tracing) as renderer:
        size = renderer.check_size(tuple(args.size or BENCH_SIZE))
        warm_up = sorted(set(indices[:: max(1, len(indices) // 8)]))
        for _ in rendered(renderer, animation, warm_up, size, args.ssaa):  # compile and warm up
            pass
        for _ in range(args.repeat):
            for label, kind in modes:
                with tempfile.TemporaryDirectory(prefix="raymarch-bench-") as scratch:
                    started, cpu_started = time.perf_counter(), time.process_time()
                    if kind is None:
                        for _ in rendered(renderer, animation, indices, size, args.ssaa):
                            pass
                    else:
                        path = Path(scratch) / ("frames" if kind == FOLDER else f"bench.{kind}")
                        if kind == FOLDER:
                            path.mkdir()
                        sink = make_sink(kind, path, fps, animation.frames, args, tracing=tracing,
                                         renderer_name=renderer.renderer_name)
                        deliver(sink, size, indices, rendered(renderer, animation, indices, size, args.ssaa),
                                threads=threads, depth=depth)
                    times[label].append(time.perf_counter() - started)
                    cpu[label].append(time.process_time() - cpu_started)
                    if kind is not None:
                        written[label] = (sum(p.stat().st_size for p in path.iterdir()) if kind == FOLDER
                                          else path.stat().st_size)
        name = renderer.renderer_name
    n = animation.frames
    base = min(times["render only"])
    print(f"raymarch animate --bench: {n} frames at {size[0]}x{size[1]}, {animation.describe()}, ssaa {args.ssaa}")
    print(f"machine: {name}, {os.cpu_count()} CPUs; {threads} encoder thread(s), queue {depth}, "
          f"PNG compress level {args.compress_level}; best of {args.repeat} round(s); "
          "CPU: this process, all its threads (not ffmpeg)")
    for label, _ in modes:
        best = min(times[label])
        line = f"  {label:<12} {best:8.2f} s  {n / best:6.1f} frames/s  CPU {min(cpu[label]):6.2f} s"
        if label != "render only":
            line += f"  {best / base:5.2f}x render only  {written[label] / 1e6:6.1f} MB"
        if args.repeat > 1:
            line += "  (rounds: " + ", ".join(f"{t:.2f}" for t in times[label]) + ")"
        print(line)
    return 0
