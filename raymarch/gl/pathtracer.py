"""Path-traced stills (docs/math.md §8): N paths per pixel on the exact surface, progressively.

:class:`PathTracer` draws ``shaders/pathtrace.frag`` one sample per pixel per pass, each pass
adding its sample to the sum of the passes before in a float32 target (two textures, ping-pong),
tile by tile in a fixed order. A sample's random numbers are a hash of the seed, the pixel, the
sample's index and the dimension, and each pixel's sum is taken in the same order every time,
so one seed gives the same bits on every run. Every segment of a path is traced with the
camera rays' safe tracer (``lib/trace.glsl``); sample 0 of a pixel is the raster's camera ray
through its centre, whose hit :meth:`PathTracer.depth` returns.
"""

from __future__ import annotations

import math
from typing import Any, Callable

import moderngl
import numpy as np

from ..model.budget import check_budget
from ..model.camera import Camera
from ..model.color import linear_to_srgb8
from ..model.errors import ParameterError
from ..model.pathtracing import PathTracing
from ..model.polys import default_color_range
from ..model.scene import Scene
from ..model.tracing import Tracing
from ..model.values import is_integer, shown
from .context import release_framebuffer
from .glpass import GLPass
from .ids import OUTPUT_DEPTH, OUTPUT_LINEAR
from .nodal import scene_prelude
from .renderer import Renderer
from .uniforms import frame_uniforms, shader_surface

#: Largest tile one pass draws: a pass is one path per pixel of a tile, so this bounds the time
#: of one draw call (a GPU's watchdog) and the two float32 targets.
PATH_TILE = 512
#: What :meth:`PathTracer.render` returns.
PATH_AOVS = ("color", "depth")
#: Texture unit of the sum of earlier passes (the pattern takes unit 0).
ACCUM_UNIT = 1
#: Sample indices are the shader's int: 0..2^31 - 1.
MAX_SAMPLE_INDEX = 2**31 - 1

Progress = Callable[[int], Any]


