"""Framing: the camera that shows a whole clip box, looking at its centre from a given direction.

:func:`frame_box` places the eye on the line through the box centre along ``-direction`` at the
least distance from which all eight corners of [-half, half]^3 lie inside the view, in both the
vertical field of view and the horizontal one the aspect ratio gives, with a margin of
:data:`MARGIN` left around them. :func:`frame_scene` does it for a scene's clip box, keeping a
camera's view direction, up and field of view; a scene with no box (the unbounded lattice)
gets the eye at :data:`UNBOUNDED_DISTANCE`, the default camera's distance, scaled with the
period.
"""

from __future__ import annotations

import itertools
import math
from typing import Sequence, Union

import numpy as np

from .camera import MAX_COORDINATE, Camera
from .errors import ParameterError
from .scene import Scene

#: A direction or point: three numbers, or an array of them.
VectorLike = Union[Sequence[float], np.ndarray]

#: The corners stay this fraction of the half-width and half-height of the view inside its
#: edges (5 %): the field of view used for fitting is tan(fov/2) / (1 + MARGIN).
MARGIN = 0.05
#: Eye distance for a scene with no clip box whose period is 2 pi (the sham Schwarz lattice):
#: the distance of the default camera, |(8.2, 6.4, 5.4)|, about 11.7; other periods scale it.
UNBOUNDED_DISTANCE = Camera().distance()
#: Rays reach at least this far beyond the box's far corner (world units, relative to the box size).
FAR_SLACK = 2.0


def _unit(option: str, vector: VectorLike) -> np.ndarray:
    v = np.asarray(vector, dtype=np.float64)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ParameterError(option, f"{tuple(vector)} is not three finite numbers")
    norm = float(np.linalg.norm(v))
    if norm == 0.0:
        raise ParameterError(option, "the zero vector has no direction")
    return v / norm


def within_reach(eye: np.ndarray, forward: np.ndarray, pivot: np.ndarray | None = None) -> np.ndarray:
    """``eye`` moved along the view (``forward``, a unit vector) as little as needed to bring every
    coordinate within ±:data:`~raymarch.model.camera.MAX_COORDINATE`: what cannot be seen whole
    from inside the coordinate limits (a box of half-size 1e9) is framed from the farthest eye
    allowed on the same line, the view no wider. With a ``pivot`` (an orbit about a line through
    it) every turn of the eye about it stays within the limits too."""
    limit = MAX_COORDINATE * (1.0 - 1e-12)
    if pivot is not None:  # the eye's turns keep its distance from the pivot: a ball of that radius
        offset, radius = eye - pivot, limit - float(np.max(np.abs(pivot)))
        if float(np.linalg.norm(offset)) <= radius:
            return eye
        along = float(np.dot(offset, forward))
        t = -along - math.sqrt(max(along * along - float(np.dot(offset, offset)) + radius * radius, 0.0))
        return within_reach(eye + max(t, 0.0) * forward, forward)
    if np.all(np.abs(eye) <= limit):
        return eye  # itself
    # |eye_i + t forward_i| <= limit for every i: the least t >= 0 in all the intervals
    moving = np.abs(forward) > 0.0
    ends = np.stack([(-limit - eye[moving]) / forward[moving], (limit - eye[moving]) / forward[moving]])
    t = max(0.0, float(np.max(ends.min(axis=0))))
    return np.clip(eye + t * forward, -limit, limit)


