"""``raymarch view``: the scene in a GLFW window, explored with the mouse and keys.

The window is only another place for frames to go: it draws through the same
:class:`~raymarch.renderer.Renderer` as the headless path, into the GL context that GLFW made.
While the camera or a parameter moves, frames are traced at a reduced resolution (chosen to
keep about :data:`PREVIEW_BUDGET_S` per frame) and stretched over the window; once input
stops, the full-resolution frame is traced in strips of rows, between which input is still
read, and shown when complete. A full-resolution frame is copied texel for pixel, so what the
window shows, and what its screenshots hold, is what ``raymarch render`` writes.

With a section plane on (the X key, ``--section``), the same frames (previews, strips, full
frames) are drawn by :meth:`raymarch.sections.SectionRenderer.draw_cut` instead, in the same
context: the surface cut by the plane, the section curve and the matching squircle on it.

GLFW is imported only when a window is opened, so ``raymarch render`` works where GLFW's
library is missing.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..gl.uniforms import OUTPUT_COLOR
from ..io.output import OutputError, check_writable, write_picture
from ..model.camera import Camera
from ..model.errors import ParameterError
from ..model.scene import Scene
from ..model.tracing import Tracing

#: Seconds a reduced-resolution frame should take; its resolution follows the measured cost.
PREVIEW_BUDGET_S = 1.0 / 30.0
#: Seconds of full-resolution tracing between two looks at the input while refining.
REFINE_BUDGET_S = 0.05
MIN_PREVIEW_SCALE = 1.0 / 8.0
#: Longest frame step fed to the motion; a stall longer than this does not become a jump.
MAX_DT = 0.25
IDLE_WAIT_S = 0.1  # wait for input this long at most when there is nothing to draw
OVERLAY_PIXELS = 13  # font size at content scale 1
DISPLAY_RETRY_S = 1.5  # how long a named display that refuses the connection is tried again


class NoDisplayError(Exception):
    """GLFW cannot reach a display (no DISPLAY, or a server that does not answer)."""


@dataclass
class FrameStats:
    """What the last traced frame was, for the overlay and for timing."""

    kind: str = ""            # "full", "preview" or "refine"
    size: tuple[int, int] = (0, 0)
    trace_ms: float = 0.0     # tracing time of the last traced frame (or strip total)
    frames: int = 0           # frames put on the screen
    frame_ms: float = 0.0     # smoothed time between frames put on the screen


class _Canvas:
    """An RGBA8 framebuffer the size of the window's framebuffer."""

    def __init__(self, ctx: Any, size: tuple[int, int]):
        self.size = size
        self.texture = ctx.texture(size, 4)
        self.framebuffer = ctx.framebuffer(color_attachments=[self.texture])

    def release(self) -> None:
        self.framebuffer.release()  # releasing a framebuffer leaves its attachment alive
        self.texture.release()


class _GlfwLoader:
    """Hands moderngl the window's GL functions, and makes the window's context current for
    ``with ctx:`` blocks through GLFW (which keeps GLFW's own idea of the current context right,
    whatever API, GLX or EGL, it made the context with)."""

    def __init__(self, glfw: Any, window: Any):
        self._glfw, self._window = glfw, window
        self._previous: list[Any] = []

    def load_opengl_function(self, name: str) -> int:
        return self._glfw.get_proc_address(name) or 0

    def load(self, name: str) -> int:  # older moderngl spelling
        return self.load_opengl_function(name)

    def __enter__(self) -> None:
        self._previous.append(self._glfw.get_current_context())
        self._glfw.make_context_current(self._window)

    def __exit__(self, *exc: Any) -> None:
        self._glfw.make_context_current(self._previous.pop() if self._previous else None)

    def release(self) -> None:  # GLFW destroys the context with the window
        pass


def _glfw() -> Any:
    try:
        import glfw
    except ImportError as error:  # pyGLFW raises ImportError when libglfw cannot be loaded
        raise NoDisplayError(f"GLFW is not available ({error})") from None
    return glfw


