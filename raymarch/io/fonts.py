"""Finding a TrueType font on this machine, with Pillow's own font as the fallback.

One finder for every text raymarch rasterises: the window's overlay asks for a monospaced font
(:data:`MONO_FONTS`), the figures for DejaVu Sans (:data:`SANS_FONTS`, :data:`SANS_BOLD_FONTS`).
:func:`read_truetype` reads a font file's tables for embedding it (a figure's PDF): glyph ids,
advance widths, and a subset with only the glyphs a page uses.
"""

from __future__ import annotations

import os
import struct
from dataclasses import dataclass
from typing import Any, Sequence

from PIL import Image, ImageDraw, ImageFont

#: Monospaced fonts, tried in order (a bare name is looked up in Pillow's font path).
MONO_FONTS = (
    "DejaVuSansMono.ttf",
    "/usr/share/fonts/truetype/dejavu/DejaVuSansMono.ttf",
    "/usr/share/fonts/TTF/DejaVuSansMono.ttf",
    "/usr/share/fonts/dejavu/DejaVuSansMono.ttf",
    "/Library/Fonts/Menlo.ttc",
    "/System/Library/Fonts/Menlo.ttc",
    "C:/Windows/Fonts/consola.ttf",
)
#: DejaVu Sans, which has the mathematical signs of the figures (π, ∞, −, ⌊ ⌋).
SANS_FONTS = ("DejaVuSans.ttf", "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
              "/usr/share/fonts/dejavu/DejaVuSans.ttf", "/usr/local/share/fonts/DejaVuSans.ttf")
SANS_BOLD_FONTS = ("DejaVuSans-Bold.ttf", "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf",
                   "/usr/share/fonts/dejavu/DejaVuSans-Bold.ttf")


def truetype(candidates: Sequence[str], pixels: int) -> ImageFont.FreeTypeFont | None:
    """The first of ``candidates`` (file names or paths) that opens, at ``pixels``; None if none does."""
    for name in candidates:
        try:
            return ImageFont.truetype(name, pixels)
        except OSError:
            continue
    return None


def default_font(pixels: int) -> tuple[Any, bool]:
    """Pillow's own font at ``pixels`` and True (Pillow >= 10.1 scales it), or, with an older
    Pillow, its fixed bitmap font and False."""
    try:
        return ImageFont.load_default(size=pixels), True
    except TypeError:
        return ImageFont.load_default(), False


def find_font(candidates: Sequence[str], pixels: int) -> Any:
    """The first of ``candidates`` that is installed, at ``pixels``; else Pillow's own font."""
    font = truetype(candidates, pixels)
    return font if font is not None else default_font(pixels)[0]


def has_glyph(font: Any, ch: str) -> bool:
    """Whether ``font`` draws ``ch`` differently from a character no font has (its 'missing' box)."""
    def drawn(text: str) -> bytes:
        image = Image.new("L", (64, 64))
        ImageDraw.Draw(image).text((4, 4), text, font=font, fill=255)
        return image.tobytes()

    try:
        return drawn(ch) != drawn("\ue000")
    except Exception:  # pragma: no cover - any failure means: do not trust the font
        return False


# -- TrueType files for embedding (the figures' PDF) -----------------------------------------------------
#: The tables a font embedded in a PDF for its outlines needs (PDF 32000-1, 9.9): no cmap, no layout tables.
EMBEDDED_TABLES = (b"cvt ", b"fpgm", b"glyf", b"head", b"hhea", b"hmtx", b"loca", b"maxp", b"prep")


