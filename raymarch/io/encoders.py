"""Where animation frames go: a folder of PNGs, or one GIF, WebP or APNG file (MP4: :mod:`.video`).

A sink takes each frame in two steps. :meth:`Sink.prepare` does the costly part (PNG
compression, GIF quantisation) and may run in any worker thread, several frames at once;
:meth:`Sink.write` is called from one writer thread, in frame order, with what ``prepare``
returned. Files are written under a temporary name beside the target and renamed onto it by
:meth:`Sink.finish`; :meth:`Sink.abort` removes the temporary, so an interrupted run never
leaves a partial file. Every file format is written as a stream: memory does not grow with the
number of frames (WebP keeps its compressed frames until the end, as libwebp does).
"""

from __future__ import annotations

import dataclasses
import io
import os
import queue
import re
import struct
import threading
from fractions import Fraction
from pathlib import Path
from typing import Any, Callable, Sequence, cast

import numpy as np
from PIL import Image

from .files import OutputError, atomic_path
from .metadata import reproduce_command, write_picture
from .png import SIGNATURE, pixel_digest, png_chunk

FOLDER, GIF, WEBP, APNG, MP4 = "folder", "gif", "webp", "apng", "mp4"

#: File outputs by suffix; anything else with a suffix is refused, no suffix is a folder.
SUFFIXES = {".gif": GIF, ".webp": WEBP, ".png": APNG, ".apng": APNG, ".mp4": MP4}

#: How many ticks one second has in each format's frame delays.
TICKS = {GIF: 100, WEBP: 1000}

FRAME_PATTERN = re.compile(r"^frame_(\d{5,})\.png$")
DEFAULT_WEBP_QUALITY = 80


def output_kind(target: str | os.PathLike[str]) -> str:
    """FOLDER, or the file format that ``-o target`` asks for."""
    text = os.fspath(target)
    path = Path(text)
    if text.endswith(("/", os.sep)) or path.is_dir() or not path.suffix:
        return FOLDER
    kind = SUFFIXES.get(path.suffix.lower())
    if kind is None:
        raise OutputError("-o", f"{path}: unknown output type {path.suffix!r}; use a folder "
                                f"(end the name with / for a folder named {path.name}), .gif, .webp, .png (APNG) or .mp4")
    return kind


def frame_name(index: int, total: int) -> str:
    """``frame_00042.png``; wider numbers only when there are more than 100000 frames."""
    width = max(5, len(str(max(total - 1, 0))))
    return f"frame_{index:0{width}d}.png"


def frame_delay(index: int, fps: float, ticks: int) -> int:
    """Delay of frame ``index`` in 1/ticks s, rounded so that frame k *starts* at the tick
    nearest to k/fps: the delays of a long run add up to its true length."""
    start = int(index * ticks / fps + 0.5)
    end = int((index + 1) * ticks / fps + 0.5)
    return end - start


def apng_delay(fps: float) -> tuple[int, int]:
    """1/fps as the numerator and denominator (both 16 bits) of an APNG frame delay."""
    delay = 1 / Fraction(fps).limit_denominator(1001)
    if delay.numerator > 65535 or delay.denominator > 65535:
        delay = delay.limit_denominator(65535)
    return delay.numerator, max(delay.denominator, 1)


def frame_record(index: int, total: int, size: tuple[int, int], ssaa: int, tracing: Any,
                 identity: str | None = None) -> dict[str, Any]:
    """What a PNG frame keeps under ``animation`` in its ``raymarch:render`` chunk, beside its
    scene and camera: enough to tell whether it is the frame a run would draw (resume), and
    ``id``, the identity of the animation it belongs to (stitching joins only one's frames)."""
    record = {"frame": index, "frames": total, "size": [int(size[0]), int(size[1])], "ssaa": ssaa,
              "tracing": dataclasses.asdict(tracing) if tracing is not None else None}
    if identity is not None:
        record["id"] = identity
    return record


class Sink:
    """Receives the frames of one run: ``open``, then ``prepare``/``write`` per frame, then
    ``finish`` (or ``abort``)."""

    kind = ""

    def __init__(self, path: Path, fps: float) -> None:
        self.path = Path(path)
        self.fps = float(fps)
        self.indices: list[int] = []
        self.size = (0, 0)

    def open(self, size: tuple[int, int], indices: Sequence[int]) -> None:
        """Start a run of frames of ``size``; ``indices`` are the frames it will get, in order."""
        self.size = (int(size[0]), int(size[1]))
        self.indices = list(indices)

    def prepare(self, frame: Any, rgb: np.ndarray) -> Any:
        """Do the costly part of writing one frame (any worker thread); returns what ``write`` takes."""
        return rgb

    def write(self, index: int, payload: Any) -> None:
        """Write what ``prepare`` returned for frame ``index`` (the writer thread, in frame order)."""
        pass

    def finish(self) -> Path:
        """Complete the output after the last frame; returns its path."""
        return self.path

    def abort(self) -> None:
        """Stop after a failure or interruption, leaving no partial file."""
        pass


