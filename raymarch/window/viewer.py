"""``raymarch view``'s window: the scene in a GLFW window, explored with the mouse and keys.

The window is only another place for frames to go: it draws through the same
:class:`~raymarch.gl.renderer.Renderer` as the headless path, into the GL context that GLFW made
(:class:`~raymarch.window.display.GlfwWindow`). :class:`~raymarch.window.scheduler.Scheduler`
decides what each step traces: a reduced-resolution preview while the camera or a parameter
moves, stretched over the window; once input stops, the full-resolution frame in strips of
rows, between which input is still read, shown when complete. A full-resolution frame is copied
texel for pixel, so what the window shows, and what its screenshots hold, is what ``raymarch
render`` writes.

With a section plane on (the X key, ``--section``), the same frames (previews, strips, full
frames) are drawn by :meth:`raymarch.gl.sections.SectionRenderer.draw_cut` instead, in the same
context: the surface cut by the plane, the section curve and the matching squircle on it.

The window's title names the surface and its parameters and follows them. The wheel zooms
towards the point under the cursor and a double-click makes it the orbit centre: the viewer
hands the controller a picker that traces the one pixel under the cursor
(:meth:`~raymarch.gl.renderer.Renderer.depth_at`, through the cut view's rules with a section on,
:func:`raymarch.window.pointer.cut_depth`). F11 switches to fullscreen and back.
"""

from __future__ import annotations

import shlex
import signal
import time
from pathlib import Path
from typing import Any, Callable

import moderngl
import numpy as np

from ..gl.glpass import GLResource
from ..gl.overlay import Overlay
from ..gl.renderer import Renderer, check_ssaa
from ..gl.sections import SectionRenderer
from ..gl.uniforms import OUTPUT_COLOR
from ..io.files import OutputError
from ..io.interrupts import SIGNALS, Interrupted
from ..io.metadata import reproduce_command, write_picture
from ..model.camera import Camera
from ..model.lighting import AO_SAMPLES_MOVING, AO_SAMPLES_REFINE
from ..model.planes import Plane, describe_curve
from ..model.scene import Scene
from ..model.tracing import Tracing
from .bindings import key_help
from .canvas import Blit, Canvas
from .controller import Controller
from .display import GlfwWindow, NoDisplayError
from .hud import hint_lines, overlay_lines, text_columns, window_title
from .pointer import cut_depth, pixel_of, pixel_ray
from .scheduler import Frame, FrameStats, Scheduler
from .settings import plane_spec

__all__ = ["NoDisplayError", "Viewer"]

#: Longest frame step fed to the motion; a stall longer than this does not become a jump.
MAX_DT = 0.25
IDLE_WAIT_S = 0.1  # wait for input this long at most when there is nothing to draw
OVERLAY_PIXELS = 13  # font size at content scale 1
#: Supersampling of screenshots (--screenshot and the P key): traced again off screen, N x N
#: samples a pixel, with a still's occlusion, as ``raymarch render --ssaa 2`` draws it.
SCREENSHOT_SSAA = 2


