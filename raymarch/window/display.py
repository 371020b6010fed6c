"""A GLFW window with an OpenGL 3.3 core context that moderngl draws into.

GLFW is imported only when a window is opened (:func:`load_glfw`), so ``raymarch render`` works
where GLFW's library is missing. The window's context is made current in one way only: through
:class:`GlfwLoader`, the loader moderngl is attached with (as :class:`~raymarch.gl.context.OSMesaLoader`
is for OSMesa), so every ``with ctx:`` (and a pass's ``current()``) makes it current through
GLFW and leaves the previous context current again afterwards.
"""

from __future__ import annotations

import os
import time
from typing import Any

import moderngl

from ..gl.context import REQUIRED_GL, ContextError
from ..gl.glpass import GLResource

#: How long a named display that refuses the connection is tried again (seconds).
DISPLAY_RETRY_S = 1.5


class NoDisplayError(Exception):
    """GLFW cannot reach a display (no DISPLAY, or a server that does not answer)."""


def load_glfw() -> Any:
    """The pyGLFW module; NoDisplayError where GLFW's library cannot be loaded."""
    try:
        import glfw
    except ImportError as error:  # pyGLFW raises ImportError when libglfw cannot be loaded
        raise NoDisplayError(f"GLFW is not available ({error})") from None
    return glfw


class GlfwLoader:
    """Hands moderngl the window's GL functions, and makes the window's context current for
    ``with ctx:`` blocks through GLFW (which keeps GLFW's own idea of the current context right,
    whatever API, GLX or EGL, it made the context with)."""

    def __init__(self, glfw: Any, window: Any):
        self._glfw, self._window = glfw, window
        self._previous: list[Any] = []

    def load_opengl_function(self, name: str) -> int:
        """The address of the GL function ``name`` (0 if there is none)."""
        return self._glfw.get_proc_address(name) or 0

    def load(self, name: str) -> int:
        """:meth:`load_opengl_function` under older moderngl's name."""
        return self.load_opengl_function(name)

    def __enter__(self) -> None:
        self._previous.append(self._glfw.get_current_context())
        self._glfw.make_context_current(self._window)

    def __exit__(self, *exc: Any) -> None:
        self._glfw.make_context_current(self._previous.pop() if self._previous else None)

    def release(self) -> None:
        """Nothing to free: GLFW destroys the context with the window."""


