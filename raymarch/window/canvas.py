"""The window's canvases: framebuffers the frames are traced into, and the pass that puts one
on the window's back buffer (texel for pixel, or a preview stretched over it)."""

from __future__ import annotations

from typing import Any

import moderngl

from ..gl.context import release_framebuffer
from ..gl.glpass import GLResource
from ..gl.shaders import load_source


class Canvas(GLResource):
    """An RGBA8 framebuffer the size of the window's framebuffer."""

    def __init__(self, ctx: moderngl.Context, size: tuple[int, int]):
        self.size = size
        self.texture = ctx.texture(size, 4)
        self.framebuffer = ctx.framebuffer(color_attachments=[self.texture])

    def _release(self) -> None:
        release_framebuffer(self.framebuffer)


class Blit(GLResource):
    """Puts a canvas on the window's back buffer: texel for pixel, or stretched from its corner."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.program = ctx.program(vertex_shader=load_source("fullscreen.vert"), fragment_shader=load_source("blit.frag"))
        self.vao = ctx.vertex_array(self.program, [])

    def draw(self, canvas: Canvas, exact: bool, extent: tuple[int, int], size: tuple[int, int], rows: int) -> None:
        """Draw ``canvas`` over the top ``rows`` rows of a back buffer of ``size``; unless
        ``exact``, its corner of ``extent`` texels is stretched over the whole picture."""
        width, height = size
        screen = self.ctx.screen
        screen.viewport = (0, height - rows, width, rows)
        screen.use()
        canvas.texture.filter = (self.ctx.NEAREST, self.ctx.NEAREST) if exact else (self.ctx.LINEAR, self.ctx.LINEAR)
        canvas.texture.use(0)
        values: dict[str, Any] = {"u_image": 0, "u_exact": exact}
        if not exact:
            values.update(u_target=(float(width), float(height)), u_extent=(float(extent[0]), float(extent[1])))
        for name, value in values.items():
            self.program[name].value = value  # type: ignore[union-attr]
        self.vao.render(vertices=3)

    def _release(self) -> None:
        self.vao.release()
        self.program.release()
