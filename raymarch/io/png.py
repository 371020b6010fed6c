"""A fast 8-bit RGB PNG encoder with text chunks, and the one PNG chunk writer."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path
from typing import Mapping

import numpy as np

from .files import atomic_path

#: The eight bytes every PNG file starts with.
SIGNATURE = b"\x89PNG\r\n\x1a\n"


def png_chunk(kind: bytes, body: bytes) -> bytes:
    """One PNG chunk: length, type, body and the CRC of type and body."""
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)


def text_chunk(key: str, value: str) -> bytes:
    """A tEXt chunk, or an iTXt one (uncompressed UTF-8) when the text is not Latin-1."""
    try:
        return png_chunk(b"tEXt", key.encode("latin-1") + b"\0" + value.encode("latin-1"))
    except UnicodeEncodeError:  # iTXt: uncompressed UTF-8, no language tag
        return png_chunk(b"iTXt", key.encode("latin-1") + b"\0\0\0\0\0" + value.encode("utf-8"))


def encode_png(rgb: np.ndarray, text: Mapping[str, str], compress_level: int = 6) -> bytes:
    """An 8-bit RGB (or RGBA: (H, W, 4)) PNG with text chunks. Rendered pictures compress well
    with the Sub filter (each byte less the one a pixel to its left) and zlib's run-length
    strategy; this takes about half of Pillow's time for its fastest level, which matters when
    frames stream out."""
    height, width, channels = rgb.shape
    if channels not in (3, 4) or rgb.dtype != np.uint8:
        raise ValueError("encode_png takes (H, W, 3) or (H, W, 4) uint8 arrays")
    stride = width * channels
    rows = np.ascontiguousarray(rgb).reshape(height, stride)
    scanlines = np.empty((height, stride + 1), dtype=np.uint8)
    scanlines[:, 0] = 1  # filter type Sub
    scanlines[:, 1 : channels + 1] = rows[:, :channels]
    scanlines[:, channels + 1 :] = rows[:, channels:] - rows[:, :-channels]  # uint8 arithmetic wraps, as PNG wants
    compressor = zlib.compressobj(max(0, min(9, compress_level)), zlib.DEFLATED, 15, 9, zlib.Z_RLE)
    data = compressor.compress(scanlines.tobytes()) + compressor.flush()
    header = struct.pack(">IIBBBBB", width, height, 8, 2 if channels == 3 else 6, 0, 0, 0)
    parts = [SIGNATURE, png_chunk(b"IHDR", header)]
    parts += [text_chunk(key, value) for key, value in text.items()]
    parts += [png_chunk(b"IDAT", data), png_chunk(b"IEND", b"")]
    return b"".join(parts)


def write_png(path: Path, rgb: np.ndarray, text: Mapping[str, str], compress_level: int = 6) -> Path:
    """Encode ``rgb`` with ``text`` and write it to ``path`` atomically."""
    payload = encode_png(np.asarray(rgb), text, compress_level)
    with atomic_path(path) as temporary:
        with open(temporary, "wb") as handle:
            handle.write(payload)
    return Path(path)
