"""Running an animation: frames rendered on this thread, written through the pipeline.

:func:`render_animation` draws the frames of an :class:`~raymarch.model.animation.Animation`
(or the piece of it in a range) into a folder of PNGs or one file, resuming what a folder
already holds (:mod:`.stitch` joins a folder of finished frames into one file).
"""

from __future__ import annotations

import dataclasses
import fcntl
import hashlib
import json
import math
import os
import sys
import tempfile
import time
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Iterator

import numpy as np

from ..gl.renderer import Renderer
from ..gl.sections import SectionRenderer
from ..io import claims, textures
from ..io.encoders import (
    APNG,
    DEFAULT_WEBP_QUALITY,
    FOLDER,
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
from ..io.files import OutputError, check_writable, open_input
from ..io.interrupts import signals_interrupt
from ..io.metadata import stored_settings
from ..io.pipeline import deliver
from ..io.png import SIGNATURE, decoded_pixels, read_text_chunks
from ..io.textures import BUILTIN
from ..io.video import DEFAULT_CRF, Mp4Sink, check_video_support
from ..model.animation import DEFAULT_FPS, MAX_FPS, MIN_FPS, Animation, Frame
from ..model.errors import ParameterError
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
              tracing: Tracing | None = None, renderer_name: str = "", text: dict[str, str] | None = None,
              identity: str | None = None) -> Sink:
    """The sink that writes ``kind`` (FOLDER, GIF, WEBP, APNG or MP4) to ``path``; PNG frames
    record the animation's ``identity`` (:func:`animation_key`)."""
    if kind == FOLDER:
        return FolderSink(path, fps, frames, ssaa=ssaa, tracing=tracing, renderer_name=renderer_name,
                          compress_level=encoding.compress_level, identity=identity)
    if kind == GIF:
        return GifSink(path, fps)
    if kind == WEBP:
        return WebpSink(path, fps, quality=encoding.quality)
    if kind == APNG:
        return ApngSink(path, fps, compress_level=encoding.compress_level, text=text)
    return Mp4Sink(path, fps, crf=encoding.crf)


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
def animation_key(animation: Animation, size: tuple[int, int], ssaa: int, tracing: Tracing,
                  fps: float = DEFAULT_FPS) -> str:
    """The identity of an animation's frames: a hash of everything that makes them (the whole
    animation: base scene and camera, frame count, sweeps, orbit, keys, easing, ping-pong,
    section) and of their fps, size, supersampling and tracing. Every PNG frame records it
    (``id``); resume and stitching join only frames that share it."""
    record = {"animation": dataclasses.asdict(animation), "fps": float(fps), "size": [int(size[0]), int(size[1])],
              "ssaa": int(ssaa), "tracing": dataclasses.asdict(tracing)}
    return hashlib.sha256(json.dumps(record, sort_keys=True, default=repr).encode()).hexdigest()[:16]


def _expected(frame: Frame, total: int, size: tuple[int, int], ssaa: int, tracing: Tracing,
              identity: str | None = None) -> dict[str, Any]:
    expected = {"scene": frame.scene.to_dict(), "camera": frame.camera.to_dict(),  # type: ignore[union-attr]
                "animation": frame_record(frame.index, total, size, ssaa, tracing, identity)}
    # A cut view keeps its plane in the frame's render settings; a whole scene has none there.
    expected["render"] = {"section": None if frame.section is None else frame.section.spec()}
    return json.loads(json.dumps(expected, sort_keys=True))  # as stored: lists, not tuples


def _difference(stored: dict[str, Any], expected: dict[str, Any], fps: float | None = None) -> str | None:
    """What differs between a stored frame and the one this run would draw, the animation's id
    last (it differs whenever anything else does)."""
    for part in ("scene", "camera", "animation", "render"):
        have, want = stored.get(part) or {}, expected[part]
        for key, value in want.items():
            if key != "id" and have.get(key) != value:
                return f"{key} {have.get(key)!r} there, {value!r} here"
    there = (stored.get("render") or {}).get("fps")
    if fps is not None and there != fps:
        return f"--fps {there if not isinstance(there, float) else format(there, 'g')} there, {fps:g} here"
    identity = expected["animation"].get("id")
    if identity is not None and (stored.get("animation") or {}).get("id") != identity:
        return f"animation id {(stored.get('animation') or {}).get('id')!r} there, {identity!r} here"
    return None


