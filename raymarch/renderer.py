"""How a frame is drawn: one GL context, one program, many frames.

The window, the headless capture and the animator all draw through :class:`Renderer`; they
differ only in the framebuffer the frame goes to.
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, Iterator

import moderngl
import numpy as np

from .camera import Camera
from .context import create_context, release_framebuffer
from .scene import TEXTURED_SURFACES, Scene
from .shaders import load_source, with_defines
from .surfaces import ParameterError
from . import textures
from .uniforms import (OUTPUT_COLOR, OUTPUT_DEPTH, OUTPUT_LINEAR, OUTPUT_NORMAL, OUTPUT_UV, Tracing, frame_uniforms,
                       linear_to_srgb8)

#: What ``render`` can return, and the array each gives.
AOVS = ("color", "depth", "normal", "steps", "side", "uv")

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
    side: np.ndarray    # (H, W) float32, +1 / -1 for f > 0 / f < 0 on the eye's side, 0 on a miss
    normal: np.ndarray  # (H, W, 3) float32, grad f / |grad f|, NaN on a miss

    @property
    def hit(self) -> np.ndarray:
        return np.isfinite(self.depth)


class Renderer:
    """Owns (or borrows) a moderngl context and the raymarching program.

    Pass ``ctx`` to draw into a context someone else made (a window); otherwise a headless
    context is created with ``backend`` and released with the renderer.
    """

    def __init__(self, ctx: moderngl.Context | None = None, backend: str = "auto", tracing: Tracing | None = None):
        self._owns_context = ctx is None
        self.ctx = create_context(backend) if ctx is None else ctx
        self.tracing = tracing or Tracing()
        self._targets: dict[tuple[int, int, str], moderngl.Framebuffer] = {}
        self._programs: dict[tuple[int, ...], tuple[moderngl.Program, moderngl.VertexArray]] = {}
        self._textures: dict[str, moderngl.Texture] = {}
        self._key = self._variant(Scene(), OUTPUT_COLOR)
        self._entered = 0
        try:
            with self.current():
                # Read while current: queries outside the context read zeros (and moderngl caches them).
                info = self.ctx.info
                self.renderer_name = str(info["GL_RENDERER"])
                self._max_viewport = int(min(info["GL_MAX_VIEWPORT_DIMS"]))
        except Exception:
            if self._owns_context:
                self.ctx.release()
            raise

    @contextmanager
    def current(self) -> Iterator[moderngl.Context]:
        """Make the context current for a block. Re-entrant: leaving an inner ``with ctx`` would
        otherwise un-bind the context in the middle of the outer block's work."""
        if self._entered:
            self._entered += 1
            try:
                yield self.ctx
            finally:
                self._entered -= 1
            return
        with self.ctx:
            self._entered = 1
            try:
                yield self.ctx
            finally:
                self._entered = 0

    # -- limits -------------------------------------------------------------------------------
    @property
    def max_size(self) -> int:
        """Largest width or height accepted: the GL viewport limit (pictures are drawn in tiles)."""
        return self._max_viewport

    def check_size(self, size: tuple[int, int]) -> tuple[int, int]:
        try:
            width, height = (int(x) for x in size)
        except (TypeError, ValueError):
            raise ParameterError("size", f"{size!r} is not WIDTHxHEIGHT") from None
        limit = self.max_size
        if not (1 <= width <= limit and 1 <= height <= limit):
            raise ParameterError("size", f"{width}x{height} is outside 1..{limit} pixels per side")
        return width, height

    # -- programs ---------------------------------------------------------------------------
    def _variant(self, scene: Scene, output: int) -> tuple[int, int, int, int]:
        """What a program is specialised for: surface family, output, tracer, pattern on/off."""
        return (scene.family.shader_id, output, self.tracing.shader_id, int(scene.texture is not None))

    def _program_for(self, key: tuple[int, ...]) -> tuple[moderngl.Program, moderngl.VertexArray]:
        """The program specialised for ``key``, compiled on its first use and kept: a parameter
        is only ever a uniform, and switching back and forth never recompiles."""
        if key not in self._programs:
            surface, output, tracer, texture = key
            defines = {"SURFACE_FIXED": surface, "OUTPUT_FIXED": output, "TRACER_FIXED": tracer, "TEXTURE_FIXED": texture}
            program = self.ctx.program(
                vertex_shader=load_source("fullscreen.vert"),
                fragment_shader=with_defines(load_source("raymarch.frag"), defines),
            )
            self._programs[key] = (program, self.ctx.vertex_array(program, []))
        return self._programs[key]

    @property
    def program(self) -> moderngl.Program:
        """The program drawn with last (before any frame, the default scene's colour program)."""
        with self.current():
            return self._program_for(self._key)[0]

    @property
    def vao(self) -> moderngl.VertexArray:
        with self.current():
            return self._program_for(self._key)[1]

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
    def set_uniforms(self, uniforms: dict[str, Any]) -> None:
        for name, value in uniforms.items():
            if name in self.program:  # the compiler drops uniforms a pass does not read
                self.program[name].value = value

    def draw(
        self,
        framebuffer: moderngl.Framebuffer,
        scene: Scene,
        camera: Camera,
        size: tuple[int, int],
        output: int = OUTPUT_COLOR,
        offset: tuple[int, int] = (0, 0),
        subpixel: tuple[float, float] = (0.0, 0.0),
    ) -> None:
        """Draw the image of ``size`` (or the part of it at ``offset``, in GL pixel coordinates
        from the bottom left) into ``framebuffer``'s whole viewport, one sample per pixel at
        ``subpixel`` from each pixel's centre."""
        uniforms = frame_uniforms(scene, camera, size, self.tracing, output)
        uniforms["u_pixel_offset"] = (float(offset[0]), float(offset[1]))
        uniforms["u_subpixel"] = (float(subpixel[0]), float(subpixel[1]))
        with self.current():
            self._key = self._variant(scene, output)
            self._program_for(self._key)
            texture = self._texture_for(scene)
            texture.use(location=0)
            uniforms["u_texture_size"] = float(texture.width)
            self.set_uniforms(uniforms)
            framebuffer.use()
            self.vao.render(moderngl.TRIANGLES, vertices=3)

    def _target(self, width: int, height: int, kind: str) -> moderngl.Framebuffer:
        key = (width, height, kind)
        if key not in self._targets:
            while len(self._targets) >= 4:  # tile sizes vary at the picture's edges
                release_framebuffer(self._targets.pop(next(iter(self._targets))))
            dtype = "f1" if kind == "color" else "f4"
            texture = self.ctx.texture((width, height), 4, dtype=dtype)
            self._targets[key] = self.ctx.framebuffer(color_attachments=[texture])
        return self._targets[key]

    def _pass(self, scene: Scene, camera: Camera, size: tuple[int, int], output: int,
              subpixel: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
        """One pass over the whole picture in tiles: (H, W, 4), row 0 at the top."""
        width, height = self.check_size(size)
        kind = "color" if output == OUTPUT_COLOR else "data"
        image = np.empty((height, width, 4), dtype=np.uint8 if kind == "color" else np.float32)
        with self.current():
            for y0 in range(0, height, TILE):
                for x0 in range(0, width, TILE):
                    tw, th = min(TILE, width - x0), min(TILE, height - y0)
                    target = self._target(tw, th, kind)
                    self.draw(target, scene, camera, (width, height), output, offset=(x0, y0), subpixel=subpixel)
                    raw = target.read(components=4, dtype="f1" if kind == "color" else "f4")
                    image[y0 : y0 + th, x0 : x0 + tw] = np.frombuffer(raw, image.dtype).reshape(th, tw, 4)
        return image[::-1]  # GL rows run bottom to top

    def color(self, scene: Scene, camera: Camera, size: tuple[int, int], ssaa: int = 1) -> np.ndarray:
        """The shaded picture: (H, W, 3) uint8 sRGB."""
        if check_ssaa(ssaa) == 1:
            return np.ascontiguousarray(self._pass(scene, camera, size, OUTPUT_COLOR)[..., :3])
        # An N x N grid of samples in each pixel, averaged in linear light.
        total = None
        for a in range(ssaa):
            for b in range(ssaa):
                offset = ((a + 0.5) / ssaa - 0.5, (b + 0.5) / ssaa - 0.5)
                sample = self._pass(scene, camera, size, OUTPUT_LINEAR, offset)[..., :3]
                total = sample.astype(np.float64) if total is None else total + sample
        return linear_to_srgb8(total / (ssaa * ssaa))

    def _depth_steps_side(self, scene: Scene, camera: Camera, size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        data = self._pass(scene, camera, size, OUTPUT_DEPTH)
        hit = data[..., 3] > 0.5
        depth = np.where(hit, data[..., 0], np.float32(np.inf)).astype(np.float32)
        side = np.where(hit, data[..., 2], np.float32(0.0)).astype(np.float32)
        return depth, np.ascontiguousarray(data[..., 1]), side

    def _normals(self, scene: Scene, camera: Camera, size: tuple[int, int]) -> np.ndarray:
        data = self._pass(scene, camera, size, OUTPUT_NORMAL)
        return np.where(data[..., 3:4] > 0.5, data[..., :3], np.float32(np.nan)).astype(np.float32)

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
        """One picture or AOV as a numpy array (see :data:`AOVS`)."""
        if aov == "color":
            return self.color(scene, camera, size, ssaa)
        if aov not in AOVS:
            raise ParameterError("aov", f"unknown AOV {aov!r}; choose one of {', '.join(AOVS)}")
        if aov == "uv":
            return self.tile_coordinates(scene, camera, size)[0]
        if aov == "normal":
            return self._normals(scene, camera, size)
        depth, steps, side = self._depth_steps_side(scene, camera, size)
        return {"depth": depth, "steps": steps, "side": side}[aov]

    # -- resources ----------------------------------------------------------------------------
    def release(self) -> None:
        if self.ctx is None:
            return
        with self.current():
            for target in self._targets.values():
                release_framebuffer(target)
            self._targets.clear()
            for texture in self._textures.values():
                texture.release()
            self._textures.clear()
            for program, vao in self._programs.values():
                vao.release()
                program.release()
            self._programs.clear()
        if self._owns_context:
            self.ctx.release()
        self.ctx = None  # type: ignore[assignment]

    def __enter__(self) -> "Renderer":
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def render(
    scene: Scene | None = None,
    camera: Camera | None = None,
    size: tuple[int, int] = (800, 600),
    aov: str = "color",
    ssaa: int = 1,
    backend: str = "auto",
    tracing: Tracing | None = None,
) -> np.ndarray:
    """Render one picture (or AOV) with a fresh headless context, released afterwards."""
    with Renderer(backend=backend, tracing=tracing) as renderer:
        return renderer.render(scene or Scene(), camera or Camera(), size, aov, ssaa)
