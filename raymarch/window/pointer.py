"""The point under the cursor, without GL: the ray through a pixel, where a cut view's ray
first meets something, and the zoom that scales the view about a point.

The window asks its renderer for the depth of one pixel (:meth:`raymarch.gl.renderer.Renderer.depth_at`)
and turns it into a world point here; the wheel then zooms towards that point, and a
double-click makes it the orbit centre.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from ..model.camera import Camera
from ..model.framing import VectorLike
from ..model.navigation import MIN_DISTANCE
from ..model.planes import Plane
from ..model.scene import Scene

#: Two presses of the left button this close in time (seconds) and space (screen units) are a double-click.
DOUBLE_CLICK_S = 0.35
DOUBLE_CLICK_UNITS = 5.0


def pixel_of(cursor: Sequence[float], window_size: Sequence[int], fb_size: Sequence[int]) -> tuple[int, int]:
    """The framebuffer pixel (column, row from the top) under ``cursor``, given in the window's
    screen units (GLFW's cursor position), kept inside the picture."""
    sx = fb_size[0] / max(window_size[0], 1)
    sy = fb_size[1] / max(window_size[1], 1)
    column = int(min(max(math.floor(cursor[0] * sx), 0), fb_size[0] - 1))
    row = int(min(max(math.floor(cursor[1] * sy), 0), fb_size[1] - 1))
    return column, row


def pixel_ray(camera: Camera, size: Sequence[int], pixel: Sequence[int]) -> np.ndarray:
    """The unit ray through the centre of ``pixel`` (column, row from the top) of a picture of
    ``size``: the ray :meth:`Camera.ray_directions` (and the shader) casts there."""
    forward, right, up = camera.basis()
    width, height = size
    tan = camera.tan_half_fov()
    x = (2.0 * (pixel[0] + 0.5) / width - 1.0) * tan * width / height
    y = (1.0 - 2.0 * (pixel[1] + 0.5) / height) * tan
    ray = forward + x * right + y * up
    return ray / np.linalg.norm(ray)


def _box_span(eye: np.ndarray, ray: np.ndarray, box: tuple[np.ndarray, np.ndarray] | None,
              far: float) -> tuple[float, float]:
    """Where the ray is inside the clip box with these corners (all of [0, far] for no box)."""
    if box is None:
        return 0.0, far
    low, high = box
    near, away = 0.0, far
    for axis in range(3):
        if ray[axis] == 0.0:
            if not low[axis] <= eye[axis] <= high[axis]:
                return 1.0, 0.0
            continue
        a, b = (low[axis] - eye[axis]) / ray[axis], (high[axis] - eye[axis]) / ray[axis]
        near, away = max(near, min(a, b)), min(away, max(a, b))
    return near, away


def cut_depth(scene: Scene, plane: Plane, eye: np.ndarray, ray: np.ndarray, surface: float, far: float) -> float:
    """What the cut view (shaders/section.frag) shows first along the ray: the plane's sheet
    where it is inside the clip box, or the surface hit at ``surface`` (the uncut scene's depth)
    if it lies on the kept side n.p <= d; +inf where neither is (the sky, or a hit in the half
    cut away, behind which the cut view goes on)."""
    normal = np.asarray(plane.normal, dtype=np.float64)
    offset = plane.offset
    best = math.inf
    if math.isfinite(surface) and float(np.dot(normal, eye + surface * ray)) <= offset + 1e-9:
        best = surface
    dn = float(np.dot(normal, ray))
    if dn != 0.0:
        t = (offset - float(np.dot(normal, eye))) / dn
        near, away = _box_span(eye, ray, scene.clip_box(), far)
        if 0.0 < t < best and near <= t <= away:
            best = t
    return best


def scale_about(camera: Camera, pivot: VectorLike, factor: float) -> Camera:
    """The camera scaled by ``factor`` about ``pivot``: eye and target move towards it (factor < 1)
    or away, the view direction is kept and ``pivot`` stays where it is in the picture."""
    p = np.asarray(pivot, dtype=np.float64)
    eye = p + (np.asarray(camera.eye, dtype=np.float64) - p) * factor
    target = p + (np.asarray(camera.target, dtype=np.float64) - p) * factor
    return camera.replace(eye=tuple(float(x) for x in eye), target=tuple(float(x) for x in target))


def zoom_limit(camera: Camera, pivot: VectorLike, log_factor: float) -> float:
    """``log_factor`` kept so that the eye ends between MIN_DISTANCE and the camera's ``far``
    from ``pivot``, and the target at least MIN_DISTANCE from the eye."""
    reach = float(np.linalg.norm(np.subtract(camera.eye, pivot)))
    distance = camera.distance()
    if reach <= 0.0 or distance <= 0.0:
        return 0.0
    low = math.log(max(MIN_DISTANCE / reach, MIN_DISTANCE / distance))
    high = math.log(max(camera.far, reach) / reach)
    return float(min(max(log_factor, low), high))