class FolderSink(Sink):
    """``frame_00000.png`` ... in a folder, each written atomically with its scene."""

    kind = FOLDER

    def __init__(self, path: Path, fps: float, total: int, *, ssaa: int = 1, tracing: Any = None,
                 renderer_name: str = "", compress_level: int = 1, identity: str | None = None) -> None:
        super().__init__(path, fps)
        self.total = total
        self.identity = identity
        self.ssaa = ssaa
        self.tracing = tracing
        self.renderer_name = renderer_name
        self.compress_level = compress_level

    def frame_path(self, index: int) -> Path:
        """Where frame ``index`` is written."""
        return self.path / frame_name(index, self.total)

    def prepare(self, frame: Any, rgb: np.ndarray) -> Path:
        """Write the frame's PNG (atomically, with its scene); returns its path."""
        size = (int(rgb.shape[1]), int(rgb.shape[0]))
        extra = {"frame": frame.index, "frames": self.total, "fps": self.fps,
                 "animation": {**frame_record(frame.index, self.total, size, self.ssaa, self.tracing, self.identity),
                               "pixels": pixel_digest(rgb)}}
        command = None
        section = getattr(frame, "section", None)
        if section is not None:  # a cut view, which `raymarch view --section` draws (its --ssaa: the screenshot's)
            extra["section"] = section.spec()
            command = reproduce_command(frame.scene, frame.camera, size, ssaa=self.ssaa).replace(
                "raymarch render", "raymarch view", 1) + f" --section={section.spec()} --frames 1 --screenshot frame.png"
        return write_picture(self.frame_path(frame.index), rgb, frame.scene, frame.camera, ssaa=self.ssaa,
                             tracing=self.tracing, renderer_name=self.renderer_name, extra=extra,
                             compress_level=self.compress_level, command=command)


class FileSink(Sink):
    """One file, written under a temporary name and renamed at the end."""

    def __init__(self, path: Path, fps: float) -> None:
        super().__init__(path, fps)
        self._atomic: Any = None
        self.temporary: Path | None = None
        self.handle: Any = None

    def open(self, size: tuple[int, int], indices: Sequence[int]) -> None:
        """Open the temporary file beside the target."""
        super().open(size, indices)
        self._atomic = atomic_path(self.path)
        self.temporary = self._atomic.__enter__()
        self.handle = open(self.temporary, "wb")

    def close_file(self) -> None:
        """Close the temporary file, if open."""
        if self.handle is not None:
            self.handle.close()
            self.handle = None

    def finish(self) -> Path:
        """Close the file and rename it onto its target."""
        self.close_file()
        if self._atomic is not None:
            self._atomic.__exit__(None, None, None)  # rename onto the target (an abort after it is a no-op)
        self._atomic = None
        return self.path

    def abort(self) -> None:
        """Close and remove the temporary file."""
        try:
            self.close_file()
        except OSError:
            pass
        atomic, self._atomic = self._atomic, None
        if atomic is not None:
            stop = _Aborted()
            try:
                atomic.__exit__(_Aborted, stop, None)  # removes the temporary
            except _Aborted:
                pass


class _Aborted(Exception):
    pass


# -- GIF ----------------------------------------------------------------------------------------
def gif_frame_block(one_frame_gif: bytes, delay_cs: int) -> bytes:
    """Turn a one-frame GIF (as Pillow writes it) into one frame of an animation: our graphic
    control extension with the delay, then its image with the palette as a local colour table."""
    data = one_frame_gif
    if data[:6] not in (b"GIF87a", b"GIF89a"):
        raise ValueError("not a GIF")
    packed = data[10]
    position = 13
    table, table_bits = b"", 0
    if packed & 0x80:
        table_bits = packed & 0x07
        length = 3 << (table_bits + 1)
        table = data[position : position + length]
        position += length
    control = b"\x21\xf9\x04" + bytes([1 << 2]) + struct.pack("<H", delay_cs) + b"\x00\x00"  # disposal: keep
    blocks = [control]
    while position < len(data):
        introducer = data[position]
        if introducer == 0x21:  # an extension of Pillow's: ours replaces it
            position += 2
            while data[position]:
                position += data[position] + 1
            position += 1
        elif introducer == 0x2C:
            descriptor = bytearray(data[position : position + 10])
            position += 10
            if descriptor[9] & 0x80:
                length = 3 << ((descriptor[9] & 0x07) + 1)
                local = data[position : position + length]
                position += length
            else:
                descriptor[9] |= 0x80 | table_bits
                local = table
            start = position
            position += 1  # LZW minimum code size
            while data[position]:
                position += data[position] + 1
            position += 1
            blocks += [bytes(descriptor), local, data[start:position]]
        elif introducer == 0x3B:
            break
        else:
            raise ValueError(f"unexpected GIF block 0x{introducer:02x}")
    return b"".join(blocks)


