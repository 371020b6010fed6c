"""Stitching: a folder of finished PNG frames joined into one GIF, WebP, APNG or MP4 file.

:func:`stitch` joins only the frames of **one** animation: every frame must be there, complete,
of one size, and carry the same identity as the first one stitched (the ``id`` of the animation
record that :class:`~raymarch.io.encoders.FolderSink` writes, a hash of everything that makes the
frames: the animation, its frame count, fps, size, supersampling and tracing; see
:func:`raymarch.animate.runner.animation_key`), so a folder where some frames were drawn again
with other settings is refused, naming the first frame that differs. A frame whose pixels do
not decode is one line too, never a traceback.
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any, Iterator, Sequence

import numpy as np
from PIL import Image

from ..io.encoders import FOLDER, FRAME_PATTERN, output_kind, read_frame_text
from ..io.files import check_input
from ..io.interrupts import signals_interrupt
from ..io.metadata import stored_settings
from ..io.pipeline import deliver
from ..io.png import decoded_pixels
from ..model.animation import DEFAULT_FPS, Frame, parse_range
from ..model.errors import UsageError
from .runner import Encoding, check_output, header_text, make_sink, progress_bar

#: What says which animation a frame belongs to, in its ``raymarch:render`` chunk, in the order
#: a difference is reported.
BELONGING = ("frames", "fps", "size", "ssaa", "tracing", "id")


def _spans(indices: Sequence[int]) -> str:
    spans, first = [], None
    for i, k in enumerate(indices):
        if first is None:
            first = k
        if i + 1 == len(indices) or indices[i + 1] != k + 1:
            spans.append(f"{first}" if first == k else f"{first}..{k}")
            first = None
    return ", ".join(spans[:6]) + (", ..." if len(spans) > 6 else "")


def belonging(stored: dict[str, Any]) -> dict[str, Any]:
    """Which animation a frame with these stored settings (:func:`stored_settings`) belongs to:
    its frame count, fps, size, supersampling, tracing and the animation's id (all None for a
    PNG without raymarch's animation record, so a folder of such PNGs still stitches, but never
    mixed with raymarch frames)."""
    render = stored.get("render", {})
    record = render.get("animation") or {}
    return {"frames": render.get("frames"), "fps": render.get("fps"), "size": record.get("size"),
            "ssaa": record.get("ssaa"), "tracing": record.get("tracing"), "id": record.get("id")}


def _first_difference(have: dict[str, Any], want: dict[str, Any]) -> str | None:
    for key in BELONGING:
        if have[key] != want[key]:
            return f"{key} {have[key]!r} there, {want[key]!r} in the first"
    return None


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
    first_text = header_text(found[min(found)])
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
    reference: dict[str, Any] | None = None
    digests: dict[int, str | None] = {}
    for k in indices:
        text = read_frame_text(found[k])
        if text is None:
            damaged.append(k)
            continue
        stored = stored_settings(text)
        digests[k] = (stored.get("animation") or {}).get("pixels")
        mine = belonging(stored)
        if reference is None:
            reference = mine
        difference = _first_difference(mine, reference)
        if difference:
            raise UsageError(f"--stitch: {found[k].name} belongs to another animation than {found[indices[0]].name} "
                             f"({difference}); stitch the frames of one animation (draw the others again with its "
                             "raymarch animate command and --overwrite)")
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
            pixels = decoded_pixels(found[k], size, digests.get(k))
            if pixels is None:
                raise UsageError(f"--stitch: {found[k]} is damaged: its pixels do not decode to the ones drawn; "
                                 "draw it again (run the same raymarch animate command: it finds and redraws it)")
            yield Frame(k, None, None), np.ascontiguousarray(pixels[..., :3])

    started = time.perf_counter()
    text = {"Software": "raymarch", "raymarch:animation": f"stitched from {folder.name}"}
    sink = make_sink(kind, out, fps, total, encoding, text=text)
    bar = progress_bar(len(indices), quiet, out.name)
    try:
        with signals_interrupt():
            deliver(sink, size, indices, frames(), threads=encoding.threads, depth=encoding.queue, progress=bar)
    finally:
        bar.close()
    if not quiet:
        print(f"wrote {out.resolve()} ({len(indices)} frames {size[0]}x{size[1]} at {fps:g} fps from {folder}; "
              f"{time.perf_counter() - started:.1f} s)")
    return 0
