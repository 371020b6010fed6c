"""Framing: the camera that shows what a scene draws, from a given direction.

:func:`frame_points` fits a perspective camera exactly to a set of points: for a view direction,
up, vertical field of view and aspect ratio it finds the eye from which the points' projections
fill the view up to :data:`FRAME_MARGIN` of its width or height on each side of the limiting
axis, centred on both axes. :func:`frame_scene` does it for the points that bound a scene's
visible geometry (:func:`raymarch.model.extent.drawn_points`: the surface, sheet or solid cut
by the clip box), keeping a camera's view direction, up and field of view; a box in which
nothing is drawn falls back to :func:`frame_box`, which shows the whole box, and a scene with
no box (the unbounded lattice) gets the eye at :data:`UNBOUNDED_DISTANCE`, the default camera's
distance, scaled with the period. :func:`default_camera` is the camera of a command given no
``--eye`` or ``--target``: the default direction, framed.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from typing import Sequence, Union

import numpy as np

from .animation import Animation
from .camera import MAX_COORDINATE, Camera, in_range_of_squares
from .errors import ParameterError
from .extent import drawn_points
from .keyframes import ORBIT, SCENE_NAMES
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
#: What :func:`frame_points` leaves free on each side of the limiting axis: this fraction of the
#: picture's width (or height), 5 %; the other axis has at least as much, the same on both sides.
FRAME_MARGIN = 0.05
#: Bisection steps of :func:`frame_points`' centring (each halves the interval).
CENTRING_STEPS = 80
#: Directions :func:`frame_motion` keeps the extreme points of (about 8 degrees apart: a point
#: missed lies within 0.3 % of the points' radius inside the hull of those kept).
HULL_DIRECTIONS = 600
#: Points :func:`frame_motion` fits without thinning them to their extremes first.
FEW_POINTS = 20000
#: Frames of an animation that changes its scene whose drawn geometry :func:`frame_animation` frames.
ANIMATION_SAMPLES = 9
#: Frames of an animation whose orbit turns :func:`frame_animation` frames.
ORBIT_SAMPLES = 37


def _unit(option: str, vector: VectorLike) -> np.ndarray:
    v = np.asarray(vector, dtype=np.float64)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ParameterError(option, f"{tuple(vector)} is not three finite numbers")
    v = in_range_of_squares(v)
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


def scene_extent(scene: Scene) -> tuple[np.ndarray, np.ndarray] | None:
    """The low and high corners of the box that holds what ``scene`` draws: its clip box, or
    for a Lamé surface without one the box [-r, r]^3 it lies in; None for the unbounded lattice."""
    box = scene.clip_box()
    own = scene.family.own_extent
    if box is None and own is not None:
        half = own(scene.parameters)
        return np.full(3, -half), np.full(3, half)
    return box


def frame_corners(box: tuple[np.ndarray, np.ndarray], direction: VectorLike, up: VectorLike, fov: float,
                  aspect: float) -> Camera:
    """The camera looking along ``direction`` that shows the whole box with these corners: the
    cube [-B, B]^3 by :func:`frame_box`, any other box by :func:`frame_points` of its corners."""
    low, high = box
    if np.all(low == -high) and np.all(high == high[0]):
        return frame_box(float(high[0]), direction, up, fov, aspect)
    corners = np.array([[(low, high)[(i >> k) & 1][k] for k in range(3)] for i in range(8)])
    fitted = frame_points(corners, direction, up, fov, aspect)
    assert fitted is not None  # eight distinct corners always frame
    return fitted


def unbounded_distance(scene: Scene) -> float:
    """The eye's distance from the origin for a scene with no box: :data:`UNBOUNDED_DISTANCE`
    times the period over 2 pi (or times r over pi for a surface that does not repeat)."""
    period = scene.period()
    scale = period / (2.0 * math.pi) if period is not None else scene.r / math.pi
    return UNBOUNDED_DISTANCE * scale


def _centred(along: np.ndarray, depth: np.ndarray, reach: float) -> float:
    """The eye's coordinate across the view (along one of its axes) that centres the points:
    the least tangent t with some e where |along − e| <= t depth for all of them, found by
    bisection in [0, ``reach``], and that e, where the extremes are ±t."""
    low, high = 0.0, reach
    for _ in range(CENTRING_STEPS):
        t = 0.5 * (low + high)
        if np.max(along - t * depth) <= np.min(along + t * depth):
            high = t
        else:
            low = t
    return 0.5 * float(np.max(along - high * depth) + np.min(along + high * depth))


def frame_points(points: np.ndarray, direction: VectorLike, up: VectorLike = (0.0, 0.0, 1.0), fov: float = 45.0,
                 aspect: float = 4.0 / 3.0, *, margin: float = FRAME_MARGIN,
                 pivot: VectorLike | None = None) -> Camera | None:
    """The camera looking along ``direction`` from the nearest eye at which all ``points`` (K, 3)
    are in a view of vertical ``fov`` degrees and width / height ``aspect``, leaving ``margin``
    of the picture free on each side of the limiting axis, centred on both axes; its target is
    the point of the view axis nearest the points' bounding box centre. None for points that
    span no extent (one point).

    With e the eye in the camera's basis (right, up, forward) and p a point, p is in view when
    |p_r − e_r| <= k_x (p_f − e_f) with k_x = (1 − 2 margin) tan(fov/2) aspect, and the same
    for the vertical axis with k_y. For an axis, the constraints hold for some e_r exactly when
    e_f <= (B − A) / 2k with A = max(p_r − k p_f) and B = min(p_r + k p_f): the nearest eye
    takes the lesser of the two axes' bounds, and each axis is then centred on its own
    (:func:`_centred`); on the limiting axis both extremes reach the margin.

    With a ``pivot``, the view axis meets the line through it along ``up`` instead of being
    centred across (e_r is the pivot's), and the target is where they meet: the camera can
    orbit about that line (:func:`frame_motion`)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if len(p) == 0 or not np.all(np.isfinite(p)):
        raise ParameterError("points", "framing needs some finite points")
    if not (math.isfinite(aspect) and aspect > 0.0):
        raise ParameterError("aspect", f"{aspect} is not a width / height ratio in (0, inf)")
    if not (math.isfinite(margin) and 0.0 <= margin < 0.5):
        raise ParameterError("margin", f"{margin} is not a fraction of the picture in [0, 0.5)")
    forward = _unit("direction", direction)
    base = Camera(eye=tuple(float(x) for x in -forward), target=(0.0, 0.0, 0.0), up=tuple(float(x) for x in up),  # type: ignore[arg-type]
                  fov=fov)
    _, right, upward = base.basis()
    low, high = p.min(axis=0), p.max(axis=0)
    diagonal = float(np.linalg.norm(high - low))
    if not diagonal > 0.0:
        return None
    pr, pu, pf = p @ right, p @ upward, p @ forward
    reach = 1.0 - 2.0 * margin
    k_y = reach * base.tan_half_fov()
    k_x = k_y * aspect
    centre = 0.5 * (low + high) if pivot is None else np.asarray(pivot, dtype=np.float64)
    if pivot is None:
        across = (float(np.min(pr + k_x * pf)) - float(np.max(pr - k_x * pf))) / (2.0 * k_x)
    else:
        across = float(np.min(pf - np.abs(pr - float(np.dot(centre, right))) / k_x))
    e_f = min(
        across,
        (float(np.min(pu + k_y * pf)) - float(np.max(pu - k_y * pf))) / (2.0 * k_y),
        float(np.min(pf)) - 1e-3 * diagonal,  # never on top of the geometry (points in one plane across the view)
    )
    depth = pf - e_f
    e_r = _centred(pr, depth, k_x) if pivot is None else float(np.dot(centre, right))
    e_u = _centred(pu, depth, k_y)
    free = e_r * right + e_u * upward + e_f * forward
    eye = within_reach(free, forward, None if pivot is None else centre)
    if eye is not free:  # moved forward to within reach: depths from there
        depth = pf - float(np.dot(eye, forward))
    along = float(np.dot(centre - eye, forward))
    vertical = _unit("up", up)
    if pivot is not None and abs(float(np.dot(vertical, upward))) > 1e-6:
        # Where the view axis meets the pivot's line: eye + s forward = centre + v vertical.
        v = float(np.dot(eye - centre, upward)) / float(np.dot(vertical, upward))
        along = float(np.dot(centre + v * vertical - eye, forward))
    target = eye + min(max(along, float(depth.min())), float(depth.max())) * forward
    farthest = float(np.max(np.linalg.norm(p - eye, axis=1)))
    far = max(Camera().far, farthest + FAR_SLACK * 0.5 * diagonal)
    return base.replace(eye=tuple(float(x) for x in eye), target=tuple(float(x) for x in target), far=far)


def frame_scene(scene: Scene, camera: Camera, aspect: float) -> Camera:
    """``camera`` moved to show what ``scene`` draws in a view of width / height ``aspect``:
    looking along its own direction, with its up and fov, fitted by :func:`frame_points` to
    the points that bound the drawn geometry (:func:`raymarch.model.extent.drawn_points`); a box
    in which nothing is drawn from :func:`frame_box` (looking at the box centre); the
    unbounded lattice from :func:`unbounded_distance`, looking at the origin."""
    forward = np.subtract(camera.target, camera.eye, dtype=np.float64)
    box = scene_extent(scene)
    if box is not None:
        points = drawn_points(scene)
        fitted = None if points is None else frame_points(points, forward, camera.up, camera.fov, aspect)
        framed = fitted if fitted is not None else frame_corners(box, forward, camera.up, camera.fov, aspect)
        return camera.replace(eye=framed.eye, target=framed.target, far=max(camera.far, framed.far))
    distance = unbounded_distance(scene)
    unit = forward / np.linalg.norm(forward)
    eye = tuple(float(x) for x in within_reach(-distance * unit, unit))
    return camera.replace(eye=eye, target=(0.0, 0.0, 0.0), far=max(camera.far, 2.0 * distance))


def _turned(points: np.ndarray, pivot: np.ndarray, axis: np.ndarray, degrees: float) -> np.ndarray:
    """``points`` turned by ``degrees`` about the line through ``pivot`` along the unit ``axis``."""
    angle = math.radians(degrees)
    v = points - pivot
    cos, sin = math.cos(angle), math.sin(angle)
    return pivot + v * cos + np.cross(axis, v) * sin + np.outer(v @ axis, axis) * (1.0 - cos)


def _hull_points(points: np.ndarray, count: int = HULL_DIRECTIONS) -> np.ndarray:
    """The points extreme along ``count`` directions spread over the sphere: nearly their convex
    hull's vertices (what a view of them depends on), far fewer of them."""
    golden = math.pi * (3.0 - math.sqrt(5.0))
    i = np.arange(count) + 0.5
    z = 1.0 - 2.0 * i / count
    ring = np.sqrt(1.0 - z * z)
    directions = np.stack([ring * np.cos(golden * i), ring * np.sin(golden * i), z], axis=-1)
    centred = points - points.mean(axis=0)
    best = np.full(count, -np.inf)
    chosen = np.zeros(count, dtype=np.int64)
    for start in range(0, len(points), 8192):  # 8192 x count products at a time
        reach = centred[start:start + 8192] @ directions.T
        index = np.argmax(reach, axis=0)
        value = reach[index, np.arange(count)]
        better = value > best
        best[better], chosen[better] = value[better], start + index[better]
    return points[np.unique(chosen)]


def frame_motion(scenes: Sequence[Scene], camera: Camera, aspect: float, turns: Sequence[float] = ()) -> Camera:
    """``camera`` moved to show what every one of ``scenes`` draws (the frames of an animation),
    also when turned by each of ``turns`` degrees about its up through its target (an orbit):
    :func:`frame_points` of all their drawn points, turned back by each turn about the vertical
    line through their centre, on which the target then lies. With nothing drawn, or the
    unbounded lattice, :func:`frame_scene` of the first scene."""
    found = [drawn_points(scene) for scene in scenes if scene_extent(scene) is not None]
    parts = [p for p in found if p is not None]
    if not parts:
        return frame_scene(scenes[0], camera, aspect)
    points = np.concatenate(parts)
    if len(parts) > 1 or any(turn != 0.0 for turn in turns) or len(points) > FEW_POINTS:
        points = _hull_points(points)
    forward = np.subtract(camera.target, camera.eye, dtype=np.float64)
    pivot = None
    if any(turn != 0.0 for turn in turns):
        pivot = 0.5 * (points.min(axis=0) + points.max(axis=0))
        axis = _unit("up", camera.up)
        points = np.concatenate([points, *(_turned(points, pivot, axis, -turn) for turn in turns)])
    fitted = frame_points(points, forward, camera.up, camera.fov, aspect, pivot=pivot)
    if fitted is None:
        return frame_scene(scenes[0], camera, aspect)
    return camera.replace(eye=fitted.eye, target=fitted.target, far=max(camera.far, fitted.far))


def _sampled_frames(animation: Animation, count: int) -> list[int]:
    """``count`` frames spread over ``animation``, as an animation and its frame indices: without
    keyframe tracks the same sweeps and orbit in ``count`` frames, there and not back (phases 0
    to 1 whatever its length, so its framing does not depend on it); with tracks (placed at
    frame numbers), ``count`` of its own frames."""
    if animation.keys:
        return [int(round(i)) for i in np.linspace(0, animation.frames - 1, min(animation.frames, count))]
    return list(range(count))


def frame_animation(animation: Animation, aspect: float) -> Camera:
    """The base camera of ``animation`` moved (:func:`frame_motion`) to show what its frames draw:
    the scenes at :data:`ANIMATION_SAMPLES` points spread over it where it changes the scene, and
    its orbit's turns at :data:`ORBIT_SAMPLES` (:func:`_sampled_frames`)."""
    changes_scene = any(s.name in SCENE_NAMES for s in animation.sweeps) or any(
        t.name in SCENE_NAMES for t in animation.keys)

    def spread(count: int) -> Animation:
        return animation if animation.keys else dataclasses.replace(animation, frames=count, pingpong=False)

    shown = spread(ANIMATION_SAMPLES)
    picked = _sampled_frames(animation, ANIMATION_SAMPLES) if changes_scene else [0]
    scenes = list(dict.fromkeys(shown.frame(i).scene for i in picked))
    turning = spread(ORBIT_SAMPLES)
    turns = sorted({float(turning.values(i).get(ORBIT, 0.0)) for i in _sampled_frames(animation, ORBIT_SAMPLES)})
    return frame_motion([s for s in scenes if s is not None], animation.camera, aspect, turns)


def default_camera(scene: Scene, aspect: float, camera: Camera | None = None) -> Camera:
    """The camera of a view given no eye or target: ``camera`` (the default :class:`Camera`),
    framed by :func:`frame_scene` for a picture of width / height ``aspect`` where the scene
    draws something bounded; unchanged for the unbounded lattice."""
    camera = Camera() if camera is None else camera
    return camera if scene_extent(scene) is None else frame_scene(scene, camera, aspect)


def inside_corners(point: VectorLike, box: tuple[np.ndarray, np.ndarray] | None) -> bool:
    """Whether ``point`` lies inside the box with these corners (never, for no box)."""
    p = np.asarray(point, dtype=np.float64)
    return box is not None and bool(np.all(box[0] < p) and np.all(p < box[1]))


def inside_box(point: VectorLike, half: float | None) -> bool:
    """Whether ``point`` lies inside [-half, half]^3 (never, for no box)."""
    return half is not None and bool(np.all(np.abs(np.asarray(point, dtype=np.float64)) < half))
