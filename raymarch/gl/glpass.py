"""One base for every GL object raymarch makes: explicit resources, released once, by their owner.

:class:`GLResource` is the lifecycle (``release``, ``with``, a clear error after release);
:class:`GLPass` adds what every fullscreen pass shares: a context made current re-entrantly, a
program cache keyed by specialisation, the viewport size check, uniform setting, framebuffers
kept by size, and reading a pass back as a numpy array.
"""

from __future__ import annotations

from contextlib import contextmanager
from typing import Any, ContextManager, Iterator, Mapping

import moderngl
import numpy as np

from ..model.errors import ParameterError
from ..model.values import is_integer, shown
from .context import create_context, release_framebuffer
from .shaders import explain_log, load_source, source_names, with_defines

#: Framebuffers kept per pass: tile sizes vary at a picture's edges, so a few are reused.
MAX_TARGETS = 4
#: Programs kept per pass (each specialisation, and each generated surface, is one).
MAX_PROGRAMS = 48


class ReleasedError(RuntimeError):
    """A GL object used after :meth:`GLResource.release`."""


class ShaderError(RuntimeError):
    """A program that does not compile or link; the log names the source files and lines."""


class GLResource:
    """Something that holds GL objects and releases them exactly once."""

    _released = False

    def _release(self) -> None:
        """Free what the object holds (called once, by :meth:`release`)."""

    def release(self) -> None:
        """Free every GL object this holds; calling it again does nothing."""
        if self._released:
            return
        self._released = True
        self._release()

    @property
    def released(self) -> bool:
        """Whether :meth:`release` has run."""
        return self._released

    def check_alive(self) -> None:
        """Raise :class:`ReleasedError` once released, instead of failing deep inside moderngl."""
        if self._released:
            raise ReleasedError(f"this {type(self).__name__} has been released; make a new one")

    def __enter__(self) -> Any:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def check_size(size: Any, limit: int) -> tuple[int, int]:
    """``size`` as (width, height) if both lie in 1..``limit``, else a ParameterError."""
    try:
        width, height = size
    except (TypeError, ValueError):
        raise ParameterError("size", f"{shown(size)} is not WIDTHxHEIGHT") from None
    if not (is_integer(width) and is_integer(height)):  # 64.9 is refused, not truncated
        raise ParameterError("size", f"{shown(size)} is not WIDTHxHEIGHT in whole numbers")
    width, height = int(width), int(height)
    if not (1 <= width <= limit and 1 <= height <= limit):
        raise ParameterError("size", f"{width}x{height} is outside 1..{limit} pixels per side")
    return width, height


def set_uniforms(program: moderngl.Program, uniforms: Mapping[str, Any]) -> None:
    """Set every uniform ``program`` reads; the compiler drops the ones a pass does not use."""
    for name, value in uniforms.items():
        if name in program:
            program[name].value = value  # type: ignore[union-attr]


