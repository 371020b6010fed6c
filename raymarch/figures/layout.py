"""Composing figures with Pillow: panels in a grid, each with a title, parameter line, tick
labels and a legend; a figure title above and a caption below.

Text uses DejaVu Sans where it is installed (it has π, ∞, −, ⌊ ⌋); otherwise Pillow's own font,
with the mathematical signs written in ASCII (pi, inf, -) because that font lacks them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Sequence

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from ..io.fonts import SANS_BOLD_FONTS, SANS_FONTS, default_font, has_glyph, truetype
from ..model.text import ascii_text

Color = tuple[float, float, float]

#: The fonts :func:`get_font` tries, in order (the bold ones first for bold text).
_FONT_FILES = SANS_FONTS
_BOLD_FILES = SANS_BOLD_FONTS


@dataclass(frozen=True)
class Font:
    """A Pillow font at ``size`` pixels; ``unicode`` says whether it draws the mathematical signs
    (otherwise :meth:`text` spells them in ASCII)."""

    font: ImageFont.ImageFont | ImageFont.FreeTypeFont
    unicode: bool
    size: int
    bold: bool = False

    def text(self, text: str) -> str:
        """``text`` as this font can draw it."""
        return text if self.unicode else ascii_text(text)

    def width(self, text: str) -> float:
        """The width of ``text`` in pixels."""
        return float(self.font.getlength(self.text(text)))

    @property
    def line_height(self) -> int:
        """Pixels from one line of text to the next."""
        return int(math.ceil(self.size * 1.25))


@lru_cache(maxsize=None)
def get_font(size: int, bold: bool = False) -> Font:
    """DejaVu Sans at ``size`` pixels if it can be found, else Pillow's default font."""
    size = max(int(size), 6)
    font = truetype((_BOLD_FILES if bold else ()) + _FONT_FILES, size)
    if font is not None:
        return Font(font, has_glyph(font, "π"), size, bold)
    fallback, scalable = default_font(size)
    if not scalable:  # older Pillow: a fixed bitmap font
        return Font(fallback, False, 11)
    unicode = isinstance(fallback, ImageFont.FreeTypeFont) and has_glyph(fallback, "π")
    return Font(fallback, unicode, size)


def to_rgb8(color: Color) -> tuple[int, int, int]:
    """An sRGB colour in [0, 1] as 8-bit components."""
    return tuple(int(round(255 * min(max(c, 0.0), 1.0))) for c in color)  # type: ignore[return-value]


@dataclass
class Label:
    """Text drawn over a panel's picture at (column, row) pixels, anchored as in Pillow."""

    text: str
    x: float
    y: float
    anchor: str = "mm"


@dataclass
class Panel:
    """One picture of a figure with its words. ``info`` is free data the figure keeps about it
    (its 2D view, plane, scene), for tests and for callers that map world points to pixels."""

    image: np.ndarray
    title: str = ""
    subtitle: str = ""
    legend: Sequence[tuple[Color, str]] = ()
    labels: Sequence[Label] = ()
    info: dict = field(default_factory=dict)


@dataclass
class Placement:
    """Where a panel's picture landed in the composed figure: its top-left pixel and size."""

    panel: Panel
    x: int
    y: int
    width: int
    height: int

    def pixel(self, column: float, row: float) -> tuple[int, int]:
        """Figure pixel (column, row) of the panel pixel (column, row)."""
        return int(round(self.x + column)), int(round(self.y + row))


def wrap(font: Font, text: str, width: float) -> list[str]:
    """``text`` broken into lines no wider than ``width`` in ``font`` (paragraphs kept)."""
    lines: list[str] = []
    for paragraph in text.split("\n"):
        words = paragraph.split()
        line = ""
        for word in words:
            candidate = f"{line} {word}".strip()
            if line and font.width(candidate) > width:
                lines.append(line)
                line = word
            else:
                line = candidate
        lines.append(line)
    return lines


def _legend_rows(font: Font, legend: Sequence[tuple[Color, str]], width: float, swatch: int, pad: float = 6.0,
                 space: float = 14.0) -> list[list[tuple[Color, str]]]:
    rows: list[list[tuple[Color, str]]] = []
    row: list[tuple[Color, str]] = []
    used = 0.0
    for color, text in legend:
        need = swatch + pad + font.width(text) + space
        if row and used + need > width:
            rows.append(row)
            row, used = [], 0.0
        row.append((color, text))
        used += need
    if row:
        rows.append(row)
    return rows


