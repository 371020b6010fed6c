"""Running an animation: frames rendered on this thread, written through the pipeline.

:func:`render_animation` draws the frames of an :class:`~raymarch.model.animation.Animation`
(or the piece of it in a range) into a folder of PNGs or one file, resuming what a folder
already holds; :func:`stitch` joins a folder of finished frames into one file.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import math
import os
import signal
import sys
import tempfile
import time
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Iterator, Sequence

import numpy as np
from PIL import Image

from ..gl.renderer import Renderer
from ..gl.sections import SectionRenderer
from ..io import textures
from ..io.encoders import (
    APNG,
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
    Sink,
    WebpSink,
    frame_name,
    frame_record,
    output_kind,
    read_frame_text,
)
from ..io.files import OutputError, check_input, check_writable, open_input
from ..io.metadata import stored_settings
from ..io.pipeline import deliver
from ..io.png import SIGNATURE, read_text_chunks
from ..io.textures import BUILTIN
from ..io.video import DEFAULT_CRF, Mp4Sink, check_video_support
from ..model.animation import DEFAULT_FPS, MAX_FPS, MIN_FPS, Animation, Frame, parse_range
from ..model.errors import ParameterError, UsageError
from ..model.planes import matching_curve
from ..model.tracing import Tracing

DEFAULT_COMPRESS_LEVEL = 1     # PNG frames: zlib level 1 takes a third of the time of 6, for ~40% more bytes


@dataclass(frozen=True)
class Encoding:
    """How frames are encoded and how many threads do it (``None``: the pipeline's defaults)."""

    compress_level: int = DEFAULT_COMPRESS_LEVEL
    quality: int = DEFAULT_WEBP_QUALITY
    crf: int = DEFAULT_CRF
    threads: int | None = None
    queue: int | None = None


def rendered(renderer: Renderer, animation: Animation, indices: Iterable[int], size: tuple[int, int],
             ssaa: int = 1) -> Iterator[tuple[Frame, np.ndarray]]:
    """Frames ``indices`` of ``animation``, rendered lazily, one at a time; a frame with a section
    plane is the cut view, :meth:`raymarch.gl.sections.SectionRenderer.cut` (with the paper's
    matching curve where there is one), on the renderer's context and tracing."""
    sections: SectionRenderer | None = None
    try:
        for index in indices:
            frame = animation.frame(index)
            scene, camera, plane = frame.scene, frame.camera, frame.section
            assert scene is not None and camera is not None
            if plane is None:
                yield frame, renderer.render(scene, camera, size, "color", ssaa)
                continue
            if sections is None:
                sections = SectionRenderer(renderer.ctx)
            yield frame, sections.cut(scene, camera, plane, size, matching_curve(scene, plane), ssaa=ssaa,
                                      tracing=renderer.tracing)
    finally:
        if sections is not None:
            sections.release()


def make_sink(kind: str, path: Path, fps: float, frames: int, encoding: Encoding, *, ssaa: int = 1,
              tracing: Tracing | None = None, renderer_name: str = "", text: dict[str, str] | None = None) -> Sink:
    """The sink that writes ``kind`` (FOLDER, GIF, WEBP, APNG or MP4) to ``path``."""
    if kind == FOLDER:
        return FolderSink(path, fps, frames, ssaa=ssaa, tracing=tracing, renderer_name=renderer_name,
                          compress_level=encoding.compress_level)
    if kind == GIF:
        return GifSink(path, fps)
    if kind == WEBP:
        return WebpSink(path, fps, quality=encoding.quality)
    if kind == APNG:
        return ApngSink(path, fps, compress_level=encoding.compress_level, text=text)
    return Mp4Sink(path, fps, crf=encoding.crf)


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
    """A tqdm bar on stderr, shown only on a terminal and when not ``quiet``."""
    from tqdm import tqdm

    disable = quiet or not (hasattr(sys.stderr, "isatty") and sys.stderr.isatty())
    return tqdm(total=total, unit="frame", desc=description, disable=disable, file=sys.stderr, dynamic_ncols=True)


def check_output(kind: str, out: Path, fps: float, inputs: Iterable[Any] = ()) -> None:
    """Fail before any work when ``out`` cannot take ``kind`` at ``fps``, or is one of ``inputs``."""
    if not (math.isfinite(fps) and MIN_FPS <= fps <= MAX_FPS):
        raise ParameterError("fps", f"{fps:g} is outside [{MIN_FPS:g}, {MAX_FPS:g}] frames per second")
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
            check_writable(out, inputs=inputs)  # its parent exists and takes files
        return
    check_writable(out, inputs=inputs)
    if kind == MP4:
        check_video_support()
    if kind == GIF and fps > TICKS[GIF]:
        raise ParameterError("fps", f"{fps:g} is too fast for GIF, whose delays are whole 1/100 s; at most 100")


# -- resume -------------------------------------------------------------------------------------
def _expected(frame: Frame, total: int, size: tuple[int, int], ssaa: int, tracing: Tracing) -> dict[str, Any]:
    expected = {"scene": frame.scene.to_dict(), "camera": frame.camera.to_dict(),  # type: ignore[union-attr]
                "animation": frame_record(frame.index, total, size, ssaa, tracing)}
    # A cut view keeps its plane in the frame's render settings; a whole scene has none there.
    expected["render"] = {"section": None if frame.section is None else frame.section.spec()}
    return json.loads(json.dumps(expected, sort_keys=True))  # as stored: lists, not tuples


def _difference(stored: dict[str, Any], expected: dict[str, Any]) -> str | None:
    for part in ("scene", "camera", "animation", "render"):
        have, want = stored.get(part) or {}, expected[part]
        for key, value in want.items():
            if have.get(key) != value:
                return f"{key} {have.get(key)!r} there, {value!r} here"
    return None


def _header_text(path: Path) -> dict[str, str]:
    """The raymarch text chunks at the head of a PNG; {} for a file that is not a PNG, carries
    none, or is cut short inside them."""
    try:
        with open_input(path, "-o") as handle:
            return read_text_chunks(handle, lambda key: key.startswith("raymarch:"))
    except (ValueError, OSError):
        return {}


def _written_by_raymarch(path: Path) -> bool:
    """Whether ``path`` starts as raymarch writes frames: the PNG signature, the header chunk,
    then a text chunk whose keyword is a raymarch one (true also of a frame cut short later)."""
    try:
        with open_input(path, "-o") as handle:
            head = handle.read(8 + 25 + 8 + 16)
    except OSError:
        return False
    if len(head) < 8 + 25 + 8 or head[:8] != SIGNATURE or head[12:16] != b"IHDR":
        return False
    kind, keyword = head[37:41], head[41:].split(b"\0", 1)[0]
    return kind in (b"tEXt", b"zTXt", b"iTXt") and keyword.startswith(b"raymarch:")


def scan_folder(folder: Path, animation: Animation, indices: Iterable[int], size: tuple[int, int], ssaa: int,
                tracing: Tracing, overwrite: bool) -> tuple[set[int], int]:
    """Frames of ``indices`` already complete in ``folder`` (resume), and how many of this
    animation's frames were cut short and will be drawn again. A file in the frame's place that
    is not a frame of this animation is never touched: one that is no raymarch frame at all is
    an error, and so is a frame of some other animation (unless ``overwrite``)."""
    done: set[int] = set()
    damaged = 0
    if not folder.is_dir():
        return done, damaged
    for index in indices:
        path = folder / frame_name(index, animation.frames)
        if not os.path.lexists(path):
            continue
        if path.is_symlink() or not path.is_file():
            raise OutputError("-o", f"{path} is in the place of frame {index} but is not a regular file; "
                                    "raymarch leaves it alone: move it away or use another folder")
        if not _written_by_raymarch(path):
            raise OutputError("-o", f"{path} is in the place of frame {index} but is no raymarch frame; "
                                    "raymarch leaves it alone: move it away or use another folder")
        stored = stored_settings(_header_text(path))
        if not stored:
            damaged += 1  # a raymarch frame cut short inside its metadata: drawn again
            continue
        difference = _difference(stored, _expected(animation.frame(index), animation.frames, size, ssaa, tracing))
        if difference and not overwrite:
            raise OutputError("-o", f"{path} belongs to another animation ({difference}); "
                                    "use another folder, or --overwrite to draw its frames again")
        if difference or overwrite:
            continue
        if read_frame_text(path) is None:
            damaged += 1  # this animation's frame, cut short: drawn again
            continue
        done.add(index)
    return done, damaged


@contextmanager
def folder_lock(folder: Path, animation_key: str) -> Iterator[None]:
    """Hold ``folder`` for one animation while frames are written: runs of the same animation
    (pieces of one sweep, in several processes) share it; a run of another animation is refused
    with one line. The locks are flock(2) locks, on the folder itself (held only while runs are
    counted) and on a hidden file per animation that the last run of it removes, so a killed
    run holds nothing and a finished one leaves nothing behind."""
    mine = folder / f".raymarch.run.{animation_key}"
    gate = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(gate, fcntl.LOCK_EX)
        try:
            for other in folder.glob(".raymarch.run.*"):
                if other.name == mine.name:
                    continue
                with open(other, "a+") as handle:
                    try:
                        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    except BlockingIOError:
                        raise OutputError("-o", f"{folder} is being written by another animation right now; "
                                                "wait for it to finish or use another folder") from None
                other.unlink(missing_ok=True)  # held by no one: a killed run's
            held = open(mine, "a+")
            fcntl.flock(held, fcntl.LOCK_SH)
        finally:
            fcntl.flock(gate, fcntl.LOCK_UN)
        try:
            yield
        finally:
            fcntl.flock(gate, fcntl.LOCK_EX)
            try:
                fcntl.flock(held, fcntl.LOCK_UN)
                try:
                    fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    mine.unlink(missing_ok=True)  # the last run of this animation
                except BlockingIOError:
                    pass
                held.close()
            finally:
                fcntl.flock(gate, fcntl.LOCK_UN)
    finally:
        os.close(gate)


def animation_key(animation: Animation, size: tuple[int, int], ssaa: int, tracing: Tracing) -> str:
    """A short name for what makes an animation's frames: its frames' scenes and cameras at the
    ends and the middle, its length, size, supersampling and tracing."""
    picks = sorted({0, animation.frames // 2, animation.frames - 1})
    record = [_expected(animation.frame(k), animation.frames, size, ssaa, tracing) for k in picks]
    return hashlib.sha256(json.dumps(record, sort_keys=True).encode()).hexdigest()[:16]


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


# -- rendering ----------------------------------------------------------------------------------
def render_animation(animation: Animation, fps: float, target: str, size: tuple[int, int], *, tracing: Tracing,
                     backend: str = "auto", ssaa: int = 1, span: tuple[int, int] | None = None,
                     overwrite: bool = False, encoding: Encoding = Encoding(), quiet: bool = False,
                     inputs: Iterable[Any] = (), device: int | None = None) -> int:
    """Render frames ``span`` (START, STOP; all by default) of ``animation`` into ``target``: a
    folder of PNG frames (resuming what it holds) or one file, never one of ``inputs`` (paths, or
    (option, path) pairs, the command read), on the EGL ``device`` if given. Prints a summary
    unless ``quiet``."""
    start, stop = span or (0, animation.frames)
    kind = output_kind(target)
    out = Path(target)
    ends = [animation.frame(start).scene, animation.frame(stop - 1).scene]
    textures_used = {scene.texture: scene.texture_kind for scene in ends if scene is not None and scene.texture is not None}
    check_output(kind, out, fps, inputs=[*inputs, *(("--texture", path) for path in textures_used if path not in BUILTIN)])
    for texture, texture_kind in textures_used.items():  # a bad image fails before any output exists
        textures.resolve(texture, texture_kind)
    wanted = range(start, stop)
    done, damaged = scan_folder(out, animation, wanted, size, ssaa, tracing, overwrite) if kind == FOLDER else (set(), 0)
    todo = [k for k in wanted if k not in done]
    started = time.perf_counter()
    with Renderer(backend=backend, tracing=tracing, device=device) as renderer:
        size = renderer.check_size(size)
        if kind == FOLDER:
            remove_stale_temporaries(out, wanted, animation.frames)
        if not todo:
            if not quiet:
                print(f"{out.resolve()}: all {len(wanted)} frames ({start}..{stop - 1} of {animation.frames}) are there already")
            return 0
        if kind == FOLDER:
            out.mkdir(exist_ok=True)
        lock = folder_lock(out, animation_key(animation, size, ssaa, tracing)) if kind == FOLDER else nullcontext()
        text = {"Software": "raymarch", "raymarch:animation": animation.describe()}
        with lock:
            sink = make_sink(kind, out, fps, animation.frames, encoding, ssaa=ssaa, tracing=tracing,
                             renderer_name=renderer.renderer_name, text=text)
            bar = progress_bar(len(todo), quiet, out.name)
            try:
                with terminate_as_interrupt():
                    deliver(sink, size, todo, rendered(renderer, animation, todo, size, ssaa),
                            threads=encoding.threads, depth=encoding.queue, progress=bar)
            finally:
                bar.close()
        name = renderer.renderer_name
    elapsed = time.perf_counter() - started
    if not quiet:
        rate = len(todo) / elapsed if elapsed > 0 else float("inf")
        piece = "" if (start, stop) == (0, animation.frames) else f", frames {start}..{stop - 1} of {animation.frames}"
        kept = f", {len(done)} already there" if done else ""
        redone = f", {damaged} damaged drawn again" if damaged else ""
        what = f"{len(todo)} frames to {out.resolve()} (" if kind == FOLDER else f"{out.resolve()} ({len(todo)} frames "
        print(f"wrote {what}{size[0]}x{size[1]} at {fps:g} fps{piece}{kept}{redone}; "
              f"{elapsed:.1f} s, {rate:.1f} frames/s on {name})")
    return 0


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


def stitch(folder: Path, target: str | None, *, fps: float | None = None, frame_range: str | None = None,
           encoding: Encoding = Encoding(), quiet: bool = False) -> int:
    """Join the complete PNG frames in ``folder`` (those of ``frame_range``, all by default) into
    one GIF, WebP, APNG or MP4 file ``target``; ``fps`` defaults to the frames' own."""
    if not folder.is_dir():
        raise UsageError(f"--stitch: {folder} is not a folder")
    if not target:
        raise UsageError("--stitch: give the file to write with -o FILE.gif, .webp, .png (APNG) or .mp4")
    kind = output_kind(target)
    out = Path(target)
    if kind == FOLDER:
        raise UsageError(f"--stitch: -o {target} is a folder; give FILE.gif, .webp, .png (APNG) or .mp4")
    found = {int(m.group(1)): folder / m.group(0) for m in map(FRAME_PATTERN.match, os.listdir(folder)) if m}
    for path in found.values():
        check_input(path, "--stitch")  # a FIFO or a device among the frames is never opened
    if not found:
        raise UsageError(f"--stitch: {folder} holds no frame_NNNNN.png frames")
    first_text = _header_text(found[min(found)])
    settings = stored_settings(first_text).get("render", {}) if first_text else {}
    total = int(settings.get("frames", max(found) + 1))
    start, stop = parse_range(frame_range, total)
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
        raise UsageError(f"--stitch: frames differ in size ({found[ka].name} is {a[0]}x{a[1]}, "
                         f"{found[kb].name} is {b[0]}x{b[1]})")
    size = next(iter(sizes))
    fps = fps or float(settings.get("fps", DEFAULT_FPS))
    check_output(kind, out, fps, inputs=[("--stitch", found[k]) for k in sorted(found)])

    def frames() -> Iterator[tuple[Frame, np.ndarray]]:
        for k in indices:
            with Image.open(found[k]) as image:
                yield Frame(k, None, None), np.asarray(image.convert("RGB"))

    started = time.perf_counter()
    text = {"Software": "raymarch", "raymarch:animation": f"stitched from {folder.name}"}
    sink = make_sink(kind, out, fps, total, encoding, text=text)
    bar = progress_bar(len(indices), quiet, out.name)
    try:
        with terminate_as_interrupt():
            deliver(sink, size, indices, frames(), threads=encoding.threads, depth=encoding.queue, progress=bar)
    finally:
        bar.close()
    if not quiet:
        print(f"wrote {out.resolve()} ({len(indices)} frames {size[0]}x{size[1]} at {fps:g} fps from {folder}; "
              f"{time.perf_counter() - started:.1f} s)")
    return 0
