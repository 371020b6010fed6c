"""Figures as PDF: what :func:`.vector.drawing` draws, as one PDF page of the figure's size on
paper, written without a PDF library.

Curves and fills are PDF paths in their panels' world coordinates (under one ``cm`` per panel),
sphere-traced panels Flate-compressed images, and the text is text: DejaVu Sans embedded as a
TrueType CID font (Identity-H, glyph ids as codes) holding only the glyphs the page uses, with a
ToUnicode map so the words can be searched and copied. Where no TrueType font was found the text
is Helvetica, spelt in ASCII. The document information names the figure, its caption and the
command that makes it.
"""

from __future__ import annotations

import math
import string
import zlib
from typing import Sequence

import numpy as np

from ..io.fonts import TrueType, read_truetype
from ..model.text import ascii_text
from ..version import __version__
from .layout import Font, Placement, Sheet, Stroke, Text
from .vector import Dots, Group, Shape, baseline, drawing

#: Bézier handle length of a quarter circle, per radius.
KAPPA = 4.0 * (math.sqrt(2.0) - 1.0) / 3.0


def _n(value: float) -> str:
    """A number as PDF writes it: plain decimals (PDF has no exponents), at most 10 places."""
    text = f"{float(value):.10f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _rgb(rgb: Sequence[float] | Sequence[int]) -> str:
    return " ".join(_n(float(c) if isinstance(c, float) else int(c) / 255.0) for c in rgb[:3])


def _string(text: str) -> bytes:
    """A PDF text string: UTF-16BE with its byte order mark, in hex."""
    return b"<FEFF" + text.encode("utf-16-be").hex().upper().encode() + b">"


def _latin(text: str) -> bytes:
    """A literal string of Latin-1 text (the fallback font's), escaped."""
    data = ascii_text(text).encode("latin-1", "replace")
    return b"(" + data.replace(b"\\", b"\\\\").replace(b"(", b"\\(").replace(b")", b"\\)") + b")"


class _Document:
    """The objects of a PDF file, numbered from 1 as they are added."""

    def __init__(self) -> None:
        self.objects: list[bytes] = []

    def reserve(self) -> int:
        """The number of an object whose body comes later (:meth:`put`)."""
        self.objects.append(b"")
        return len(self.objects)

    def put(self, number: int, body: bytes) -> int:
        """Set object ``number``'s body."""
        self.objects[number - 1] = body
        return number

    def add(self, body: bytes) -> int:
        """A new object; its number."""
        return self.put(self.reserve(), body)

    def stream(self, data: bytes, entries: bytes = b"", compress: bool = True) -> int:
        """A new stream object (Flate-compressed unless not ``compress``)."""
        if compress:
            data, entries = zlib.compress(data, 9), entries + b" /Filter /FlateDecode"
        return self.add(b"<< /Length %d%s >>\nstream\n" % (len(data), entries) + data + b"\nendstream")

    def file(self, root: int, info: int) -> bytes:
        """The whole file, with its cross-reference table and trailer."""
        out = bytearray(b"%PDF-1.4\n%\xe2\xe3\xcf\xd3\n")
        offsets = []
        for number, body in enumerate(self.objects, start=1):
            offsets.append(len(out))
            out += b"%d 0 obj\n" % number + body + b"\nendobj\n"
        xref = len(out)
        out += b"xref\n0 %d\n0000000000 65535 f \n" % (len(self.objects) + 1)
        out += b"".join(b"%010d 00000 n \n" % offset for offset in offsets)
        out += b"trailer\n<< /Size %d /Root %d 0 R /Info %d 0 R >>\nstartxref\n%d\n%%%%EOF\n" % (
            len(self.objects) + 1, root, info, xref)
        return bytes(out)