class GLPass(GLResource):
    """Fullscreen-triangle programs on a context, drawn into framebuffers.

    Pass ``ctx`` to draw into a context someone else made (a window, or a shared headless one);
    otherwise a headless context is created with ``backend`` (on EGL ``device``, if given) and
    released with the pass.
    Subclasses name their ``fragment`` shader and may specialise it per draw through
    :meth:`program_for`'s defines.
    """

    fragment = "raymarch.frag"
    vertex = "fullscreen.vert"

    def __init__(self, ctx: moderngl.Context | None = None, backend: str = "auto", device: int | None = None) -> None:
        self._owns_context = ctx is None
        self.ctx = create_context(backend, device) if ctx is None else ctx
        self._programs: dict[tuple[tuple[str, Any], ...], tuple[moderngl.Program, moderngl.VertexArray]] = {}
        self._targets: dict[tuple[int, int, str], moderngl.Framebuffer] = {}
        self._entered = 0
        self._last_drawn: tuple[dict[str, Any] | None, str] = (None, "")
        try:
            with self.current():
                # Read while current: queries outside the context read zeros (and moderngl caches them).
                info = self.ctx.info
                self.renderer_name = str(info["GL_RENDERER"])
                self.max_size = int(min(info["GL_MAX_VIEWPORT_DIMS"]))
        except Exception:
            if self._owns_context:
                self.ctx.release()
            raise

    def current(self) -> ContextManager[moderngl.Context]:
        """Make the context current for a block. Re-entrant: leaving an inner ``with ctx`` would
        otherwise un-bind the context in the middle of the outer block's work."""
        self.check_alive()
        return self._made_current()

    @contextmanager
    def _made_current(self) -> Iterator[moderngl.Context]:
        if self._entered:
            self._entered += 1
            try:
                yield self.ctx
            finally:
                self._entered -= 1
            return
        with self.ctx:
            self._entered = 1
            try:
                yield self.ctx
            finally:
                self._entered = 0

    def check_size(self, size: Any) -> tuple[int, int]:
        """``size`` as (width, height) within the GL viewport limit."""
        self.check_alive()
        return check_size(size, self.max_size)

    def program_for(self, defines: Mapping[str, Any] | None = None,
                    prelude: str = "") -> tuple[moderngl.Program, moderngl.VertexArray]:
        """The program specialised by ``defines`` (and generated GLSL ``prelude``), compiled on
        first use and kept: switching back and forth between specialisations never recompiles."""
        key = (*sorted((defines or {}).items()), ("prelude", prelude))
        if key not in self._programs:
            while len(self._programs) >= MAX_PROGRAMS:  # generated surfaces could pile up
                program, vao = self._programs.pop(next(iter(self._programs)))
                vao.release()
                program.release()
            with self.current():
                fragment = with_defines(load_source(self.fragment), dict(defines or {}), prelude)
                try:
                    program = self.ctx.program(vertex_shader=load_source(self.vertex), fragment_shader=fragment)
                except moderngl.Error as error:
                    names = source_names(self.fragment) if "fragment" in str(error).lower() else source_names(self.vertex)
                    raise ShaderError(explain_log(str(error), names)) from None
                self._programs[key] = (program, self.ctx.vertex_array(program, []))  # type: ignore[index]
        return self._programs[key]

    @property
    def program(self) -> moderngl.Program:
        """The program drawn with last (before any draw, the one without specialisation)."""
        defines, prelude = self._last_drawn
        return self.program_for(defines, prelude)[0]

    def target(self, width: int, height: int, kind: str = "color") -> moderngl.Framebuffer:
        """A framebuffer of ``width`` x ``height``: 8-bit ``color`` or float32 ``data``; kept for reuse."""
        key = (width, height, kind)
        if key not in self._targets:
            while len(self._targets) >= MAX_TARGETS:
                release_framebuffer(self._targets.pop(next(iter(self._targets))))
            texture = self.ctx.texture((width, height), 4, dtype="f1" if kind == "color" else "f4")
            self._targets[key] = self.ctx.framebuffer(color_attachments=[texture])
        return self._targets[key]

    def draw_program(self, defines: Mapping[str, Any] | None, uniforms: Mapping[str, Any],
                     framebuffer: moderngl.Framebuffer, prelude: str = "") -> None:
        """One fullscreen triangle of the program for ``defines`` into ``framebuffer``'s viewport."""
        with self.current():
            program, vao = self.program_for(defines, prelude)
            self._last_drawn = (dict(defines) if defines else None, prelude)
            set_uniforms(program, uniforms)
            framebuffer.use()
            vao.render(moderngl.TRIANGLES, vertices=3)

    def read(self, framebuffer: moderngl.Framebuffer, size: tuple[int, int], data: bool) -> np.ndarray:
        """``framebuffer`` read back as (H, W, 4) uint8 or float32, row 0 at the bottom (GL's order)."""
        raw = framebuffer.read(components=4, dtype="f4" if data else "f1")
        return np.frombuffer(raw, np.float32 if data else np.uint8).reshape(size[1], size[0], 4)

    def run(self, uniforms: Mapping[str, Any], size: tuple[int, int], data: bool = False,
            defines: Mapping[str, Any] | None = None, prelude: str = "") -> np.ndarray:
        """Draw once over a picture of ``size``; (H, W, 4) uint8 or float32, row 0 at the top."""
        width, height = self.check_size(size)
        with self.current():
            framebuffer = self.target(width, height, "data" if data else "color")
            self.draw_program(defines, uniforms, framebuffer, prelude)
            image = self.read(framebuffer, (width, height), data)
        return np.ascontiguousarray(image[::-1])

    def _release(self) -> None:
        with self._made_current():  # the last use: current() refuses a released pass
            self._release_resources()
            for target in self._targets.values():
                release_framebuffer(target)
            self._targets.clear()
            for program, vao in self._programs.values():
                vao.release()
                program.release()
            self._programs.clear()
        if self._owns_context:
            self.ctx.release()

    def _release_resources(self) -> None:
        """Free a subclass's own GL objects (textures, buffers) while the context is current."""
