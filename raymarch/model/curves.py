"""Plane curves of the paper, the Lamé curve and the oblique squircle, and the 2D views they are drawn in.

Each curve is the zero set of a field F (positive inside), drawn as an anti-aliased line of constant
pixel width from the distance estimate F/|∇F| (with a second-order correction where the curve
shrinks to points). Several curves are overlaid in their own colours over a grid and axes.

:class:`raymarch.gl.curves.CurveRenderer` draws them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Sequence

import numpy as np

from .surfaces import PARAMETERS, Parameter, ParameterError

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
    """The sRGB colour of the ``index``-th member of a family."""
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
        """The Lamé curve |x|^p + |y|^p = r^p."""
        return cls("lame", p=p, r=r, **kw)

    @classmethod
    def oblique(cls, s: float, r: float = 1.0, h: float = 0.0, **kw: Any) -> "Curve":
        """The oblique squircle of squareness s, size r and overshoot h."""
        return cls("oblique", s=s, r=r, h=h, **kw)

    def default_label(self) -> str:
        """The legend's text when none is given: the curve's parameter."""
        if self.kind == "lame":
            return f"p = {format_value(self.p)}"
        text = f"s = {format_value(self.s)}"
        return text + (f", h = {format_value(self.h)}" if self.s >= 1.0 and self.h else "")

    def replace(self, **changes: Any) -> "Curve":
        """A copy with ``changes``."""
        return replace(self, **changes)

    def uniform_params(self) -> tuple[float, float, float, float]:
        """The curve's parameters as the shader's vec4 (p or s, r, h, clip)."""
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
        """The square view of half-width ``half_width`` around ``center``."""
        return cls(center=center, half_width=half_width)

    def pixel_size(self, size: tuple[int, int]) -> float:
        """World units per pixel in a picture of ``size``."""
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



def family(kind: str, values: Sequence[float], **common: Any) -> list[Curve]:
    """Curves of one family, one per value of its parameter (p for Lamé, s or h for the
    oblique squircle: pass ``vary='h'``), coloured from :data:`PALETTE`."""
    vary = common.pop("vary", "p" if kind == "lame" else "s")
    curves = []
    for i, value in enumerate(values):
        curves.append(Curve(kind, **{**common, vary: value}, color=family_color(i)))
    return curves