class _FontUse:
    """One font of the page: the TrueType file (None: Helvetica), its resource name and the glyphs used."""

    def __init__(self, font: Font, name: str) -> None:
        path = getattr(font.font, "path", None)
        self.truetype: TrueType | None = read_truetype(path) if isinstance(path, str) else None
        self.name = name
        self.bold = font.bold
        self.used: dict[int, str] = {}

    def encode(self, text: str, size: float) -> tuple[bytes, float]:
        """``text`` as a string for ``Tj`` and its width at ``size`` (page units)."""
        if self.truetype is None:
            font = _fallback_width(text, size)
            return _latin(text), font
        glyphs = [self.truetype.glyph(ch) for ch in text]
        for glyph, ch in zip(glyphs, text):
            self.used.setdefault(glyph, ch)
        width = sum(self.truetype.advance(g) for g in glyphs) * size / self.truetype.units_per_em
        return b"<" + "".join(f"{g:04X}" for g in glyphs).encode() + b">", width

    def objects(self, document: _Document) -> int:
        """Add the font's objects; the number of the font dictionary."""
        if self.truetype is None:
            base = b"/Helvetica-Bold" if self.bold else b"/Helvetica"
            return document.add(b"<< /Type /Font /Subtype /Type1 /BaseFont %s /Encoding /WinAnsiEncoding >>" % base)
        tt = self.truetype
        glyphs = sorted(self.used)
        tag = "".join(string.ascii_uppercase[(g * 7 + n) % 26] for n, g in enumerate((glyphs + [0] * 6)[:6]))
        base = f"/{tag}+{tt.name}".encode()
        per_mille = lambda v: int(round(v * 1000.0 / tt.units_per_em))  # noqa: E731
        raw = tt.subset(set(glyphs))
        file = document.stream(raw, b" /Length1 %d" % len(raw))
        bbox = " ".join(str(per_mille(v)) for v in tt.bbox).encode()
        descriptor = document.add(
            b"<< /Type /FontDescriptor /FontName %s /Flags 32 /FontBBox [%s] /ItalicAngle 0 /Ascent %d /Descent %d "
            b"/CapHeight %d /StemV %d /FontFile2 %d 0 R >>" % (base, bbox, per_mille(tt.ascent), per_mille(tt.descent),
                                                              per_mille(tt.ascent), 120 if self.bold else 80, file))
        widths = b" ".join(b"%d [%d]" % (g, per_mille(tt.advance(g))) for g in glyphs)
        cid = document.add(
            b"<< /Type /Font /Subtype /CIDFontType2 /BaseFont %s /CIDSystemInfo << /Registry (Adobe) /Ordering (Identity) "
            b"/Supplement 0 >> /FontDescriptor %d 0 R /W [%s] /CIDToGIDMap /Identity >>" % (base, descriptor, widths))
        pairs = b"\n".join(b"<%04X> <%s>" % (g, self.used[g].encode("utf-16-be").hex().upper().encode()) for g in glyphs)
        cmap = (b"/CIDInit /ProcSet findresource begin\n12 dict begin\nbegincmap\n/CIDSystemInfo << /Registry (Adobe) "
                b"/Ordering (UCS) /Supplement 0 >> def\n/CMapName /Adobe-Identity-UCS def\n/CMapType 2 def\n"
                b"1 begincodespacerange\n<0000> <FFFF>\nendcodespacerange\n%d beginbfchar\n%s\nendbfchar\n"
                b"endcmap\nCMapName currentdict /CMap defineresource pop\nend\nend" % (len(glyphs), pairs))
        unicode = document.stream(cmap)
        return document.add(b"<< /Type /Font /Subtype /Type0 /BaseFont %s /Encoding /Identity-H /DescendantFonts [%d 0 R] "
                            b"/ToUnicode %d 0 R >>" % (base, cid, unicode))


def _fallback_width(text: str, size: float) -> float:
    """Helvetica's width of ``text``, estimated: half an em for each character."""
    return 0.55 * size * len(ascii_text(text))


class _Page:
    """The content stream of the page and the resources it uses."""

    def __init__(self) -> None:
        self.ops: list[str | bytes] = []
        self.fonts: dict[bool, _FontUse] = {}
        self.images: list[Placement] = []
        self.alphas: dict[float, str] = {}

    def text(self, item: Text) -> None:
        """Draw one line of text (its halo first, where it has one)."""
        if item.font.bold not in self.fonts:
            self.fonts[item.font.bold] = _FontUse(item.font, f"F{len(self.fonts)}")
        use = self.fonts[item.font.bold]
        data, width = use.encode(item.text, item.font.size)
        x = item.x - {"m": 0.5, "r": 1.0}.get(item.anchor[0], 0.0) * width
        y = baseline(item)
        place = f"BT /{use.name} {item.font.size} Tf 1 0 0 -1 {_n(x)} {_n(y)} Tm "
        if item.stroke_width and item.stroke_fill is not None:
            self.ops.append(f"q {_rgb(item.stroke_fill)} RG {_n(2 * item.stroke_width)} w 1 j 1 Tr {place}".encode() + data
                            + b" Tj ET Q")
        self.ops.append(f"{_rgb(item.fill)} rg {place}".encode() + data + b" Tj ET")

    def add(self, element: Text | Stroke | Placement | Group | Shape | Dots) -> None:
        """Draw ``element``."""
        if isinstance(element, Text):
            self.text(element)
        elif isinstance(element, Stroke):
            (x1, y1), (x2, y2) = element.start, element.end
            self.ops.append(f"{_rgb(element.fill)} RG {element.width} w 0 J {_n(x1)} {_n(y1)} m {_n(x2)} {_n(y2)} l S")
        elif isinstance(element, Placement):
            self.images.append(element)
            self.ops.append(f"q {element.width} 0 0 {-element.height} {element.x} {element.y + element.height} cm "
                            f"/Im{len(self.images)} Do Q")
        elif isinstance(element, Group):
            a, d, e, f = element.matrix
            x, y, w, h = element.clip
            self.ops.append(f"q {_n(a)} 0 0 {_n(d)} {_n(e)} {_n(f)} cm {_n(x)} {_n(y)} {_n(w)} {_n(h)} re W n")
            for child in element.children:
                self.add(child)
            self.ops.append("Q")
        elif isinstance(element, Dots):
            r, k = element.radius, element.radius * KAPPA
            for cx, cy in element.points:
                self.ops.append(
                    f"{_rgb(element.fill)} rg {_n(cx + r)} {_n(cy)} m {_n(cx + r)} {_n(cy + k)} {_n(cx + k)} {_n(cy + r)} "
                    f"{_n(cx)} {_n(cy + r)} c {_n(cx - k)} {_n(cy + r)} {_n(cx - r)} {_n(cy + k)} {_n(cx - r)} {_n(cy)} c "
                    f"{_n(cx - r)} {_n(cy - k)} {_n(cx - k)} {_n(cy - r)} {_n(cx)} {_n(cy - r)} c {_n(cx + k)} {_n(cy - r)} "
                    f"{_n(cx + r)} {_n(cy - k)} {_n(cx + r)} {_n(cy)} c f")
        else:
            self.shape(element)

    def shape(self, shape: Shape) -> None:
        """Stroke and/or fill the polylines of ``shape``."""
        path = []
        for points, closed in shape.lines:
            if len(points) == 0:
                continue
            path.append(f"{_n(points[0][0])} {_n(points[0][1])} m")
            path += [f"{_n(x)} {_n(y)} l" for x, y in points[1:]]
            if closed:
                path.append("h")
        if not path:
            return
        state = []
        if shape.opacity < 1.0:
            name = self.alphas.setdefault(shape.opacity, f"GA{len(self.alphas)}")
            state.append(f"/{name} gs")
        if shape.fill is not None:
            state.append(f"{_rgb(shape.fill)} rg")
        if shape.stroke is not None:
            state.append(f"{_rgb(shape.stroke)} RG {_n(shape.width)} w " + ("1 J 1 j" if shape.round else "0 J 0 j"))
        paint = "B" if shape.fill is not None and shape.stroke is not None else "f" if shape.fill is not None else "S"
        self.ops.append("q " + " ".join(state) + "\n" + "\n".join(path) + f"\n{paint} Q")