@dataclass
class Text:
    """One line of text on a figure at (x, y) figure pixels, anchored as in Pillow ("la": left,
    ascender), with an optional halo (``stroke_width`` pixels of ``stroke_fill``)."""

    text: str
    x: float
    y: float
    font: Font
    fill: tuple[int, int, int]
    anchor: str = "la"
    stroke_width: int = 0
    stroke_fill: tuple[int, int, int] | None = None


@dataclass
class Stroke:
    """A line segment (a legend's swatch) from ``start`` to ``end``, ``width`` pixels wide."""

    start: tuple[float, float]
    end: tuple[float, float]
    fill: tuple[int, int, int]
    width: int


@dataclass
class Sheet:
    """A laid-out figure: its size in pixels, its background, and what is drawn on it in order
    (text, legend swatches and the panels' pictures), which the PNG, SVG and PDF all draw."""

    width: int
    height: int
    background: tuple[int, int, int]
    items: list[Text | Stroke | Placement]

    @property
    def placements(self) -> list[Placement]:
        """Where each panel's picture went, in the panels' order."""
        return [item for item in self.items if isinstance(item, Placement)]


def font_sizes(unit: float, scale: float = 1.0, text_px: float | None = None) -> tuple[int, int, int]:
    """Pixel sizes of the panel titles, the body text (captions, subtitles, tick labels and
    legends) and the figure's title: the body text at ``text_px`` where given (titles 1.25 and
    1.5 times it), else sized from the panel width ``unit`` (in 1/96-inch units) times ``scale``."""
    if text_px is not None:
        return round(1.25 * text_px), round(text_px), round(1.5 * text_px)
    # Rounded at 96 dpi first, so that a figure at any dpi has the 96-dpi figure's text sizes on paper.
    return (round(round(min(max(unit * 0.052, 10), 22)) * scale), round(round(min(max(unit * 0.042, 9), 17)) * scale),
            round(round(min(max(unit * 0.062, 12), 28)) * scale))


def compose(panels: Sequence[Panel], columns: int, title: str = "", caption: str = "",
            background: Color = (1.0, 1.0, 1.0), min_width: int = 0, scale: float = 1.0,
            text_px: float | None = None) -> tuple[np.ndarray, list[Placement]]:
    """Lay ``panels`` out in a grid of ``columns`` (centred in ``min_width`` pixels if the grid is
    narrower); returns the (H, W, 3) uint8 figure and where each panel's picture went.
    ``scale`` and ``text_px`` are :func:`layout`'s."""
    sheet = layout(panels, columns, title, caption, background, min_width, scale, text_px)
    return rasterize(sheet), sheet.placements


def rasterize(sheet: Sheet) -> np.ndarray:
    """The (H, W, 3) uint8 picture of ``sheet``, drawn with Pillow."""
    canvas = Image.new("RGB", (sheet.width, sheet.height), sheet.background)
    draw = ImageDraw.Draw(canvas)
    for item in sheet.items:
        if isinstance(item, Text):
            draw.text((item.x, item.y), item.font.text(item.text), font=item.font.font, fill=item.fill,
                      anchor=item.anchor, stroke_width=item.stroke_width, stroke_fill=item.stroke_fill)
        elif isinstance(item, Stroke):
            draw.line([item.start, item.end], fill=item.fill, width=item.width)
        else:
            image = item.panel.image
            canvas.paste(Image.fromarray(np.ascontiguousarray(image[..., :3])), (item.x, item.y))
    return np.asarray(canvas)


