"""The window's text overlay: glyphs that Pillow rasterises into one texture, drawn as quads.

:class:`FontAtlas` and :func:`layout` are plain numpy (testable without GL); :class:`Overlay`
owns the GL objects of one context and releases them. Text is spelled in ASCII first
(:func:`raymarch.model.text.ascii_text`); the font is the first monospaced one
:mod:`raymarch.io.fonts` finds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import moderngl
import numpy as np
from PIL import Image, ImageDraw

from ..io.fonts import MONO_FONTS, find_font
from ..model.text import ascii_text
from .glpass import GLResource
from .shaders import load_source

#: Printable ASCII; everything the overlay writes.
CHARACTERS = "".join(chr(c) for c in range(32, 127))
#: Floats per vertex: x, y (pixels from the top left), u, v (atlas), r, g, b, a.
VERTEX_FLOATS = 8
TEXT_COLOR = (0.95, 0.95, 0.92, 1.0)
DIM_COLOR = (0.70, 0.76, 0.84, 1.0)
MESSAGE_COLOR = (1.0, 0.85, 0.40, 1.0)
PANEL_COLOR = (0.0, 0.0, 0.0, 0.55)


@dataclass(frozen=True)
class FontAtlas:
    """One glyph per cell of a single-channel image; ``solid`` is a patch of full coverage
    (for panels)."""

    image: np.ndarray                          # (H, W) uint8 coverage, row 0 at the top
    cells: dict[str, tuple[int, int, int, int]]  # glyph -> x, y, width, height in the image
    advance: dict[str, float]                  # glyph -> pen advance in pixels
    line_height: int
    solid: tuple[float, float]                 # texel centre of the solid patch

    @classmethod
    def build(cls, pixels: int = 13, font: Any = None) -> "FontAtlas":
        """The atlas of every printable ASCII character in ``font`` (default: a monospaced font
        at ``pixels``)."""
        font = font if font is not None else find_font(MONO_FONTS, pixels)
        boxes = {ch: font.getbbox(ch) for ch in CHARACTERS}
        try:
            ascent, descent = font.getmetrics()
            height = int(ascent + descent)
        except AttributeError:  # bitmap fonts have no metrics: measure the glyphs
            height = int(max(b[3] for b in boxes.values()))
        advance = {ch: float(font.getlength(ch)) for ch in CHARACTERS}
        cell_w = int(math.ceil(max(max(b[2] for b in boxes.values()), max(advance.values())))) + 1
        cell_h = max(height, int(max(b[3] for b in boxes.values()))) + 1
        columns = 16
        rows = math.ceil((len(CHARACTERS) + 1) / columns)
        image = Image.new("L", (columns * cell_w, rows * cell_h), 0)
        draw = ImageDraw.Draw(image)
        cells: dict[str, tuple[int, int, int, int]] = {}
        for index, ch in enumerate(CHARACTERS):
            x, y = (index % columns) * cell_w, (index // columns) * cell_h
            draw.text((x, y), ch, font=font, fill=255)
            cells[ch] = (x, y, cell_w, cell_h)
        last = len(CHARACTERS)
        sx, sy = (last % columns) * cell_w, (last // columns) * cell_h
        draw.rectangle((sx, sy, sx + 3, sy + 3), fill=255)
        return cls(np.asarray(image, dtype=np.uint8).copy(), cells, advance, cell_h, (sx + 1.5, sy + 1.5))

    def width(self, text: str) -> float:
        """The pen advance of ``text`` in pixels (unknown characters as '?')."""
        return sum(self.advance.get(ch, self.advance["?"]) for ch in text)


def _quad(x0: float, y0: float, x1: float, y1: float, u0: float, v0: float, u1: float, v1: float,
          color: Sequence[float]) -> list[list[float]]:
    corners = [(x0, y0, u0, v0), (x1, y0, u1, v0), (x1, y1, u1, v1), (x0, y0, u0, v0), (x1, y1, u1, v1), (x0, y1, u0, v1)]
    return [[*corner, *color] for corner in corners]


def layout(atlas: FontAtlas, lines: Sequence[tuple[str, Sequence[float]]], origin: tuple[float, float] = (8.0, 8.0),
           padding: float = 6.0, panel: Sequence[float] = PANEL_COLOR) -> np.ndarray:
    """Vertices (N, VERTEX_FLOATS) float32 for a panel of colour ``panel`` holding ``lines`` of
    (text, colour): two triangles per glyph, pixel coordinates from the top left of the window,
    atlas coordinates in texels."""
    ox, oy = origin
    lines = [(ascii_text(text), color) for text, color in lines]
    width = max((atlas.width(text) for text, _ in lines), default=0.0)
    height = atlas.line_height * len(lines)
    su, sv = atlas.solid
    vertices = _quad(ox - padding, oy - padding, ox + width + padding, oy + height + padding, su, sv, su, sv, panel)
    for row, (text, color) in enumerate(lines):
        pen, top = float(ox), float(oy + row * atlas.line_height)
        for ch in text:
            if ch not in atlas.cells:
                ch = "?"
            if ch != " ":
                x, y, w, h = atlas.cells[ch]
                left = round(pen)
                vertices += _quad(left, top, left + w, top + h, x, y, x + w, y + h, color)
            pen += atlas.advance[ch]
    return np.asarray(vertices, dtype=np.float32).reshape(-1, VERTEX_FLOATS)


class Overlay(GLResource):
    """Draws text panels into the current framebuffer of ``ctx`` (blended over the frame)."""

    def __init__(self, ctx: moderngl.Context, pixels: int = 13):
        self.ctx = ctx
        self.program = ctx.program(vertex_shader=load_source("overlay.vert"), fragment_shader=load_source("overlay.frag"))
        self.texture: moderngl.Texture | None = None
        self.pixels = 0
        self.atlas: FontAtlas | None = None
        self.buffer = ctx.buffer(reserve=64 * 1024, dynamic=True)
        self.vao = ctx.vertex_array(self.program, [(self.buffer, "2f 2f 4f", "in_position", "in_texel", "in_color")])
        self.set_font_size(pixels)

    def set_font_size(self, pixels: int) -> None:
        """Rasterise the font at ``pixels`` (at least 6) into the atlas texture, unless it already is."""
        self.check_alive()
        pixels = max(int(pixels), 6)
        if pixels == self.pixels:
            return
        self.atlas = FontAtlas.build(pixels)
        if self.texture is not None:
            self.texture.release()
        h, w = self.atlas.image.shape
        self.texture = self.ctx.texture((w, h), 1, self.atlas.image.tobytes(), alignment=1)
        self.texture.filter = (self.ctx.NEAREST, self.ctx.NEAREST)
        self.pixels = pixels

    def draw(self, lines: Sequence[tuple[str, Sequence[float]]], screen_size: tuple[int, int], opacity: float = 1.0) -> None:
        """Draw a panel of ``lines`` (text, colour) at the top left of a framebuffer of ``screen_size``;
        ``opacity`` scales the panel's (a fading hint)."""
        self.check_alive()
        assert self.atlas is not None and self.texture is not None
        panel = (*PANEL_COLOR[:3], PANEL_COLOR[3] * opacity)
        vertices = layout(self.atlas, lines, origin=(round(self.pixels * 0.8), round(self.pixels * 0.8)), panel=panel)
        data = vertices.tobytes()
        if len(data) > self.buffer.size:
            self.buffer.orphan(2 * len(data))
        self.buffer.write(data)
        h, w = self.atlas.image.shape
        self.program["u_screen"].value = (float(screen_size[0]), float(screen_size[1]))  # type: ignore[union-attr]
        self.program["u_atlas_size"].value = (float(w), float(h))  # type: ignore[union-attr]
        self.program["u_atlas"].value = 0  # type: ignore[union-attr]
        self.texture.use(0)
        self.ctx.enable(self.ctx.BLEND)
        self.ctx.blend_func = self.ctx.SRC_ALPHA, self.ctx.ONE_MINUS_SRC_ALPHA
        try:
            self.vao.render(vertices=len(vertices))
        finally:
            self.ctx.disable(self.ctx.BLEND)

    def _release(self) -> None:
        """Free the vertex array, buffer, atlas texture and program (the context must be current)."""
        for thing in (self.vao, self.buffer, self.texture, self.program):
            if thing is not None:
                thing.release()
        self.texture = None