def header_text(path: Path) -> dict[str, str]:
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
                tracing: Tracing, overwrite: bool, fps: float = DEFAULT_FPS) -> tuple[set[int], int]:
    """Frames of ``indices`` already complete in ``folder`` (resume), and how many of this
    animation's frames were cut short or are damaged and will be drawn again. A frame is
    complete when every chunk checks out, every pixel decodes at the run's size, and it records
    this animation (its scene, camera, settings, ``fps`` and identity, :func:`animation_key`). A
    file in the frame's place that is not a frame of this animation is never touched: one that
    is no raymarch frame at all is an error, and so is a frame of some other animation or fps
    (unless ``overwrite``)."""
    identity = animation_key(animation, size, ssaa, tracing, fps)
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
        stored = stored_settings(header_text(path))
        if not stored:
            damaged += 1  # a raymarch frame cut short inside its metadata: drawn again
            continue
        expected = _expected(animation.frame(index), animation.frames, size, ssaa, tracing, identity)
        difference = _difference(stored, expected, float(fps))
        if difference and not overwrite:
            raise OutputError("-o", f"{path} belongs to another animation ({difference}); "
                                    "use another folder, or --overwrite to draw its frames again")
        if difference or overwrite:
            continue
        digest = (stored.get("animation") or {}).get("pixels")
        if read_frame_text(path) is None or decoded_pixels(path, size, digest) is None:
            damaged += 1  # this animation's frame, cut short or garbled inside valid checksums: drawn again
            continue
        done.add(index)
    return done, damaged


@contextmanager
def folder_lock(folder: Path, animation_key: str) -> Iterator[None]:
    """Hold ``folder`` for one animation while frames are written: runs of the same animation
    (pieces of one sweep, in several processes) share it; a run of another animation is refused
    with one line. Each run holds a claim of its own in the folder (:mod:`raymarch.io.claims`:
    created exclusively, never through a link, flock-locked while the run lives) that records
    the animation; the claims of runs that are gone are swept, other files are never touched.
    The folder itself is flock-locked only while the claims are read and this one made."""
    gate = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    try:
        fcntl.flock(gate, fcntl.LOCK_EX)
        try:
            claims.sweep(folder)  # killed runs' claims and temporaries, nothing else
            for record in claims.live_records(folder):
                if record.get("animation") not in (None, animation_key):
                    raise OutputError("-o", f"{folder} is being written by another animation right now; "
                                            "wait for it to finish or use another folder")
            mine = claims.make_claim(folder, animation=animation_key)
        finally:
            fcntl.flock(gate, fcntl.LOCK_UN)
    finally:
        os.close(gate)
    try:
        yield
    finally:
        mine.release()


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
    identity = animation_key(animation, size, ssaa, tracing, fps)
    done, damaged = scan_folder(out, animation, wanted, size, ssaa, tracing, overwrite, fps) if kind == FOLDER else (set(), 0)
    todo = [k for k in wanted if k not in done]
    started = time.perf_counter()
    with Renderer(backend=backend, tracing=tracing, device=device) as renderer:
        size = renderer.check_size(size)
        if kind == FOLDER and out.is_dir():
            claims.sweep(out)  # what killed runs left: only files their claims prove theirs
        if not todo:
            if not quiet:
                print(f"{out.resolve()}: all {len(wanted)} frames ({start}..{stop - 1} of {animation.frames}) are there already")
            return 0
        if kind == FOLDER:
            out.mkdir(exist_ok=True)
        text = {"Software": "raymarch", "raymarch:animation": animation.describe()}
        with ExitStack() as held:
            if kind == FOLDER:
                try:
                    held.enter_context(folder_lock(out, identity))
                    held.enter_context(claims.claimed(out))  # one claim for every frame's temporary
                except OutputError:
                    raise
                except OSError as error:
                    raise OutputError("-o", f"cannot write in folder {out} ({error.strerror or error})") from None
            sink = make_sink(kind, out, fps, animation.frames, encoding, ssaa=ssaa, tracing=tracing,
                             renderer_name=renderer.renderer_name, text=text, identity=identity)
            bar = progress_bar(len(todo), quiet, out.name)
            try:
                with signals_interrupt():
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
