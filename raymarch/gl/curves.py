"""Plane curves drawn in a fragment shader (shaders/curves.frag), as anti-aliased lines of
constant pixel width over a grid and axes.

>>> from raymarch.gl.context import create_context
>>> ctx = create_context()
>>> with CurveRenderer(ctx) as curves:
...     rgb = curves.render([Curve.lame(1.5), Curve.oblique(0.5)], View2D.square(1.2), (320, 320))
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from ..model.color import srgb_to_linear
from ..model.curves import KINDS, MAX_CURVES, Curve, Style, View2D
from ..model.errors import ParameterError
from .glpass import GLPass
from .ids import CURVES_OUTPUT_COLOR, CURVES_OUTPUT_DATA


class CurveRenderer(GLPass):
    """Draws families of plane curves (shaders/curves.frag) on a borrowed context."""

    fragment = "curves.frag"

    def uniforms(self, curves: Sequence[Curve], view: View2D, size: tuple[int, int], style: Style, ssaa: int) -> dict[str, Any]:
        """The uniforms that draw ``curves`` in ``view`` at ``size`` with ``style``."""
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
            "u_output": CURVES_OUTPUT_COLOR,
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
        uniforms["u_output"] = CURVES_OUTPUT_DATA
        return self.run(uniforms, size, data=True)
