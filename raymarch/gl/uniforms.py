"""How a scene, a camera and the tracer's settings become the shader's uniforms.

Everything that changes from frame to frame goes through here, so a parameter change is a
uniform update and never a shader rebuild.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..model.camera import Camera
from ..model.declare import declared_uniforms
from ..model.lighting import AO_SAMPLES_STILL, camera_light
from ..model.minimal import MINIMAL, blend_weights
from ..model.nodal import NODAL_SHADER_ID
from ..model.scene import Scene
from ..model.tracing import TRACERS, Tracing
from .ids import OUTPUT_COLOR, OUTPUT_DEPTH, OUTPUT_LINEAR, OUTPUT_NORMAL, OUTPUT_UV

__all__ = ["TRACERS", "Tracing", "OUTPUT_COLOR", "OUTPUT_DEPTH", "OUTPUT_NORMAL", "OUTPUT_UV", "OUTPUT_LINEAR",
           "shader_surface", "shader_eye", "feature_scale", "scene_uniforms", "camera_uniforms", "tracing_uniforms",
           "frame_uniforms", "ao_radius"]



def shader_surface(scene: Scene) -> int:
    """The shader's surface id: a surface drawn through the nodal engine is SURFACE_NODAL."""
    return NODAL_SHADER_ID if scene.drawn_by_engine else scene.family.shader_id


def shader_eye(scene: Scene, camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """The eye as the shader sees it, and how many periods it was moved by: on the unbounded
    lattice it is moved, in float64, into the period cell around the origin, which changes no
    pixel but keeps float32 exact far out."""
    eye = np.asarray(camera.eye, dtype=np.float64)
    period = scene.period()
    cells = np.zeros(3)
    if scene.clip_box() is None and period is not None:
        cells = np.round(eye / period)
        eye = eye - period * cells
    return eye, cells


def feature_scale(scene: Scene) -> float:
    """Size of the surface's features, for the reach of occlusion and shadows."""
    period = scene.period()
    return period / 4.0 if period is not None else scene.r


def ao_radius(scene: Scene) -> float:
    """Reach of ambient occlusion: the scene's ``ao_radius``, or the feature scale (a quarter period)."""
    return feature_scale(scene) if scene.ao_radius is None else float(scene.ao_radius)


def scene_uniforms(scene: Scene) -> dict[str, Any]:
    """The uniforms that describe the scene: those its declarations feed
    (:func:`raymarch.model.declare.declared_uniforms`), and those computed from several fields."""
    return {
        **declared_uniforms(scene),
        **box_uniforms(scene.clip_box()),
        "u_surface": shader_surface(scene),
        "u_solid_sign": {None: 0.0, "positive": 1.0, "negative": -1.0}[scene.solid],
        "u_caps": scene.capped,
        "u_color_range": scene.color_range or (0.0, 1.0),
        "u_blend_weights": blend_weights(scene.surface, scene.blend) if scene.surface in MINIMAL else (0.0, 0.0),
        "u_power": scene.p if math.isfinite(scene.p) else 1.0,
        "u_power_inf": not math.isfinite(scene.p),
        "u_period": scene.period() or 0.0,
        "u_feature_scale": feature_scale(scene),
        "u_ao_radius": ao_radius(scene),
        "u_texture_on": scene.texture is not None,
        "u_texture": 0,
    }


def box_uniforms(box: tuple[np.ndarray, np.ndarray] | None) -> dict[str, Any]:
    """The clip box as the shaders take it: its centre and half-sizes, and ``u_bounds``, its
    largest half-size (negative for none: the unbounded lattice)."""
    if box is None:
        return {"u_bounds": -1.0, "u_box_center": (0.0, 0.0, 0.0), "u_box_half": (0.0, 0.0, 0.0)}
    low, high = box
    half = (high - low) / 2.0
    return {"u_bounds": float(np.max(half)), "u_box_center": tuple(float(x) for x in (low + high) / 2.0),
            "u_box_half": tuple(float(x) for x in half)}


def camera_uniforms(scene: Scene, camera: Camera, size: tuple[int, int]) -> dict[str, Any]:
    """The camera's uniforms, and the key light: the scene's direction, or one tied to the camera."""
    forward, right, up = camera.basis()
    light = camera_light(camera) if scene.light is None else np.asarray(scene.light)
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
        **declared_uniforms(camera),
        "u_light_dir": tuple(light / np.linalg.norm(light)),
    }


def tracing_uniforms(tracing: Tracing, camera: Camera, size: tuple[int, int]) -> dict[str, Any]:
    """The uniforms of the step rule, the step cap and the hit tolerance at this picture's size."""
    return {
        "u_tracer": tracing.shader_id,
        "u_max_steps": int(tracing.max_steps),
        "u_refine_steps": int(tracing.refine_steps),
        "u_tolerance": tracing.tolerance_for(camera, size),
    }


def frame_uniforms(
    scene: Scene, camera: Camera, size: tuple[int, int], tracing: Tracing, output: int, ssaa: int = 1,
    ao_samples: int = AO_SAMPLES_STILL,
) -> dict[str, Any]:
    """All uniforms for one pass over an image of ``size`` = (width, height) pixels, with
    ``ao_samples`` directions of ambient occlusion per pixel."""
    return {
        **scene_uniforms(scene),
        **camera_uniforms(scene, camera, size),
        **tracing_uniforms(tracing, camera, size),
        "u_output": output,
        "u_ssaa": int(ssaa),  # the 2D curve and section shaders supersample in the shader
        "u_ao_samples": int(ao_samples),
        "u_ao_pass": 0,  # which of the pixel's passes this is: its share of the occlusion directions
        "u_ao_passes": 1,
        "u_pixel_offset": (0.0, 0.0),
        "u_subpixel": (0.0, 0.0),
    }