def layout(panels: Sequence[Panel], columns: int, title: str = "", caption: str = "",
           background: Color = (1.0, 1.0, 1.0), min_width: int = 0, scale: float = 1.0,
           text_px: float | None = None) -> Sheet:
    """Lay ``panels`` out in a grid of ``columns`` (centred in ``min_width`` pixels if the grid is
    narrower), the figure's ``title`` above and ``caption`` below (none where empty: no rows are
    kept for them). Gaps are sized for panels of 1/96-inch pixels times ``scale`` (a figure drawn
    at D dots per inch has ``scale`` D / 96); the body text is ``text_px`` pixels where given
    (see :func:`font_sizes`)."""
    panels = list(panels)
    if not panels:
        raise ValueError("a figure needs at least one panel")
    columns = max(1, min(columns, len(panels)))
    rows = math.ceil(len(panels) / columns)
    cell_w = max(p.image.shape[1] for p in panels)
    cell_h = max(p.image.shape[0] for p in panels)
    unit = max(cell_w / scale, 120)
    title_px, text_size, head_px = font_sizes(unit, scale, text_px)
    title_font = get_font(title_px)
    text_font = get_font(text_size)
    head_font = get_font(head_px, bold=True)
    gap = max(1, round(max(8, round(unit * 0.04)) * scale))
    swatch = max(10, round(text_font.size * 1.6))
    spacing = text_font.size / font_sizes(unit)[1]  # the legend's spacing grows with its text
    pad, space = 6 * spacing, 14 * spacing

    def panel_words(p: Panel) -> tuple[list[str], list[str], list[list[tuple[Color, str]]]]:
        return (wrap(title_font, p.title, cell_w) if p.title else [],
                wrap(text_font, p.subtitle, cell_w) if p.subtitle else [],
                _legend_rows(text_font, p.legend, cell_w, swatch, pad, space))

    words = [panel_words(p) for p in panels]
    top = max(len(t) * title_font.line_height + len(s) * text_font.line_height for t, s, _ in words)
    top += gap // 2 if top else 0
    bottom = max(len(lg) * text_font.line_height for _, _, lg in words)
    bottom += gap // 2 if bottom else 0
    grid_width = columns * cell_w + (columns + 1) * gap
    width = max(grid_width, int(min_width))
    left = (width - grid_width) // 2
    head_lines = wrap(head_font, title, width - 2 * gap) if title else []
    caption_lines = wrap(text_font, caption, width - 2 * gap) if caption else []
    head_h = len(head_lines) * head_font.line_height + (gap if head_lines else 0)
    caption_h = len(caption_lines) * text_font.line_height + (gap if caption_lines else 0)
    row_h = top + cell_h + bottom
    height = gap + head_h + rows * row_h + (rows - 1) * gap + gap + caption_h

    ink, grey = (20, 20, 24), (70, 70, 78)
    items: list[Text | Stroke | Placement] = []
    y = gap
    for line in head_lines:
        items.append(Text(line, width / 2, y, head_font, ink, "ma"))
        y += head_font.line_height
    y0 = gap + head_h
    for index, (panel, (title_lines, sub_lines, legend_rows)) in enumerate(zip(panels, words)):
        r, c = divmod(index, columns)
        x = left + gap + c * (cell_w + gap)
        y = y0 + r * (row_h + gap)
        ty = y
        for line in title_lines:
            items.append(Text(line, x + cell_w / 2, ty, title_font, ink, "ma"))
            ty += title_font.line_height
        for line in sub_lines:
            items.append(Text(line, x + cell_w / 2, ty, text_font, grey, "ma"))
            ty += text_font.line_height
        ph, pw = panel.image.shape[:2]
        ix = x + (cell_w - pw) // 2
        iy = y + top + (cell_h - ph) // 2
        items.append(Placement(panel, ix, iy, pw, ph))
        for label in panel.labels:
            items.append(Text(label.text, ix + label.x, iy + label.y, text_font, ink, label.anchor,
                              max(1, text_font.size // 7), (255, 255, 255)))
        ly = y + top + cell_h + gap // 2
        for legend_row in legend_rows:
            total = sum(swatch + pad + text_font.width(t) + space for _, t in legend_row) - space
            lx = x + (cell_w - total) / 2
            for color, text in legend_row:
                mid = ly + text_font.line_height / 2
                line_width = max(2, text_font.size // 5)
                items.append(Stroke((lx, mid), (lx + swatch, mid), to_rgb8(color), line_width))
                items.append(Text(text, lx + swatch + pad, mid, text_font, ink, "lm"))
                lx += swatch + pad + text_font.width(text) + space
            ly += text_font.line_height
    cy = height - caption_h
    for line in caption_lines:
        items.append(Text(line, gap, cy, text_font, grey))
        cy += text_font.line_height
    return Sheet(width, height, to_rgb8(background), items)
