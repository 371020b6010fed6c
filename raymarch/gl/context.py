"""Headless OpenGL contexts: EGL first (llvmpipe without a GPU, the GPU where there is one),
OSMesa as the fallback. Each context is a plain object that releases what it creates.

On a machine with several GPUs, ``create_context("egl", device=N)`` picks the N-th EGL device
(glcontext's ``device_index``, the order of ``eglQueryDevicesEXT``); the environment variable
``GLCONTEXT_DEVICE_INDEX``, which glcontext reads itself, overrides it."""

from __future__ import annotations

import ctypes
import ctypes.util
from typing import Any

import moderngl

from ..model.errors import ParameterError
from ..model.values import is_integer, shown

#: OpenGL version the shaders need (GLSL 3.30 core).
REQUIRED_GL = 330

BACKENDS = ("auto", "egl", "osmesa")


class ContextError(RuntimeError):
    """No OpenGL context could be made; the message names what to install."""


class OSMesaLoader:
    """Makes an OSMesa core-profile context current and resolves GL functions for moderngl.

    glcontext has no OSMesa backend, so moderngl is handed this object as its loader.
    """

    # From GL/osmesa.h.
    _FORMAT, _RGBA, _DEPTH_BITS, _PROFILE, _CORE = 0x22, 0x1908, 0x30, 0x33, 0x34
    _MAJOR, _MINOR, _UNSIGNED_BYTE = 0x36, 0x37, 0x1401

    def __init__(self) -> None:
        name = ctypes.util.find_library("OSMesa") or "libOSMesa.so.8"
        try:
            self._lib = ctypes.CDLL(name)
        except OSError:
            try:
                self._lib = ctypes.CDLL("libOSMesa.so.8")
            except OSError as error:
                raise ContextError(
                    "OSMesa is not available (install the Debian package libosmesa6)"
                ) from error
        lib = self._lib
        lib.OSMesaCreateContextAttribs.restype = ctypes.c_void_p
        lib.OSMesaCreateContextAttribs.argtypes = [ctypes.POINTER(ctypes.c_int), ctypes.c_void_p]
        lib.OSMesaMakeCurrent.restype = ctypes.c_ubyte
        lib.OSMesaMakeCurrent.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_uint, ctypes.c_int, ctypes.c_int]
        lib.OSMesaGetProcAddress.restype = ctypes.c_void_p
        lib.OSMesaGetProcAddress.argtypes = [ctypes.c_char_p]
        lib.OSMesaDestroyContext.argtypes = [ctypes.c_void_p]
        lib.OSMesaGetCurrentContext.restype = ctypes.c_void_p
        attributes = (ctypes.c_int * 11)(
            self._FORMAT, self._RGBA, self._DEPTH_BITS, 24, self._PROFILE, self._CORE,
            self._MAJOR, 3, self._MINOR, 3, 0,
        )
        self._handle = lib.OSMesaCreateContextAttribs(attributes, None)
        if not self._handle:
            raise ContextError("OSMesa could not create a GL 3.3 core context")
        # OSMesa draws its default framebuffer into client memory; frames go to FBOs, so 1x1 does.
        self._buffer = (ctypes.c_ubyte * 4)()
        self._previous: list[Any] = []
        self._make_current()

    def _make_current(self) -> None:
        if not self._lib.OSMesaMakeCurrent(self._handle, self._buffer, self._UNSIGNED_BYTE, 1, 1):
            raise ContextError("OSMesa could not make its context current")

    def load_opengl_function(self, name: str) -> int:
        """The address of the GL function ``name`` (0 if there is none)."""
        return self._lib.OSMesaGetProcAddress(name.encode()) or 0

    def load(self, name: str) -> int:
        """:meth:`load_opengl_function` under older moderngl's name."""
        return self.load_opengl_function(name)

    def __enter__(self) -> None:
        self._previous.append(self._lib.OSMesaGetCurrentContext())
        self._make_current()

    def __exit__(self, *exc: Any) -> None:
        self._previous.pop()

    def release(self) -> None:
        """Destroy the OSMesa context."""
        if self._handle:
            self._lib.OSMesaDestroyContext(self._handle)
            self._handle = None


#: Largest EGL device index taken (machines have a handful of GPUs).
MAX_DEVICE = 1023


def check_device(device: object) -> int | None:
    """``device`` if it is None or an EGL device index 0..MAX_DEVICE, else a ParameterError."""
    if device is None:
        return None
    if isinstance(device, bool) or not is_integer(device) or not 0 <= int(device) <= MAX_DEVICE:  # type: ignore[call-overload]
        raise ParameterError("egl-device", f"{shown(device)} is not an EGL device index 0..{MAX_DEVICE}")
    return int(device)  # type: ignore[call-overload]


def _create_egl(device: int | None = None) -> moderngl.Context:
    settings: dict[str, Any] = {"backend": "egl", "require": REQUIRED_GL}
    if device is not None:
        settings["device_index"] = device
    try:
        return moderngl.create_standalone_context(**settings)
    except Exception as error:  # glcontext raises plain Exceptions with C messages
        message = " ".join(str(error).split()) or type(error).__name__
        if device is not None and "device" in message:  # "requested device index 3, but found 1 devices"
            # A device index the machine does not have is bad input (exit 2), not a broken GL stack.
            raise ParameterError("egl-device", f"EGL device {device} is not there ({message}); devices count from 0") from None
        raise ContextError(
            f"EGL context failed ({message}); "
            "install the Debian packages libegl1 and libgl1"
        ) from error


def _create_osmesa() -> moderngl.Context:
    loader = OSMesaLoader()
    try:
        moderngl.init_context(loader)
        ctx = moderngl.get_context()
    except Exception as error:
        loader.release()
        raise ContextError(f"OSMesa context failed: {error}") from error
    if ctx.version_code < REQUIRED_GL:
        ctx.release()
        raise ContextError(f"OSMesa gave OpenGL {ctx.version_code}, raymarch needs {REQUIRED_GL}")
    return ctx


def create_context(backend: str = "auto", device: int | None = None) -> moderngl.Context:
    """A standalone moderngl context. ``auto`` tries EGL, then OSMesa. ``device`` picks the EGL
    device by its index (:func:`check_device`); with it, ``auto`` means EGL alone (a missing
    device is an error, not a quiet fall back to OSMesa) and ``osmesa`` is refused."""
    device = check_device(device)
    if device is not None:
        if backend == "osmesa":
            raise ContextError(f"an EGL device ({device}) was asked for, but the backend is osmesa")
        if backend in ("auto", "egl"):
            return _create_egl(device)
    if backend == "egl":
        return _create_egl()
    if backend == "osmesa":
        return _create_osmesa()
    if backend != "auto":  # bad input, not a machine without GL
        raise ParameterError("backend", f"unknown backend {shown(backend)}; choose one of {', '.join(BACKENDS)}")
    try:
        return _create_egl()
    except ContextError as egl_error:
        try:
            return _create_osmesa()
        except ContextError as osmesa_error:
            raise ContextError(
                "no headless OpenGL: install the Debian packages libegl1 and libgl1 "
                f"(or libosmesa6 for the fallback); EGL said: {egl_error.__cause__}; "
                f"OSMesa said: {osmesa_error}"
            ) from egl_error


def release_framebuffer(framebuffer: moderngl.Framebuffer) -> None:
    """Release a framebuffer and its attachments: releasing it alone leaves them alive."""
    attachments = list(framebuffer.color_attachments)
    if framebuffer.depth_attachment is not None:
        attachments.append(framebuffer.depth_attachment)
    framebuffer.release()
    for attachment in attachments:
        attachment.release()