class GlfwWindow(GLResource):
    """A window of ``size`` framebuffer pixels and its moderngl context ``ctx``.

    GLFW is one per process: the first window initialises it and terminates it when released;
    a window opened while another is open uses it as it is. On high-DPI screens the window is
    made correspondingly smaller in screen units, so that its framebuffer has ``size`` pixels.
    No context is current between uses: with the window's (GLX) context current on this
    thread, another API's context (an EGL renderer beside the window) could not be made
    current, and its GL calls would land in the window's context.
    """

    def __init__(self, size: tuple[int, int], *, title: str = "raymarch", visible: bool = True, vsync: bool = True):
        self.glfw = glfw = load_glfw()
        self.handle: Any = None
        self.ctx: moderngl.Context | None = None
        self._errors: list[tuple[int, str]] = []
        self._windowed: tuple[int, int, int, int] | None = None  # x, y, width, height before fullscreen
        self._previous_error_callback = glfw.set_error_callback(self._on_error)
        self._owns_glfw = not self._initialised()
        if self._owns_glfw and not self._init():
            glfw.set_error_callback(self._previous_error_callback)
            raise NoDisplayError(self.last_error("glfw.init failed"))
        try:
            self._open(size, title, visible, vsync)
        except BaseException:
            self.release()
            raise

    # -- GLFW itself -----------------------------------------------------------------------------
    def _on_error(self, code: int, description: bytes) -> None:
        text = description.decode(errors="replace") if isinstance(description, bytes) else str(description)
        self._errors.append((int(code), text))

    def last_error(self, default: str) -> str:
        """GLFW's last error message, or ``default`` if it reported none."""
        return self._errors[-1][1] if self._errors else default

    def _init(self) -> bool:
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

    def _initialised(self) -> bool:
        seen = len(self._errors)
        self.glfw.get_current_context()  # reports GLFW_NOT_INITIALIZED before glfw.init()
        return not any(code == self.glfw.NOT_INITIALIZED for code, _ in self._errors[seen:])

    # -- the window and its context ----------------------------------------------------------------
    def _open(self, size: tuple[int, int], title: str, visible: bool, vsync: bool) -> None:
        glfw = self.glfw
        width, height = size
        glfw.default_window_hints()
        glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 3)
        glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
        glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
        glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
        glfw.window_hint(glfw.DOUBLEBUFFER, True)
        glfw.window_hint(glfw.VISIBLE, bool(visible))
        self.handle = glfw.create_window(width, height, title, None, None)
        if not self.handle:
            raise ContextError(f"could not open an OpenGL 3.3 core window ({self.last_error('no reason given')})")
        # High DPI: the framebuffer may be larger than the window in screen units. The picture's
        # size is counted in framebuffer pixels, so shrink the window until they match.
        fb = glfw.get_framebuffer_size(self.handle)
        if tuple(fb) != (width, height) and fb[0] > 0 and fb[1] > 0:
            win = glfw.get_window_size(self.handle)
            glfw.set_window_size(self.handle, max(1, round(width * win[0] / fb[0])), max(1, round(height * win[1] / fb[1])))
        loader = GlfwLoader(glfw, self.handle)
        with loader:  # current while moderngl attaches; the previous context (none) afterwards
            glfw.swap_interval(1 if vsync else 0)
            try:
                moderngl.init_context(loader)
                self.ctx = moderngl.get_context()
            except Exception as error:
                raise ContextError(f"could not attach to the window's OpenGL context ({error})") from error
        if self.ctx.version_code < REQUIRED_GL:
            raise ContextError(f"the window's OpenGL is {self.ctx.version_code}, raymarch needs {REQUIRED_GL}")

    @property
    def framebuffer_size(self) -> tuple[int, int]:
        """The framebuffer's size in pixels."""
        width, height = self.glfw.get_framebuffer_size(self.handle)
        return int(width), int(height)

    @property
    def window_size(self) -> tuple[int, int]:
        """The window's size in screen units."""
        width, height = self.glfw.get_window_size(self.handle)
        return int(width), int(height)

    @property
    def fullscreen(self) -> bool:
        """Whether the window is on a monitor in fullscreen mode."""
        return bool(self.glfw.get_window_monitor(self.handle))

    def set_fullscreen(self, on: bool) -> bool:
        """Put the window fullscreen on the primary monitor at its video mode, or back where and
        as large as it was. Returns whether it is fullscreen afterwards (False where GLFW has no
        monitor)."""
        glfw = self.glfw
        if on == self.fullscreen:
            return on
        if on:
            monitor = glfw.get_primary_monitor()
            mode = glfw.get_video_mode(monitor) if monitor else None
            if not mode:
                return False
            self._windowed = (*glfw.get_window_pos(self.handle), *glfw.get_window_size(self.handle))
            glfw.set_window_monitor(self.handle, monitor, 0, 0, mode.size.width, mode.size.height, mode.refresh_rate)
        else:
            x, y, width, height = self._windowed or (64, 64, *self.window_size)
            glfw.set_window_monitor(self.handle, None, x, y, width, height, 0)
        return self.fullscreen

    def set_title(self, title: str) -> None:
        """Name the window ``title``."""
        self.glfw.set_window_title(self.handle, title)

    @property
    def content_scale(self) -> float:
        """The vertical content scale (2 on a typical high-DPI screen)."""
        return float(self.glfw.get_window_content_scale(self.handle)[1])

    def _release(self) -> None:
        """Release the context, destroy the window, and terminate GLFW if this window started it."""
        glfw = self.glfw
        try:
            if self.ctx is not None:
                self.ctx.release()
        finally:
            self.ctx = None
            if self.handle is not None:
                glfw.destroy_window(self.handle)
                self.handle = None
            if self._owns_glfw:
                glfw.terminate()
            glfw.set_error_callback(self._previous_error_callback)