class Viewer(GLResource):
    """A GLFW window showing ``scene`` through ``camera``, with its own moderngl context.

    ``size`` is the framebuffer size in pixels (the picture's size); on high-DPI screens the
    window is made correspondingly smaller in screen units. Use as a context manager, or call
    :meth:`release`. ``callbacks`` are exactly the functions handed to GLFW. ``overlay`` starts
    with the overlay shown; hidden (the default), a hint "H: keys" shows for a few seconds.
    ``title`` fixes the window's title; None (the default) names the scene and follows it.
    ``screenshot_ssaa`` supersamples screenshots (1: the frame on the window as it is).
    """

    def __init__(
        self,
        scene: Scene,
        camera: Camera,
        size: tuple[int, int] = (800, 600),
        tracing: Tracing | None = None,
        *,
        vsync: bool = True,
        overlay: bool = False,
        preview_scale: float | None = None,
        visible: bool = True,
        title: str | None = None,
        screenshot_folder: Path | None = None,
        out: Callable[[str], None] | None = None,
        section: Plane | None = None,
        screenshot_ssaa: int = SCREENSHOT_SSAA,
    ):
        self.requested_size = (int(size[0]), int(size[1]))
        self.screenshot_ssaa = check_ssaa(screenshot_ssaa)
        self.screenshot_folder = screenshot_folder
        self.out = out or (lambda line: print(line, flush=True))
        self.scheduler = Scheduler(preview_scale)
        self.renderer: Renderer | None = None
        self.overlay: Overlay | None = None
        self._sections: SectionRenderer | None = None  # made with the first section frame
        self._blit: Blit | None = None
        self._full: Canvas | None = None
        self._preview: Canvas | None = None
        self._font_size_wanted: int | None = None
        self._interrupted: int | None = None  # the signal that ends the view, once one came
        self._fixed_title = title
        self._title = title or window_title(scene)
        display = GlfwWindow(self.requested_size, title=self._title, visible=visible, vsync=vsync)
        self.display: GlfwWindow | None = display  # None once released, like window and ctx
        self.glfw = display.glfw
        self.window: Any = display.handle
        self.ctx: moderngl.Context | None = display.ctx
        try:
            ctx = self._context
            self.renderer = Renderer(ctx=ctx, tracing=tracing)
            with self.renderer.current():
                self.renderer.check_size(self.requested_size)
                self._blit = Blit(ctx)
                self.overlay = Overlay(ctx, self._font_pixels())
            self.controller = Controller(scene, camera, display.window_size, section=section, picker=self.pick,
                                         overlay=overlay)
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
                getattr(self.glfw, f"set_{name}_callback")(self.window, callback)
        except BaseException:
            self.release()
            raise
        self.fb_size = display.framebuffer_size
        self._dirty = True              # the screen needs drawing again
        self._last_time: float | None = None
        self._last_present: float | None = None
        self._shown_overlay = overlay
        self._shown_message = ""
        self._shown_hint = 0.0
        self.saved: list[Path] = []

    def _font_pixels(self) -> int:
        scale = self.display.content_scale if self.display is not None and self.window else 1.0
        return round(OVERLAY_PIXELS * max(1.0, scale))

    @property
    def _context(self) -> moderngl.Context:
        assert self.ctx is not None, "the viewer has been released"
        return self.ctx

    # -- callbacks the viewer itself handles -------------------------------------------------------
    def on_framebuffer_size(self, window: Any, width: int, height: int) -> None:
        """GLFW's framebuffer-size callback: frames follow the new size."""
        self.fb_size = (int(width), int(height))
        self._dirty = True

    def on_content_scale(self, window: Any, xscale: float, yscale: float) -> None:
        """GLFW's content-scale callback: the overlay's font follows the screen's scale."""
        self._font_size_wanted = round(OVERLAY_PIXELS * max(1.0, float(yscale)))
        self._dirty = True

    def on_refresh(self, window: Any) -> None:
        """GLFW's refresh callback: the window's contents were lost, draw them again."""
        self._dirty = True

    # -- state ------------------------------------------------------------------------------------
    @property
    def scene(self) -> Scene:
        """The scene on the screen (the controller's)."""
        return self.controller.scene

    @property
    def camera(self) -> Camera:
        """The camera on the screen (the controller's)."""
        return self.controller.camera

    @property
    def stats(self) -> FrameStats:
        """What the last traced frame was."""
        return self.scheduler.stats

    @property
    def closed(self) -> bool:
        """Whether the window was closed, Esc was pressed, or the viewer released."""
        return self.window is None or bool(self.glfw.window_should_close(self.window)) or self.controller.quit_requested

    def _key(self) -> tuple[int, tuple[int, int]]:
        return (self.controller.version, self.fb_size)

    def _needs_work(self) -> bool:
        c = self.controller
        return (self._dirty or c.animating or c.screenshot_requests > 0 or self.scheduler.full_key != self._key()
                or c.overlay_visible != self._shown_overlay or c.current_message != self._shown_message
                or c.hint_alpha != self._shown_hint)

    # -- the point under the cursor, the title, fullscreen ---------------------------------------
    def pick(self, x: float, y: float) -> np.ndarray | None:
        """The world point under the cursor at (``x``, ``y``) screen units: where the ray through
        that framebuffer pixel meets the surface (or, with a section on, what the cut view shows
        there first), None on the sky. Traces that one pixel."""
        if self.renderer is None or self.fb_size[0] < 1 or self.fb_size[1] < 1:
            return None
        c = self.controller
        pixel = pixel_of((x, y), c.view_size, self.fb_size)
        with self.renderer.current():
            depth = self.renderer.depth_at(c.scene, c.camera, self.fb_size, pixel)
        ray = pixel_ray(c.camera, self.fb_size, pixel)
        eye = np.asarray(c.camera.eye, dtype=np.float64)
        if c.section is not None:
            depth = cut_depth(c.scene, c.section, eye, ray, depth, c.camera.far)
        return eye + depth * ray if np.isfinite(depth) else None

    def _follow(self) -> None:
        """Keep the title on the scene, and switch fullscreen when F11 asked for it."""
        c = self.controller
        assert self.display is not None
        title = self._fixed_title or window_title(c.scene)
        if title != self._title:
            self.display.set_title(title)
            self._title = title
        if c.fullscreen_requests:  # each press toggles: an even number of them leaves it as it is
            toggle, c.fullscreen_requests = c.fullscreen_requests % 2 == 1, 0
            if toggle:
                on = not self.display.fullscreen
                shown = self.display.set_fullscreen(on)
                c.say("fullscreen (F11: back)" if shown else ("window" if not on else "no monitor for fullscreen"))
                self._dirty = True

    @property
    def title(self) -> str:
        """The window's title."""
        return self._title

    # -- the frame loop ---------------------------------------------------------------------------
    def step(self, *, full: bool = False, capture: Path | None = None, dt: float | None = None) -> bool:
        """Read input, move, and draw what is due. Returns whether a frame was put on the screen.

        ``full`` traces a full-resolution frame now (no preview, no strips); ``capture`` writes
        the full-resolution frame, read from the window before the swap, to that path, as
        ``--screenshot`` does (see :meth:`_save`). ``dt`` replaces the measured time since the
        last step (tests).
        """
        self.check_alive()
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
        self._follow()
        if c.quit_requested:
            glfw.set_window_should_close(self.window, True)
        if self.fb_size[0] < 1 or self.fb_size[1] < 1:  # minimised
            return False
        assert self.renderer is not None and self.overlay is not None
        wanted = self._font_size_wanted
        with self.renderer.current():
            if wanted is not None:
                self.overlay.set_font_size(wanted)
                self._font_size_wanted = None
            self._ensure_canvases()
            option = "--screenshot"
            if c.screenshot_requests and capture is None:
                c.screenshot_requests = 0
                capture, option = self._screenshot_path(), "P (screenshot)"
            frame = self.scheduler.plan(self._key(), self.fb_size, full=full, capture=capture is not None,
                                        moving=Scheduler.moving(c.animating, c.idle_for), redraw=self._needs_work())
            return False if frame is None else self._show(frame, capture, option)

    def run(self, frames: int | None = None, screenshot: Path | None = None) -> int:
        """Show the window until it is closed, or for ``frames`` full-resolution frames; then
        write the last frame to ``screenshot`` if given. Returns the number of frames shown.

        Ctrl-C, SIGTERM and SIGHUP raise :class:`~raymarch.io.interrupts.Interrupted` from the
        loop itself: while it runs, they only set a flag, because an exception raised inside a
        GLFW callback would be swallowed by ctypes (one that was ignored stays ignored)."""
        self.check_alive()
        previous: dict[int, Any] = {}
        for signum in SIGNALS:
            try:
                if signal.getsignal(signum) is not signal.SIG_IGN:
                    previous[signum] = signal.signal(signum, self._on_sigint)
            except ValueError:  # not the main thread: leave signals alone
                break
        try:
            return self._run(frames, screenshot)
        finally:
            for signum, handler in previous.items():
                signal.signal(signum, handler)

    def _on_sigint(self, signum: int, frame: Any) -> None:
        self._interrupted = self._interrupted or signum
        try:
            self.glfw.post_empty_event()  # wake a wait for input
        except Exception:
            pass

    def _check_interrupt(self) -> None:
        if self._interrupted:
            signum, self._interrupted = self._interrupted, None
            raise Interrupted(signum)

    def _run(self, frames: int | None, screenshot: Path | None) -> int:
        shown = 0
        captured = False
        while not self.closed:
            last = frames is not None and shown + 1 >= frames
            capture = screenshot if (last and screenshot is not None) else None
            if self.step(full=frames is not None, capture=capture):
                shown += 1
                captured = captured or capture is not None
            if frames is not None and shown >= frames:
                break
        if screenshot is not None and not captured:  # closed early: save what was being looked at
            assert self.renderer is not None
            with self.renderer.current():
                if min(self.fb_size) < 1:  # minimised: nothing on the window to read
                    self._save(screenshot)
                    return shown
                self._ensure_canvases()
                self._show(self.scheduler.full_frame(self._key(), self.fb_size), screenshot)
        return shown

    # -- tracing ------------------------------------------------------------------------------------
    def _ensure_canvases(self) -> None:
        size = self.fb_size
        if self._full is None or self._full.size != size:
            if self._full is not None:
                self._full.release()
            self._full = Canvas(self._context, size)
            self.scheduler.lost_full()
        if self._preview is None or self._preview.size != size:
            if self._preview is not None:
                self._preview.release()
            self._preview = Canvas(self._context, size)
            self.scheduler.lost_preview()

    @property
    def sections(self) -> SectionRenderer:
        """The :class:`~raymarch.gl.sections.SectionRenderer` on the window's context, made (its
        program compiled) on first use; from then on a section frame only sets uniforms."""
        if self._sections is None:
            assert self.renderer is not None
            with self.renderer.current():
                self._sections = SectionRenderer(self.ctx)
        return self._sections

    def _draw(self, framebuffer: moderngl.Framebuffer, size: tuple[int, int], ao_samples: int = AO_SAMPLES_REFINE) -> None:
        """The frame of ``size`` into ``framebuffer``'s viewport: the scene, or the scene cut by
        the section plane, with ``ao_samples`` directions of occlusion per pixel."""
        c = self.controller
        assert self.renderer is not None
        if c.section is None:
            self.renderer.draw(framebuffer, self.scene, self.camera, size, output=OUTPUT_COLOR, ao_samples=ao_samples)
        else:
            self.sections.draw_cut(framebuffer, self.scene, self.camera, c.section, size, c.section_match,
                                   ssaa=1, tracing=self.renderer.tracing, ao_samples=ao_samples)

    def _show(self, frame: Frame, capture: Path | None = None, option: str = "--screenshot") -> bool:
        """Trace ``frame``'s work, if any (timed, the GPU done before input is read again), and
        put what it leaves on the screen."""
        work = frame.work
        if work is not None:
            canvas = self._full if work.canvas == "full" else self._preview
            assert canvas is not None and self.ctx is not None
            canvas.framebuffer.viewport = work.viewport
            started = time.perf_counter()
            # Moving frames take few directions of occlusion; the still frame, strips and all, many.
            self._draw(canvas.framebuffer, work.size, AO_SAMPLES_MOVING if frame.kind == "preview" else AO_SAMPLES_REFINE)
            self.ctx.finish()
            self.scheduler.finished(frame, time.perf_counter() - started)
        return self._present(self.scheduler.rows_shown(frame, self.fb_size[1]), capture, option)

    # -- putting frames on the screen ---------------------------------------------------------------
    def _present(self, full_rows: int, capture: Path | None = None, option: str = "--screenshot") -> bool:
        """Blit to the back buffer (the preview, then the top ``full_rows`` rows of the full
        frame), save ``capture`` from it, draw the overlay, swap."""
        assert self.ctx is not None and self._blit is not None and self.overlay is not None
        width, height = self.fb_size
        if full_rows < height and self.scheduler.preview_key is not None and self._preview is not None:
            self._blit.draw(self._preview, False, self.scheduler.preview_extent, self.fb_size, height)
        if full_rows > 0 and self._full is not None:
            self._blit.draw(self._full, True, self.fb_size, self.fb_size, full_rows)
        self.ctx.screen.viewport = (0, 0, width, height)
        if capture is not None:
            self._save(capture, option)
        c = self.controller
        hint = c.hint_alpha
        if c.overlay_visible:
            self.ctx.screen.use()
            self.overlay.draw(self._overlay_lines(), self.fb_size)
        elif hint > 0.0 or c.current_message:
            self.ctx.screen.use()
            self.overlay.draw(hint_lines(c.hint, hint, c.current_message), self.fb_size,
                              opacity=1.0 if c.current_message else hint)
        self.glfw.swap_buffers(self.window)
        now = time.perf_counter()
        self.stats.presented(None if self._last_present is None else 1e3 * (now - self._last_present))
        self._last_present = now
        self._dirty = False
        self._shown_overlay = c.overlay_visible
        self._shown_message = c.current_message
        self._shown_hint = hint
        return True

    def _overlay_lines(self) -> list[tuple[str, tuple[float, ...]]]:
        assert self.overlay is not None and self.overlay.atlas is not None
        c = self.controller
        columns = text_columns(self.fb_size[0], self.overlay.atlas, self.overlay.pixels)
        refined = self.scheduler.refined(self._key(), self.fb_size[1])
        return overlay_lines(c.status_lines(), self.stats, c.current_message, key_help(), columns, refined)

    def read_screen(self) -> np.ndarray:
        """The back buffer as (H, W, 3) uint8, row 0 at the top (call before the swap)."""
        assert self.ctx is not None
        width, height = self.fb_size
        raw = self.ctx.screen.read(viewport=(0, 0, width, height), components=3, alignment=1)
        return np.frombuffer(raw, dtype=np.uint8).reshape(height, width, 3)[::-1].copy()

    # -- screenshots ----------------------------------------------------------------------------------
    def _save(self, path: Path, option: str = "--screenshot") -> None:
        """Write the frame being looked at to ``path``, traced again off screen at the window's
        size (``--screenshot``: at --size, where the window's framebuffer is not that size,
        resized or by a window manager's choice). ``--screenshot`` promises the picture
        ``raymarch render`` makes with the same options, --ssaa included."""
        c = self.controller
        assert self.renderer is not None and self.ctx is not None
        ssaa = self.screenshot_ssaa
        # Traced again off screen as a still, supersampled and with a still's occlusion, as
        # `raymarch render --ssaa` draws it (the frame on the window has fewer directions).
        size = self.requested_size if option == "--screenshot" else self.fb_size
        if c.section is None:
            rgb = self.renderer.color(self.scene, self.camera, size, ssaa)
        else:
            rgb = self.sections.cut(self.scene, self.camera, c.section, size, c.section_match,
                                    ssaa=ssaa, tracing=self.renderer.tracing)
        self.ctx.screen.use()
        try:
            if c.section is None:
                write_picture(path, rgb, self.scene, self.camera, ssaa=ssaa, tracing=self.renderer.tracing,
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
        its command the ``raymarch view --section`` line that draws it again (``raymarch render
        --section`` and ``render --from-png`` on the picture draw the same cut)."""
        c = self.controller
        assert c.section is not None and self.renderer is not None
        size = (int(rgb.shape[1]), int(rgb.shape[0]))
        match = c.section_match
        spec = plane_spec(c.section)
        ssaa = self.screenshot_ssaa
        command = reproduce_command(self.scene, self.camera, size, ssaa=ssaa).replace("raymarch render", "raymarch view", 1)
        command += f" --section={spec} --frames 1 --screenshot {shlex.quote(Path(path).name)}"
        write_picture(Path(path), rgb, self.scene, self.camera, ssaa=ssaa, tracing=self.renderer.tracing,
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

    # -- resources ----------------------------------------------------------------------------------
    def _release(self) -> None:
        """Release the GL objects, the context, the window and GLFW."""
        try:
            if self.ctx is not None:
                with self.ctx:
                    for thing in (self._full, self._preview, self._blit, self.overlay):
                        if thing is not None:
                            thing.release()
                if self._sections is not None:
                    self._sections.release()
                if self.renderer is not None:
                    self.renderer.release()  # borrows the context: leaves it to the display
        finally:
            self._full = self._preview = self._blit = self.overlay = self._sections = None
            self.renderer = self.ctx = self.window = None
            if self.display is not None:
                self.display.release()
            self.display = None