@dataclass(frozen=True)
class TrueType:
    """A TrueType font file read for embedding: its tables, units per em, vertical metrics, the
    glyph of a character (its format 4 cmap) and each glyph's advance width."""

    name: str
    tables: dict[bytes, bytes]
    units_per_em: int
    ascent: int
    descent: int
    bbox: tuple[int, int, int, int]

    def glyph(self, char: str) -> int:
        """The glyph id of ``char`` (0, the missing glyph, where the font has none)."""
        code = ord(char)
        cmap = self._cmap()
        if cmap is None or code > 0xFFFF:
            return 0
        data, at = cmap
        count = struct.unpack_from(">H", data, at + 6)[0] // 2
        ends = at + 14
        starts = ends + 2 * count + 2
        deltas, ranges = starts + 2 * count, starts + 4 * count
        for n in range(count):
            if struct.unpack_from(">H", data, ends + 2 * n)[0] >= code:
                start = struct.unpack_from(">H", data, starts + 2 * n)[0]
                if start > code:
                    return 0
                delta = struct.unpack_from(">h", data, deltas + 2 * n)[0]
                offset = struct.unpack_from(">H", data, ranges + 2 * n)[0]
                if offset == 0:
                    return (code + delta) & 0xFFFF
                glyph = struct.unpack_from(">H", data, ranges + 2 * n + offset + 2 * (code - start))[0]
                return (glyph + delta) & 0xFFFF if glyph else 0
        return 0

    def _cmap(self) -> tuple[bytes, int] | None:
        data = self.tables.get(b"cmap", b"")
        if len(data) < 4:
            return None
        for n in range(struct.unpack_from(">H", data, 2)[0]):
            platform, encoding, offset = struct.unpack_from(">HHI", data, 4 + 8 * n)
            if (platform, encoding) in ((3, 1), (0, 3)) and struct.unpack_from(">H", data, offset)[0] == 4:
                return data, offset
        return None

    def advance(self, glyph: int) -> int:
        """The advance width of ``glyph``, in font units."""
        metrics = struct.unpack_from(">H", self.tables[b"hhea"], 34)[0]
        return int(struct.unpack_from(">H", self.tables[b"hmtx"], 4 * min(glyph, metrics - 1))[0])

    def subset(self, glyphs: set[int]) -> bytes:
        """A font file with the outlines of ``glyphs`` only (and the glyphs they are composed of),
        every glyph keeping its id, and only :data:`EMBEDDED_TABLES`."""
        head = self.tables[b"head"]
        count = struct.unpack_from(">H", self.tables[b"maxp"], 4)[0]
        long_loca = struct.unpack_from(">h", head, 50)[0] == 1
        loca = self.tables[b"loca"]
        offsets = (struct.unpack_from(f">{count + 1}I", loca) if long_loca else
                   tuple(2 * v for v in struct.unpack_from(f">{count + 1}H", loca)))
        glyf = self.tables[b"glyf"]
        keep, todo = set(), [0, *sorted(g for g in glyphs if 0 <= g < count)]
        while todo:  # composite glyphs bring their components
            g = todo.pop()
            if g in keep:
                continue
            keep.add(g)
            data = glyf[offsets[g] : offsets[g + 1]]
            if len(data) >= 10 and struct.unpack_from(">h", data, 0)[0] < 0:
                at = 10
                while True:
                    flags, component = struct.unpack_from(">HH", data, at)
                    todo.append(component)
                    at += 4 + (4 if flags & 1 else 2) + (2 if flags & 8 else 4 if flags & 0x40 else 8 if flags & 0x80 else 0)
                    if not flags & 0x20:
                        break
        pieces, new_offsets = [], [0]
        for g in range(count):
            data = glyf[offsets[g] : offsets[g + 1]] if g in keep else b""
            data += b"\0" * (-len(data) % 4)
            pieces.append(data)
            new_offsets.append(new_offsets[-1] + len(data))
        tables = {tag: self.tables[tag] for tag in EMBEDDED_TABLES if tag in self.tables}
        tables[b"glyf"] = b"".join(pieces)
        tables[b"loca"] = struct.pack(f">{count + 1}I", *new_offsets)
        tables[b"head"] = head[:8] + b"\0\0\0\0" + head[12:50] + struct.pack(">h", 1) + head[52:]
        return _font_file(tables)


def _checksum(data: bytes) -> int:
    data += b"\0" * (-len(data) % 4)
    return sum(struct.unpack(f">{len(data) // 4}I", data)) & 0xFFFFFFFF


def _font_file(tables: dict[bytes, bytes]) -> bytes:
    """A TrueType file of ``tables`` (its head's checksum adjustment set)."""
    tags = sorted(tables)
    power = 1 << (len(tags).bit_length() - 1)
    header = struct.pack(">IHHHH", 0x00010000, len(tags), 16 * power, power.bit_length() - 1, 16 * (len(tags) - power))
    offset = len(header) + 16 * len(tags)
    records, body = [], b""
    for tag in tags:
        data = tables[tag]
        records.append(struct.pack(">4sIII", tag, _checksum(data), offset + len(body), len(data)))
        body += data + b"\0" * (-len(data) % 4)
    font = bytearray(header + b"".join(records) + body)
    if b"head" in tables:
        at = offset + body.index(tables[b"head"]) if tables[b"head"] in body else None
        if at is not None:
            struct.pack_into(">I", font, at + 8, (0xB1B0AFBA - _checksum(bytes(font))) & 0xFFFFFFFF)
    return bytes(font)


def read_truetype(path: str) -> TrueType | None:
    """The TrueType font at ``path``; None where it is not one this can embed (a collection, CFF
    outlines, a table missing)."""
    try:
        with open(path, "rb") as handle:
            data = handle.read()
        version, count = struct.unpack_from(">IH", data, 0)
        if version not in (0x00010000, 0x74727565):
            return None
        tables = {}
        for n in range(count):
            tag, _, offset, length = struct.unpack_from(">4sIII", data, 12 + 16 * n)
            tables[tag] = data[offset : offset + length]
        if any(tag not in tables for tag in (b"head", b"hhea", b"hmtx", b"loca", b"glyf", b"maxp", b"cmap")):
            return None
        head, hhea = tables[b"head"], tables[b"hhea"]
        units = struct.unpack_from(">H", head, 18)[0]
        bbox = struct.unpack_from(">hhhh", head, 36)
        ascent, descent = struct.unpack_from(">hh", hhea, 4)
    except (OSError, struct.error):
        return None
    name = "".join(ch for ch in os.path.splitext(os.path.basename(path))[0] if ch.isalnum() or ch in "-_") or "Font"
    return TrueType(name, tables, units, ascent, descent, bbox)  # type: ignore[arg-type]