class Viewer:
    """A GLFW window showing ``scene`` through ``camera``, with its own moderngl context.

    ``size`` is the framebuffer size in pixels (the picture's size); on high-DPI screens the
    window is made correspondingly smaller in screen units. Use as a context manager, or call
    :meth:`release`. ``callbacks`` are exactly the functions handed to GLFW.
    """

    def __init__(
        self,
        scene: Scene,
        camera: Camera,
        size: tuple[int, int] = (800, 600),
        tracing: Tracing | None = None,
        *,
        vsync: bool = True,
        overlay: bool = True,
        preview_scale: float | None = None,
        visible: bool = True,
        title: str = "raymarch",
        screenshot_folder: Path | None = None,
        out: Callable[[str], None] | None = None,
        section: Any = None,
    ):
        from ..window.controller import Controller  # imports glfw

        self.glfw = glfw = _glfw()
        self.requested_size = (int(size[0]), int(size[1]))
        self.preview_scale = preview_scale
        self.screenshot_folder = screenshot_folder
        self.out = out or (lambda line: print(line, flush=True))
        self.window = None
        self.ctx = None
        self.renderer = None
        self.overlay = None
        self._sections = None  # SectionRenderer, made with the first section frame
        self._blit = self._blit_vao = None
        self._full: _Canvas | None = None
        self._preview: _Canvas | None = None
        self._glfw_errors: list[tuple[int, str]] = []
        self._font_size_wanted: int | None = None
        self._interrupted = False
        self._previous_error_callback = glfw.set_error_callback(self._on_glfw_error)
        # GLFW is one per process: a viewer that finds it initialised (another viewer is open)
        # uses it and leaves it to its owner to terminate.
        self._owns_glfw = not self._glfw_initialised()
        if self._owns_glfw and not self._init_glfw():
            glfw.set_error_callback(self._previous_error_callback)
            raise NoDisplayError(self._last_glfw_error("glfw.init failed"))
        try:
            self._open(scene, camera, tracing, vsync, visible, title)
            self.controller = Controller(scene, camera, glfw.get_window_size(self.window), section=section)
            self.controller.overlay_visible = overlay
            self.callbacks = {
                "key": self.controller.on_key,
                "mouse_button": self.controller.on_mouse_button,
                "cursor_pos": self.controller.on_cursor_pos,
                "scroll": self.controller.on_scroll,
                "window_size": self.controller.on_window_size,
                "window_focus": self.controller.on_window_focus,
                "framebuffer_size": self.on_framebuffer_size,
                "window_content_scale": self.on_content_scale,
                "window_refresh": self.on_refresh,
            }
            for name, callback in self.callbacks.items():
                getattr(glfw, f"set_{name}_callback")(self.window, callback)
        except BaseException:
            self.release()
            raise
        self.stats = FrameStats()
        self.fb_size = tuple(glfw.get_framebuffer_size(self.window))
        self._cost_per_pixel: float | None = None  # seconds per traced pixel, smoothed
        self._full_key: Any = None      # (version, size) the full canvas holds
        self._preview_key: Any = None
        self._preview_extent = (1, 1)
        self._refine_key: Any = None
        self._refine_rows = 0           # rows of the full canvas traced for _refine_key
        self._dirty = True              # the screen needs drawing again
        self._last_time: float | None = None
        self._last_present: float | None = None
        self._shown_overlay = overlay
        self._shown_message = ""
        self.saved: list[Path] = []

    # -- setup -----------------------------------------------------------------------------------
    def _on_glfw_error(self, code: int, description: bytes) -> None:
        text = description.decode(errors="replace") if isinstance(description, bytes) else str(description)
        self._glfw_errors.append((int(code), text))

    def _last_glfw_error(self, default: str) -> str:
        return self._glfw_errors[-1][1] if self._glfw_errors else default

    def _init_glfw(self) -> bool:
        """glfw.init(), tried again for a moment where a display is named: an X server resets
        when its last client leaves and refuses connections meanwhile (seen on Xvfb as a
        'Failed to open display' for about 0.1 s after another window closed)."""
        deadline = time.monotonic() + DISPLAY_RETRY_S
        while True:
            if self.glfw.init():
                return True
            if not os.environ.get("DISPLAY") or time.monotonic() > deadline:
                return False
            time.sleep(0.05)

    def _glfw_initialised(self) -> bool:
        seen = len(self._glfw_errors)
        self.glfw.get_current_context()  # reports GLFW_NOT_INITIALIZED before glfw.init()
        return not any(code == self.glfw.NOT_INITIALIZED for code, _ in self._glfw_errors[seen:])

    def _open(self, scene: Scene, camera: Camera, tracing: Tracing | None, vsync: bool, visible: bool, title: str) -> None:
        import moderngl

        from ..gl.context import ContextError
        from ..gl.overlay import Overlay
        from ..gl.renderer import Renderer
        from ..gl.shaders import load_source

        glfw = self.glfw
        width, height = self.requested_size
        glfw.default_window_hints()
        glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 3)
        glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
        glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
        glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
        glfw.window_hint(glfw.DOUBLEBUFFER, True)
        glfw.window_hint(glfw.VISIBLE, bool(visible))
        self.window = glfw.create_window(width, height, title, None, None)
        if not self.window:
            detail = self._last_glfw_error("no reason given")
            raise ContextError(f"could not open an OpenGL 3.3 core window ({detail})")
        glfw.make_context_current(self.window)
        # High DPI: the framebuffer may be larger than the window in screen units. The picture's
        # size is counted in framebuffer pixels, so shrink the window until they match.
        fb = glfw.get_framebuffer_size(self.window)
        if tuple(fb) != (width, height) and fb[0] > 0 and fb[1] > 0:
            win = glfw.get_window_size(self.window)
            glfw.set_window_size(self.window, max(1, round(width * win[0] / fb[0])), max(1, round(height * win[1] / fb[1])))
        glfw.swap_interval(1 if vsync else 0)
        try:
            moderngl.init_context(_GlfwLoader(glfw, self.window))
            self.ctx = moderngl.get_context()
        except Exception as error:
            raise ContextError(f"could not attach to the window's OpenGL context ({error})") from error
        if self.ctx.version_code < 330:
            raise ContextError(f"the window's OpenGL is {self.ctx.version_code}, raymarch needs 330")
        self.renderer = Renderer(ctx=self.ctx, tracing=tracing)
        with self.renderer.current():
            self.renderer.check_size(self.requested_size)
            self._blit = self.ctx.program(vertex_shader=load_source("fullscreen.vert"), fragment_shader=load_source("blit.frag"))
            self._blit_vao = self.ctx.vertex_array(self._blit, [])
            self.overlay = Overlay(self.ctx, self._font_pixels())
        # Leave no context current between frames: with the window's (GLX) context current on
        # this thread, another API's context (an EGL renderer beside the window) cannot be made
        # current, and its GL calls would land in the window's context. Every frame enters the
        # context with ``renderer.current()`` and leaves it again.
        glfw.make_context_current(None)

    def _font_pixels(self) -> int:
        scale = self.glfw.get_window_content_scale(self.window) if self.window else (1.0, 1.0)
        return round(OVERLAY_PIXELS * max(1.0, float(scale[1])))

    # -- callbacks the viewer itself handles -------------------------------------------------------
    def on_framebuffer_size(self, window: Any, width: int, height: int) -> None:
        self.fb_size = (int(width), int(height))
        self._dirty = True

    def on_content_scale(self, window: Any, xscale: float, yscale: float) -> None:
        self._font_size_wanted = round(OVERLAY_PIXELS * max(1.0, float(yscale)))
        self._dirty = True

    def on_refresh(self, window: Any) -> None:
        self._dirty = True

    # -- state ------------------------------------------------------------------------------------
    @property
    def scene(self) -> Scene:
        return self.controller.scene

    @property
    def camera(self) -> Camera:
        return self.controller.camera

    @property
    def closed(self) -> bool:
        return self.window is None or bool(self.glfw.window_should_close(self.window)) or self.controller.quit_requested

    def _key(self) -> tuple[int, tuple[int, int]]:
        return (self.controller.version, self.fb_size)

    def _needs_work(self) -> bool:
        c = self.controller
        return (self._dirty or c.animating or c.screenshot_requests > 0 or self._full_key != self._key()
                or c.overlay_visible != self._shown_overlay or c.current_message != self._shown_message)

    # -- the frame loop ---------------------------------------------------------------------------
    def step(self, *, full: bool = False, capture: Path | None = None, dt: float | None = None) -> bool:
        """Read input, move, and draw what is due. Returns whether a frame was put on the screen.

        ``full`` traces a full-resolution frame now (no preview, no strips); ``capture`` writes
        the full-resolution frame, read from the window before the swap, to that path, as
        ``--screenshot`` does (see :meth:`_save`). ``dt`` replaces the measured time since the
        last step (tests).
        """
        from ..window.controller import SETTLE_S

        glfw, c = self.glfw, self.controller
        self._check_interrupt()
        if full or capture or self._needs_work():
            glfw.poll_events()
        else:
            glfw.wait_events_timeout(IDLE_WAIT_S)
        self._check_interrupt()
        now = time.perf_counter()
        if dt is None:
            dt = 0.0 if self._last_time is None else min(now - self._last_time, MAX_DT)
        self._last_time = now
        c.update(dt)
        if c.quit_requested:
            glfw.set_window_should_close(self.window, True)
        if self.fb_size[0] < 1 or self.fb_size[1] < 1:  # minimised
            return False
        wanted = self._font_size_wanted
        key = self._key()
        with self.renderer.current():
            if wanted is not None:
                self.overlay.set_font_size(wanted)
                self._font_size_wanted = None
            self._ensure_canvases()
            option = "--screenshot"
            if c.screenshot_requests and capture is None:
                c.screenshot_requests = 0
                capture, option = self._screenshot_path(), "P (screenshot)"
            if full or capture is not None:
                if full or self._full_key != key:
                    self._trace_full(key)
                return self._present(full_rows=self.fb_size[1], capture=capture, option=option)
            if self._full_key == key:
                return self._present(full_rows=self.fb_size[1]) if self._needs_work() else False
            moving = c.animating or c.idle_for < SETTLE_S
            if moving or self._preview_key != key:
                self._trace_preview(key)
                if self._full_key == key:  # the preview was already full resolution
                    return self._present(full_rows=self.fb_size[1])
                return self._present(full_rows=0)
            self._refine(key)
            rows = self.fb_size[1] if self._full_key == key else self._refine_rows
            return self._present(full_rows=rows)

    def run(self, frames: int | None = None, screenshot: Path | None = None) -> int:
        """Show the window until it is closed, or for ``frames`` full-resolution frames; then
        write the last frame to ``screenshot`` if given. Returns the number of frames shown.

        Ctrl-C raises KeyboardInterrupt from the loop itself: while it runs, SIGINT only sets a
        flag, because a KeyboardInterrupt raised inside a GLFW callback would be swallowed by
        ctypes."""
        try:
            previous = signal.signal(signal.SIGINT, self._on_sigint)
        except ValueError:  # not the main thread: leave signals alone
            previous = None
        try:
            return self._run(frames, screenshot)
        finally:
            if previous is not None:
                signal.signal(signal.SIGINT, previous)

    def _on_sigint(self, signum: int, frame: Any) -> None:
        self._interrupted = True
        try:
            self.glfw.post_empty_event()  # wake a wait for input
        except Exception:
            pass

    def _check_interrupt(self) -> None:
        if self._interrupted:
            self._interrupted = False
            raise KeyboardInterrupt

    def _run(self, frames: int | None, screenshot: Path | None) -> int:
        shown = 0
        captured = False
        while not self.closed:
            last = frames is not None and shown + 1 >= frames
            capture = screenshot if (last and screenshot is not None) else None
            if self.step(full=frames is not None, capture=capture):
                shown += 1
                captured = captured or capture is not None
            if last and (shown >= frames):
                break
        if screenshot is not None and not captured:  # closed early: save what was being looked at
            with self.renderer.current():
                if min(self.fb_size) < 1:  # minimised: nothing on the window to read
                    self._save(screenshot)
                    return shown
                self._ensure_canvases()
                if self._full_key != self._key():
                    self._trace_full(self._key())
                self._present(full_rows=self.fb_size[1], capture=screenshot)
        return shown

    # -- tracing ------------------------------------------------------------------------------------
    def _ensure_canvases(self) -> None:
        size = self.fb_size
        for name in ("_full", "_preview"):
            canvas = getattr(self, name)
            if canvas is None or canvas.size != size:
                if canvas is not None:
                    canvas.release()
                setattr(self, name, _Canvas(self.ctx, size))
                if name == "_full":
                    self._full_key = self._refine_key = None
                else:
                    self._preview_key = None

    @property
    def sections(self) -> Any:
        """The :class:`~raymarch.sections.SectionRenderer` on the window's context, made (its
        program compiled) on first use; from then on a section frame only sets uniforms."""
        if self._sections is None:
            from ..gl.sections import SectionRenderer

            with self.renderer.current():
                self._sections = SectionRenderer(self.ctx)
        return self._sections

    def _draw(self, framebuffer: Any, size: tuple[int, int]) -> None:
        """The frame of ``size`` into ``framebuffer``'s viewport: the scene, or the scene cut by
        the section plane."""
        c = self.controller
        if c.section is None:
            self.renderer.draw(framebuffer, self.scene, self.camera, size, output=OUTPUT_COLOR)
        else:
            self.sections.draw_cut(framebuffer, self.scene, self.camera, c.section, size, c.section_match,
                                   ssaa=1, tracing=self.renderer.tracing)

    def _timed_draw(self, framebuffer: Any, size: tuple[int, int], pixels: int) -> float:
        started = time.perf_counter()
        self._draw(framebuffer, size)
        self.ctx.finish()  # the draw is done when it is timed, and before input is read again
        elapsed = time.perf_counter() - started
        cost = elapsed / max(pixels, 1)
        self._cost_per_pixel = cost if self._cost_per_pixel is None else 0.7 * self._cost_per_pixel + 0.3 * cost
        return elapsed

    def _trace_full(self, key: Any) -> None:
        fbo = self._full.framebuffer
        fbo.viewport = (0, 0, *self.fb_size)
        elapsed = self._timed_draw(fbo, self.fb_size, self.fb_size[0] * self.fb_size[1])
        self._full_key = self._refine_key = key
        self._refine_rows = self.fb_size[1]
        self.stats.kind, self.stats.size, self.stats.trace_ms = "full", self.fb_size, 1e3 * elapsed

    def preview_size(self) -> tuple[int, int]:
        """The reduced resolution for moving frames: a fixed ``preview_scale``, or the one whose
        measured cost fits PREVIEW_BUDGET_S."""
        width, height = self.fb_size
        if self.preview_scale is not None:
            scale = self.preview_scale
        elif self._cost_per_pixel is None:
            scale = 0.25
        else:
            scale = math.sqrt(PREVIEW_BUDGET_S / (self._cost_per_pixel * width * height))
        scale = min(max(scale, MIN_PREVIEW_SCALE), 1.0)
        scale = max(round(scale * 16) / 16, MIN_PREVIEW_SCALE)  # steady sizes, not one per frame
        return max(1, round(width * scale)), max(1, round(height * scale))

    def _trace_preview(self, key: Any) -> None:
        size = self.preview_size()
        if size == self.fb_size:
            self._trace_full(key)
            self._preview_key = None
            return
        fbo = self._preview.framebuffer
        fbo.viewport = (0, 0, *size)  # the corner of a full-size texture: no reallocation per size
        elapsed = self._timed_draw(fbo, size, size[0] * size[1])
        self._preview_key, self._preview_extent = key, size
        self.stats.kind, self.stats.size, self.stats.trace_ms = "preview", size, 1e3 * elapsed

    def _refine(self, key: Any) -> None:
        """Trace the next strip of rows of the full-resolution frame."""
        width, height = self.fb_size
        if self._refine_key != key:
            self._refine_key, self._refine_rows, self._refine_ms = key, 0, 0.0
        cost = self._cost_per_pixel or 1e-6
        rows = int(min(max(REFINE_BUDGET_S / (cost * width), 1), height - self._refine_rows))
        fbo = self._full.framebuffer
        # Strips go from the top down (GL rows count from the bottom). Full-image pixel
        # coordinates come from gl_FragCoord, which already counts the viewport's offset: a
        # strip holds the same pixels as a whole-frame draw.
        fbo.viewport = (0, height - self._refine_rows - rows, width, rows)
        elapsed = self._timed_draw(fbo, self.fb_size, width * rows)
        self._refine_rows += rows
        self._refine_ms += 1e3 * elapsed
        if self._refine_rows >= height:
            self._full_key = key
            self.stats.kind, self.stats.size, self.stats.trace_ms = "full", self.fb_size, self._refine_ms

    # -- putting frames on the screen ---------------------------------------------------------------
    def _blit_canvas(self, canvas: _Canvas, exact: bool, extent: tuple[int, int], rows: int) -> None:
        """Draw ``canvas`` over the top ``rows`` rows of the back buffer."""
        width, height = self.fb_size
        screen = self.ctx.screen
        screen.viewport = (0, height - rows, width, rows)
        screen.use()
        canvas.texture.filter = (self.ctx.NEAREST, self.ctx.NEAREST) if exact else (self.ctx.LINEAR, self.ctx.LINEAR)
        canvas.texture.use(0)
        self._blit["u_image"].value = 0
        self._blit["u_exact"].value = exact
        if not exact:
            self._blit["u_target"].value = (float(width), float(height))
            self._blit["u_extent"].value = (float(extent[0]), float(extent[1]))
        self._blit_vao.render(vertices=3)

    def _present(self, full_rows: int, capture: Path | None = None, option: str = "--screenshot") -> bool:
        """Blit to the back buffer (the preview, then the top ``full_rows`` rows of the full
        frame), save ``capture`` from it, draw the overlay, swap."""
        width, height = self.fb_size
        if full_rows < height and self._preview_key is not None:
            self._blit_canvas(self._preview, False, self._preview_extent, height)
        if full_rows > 0:
            self._blit_canvas(self._full, True, self.fb_size, full_rows)
        self.ctx.screen.viewport = (0, 0, width, height)
        if capture is not None:
            self._save(capture, option)
        c = self.controller
        if c.overlay_visible:
            self.ctx.screen.use()
            self.overlay.draw(self._overlay_lines(), self.fb_size)
        self.glfw.swap_buffers(self.window)
        now = time.perf_counter()
        if self._last_present is not None:
            gap = 1e3 * (now - self._last_present)
            self.stats.frame_ms = gap if not self.stats.frames else 0.8 * self.stats.frame_ms + 0.2 * gap
        self._last_present = now
        self.stats.frames += 1
        self._dirty = False
        self._shown_overlay = c.overlay_visible
        self._shown_message = c.current_message
        return True

    def read_screen(self) -> np.ndarray:
        """The back buffer as (H, W, 3) uint8, row 0 at the top (call before the swap)."""
        width, height = self.fb_size
        raw = self.ctx.screen.read(viewport=(0, 0, width, height), components=3, alignment=1)
        return np.frombuffer(raw, dtype=np.uint8).reshape(height, width, 3)[::-1].copy()

    def _save(self, path: Path, option: str = "--screenshot") -> None:
        """Write the frame on the back buffer to ``path``. ``--screenshot`` promises the picture
        ``raymarch render`` makes with the same options: where the window's framebuffer is not
        the --size (resized, or a window manager's choice), that size is traced off screen."""
        c = self.controller
        if option == "--screenshot" and self.fb_size != self.requested_size:
            if c.section is None:
                rgb = self.renderer.color(self.scene, self.camera, self.requested_size)
            else:
                rgb = self.sections.cut(self.scene, self.camera, c.section, self.requested_size, c.section_match,
                                        ssaa=1, tracing=self.renderer.tracing)
            self.ctx.screen.use()
        else:
            rgb = self.read_screen()
        try:
            if c.section is None:
                write_picture(path, rgb, self.scene, self.camera, ssaa=1, tracing=self.renderer.tracing,
                              renderer_name=self.renderer.renderer_name)
            else:
                self._write_section_picture(path, rgb)
        except OutputError as error:  # written as if for -o; say which screenshot it was
            detail = str(error)
            detail = detail[len(error.option) + 2:] if detail.startswith(f"{error.option}: ") else detail
            raise OutputError(option, detail) from None
        self.saved.append(Path(path))
        self.out(f"saved {Path(path).resolve()} ({rgb.shape[1]}x{rgb.shape[0]})")

    def _write_section_picture(self, path: Path, rgb: np.ndarray) -> None:
        """A screenshot with a section on: the metadata of ``write_picture`` plus the plane, and as
        its command the ``raymarch view --section`` line that draws it again (``raymarch render``
        draws no sections)."""
        import shlex

        from ..io.output import reproduce_command, write_picture
        from ..model.planes import describe_curve
        from ..window.controller import plane_spec

        c = self.controller
        size = (int(rgb.shape[1]), int(rgb.shape[0]))
        match = c.section_match
        spec = plane_spec(c.section)
        command = reproduce_command(self.scene, self.camera, size).replace("raymarch render", "raymarch view", 1)
        command += f" --section={spec} --frames 1 --screenshot {shlex.quote(Path(path).name)}"
        write_picture(Path(path), rgb, self.scene, self.camera, tracing=self.renderer.tracing,
                      renderer_name=self.renderer.renderer_name, command=command,
                      extra={"section": spec, "section_curve": describe_curve(match) if match is not None else None})

    def _screenshot_path(self) -> Path:
        folder = self.screenshot_folder or Path.cwd()
        stamp = time.strftime("%Y%m%d-%H%M%S")
        path = folder / f"raymarch-view-{stamp}.png"
        n = 2
        while path.exists():
            path = folder / f"raymarch-view-{stamp}-{n}.png"
            n += 1
        return path

    def _overlay_lines(self) -> list[tuple[str, tuple[float, ...]]]:
        from ..gl.overlay import DIM_COLOR, MESSAGE_COLOR, TEXT_COLOR, ascii_text, fit, wrap
        from ..window.controller import key_help

        c, s = self.controller, self.stats
        atlas = self.overlay.atlas
        columns = max(int((self.fb_size[0] - 3 * self.overlay.pixels) / max(atlas.advance["M"], 1.0)), 8)
        lines = [(text, TEXT_COLOR) for text in c.status_lines()]
        fps = 1e3 / s.frame_ms if s.frame_ms > 0 else 0.0
        shown = f"{s.kind} {s.size[0]}x{s.size[1]}" if s.kind else "-"
        if self._full_key != self._key() and self._refine_key == self._key() and self._refine_rows:
            shown += f", refining {100 * self._refine_rows // max(self.fb_size[1], 1)}%"
        lines.append((f"trace {s.trace_ms:.1f} ms ({shown})  frame {s.frame_ms:.1f} ms ({fps:.0f} fps)", TEXT_COLOR))
        if c.current_message:
            lines.append((c.current_message, MESSAGE_COLOR))
        lines = [(fit(ascii_text(text), columns), color) for text, color in lines]
        lines += [(text, DIM_COLOR) for text in wrap([f"{keys} {text}" for keys, text in key_help()], columns)]
        return lines

    # -- resources ----------------------------------------------------------------------------------
    def release(self) -> None:
        """Release the GL objects, the context, the window and GLFW (idempotent)."""
        glfw = self.glfw
        if self.ctx is not None:
            try:
                with self.ctx:
                    for canvas in (self._full, self._preview):
                        if canvas is not None:
                            canvas.release()
                    for thing in (self._blit_vao, self._blit):
                        if thing is not None:
                            thing.release()
                    if self.overlay is not None:
                        self.overlay.release()
                if self._sections is not None:
                    self._sections.release()
                if self.renderer is not None:
                    self.renderer.release()  # borrows the context: leaves it to us
            finally:
                self.ctx.release()
        self._full = self._preview = self._blit = self._blit_vao = self.overlay = self._sections = None
        self.renderer = self.ctx = None
        if self.window is not None:
            glfw.destroy_window(self.window)
            self.window = None
        if self._previous_error_callback is not False:
            if self._owns_glfw:
                glfw.terminate()
            glfw.set_error_callback(self._previous_error_callback)
            self._previous_error_callback = False

    def __enter__(self) -> "Viewer":
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()

