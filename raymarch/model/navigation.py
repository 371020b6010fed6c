"""Camera moves as pure functions: each takes a :class:`~raymarch.model.camera.Camera` and returns the next.

Orbit and look turn the view (never over the poles of the up axis), pan, zoom and fly move it;
:func:`approach` and :func:`approach_distance` make glides that do not depend on the frame rate.
The window's controller and the animator both move cameras with these.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .camera import Camera

#: Closest the view direction may come to the up axis when orbiting or looking (radians).
POLE_MARGIN = math.radians(1.0)
#: Closest the eye may come to its target when zooming (world units).
MIN_DISTANCE = 1e-3


def unit(v: np.ndarray) -> np.ndarray:
    """``v`` scaled to length 1."""
    return v / np.linalg.norm(v)


def rotate(vector: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' rotation of ``vector`` about the unit ``axis`` by ``angle`` radians."""
    k = unit(np.asarray(axis, dtype=np.float64))
    v = np.asarray(vector, dtype=np.float64)
    cos, sin = math.cos(angle), math.sin(angle)
    return v * cos + np.cross(k, v) * sin + k * np.dot(k, v) * (1.0 - cos)


def _tuple(v: np.ndarray) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def _turn(direction: np.ndarray, up: np.ndarray, yaw: float, pitch: float) -> np.ndarray:
    """``direction`` turned by ``yaw`` about ``up`` and by ``pitch`` towards ``up``, never past
    POLE_MARGIN from either pole."""
    up = unit(up)
    d = rotate(direction, up, yaw)
    polar = math.acos(float(np.clip(np.dot(unit(d), up), -1.0, 1.0)))  # 0 looks straight up
    wanted = float(np.clip(polar - pitch, POLE_MARGIN, math.pi - POLE_MARGIN))
    side = np.cross(d, up)
    if np.linalg.norm(side) < 1e-12:  # started on a pole: any side will do
        side = np.cross(up, [1.0, 0.0, 0.0]) if abs(up[0]) < 0.9 else np.cross(up, [0.0, 1.0, 0.0])
    return rotate(d, side, polar - wanted)


def orbit(camera: Camera, yaw: float, pitch: float) -> Camera:
    """Move the eye around the target: ``yaw`` radians about the up axis (positive turns the
    eye to its right, so the picture turns left), ``pitch`` radians up over the target.
    The distance to the target is kept; the eye never crosses the poles."""
    target = np.asarray(camera.target, dtype=np.float64)
    offset = np.asarray(camera.eye, dtype=np.float64) - target
    # The eye going right around the target turns the view direction left, and up turns it down.
    direction = _turn(-offset, np.asarray(camera.up), yaw, -pitch)
    return camera.replace(eye=_tuple(target - direction))


def look(camera: Camera, yaw: float, pitch: float) -> Camera:
    """Turn the view about the eye (fly mode): ``yaw`` to the right, ``pitch`` up, radians.
    The target stays at the same distance ahead."""
    eye = np.asarray(camera.eye, dtype=np.float64)
    forward = np.asarray(camera.target, dtype=np.float64) - eye
    direction = _turn(forward, np.asarray(camera.up), -yaw, pitch)
    return camera.replace(target=_tuple(eye + direction))


def pan(camera: Camera, right: float, up: float) -> Camera:
    """Move eye and target together by ``right`` and ``up`` world units in the picture plane."""
    _, r, u = camera.basis()
    shift = right * r + up * u
    return camera.replace(eye=_tuple(np.add(camera.eye, shift)), target=_tuple(np.add(camera.target, shift)))


def zoom(camera: Camera, factor: float) -> Camera:
    """Scale the eye's distance to the target by ``factor`` (< 1 comes closer)."""
    target = np.asarray(camera.target, dtype=np.float64)
    offset = np.asarray(camera.eye, dtype=np.float64) - target
    distance = float(np.linalg.norm(offset))
    wanted = float(np.clip(distance * factor, MIN_DISTANCE, max(camera.far, distance)))
    return camera.replace(eye=_tuple(target + offset * (wanted / distance)))


def dolly_to(camera: Camera, distance: float) -> Camera:
    """The camera at ``distance`` from its target, on the same line of sight."""
    return zoom(camera, distance / camera.distance())


def fly(camera: Camera, forward: float, right: float, up: float) -> Camera:
    """Move eye and target together: ``forward`` along the line of sight, ``right`` across it,
    ``up`` along the camera's up axis (world units)."""
    f, r, _ = camera.basis()
    u = unit(np.asarray(camera.up, dtype=np.float64))
    shift = forward * f + right * r + up * u
    return camera.replace(eye=_tuple(np.add(camera.eye, shift)), target=_tuple(np.add(camera.target, shift)))


def pixel_size(camera: Camera, height: int) -> float:
    """World units per screen unit at the target's distance, for a view ``height`` units tall."""
    return camera.distance() * camera.pixel_angle(height)


def approach(current: np.ndarray | float, goal: np.ndarray | float, dt: float, tau: float) -> Any:
    """Exponential approach of ``current`` to ``goal`` with time constant ``tau``: the same
    result in one step of ``dt`` as in many smaller steps that add up to it."""
    keep = math.exp(-dt / tau) if tau > 0 else 0.0
    return goal + (current - goal) * keep


def approach_distance(velocity: np.ndarray, goal: np.ndarray, dt: float, tau: float) -> np.ndarray:
    """Distance covered in ``dt`` while the velocity approaches ``goal`` exponentially (the
    exact integral of :func:`approach`, so motion does not depend on the frame rate)."""
    if tau <= 0:
        return goal * dt
    return goal * dt + (velocity - goal) * tau * (1.0 - math.exp(-dt / tau))