class PathTracer(GLPass):
    """Path-traced pictures on a moderngl context (made headless with ``backend`` and ``device``
    unless ``ctx`` is given), with the tracing settings of ``tracing``. It keeps a raster
    :class:`~raymarch.gl.renderer.Renderer` on the same context, ``raster``, for the patterns'
    textures and for comparing with the raster's AOVs."""

    fragment = "pathtrace.frag"

    def __init__(self, ctx: moderngl.Context | None = None, backend: str = "auto", tracing: Tracing | None = None,
                 device: int | None = None) -> None:
        if tracing is not None and not isinstance(tracing, Tracing):
            raise ParameterError("tracing", f"{shown(tracing)} is not a raymarch.Tracing")
        if tracing is not None and tracing.tracer == "floor":
            raise ParameterError("tracer", "floor is the benchmark's cost floor, not a tracer: paths need a safe tracer")
        self._pairs: dict[tuple[int, int], tuple[tuple[moderngl.Texture, moderngl.Framebuffer], ...]] = {}
        super().__init__(ctx, backend, device)
        try:
            self.raster = Renderer(self.ctx, tracing=tracing)
        except Exception:
            super()._release()
            raise
        self.tracing = self.raster.tracing

    # -- programs and targets ---------------------------------------------------------------------
    def _variant(self, scene: Scene, output: int) -> dict[str, int]:
        """The specialisation: surface family, output, tracer, pattern on/off (as the raster's)."""
        return {"SURFACE_FIXED": shader_surface(scene), "OUTPUT_FIXED": output,
                "TRACER_FIXED": self.tracing.shader_id, "TEXTURE_FIXED": int(scene.texture is not None)}

    def _pair(self, width: int, height: int) -> tuple[tuple[moderngl.Texture, moderngl.Framebuffer], ...]:
        """Two float32 RGBA targets of one tile's size: each pass reads one and writes the other."""
        key = (width, height)
        if key not in self._pairs:
            while len(self._pairs) >= 4:  # tiles at the picture's edges come in a few sizes
                for _, framebuffer in self._pairs.pop(next(iter(self._pairs))):
                    release_framebuffer(framebuffer)
            pair = []
            for _ in range(2):
                texture = self.ctx.texture((width, height), 4, dtype="f4")
                texture.filter = (moderngl.NEAREST, moderngl.NEAREST)  # complete without mipmaps
                texture.repeat_x = texture.repeat_y = False
                pair.append((texture, self.ctx.framebuffer(color_attachments=[texture])))
            self._pairs[key] = tuple(pair)
        return self._pairs[key]

    def _uniforms(self, scene: Scene, camera: Camera, size: tuple[int, int], output: int,
                  paths: PathTracing) -> dict[str, Any]:
        uniforms = frame_uniforms(scene, camera, size, self.tracing, output)
        uniforms.update({
            "u_seed": int(paths.seed),
            "u_transparent": bool(scene.transparent),
            "u_max_bounces": int(paths.max_bounces),
            "u_key_light": float(paths.key_light),
            "u_key_cos": math.cos(paths.key_radius),
            "u_specular": float(paths.specular),
            "u_roughness": float(paths.roughness),
            "u_accum": ACCUM_UNIT,
        })
        return uniforms

    def _checked(self, scene: Any, camera: Any, size: Any, paths: Any = None) -> tuple[Scene, tuple[int, int]]:
        self.check_alive()
        if not isinstance(scene, Scene):
            raise ParameterError("scene", f"{shown(scene)} is not a raymarch.Scene")
        if not isinstance(camera, Camera):
            raise ParameterError("camera", f"{shown(camera)} is not a raymarch.Camera")
        if paths is not None and not isinstance(paths, PathTracing):
            raise ParameterError("paths", f"{shown(paths)} is not a raymarch PathTracing")
        width, height = self.check_size(size)
        check_budget((width, height), 1)
        if scene.color_by != "side" and scene.color_range is None:
            scene = scene.replace(color_range=default_color_range(scene))
        return scene, (width, height)

    @staticmethod
    def tiles(size: tuple[int, int]) -> list[tuple[int, int, int, int]]:
        """The tiles of a picture in the order they are drawn: (x0, y0, width, height) in GL
        pixels from the bottom left, rows of tiles from the bottom."""
        width, height = size
        return [(x0, y0, min(PATH_TILE, width - x0), min(PATH_TILE, height - y0))
                for y0 in range(0, height, PATH_TILE) for x0 in range(0, width, PATH_TILE)]

    # -- pictures ---------------------------------------------------------------------------------
    def sums(self, scene: Scene, camera: Camera, size: tuple[int, int], paths: PathTracing,
             progress: Progress | None = None, first: int = 0) -> np.ndarray:
        """The float32 sums of ``paths.samples`` samples per pixel, (H, W, 4) with row 0 at the
        top: radiance (linear light; a miss adds the sky, or nothing with a transparent
        background) and the number of samples whose camera ray met the surface. The samples
        are those of index ``first`` on, added in that order (so a picture can be continued).
        ``progress`` is called with 1 after each pass (``samples`` passes per tile)."""
        scene, (width, height) = self._checked(scene, camera, size, paths)
        if not is_integer(first) or not 0 <= first <= MAX_SAMPLE_INDEX - paths.samples:
            raise ParameterError("first", f"{shown(first)} is outside 0..{MAX_SAMPLE_INDEX - paths.samples}")
        image = np.empty((height, width, 4), np.float32)
        uniforms = self._uniforms(scene, camera, (width, height), OUTPUT_LINEAR, paths)
        defines, prelude = self._variant(scene, OUTPUT_LINEAR), scene_prelude(scene)
        with self.current():
            pattern = self.raster._texture_for(scene)
            pattern.use(location=0)
            uniforms["u_texture_size"] = float(pattern.width)
            for x0, y0, tw, th in self.tiles((width, height)):
                pair = self._pair(tw, th)
                uniforms["u_pixel_offset"] = (float(x0), float(y0))
                for index in range(paths.samples):
                    source, (_, target) = pair[(index + 1) % 2][0], pair[index % 2]
                    source.use(location=ACCUM_UNIT)
                    uniforms["u_sample"], uniforms["u_accumulate"] = int(first) + index, index > 0
                    self.draw_program(defines, uniforms, target, prelude)
                    if progress is not None:
                        progress(1)
                raw = pair[(paths.samples - 1) % 2][1].read(components=4, dtype="f4")
                image[y0 : y0 + th, x0 : x0 + tw] = np.frombuffer(raw, np.float32).reshape(th, tw, 4)
        return image[::-1]

    def linear_color(self, scene: Scene, camera: Camera, size: tuple[int, int], paths: PathTracing,
                     progress: Progress | None = None) -> np.ndarray:
        """The path-traced picture in linear light, (H, W, 4) float64: the mean radiance
        (straight, not premultiplied, with a transparent background) and the coverage, the
        fraction of samples whose camera ray met the surface."""
        sums = self.sums(scene, camera, size, paths, progress).astype(np.float64)
        coverage = sums[..., 3:4] / paths.samples
        if scene.transparent:
            rgb = np.where(sums[..., 3:4] > 0, sums[..., :3] / np.maximum(sums[..., 3:4], 1.0), 0.0)
        else:
            rgb = sums[..., :3] / paths.samples
        return np.concatenate([rgb, coverage], axis=-1)

    def color(self, scene: Scene, camera: Camera, size: tuple[int, int], paths: PathTracing,
              progress: Progress | None = None) -> np.ndarray:
        """The path-traced picture: (H, W, 3) uint8 sRGB, or (H, W, 4) with straight alpha (the
        fraction of samples that meet the surface) for a transparent background."""
        linear = self.linear_color(scene, camera, size, paths, progress)
        rgb = linear_to_srgb8(linear[..., :3])
        if not scene.transparent:
            return rgb
        alpha = np.round(linear[..., 3:4] * 255.0).astype(np.uint8)
        return np.concatenate([rgb, alpha], axis=-1)

    def depth(self, scene: Scene, camera: Camera, size: tuple[int, int]) -> np.ndarray:
        """Distance along each pixel's sample 0 (the ray through its centre) to its first hit,
        traced by the path tracer's program: (H, W) float32, +inf on a miss. It equals the
        raster's ``depth`` AOV."""
        scene, (width, height) = self._checked(scene, camera, size)
        image = np.empty((height, width, 4), np.float32)
        uniforms = self._uniforms(scene, camera, (width, height), OUTPUT_DEPTH, PathTracing())
        defines, prelude = self._variant(scene, OUTPUT_DEPTH), scene_prelude(scene)
        with self.current():
            for x0, y0, tw, th in self.tiles((width, height)):
                target = self.target(tw, th, "data")
                uniforms["u_pixel_offset"] = (float(x0), float(y0))
                self.draw_program(defines, uniforms, target, prelude)
                raw = target.read(components=4, dtype="f4")
                image[y0 : y0 + th, x0 : x0 + tw] = np.frombuffer(raw, np.float32).reshape(th, tw, 4)
        image = image[::-1]
        return np.where(image[..., 3] > 0.5, image[..., 0], np.float32(np.inf)).astype(np.float32)

    def render(self, scene: Scene, camera: Camera, size: tuple[int, int], paths: PathTracing | None = None,
               aov: str = "color", progress: Progress | None = None) -> np.ndarray:
        """The path-traced picture (``aov`` color: as :meth:`color`) or the depth of its camera
        rays through the pixel centres (``depth``: as :meth:`depth`)."""
        if not isinstance(aov, str) or aov not in PATH_AOVS:
            raise ParameterError("aov", f"{shown(aov)} is not drawn by the path tracer; choose one of {', '.join(PATH_AOVS)}")
        if aov == "depth":
            return self.depth(scene, camera, size)
        return self.color(scene, camera, size, PathTracing() if paths is None else paths, progress)

    # -- resources --------------------------------------------------------------------------------
    def _release_resources(self) -> None:
        for pair in self._pairs.values():
            for _, framebuffer in pair:
                release_framebuffer(framebuffer)
        self._pairs.clear()

    def _release(self) -> None:
        self.raster.release()  # its own current-making, before this pass's
        super()._release()

    def __enter__(self) -> "PathTracer":
        return self


def path_trace(scene: Scene | None = None, camera: Camera | None = None, size: tuple[int, int] = (320, 240),
               paths: PathTracing | None = None, backend: str = "auto", tracing: Tracing | None = None) -> np.ndarray:
    """One path-traced picture, (H, W, 3) uint8 (or RGBA with a transparent background), on a
    fresh headless context that is released afterwards."""
    with PathTracer(backend=backend, tracing=tracing) as tracer:
        return tracer.color(Scene() if scene is None else scene, Camera() if camera is None else camera, size,
                            PathTracing() if paths is None else paths)
