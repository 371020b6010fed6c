"""A fast 8-bit RGB PNG encoder with text chunks, and the one PNG chunk writer."""

from __future__ import annotations

import hashlib
import struct
import zlib
from pathlib import Path
from typing import BinaryIO, Callable, Mapping

import numpy as np
from PIL import Image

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


def physical_chunk(dpi: float) -> bytes:
    """A pHYs chunk saying the picture has ``dpi`` pixels per inch both ways (stored in pixels per
    metre, as PNG counts them), which print and layout software size the picture by."""
    per_metre = max(1, round(float(dpi) / 0.0254))
    return png_chunk(b"pHYs", struct.pack(">IIB", per_metre, per_metre, 1))


def encode_png(rgb: np.ndarray, text: Mapping[str, str], compress_level: int = 6, dpi: float | None = None) -> bytes:
    """An 8-bit RGB (or RGBA: (H, W, 4)) PNG with text chunks (and, with ``dpi``, a pHYs chunk
    of that resolution). Rendered pictures compress well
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
    parts = [SIGNATURE, png_chunk(b"IHDR", header)] + ([physical_chunk(dpi)] if dpi is not None else [])
    parts += [text_chunk(key, value) for key, value in text.items()]
    parts += [png_chunk(b"IDAT", data), png_chunk(b"IEND", b"")]
    return b"".join(parts)


def pixel_digest(pixels: np.ndarray) -> str:
    """A short hash of an (H, W, 3) or (H, W, 4) uint8 picture's pixels, which a frame records
    so that pixels that decode but are not the ones drawn are caught too."""
    data = np.ascontiguousarray(pixels, dtype=np.uint8)
    return hashlib.sha256(f"{data.shape}".encode() + data.tobytes()).hexdigest()[:16]


def decoded_pixels(path: Path, size: tuple[int, int] | None = None, digest: str | None = None) -> np.ndarray | None:
    """The pixels of the PNG ``path`` ((H, W, 3), or (H, W, 4) with alpha), every row decoded,
    or None where they cannot be: not a PNG, not ``size`` (when given; read from the header
    before any pixel), image data that does not inflate to whole rows (which the chunks' CRCs
    do not catch: they may be right around garbage), or pixels whose :func:`pixel_digest` is
    not ``digest`` (when given)."""
    try:
        with Image.open(path) as image:
            if image.format != "PNG" or (size is not None and image.size != (int(size[0]), int(size[1]))):
                return None
            image.load()
            pixels = np.asarray(image if image.mode in ("RGB", "RGBA") else image.convert("RGB"))
    except Exception:  # Pillow raises OSError, SyntaxError, zlib.error, ValueError, ... on damage
        return None
    return pixels if digest is None or pixel_digest(pixels) == digest else None


def write_png(path: Path, rgb: np.ndarray, text: Mapping[str, str], compress_level: int = 6,
              dpi: float | None = None) -> Path:
    """Encode ``rgb`` with ``text`` (and ``dpi``'s pHYs chunk) and write it to ``path`` atomically."""
    payload = encode_png(np.asarray(rgb), text, compress_level, dpi)
    with atomic_path(path) as temporary:
        with open(temporary, "wb") as handle:
            handle.write(payload)
    return Path(path)


#: Text chunks read back are at most this long (bytes, compressed or not): the scene, camera and
#: render JSON of a raymarch PNG take a few hundred bytes.
MAX_TEXT_CHUNK = 64 * 1024
#: Chunks looked at before the image data; a PNG with more before it is refused.
MAX_CHUNKS = 4096


def read_text_chunks(handle: BinaryIO, wanted: Callable[[str], bool], max_chunk: int = MAX_TEXT_CHUNK) -> dict[str, str]:
    """The tEXt, zTXt and iTXt chunks before the image data whose keyword ``wanted`` accepts.

    Nothing else is read: other chunks are skipped, reading stops at the first IDAT, and a
    wanted chunk longer than ``max_chunk`` (or inflating past it) is a ValueError, as is any
    malformed PNG structure or a bad CRC. No pixels are decoded."""
    if handle.read(8) != SIGNATURE:
        raise ValueError("not a PNG file")
    text: dict[str, str] = {}
    for _ in range(MAX_CHUNKS):
        head = handle.read(8)
        if len(head) < 8:
            raise ValueError("a truncated PNG file")
        length, kind = struct.unpack(">I4s", head)
        if kind in (b"IDAT", b"IEND"):
            return text
        if kind not in (b"tEXt", b"zTXt", b"iTXt"):
            handle.seek(length + 4, 1)  # body and CRC
            continue
        key_part = handle.read(min(length, 80))
        keyword = key_part.split(b"\0", 1)[0].decode("latin-1")
        if not wanted(keyword):
            handle.seek(length - len(key_part) + 4, 1)
            continue
        if length > max_chunk:
            raise ValueError(f"text chunk {keyword} is {length} bytes, more than {max_chunk}")
        body = key_part + handle.read(length - len(key_part))
        crc = handle.read(4)
        if len(body) < length or len(crc) < 4:
            raise ValueError("a truncated PNG file")
        if struct.unpack(">I", crc)[0] != zlib.crc32(kind + body) & 0xFFFFFFFF:
            raise ValueError(f"text chunk {keyword} is damaged (bad CRC)")
        text[keyword] = _text_value(kind, body, keyword, max_chunk)
    raise ValueError(f"more than {MAX_CHUNKS} chunks before the image data")


def _inflate(data: bytes, keyword: str, limit: int) -> bytes:
    inflater = zlib.decompressobj()
    try:
        out = inflater.decompress(data, limit + 1)
    except zlib.error:
        raise ValueError(f"text chunk {keyword} is damaged (bad compressed data)") from None
    if len(out) > limit:
        raise ValueError(f"text chunk {keyword} inflates past {limit} bytes")
    return out


def _text_value(kind: bytes, body: bytes, keyword: str, limit: int) -> str:
    """The text of one tEXt, zTXt or iTXt chunk body."""
    if b"\0" not in body:
        raise ValueError(f"text chunk {keyword} is malformed")
    rest = body.split(b"\0", 1)[1]
    if kind == b"tEXt":
        return rest.decode("latin-1")
    if kind == b"zTXt":
        if not rest or rest[0] != 0:
            raise ValueError(f"text chunk {keyword} has an unknown compression")
        return _inflate(rest[1:], keyword, limit).decode("latin-1")
    if len(rest) < 2 or rest.count(b"\0", 2) < 2:  # iTXt: flag, method, language\0, translated\0, text
        raise ValueError(f"text chunk {keyword} is malformed")
    compressed, method = rest[0], rest[1]
    data = rest[2:].split(b"\0", 2)[2]
    if compressed:
        if method != 0:
            raise ValueError(f"text chunk {keyword} has an unknown compression")
        data = _inflate(data, keyword, limit)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise ValueError(f"text chunk {keyword} is not UTF-8") from None
