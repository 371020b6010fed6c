"""Plane curves of the paper drawn in a fragment shader: the Lamé curve and the oblique squircle.

Each curve is the zero set of a field F (positive inside), drawn as an anti-aliased line of constant
pixel width from the distance estimate F/|∇F| (with a second-order correction where the curve
shrinks to points). Several curves are overlaid in their own colours over a grid and axes.

>>> from raymarch.context import create_context
>>> ctx = create_context()
>>> with CurveRenderer(ctx) as curves:
...     rgb = curves.render([Curve.lame(1.5), Curve.oblique(0.5)], View2D.square(1.2), (320, 320))
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Sequence

import moderngl
import numpy as np

from .context import release_framebuffer
from .shaders import load_source
from .surfaces import PARAMETERS, Parameter, ParameterError
from .uniforms import srgb_to_linear

#: Kinds, as in shaders/lib/curves.glsl.
KIND_LAME, KIND_OBLIQUE = 0, 1
KINDS = {"lame": KIND_LAME, "oblique": KIND_OBLIQUE}
MAX_CURVES = 8

#: The overshoot of the *plane* oblique squircle lives in [0, 2] (the 3D one in [0, 4]).
OVERSHOOT_2D = Parameter("h", "overshoot h of the oblique squircle", 0.0, 2.0)

#: Distinct colours for the members of a family (sRGB), in order.
PALETTE: tuple[tuple[float, float, float], ...] = (
    (0.122, 0.467, 0.706),  # blue
    (0.839, 0.153, 0.157),  # red
    (0.173, 0.627, 0.173),  # green
    (1.000, 0.498, 0.055),  # orange
    (0.580, 0.404, 0.741),  # purple
    (0.549, 0.337, 0.294),  # brown
    (0.890, 0.467, 0.761),  # pink
    (0.090, 0.745, 0.812),  # cyan
)

OUTPUT_COLOR, OUTPUT_DATA = 0, 1


def family_color(index: int) -> tuple[float, float, float]:
    return PALETTE[index % len(PALETTE)]


def format_value(value: float) -> str:
    """A parameter value for a label: 'inf' as ∞, short decimals otherwise."""
    if math.isinf(value):
        return "∞"
    return f"{value:.4g}"


@dataclass(frozen=True)
class Curve:
    """One plane curve. ``kind`` is 'lame' (reads p, r) or 'oblique' (reads s, r, h).

    ``clip`` > 0 restricts the curve to the square |x|, |y| <= clip (drawn faintly outside), as
    the paper draws the oblique squircle in Figure 6; ``label`` is the legend's text.
    """

    kind: str
    p: float = 2.0
    s: float = 1.0
    r: float = 1.0
    h: float = 0.0
    color: tuple[float, float, float] = PALETTE[0]
    label: str = ""
    clip: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ParameterError("curve", f"unknown curve {self.kind!r}; choose one of {', '.join(KINDS)}")
        object.__setattr__(self, "p", PARAMETERS["p"].check(self.p))
        object.__setattr__(self, "s", PARAMETERS["s"].check(self.s))
        object.__setattr__(self, "r", PARAMETERS["r"].check(self.r))
        object.__setattr__(self, "h", OVERSHOOT_2D.check(self.h))
        clip = float(self.clip)
        if not (math.isfinite(clip) and clip >= 0.0):
            raise ParameterError("clip", f"{self.clip} is outside [0, inf)")
        object.__setattr__(self, "clip", clip)
        if not self.label:
            object.__setattr__(self, "label", self.default_label())

    @classmethod
    def lame(cls, p: float, r: float = 1.0, **kw: Any) -> "Curve":
        return cls("lame", p=p, r=r, **kw)

    @classmethod
    def oblique(cls, s: float, r: float = 1.0, h: float = 0.0, **kw: Any) -> "Curve":
        return cls("oblique", s=s, r=r, h=h, **kw)

    def default_label(self) -> str:
        if self.kind == "lame":
            return f"p = {format_value(self.p)}"
        text = f"s = {format_value(self.s)}"
        return text + (f", h = {format_value(self.h)}" if self.s >= 1.0 and self.h else "")

    def replace(self, **changes: Any) -> "Curve":
        return replace(self, **changes)

    def uniform_params(self) -> tuple[float, float, float, float]:
        if self.kind == "lame":
            return (-1.0 if math.isinf(self.p) else self.p, self.r, 0.0, self.clip)
        return (self.s, self.r, self.h, self.clip)

    def period(self) -> float | None:
        """The oblique squircle repeats every 2r/s along both axes; the Lamé curve does not."""
        if self.kind == "oblique" and self.s > 0.0:
            return 2.0 * self.r / self.s
        return None


@dataclass(frozen=True)
class View2D:
    """The world rectangle a panel shows: its centre and the world size of one pixel is set by
    ``half_width`` (half the panel's width in world units)."""

    center: tuple[float, float] = (0.0, 0.0)
    half_width: float = 1.2

    def __post_init__(self) -> None:
        hw = float(self.half_width)
        if not (math.isfinite(hw) and hw > 0.0):
            raise ParameterError("extent", f"{self.half_width} is outside (0, inf)")
        object.__setattr__(self, "half_width", hw)
        object.__setattr__(self, "center", (float(self.center[0]), float(self.center[1])))

    @classmethod
    def square(cls, half_width: float, center: tuple[float, float] = (0.0, 0.0)) -> "View2D":
        return cls(center=center, half_width=half_width)

    def pixel_size(self, size: tuple[int, int]) -> float:
        return 2.0 * self.half_width / size[0]

    def to_pixel(self, x: float | np.ndarray, y: float | np.ndarray, size: tuple[int, int]):
        """World point to (column, row) in an image of ``size`` with row 0 at the top (float)."""
        ps = self.pixel_size(size)
        column = (np.asarray(x) - self.center[0]) / ps + size[0] / 2.0 - 0.5
        row = size[1] / 2.0 - 0.5 - (np.asarray(y) - self.center[1]) / ps
        return column, row

    def to_world(self, column: float | np.ndarray, row: float | np.ndarray, size: tuple[int, int]):
        """Centre of pixel (column, row), row 0 at the top, in world coordinates."""
        ps = self.pixel_size(size)
        x = self.center[0] + (np.asarray(column) + 0.5 - size[0] / 2.0) * ps
        y = self.center[1] + (size[1] / 2.0 - np.asarray(row) - 0.5) * ps
        return x, y

    def bounds(self, size: tuple[int, int]) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the panel."""
        ps = self.pixel_size(size)
        half_h = 0.5 * size[1] * ps
        return (self.center[0] - self.half_width, self.center[0] + self.half_width,
                self.center[1] - half_h, self.center[1] + half_h)


@dataclass(frozen=True)
class Style:
    """How a panel looks (sRGB colours, widths in pixels)."""

    line_width: float = 2.5
    background: tuple[float, float, float] = (1.0, 1.0, 1.0)
    grid_color: tuple[float, float, float] = (0.90, 0.90, 0.92)
    axis_color: tuple[float, float, float] = (0.45, 0.45, 0.48)
    grid_spacing: float = 0.0      # world units; 0 for none
    axes: bool = True
    outside_alpha: float = 0.22    # curves outside their clip square

    def __post_init__(self) -> None:
        width = float(self.line_width)
        if not (math.isfinite(width) and 0.1 <= width <= 64.0):
            raise ParameterError("line-width", f"{self.line_width} is outside [0.1, 64] pixels")
        object.__setattr__(self, "line_width", width)



class ShaderPass:
    """One fullscreen-triangle program on a borrowed moderngl context, drawn into FBOs."""

    fragment = ""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        with ctx:
            self.program = ctx.program(vertex_shader=load_source("fullscreen.vert"),
                                       fragment_shader=load_source(self.fragment))
            self.vao = ctx.vertex_array(self.program, [])
            self.max_size = int(min(ctx.info["GL_MAX_VIEWPORT_DIMS"]))

    def set_uniforms(self, uniforms: dict[str, Any]) -> None:
        for name, value in uniforms.items():
            if name in self.program:  # the compiler drops what a pass does not read
                self.program[name].value = value

    def check_size(self, size: tuple[int, int]) -> tuple[int, int]:
        try:
            width, height = (int(x) for x in size)
        except (TypeError, ValueError):
            raise ParameterError("size", f"{size!r} is not WIDTHxHEIGHT") from None
        if not (1 <= width <= self.max_size and 1 <= height <= self.max_size):
            raise ParameterError("size", f"{width}x{height} is outside 1..{self.max_size} pixels per side")
        return width, height

    def run(self, uniforms: dict[str, Any], size: tuple[int, int], data: bool = False) -> np.ndarray:
        """Draw once into a fresh FBO of ``size``; (H, W, 4) uint8 or float32, row 0 at the top."""
        width, height = self.check_size(size)
        dtype = "f4" if data else "f1"
        with self.ctx:
            texture = self.ctx.texture((width, height), 4, dtype=dtype)
            framebuffer = self.ctx.framebuffer(color_attachments=[texture])
            try:
                self.set_uniforms(uniforms)
                framebuffer.use()
                self.vao.render(moderngl.TRIANGLES, vertices=3)
                raw = framebuffer.read(components=4, dtype=dtype)
            finally:
                release_framebuffer(framebuffer)
        array = np.frombuffer(raw, np.float32 if data else np.uint8).reshape(height, width, 4)
        return np.ascontiguousarray(array[::-1])

    def release(self) -> None:
        if self.program is None:
            return
        with self.ctx:
            self.vao.release()
            self.program.release()
        self.program = None  # type: ignore[assignment]

    def __enter__(self):
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


class CurveRenderer(ShaderPass):
    """Draws families of plane curves (shaders/curves.frag) on a borrowed context."""

    fragment = "curves.frag"

    def uniforms(self, curves: Sequence[Curve], view: View2D, size: tuple[int, int], style: Style, ssaa: int) -> dict[str, Any]:
        curves = list(curves)
        if len(curves) > MAX_CURVES:
            raise ParameterError("curves", f"{len(curves)} curves in one panel; at most {MAX_CURVES}")
        pad = MAX_CURVES - len(curves)
        return {
            "u_resolution": (float(size[0]), float(size[1])),
            "u_center": view.center,
            "u_pixel": view.pixel_size(size),
            "u_count": len(curves),
            "u_kind": [KINDS[c.kind] for c in curves] + [0] * pad,
            "u_params": [c.uniform_params() for c in curves] + [(2.0, 1.0, 0.0, 0.0)] * pad,
            "u_color": [srgb_to_linear(c.color) for c in curves] + [(0.0, 0.0, 0.0)] * pad,
            "u_outside_alpha": float(style.outside_alpha),
            "u_line_width": style.line_width,
            "u_background": srgb_to_linear(style.background),
            "u_grid_color": srgb_to_linear(style.grid_color),
            "u_axis_color": srgb_to_linear(style.axis_color),
            "u_grid_spacing": float(style.grid_spacing),
            "u_axes": bool(style.axes),
            "u_ssaa": int(ssaa),
            "u_output": OUTPUT_COLOR,
            "u_probe": 0,
        }

    def render(self, curves: Sequence[Curve], view: View2D, size: tuple[int, int],
               style: Style | None = None, ssaa: int = 2) -> np.ndarray:
        """The panel as (H, W, 3) uint8 sRGB, row 0 at the top."""
        if not (isinstance(ssaa, int) and 1 <= ssaa <= 8):
            raise ParameterError("ssaa", f"{ssaa!r} is outside 1..8")
        size = self.check_size(size)
        image = self.run(self.uniforms(curves, view, size, style or Style(), ssaa), size)
        return np.ascontiguousarray(image[..., :3])

    def data(self, curve: Curve, view: View2D, size: tuple[int, int], style: Style | None = None) -> np.ndarray:
        """(H, W, 4) float32 per pixel centre: F, |∇F|, distance to the curve in pixels, coverage."""
        size = self.check_size(size)
        uniforms = self.uniforms([curve], view, size, style or Style(), 1)
        uniforms["u_output"] = OUTPUT_DATA
        return self.run(uniforms, size, data=True)


def family(kind: str, values: Sequence[float], **common: Any) -> list[Curve]:
    """Curves of one family, one per value of its parameter (p for Lamé, s or h for the
    oblique squircle: pass ``vary='h'``), coloured from :data:`PALETTE`."""
    vary = common.pop("vary", "p" if kind == "lame" else "s")
    curves = []
    for i, value in enumerate(values):
        curves.append(Curve(kind, **{**common, vary: value}, color=family_color(i)))
    return curves