class GifSink(FileSink):
    """Animated GIF, looping forever; delays are in 1/100 s. Each frame gets its own 256-colour
    palette (a fast octree of that frame, so the palette follows the sweep) and is dithered onto
    it by error diffusion: smooth skies and shading keep their gradients instead of breaking
    into bands, at about 7 ms for a 512x512 frame (the renderer takes far longer)."""

    kind = GIF

    def open(self, size: tuple[int, int], indices: Sequence[int]) -> None:
        """Write the GIF header and the loop-forever extension."""
        super().open(size, indices)
        width, height = self.size
        self.handle.write(b"GIF89a" + struct.pack("<HHBBB", width, height, 0x70, 0, 0))
        self.handle.write(b"\x21\xff\x0bNETSCAPE2.0\x03\x01" + struct.pack("<H", 0) + b"\x00")  # loop forever

    def prepare(self, frame: Any, rgb: np.ndarray) -> bytes:
        """The frame quantised to 256 colours, as one frame block of the animation."""
        frame_image = Image.fromarray(rgb)
        palette = frame_image.quantize(256, method=Image.Quantize.FASTOCTREE)
        image = frame_image.quantize(palette=palette, dither=Image.Dither.FLOYDSTEINBERG)
        buffer = io.BytesIO()
        image.save(buffer, format="GIF")
        return gif_frame_block(buffer.getvalue(), frame_delay(frame.index, self.fps, TICKS[GIF]))

    def write(self, index: int, payload: bytes) -> None:
        """Append the frame block."""
        self.handle.write(payload)

    def finish(self) -> Path:
        """Write the trailer, then rename the file onto its target."""
        if self.handle is not None:
            self.handle.write(b";")
        return super().finish()


# -- APNG ---------------------------------------------------------------------------------------
def png_chunks(data: bytes) -> list[tuple[bytes, bytes]]:
    """The (type, data) chunks of a PNG file."""
    if data[:8] != SIGNATURE:
        raise ValueError("not a PNG")
    chunks, position = [], 8
    while position < len(data):
        (length,) = struct.unpack(">I", data[position : position + 4])
        kind = data[position + 4 : position + 8]
        chunks.append((kind, data[position + 8 : position + 8 + length]))
        position += 12 + length
    return chunks


class ApngSink(FileSink):
    """Animated PNG: each frame compressed as a PNG in a worker, its image data re-chunked as
    the animation's next frame. Delays are exactly 1/fps."""

    kind = APNG

    def __init__(self, path: Path, fps: float, compress_level: int = 1, text: dict[str, str] | None = None) -> None:
        super().__init__(path, fps)
        self.compress_level = compress_level
        self.text = dict(text or {})
        self._sequence = 0
        self._first = True

    def prepare(self, frame: Any, rgb: np.ndarray) -> tuple[bytes, bytes]:
        """The frame compressed as a PNG: its IHDR data and its image data."""
        buffer = io.BytesIO()
        Image.fromarray(rgb).save(buffer, format="PNG", compress_level=self.compress_level)
        chunks = png_chunks(buffer.getvalue())
        header = next(data for kind, data in chunks if kind == b"IHDR")
        return header, b"".join(data for kind, data in chunks if kind == b"IDAT")

    def write(self, index: int, payload: tuple[bytes, bytes]) -> None:
        """Append the frame as fcTL and IDAT (the first frame) or fdAT chunks."""
        header, image = payload
        out = self.handle
        if self._first:
            out.write(SIGNATURE + png_chunk(b"IHDR", header))
            out.write(png_chunk(b"acTL", struct.pack(">II", len(self.indices), 0)))  # 0: loop forever
            for key, value in self.text.items():
                out.write(png_chunk(b"tEXt", key.encode("latin-1") + b"\0" + value.encode("latin-1", "replace")))
        numerator, denominator = apng_delay(self.fps)
        width, height = self.size
        out.write(png_chunk(b"fcTL", struct.pack(">IIIIIHHBB", self._sequence, width, height, 0, 0,
                                                  numerator, denominator, 0, 0)))
        self._sequence += 1
        if self._first:  # the first frame is also the still picture
            out.write(png_chunk(b"IDAT", image))
            self._first = False
        else:
            out.write(png_chunk(b"fdAT", struct.pack(">I", self._sequence) + image))
            self._sequence += 1

    def finish(self) -> Path:
        """Write IEND, then rename the file onto its target."""
        if self.handle is not None:
            self.handle.write(png_chunk(b"IEND", b""))
        return super().finish()


