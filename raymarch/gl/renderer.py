"""How a frame is drawn: one GL context, one program, many frames.

The window, the headless capture and the animator all draw through :class:`Renderer`; they
differ only in the framebuffer the frame goes to.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import moderngl
import numpy as np

from ..io import textures
from ..model.budget import check_budget
from ..model.camera import Camera
from ..model.color import linear_to_srgb8
from ..model.errors import ParameterError
from ..model.lighting import AO_SAMPLES_AOV
from ..model.lighting import ao_samples as still_ao_samples
from ..model.outline import apply_outline, outline_mask
from ..model.polys import default_color_range
from ..model.scene import Scene
from ..model.surfaces import SOLID_SURFACES, TEXTURED_SURFACES
from ..model.tracing import Tracing
from ..model.values import shown
from .glpass import GLPass
from .ids import OUTPUT_COLOR, OUTPUT_CURVATURE, OUTPUT_DEPTH, OUTPUT_LIGHT, OUTPUT_LINEAR, OUTPUT_NORMAL, OUTPUT_UV
from .nodal import scene_prelude
from .uniforms import frame_uniforms, shader_surface

#: What ``render`` can return, and the array each gives.
AOVS = ("color", "depth", "normal", "steps", "side", "uv", "shadow", "ao", "curvature")

#: Largest tile drawn at once; bigger pictures are assembled from tiles, which bounds GPU
#: memory and the time of one draw call.
TILE = 1024

MAX_SSAA = 8


def check_ssaa(ssaa: object) -> int:
    """``ssaa`` if it is a supersampling factor the renderer takes (1..MAX_SSAA)."""
    if isinstance(ssaa, bool) or not isinstance(ssaa, int) or not 1 <= ssaa <= MAX_SSAA:
        raise ParameterError("ssaa", f"{ssaa!r} is outside 1..{MAX_SSAA}")
    return ssaa


@dataclass
class Buffers:
    """Per-pixel data of one traced frame, row 0 at the top."""

    depth: np.ndarray   # (H, W) float32, +inf on a miss
    steps: np.ndarray   # (H, W) float32, evaluations of the field
    side: np.ndarray    # (H, W) float32, +1 / -1 for f - c > 0 / < 0 on the eye's side (sheets too), 2 on a cap, 0 on a miss
    normal: np.ndarray  # (H, W, 3) float32, grad f / |grad f|, NaN on a miss

    @property
    def hit(self) -> np.ndarray:
        """Where a ray met the surface."""
        return np.isfinite(self.depth)


class Renderer(GLPass):
    """Owns (or borrows) a moderngl context and the raymarching programs.

    Pass ``ctx`` to draw into a context someone else made (a window); otherwise a headless
    context is created with ``backend`` (on the EGL ``device`` of that index, if given) and
    released with the renderer. Programs are
    specialised per surface, output, tracer and pattern (:meth:`_variant`).
    """

    fragment = "raymarch.frag"

    def __init__(self, ctx: moderngl.Context | None = None, backend: str = "auto", tracing: Tracing | None = None,
                 device: int | None = None):
        if tracing is not None and not isinstance(tracing, Tracing):
            raise ParameterError("tracing", f"{shown(tracing)} is not a raymarch.Tracing")
        super().__init__(ctx, backend, device)
        self.tracing = tracing or Tracing()
        self._textures: dict[str, moderngl.Texture] = {}
        self._last_drawn = (self._variant(Scene(), OUTPUT_COLOR), "")  # :attr:`program` before any frame
        self._color_ranges: dict[str, tuple[float, float]] = {}

    # -- programs ---------------------------------------------------------------------------
    def _variant(self, scene: Scene, output: int, ao_samples: int | None = None) -> dict[str, int]:
        """What a program is specialised for: surface family, output, tracer, pattern on/off, and
        no occlusion at all (moving frames: ``ao_samples`` 0, which llvmpipe only skips when the
        program is compiled for it)."""
        variant = {"SURFACE_FIXED": shader_surface(scene), "OUTPUT_FIXED": output,
                   "TRACER_FIXED": self.tracing.shader_id, "TEXTURE_FIXED": int(scene.texture is not None)}
        if ao_samples == 0:
            variant["AO_SAMPLES_FIXED"] = 0
        return variant

    def _color_range(self, scene: Scene) -> tuple[float, float]:
        """The colormap's range for a scene coloured by a scalar, found once per scene."""
        key = repr(scene.replace(color_range=None))
        if key not in self._color_ranges:
            if len(self._color_ranges) >= 16:
                self._color_ranges.pop(next(iter(self._color_ranges)))
            self._color_ranges[key] = default_color_range(scene)
        return self._color_ranges[key]

    @property
    def _key(self) -> dict[str, Any]:
        """The specialisation of the program drawn with last (before any frame, the default
        scene's colour program)."""
        return self._last_drawn[0] or {}

    # -- patterns ---------------------------------------------------------------------------
    #: GL_SRGB8_ALPHA8: the GPU decodes sRGB texels to linear light before filtering.
    _SRGB8_ALPHA8 = 0x8C43

    def _texture_for(self, scene: Scene) -> moderngl.Texture:
        """The pattern's GL texture, with mipmaps; built once per image (and again only if the
        file changes). A scene without a pattern gets a 1x1 white texel."""
        key = "none" if scene.texture is None else textures.texture_key(scene.texture, scene.texture_kind)
        if key not in self._textures:  # only then is the image read and decoded
            while len(self._textures) >= 4:
                self._textures.pop(next(iter(self._textures))).release()
            if scene.texture is None:
                image = np.full((1, 1, 4), 255, np.uint8)
            else:
                image, _ = textures.resolve(scene.texture, scene.texture_kind)
            data = textures.for_gpu(image)
            texture = self.ctx.texture(data.shape[1::-1], 4, data.tobytes(), internal_format=self._SRGB8_ALPHA8)
            texture.repeat_x = texture.repeat_y = False
            texture.build_mipmaps()
            texture.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
            self._textures[key] = texture
        return self._textures[key]

    # -- drawing ------------------------------------------------------------------------------
    def draw(
        self,
        framebuffer: moderngl.Framebuffer,
        scene: Scene,
        camera: Camera,
        size: tuple[int, int],
        output: int = OUTPUT_COLOR,
        offset: tuple[int, int] = (0, 0),
        subpixel: tuple[float, float] = (0.0, 0.0),
        ao_samples: int | None = None,
        ao_pass: tuple[int, int] = (0, 1),
    ) -> None:
        """Draw the image of ``size`` (or the part of it at ``offset``, in GL pixel coordinates
        from the bottom left) into ``framebuffer``'s whole viewport, one sample per pixel at
        ``subpixel`` from each pixel's centre, with ``ao_samples`` directions of ambient occlusion
        per pixel (None: a still's, :func:`~raymarch.model.lighting.ao_samples`; a moving frame
        takes :data:`~raymarch.model.lighting.AO_SAMPLES_MOVING`). ``ao_pass`` = (i, n): this is
        pass i of the n that share each pixel's directions (the supersamples of a still)."""
        if scene.color_by != "side" and scene.color_range is None:
            scene = scene.replace(color_range=self._color_range(scene))
        uniforms = frame_uniforms(scene, camera, size, self.tracing, output,
                                  ao_samples=still_ao_samples() if ao_samples is None else ao_samples)
        uniforms["u_pixel_offset"] = (float(offset[0]), float(offset[1]))
        uniforms["u_subpixel"] = (float(subpixel[0]), float(subpixel[1]))
        uniforms["u_ao_pass"], uniforms["u_ao_passes"] = int(ao_pass[0]), int(ao_pass[1])
        with self.current():
            texture = self._texture_for(scene)
            texture.use(location=0)
            uniforms["u_texture_size"] = float(texture.width)
            self.draw_program(self._variant(scene, output, ao_samples), uniforms, framebuffer, scene_prelude(scene))

    def _pass(self, scene: Scene, camera: Camera, size: tuple[int, int], output: int,
              subpixel: tuple[float, float] = (0.0, 0.0), ao_samples: int | None = None,
              ao_pass: tuple[int, int] = (0, 1)) -> np.ndarray:
        """One pass over the whole picture in tiles: (H, W, 4), row 0 at the top."""
        width, height = self.check_size(size)
        kind = "color" if output == OUTPUT_COLOR else "data"
        image = np.empty((height, width, 4), dtype=np.uint8 if kind == "color" else np.float32)
        with self.current():
            for y0 in range(0, height, TILE):
                for x0 in range(0, width, TILE):
                    tw, th = min(TILE, width - x0), min(TILE, height - y0)
                    target = self.target(tw, th, kind)
                    self.draw(target, scene, camera, (width, height), output, offset=(x0, y0), subpixel=subpixel,
                              ao_samples=ao_samples, ao_pass=ao_pass)
                    raw = target.read(components=4, dtype="f1" if kind == "color" else "f4")
                    image[y0 : y0 + th, x0 : x0 + tw] = np.frombuffer(raw, image.dtype).reshape(th, tw, 4)
        return image[::-1]  # GL rows run bottom to top

    def depth_at(self, scene: Scene, camera: Camera, size: tuple[int, int], pixel: tuple[int, int]) -> float:
        """Distance along the ray through the centre of ``pixel`` (column, row from the top) of a
        picture of ``size`` to the surface, +inf on a miss: one pixel traced, for picking."""
        width, height = self.check_size(size)
        column, row = int(pixel[0]), int(pixel[1])
        if not (0 <= column < width and 0 <= row < height):
            raise ParameterError("pixel", f"({column}, {row}) is outside the {width}x{height} picture")
        with self.current():
            target = self.target(1, 1, "data")
            self.draw(target, scene, camera, (width, height), OUTPUT_DEPTH, offset=(column, height - 1 - row))
            data = np.frombuffer(target.read(components=4, dtype="f4"), np.float32)
        return float(data[0]) if data[3] > 0.5 else math.inf

    def linear_color(self, scene: Scene, camera: Camera, size: tuple[int, int], ssaa: int = 1,
                     ao_samples: int | None = None) -> np.ndarray:
        """The shaded picture in linear light, (H, W, 4) float64: colour (straight, not
        premultiplied) and coverage, the fraction of the N x N samples that meet the surface.
        Each pass takes ``ao_samples`` directions of occlusion (None: its share of a still's)."""
        check_ssaa(ssaa)
        ao_samples = still_ao_samples(ssaa) if ao_samples is None else ao_samples
        colour, coverage = None, None
        for a in range(ssaa):
            for b in range(ssaa):
                offset = ((a + 0.5) / ssaa - 0.5, (b + 0.5) / ssaa - 0.5)
                sample = self._pass(scene, camera, size, OUTPUT_LINEAR, offset, ao_samples,
                                    (a * ssaa + b, ssaa * ssaa)).astype(np.float64)
                weight = sample[..., 3:4] if scene.transparent else 1.0
                colour = sample[..., :3] * weight if colour is None else colour + sample[..., :3] * weight
                coverage = sample[..., 3:4] if coverage is None else coverage + sample[..., 3:4]
        assert colour is not None and coverage is not None
        coverage = coverage / (ssaa * ssaa)
        rgb = colour / np.maximum(coverage * ssaa * ssaa, 1e-12) if scene.transparent else colour / (ssaa * ssaa)
        return np.concatenate([rgb, coverage], axis=-1)

    def color(self, scene: Scene, camera: Camera, size: tuple[int, int], ssaa: int = 1,
              ao_samples: int | None = None) -> np.ndarray:
        """The shaded picture: (H, W, 3) uint8 sRGB, or (H, W, 4) with straight alpha (the
        fraction of samples that meet the surface) for a scene with a transparent background.
        Supersampling averages an N x N grid of samples in each pixel in linear light; the
        ambient occlusion of a still takes :data:`~raymarch.model.lighting.AO_SAMPLES_STILL`
        directions per pixel over all of them (``ao_samples``: that many in each pass instead)."""
        picture = self._shaded(scene, camera, size, ssaa, ao_samples)
        if not scene.outline:
            return picture
        depth = self._depth_steps_side(scene, camera, size)[0]
        return apply_outline(picture, outline_mask(depth, self._normals(scene, camera, size), scene.outline))

    def _shaded(self, scene: Scene, camera: Camera, size: tuple[int, int], ssaa: int,
                ao_samples: int | None) -> np.ndarray:
        channels = 4 if scene.transparent else 3
        if check_ssaa(ssaa) == 1:
            return np.ascontiguousarray(self._pass(scene, camera, size, OUTPUT_COLOR, ao_samples=ao_samples)[..., :channels])
        linear = self.linear_color(scene, camera, size, ssaa, ao_samples)
        rgb = linear_to_srgb8(linear[..., :3])
        if not scene.transparent:
            return rgb
        alpha = np.round(linear[..., 3:4] * 255.0).astype(np.uint8)
        return np.concatenate([rgb, alpha], axis=-1)

    def _depth_steps_side(self, scene: Scene, camera: Camera, size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        data = self._pass(scene, camera, size, OUTPUT_DEPTH)
        hit = data[..., 3] > 0.5
        depth = np.where(hit, data[..., 0], np.float32(np.inf)).astype(np.float32)
        side = np.where(hit, data[..., 2], np.float32(0.0)).astype(np.float32)
        return depth, np.ascontiguousarray(data[..., 1]), side

    def _normals(self, scene: Scene, camera: Camera, size: tuple[int, int]) -> np.ndarray:
        data = self._pass(scene, camera, size, OUTPUT_NORMAL)
        return np.where(data[..., 3:4] > 0.5, data[..., :3], np.float32(np.nan)).astype(np.float32)

    def light(self, scene: Scene, camera: Camera, size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
        """The key light's visibility and the ambient occlusion at each pixel's hit, each (H, W)
        float32 in [0, 1] (1: fully lit, unoccluded), NaN on a miss. Shadows are computed
        whether or not the scene draws them. Occlusion takes
        :data:`~raymarch.model.lighting.AO_SAMPLES_AOV` directions per pixel."""
        data = self._pass(scene.replace(shadows=True), camera, size, OUTPUT_LIGHT, ao_samples=AO_SAMPLES_AOV)
        hit = data[..., 3] > 0.5
        nan = np.float32(np.nan)
        return (np.where(hit, data[..., 0], nan).astype(np.float32), np.where(hit, data[..., 1], nan).astype(np.float32))

    def curvature(self, scene: Scene, camera: Camera, size: tuple[int, int]) -> np.ndarray:
        """Mean and Gaussian curvature of the surface at each pixel's hit, exact from the field's
        Hessian: (H, W, 2) float32, NaN on a miss and on caps. The mean curvature's sign follows
        the field's gradient (the drawn field, positive inside solids and sheets)."""
        if scene.surface not in SOLID_SURFACES:
            raise ParameterError("aov", f"curvatures are exact for {', '.join(SOLID_SURFACES)}, not {scene.surface}")
        data = self._pass(scene, camera, size, OUTPUT_CURVATURE)
        return np.where(data[..., 3:4] > 0.5, data[..., :2], np.float32(np.nan)).astype(np.float32)

    def buffers(self, scene: Scene, camera: Camera, size: tuple[int, int]) -> Buffers:
        """Depth, steps, side and normal of the ray through each pixel's centre."""
        depth, steps, side = self._depth_steps_side(scene, camera, size)
        return Buffers(depth=depth, steps=steps, side=side, normal=self._normals(scene, camera, size))

    def tile_coordinates(self, scene: Scene, camera: Camera, size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
        """(u, v) in each pixel's square of the {4,6} tiling, (H, W, 2) float32 with NaN on a
        miss, and the square's id, (H, W) float32 with NaN on a miss."""
        if scene.surface not in TEXTURED_SURFACES:
            raise ParameterError("aov", f"uv follows the {{4,6}} tiling, which {scene.surface} does not carry")
        data = self._pass(scene, camera, size, OUTPUT_UV)
        hit = data[..., 3:4] > 0.5
        nan = np.float32(np.nan)
        uv = np.where(hit, data[..., :2], nan).astype(np.float32)
        return uv, np.where(hit[..., 0], data[..., 2], nan).astype(np.float32)

    def render(self, scene: Scene, camera: Camera, size: tuple[int, int], aov: str = "color", ssaa: int = 1) -> np.ndarray:
        """One picture or AOV as a numpy array (see :data:`AOVS`); at most
        :data:`~raymarch.model.budget.MAX_SAMPLES` samples that fit in the free memory."""
        self.check_alive()
        if not isinstance(scene, Scene):
            raise ParameterError("scene", f"{shown(scene)} is not a raymarch.Scene")
        if not isinstance(camera, Camera):
            raise ParameterError("camera", f"{shown(camera)} is not a raymarch.Camera")
        if not isinstance(aov, str) or aov not in AOVS:
            raise ParameterError("aov", f"unknown AOV {shown(aov)}; choose one of {', '.join(AOVS)}")
        check_budget(self.check_size(size), check_ssaa(ssaa) if aov == "color" else 1)
        if aov == "color":
            return self.color(scene, camera, size, ssaa)
        if aov not in AOVS:
            raise ParameterError("aov", f"unknown AOV {aov!r}; choose one of {', '.join(AOVS)}")
        if aov == "uv":
            return self.tile_coordinates(scene, camera, size)[0]
        if aov == "normal":
            return self._normals(scene, camera, size)
        if aov == "curvature":
            return self.curvature(scene, camera, size)
        if aov in ("shadow", "ao"):
            return self.light(scene, camera, size)[aov == "ao"]
        depth, steps, side = self._depth_steps_side(scene, camera, size)
        return {"depth": depth, "steps": steps, "side": side}[aov]

    # -- resources ----------------------------------------------------------------------------
    def _release_resources(self) -> None:
        for texture in self._textures.values():
            texture.release()
        self._textures.clear()

    def __enter__(self) -> "Renderer":
        return self


def render(
    scene: Scene | None = None,
    camera: Camera | None = None,
    size: tuple[int, int] = (800, 600),
    aov: str = "color",
    ssaa: int = 1,
    backend: str = "auto",
    tracing: Tracing | None = None,
    renderer: Renderer | None = None,
) -> np.ndarray:
    """Render one picture (or AOV).

    Without ``renderer`` a fresh headless context is made and released afterwards: memory
    stays flat over many calls, but each pays for a context and its programs' compilation.
    Pass a :class:`Renderer` (and no ``backend`` or ``tracing``: it has its own) to draw with it
    instead, reusing its context and compiled programs; one that has been released raises
    :class:`~raymarch.gl.glpass.ReleasedError`."""
    scene = Scene() if scene is None else scene
    camera = Camera() if camera is None else camera
    if renderer is not None:
        if not isinstance(renderer, Renderer):
            raise ParameterError("renderer", f"{shown(renderer)} is not a raymarch.Renderer")
        if backend != "auto" or tracing is not None:
            raise ParameterError("renderer", "give backend and tracing to the Renderer itself, not beside it")
        renderer.check_alive()
        return renderer.render(scene, camera, size, aov, ssaa)
    with Renderer(backend=backend, tracing=tracing) as fresh:
        return fresh.render(scene, camera, size, aov, ssaa)