# -- the command ------------------------------------------------------------------------------------
def _preview_scale(text: str) -> float | None:
    if text.strip().lower() == "auto":
        return None
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number or 'auto'") from None
    if not (math.isfinite(value) and MIN_PREVIEW_SCALE <= value <= 1.0):
        raise argparse.ArgumentTypeError(f"{text!r} is outside [{MIN_PREVIEW_SCALE:g}, 1] (or 'auto')")
    return value


def _cli() -> Any:
    from ..cli import options as cli

    return cli


def register_command(subparsers: Any) -> None:
    """Add ``raymarch view`` (called by :func:`raymarch.cli.build_parser`)."""
    cli = _cli()

    parser = subparsers.add_parser(
        "view", help="explore the scene in a window (mouse and keys; H shows them)",
        description="Open a window on the scene. Left drag orbits, right drag (or shift+left) pans, the wheel "
                    "zooms, F flies (WASD), Up/Down step the current parameter, N and B cycle surfaces and bounds, "
                    "X shows a section plane ([ and ] move it), P saves a screenshot, H toggles the overlay with "
                    "the full key list.",
    )
    cli.add_scene_options(parser)
    view = parser.add_argument_group("window")
    view.add_argument("--frames", type=int, metavar="N", help="draw N full-resolution frames, then exit")
    view.add_argument("--screenshot", type=Path, metavar="PNG",
                      help="write the last frame here (full resolution, as `raymarch render` writes it) when the view ends")
    view.add_argument("--vsync", action=argparse.BooleanOptionalAction, default=True,
                      help="wait for the display's refresh on swap (default on; --no-vsync to measure)")
    view.add_argument("--overlay", action=argparse.BooleanOptionalAction, default=True, help="start with the overlay shown (H toggles)")
    view.add_argument("--preview-scale", type=_preview_scale, default=None, metavar="S|auto",
                      help=f"resolution of frames while moving, as a fraction in [{MIN_PREVIEW_SCALE:g}, 1]; "
                           f"auto (default) keeps them near {1e3 * PREVIEW_BUDGET_S:.0f} ms")
    view.add_argument("--section", metavar="PLANE",
                      help="start with the scene cut by this plane: AXIS=VALUE (z=pi/2) or NX,NY,NZ@D (1,1,1@0); "
                           "X cycles planes, [ and ] move it")
    view.add_argument("-q", "--quiet", action="store_true", help="print nothing but screenshot paths")
    parser.set_defaults(run=cmd_view)