# -- WebP ---------------------------------------------------------------------------------------
class _FrameFeed(Image.Image):
    """Looks like a multi-frame image to Pillow's WebP writer (``n_frames``, ``seek``); each
    seek takes the next frame from the run, so frames are never all held at once."""

    n_frames = 1
    _take: Callable[[], Image.Image]
    _position: int

    @classmethod
    def make(cls, size: tuple[int, int], count: int, take: Callable[[], Image.Image]) -> "_FrameFeed":
        """An image of ``size`` whose ``count`` frames are taken from ``take``, one per seek."""
        feed = cast(_FrameFeed, Image.new("RGB", size))
        feed.__class__ = cls
        feed.n_frames = count
        feed._take = take
        feed._position = -1  # the first seek, to 0, takes the first of these frames
        return feed

    def seek(self, frame: int) -> None:
        """Move to ``frame``: the next frame of the run is taken when it changes."""
        if frame != self._position:
            self.im = self._take().im
            self._position = frame

    def tell(self) -> int:
        """The frame last moved to."""
        return max(self._position, 0)


class WebpSink(FileSink):
    """Animated WebP through Pillow (libwebp), quality 80 and method 0 by default. Pillow's
    encoder runs in its own thread and pulls frames as they are written."""

    kind = WEBP

    def __init__(self, path: Path, fps: float, quality: int = DEFAULT_WEBP_QUALITY) -> None:
        super().__init__(path, fps)
        self.quality = quality
        self._frames: queue.Queue = queue.Queue(maxsize=2)
        self._thread: threading.Thread | None = None
        self._error: BaseException | None = None
        self._stop = threading.Event()

    def open(self, size: tuple[int, int], indices: Sequence[int]) -> None:
        """Start Pillow's encoder thread on the temporary file."""
        super().open(size, indices)
        self._thread = threading.Thread(target=self._encode, name="raymarch-webp", daemon=True)
        self._thread.start()

    def _take(self) -> Image.Image:
        item = self._frames.get()
        if item is None:
            raise _Aborted()
        return item

    def _encode(self) -> None:
        try:
            first = self._take()
            durations = [frame_delay(k, self.fps, TICKS[WEBP]) for k in self.indices]
            feed = _FrameFeed.make(self.size, len(self.indices) - 1, self._take)
            first.save(self.handle, format="WEBP", save_all=True, append_images=[feed] if len(self.indices) > 1 else [],
                       duration=durations if len(durations) > 1 else durations[0], loop=0,
                       quality=self.quality, method=0)
        except BaseException as error:  # reported by write/finish in the other threads
            self._error = error

    def prepare(self, frame: Any, rgb: np.ndarray) -> Image.Image:
        """The frame as a Pillow image."""
        return Image.fromarray(rgb)

    def write(self, index: int, payload: Image.Image) -> None:
        """Hand the frame to the encoder thread (blocks while it is busy)."""
        while True:
            self._raise_error()
            try:
                self._frames.put(payload, timeout=0.1)
                return
            except queue.Full:
                continue

    def _raise_error(self) -> None:
        if self._error is not None and not isinstance(self._error, _Aborted):
            raise OutputError("-o", f"cannot write {self.path} ({self._error})")
        if self._thread is not None and not self._thread.is_alive() and self._error is None and not self._frames.empty():
            raise OutputError("-o", f"cannot write {self.path} (the WebP encoder stopped)")

    def finish(self) -> Path:
        """Wait for the encoder, then rename the file onto its target."""
        if self._thread is not None:
            self._thread.join()
        self._raise_error()
        return super().finish()

    def abort(self) -> None:
        """Stop the encoder thread and remove the temporary file."""
        if self._thread is not None and self._thread.is_alive():
            while True:
                try:
                    self._frames.put_nowait(None)
                    break
                except queue.Full:
                    try:
                        self._frames.get_nowait()
                    except queue.Empty:
                        pass
            self._thread.join(timeout=10)
        super().abort()


# -- reading back -------------------------------------------------------------------------------
def read_frame_text(path: Path) -> dict[str, str] | None:
    """The text chunks of a PNG frame if the file is complete (every chunk's CRC checks, IEND is
    there), else None."""
    try:
        with Image.open(path) as image:
            if image.format != "PNG":
                return None
            text = {str(k): str(v) for k, v in image.info.items() if isinstance(v, str)}
            image.verify()
        return text
    except Exception:  # truncated or damaged: Pillow raises SyntaxError, OSError, EOFError, ...
        return None
