"""Cross sections drawn by shaders/section.frag: the section face on, or the surface cut by the
plane in 3D with the section drawn on it. The plane is only uniforms, so a window can move it
every frame.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..model.camera import Camera
from ..model.color import srgb_to_linear
from ..model.curves import KINDS, Curve, View2D
from ..model.framing import scene_extent
from ..model.lighting import ao_samples
from ..model.planes import Plane, SectionStyle
from ..model.scene import CELL, Scene
from ..model.tracing import Tracing
from .glpass import GLPass
from .ids import MODE_CUT, MODE_DATA, MODE_PLANE, OUTPUT_COLOR
from .nodal import scene_prelude
from .uniforms import box_uniforms, frame_uniforms, shader_surface


def tracing_of(uniforms: dict[str, Any]) -> int:
    """The tracer id a pass's uniforms carry."""
    return int(uniforms["u_tracer"])


class SectionRenderer(GLPass):
    """Draws sections (shaders/section.frag) on a borrowed moderngl context."""

    fragment = "section.frag"

    @staticmethod
    def _variant(scene: Scene, tracer: int) -> dict[str, int]:
        """What a section program is specialised for, as the renderer's: the surface family and
        the tracer (llvmpipe runs both sides of a branch on a uniform)."""
        return {"SURFACE_FIXED": shader_surface(scene), "TRACER_FIXED": tracer}

    def _uniforms(self, scene: Scene, plane: Plane, match: Curve | None, style: SectionStyle, ssaa: int) -> dict[str, Any]:
        # The scene's own uniforms (the same names as in raymarch.frag), with a camera that is
        # only used by the cut view.
        uniforms: dict[str, Any] = {
            **plane.uniforms(),
            "u_section_curvature": 0.0,
            "u_section_color": srgb_to_linear(style.section_color),
            "u_section_width": float(style.section_width),
            "u_match": match is not None,
            "u_match_kind": KINDS[match.kind] if match is not None else 0,
            "u_match_params": match.uniform_params() if match is not None else (2.0, 1.0, 0.0, 0.0),
            "u_match_color": srgb_to_linear(style.match_color),
            "u_match_width": float(style.match_width),
            "u_fill_positive": srgb_to_linear(style.fill_positive),
            "u_fill_negative": srgb_to_linear(style.fill_negative),
            "u_sheet_alpha": float(style.sheet_alpha),
            "u_grid_color": srgb_to_linear(style.grid_color),
            "u_axis_color": srgb_to_linear(style.axis_color),
            "u_grid_spacing": float(style.grid_spacing),
            "u_axes": bool(style.axes),
            "u_ssaa": int(ssaa),
        }
        return uniforms

    def plane(self, scene: Scene, plane: Plane, view: View2D, size: tuple[int, int], match: Curve | None = None,
              style: SectionStyle | None = None, ssaa: int = 2) -> np.ndarray:
        """The section seen face on: (H, W, 3) uint8, row 0 at the top; (x, y) are the plane's
        coordinates (for z = z0: world x to the right, y up)."""
        size = self.check_size(size)
        uniforms = self._plane_uniforms(scene, plane, view, size, match, style or SectionStyle(), ssaa)
        return np.ascontiguousarray(self.run(uniforms, size, defines=self._variant(scene, tracing_of(uniforms)),
                                             prelude=scene_prelude(scene))[..., :3])

    def data(self, scene: Scene, plane: Plane, view: View2D, size: tuple[int, int]) -> np.ndarray:
        """(H, W, 4) float32 at pixel centres of the plane view: f, |∇f| in the plane, distance
        to the section curve in pixels, 1."""
        size = self.check_size(size)
        uniforms = self._plane_uniforms(scene, plane, view, size, None, SectionStyle(), 1)
        uniforms["u_mode"] = MODE_DATA
        return self.run(uniforms, size, data=True, defines=self._variant(scene, tracing_of(uniforms)),
                        prelude=scene_prelude(scene))

    def _plane_uniforms(self, scene, plane, view, size, match, style, ssaa) -> dict[str, Any]:
        dummy = Camera()
        uniforms = frame_uniforms(scene, dummy, size, Tracing(), OUTPUT_COLOR, ssaa)
        uniforms.update(self._uniforms(scene, plane, match, style, ssaa))
        uniforms.update({"u_mode": MODE_PLANE, "u_resolution": (float(size[0]), float(size[1])),
                         "u_center": view.center, "u_pixel": view.pixel_size(size)})
        return uniforms

    def cut(self, scene: Scene, camera: Camera, plane: Plane, size: tuple[int, int], match: Curve | None = None,
            style: SectionStyle | None = None, ssaa: int = 2, tracing: Tracing | None = None) -> np.ndarray:
        """The surface in the half-space on the far side of the plane's normal (n·p <= n·origin),
        inside the scene's clip box, with the plane as a translucent sheet carrying the section
        curve (and ``match``): (H, W, 3) uint8, row 0 at the top."""
        size = self.check_size(size)
        uniforms = self._cut_uniforms(scene, camera, plane, size, match, style, ssaa, tracing)
        return np.ascontiguousarray(self.run(uniforms, size, defines=self._variant(scene, tracing_of(uniforms)),
                                             prelude=scene_prelude(scene))[..., :3])

    def draw_cut(self, framebuffer: Any, scene: Scene, camera: Camera, plane: Plane, size: tuple[int, int],
                 match: Curve | None = None, style: SectionStyle | None = None, ssaa: int = 2,
                 tracing: Tracing | None = None, ao_samples: int | None = None) -> None:
        """What :meth:`cut` draws, into ``framebuffer``'s viewport (a window's canvas) instead of a
        fresh framebuffer read back. ``size`` is the whole picture's: pixels come from gl_FragCoord,
        which counts the viewport's offset, so a viewport over some rows of a framebuffer of
        ``size`` draws those rows of the picture. Only uniforms change from one call to the next.
        ``ao_samples``: directions of occlusion per sample (None: a still's share)."""
        size = self.check_size(size)
        uniforms = self._cut_uniforms(scene, camera, plane, size, match, style, ssaa, tracing)
        defines = self._variant(scene, tracing_of(uniforms))
        if ao_samples is not None:
            uniforms["u_ao_samples"] = int(ao_samples)
            if ao_samples == 0:  # a moving frame: compiled without occlusion (see Renderer._variant)
                defines["AO_SAMPLES_FIXED"] = 0
        self.draw_program(defines, uniforms, framebuffer, scene_prelude(scene))

    def _cut_uniforms(self, scene, camera, plane, size, match, style, ssaa, tracing) -> dict[str, Any]:
        uniforms = frame_uniforms(scene, camera, size, tracing or Tracing(), OUTPUT_COLOR, ssaa, ao_samples(ssaa))
        uniforms.update(self._uniforms(scene, plane, match, style or SectionStyle(), ssaa))
        uniforms["u_mode"] = MODE_CUT
        if uniforms["u_bounds"] < 0.0 and scene.bounds == CELL and scene.box is None:
            # A surface that does not repeat (Lame) has no cell; the sheet ends at the box it
            # lies in, not at the far plane (which tinted the whole sky).
            extent = scene_extent(scene)
            if extent is not None:
                uniforms.update(box_uniforms((1.001 * extent[0], 1.001 * extent[1])))
        # The renderer folds the eye into the period cell on the unbounded lattice; do the same to
        # the plane so that the two stay together.
        shift = np.asarray(uniforms["u_eye"]) - np.asarray(camera.eye, dtype=np.float64)
        if np.any(shift):
            uniforms["u_plane_origin"] = tuple(np.asarray(plane.origin) + shift)
        return uniforms