def fit_distance(half: float, direction: VectorLike, up: VectorLike, fov: float, aspect: float,
                 margin: float = MARGIN) -> float:
    """The least distance from the box centre, along ``-direction``, at which every corner of
    [-half, half]^3 is inside a view of vertical ``fov`` degrees and width / height ``aspect``
    (with ``margin``)."""
    if not (math.isfinite(half) and half > 0.0):
        raise ParameterError("bounds", f"{half} is not a box half-size in (0, inf)")
    if not (math.isfinite(aspect) and aspect > 0.0):
        raise ParameterError("aspect", f"{aspect} is not a width / height ratio in (0, inf)")
    forward = _unit("direction", direction)
    right = np.cross(forward, _unit("up", up))
    if np.linalg.norm(right) < 1e-9:
        raise ParameterError("up", f"{tuple(up)} is parallel to the viewing direction")
    right /= np.linalg.norm(right)
    upward = np.cross(right, forward)
    tan_v = math.tan(math.radians(Camera(fov=fov).fov) / 2.0) / (1.0 + margin)
    tan_h = tan_v * aspect
    distance = 0.0
    for corner in itertools.product((-half, half), repeat=3):
        c = np.asarray(corner)
        depth = float(np.dot(c, forward))  # along the view, from the centre
        # The corner is in view when |x| <= tan_h (D + depth) and |y| <= tan_v (D + depth).
        need = max(abs(float(np.dot(c, right))) / tan_h, abs(float(np.dot(c, upward))) / tan_v) - depth
        distance = max(distance, need)
    # Never closer than the box's own reach: the eye stays outside the box.
    return max(distance, math.sqrt(3.0) * half * (1.0 + 1e-6))


def frame_box(half: float, direction: VectorLike, up: VectorLike = (0.0, 0.0, 1.0), fov: float = 45.0,
              aspect: float = 4.0 / 3.0, *, margin: float = MARGIN) -> Camera:
    """The camera looking along ``direction`` at the centre of [-half, half]^3 from the least
    distance that shows the whole box (:func:`fit_distance`); its ``far`` reaches past the box."""
    forward = _unit("direction", direction)
    distance = fit_distance(half, forward, up, fov, aspect, margin)
    far = max(Camera().far, distance + FAR_SLACK * math.sqrt(3.0) * half)
    eye = tuple(float(x) for x in within_reach(-distance * forward, forward))
    return Camera(eye=eye, target=(0.0, 0.0, 0.0), up=tuple(float(x) for x in up), fov=fov, far=far)  # type: ignore[arg-type]


def scene_extent(scene: Scene) -> float | None:
    """Half-size of the box that holds what ``scene`` draws: its clip box, or for a Lamé surface
    without one the box [-r, r]^3 it lies in; None for the unbounded lattice."""
    half = scene.clip_half_size()
    if half is None and scene.surface == "lame":
        return float(scene.r)
    return half


def unbounded_distance(scene: Scene) -> float:
    """The eye's distance from the origin for a scene with no box: :data:`UNBOUNDED_DISTANCE`
    times the period over 2 pi (or times r over pi for a surface that does not repeat)."""
    period = scene.period()
    scale = period / (2.0 * math.pi) if period is not None else scene.r / math.pi
    return UNBOUNDED_DISTANCE * scale


def frame_scene(scene: Scene, camera: Camera, aspect: float) -> Camera:
    """``camera`` moved to show all of ``scene`` in a view of width / height ``aspect``: looking
    along its own direction at the origin (the box centre), with its up and fov, from
    :func:`frame_box`'s distance; the unbounded lattice from :func:`unbounded_distance`."""
    forward = np.subtract(camera.target, camera.eye, dtype=np.float64)
    half = scene_extent(scene)
    if half is not None:
        framed = frame_box(half, forward, camera.up, camera.fov, aspect)
        return camera.replace(eye=framed.eye, target=framed.target, far=max(camera.far, framed.far))
    distance = unbounded_distance(scene)
    unit = forward / np.linalg.norm(forward)
    eye = tuple(float(x) for x in within_reach(-distance * unit, unit))
    return camera.replace(eye=eye, target=(0.0, 0.0, 0.0), far=max(camera.far, 2.0 * distance))


def inside_box(point: VectorLike, half: float | None) -> bool:
    """Whether ``point`` lies inside [-half, half]^3 (never, for no box)."""
    return half is not None and bool(np.all(np.abs(np.asarray(point, dtype=np.float64)) < half))
