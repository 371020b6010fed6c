"""How a scene, a camera and the tracer's settings become the shader's uniforms.

Everything that changes from frame to frame goes through here, so a parameter change is a
uniform update and never a shader rebuild.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

from .camera import Camera
from .scene import TEXTURE_KINDS, TEXTURE_MODES, Scene
from .surfaces import ParameterError

#: Ids of the step rules in shaders/lib/trace.glsl.
TRACERS: Mapping[str, int] = MappingProxyType({"hart": 0, "directional": 1, "taylor": 2, "cubic": 3, "quartic": 4})
#: The benchmark's floor: one evaluation of f per pixel, then shading (not a tracer).
FLOOR_TRACER = 9

#: What a pass writes, as in shaders/raymarch.frag.
OUTPUT_COLOR, OUTPUT_DEPTH, OUTPUT_NORMAL, OUTPUT_UV, OUTPUT_LINEAR = 0, 1, 2, 3, 4


@dataclass(frozen=True)
class Tracing:
    """How rays are marched.

    ``tolerance`` is the hit tolerance relative to the distance from the eye: the tracer never
    steps less than that, so it may only miss crossings narrower. ``None`` takes a quarter of a
    pixel's footprint (the pixel's cone), which lets grazing rays stop instead of crawling.
    """

    tracer: str = "quartic"
    max_steps: int = 256
    refine_steps: int = 0
    tolerance: float | None = None

    def __post_init__(self) -> None:
        if self.tracer not in TRACERS and self.tracer != "floor":
            raise ParameterError("tracer", f"unknown tracer {self.tracer!r}; choose one of {', '.join(TRACERS)}")
        if not 1 <= int(self.max_steps) <= 1_000_000:
            raise ParameterError("max-steps", f"{self.max_steps} is outside [1, 1000000]")
        if not 0 <= int(self.refine_steps) <= 40:
            raise ParameterError("refine-steps", f"{self.refine_steps} is outside [0, 40]")
        if self.tolerance is not None and not (math.isfinite(self.tolerance) and 1e-7 <= self.tolerance <= 0.1):
            raise ParameterError("tolerance", f"{self.tolerance} is outside [1e-07, 0.1]")

    @property
    def shader_id(self) -> int:
        """The step rule's id in shaders/lib/trace.glsl."""
        return FLOOR_TRACER if self.tracer == "floor" else TRACERS[self.tracer]

    def tolerance_for(self, camera: Camera, size: tuple[int, int]) -> float:
        if self.tolerance is not None:
            return float(self.tolerance)
        return min(max(0.25 * camera.pixel_angle(size[1]), 1e-6), 1e-2)


def linear_to_srgb8(linear: np.ndarray) -> np.ndarray:
    """Linear light in [0, 1] to 8-bit sRGB, rounded as GL stores a unorm colour."""
    c = np.clip(linear, 0.0, 1.0)
    srgb = np.where(c < 0.0031308, 12.92 * c, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)
    return np.round(srgb * 255.0).astype(np.uint8)


def srgb_to_linear(color: tuple[float, float, float]) -> tuple[float, float, float]:
    c = np.asarray(color, dtype=np.float64)
    linear = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    return tuple(float(x) for x in linear)  # type: ignore[return-value]


def shader_eye(scene: Scene, camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """The eye as the shader sees it, and how many periods it was moved by: on the unbounded
    lattice it is moved, in float64, into the period cell around the origin, which changes no
    pixel but keeps float32 exact far out."""
    eye = np.asarray(camera.eye, dtype=np.float64)
    period = scene.period()
    cells = np.zeros(3)
    if scene.clip_half_size() is None and period is not None:
        cells = np.round(eye / period)
        eye = eye - period * cells
    return eye, cells


def feature_scale(scene: Scene) -> float:
    """Size of the surface's features, for the reach of occlusion and shadows."""
    period = scene.period()
    return period / 4.0 if period is not None else scene.r


def scene_uniforms(scene: Scene) -> dict[str, Any]:
    bounds = scene.clip_half_size()
    return {
        "u_surface": scene.family.shader_id,
        "u_level": scene.c,
        "u_squareness": scene.s,
        "u_radius": scene.r,
        "u_overshoot": scene.h,
        "u_power": scene.p if math.isfinite(scene.p) else 1.0,
        "u_power_inf": not math.isfinite(scene.p),
        "u_bounds": -1.0 if bounds is None else bounds,
        "u_period": scene.period() or 0.0,
        "u_color_positive": srgb_to_linear(scene.color_positive),
        "u_color_negative": srgb_to_linear(scene.color_negative),
        "u_sky_top": srgb_to_linear(scene.sky_top),
        "u_sky_bottom": srgb_to_linear(scene.sky_bottom),
        "u_fog": scene.fog,
        "u_feature_scale": feature_scale(scene),
        "u_shadow_steps": 48 if scene.shadows else 0,
        "u_texture_on": scene.texture is not None,
        "u_texture_mode": TEXTURE_MODES.index(scene.texture_mode),
        "u_texture_kind": TEXTURE_KINDS.index(scene.texture_kind),
        "u_colors": scene.colors,
        "u_texture": 0,
    }


def camera_uniforms(scene: Scene, camera: Camera, size: tuple[int, int]) -> dict[str, Any]:
    forward, right, up = camera.basis()
    light = -0.55 * forward + 0.45 * right + 0.70 * up
    eye, cells = shader_eye(scene, camera)
    return {
        "u_resolution": (float(size[0]), float(size[1])),
        "u_eye": tuple(eye),
        "u_lattice_offset": tuple(cells),
        "u_pixel_angle": camera.pixel_angle(size[1]),
        "u_forward": tuple(forward),
        "u_right": tuple(right),
        "u_up": tuple(up),
        "u_tan_half_fov": camera.tan_half_fov(),
        "u_far": camera.far,
        "u_light_dir": tuple(light / np.linalg.norm(light)),
    }


def tracing_uniforms(tracing: Tracing, camera: Camera, size: tuple[int, int]) -> dict[str, Any]:
    return {
        "u_tracer": tracing.shader_id,
        "u_max_steps": int(tracing.max_steps),
        "u_refine_steps": int(tracing.refine_steps),
        "u_tolerance": tracing.tolerance_for(camera, size),
    }


def frame_uniforms(
    scene: Scene, camera: Camera, size: tuple[int, int], tracing: Tracing, output: int, ssaa: int = 1
) -> dict[str, Any]:
    """All uniforms for one pass over an image of ``size`` = (width, height) pixels."""
    return {
        **scene_uniforms(scene),
        **camera_uniforms(scene, camera, size),
        **tracing_uniforms(tracing, camera, size),
        "u_output": output,
        "u_ssaa": int(ssaa),  # the 2D curve and section shaders supersample in the shader
        "u_pixel_offset": (0.0, 0.0),
        "u_subpixel": (0.0, 0.0),
    }