def cmd_view(args: argparse.Namespace) -> int:
    cli = _cli()

    scene, camera = cli.scene_and_camera(args)
    tracing = cli.tracing_from(args)
    if args.frames is not None and args.frames < 1:
        raise ParameterError("frames", f"{args.frames} is outside 1..inf")
    section = None
    if args.section is not None:
        from ..model.planes import Plane

        try:
            section = Plane.parse(args.section)
        except ParameterError as error:
            raise ParameterError("section", error.detail) from None
    if args.screenshot is not None:
        if args.screenshot.suffix.lower() != ".png":
            raise OutputError("--screenshot", f"{args.screenshot}: screenshots are written as .png files")
        check_writable(args.screenshot, "--screenshot")
    # --backend picks a headless context for `raymarch render`; the window draws with its own.
    try:
        viewer = Viewer(scene, camera, args.size, tracing, vsync=args.vsync, overlay=args.overlay,
                        preview_scale=args.preview_scale, section=section)
    except NoDisplayError as error:
        raise cli.UsageError(
            f"no display to open a window on ({error}); `raymarch render` draws pictures without one"
        ) from None
    with viewer:
        started = time.perf_counter()
        shown = viewer.run(frames=args.frames, screenshot=args.screenshot)
        elapsed = time.perf_counter() - started
        if args.frames is not None and not args.quiet:
            mean = 1e3 * elapsed / max(shown, 1)
            print(f"drew {shown} frames of {viewer.fb_size[0]}x{viewer.fb_size[1]} on {viewer.renderer.renderer_name}, "
                  f"{mean:.1f} ms per frame")
    return 0