def _image(document: _Document, placement: Placement) -> int:
    pixels = np.ascontiguousarray(placement.panel.image[..., :3], dtype=np.uint8)
    return document.stream(pixels.tobytes(), b" /Type /XObject /Subtype /Image /Width %d /Height %d /ColorSpace /DeviceRGB "
                           b"/BitsPerComponent 8" % (pixels.shape[1], pixels.shape[0]))


def figure_pdf(sheet: Sheet, dpi: float, title: str = "", caption: str = "", metadata: dict[str, str] | None = None) -> bytes:
    """The PDF of a laid-out figure drawn at ``dpi`` (which sets its page size: the sheet's pixels at
    ``dpi``), with ``title``, ``caption`` and ``metadata`` in its document information."""
    scale = 72.0 / dpi
    width, height = sheet.width * scale, sheet.height * scale
    page = _Page()
    page.ops.append(f"{_n(scale)} 0 0 {_n(-scale)} 0 {_n(height)} cm")  # the sheet's pixels, y down
    page.ops.append(f"{_rgb(sheet.background)} rg 0 0 {sheet.width} {sheet.height} re f")
    for element in drawing(sheet):
        page.add(element)
    document = _Document()
    catalog, pages = document.reserve(), document.reserve()
    content = document.stream(b"\n".join(op.encode() if isinstance(op, str) else op for op in page.ops))
    fonts = b" ".join(b"/%s %d 0 R" % (use.name.encode(), use.objects(document)) for use in page.fonts.values())
    images = b" ".join(b"/Im%d %d 0 R" % (n, _image(document, p)) for n, p in enumerate(page.images, start=1))
    alphas = b" ".join(b"/%s << /Type /ExtGState /CA %s /ca %s >>" % (name.encode(), _n(a).encode(), _n(a).encode())
                       for a, name in page.alphas.items())
    resources = b"<< /Font << %s >> /XObject << %s >> /ExtGState << %s >> >>" % (fonts, images, alphas)
    page_object = document.add(b"<< /Type /Page /Parent %d 0 R /MediaBox [0 0 %s %s] /Contents %d 0 R /Resources %s >>" % (
        pages, _n(width).encode(), _n(height).encode(), content, resources))
    document.put(pages, b"<< /Type /Pages /Kids [%d 0 R] /Count 1 >>" % page_object)
    document.put(catalog, b"<< /Type /Catalog /Pages %d 0 R >>" % pages)
    entries = [(b"Title", title), (b"Subject", caption), (b"Creator", f"raymarch {__version__}"),
               (b"Producer", f"raymarch {__version__}")]
    entries += [(b"Raymarch" + key.capitalize().encode(), value) for key, value in (metadata or {}).items()]
    info = document.add(b"<< " + b" ".join(b"/%s %s" % (key, _string(value)) for key, value in entries) + b" >>")
    return document.file(catalog, info)
